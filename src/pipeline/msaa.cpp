#include "pipeline/msaa.h"

#include <algorithm>
#include <cmath>

#include "shading/shading.h"

namespace catmull::detail {

void set_sample_pattern(FrameContext& fc, int samples, bool sample_shading) {
  const SamplePattern& pat = sample_pattern(samples);
  fc.samples = pat.count;
  fc.sample_shading = sample_shading && pat.count > 1;
  fc.derivative_scale = fc.sample_shading ? 1.0f / std::sqrt(float(pat.count)) : 1.0f;
  for (int s = 0; s < kMaxSamples; ++s) {
    // 1/16 pixel to 1/256 pixel: exact.
    fc.sample_x[s] = s < pat.count ? pat.x[s] * (kSubpixelScale / 16) : kSubpixelHalf;
    fc.sample_y[s] = s < pat.count ? pat.y[s] * (kSubpixelScale / 16) : kSubpixelHalf;
  }
}

void resolve_rows(Framebuffer& fb, int row_begin, int row_end, bool srgb) {
  const int n = fb.samples;
  const float* decode = srgb8_decode_table();
  const float inv_n = 1.0f / float(n);
  for (int y = row_begin; y < row_end; ++y) {
    for (int x = 0; x < fb.width; ++x) {
      const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
      const uint8_t* cs = fb.sample_color.data() + 4 * p * size_t(n);
      uint8_t* out = fb.color.data() + 4 * p;
      bool same = true;
      for (int s = 1; s < n && same; ++s) same = std::memcmp(cs, cs + 4 * s, 4) == 0;
      if (same) {
        std::memcpy(out, cs, 4);
        continue;
      }
      if (!srgb) {
        for (int c = 0; c < 4; ++c) {
          int sum = 0;
          for (int s = 0; s < n; ++s) sum += cs[4 * s + c];
          out[c] = uint8_t((sum + n / 2) / n);
        }
        continue;
      }
      // Premultiplied sums: an opaque sample weighs 1 exactly.
      float r = 0.0f, g = 0.0f, b = 0.0f, a = 0.0f;
      for (int s = 0; s < n; ++s) {
        const uint8_t* c = cs + 4 * s;
        const float w = c[3] == 255 ? 1.0f : float(c[3]) * (1.0f / 255.0f);
        r += decode[c[0]] * w;
        g += decode[c[1]] * w;
        b += decode[c[2]] * w;
        a += w;
      }
      const float k = a > 0.0f ? 1.0f / a : 0.0f;
      out[0] = encode_srgb8(r * k);
      out[1] = encode_srgb8(g * k);
      out[2] = encode_srgb8(b * k);
      out[3] = encode_unorm8(a * inv_n);
    }
  }
}

}  // namespace catmull::detail
