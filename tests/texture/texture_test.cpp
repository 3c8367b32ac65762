// Textures against hand-computed values: decoding, the mip chain and its box
// filter, bilinear weights, OpenGL wrap modes, level-of-detail selection,
// trilinear and anisotropic filtering (catmull/texture.h gives the rules).
//
// Tolerances: results that are a single texel (weight exactly 1) or a mix
// with dyadic weights of dyadic values are compared for equality; mixes with
// weights such as 0.3 (not exact in float) allow 1e-6, a few float ulps of
// values in [0, 1].
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <thread>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/texture.h"
#include "texture/sampling.h"

namespace catmull {
namespace {

constexpr float kMixTolerance = 1e-6f;

// RGBA8 of a w x h image; texel(x, y) gives the four codes.
std::vector<uint8_t> image(int w, int h, const std::function<glm::u8vec4(int, int)>& texel) {
  std::vector<uint8_t> data(size_t(w) * size_t(h) * 4);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const glm::u8vec4 c = texel(x, y);
      uint8_t* p = &data[(size_t(y) * size_t(w) + size_t(x)) * 4];
      p[0] = c.r;
      p[1] = c.g;
      p[2] = c.b;
      p[3] = c.a;
    }
  }
  return data;
}

std::shared_ptr<const Texture> linear_texture(int w, int h,
                                              const std::function<glm::u8vec4(int, int)>& texel) {
  const std::vector<uint8_t> data = image(w, h, texel);
  return make_texture(w, h, data.data(), ColorSpace::kLinear);
}

// A grey code in RGB, opaque.
glm::u8vec4 grey(int code) { return glm::u8vec4(uint8_t(code), uint8_t(code), uint8_t(code), 255); }

SamplerState sampler(TextureFilter filter, Wrap wrap_u = Wrap::kRepeat,
                     Wrap wrap_v = Wrap::kRepeat, int max_anisotropy = 1) {
  SamplerState s;
  s.filter = filter;
  s.wrap_u = wrap_u;
  s.wrap_v = wrap_v;
  s.max_anisotropy = max_anisotropy;
  return s;
}

void expect_vec_eq(const glm::vec4& a, const glm::vec4& b) {
  for (int c = 0; c < 4; ++c) EXPECT_EQ(a[c], b[c]) << "channel " << c;
}

const glm::vec2 kNoDerivative(0.0f);

// ---- decoding -------------------------------------------------------------

TEST(TextureDecode, SrgbCurveOnRgbLinearAlpha) {
  const std::vector<uint8_t> data = {0, 255, 128, 128,   255, 0, 0, 0};
  const auto tex = make_texture(2, 1, data.data(), ColorSpace::kSrgb);
  ASSERT_NE(tex, nullptr);
  EXPECT_EQ(tex->color_space(), ColorSpace::kSrgb);
  const glm::vec4 t0 = tex->texel(0, 0, 0);
  EXPECT_EQ(t0.r, 0.0f);
  EXPECT_EQ(t0.g, 1.0f);
  // ((128/255 + 0.055) / 1.055)^2.4 = 0.2158605
  EXPECT_NEAR(t0.b, 0.21586f, 1e-5f);
  EXPECT_FLOAT_EQ(t0.a, 128.0f / 255.0f);  // alpha is not decoded
  const glm::vec4 t1 = tex->texel(0, 1, 0);
  EXPECT_EQ(t1.r, 1.0f);
  EXPECT_EQ(t1.a, 0.0f);
  // Below the linear-segment threshold: code 10 -> (10/255) / 12.92.
  const std::vector<uint8_t> low = {10, 10, 10, 10};
  const auto tex_low = make_texture(1, 1, low.data(), ColorSpace::kSrgb);
  EXPECT_FLOAT_EQ(tex_low->texel(0, 0, 0).r, float(10.0 / 255.0 / 12.92));
}

TEST(TextureDecode, LinearIsCodeOver255) {
  const std::vector<uint8_t> data = {0, 128, 255, 51};
  const auto tex = make_texture(1, 1, data.data(), ColorSpace::kLinear);
  ASSERT_NE(tex, nullptr);
  const glm::vec4 t = tex->texel(0, 0, 0);
  EXPECT_EQ(t.r, 0.0f);
  EXPECT_FLOAT_EQ(t.g, 128.0f / 255.0f);
  EXPECT_EQ(t.b, 1.0f);
  EXPECT_FLOAT_EQ(t.a, 0.2f);
}

// ---- the mip chain --------------------------------------------------------

TEST(TextureMips, ChainSizesFollowOpenGlFloorHalving) {
  const auto t53 = linear_texture(5, 3, [](int, int) { return grey(0); });
  ASSERT_NE(t53, nullptr);
  ASSERT_EQ(t53->levels(), 3);
  EXPECT_EQ(t53->width(0), 5);
  EXPECT_EQ(t53->height(0), 3);
  EXPECT_EQ(t53->width(1), 2);
  EXPECT_EQ(t53->height(1), 1);
  EXPECT_EQ(t53->width(2), 1);
  EXPECT_EQ(t53->height(2), 1);
  EXPECT_EQ(t53->width(3), 0);  // outside the chain
  EXPECT_EQ(t53->height(-1), 0);

  const auto t71 = linear_texture(7, 1, [](int, int) { return grey(0); });
  ASSERT_EQ(t71->levels(), 3);  // 7, 3, 1
  EXPECT_EQ(t71->width(1), 3);

  EXPECT_EQ(linear_texture(1, 1, [](int, int) { return grey(0); })->levels(), 1);
  EXPECT_EQ(linear_texture(8, 8, [](int, int) { return grey(0); })->levels(), 4);
  const auto t1x9 = linear_texture(1, 9, [](int, int) { return grey(0); });
  ASSERT_EQ(t1x9->levels(), 4);  // 1x9, 1x4, 1x2, 1x1
  EXPECT_EQ(t1x9->height(1), 4);
  EXPECT_EQ(t1x9->width(3), 1);
  EXPECT_EQ(t1x9->height(3), 1);
  const auto wide = linear_texture(kMaxTextureSide, 1, [](int, int) { return grey(0); });
  ASSERT_NE(wide, nullptr);
  EXPECT_EQ(wide->levels(), kMaxTextureLevels);
}

TEST(TextureMips, TwoByTwoAveragesExactly) {
  const glm::u8vec4 codes[4] = {{255, 0, 10, 255}, {0, 255, 20, 0}, {51, 102, 30, 128}, {7, 3, 40, 64}};
  const auto tex = linear_texture(2, 2, [&](int x, int y) { return codes[y * 2 + x]; });
  ASSERT_EQ(tex->levels(), 2);
  const glm::vec4 mip = tex->texel(1, 0, 0);
  for (int c = 0; c < 4; ++c) {
    double sum = 0.0;
    for (int i = 0; i < 4; ++i) sum += double(float(codes[i][c]) / 255.0f);
    EXPECT_EQ(mip[c], float(sum / 4.0)) << "channel " << c;
  }
}

TEST(TextureMips, BoxFilterIsInLinearSpace) {
  // Two white and two black sRGB texels average to linear 0.5 (encoded ~188),
  // not to encoded 128 (linear 0.216).
  const std::vector<uint8_t> data = {255, 255, 255, 255, 0, 0, 0, 255,
                                     0,   0,   0,   255, 255, 255, 255, 255};
  const auto tex = make_texture(2, 2, data.data(), ColorSpace::kSrgb);
  expect_vec_eq(tex->texel(1, 0, 0), glm::vec4(0.5f, 0.5f, 0.5f, 1.0f));
}

TEST(TextureMips, OddSizesUseThreeTapCoverageWeights) {
  // 3 -> 1: weights 1/3 each.
  const auto t3 = linear_texture(3, 1, [](int x, int) { return grey(x == 0 ? 255 : (x == 2 ? 51 : 0)); });
  EXPECT_FLOAT_EQ(t3->texel(1, 0, 0).r, 0.4f);  // (1 + 0 + 0.2) / 3
  // 5 -> 2: destination 0 covers source [0, 2.5): weights 0.4, 0.4, 0.2 on
  // texels 0, 1, 2; destination 1 covers [2.5, 5): 0.2, 0.4, 0.4 on 2, 3, 4.
  const auto t5 = linear_texture(5, 1, [](int x, int) { return grey(x == 0 ? 255 : (x == 2 ? 255 : 0)); });
  ASSERT_EQ(t5->width(1), 2);
  EXPECT_FLOAT_EQ(t5->texel(1, 0, 0).r, 0.6f);  // 0.4 * 1 + 0.2 * 1
  EXPECT_FLOAT_EQ(t5->texel(1, 1, 0).r, 0.2f);  // 0.2 * 1
  // Level 2 (1 texel) keeps the mean of level 0: 2/5.
  EXPECT_FLOAT_EQ(t5->texel(2, 0, 0).r, 0.4f);
  // 5x3 -> 2x1 in both axes: a single white texel at the centre (2, 1)
  // reaches both destinations with weight (1/5) * (1/3).
  const auto t53 = linear_texture(5, 3, [](int x, int y) { return grey(x == 2 && y == 1 ? 255 : 0); });
  EXPECT_FLOAT_EQ(t53->texel(1, 0, 0).r, 1.0f / 15.0f);
  EXPECT_FLOAT_EQ(t53->texel(1, 1, 0).r, 1.0f / 15.0f);
  EXPECT_FLOAT_EQ(t53->texel(2, 0, 0).r, 1.0f / 15.0f);  // the mean of level 0
  EXPECT_EQ(t53->texel(1, 0, 0).a, 1.0f);
}

TEST(TextureMips, BoxTapsCoverEachSourceTexelEqually) {
  // Summed over the destinations, every source texel gets weight dst / src:
  // the filter is the exact area average.
  for (int src = 1; src <= 17; ++src) {
    const int dst = std::max(1, src / 2);
    std::vector<double> coverage(size_t(src), 0.0);
    for (int i = 0; i < dst; ++i) {
      const detail::BoxTaps t = detail::box_taps(i, src);
      double sum = 0.0;
      for (int k = 0; k < t.count; ++k) {
        coverage[size_t(t.first + k)] += t.weight[k];
        sum += t.weight[k];
      }
      EXPECT_NEAR(sum, 1.0, 1e-15) << "src " << src << " dst texel " << i;
    }
    for (int k = 0; k < src; ++k) {
      EXPECT_NEAR(coverage[size_t(k)], double(dst) / double(src), 1e-15) << "src " << src;
    }
  }
}

TEST(TextureMips, TexelClampsItsArguments) {
  const auto tex = linear_texture(4, 2, [](int x, int y) { return grey(x * 10 + y); });
  expect_vec_eq(tex->texel(0, -3, 9), tex->texel(0, 0, 1));
  expect_vec_eq(tex->texel(99, 5, 5), tex->texel(2, 0, 0));
  expect_vec_eq(tex->texel(-1, 3, 0), tex->texel(0, 3, 0));
}

// ---- bilinear -------------------------------------------------------------

TEST(TextureBilinear, CentreOfTwoByTwoIsTheAverage) {
  const glm::u8vec4 codes[4] = {{255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}, {255, 255, 255, 0}};
  const auto tex = linear_texture(2, 2, [&](int x, int y) { return codes[y * 2 + x]; });
  const SamplerState s = sampler(TextureFilter::kBilinear);
  expect_vec_eq(tex->sample({0.5f, 0.5f}, kNoDerivative, kNoDerivative, s),
                glm::vec4(0.5f, 0.5f, 0.5f, 0.75f));
  // At a texel centre the weight is exactly 1 on that texel.
  expect_vec_eq(tex->sample({0.25f, 0.75f}, kNoDerivative, kNoDerivative, s), tex->texel(0, 0, 1));
  expect_vec_eq(tex->sample({0.75f, 0.25f}, kNoDerivative, kNoDerivative, s), tex->texel(0, 1, 0));
}

TEST(TextureBilinear, WeightsAlongARow) {
  // 4x1: texel centres at u = 0.125, 0.375, 0.625, 0.875.
  const int codes[4] = {0, 255, 51, 102};
  const auto tex = linear_texture(4, 1, [&](int x, int) { return grey(codes[x]); });
  const SamplerState s = sampler(TextureFilter::kBilinear);
  auto r = [&](float u) { return tex->sample({u, 0.5f}, kNoDerivative, kNoDerivative, s).r; };
  EXPECT_EQ(r(0.375f), 1.0f);                           // texel 1's centre: x = 1.0
  EXPECT_NEAR(r(0.3f), 0.3f * 0.0f + 0.7f * 1.0f, kMixTolerance);  // x = 0.7
  EXPECT_EQ(r(0.4375f), 0.75f * 1.0f + 0.25f * 0.2f);    // x = 1.25
  EXPECT_EQ(r(0.5f), 0.5f * 1.0f + 0.5f * 0.2f);         // between texels 1 and 2
  // Left of texel 0's centre the repeat wrap mixes in texel 3: x = -0.3.
  EXPECT_NEAR(r(0.05f), 0.3f * 0.4f + 0.7f * 0.0f, kMixTolerance);
  // One row: v anywhere reads it (the row mixed with itself, weights 0.6
  // and 0.4, which need not sum to exactly 1 in float).
  EXPECT_FLOAT_EQ(tex->sample({0.375f, 0.9f}, kNoDerivative, kNoDerivative, s).r, 1.0f);
}

TEST(TextureBilinear, IgnoresDerivatives) {
  const auto tex = linear_texture(8, 8, [](int x, int y) { return grey((x + y) % 2 ? 255 : 0); });
  const SamplerState s = sampler(TextureFilter::kBilinear);
  const glm::vec2 uv(3.5f / 8.0f, 0.5f / 8.0f);
  expect_vec_eq(tex->sample(uv, {1.0f, 0.0f}, {0.0f, 1.0f}, s), tex->texel(0, 3, 0));
}

// ---- nearest --------------------------------------------------------------

TEST(TextureNearest, TexelContainingUvOnLevelZero) {
  const int codes[4] = {0, 255, 51, 102};
  const auto tex = linear_texture(4, 1, [&](int x, int) { return grey(codes[x]); });
  const SamplerState s = sampler(TextureFilter::kNearest);
  auto r = [&](float u, glm::vec2 d) { return tex->sample({u, 0.5f}, d, d, s).r; };
  EXPECT_EQ(r(0.3f, kNoDerivative), 1.0f);          // floor(1.2) = 1
  EXPECT_EQ(r(0.49f, kNoDerivative), 1.0f);
  EXPECT_EQ(r(0.5f, kNoDerivative), 0.2f);          // floor(2.0) = 2: [i, i+1) per texel
  EXPECT_EQ(r(0.3f, {10.0f, 10.0f}), 1.0f);         // no mipmaps whatever the footprint
  EXPECT_EQ(r(0.99f, kNoDerivative), 0.4f);
}

// ---- wrap modes -----------------------------------------------------------

TEST(TextureWrap, IntegerTexelRulesOfOpenGl) {
  // size 4, i = -8 .. 8.
  const int repeat[17] = {0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0};
  const int clamp[17] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3};
  // The mirror image repeats the edge texel: ... 1 0 | 0 1 2 3 | 3 2 1 0 | 0 ...
  const int mirror[17] = {0, 1, 2, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0};
  for (int k = 0; k < 17; ++k) {
    const int i = k - 8;
    EXPECT_EQ(detail::wrap_texel(i, 4, Wrap::kRepeat), repeat[k]) << i;
    EXPECT_EQ(detail::wrap_texel(i, 4, Wrap::kClampToEdge), clamp[k]) << i;
    EXPECT_EQ(detail::wrap_texel(i, 4, Wrap::kMirroredRepeat), mirror[k]) << i;
  }
  for (int i = -3; i <= 3; ++i) {
    EXPECT_EQ(detail::wrap_texel(i, 1, Wrap::kRepeat), 0);
    EXPECT_EQ(detail::wrap_texel(i, 1, Wrap::kMirroredRepeat), 0);
  }
}

TEST(TextureWrap, FloorAndCoordinateReduction) {
  for (float x : {-2.7f, -1.0f, -0.5f, -0.0f, 0.0f, 0.25f, 2.7f, 8388607.5f, -8388607.5f, 1e10f, -1e10f}) {
    EXPECT_EQ(detail::floor_exact(x), std::floor(x)) << x;
  }
  EXPECT_TRUE(std::isnan(detail::floor_exact(std::nanf(""))));
  EXPECT_EQ(detail::reduce_coord(-0.25f, Wrap::kRepeat), 0.75f);
  EXPECT_EQ(detail::reduce_coord(5.5f, Wrap::kRepeat), 0.5f);
  EXPECT_EQ(detail::reduce_coord(-0.25f, Wrap::kMirroredRepeat), 1.75f);
  EXPECT_EQ(detail::reduce_coord(5.5f, Wrap::kMirroredRepeat), 1.5f);
  EXPECT_EQ(detail::reduce_coord(1e20f, Wrap::kMirroredRepeat), 0.0f);
  EXPECT_EQ(detail::reduce_coord(-7.0f, Wrap::kClampToEdge), -1.0f);
  EXPECT_EQ(detail::reduce_coord(0.3f, Wrap::kClampToEdge), 0.3f);
  EXPECT_EQ(detail::reduce_coord(INFINITY, Wrap::kRepeat), 0.0f);
}

class TextureWrapSampling : public ::testing::Test {
 protected:
  void SetUp() override {
    const int codes[4] = {0, 255, 51, 102};  // 0, 1, 0.2, 0.4
    tex_ = linear_texture(4, 1, [&](int x, int) { return grey(codes[x]); });
  }
  float r(float u, Wrap wrap, TextureFilter filter = TextureFilter::kBilinear) const {
    return tex_->sample({u, 0.5f}, kNoDerivative, kNoDerivative, sampler(filter, wrap)).r;
  }
  std::shared_ptr<const Texture> tex_;
};

TEST_F(TextureWrapSampling, Repeat) {
  for (TextureFilter f : {TextureFilter::kNearest, TextureFilter::kBilinear}) {
    EXPECT_EQ(r(1.25f, Wrap::kRepeat, f), r(0.25f, Wrap::kRepeat, f));
    EXPECT_EQ(r(-0.75f, Wrap::kRepeat, f), r(0.25f, Wrap::kRepeat, f));
    EXPECT_EQ(r(7.375f, Wrap::kRepeat, f), r(0.375f, Wrap::kRepeat, f));
  }
  EXPECT_EQ(r(1.0f, Wrap::kRepeat), 0.5f * 0.4f + 0.5f * 0.0f);  // texels 3 and 0
  EXPECT_EQ(r(1.0f, Wrap::kRepeat, TextureFilter::kNearest), 0.0f);
}

TEST_F(TextureWrapSampling, ClampToEdge) {
  EXPECT_EQ(r(1.25f, Wrap::kClampToEdge), 0.4f);
  EXPECT_EQ(r(1.0f, Wrap::kClampToEdge), 0.4f);
  EXPECT_FLOAT_EQ(r(0.9f, Wrap::kClampToEdge), 0.4f);  // past the last centre: texel 3 twice
  EXPECT_EQ(r(-3.0f, Wrap::kClampToEdge), 0.0f);
  EXPECT_EQ(r(0.05f, Wrap::kClampToEdge), 0.0f);
  EXPECT_EQ(r(1e30f, Wrap::kClampToEdge, TextureFilter::kNearest), 0.4f);
}

TEST_F(TextureWrapSampling, MirroredRepeat) {
  // Bilinear at texel boundaries (weights 1/2, exact).
  EXPECT_EQ(r(1.25f, Wrap::kMirroredRepeat), r(0.75f, Wrap::kMirroredRepeat));
  EXPECT_EQ(r(-0.25f, Wrap::kMirroredRepeat), r(0.25f, Wrap::kMirroredRepeat));
  EXPECT_EQ(r(2.25f, Wrap::kMirroredRepeat), r(0.25f, Wrap::kMirroredRepeat));
  // Nearest away from texel boundaries (on a boundary the mirror image
  // closes the texel on the other side: u = 1.25 is texel 2, u = 0.75 texel 3).
  const TextureFilter nearest = TextureFilter::kNearest;
  EXPECT_EQ(r(1.3f, Wrap::kMirroredRepeat, nearest), r(0.7f, Wrap::kMirroredRepeat, nearest));
  EXPECT_EQ(r(-0.3f, Wrap::kMirroredRepeat, nearest), r(0.3f, Wrap::kMirroredRepeat, nearest));
  EXPECT_EQ(r(2.3f, Wrap::kMirroredRepeat, nearest), r(0.3f, Wrap::kMirroredRepeat, nearest));
  EXPECT_EQ(r(1.25f, Wrap::kMirroredRepeat, nearest), 0.2f);
  EXPECT_EQ(r(0.75f, Wrap::kMirroredRepeat, nearest), 0.4f);
  EXPECT_NEAR(r(1.2f, Wrap::kMirroredRepeat), r(0.8f, Wrap::kMirroredRepeat), kMixTolerance);
  EXPECT_EQ(r(1.2f, Wrap::kMirroredRepeat, TextureFilter::kNearest), 0.4f);  // 0.8: texel 3
  EXPECT_EQ(r(1.3f, Wrap::kMirroredRepeat, TextureFilter::kNearest), 0.2f);  // 0.7: texel 2
  // The edge texel rule: at the mirror lines u = 1 and u = 0 (and 2) the two
  // bilinear taps are the same edge texel, so the result is that texel alone.
  EXPECT_EQ(r(1.0f, Wrap::kMirroredRepeat), 0.4f);
  EXPECT_EQ(r(0.0f, Wrap::kMirroredRepeat), 0.0f);
  EXPECT_EQ(r(2.0f, Wrap::kMirroredRepeat), 0.0f);
  EXPECT_EQ(r(1.0f, Wrap::kMirroredRepeat, TextureFilter::kNearest), 0.4f);  // i = 4 -> 3
}

TEST(TextureWrap, PerAxisAndNonFiniteCoordinates) {
  const auto tex = linear_texture(2, 2, [](int x, int y) { return grey(y * 200 + x * 50); });
  SamplerState s = sampler(TextureFilter::kBilinear, Wrap::kRepeat, Wrap::kClampToEdge);
  // u = 1.25 repeats to texel 0's centre, v = 1.25 clamps to row 1.
  expect_vec_eq(tex->sample({1.25f, 1.25f}, kNoDerivative, kNoDerivative, s), tex->texel(0, 0, 1));
  // NaN coordinates are read as 0, infinite ones as 0 under the repeating
  // modes and as the edge under clamp-to-edge: deterministic, no UB.
  const float nan = std::nanf("");
  const float inf = INFINITY;
  for (Wrap w : {Wrap::kRepeat, Wrap::kClampToEdge, Wrap::kMirroredRepeat}) {
    s = sampler(TextureFilter::kTrilinear, w, w, 4);
    const glm::vec4 at_zero = tex->sample({0.0f, 0.0f}, kNoDerivative, kNoDerivative, s);
    expect_vec_eq(tex->sample({nan, nan}, kNoDerivative, kNoDerivative, s), at_zero);
    const glm::vec2 inf_equivalent = w == Wrap::kClampToEdge ? glm::vec2(2.0f, -1.0f) : glm::vec2(0.0f);
    expect_vec_eq(tex->sample({inf, -inf}, kNoDerivative, kNoDerivative, s),
                  tex->sample(inf_equivalent, kNoDerivative, kNoDerivative, s));
    const glm::vec4 v = tex->sample({0.3f, 0.6f}, {nan, 0.0f}, {inf, inf}, s);
    for (int c = 0; c < 4; ++c) EXPECT_TRUE(std::isfinite(v[c]));
  }
}

// ---- level of detail and trilinear ----------------------------------------

TEST(TextureLod, LambdaIsLog2OfTheLongerFootprint) {
  const int levels = 7;  // 64 x 64
  auto lambda = [&](glm::vec2 dx, glm::vec2 dy) {
    return detail::select_lod(dx, dy, 64, 64, levels, 1).lambda;
  };
  const float t = 1.0f / 64.0f;  // one texel in uv
  EXPECT_EQ(lambda({1 * t, 0}, {0, 1 * t}), 0.0f);
  EXPECT_EQ(lambda({2 * t, 0}, {0, 2 * t}), 1.0f);
  EXPECT_EQ(lambda({4 * t, 0}, {0, 4 * t}), 2.0f);
  EXPECT_EQ(lambda({8 * t, 0}, {0, 8 * t}), 3.0f);
  EXPECT_EQ(lambda({0, 8 * t}, {1 * t, 0}), 3.0f);       // max of the two
  EXPECT_EQ(lambda({1 * t, 0}, {8 * t, 0}), 3.0f);
  EXPECT_EQ(lambda({2 * t, 2 * t}, {-2 * t, 2 * t}), 1.5f);  // rho = 2 sqrt 2
  EXPECT_EQ(lambda({0.5f * t, 0}, {0, 0.5f * t}), 0.0f);  // magnified: clamped to 0
  EXPECT_EQ(lambda({0, 0}, {0, 0}), 0.0f);
  EXPECT_EQ(lambda({1000 * t, 0}, {0, 0}), 6.0f);         // clamped to levels - 1
  EXPECT_NEAR(lambda({3 * t, 0}, {0, 0}), std::log2(3.0f), 1e-6f);
  EXPECT_EQ(lambda({std::nanf(""), 0}, {0, 0}), 0.0f);
  EXPECT_EQ(lambda({INFINITY, 0}, {0, 0}), 6.0f);
  // Each axis in texels of its own size: 256 x 16, 4 texels along v.
  EXPECT_EQ(detail::select_lod({0, 0}, {0, 4.0f / 16.0f}, 256, 16, 9, 1).lambda, 2.0f);
}

// 8x8, every row 255 0 0 0 0 0 0 0 (linear): the first texel of levels 0..3
// is 1, 1/2, 1/4, 1/8 (the mean of the first 1, 2, 4, 8 texels of level 0).
// With clamp-to-edge, uv = (1/16, 0.5) reads exactly that texel on every
// level: on level 0 it is texel 0's centre, on coarser levels both bilinear
// taps clamp to texel 0.
class TextureTrilinear : public ::testing::Test {
 protected:
  void SetUp() override {
    tex_ = linear_texture(8, 8, [](int x, int) { return grey(x == 0 ? 255 : 0); });
  }
  float r(float rho_x, float rho_y) const {
    const SamplerState s = sampler(TextureFilter::kTrilinear, Wrap::kClampToEdge, Wrap::kClampToEdge);
    return tex_->sample({1.0f / 16.0f, 0.5f}, {rho_x / 8.0f, rho_y / 8.0f},
                        {-rho_y / 8.0f, rho_x / 8.0f}, s).r;
  }
  std::shared_ptr<const Texture> tex_;
};

TEST_F(TextureTrilinear, LevelsHaveTheExpectedCornerTexels) {
  ASSERT_EQ(tex_->levels(), 4);
  EXPECT_EQ(tex_->texel(0, 0, 3).r, 1.0f);
  EXPECT_EQ(tex_->texel(1, 0, 1).r, 0.5f);
  EXPECT_EQ(tex_->texel(2, 0, 1).r, 0.25f);
  EXPECT_EQ(tex_->texel(3, 0, 0).r, 0.125f);
}

TEST_F(TextureTrilinear, PowerOfTwoFootprintsPickOneLevel) {
  EXPECT_EQ(r(0.5f, 0), 1.0f);   // magnified: level 0
  EXPECT_EQ(r(1, 0), 1.0f);      // lambda 0
  EXPECT_EQ(r(2, 0), 0.5f);      // lambda 1
  EXPECT_EQ(r(4, 0), 0.25f);     // lambda 2
  EXPECT_EQ(r(8, 0), 0.125f);    // lambda 3
  EXPECT_EQ(r(64, 0), 0.125f);   // clamped to the last level
}

TEST_F(TextureTrilinear, BetweenLevelsIsTheLinearMix) {
  EXPECT_EQ(r(2, 2), 0.5f * 0.5f + 0.5f * 0.25f);   // rho = 2 sqrt 2: lambda 1.5
  EXPECT_EQ(r(1, 1), 0.5f * 1.0f + 0.5f * 0.5f);    // rho = sqrt 2: lambda 0.5
  EXPECT_EQ(r(4, 4), 0.5f * 0.25f + 0.5f * 0.125f); // lambda 2.5
  // rho = 3: lambda = log2 3 = 1.585, 41.5% level 1, 58.5% level 2.
  const float f = std::log2(3.0f) - 1.0f;
  EXPECT_NEAR(r(3, 0), (1.0f - f) * 0.5f + f * 0.25f, kMixTolerance);
}

// ---- anisotropy -----------------------------------------------------------

TEST(TextureAnisotropy, ProbeCountAndLevel) {
  const float t = 1.0f / 64.0f;
  auto sel = [&](glm::vec2 dx, glm::vec2 dy, int max_aniso) {
    return detail::select_lod(dx, dy, 64, 64, 7, max_aniso);
  };
  detail::LodSelection s = sel({8 * t, 0}, {0, 1 * t}, 16);  // Pmax/Pmin = 8
  EXPECT_EQ(s.probes, 8);
  EXPECT_EQ(s.lambda, 0.0f);  // log2(8 / 8)
  EXPECT_EQ(s.axis, glm::vec2(8 * t, 0));
  s = sel({0, 2 * t}, {0, 8 * t}, 16);  // ratio 4, major axis y
  EXPECT_EQ(s.probes, 4);
  EXPECT_EQ(s.lambda, 1.0f);
  EXPECT_EQ(s.axis, glm::vec2(0, 8 * t));
  s = sel({8 * t, 0}, {0, 1 * t}, 2);  // N capped by max_anisotropy
  EXPECT_EQ(s.probes, 2);
  EXPECT_EQ(s.lambda, 2.0f);
  s = sel({8 * t, 0}, {0, 3 * t}, 16);  // ceil(8/3) = 3
  EXPECT_EQ(s.probes, 3);
  EXPECT_NEAR(s.lambda, std::log2(8.0f / 3.0f), 1e-6f);
  s = sel({40 * t, 0}, {0, 0}, 1000);  // Pmin = 0: as many as allowed, at most 16
  EXPECT_EQ(s.probes, kMaxAnisotropy);
  EXPECT_NEAR(s.lambda, std::log2(40.0f / 16.0f), 1e-6f);
  s = sel({4 * t, 0}, {0, 4 * t}, 16);  // isotropic footprint: one probe
  EXPECT_EQ(s.probes, 1);
  EXPECT_EQ(s.lambda, 2.0f);
  s = sel({0.9f * t, 0}, {0, 0}, 16);  // magnified: no anisotropy
  EXPECT_EQ(s.probes, 1);
  EXPECT_EQ(s.lambda, 0.0f);
}

// 64x64 vertical stripes 4 texels wide (black, white, ...). A footprint one
// texel across the stripes and 8 along them: isotropic filtering takes
// level 3, where each texel averages a black and a white stripe (0.5
// everywhere); 8 anisotropic probes stay on level 0, along the stripes.
TEST(TextureAnisotropy, KeepsContrastAcrossTheMinorAxis) {
  const auto tex = linear_texture(64, 64, [](int x, int) { return grey((x / 4) % 2 ? 255 : 0); });
  const glm::vec2 dx(1.0f / 64.0f, 0.0f);
  const glm::vec2 dy(0.0f, 8.0f / 64.0f);
  auto contrast = [&](int max_aniso) {
    const SamplerState s = sampler(TextureFilter::kTrilinear, Wrap::kRepeat, Wrap::kRepeat, max_aniso);
    const float black = tex->sample({2.0f / 64.0f, 0.4f}, dx, dy, s).r;  // a black stripe's centre
    const float white = tex->sample({6.0f / 64.0f, 0.4f}, dx, dy, s).r;  // a white one's
    return white - black;
  };
  EXPECT_EQ(contrast(1), 0.0f);
  // Bilinear weights 1 - b and b of two equal rows need not sum to exactly 1.
  EXPECT_NEAR(contrast(16), 1.0f, kMixTolerance);
  EXPECT_NEAR(contrast(4), 1.0f, kMixTolerance);  // N = 4 probes on level 1, where stripes are 2 texels wide
  // Across the stripes (major axis along u) anisotropy still averages them.
  const SamplerState s16 = sampler(TextureFilter::kTrilinear, Wrap::kRepeat, Wrap::kRepeat, 16);
  const float across = tex->sample({6.0f / 64.0f, 0.4f}, {8.0f / 64.0f, 0.0f}, {0.0f, 1.0f / 64.0f}, s16).r;
  EXPECT_GT(across, 0.2f);
  EXPECT_LT(across, 0.8f);
}

TEST(TextureAnisotropy, IsotropicFootprintIsTheTrilinearResult) {
  const auto tex = linear_texture(16, 16, [](int x, int y) { return glm::u8vec4(x * 16, y * 16, (x ^ y) * 16, 255); });
  const SamplerState iso = sampler(TextureFilter::kTrilinear);
  const SamplerState aniso = sampler(TextureFilter::kTrilinear, Wrap::kRepeat, Wrap::kRepeat, 16);
  for (float rho : {0.5f, 1.0f, 1.7f, 3.0f, 5.5f}) {
    const glm::vec2 dx(rho / 16.0f, 0.0f);
    const glm::vec2 dy(0.0f, rho / 16.0f);
    expect_vec_eq(tex->sample({0.31f, 0.72f}, dx, dy, aniso), tex->sample({0.31f, 0.72f}, dx, dy, iso));
  }
}

TEST(TextureAnisotropy, MeanOfProbesAlongTheMajorAxis) {
  // 2 probes of a footprint 4 texels long in u (1 in v) at offsets -1/6 and
  // +1/6 of it, lambda = log2(4 / 2) = 1: two bilinear reads of level 1.
  const auto tex = linear_texture(16, 16, [](int x, int y) { return glm::u8vec4(x * 16, y * 16, 0, 255); });
  const glm::vec2 uv(0.4f, 0.6f);
  const glm::vec2 dx(4.0f / 16.0f, 0.0f);
  const glm::vec2 dy(0.0f, 1.0f / 16.0f);
  const SamplerState s2 = sampler(TextureFilter::kTrilinear, Wrap::kRepeat, Wrap::kRepeat, 2);
  // The same reads, each as an isotropic lambda-1 sample (rho = 2).
  const SamplerState iso = sampler(TextureFilter::kTrilinear);
  const glm::vec2 d1(2.0f / 16.0f, 0.0f);
  const glm::vec2 d1y(0.0f, 2.0f / 16.0f);
  const float t1 = 1.0f / 3.0f - 0.5f;
  const float t2 = 2.0f / 3.0f - 0.5f;
  const glm::vec4 expected = (tex->sample(uv + dx * t1, d1, d1y, iso) + tex->sample(uv + dx * t2, d1, d1y, iso)) / 2.0f;
  expect_vec_eq(tex->sample(uv, dx, dy, s2), expected);
}

// ---- refusals, threads ----------------------------------------------------

TEST(TextureMake, RefusesBadSizesAndNullData) {
  const std::vector<uint8_t> data(4 * 4, 255);
  EXPECT_EQ(make_texture(0, 1, data.data(), ColorSpace::kSrgb), nullptr);
  EXPECT_EQ(make_texture(1, 0, data.data(), ColorSpace::kSrgb), nullptr);
  EXPECT_EQ(make_texture(-1, 4, data.data(), ColorSpace::kSrgb), nullptr);
  EXPECT_EQ(make_texture(4, -1, data.data(), ColorSpace::kLinear), nullptr);
  EXPECT_EQ(make_texture(kMaxTextureSide + 1, 1, data.data(), ColorSpace::kLinear), nullptr);
  EXPECT_EQ(make_texture(1, kMaxTextureSide + 1, data.data(), ColorSpace::kLinear), nullptr);
  EXPECT_EQ(make_texture(2, 2, nullptr, ColorSpace::kLinear), nullptr);
  EXPECT_NE(make_texture(2, 2, data.data(), ColorSpace::kLinear), nullptr);
}

TEST(TextureThreads, SameBitsOnEveryThread) {
  const auto tex = linear_texture(37, 23, [](int x, int y) {
    return glm::u8vec4(x * 7, y * 11, (x * y) % 256, ((x + y) * 5) % 256);
  });
  auto run = [&](std::vector<glm::vec4>& out) {
    out.clear();
    for (int i = 0; i < 2000; ++i) {
      const float k = float(i);
      const glm::vec2 uv(std::sin(k) * 3.0f, std::cos(k * 1.3f) * 2.0f);
      const glm::vec2 dx(std::sin(k * 0.7f) * 0.2f, std::cos(k * 0.3f) * 0.05f);
      const glm::vec2 dy(std::cos(k * 0.9f) * 0.03f, std::sin(k * 0.2f) * 0.3f);
      const SamplerState s = sampler(TextureFilter(i % 3), Wrap(i % 3), Wrap((i / 3) % 3), 1 + i % 16);
      out.push_back(tex->sample(uv, dx, dy, s));
    }
  };
  std::vector<glm::vec4> reference;
  run(reference);
  std::vector<std::vector<glm::vec4>> results(4);
  std::vector<std::thread> threads;
  for (auto& r : results) threads.emplace_back([&run, &r] { run(r); });
  for (auto& t : threads) t.join();
  for (const auto& r : results) {
    ASSERT_EQ(r.size(), reference.size());
    EXPECT_EQ(std::memcmp(r.data(), reference.data(), r.size() * sizeof(glm::vec4)), 0);
  }
}

}  // namespace
}  // namespace catmull
