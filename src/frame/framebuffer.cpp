#include "frame/framebuffer.h"

#include <algorithm>
#include <cstring>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "shading/shading.h"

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

namespace {

template <class T>
void prepare(TargetVector<T>& v, bool live, size_t n, T value, bool clear) {
  if (!live) {
    TargetVector<T>().swap(v);
    return;
  }
  v.resize(n);
  if (clear) std::fill(v.begin(), v.end(), value);
}

}  // namespace

uint32_t clear_color_rgba8(const glm::vec4& background) {
  return uint32_t(encode_srgb8(background.r)) | uint32_t(encode_srgb8(background.g)) << 8 |
         uint32_t(encode_srgb8(background.b)) << 16 | uint32_t(encode_unorm8(background.a)) << 24;
}

void prepare_framebuffer(Framebuffer& fb, int width, int height, uint32_t aovs,
                         const glm::vec4& background, float depth_clear, bool clear, int samples) {
  fb.width = width;
  fb.height = height;
  fb.aovs = aovs;
  const size_t n = fb.pixel_count();
  const uint32_t bg = clear_color_rgba8(background);
  fb.color.resize(n * 4);
  if (clear) {
    for (size_t i = 0; i < n; ++i) std::memcpy(fb.color.data() + i * 4, &bg, 4);
  }
  prepare(fb.zbuffer, true, n, depth_clear, clear);
  prepare(fb.depth, (aovs & kAovDepth) != 0, n, 0.0f, clear);
  prepare(fb.id, (aovs & kAovId) != 0, n, kNoTriangle, clear);
  prepare(fb.bary, (aovs & kAovBary) != 0, n * 2, 0.0f, clear);
  prepare(fb.normal, (aovs & kAovNormal) != 0, n * 3, 0.0f, clear);
  prepare(fb.overdraw, (aovs & kAovOverdraw) != 0, n, 0u, clear);
  fb.samples = samples > 1 ? samples : 1;
  const size_t ns = n * size_t(fb.samples);
  if (samples > 1) {
    fb.sample_color.resize(ns * 4);
    if (clear) {
      for (size_t i = 0; i < ns; ++i) std::memcpy(fb.sample_color.data() + i * 4, &bg, 4);
    }
  } else {
    TargetVector<uint8_t>().swap(fb.sample_color);
  }
  prepare(fb.sample_zbuffer, samples > 1, ns, depth_clear, clear);
}

}  // namespace catmull::detail
