#include "pipeline/msaa.h"

#include <algorithm>

#include "shading/shading.h"

namespace catmull::detail {

void set_sample_pattern(FrameContext& fc, int samples, bool sample_shading) {
  const SamplePattern& pat = sample_pattern(samples);
  fc.samples = pat.count;
  fc.sample_shading = sample_shading && pat.count > 1;
  for (int s = 0; s < kMaxSamples; ++s) {
    // 1/16 pixel to 1/256 pixel: exact.
    fc.sample_x[s] = s < pat.count ? pat.x[s] * (kSubpixelScale / 16) : kSubpixelHalf;
    fc.sample_y[s] = s < pat.count ? pat.y[s] * (kSubpixelScale / 16) : kSubpixelHalf;
  }
}

void resolve_rows(Framebuffer& fb, int row_begin, int row_end) { resolve_rect(fb, 0, fb.width, row_begin, row_end); }

void resolve_rect(Framebuffer& fb, int x0, int x1, int y0, int y1) {
  const int n = fb.samples;
  const float* decode = srgb8_decode_table();
  const float inv_n = 1.0f / float(n);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
      const uint8_t* cs = fb.sample_color.data() + 4 * p * size_t(n);
      uint8_t* out = fb.color.data() + 4 * p;
      bool same = true;
      for (int s = 1; s < n && same; ++s) same = std::memcmp(cs, cs + 4 * s, 4) == 0;
      if (same) {
        std::memcpy(out, cs, 4);
        continue;
      }
      float r = 0.0f, g = 0.0f, b = 0.0f, a = 0.0f;
      for (int s = 0; s < n; ++s) {
        r += decode[cs[4 * s]];
        g += decode[cs[4 * s + 1]];
        b += decode[cs[4 * s + 2]];
        a += float(cs[4 * s + 3]);
      }
      out[0] = encode_srgb8(r * inv_n);
      out[1] = encode_srgb8(g * inv_n);
      out[2] = encode_srgb8(b * inv_n);
      out[3] = encode_unorm8(a * inv_n * (1.0f / 255.0f));
    }
  }
}

}  // namespace catmull::detail
