#include "frame/framebuffer.h"

#include <algorithm>

#include "shading/shading.h"

namespace catmull::detail {

namespace {

template <class T>
void prepare(std::vector<T>& v, bool live, size_t n, T value) {
  if (!live) {
    std::vector<T>().swap(v);
    return;
  }
  v.resize(n);
  std::fill(v.begin(), v.end(), value);
}

}  // namespace

void prepare_framebuffer(Framebuffer& fb, int width, int height, uint32_t aovs,
                         const glm::vec4& background, float depth_clear) {
  fb.width = width;
  fb.height = height;
  fb.aovs = aovs;
  const size_t n = fb.pixel_count();
  const uint8_t bg[4] = {encode_srgb8(background.r), encode_srgb8(background.g),
                         encode_srgb8(background.b), encode_unorm8(background.a)};
  fb.color.resize(n * 4);
  for (size_t i = 0; i < n; ++i) std::copy(bg, bg + 4, fb.color.data() + i * 4);
  prepare(fb.zbuffer, true, n, depth_clear);
  prepare(fb.depth, (aovs & kAovDepth) != 0, n, 0.0f);
  prepare(fb.id, (aovs & kAovId) != 0, n, kNoTriangle);
  prepare(fb.bary, (aovs & kAovBary) != 0, n * 2, 0.0f);
  prepare(fb.normal, (aovs & kAovNormal) != 0, n * 3, 0.0f);
  prepare(fb.overdraw, (aovs & kAovOverdraw) != 0, n, 0u);
}

}  // namespace catmull::detail
