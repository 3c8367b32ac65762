#include "shading/shading.h"

#include <algorithm>
#include <array>

namespace catmull::detail {

glm::vec3 blinn_phong(const glm::vec3& base, const glm::vec3& n, const glm::vec3& l,
                      const glm::vec3& d) {
  const HalfVector hv = blinn_half(l, d);
  const float a = glm::dot(n, n);
  const bool unit = a > 0.0f && a < INFINITY;
  const float r = 1.0f / (std::sqrt(a) * hv.sqrt_b);
  const float ndotl = unit ? (glm::dot(n, l) * hv.sqrt_b) * r : 0.0f;
  const float ndoth = unit ? glm::dot(n, hv.h) * r : 0.0f;
  glm::vec3 c = base * (0.1f + std::max(ndotl, 0.0f));
  if (ndotl > 0.0f) {
    // max(N.H, 0)^32 as five squarings, not std::pow: the SIMD kernel
    // (shade_batch.cpp) cannot reproduce libm's pow bit for bit, but it can
    // reproduce these multiplications, so every path computes the same.
    const float x = std::max(ndoth, 0.0f);
    const float x2 = x * x, x4 = x2 * x2, x8 = x4 * x4, x16 = x8 * x8, x32 = x16 * x16;
    c += glm::vec3(0.3f * x32);
  }
  return c;
}

glm::vec3 phong(const glm::vec3& base, const glm::vec3& n, const glm::vec3& l, const glm::vec3& v) {
  const float ndotl = glm::dot(n, l);
  glm::vec3 c = base * (0.1f + std::max(ndotl, 0.0f));
  if (ndotl > 0.0f) {
    const glm::vec3 r = 2.0f * ndotl * n - l;
    // max(R.V, 0)^8 as three squarings, not std::pow, so that the SIMD
    // kernel (shade_batch.cpp) matches bit for bit (see blinn_phong).
    const float x = std::max(glm::dot(r, v), 0.0f);
    const float x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
    c += glm::vec3(0.3f * x8);
  }
  return c;
}

namespace {

// The 8-bit sRGB encoding as exact rounding of the sRGB curve: code k + 1
// starts at the linear value whose encoding is exactly k + 1/2, computed
// once in double. A 4096-bucket index gives the first candidate code, and at
// most a few comparisons finish it. Every path encodes through this table.
struct SrgbEncoder {
  float threshold[256];  // threshold[k]: smallest linear value encoding to k + 1
  uint8_t bucket[4097];  // code of the bucket's lower end

  SrgbEncoder() {
    for (int k = 0; k < 255; ++k) {
      const double e = (k + 0.5) / 255.0;
      const double lin = e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
      threshold[k] = float(lin);
    }
    threshold[255] = INFINITY;
    int code = 0;
    for (int b = 0; b <= 4096; ++b) {
      const float lo = float(b) / 4096.0f;
      while (lo >= threshold[code]) ++code;
      bucket[b] = uint8_t(code);
    }
  }

  uint8_t encode(float linear) const {
    const float c = linear > 0.0f ? (linear < 1.0f ? linear : 1.0f) : 0.0f;  // NaN -> 0
    int code = bucket[int(c * 4096.0f)];
    while (c >= threshold[code]) ++code;
    return uint8_t(code);
  }
};

const SrgbEncoder kSrgbEncoder;

}  // namespace

uint8_t encode_srgb8(float linear) { return kSrgbEncoder.encode(linear); }

const float* srgb8_thresholds() { return kSrgbEncoder.threshold; }
const uint8_t* srgb8_buckets() { return kSrgbEncoder.bucket; }

float decode_srgb8(uint8_t encoded) {
  const float c = float(encoded) / 255.0f;
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

const float* srgb8_decode_table() {
  static const auto table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = decode_srgb8(uint8_t(i));
    return t;
  }();
  return table.data();
}

void shade_fragment(Shading mode, const float* var, const glm::vec4& base, bool back_facing,
                    const glm::vec4& flat, const Lighting& lighting, uint8_t out[4]) {
  glm::vec3 rgb(0.0f);
  switch (mode) {
    case Shading::kUnlit:
    case Shading::kGouraud:  // lit per vertex already
      rgb = glm::vec3(base);
      break;
    case Shading::kFlat:
      rgb = glm::vec3(flat);
      break;
    case Shading::kBlinn: {
      glm::vec3 n(var[kVarNormal], var[kVarNormal + 1], var[kVarNormal + 2]);
      if (back_facing) n = -n;
      const glm::vec3 p(var[kVarPosition], var[kVarPosition + 1], var[kVarPosition + 2]);
      rgb = blinn_phong(glm::vec3(base), n, lighting.light_dir, lighting.to_eye(p));
      break;
    }
    case Shading::kPhong: {
      glm::vec3 n = safe_normalize(glm::vec3(var[kVarNormal], var[kVarNormal + 1], var[kVarNormal + 2]));
      if (back_facing) n = -n;
      const glm::vec3 p(var[kVarPosition], var[kVarPosition + 1], var[kVarPosition + 2]);
      rgb = phong(glm::vec3(base), n, lighting.light_dir, lighting.view_dir(p));
      break;
    }
    case Shading::kNormal: {
      const glm::vec3 n = safe_normalize(glm::vec3(var[kVarNormal], var[kVarNormal + 1], var[kVarNormal + 2]));
      out[0] = encode_unorm8(n.x * 0.5f + 0.5f);
      out[1] = encode_unorm8(n.y * 0.5f + 0.5f);
      out[2] = encode_unorm8(n.z * 0.5f + 0.5f);
      out[3] = 255;
      return;
    }
    case Shading::kDepth:  // written by a pass over the depth AOV after rasterization
    case Shading::kPbr:    // shade_material_pbr (material.h)
    case Shading::kNone:   // never shaded
      rgb = glm::vec3(0.0f);
      break;
  }
  out[0] = encode_srgb8(rgb.r);
  out[1] = encode_srgb8(rgb.g);
  out[2] = encode_srgb8(rgb.b);
  out[3] = 255;
}

}  // namespace catmull::detail
