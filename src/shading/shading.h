// The built-in shaders. Colours are linear RGB until encode_srgb8.
#pragma once

#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

#include "catmull/options.h"
#include "geometry/vertex_stage.h"
#include "shading/pbr.h"

namespace catmull::detail {

// What lighting needs to know of the camera. The headlight is directional:
// L = normalize(eye - target). With --ndc there is no camera: L and the view
// direction are both -z in NDC (towards the viewer), eye_at_infinity is set.
struct Lighting {
  glm::vec3 light_dir{0.0f, 0.0f, 1.0f};  // unit, towards the light
  glm::vec3 eye{0.0f};
  bool eye_at_infinity = false;
  // Shading::kPbr: RenderOptions::lights in world space (at most kMaxLights).
  static constexpr int kMaxLights = 8;
  PbrLight lights[kMaxLights];
  int light_count = 0;

  glm::vec3 view_dir(const glm::vec3& p) const {  // unit, from p towards the eye
    if (eye_at_infinity) return light_dir;
    const glm::vec3 v = eye - p;
    const float len = glm::length(v);
    return len > 0.0f ? v * (1.0f / len) : light_dir;  // (one division: see safe_normalize)
  }
  // The direction from p towards the eye, not normalised (blinn_phong's d):
  // eye - p, or L for an eye at infinity.
  glm::vec3 to_eye(const glm::vec3& p) const { return eye_at_infinity ? light_dir : eye - p; }
};

// conventions.md's headlight Blinn-Phong:
// c = base (0.1 + max(N.L, 0)) + 0.3 max(N.H, 0)^32, specular only where N.L > 0.
// The power is computed as five squarings (bit-identical in SIMD).
//
// n: the normal as shaded (any length: the interpolated one, flipped on back
// faces); l: the unit light direction; d: the direction to the eye (any
// length; Lighting::to_eye). The three normalisations share one division:
// - H = l |d| + d, a positive multiple of L + V (l where |d| is not > 0:
//   V = L then), or 0 where H.H is 0 or not finite (as safe_normalize);
// - with a = n.n, b = H.H (1 where H is 0) and r = 1 / (sqrt(a) sqrt(b)):
//   N.L = (n.l sqrt(b)) r and N.H = (n.H) r, both 0 unless 0 < a < inf (a
//   zero or non-finite normal, as safe_normalize).
// Per sample that is three square roots and one division, where
// normalising n, V and H took three of each: the divider is what limits the
// SIMD kernel (shade_batch.cpp), which computes the same operations.
glm::vec3 blinn_phong(const glm::vec3& base, const glm::vec3& n, const glm::vec3& l,
                      const glm::vec3& d);

// blinn_phong's H and sqrt(b), from l and d.
struct HalfVector {
  glm::vec3 h;
  float sqrt_b;
};
inline HalfVector blinn_half(const glm::vec3& l, const glm::vec3& d) {
  const float len_d = std::sqrt(glm::dot(d, d));
  HalfVector r{len_d > 0.0f ? l * len_d + d : l, 1.0f};
  const float b = glm::dot(r.h, r.h);
  if (b > 0.0f && b < INFINITY) {
    r.sqrt_b = std::sqrt(b);
  } else {
    r.h = glm::vec3(0.0f);
  }
  return r;
}

// Phong reflection with the same headlight: the specular term is
// 0.3 max(R.V, 0)^8 with R = reflect(-L, N) (exponent 8 ~ Blinn's 32).
glm::vec3 phong(const glm::vec3& base, const glm::vec3& n, const glm::vec3& l,
                const glm::vec3& v);

// Unit vector, or zero for a zero (or non-finite) vector.
inline glm::vec3 safe_normalize(const glm::vec3& v) {
  const float len2 = glm::dot(v, v);
  if (!(len2 > 0.0f) || !std::isfinite(len2)) return glm::vec3(0.0f);
  // Times the reciprocal length, as glm::normalize (v * inversesqrt): one
  // division where v / len takes three, and the divider is what limits a
  // shading kernel (Blinn-Phong normalises three vectors a sample). The
  // reciprocal stays finite for every len2 that gets here.
  return v * (1.0f / std::sqrt(len2));
}

// Linear [0, 1] (clamped) to 8-bit sRGB, rounded to nearest.
uint8_t encode_srgb8(float linear);
// The tables behind encode_srgb8, for SIMD encoders that must match it bit
// for bit (shade_batch.cpp): with c the clamped value, the code is
// buckets[int(c * 4096)], then incremented while c >= thresholds[code].
// thresholds: 256 floats (thresholds[255] = +inf); buckets: 4097 codes.
const float* srgb8_thresholds();
const uint8_t* srgb8_buckets();
// 8-bit sRGB to linear.
float decode_srgb8(uint8_t encoded);
// decode_srgb8 of every byte: 256 floats (the resolve and blending read it).
const float* srgb8_decode_table();
// Clamped [0, 1] to 8 bits without encoding (alpha, normal and depth views).
inline uint8_t encode_unorm8(float v) {
  v = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;  // NaN -> 0
  return uint8_t(v * 255.0f + 0.5f);
}

// The colour of one fragment for every mode but kPbr (see material.h), from
// its interpolated varyings `var` (kNumVaryings floats) and its base colour
// `base` (vertex or material colour times the base colour texture, linear).
// `flat` is the triangle's kFlat colour. Writes RGBA8 to `out` (sRGB-encoded,
// except kNormal).
void shade_fragment(Shading mode, const float* var, const glm::vec4& base, bool back_facing,
                    const glm::vec4& flat, const Lighting& lighting, uint8_t out[4]);

}  // namespace catmull::detail
