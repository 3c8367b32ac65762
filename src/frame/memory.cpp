// Storage of render targets and textures (catmull/memory.h).
#include "catmull/memory.h"

#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace catmull::detail {

namespace {

std::size_t huge_size(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

}  // namespace

void* allocate_lines(std::size_t bytes) {
  if (bytes < kHugeFrom) return ::operator new(bytes, std::align_val_t(64));
  const std::size_t size = huge_size(bytes);
  void* p = ::operator new(size, std::align_val_t(kHugePage));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  (void)madvise(p, size, MADV_HUGEPAGE);  // (a hint: refused, the pages stay small)
#endif
  return p;
}

void deallocate_lines(void* p, std::size_t bytes) noexcept {
  if (bytes < kHugeFrom) {
    ::operator delete(p, bytes, std::align_val_t(64));
  } else {
    ::operator delete(p, huge_size(bytes), std::align_val_t(kHugePage));
  }
}

}  // namespace catmull::detail
