// Blending into the 8-bit sRGB colour target (RenderOptions::transparency,
// catmull/blend.h): the target's value is decoded to linear light,
// premultiplied by its alpha, blended, and encoded again, as a GPU's
// blender does with an sRGB8 target. Every transparent path (submission
// order, sorted meshes, the A-buffer's composite) blends through this one
// function, layer by layer, so they agree bit for bit whenever they blend
// the same fragments in the same order.
#pragma once

#include <cstdint>

#include "catmull/blend.h"
#include "shading/shading.h"

namespace catmull::detail {

// Blends source colour `src` (linear RGB) with alpha `a` (clamped to
// [0, 1]) into dst (RGBA8, sRGB-encoded, straight alpha). The result's
// alpha is a + dst_a (1 - a) in every mode (coverage composes as "over").
inline void blend_rgba8(uint8_t dst[4], const float src[3], float a, BlendMode mode) {
  const float* decode = srgb8_decode_table();
  a = a > 0.0f ? (a < 1.0f ? a : 1.0f) : 0.0f;  // NaN -> 0
  // An opaque destination stays exactly opaque (a + (1 - a) may round below 1).
  const float da = float(dst[3]) * (1.0f / 255.0f);
  const float out_a = dst[3] == 255 ? 1.0f : a + da * (1.0f - a);
  for (int c = 0; c < 3; ++c) {
    const float d = decode[dst[c]] * da;  // premultiplied destination
    float p = 0.0f;
    switch (mode) {
      case BlendMode::kAlpha: p = src[c] * a + d * (1.0f - a); break;
      case BlendMode::kAdditive: p = src[c] * a + d; break;
      case BlendMode::kPremultiplied: p = src[c] + d * (1.0f - a); break;
    }
    dst[c] = encode_srgb8(out_a == 1.0f ? p : out_a > 0.0f ? p / out_a : 0.0f);
  }
  dst[3] = encode_unorm8(out_a);
}

// The source colour of a shaded fragment for blend_rgba8: its RGBA8
// shading result decoded to linear light.
inline void blend_source(const uint8_t shaded[4], float src[3]) {
  const float* decode = srgb8_decode_table();
  for (int c = 0; c < 3; ++c) src[c] = decode[shaded[c]];
}

}  // namespace catmull::detail
