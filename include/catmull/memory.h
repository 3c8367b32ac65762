// catmull/memory.h: the storage of render targets and textures, aligned
// to a cache line, and large ones to 2 MiB pages.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace catmull {

namespace detail {
// The render targets' storage (CacheLineAllocator), also the fast path's
// own large arrays: aligned to a cache line (64 bytes); from kHugeFrom
// bytes on, aligned to and rounded up to 2 MiB, and on Linux the kernel
// is asked to back it with transparent huge pages (madvise MADV_HUGEPAGE;
// a hint: where they are off, ordinary pages). The fast path streams a
// 1920x1080 frame's 16 MB of colour and depth out row by row and reads
// its bins and vertex arrays out of order: on 4 KiB pages each of those
// misses the TLB, and in a virtual machine every TLB miss walks two page
// tables.
inline constexpr std::size_t kHugePage = std::size_t(2) << 20;
inline constexpr std::size_t kHugeFrom = std::size_t(1) << 20;
void* allocate_lines(std::size_t bytes);
void deallocate_lines(void* p, std::size_t bytes) noexcept;
}  // namespace detail

// The allocator of the render targets: storage aligned to a cache line
// (64 bytes; large ones to 2 MiB, on huge pages where the system gives
// them: detail::allocate_lines). The fast path writes its finished tiles
// out with streaming stores, a whole cache line at a time where the row
// allows; on storage 16 bytes off a line (what malloc gives) every tile
// row began and ended in a part of one, and those writes ran at a quarter
// of the speed.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::size_t kAlignment = 64;

  CacheLineAllocator() noexcept = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) { return static_cast<T*>(detail::allocate_lines(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { detail::deallocate_lines(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const noexcept {
    return true;
  }
};

// A render target's samples: a std::vector (data, size, iteration and
// comparison work as for one), on cache-line-aligned storage. To copy one
// into a plain vector: std::vector<T>(v.begin(), v.end()).
template <class T>
using TargetVector = std::vector<T, CacheLineAllocator<T>>;

}  // namespace catmull
