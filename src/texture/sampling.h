// The arithmetic of texture sampling that does not need the texels: wrap
// modes, coordinate reduction, level-of-detail selection and the box-filter
// taps of the mip chain. Inline so that the texture kernels and the tests
// use exactly these functions (catmull/texture.h states the conventions).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

#include "catmull/texture.h"

namespace catmull::detail {

// floor(x), exactly, without a libm call (x86-64 without SSE4.1 has no
// rounding instruction): |x| >= 2^23 is already an integer (or inf / NaN)
// and is returned as it is.
inline float floor_exact(float x) {
  if (!(std::fabs(x) < 8388608.0f)) return x;
  const float t = float(int(x));  // truncation towards zero, exact here
  return t > x ? t - 1.0f : t;
}

// An integer texel coordinate wrapped onto [0, size) (OpenGL 4.5 table 8.20).
// size >= 1; i may be any int whose 2 * size multiple does not overflow.
inline int wrap_texel(int i, int size, Wrap mode) {
  if (i >= 0 && i < size) return i;  // every mode, and the common case
  switch (mode) {
    case Wrap::kRepeat: {
      const int r = i % size;
      return r < 0 ? r + size : r;
    }
    case Wrap::kClampToEdge:
      return i < 0 ? 0 : (i >= size ? size - 1 : i);
    case Wrap::kMirroredRepeat: {
      const int period = 2 * size;
      int r = i % period;
      if (r < 0) r += period;
      const int a = r - size;
      const int mirrored = a >= 0 ? a : -(1 + a);
      return (size - 1) - mirrored;
    }
  }
  return 0;
}

// A texture coordinate (uv units) moved by whole wrap periods into a small
// range that gives the same texels: repeat [0, 1], mirrored repeat [0, 2],
// clamp-to-edge [-1, 2]. The subtraction of a whole period is exact in
// float (except that a tiny negative u rounds up to the period itself, which
// wraps the same). NaN and infinities become 0. Keeps every later float ->
// int conversion far inside int range.
inline float reduce_coord(float u, Wrap mode) {
  float r = 0.0f;
  switch (mode) {
    case Wrap::kRepeat:
      r = u - floor_exact(u);
      break;
    case Wrap::kMirroredRepeat:
      r = u - 2.0f * floor_exact(u * 0.5f);
      break;
    case Wrap::kClampToEdge:
      r = u < -1.0f ? -1.0f : (u > 2.0f ? 2.0f : u);
      break;
  }
  return r >= -1.0f && r <= 2.0f ? r : 0.0f;  // false for NaN
}

// log2(x) for finite x > 0 (normal: x >= 2^-126), the same bits on every
// compiler, libm and SIMD target: only exactly-rounded IEEE operations (no
// fused multiply-add, no libm), in a fixed order, which the batch sampler
// (sample_batch.cpp, Log2Fixed) repeats lane by lane. x = 2^k * m with m in
// [sqrt(1/2), sqrt(2)) (integer arithmetic on the bits, as musl's logf);
// log2 m = 2 / ln 2 * atanh(s), s = (m - 1) / (m + 1) in [-0.172, 0.172],
// by its series to s^9 (truncation below 1e-9). m - 1 is exact (Sterbenz),
// so a power of two gives m = 1, s = 0 and exactly k. Error: within 1.1e-7
// of log2 m before k is added, then the one rounding of that sum: within
// 1.2e-7 + half an ulp of the result (under 1.1e-6 for x in [2^-8, 2^28],
// where lambda = 0.5 log2 x lives). Other inputs (zero, negative,
// subnormal, infinite, NaN) give values no caller relies on: select_lod
// passes x in (2^-8, 3e38].
inline float log2_fixed(float x) {
  constexpr uint32_t kSqrtHalfBits = 0x3F3504F3u;  // bits of 0.70710677f
  const uint32_t t = std::bit_cast<uint32_t>(x) - kSqrtHalfBits;
  const int32_t k = int32_t(t) >> 23;  // arithmetic shift (C++20): the exponent of m's binade
  const float m = std::bit_cast<float>((t & 0x007FFFFFu) + kSqrtHalfBits);
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float q = s2 * (0.33333334f + s2 * (0.2f + s2 * (0.14285715f + s2 * 0.11111111f)));
  const float ts = s * 2.8853900817779268f;  // 2 / ln 2
  return float(k) + (ts + ts * q);
}

// What the level-of-detail computation decides for one sample.
struct LodSelection {
  float lambda = 0.0f;      // in [0, levels - 1]; 0: magnified (level 0 bilinear)
  int probes = 1;           // anisotropic probes, 1: isotropic
  glm::vec2 axis{0.0f};     // uv step across the footprint's major axis (probes > 1)
};

// lambda clamped to [0, max_level]; NaN gives 0.
inline float clamp_lambda(float lambda, int max_level) {
  if (!(lambda > 0.0f)) return 0.0f;
  const float top = float(max_level);
  return lambda > top ? top : lambda;
}

// Squared length of a derivative in texels of level 0, summed x then y.
inline float footprint_length2(glm::vec2 duv, float width, float height) {
  const float x = duv.x * width;
  const float y = duv.y * height;
  return x * x + y * y;
}

// OpenGL 4.5 section 8.14.1 level of detail, plus EXT_texture_filter_anisotropic
// when max_anisotropy > 1. width, height: level 0 in texels; levels >= 1.
inline LodSelection select_lod(glm::vec2 duv_dx, glm::vec2 duv_dy, int width, int height,
                               int levels, int max_anisotropy) {
  const float px2 = footprint_length2(duv_dx, float(width), float(height));
  const float py2 = footprint_length2(duv_dy, float(width), float(height));
  const bool x_major = !(py2 > px2);  // ties and NaN: x
  const float major2 = x_major ? px2 : py2;
  const float minor2 = x_major ? py2 : px2;
  LodSelection sel;
  sel.axis = x_major ? duv_dx : duv_dy;
  if (!(major2 > 1.0f)) return sel;  // magnified (rho <= 1), or NaN
  const int max_level = levels - 1;
  if (!(major2 <= 3.0e38f)) {  // infinite footprint: the last level, one probe
    sel.lambda = float(max_level);
    return sel;
  }
  int n = 1;
  const int max_n = std::clamp(max_anisotropy, 1, kMaxAnisotropy);
  if (max_n > 1) {
    // ratio2 = (Pmax / Pmin)^2 >= 1; infinite when Pmin = 0, NaN when Pmin is.
    const float ratio2 = major2 / minor2;
    if (!(ratio2 < float(max_n * max_n))) {
      n = max_n;
    } else {
      n = std::min(max_n, int(std::ceil(std::sqrt(ratio2))));
    }
  }
  // lambda = log2(Pmax / N) = 0.5 log2(Pmax^2 / N^2): exact for powers of two
  // (log2_fixed, not std::log2, so that the SIMD batch sampler matches it).
  sel.lambda = clamp_lambda(0.5f * log2_fixed(major2 / float(n * n)), max_level);
  sel.probes = n;
  return sel;
}

// One axis of the box filter from a level of `src` texels to the next,
// floor(src / 2) texels (at least 1): the taps of destination texel i and
// their weights, which are the exact coverage of the destination texel's
// footprint [i * src / dst, (i + 1) * src / dst) over the source texels.
// - even src: texels 2i, 2i + 1, weights 1/2, 1/2;
// - odd src = 2 dst + 1: texels 2i, 2i + 1, 2i + 2, weights
//   (dst - i) / src, dst / src, (i + 1) / src (3 taps);
// - src = 1: texel 0, weight 1.
struct BoxTaps {
  int first = 0;
  int count = 1;
  double weight[3] = {1.0, 0.0, 0.0};
};

inline BoxTaps box_taps(int i, int src) {
  BoxTaps t;
  if (src == 1) return t;
  t.first = 2 * i;
  if (src % 2 == 0) {
    t.count = 2;
    t.weight[0] = 0.5;
    t.weight[1] = 0.5;
    return t;
  }
  const int dst = src / 2;
  t.count = 3;
  t.weight[0] = double(dst - i) / double(src);
  t.weight[1] = double(dst) / double(src);
  t.weight[2] = double(i + 1) / double(src);
  return t;
}

}  // namespace catmull::detail
