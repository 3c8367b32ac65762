// catmull/texture.h: textures, decoded once to linear RGBA with their mip
// chain, and sampled with nearest, bilinear, trilinear or anisotropic
// filtering, following OpenGL 4.5 section 8.14 (and
// EXT_texture_filter_anisotropic).
//
// Texel space:
// - Level 0 is the image as given; level L + 1 has width
//   max(1, floor(width(L) / 2)) and height max(1, floor(height(L) / 2)) (the
//   OpenGL sizes), down to 1 x 1: levels() = 1 + floor(log2(max(w, h))).
// - Texel (x, y) of a level: x in [0, width), y in [0, height). Row y = 0 is
//   the first row of the image data (the top row of a PNG).
// - uv (0, 0) is the top-left corner of texel (0, 0) and uv (1, 1) the
//   bottom-right corner of the last texel, on every level (glTF; OpenGL with
//   the image uploaded first row first). Texel (i, j) of a w x h level has its
//   centre at uv ((i + 0.5) / w, (j + 0.5) / h).
//
// Values: every texel is linear float RGBA. kSrgb textures have RGB decoded
// from sRGB on load (IEC 61966-2-1, in double, rounded once to float); alpha
// is always linear (code / 255). kLinear textures are code / 255 in all four
// channels. Mip levels are box-filtered in linear space, with straight
// (not premultiplied) alpha, as glGenerateMipmap does (hazard: the RGB of
// fully transparent texels bleeds into the coarser levels). Odd sides use
// the exact area weights of a 3-texel footprint (see src/texture/sampling.h,
// box_taps): 5 -> 2 weighs texels 0, 1, 2 by 0.4, 0.4, 0.2.
//
// A Texture is immutable once made and may be sampled from any number of
// threads at once. sample() allocates nothing, takes no lock, and gives the
// same bits for the same inputs on every thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/memory.h"

namespace catmull {

enum class ColorSpace { kSrgb, kLinear };

// Per axis, exactly as OpenGL 4.5 table 8.20 applies them to integer texel
// coordinates i of a level of `size` texels:
// - kRepeat: i mod size.
// - kClampToEdge: clamp(i, 0, size - 1) (the border colour is never used).
// - kMirroredRepeat: (size - 1) - mirror((i mod 2 size) - size), with
//   mirror(a) = a >= 0 ? a : -(1 + a): the image, then its mirror image, so
//   the edge texel appears twice in a row at every mirror line (u = 1 is
//   texel size - 1 alone, not a mix with texel 0).
enum class Wrap { kRepeat, kClampToEdge, kMirroredRepeat };

// - kNearest: GL_NEAREST on level 0 (no mipmaps, derivatives unused): the
//   texel containing uv, i = wrap(floor(u * width)).
// - kBilinear: GL_LINEAR on level 0 (no mipmaps, derivatives unused).
// - kTrilinear: GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR when magnified; with
//   max_anisotropy > 1, anisotropic probes of it (see Texture::sample).
enum class TextureFilter { kNearest, kBilinear, kTrilinear };

struct SamplerState {
  Wrap wrap_u = Wrap::kRepeat;
  Wrap wrap_v = Wrap::kRepeat;
  TextureFilter filter = TextureFilter::kTrilinear;
  // 1: isotropic. Used by kTrilinear only; clamped to [1, kMaxAnisotropy].
  int max_anisotropy = 1;
};

// Largest accepted texture side, in texels (levels: at most 15).
inline constexpr int kMaxTextureSide = 16384;
inline constexpr int kMaxTextureLevels = 15;
// Largest number of anisotropic probes (GL_MAX_TEXTURE_MAX_ANISOTROPY of
// common hardware).
inline constexpr int kMaxAnisotropy = 16;

class Texture;

namespace detail {
struct TextureAccess;  // the batch sampler's view of the levels (src/texture/sample_batch.cpp)
}  // namespace detail

// Decodes `rgba8` (width * height texels, 4 bytes each, rows top to bottom,
// no row padding) to linear float RGBA and builds the whole mip chain. Only
// RGB follow `space`; alpha is linear. Returns nullptr for width or height
// <= 0 or > kMaxTextureSide, or null data. Memory: about 21.3 bytes per
// texel of level 0 (16 bytes, plus a third for the chain); a 16384^2 texture
// needs ~5.7 GB, and std::bad_alloc is what happens when that is not there.
std::shared_ptr<const Texture> make_texture(int width, int height, const uint8_t* rgba8,
                                            ColorSpace space);

class Texture {
 public:
  Texture(const Texture&) = delete;
  Texture& operator=(const Texture&) = delete;

  int levels() const { return level_count_; }
  // Size of a level in texels; 0 for a level outside [0, levels()).
  int width(int level = 0) const;
  int height(int level = 0) const;
  ColorSpace color_space() const { return space_; }

  // Linear RGBA of one texel. level, x and y are clamped to the valid range
  // (no wrapping).
  glm::vec4 texel(int level, int x, int y) const;

  // Filtered linear RGBA at `uv`. duv_dx, duv_dy: the change of uv from one
  // pixel to the next in window x and y (the pipeline takes the differences
  // across its 2x2 quads); they pick the level of detail and are unused by
  // kNearest and kBilinear.
  //
  // Level of detail (OpenGL 4.5 section 8.14.1, no bias, no LOD clamps):
  //   Px = |duv_dx * (width(0), height(0))|, Py likewise (texels of level 0
  //   per pixel), rho = max(Px, Py), lambda = log2(rho), computed as
  //   0.5 * log2(max(Px^2, Py^2)) so that powers of two are exact, then
  //   clamped to [0, levels() - 1]. log2 is a fixed float polynomial
  //   (detail::log2_fixed in src/texture/sampling.h, within 1.2e-7 plus
  //   half an ulp of the true value), not libm's, so that the SIMD batch
  //   sampler gives the same bits. lambda = 0 (magnification, rho <= 1) is
  //   GL_LINEAR on level 0. Otherwise with d = floor(lambda), f = lambda - d:
  //   (1 - f) * bilinear(level d) + f * bilinear(level d + 1); level d + 1 is
  //   not read when f = 0.
  // Anisotropy (kTrilinear with max_anisotropy > 1, when rho > 1): with
  //   Pmax, Pmin the larger and smaller of Px, Py and `axis` the derivative
  //   of the larger (duv_dx on ties), N = min(ceil(Pmax / Pmin),
  //   max_anisotropy) and lambda = log2(Pmax / N) clamped as above; the
  //   result is the mean of N trilinear probes at uv + axis * (i / (N + 1) -
  //   1/2), i = 1..N (the extension's formula). N = 1 is exactly the
  //   isotropic result.
  //
  // Bilinear on a level of size w x h (GL_LINEAR): x = u * w - 0.5,
  // i0 = floor(x), a = x - i0, texels wrap(i0) and wrap(i0 + 1) weighted
  // 1 - a and a, likewise in v; rows are mixed first, then the two rows.
  //
  // Hazards: u and v are first reduced by whole wrap periods (repeat: to
  // [0, 1), mirrored repeat: to [0, 2), exact in float), clamp-to-edge
  // coordinates to [-1, 2]. NaN coordinates sample as 0; infinite ones as 0
  // under the repeating modes, as the edge under clamp-to-edge.
  // Far outside [0, 1] a float uv itself carries few fractional bits (at
  // |u| = 1024 its step is 2^-13, a quarter texel of a 2048-texel level).
  // NaN or infinite derivatives select level 0 (NaN) or the last level (inf).
  glm::vec4 sample(glm::vec2 uv, glm::vec2 duv_dx, glm::vec2 duv_dy,
                   const SamplerState& s) const;

 private:
  struct Level {
    int width = 0;
    int height = 0;
    size_t offset = 0;  // index of texel (0, 0) in texels_
  };

  Texture() = default;
  friend struct detail::TextureAccess;
  friend std::shared_ptr<const Texture> make_texture(int width, int height, const uint8_t* rgba8,
                                                     ColorSpace space);

  // Unchecked: x, y inside the level.
  const glm::vec4& at(const Level& level, int x, int y) const {
    return texels_[level.offset + size_t(y) * size_t(level.width) + size_t(x)];
  }
  glm::vec4 nearest(const Level& level, glm::vec2 uv, const SamplerState& s) const;
  glm::vec4 bilinear(const Level& level, glm::vec2 uv, const SamplerState& s) const;
  glm::vec4 trilinear(glm::vec2 uv, float lambda, const SamplerState& s) const;

  std::array<Level, kMaxTextureLevels> levels_{};
  int level_count_ = 0;
  ColorSpace space_ = ColorSpace::kLinear;
  // Every level, level 0 first, rows top to bottom; a large texture on
  // huge pages (catmull/memory.h): sampling reads it out of order.
  TargetVector<glm::vec4> texels_;
};

}  // namespace catmull
