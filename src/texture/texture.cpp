#include "catmull/texture.h"

#include <algorithm>
#include <cmath>

#include "texture/sampling.h"

namespace catmull {

// The largest texture halves down to 1 x 1 in exactly kMaxTextureLevels levels.
static_assert((1 << (kMaxTextureLevels - 1)) == kMaxTextureSide);

namespace {

// 8-bit sRGB code to linear [0, 1]: the IEC 61966-2-1 curve in double,
// rounded once to float (0 -> 0, 255 -> 1 exactly).
struct SrgbDecoder {
  float linear[256];
  SrgbDecoder() {
    for (int k = 0; k < 256; ++k) {
      const double e = double(k) / 255.0;
      linear[k] = float(e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
    }
  }
};

const SrgbDecoder& srgb_decoder() {
  static const SrgbDecoder decoder;  // thread-safe initialisation
  return decoder;
}

float unorm8(uint8_t code) { return float(code) / 255.0f; }

// Bilinear weights and wrapped texel indices along one axis of a level of
// `size` texels (GL_LINEAR): x = u * size - 0.5, i0 = floor(x), a = x - i0.
struct LinearTaps {
  int i0 = 0;
  int i1 = 0;
  float a = 0.0f;  // weight of i1
};

[[gnu::always_inline]] inline LinearTaps linear_taps(float u, int size, Wrap mode) {
  const float x = detail::reduce_coord(u, mode) * float(size) - 0.5f;  // |x| <= 2 * 16384
  const float fx = detail::floor_exact(x);
  const int i = int(fx);
  return {detail::wrap_texel(i, size, mode), detail::wrap_texel(i + 1, size, mode), x - fx};
}

int nearest_tap(float u, int size, Wrap mode) {
  const float x = detail::reduce_coord(u, mode) * float(size);
  return detail::wrap_texel(int(detail::floor_exact(x)), size, mode);
}

}  // namespace

std::shared_ptr<const Texture> make_texture(int width, int height, const uint8_t* rgba8,
                                            ColorSpace space) {
  if (rgba8 == nullptr || width <= 0 || height <= 0 || width > kMaxTextureSide ||
      height > kMaxTextureSide) {
    return nullptr;
  }
  std::shared_ptr<Texture> tex(new Texture());
  tex->space_ = space;

  // Level sizes (OpenGL: floor halving down to 1 x 1) and where each starts.
  size_t total = 0;
  int w = width;
  int h = height;
  int count = 0;
  for (;;) {
    tex->levels_[size_t(count)] = {w, h, total};
    total += size_t(w) * size_t(h);
    ++count;
    if (w == 1 && h == 1) break;
    w = std::max(1, w / 2);
    h = std::max(1, h / 2);
  }
  tex->level_count_ = count;
  tex->texels_.resize(total);

  // Level 0: decode.
  const float* srgb = srgb_decoder().linear;
  const size_t n0 = size_t(width) * size_t(height);
  for (size_t t = 0; t < n0; ++t) {
    const uint8_t* p = rgba8 + 4 * t;
    glm::vec4& out = tex->texels_[t];
    if (space == ColorSpace::kSrgb) {
      out = {srgb[p[0]], srgb[p[1]], srgb[p[2]], unorm8(p[3])};
    } else {
      out = {unorm8(p[0]), unorm8(p[1]), unorm8(p[2]), unorm8(p[3])};
    }
  }

  // Each further level: the separable box filter of the one above it
  // (detail::box_taps: 2 taps per even axis, 3 weighted taps per odd axis),
  // accumulated in double and rounded once to float.
  for (int l = 1; l < count; ++l) {
    const Texture::Level& src = tex->levels_[size_t(l - 1)];
    const Texture::Level& dst = tex->levels_[size_t(l)];
    for (int y = 0; y < dst.height; ++y) {
      const detail::BoxTaps ty = detail::box_taps(y, src.height);
      for (int x = 0; x < dst.width; ++x) {
        const detail::BoxTaps tx = detail::box_taps(x, src.width);
        glm::dvec4 sum(0.0);
        for (int b = 0; b < ty.count; ++b) {
          for (int a = 0; a < tx.count; ++a) {
            const glm::dvec4 v(tex->at(src, tx.first + a, ty.first + b));
            sum += v * (ty.weight[b] * tx.weight[a]);
          }
        }
        tex->texels_[dst.offset + size_t(y) * size_t(dst.width) + size_t(x)] = glm::vec4(sum);
      }
    }
  }
  return tex;
}

int Texture::width(int level) const {
  return level >= 0 && level < level_count_ ? levels_[size_t(level)].width : 0;
}

int Texture::height(int level) const {
  return level >= 0 && level < level_count_ ? levels_[size_t(level)].height : 0;
}

glm::vec4 Texture::texel(int level, int x, int y) const {
  const Level& l = levels_[size_t(std::clamp(level, 0, level_count_ - 1))];
  return at(l, std::clamp(x, 0, l.width - 1), std::clamp(y, 0, l.height - 1));
}

glm::vec4 Texture::nearest(const Level& level, glm::vec2 uv, const SamplerState& s) const {
  return at(level, nearest_tap(uv.x, level.width, s.wrap_u),
            nearest_tap(uv.y, level.height, s.wrap_v));
}

glm::vec4 Texture::bilinear(const Level& level, glm::vec2 uv, const SamplerState& s) const {
  const LinearTaps tu = linear_taps(uv.x, level.width, s.wrap_u);
  const LinearTaps tv = linear_taps(uv.y, level.height, s.wrap_v);
  const float au = 1.0f - tu.a;
  const glm::vec4 top = at(level, tu.i0, tv.i0) * au + at(level, tu.i1, tv.i0) * tu.a;
  const glm::vec4 bottom = at(level, tu.i0, tv.i1) * au + at(level, tu.i1, tv.i1) * tu.a;
  return top * (1.0f - tv.a) + bottom * tv.a;
}

glm::vec4 Texture::trilinear(glm::vec2 uv, float lambda, const SamplerState& s) const {
  // lambda in [0, levels - 1] (detail::select_lod).
  const float d = detail::floor_exact(lambda);
  const int level = int(d);
  const float f = lambda - d;
  const glm::vec4 fine = bilinear(levels_[size_t(level)], uv, s);
  if (f == 0.0f || level + 1 >= level_count_) return fine;
  const glm::vec4 coarse = bilinear(levels_[size_t(level + 1)], uv, s);
  return fine * (1.0f - f) + coarse * f;
}

glm::vec4 Texture::sample(glm::vec2 uv, glm::vec2 duv_dx, glm::vec2 duv_dy,
                          const SamplerState& s) const {
  switch (s.filter) {
    case TextureFilter::kNearest:
      return nearest(levels_[0], uv, s);
    case TextureFilter::kBilinear:
      return bilinear(levels_[0], uv, s);
    case TextureFilter::kTrilinear:
      break;
  }
  const detail::LodSelection lod = detail::select_lod(
      duv_dx, duv_dy, levels_[0].width, levels_[0].height, level_count_, s.max_anisotropy);
  if (lod.probes == 1) return trilinear(uv, lod.lambda, s);
  glm::vec4 sum(0.0f);
  for (int i = 1; i <= lod.probes; ++i) {
    const float t = float(i) / float(lod.probes + 1) - 0.5f;  // in (-1/2, 1/2)
    sum += trilinear(uv + lod.axis * t, lod.lambda, s);
  }
  return sum / float(lod.probes);
}

}  // namespace catmull
