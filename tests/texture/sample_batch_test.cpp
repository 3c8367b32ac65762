// The SIMD batch sampler (texture/sample_batch.h) against Texture::sample,
// bit for bit, on every SIMD target this CPU runs: random textures (1 x 1,
// odd, non-square, sRGB and linear, full mip chains), every filter, every
// pair of wrap modes, anisotropy 1 and more, and random sample points:
// uv inside and far outside [0, 1], on texel centres and edges, next to
// integers, NaN, infinities, signed zeros and subnormals; derivatives from
// magnification to footprints past the last level, exact powers of two,
// anisotropic ones, and NaN, infinite and overflowing ones. Batch sizes
// cover the empty batch, the tail of every vector width and whole vectors,
// with alpha and without (a null alpha array).
// Also: log2_fixed (the level-of-detail log2 both paths share) is exact on
// powers of two and close to log2 elsewhere, and two hand-computed values.
#include "texture/sample_batch.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <glm/glm.hpp>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "catmull/texture.h"
#include "texture/sampling.h"

namespace catmull::detail {
namespace {

// Restores the best target when a test ends (also on failure).
struct TargetGuard {
  ~TargetGuard() { set_simd_target("best"); }
};

std::shared_ptr<const Texture> random_texture(int w, int h, ColorSpace space, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> data(size_t(w) * size_t(h) * 4);
  for (uint8_t& c : data) c = uint8_t(rng() & 0xFF);
  return make_texture(w, h, data.data(), space);
}

// A set of sample points with their derivatives.
struct Points {
  std::vector<float> u, v, dudx, dvdx, dudy, dvdy;
  void resize(size_t n) {
    for (auto* p : {&u, &v, &dudx, &dvdx, &dudy, &dvdy}) p->assign(n, 0.0f);
  }
  size_t size() const { return u.size(); }
};

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// One coordinate: a mix of ordinary and hostile values. `side` is a level
// size, for texel centres and edges.
float random_coord(std::mt19937& rng, int side) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const int kind = int(rng() % 8);
  switch (kind) {
    case 0:
    case 1:
      return unit(rng);
    case 2:
      return std::uniform_real_distribution<float>(-3.0f, 3.0f)(rng);
    case 3: {  // far away, either sign
      const float m = std::exp2(std::uniform_real_distribution<float>(3.0f, 26.0f)(rng));
      return (rng() & 1) ? m * unit(rng) : -m * unit(rng);
    }
    case 4: {  // next to an integer
      static const float kOffsets[] = {0.0f,    1e-8f,  -1e-8f, 5.9604645e-8f, -5.9604645e-8f,
                                       1e-7f,   -1e-7f, 1e-6f,  -1e-6f,        1e-30f,
                                       -1e-30f, 1e-40f, -1e-40f};
      const float k = float(int(rng() % 7) - 3);
      return k + kOffsets[rng() % std::size(kOffsets)];
    }
    case 5: {  // texel centres and edges of some level, also outside [0, 1]
      const int s = std::max(1, side >> (rng() % 4));
      const int i = int(rng() % uint32_t(3 * s + 1)) - s;
      const float frac = (rng() & 1) ? 0.5f : 0.0f;
      return (float(i) + frac) / float(s);
    }
    case 6: {  // nudged texel edges
      const int i = int(rng() % uint32_t(2 * side + 1)) - side / 2;
      const float x = float(i) / float(side);
      return (rng() & 1) ? std::nextafter(x, kInf) : std::nextafter(x, -kInf);
    }
    default: {
      static const float kSpecial[] = {
          kNan,        kInf,         -kInf,      -0.0f,      0.0f,        1.0f,
          -1.0f,       2.0f,         -2.0f,      0.5f,       1e-45f,      -1e-45f,
          3e38f,       -3e38f,       1e30f,      8388608.0f, -8388609.0f, 16777216.0f,
          0.99999994f, -0.99999994f, 1.0000001f, 1.9999999f, -1e-7f};
      return kSpecial[rng() % std::size(kSpecial)];
    }
  }
}

// Derivatives: a footprint of 2^[-6, 17] texels of level 0 in a random
// direction, the other axis shorter by up to 2^6 (or exactly a power of two
// along an axis, or hostile values).
void random_derivatives(std::mt19937& rng, int w, int h, float out[4]) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const int kind = int(rng() % 10);
  if (kind == 0) {  // exact power-of-two footprints along the axes, maybe anisotropic
    const int kx = int(rng() % 20) - 4;
    const int ky = kx - int(rng() % 6);
    const bool swap = rng() & 1;
    const float a = std::ldexp(1.0f, kx), b = std::ldexp(1.0f, ky);
    out[0] = (swap ? b : a) / float(w);
    out[1] = 0.0f;
    out[2] = 0.0f;
    out[3] = (swap ? a : b) / float(h);
    if (rng() & 1) std::swap(out[0], out[2]), std::swap(out[1], out[3]);
    return;
  }
  if (kind == 1) {  // hostile components
    static const float kSpecial[] = {kNan,  kInf,  -kInf,  0.0f,   -0.0f, 1e20f, -1e20f,
                                     1e30f, 3e38f, 1e-45f, 1e-20f, 1.0f,  0.5f};
    for (int k = 0; k < 4; ++k) {
      out[k] = (rng() % 3 == 0) ? kSpecial[rng() % std::size(kSpecial)]
                                : std::uniform_real_distribution<float>(-0.1f, 0.1f)(rng);
    }
    return;
  }
  if (kind == 2) {  // zero
    for (int k = 0; k < 4; ++k) out[k] = 0.0f;
    return;
  }
  const float len = std::exp2(std::uniform_real_distribution<float>(-6.0f, 17.0f)(rng));
  const float ratio =
      (rng() % 3 == 0) ? 1.0f : std::exp2(std::uniform_real_distribution<float>(0.0f, 6.0f)(rng));
  const float angle = unit(rng) * 6.2831853f;
  const float c = std::cos(angle), s = std::sin(angle);
  out[0] = len * c / float(w);
  out[1] = len * s / float(h);
  out[2] = -len / ratio * s / float(w);
  out[3] = len / ratio * c / float(h);
  if (rng() & 1) std::swap(out[0], out[2]), std::swap(out[1], out[3]);
}

Points random_points(std::mt19937& rng, size_t n, int w, int h) {
  Points p;
  p.resize(n);
  for (size_t i = 0; i < n; ++i) {
    p.u[i] = random_coord(rng, w);
    p.v[i] = random_coord(rng, h);
    float d[4];
    random_derivatives(rng, w, h, d);
    p.dudx[i] = d[0];
    p.dvdx[i] = d[1];
    p.dudy[i] = d[2];
    p.dvdy[i] = d[3];
  }
  return p;
}

bool same_bits(float a, float b) {
  return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b) ||
         (std::isnan(a) && std::isnan(b));
}

std::string describe(const SamplerState& s, int w, int h, ColorSpace space) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%dx%d %s filter %d wrap %d,%d aniso %d", w, h,
                space == ColorSpace::kSrgb ? "srgb" : "linear", int(s.filter), int(s.wrap_u),
                int(s.wrap_v), s.max_anisotropy);
  return buf;
}

// Runs sample_batch over p in batches of the given sizes (cycled), the
// batches starting at consecutive points, and compares every result with
// `want` (4 floats per point); then again without alpha (a null `a`: the
// batch shaders' call), whose r, g, b must be the same.
int compare_batches(const Texture& tex, const SamplerState& s, const Points& p,
                    const std::vector<glm::vec4>& want, const std::vector<int>& sizes,
                    const std::string& label) {
  const size_t n = p.size();
  std::vector<float> r(n + 1, -1.0f), g(n + 1, -1.0f), b(n + 1, -1.0f), a(n + 1, -1.0f);
  std::vector<float> r3(n + 1, -1.0f), g3(n + 1, -1.0f), b3(n + 1, -1.0f);
  const bool null_derivatives = s.filter != TextureFilter::kTrilinear;
  for (bool alpha : {true, false}) {
    size_t start = 0;
    for (size_t k = 0; start < n; ++k) {
      const int count = int(std::min<size_t>(size_t(sizes[k % sizes.size()]), n - start));
      auto at = [&](const std::vector<float>& x) {
        return null_derivatives ? nullptr : x.data() + start;
      };
      if (alpha) {
        sample_batch(tex, s, count, p.u.data() + start, p.v.data() + start, at(p.dudx), at(p.dvdx),
                     at(p.dudy), at(p.dvdy), r.data() + start, g.data() + start, b.data() + start,
                     a.data() + start);
      } else {
        sample_batch(tex, s, count, p.u.data() + start, p.v.data() + start, at(p.dudx), at(p.dvdx),
                     at(p.dudy), at(p.dvdy), r3.data() + start, g3.data() + start, b3.data() + start,
                     nullptr);
      }
      start += size_t(count);
    }
  }
  EXPECT_EQ(r[n], -1.0f) << "wrote past the batch";
  EXPECT_EQ(r3[n], -1.0f) << "wrote past the batch (no alpha)";
  int failures = 0;
  for (size_t i = 0; i < n; ++i) {
    const float got[4] = {r[i], g[i], b[i], a[i]};
    bool ok = same_bits(r3[i], want[i][0]) && same_bits(g3[i], want[i][1]) && same_bits(b3[i], want[i][2]);
    for (int c = 0; c < 4; ++c) ok = ok && same_bits(got[c], want[i][c]);
    if (!ok && ++failures <= 5) {
      ADD_FAILURE() << label << " point " << i << " uv (" << p.u[i] << ", " << p.v[i] << ") dx ("
                    << p.dudx[i] << ", " << p.dvdx[i] << ") dy (" << p.dudy[i] << ", " << p.dvdy[i]
                    << "): got (" << got[0] << ", " << got[1] << ", " << got[2] << ", " << got[3]
                    << ") want (" << want[i][0] << ", " << want[i][1] << ", " << want[i][2] << ", "
                    << want[i][3] << ")";
    }
  }
  return failures;
}

TEST(SampleBatch, MatchesTextureSampleOnEveryTarget) {
  TargetGuard guard;
  const std::vector<std::string> targets = simd_targets();
  ASSERT_FALSE(targets.empty());
  struct Size {
    int w, h;
  };
  const Size sizes[] = {{1, 1},   {2, 2},   {3, 5},   {7, 1},   {1, 9},
                        {37, 23}, {64, 64}, {100, 3}, {129, 64}};
  const Wrap wraps[] = {Wrap::kRepeat, Wrap::kClampToEdge, Wrap::kMirroredRepeat};
  // Batch sizes: every tail length of 16-lane vectors, the empty batch, and long runs.
  const std::vector<int> batch_sizes = {1,   0,  17, 3, 64, 5,  2, 31, 16, 7,  8,
                                        200, 15, 9,  4, 33, 11, 6, 13, 10, 12, 14};
  std::mt19937 rng(20240611);
  int failures = 0;
  uint32_t seed = 1;
  for (const Size& sz : sizes) {
    for (ColorSpace space : {ColorSpace::kSrgb, ColorSpace::kLinear}) {
      // Textures over 64 texels in one colour space only (chosen by their
      // size), to keep the test short.
      if (sz.w * sz.h > 64 && ((sz.w + sz.h) % 2 == 0) != (space == ColorSpace::kSrgb)) continue;
      const auto tex = random_texture(sz.w, sz.h, space, seed++);
      ASSERT_NE(tex, nullptr);
      for (TextureFilter filter :
           {TextureFilter::kNearest, TextureFilter::kBilinear, TextureFilter::kTrilinear}) {
        for (Wrap wu : wraps) {
          for (Wrap wv : wraps) {
            const std::vector<int> anisos = filter == TextureFilter::kTrilinear
                                                ? std::vector<int>{1, 2, 5, 16, 100}
                                                : std::vector<int>{1};
            for (int aniso : anisos) {
              SamplerState s;
              s.filter = filter;
              s.wrap_u = wu;
              s.wrap_v = wv;
              s.max_anisotropy = aniso;
              const Points p =
                  random_points(rng, filter == TextureFilter::kTrilinear ? 120 : 200, sz.w, sz.h);
              std::vector<glm::vec4> want(p.size());
              for (size_t i = 0; i < p.size(); ++i) {
                want[i] = tex->sample({p.u[i], p.v[i]}, {p.dudx[i], p.dvdx[i]},
                                      {p.dudy[i], p.dvdy[i]}, s);
              }
              const std::string label = describe(s, sz.w, sz.h, space);
              for (const std::string& target : targets) {
                ASSERT_TRUE(set_simd_target(target)) << target;
                failures += compare_batches(*tex, s, p, want, batch_sizes, label + " on " + target);
                if (failures > 20) FAIL() << "too many mismatches";
              }
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(failures, 0);
}

// A footprint in every level-of-detail regime, on a texture large enough
// for the probes to straddle many levels: trilinear with anisotropy, as the
// built-in scene's floor, with lambda spread over every level.
TEST(SampleBatch, MatchesTrilinearAcrossAllLevels) {
  TargetGuard guard;
  const auto tex = random_texture(256, 192, ColorSpace::kSrgb, 99);
  std::mt19937 rng(7);
  Points p;
  p.resize(2000);
  std::uniform_real_distribution<float> coord(-4.0f, 4.0f), lg(-3.0f, 10.0f), ang(0.0f, 6.2831853f);
  for (size_t i = 0; i < p.size(); ++i) {
    p.u[i] = coord(rng);
    p.v[i] = coord(rng);
    const float len = std::exp2(lg(rng)), ratio = std::exp2(lg(rng) * 0.4f), a = ang(rng);
    p.dudx[i] = len * std::cos(a) / 256.0f;
    p.dvdx[i] = len * std::sin(a) / 192.0f;
    p.dudy[i] = -len / ratio * std::sin(a) / 256.0f;
    p.dvdy[i] = len / ratio * std::cos(a) / 192.0f;
  }
  for (int aniso : {1, 4, 16}) {
    SamplerState s;
    s.max_anisotropy = aniso;
    std::vector<glm::vec4> want(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      want[i] = tex->sample({p.u[i], p.v[i]}, {p.dudx[i], p.dvdx[i]}, {p.dudy[i], p.dvdy[i]}, s);
    }
    for (const std::string& target : simd_targets()) {
      ASSERT_TRUE(set_simd_target(target));
      EXPECT_EQ(compare_batches(*tex, s, p, want, {int(p.size())},
                                "aniso " + std::to_string(aniso) + " on " + target),
                0);
    }
  }
}

TEST(SampleBatch, EmptyBatchWritesNothing) {
  const auto tex = random_texture(4, 4, ColorSpace::kLinear, 3);
  float x = 0.25f, out = -1.0f;
  sample_batch(*tex, SamplerState{}, 0, &x, &x, &x, &x, &x, &x, &out, &out, &out, &out);
  sample_batch(*tex, SamplerState{}, -5, &x, &x, &x, &x, &x, &x, &out, &out, &out, &out);
  EXPECT_EQ(out, -1.0f);
}

// Hand-computed: a 2 x 2 linear texture, red codes 0, 255 (top row) and
// 51, 153 (bottom row); bilinear at the centre weighs each by 1/4:
// (0 + 1 + 0.2 + 0.6) / 4 = 0.45. And the 8 x 8 texture whose first column
// is 1 (levels' corner texels 1, 1/2, 1/4, 1/8): rho = 2 sqrt 2 gives
// lambda = 1.5 exactly, the mean of levels 1 and 2: 0.375.
TEST(SampleBatch, HandComputedValues) {
  TargetGuard guard;
  const std::vector<uint8_t> data = {0,  10, 20, 255, 255, 10, 20, 255,
                                     51, 10, 20, 255, 153, 10, 20, 255};
  const auto tex = make_texture(2, 2, data.data(), ColorSpace::kLinear);
  std::vector<uint8_t> column(8 * 8 * 4, 0);
  for (int y = 0; y < 8; ++y) {
    column[size_t(y) * 32 + 0] = 255;
    column[size_t(y) * 32 + 3] = 255;
  }
  const auto tex8 = make_texture(8, 8, column.data(), ColorSpace::kLinear);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    SamplerState s;
    s.filter = TextureFilter::kBilinear;
    const float u = 0.5f, v = 0.5f;
    float r, g, b, a;
    sample_batch(*tex, s, 1, &u, &v, nullptr, nullptr, nullptr, nullptr, &r, &g, &b, &a);
    EXPECT_NEAR(r, 0.45f, 1e-7f) << target;
    EXPECT_EQ(g, 10.0f / 255.0f) << target;
    EXPECT_EQ(a, 1.0f) << target;

    SamplerState t;
    t.wrap_u = t.wrap_v = Wrap::kClampToEdge;
    const float u8 = 1.0f / 16.0f, v8 = 0.5f, d = 2.0f / 8.0f, md = -2.0f / 8.0f;
    sample_batch(*tex8, t, 1, &u8, &v8, &d, &d, &md, &d, &r, &g, &b, &a);
    EXPECT_EQ(r, 0.375f) << target;
    EXPECT_EQ(g, 0.0f) << target;
  }
}

// ---- log2_fixed ---------------------------------------------------------------

TEST(Log2Fixed, ExactOnPowersOfTwo) {
  for (int k = -126; k <= 127; ++k) EXPECT_EQ(log2_fixed(std::ldexp(1.0f, k)), float(k)) << k;
}

TEST(Log2Fixed, CloseToLog2) {
  // Every 37th float of [2^-8, 2^28] (lambda = 0.5 log2 x lives there) and
  // every float of [1/2, 2): within 1.2e-7 plus half an ulp of the result.
  double worst = 0.0;
  auto check = [&](float x) {
    const double want = std::log2(double(x));
    const float got = log2_fixed(x);
    const float w = float(want);
    const double half_ulp = 0.5 * double(std::nextafter(std::fabs(w), kInf) - std::fabs(w));
    const double err = std::fabs(double(got) - want);
    worst = std::max(worst, err);
    return err <= 1.2e-7 + half_ulp;
  };
  int bad = 0;
  for (uint32_t bits = std::bit_cast<uint32_t>(0x1p-8f); bits <= std::bit_cast<uint32_t>(0x1p28f);
       bits += 37) {
    if (!check(std::bit_cast<float>(bits)) && ++bad <= 5)
      ADD_FAILURE() << std::bit_cast<float>(bits);
  }
  for (uint32_t bits = std::bit_cast<uint32_t>(0.5f); bits < std::bit_cast<uint32_t>(2.0f);
       ++bits) {
    if (!check(std::bit_cast<float>(bits)) && ++bad <= 5)
      ADD_FAILURE() << std::bit_cast<float>(bits);
  }
  EXPECT_EQ(bad, 0);
  EXPECT_LT(worst, 1.1e-6);  // the half ulp of results in [16, 28]
}

}  // namespace
}  // namespace catmull::detail
