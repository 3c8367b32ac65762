#include "frame/framebuffer.h"

#include <algorithm>
#include <cstring>

#include "shading/shading.h"

namespace catmull::detail {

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
