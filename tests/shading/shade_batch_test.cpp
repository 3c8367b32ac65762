// The SIMD shading kernel (shading/shade_batch.h) against the scalar path
// (Plane::at, the perspective divide, shade_fragment), byte for byte, on
// every SIMD target this CPU runs: random triangles through setup_triangle,
// random exact sample offsets, every batch mode, perspective and affine
// interpolation, both facings, a finite eye and one at infinity, and
// hostile varyings (zero-length and huge normals, colours outside [0, 1],
// NaN). Batch sizes cover the empty batch, the masked tail and whole
// vectors of every width. A hand-computed Blinn-Phong colour checks that the
// shared answer is the right one. shade_block, the dense 8x8 entry point,
// must write exactly shade_batch's colours of the compacted mask into the
// block and nothing else, for every kind of mask, stride and alignment.
#include "shading/shade_batch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <glm/glm.hpp>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "raster/edge_function.h"
#include "setup/triangle_setup.h"
#include "shading/shading.h"

namespace catmull::detail {
namespace {

constexpr int kWidth = 256;
constexpr int kHeight = 192;
constexpr int kMaxN = 1000;
constexpr int kMaxStart = 4;  // batches start at offset 0..4 of the arrays (alignment)

// A triangle's random vertices: clip coordinates inside the view, and
// varyings that include the cases the kernel must treat like the scalar code.
struct RandomTriangle {
  ClipVertex v[3];
};

RandomTriangle random_triangle(std::mt19937& rng, int index) {
  std::uniform_real_distribution<float> ndc(-0.95f, 0.95f), depth(-0.9f, 0.9f), wdist(0.5f, 6.0f);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), colour(-0.4f, 1.5f), pos(-2.0f, 2.0f);
  RandomTriangle t;
  for (ClipVertex& c : t.v) {
    const float w = wdist(rng);
    c.clip = glm::vec4(ndc(rng) * w, ndc(rng) * w, depth(rng) * w, w);
    for (float& x : c.var) x = unit(rng);
    for (int k = 0; k < 4; ++k) c.var[kVarColor + k] = colour(rng);
    for (int k = 0; k < 3; ++k) c.var[kVarPosition + k] = pos(rng);
  }
  switch (index % 8) {
    case 1:  // zero-length normal everywhere
      for (ClipVertex& c : t.v)
        for (int k = 0; k < 3; ++k) c.var[kVarNormal + k] = 0.0f;
      break;
    case 2:  // huge normals: len2 overflows to inf
      for (ClipVertex& c : t.v)
        for (int k = 0; k < 3; ++k) c.var[kVarNormal + k] *= 3e19f;
      break;
    case 3:  // one corner with a zero normal, another tiny
      for (int k = 0; k < 3; ++k) t.v[0].var[kVarNormal + k] = 0.0f;
      for (int k = 0; k < 3; ++k) t.v[1].var[kVarNormal + k] *= 1e-21f;
      break;
    case 4:  // NaN in a colour and in a normal
      t.v[1].var[kVarColor + 1] = NAN;
      t.v[2].var[kVarNormal + 2] = NAN;
      break;
    case 5:  // very bright and very negative colours, infinite one
      t.v[0].var[kVarColor] = 40.0f;
      t.v[1].var[kVarColor + 2] = -30.0f;
      t.v[2].var[kVarColor + 1] = INFINITY;
      break;
    case 6:  // the surface passes through the eye (placed there by the caller)
    case 7:  // the view direction exactly against the light (L + V = 0, set by the caller)
      for (ClipVertex& c : t.v)
        for (int k = 0; k < 3; ++k) c.var[kVarPosition + k] = 0.5f;
      break;
    default:
      break;
  }
  return t;
}

struct Lights {
  Lighting finite;
  Lighting infinite;
};

// index % 8 == 6: the eye on random_triangle's surface of constant
// positions 0.5; 7: the light exactly against the view from that surface
// (blinn_phong's H is 0 in affine interpolation, where the positions stay
// exactly 0.5: V = (0, 0, -1), L = (0, 0, 1)).
Lights random_lights(std::mt19937& rng, int index) {
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), pos(-3.0f, 3.0f);
  Lights l;
  glm::vec3 dir(unit(rng), unit(rng), unit(rng) + 1.5f);
  dir = glm::normalize(dir);
  if (index % 8 == 7) dir = glm::vec3(0.0f, 0.0f, 1.0f);
  l.finite.light_dir = l.infinite.light_dir = dir;
  l.finite.eye = index % 8 == 6   ? glm::vec3(0.5f)
                 : index % 8 == 7 ? glm::vec3(0.5f, 0.5f, -3.5f)
                                  : glm::vec3(pos(rng), pos(rng), pos(rng));
  l.finite.eye_at_infinity = false;
  l.infinite.eye = glm::vec3(0.0f);
  l.infinite.eye_at_infinity = true;
  return l;
}

// The scalar statement of shade_batch: what every target must reproduce.
void shade_scalar(const ShadeBatch& b, const float* dx, const float* dy, int n, uint32_t* rgba) {
  const SetupTriangle& t = *b.tri;
  for (int i = 0; i < n; ++i) {
    const float w = 1.0f / t.inv_w.at(dx[i], dy[i]);
    float var[kNumVaryings] = {};
    for (int k = 0; k < kNumVaryings; ++k) {
      const float q = t.var[k].at(dx[i], dy[i]);
      var[k] = b.perspective ? q * w : q;
    }
    glm::vec4 base(var[kVarColor], var[kVarColor + 1], var[kVarColor + 2], var[kVarColor + 3]);
    // fragment_after_depth's base *= mat.base_color.sample(...).
    if (b.tex_r) base *= glm::vec4(b.tex_r[i], b.tex_g[i], b.tex_b[i], b.tex_a ? b.tex_a[i] : 1.0f);
    uint8_t out[4];
    shade_fragment(b.mode, var, base, t.back_facing, t.flat_color, *b.lighting, out);
    std::memcpy(&rgba[i], out, 4);
  }
}

struct Case {
  SetupTriangle tri;
  Lights lights;
  std::vector<float> dx, dy;  // kMaxStart + kMaxN exact offsets inside the bounding box
  std::vector<float> tex[4];  // kMaxStart + kMaxN base-colour multipliers per channel
  std::vector<float> w;       // each offset's 1 / (1/w) (ShadeBatch::tex_w)
};

// A base-colour multiplier: mostly a texel in [0, 1], with the exact 0 and
// 1, -0, values above 1, NaN, infinity and a subnormal mixed in.
float random_multiplier(std::mt19937& rng) {
  std::uniform_real_distribution<float> texel(0.0f, 1.0f), bright(1.0f, 8.0f);
  switch (std::uniform_int_distribution<int>(0, 15)(rng)) {
    case 0:
    case 1:
      return 0.0f;
    case 2:
    case 3:
      return 1.0f;
    case 4:
      return NAN;
    case 5:
    case 6:
      return bright(rng);
    case 7:
      return -0.0f;
    case 8:
      return INFINITY;
    case 9:
      return 1e-40f;
    default:
      return texel(rng);
  }
}

std::vector<Case> make_cases(Interpolation interpolation, uint32_t seed, int count) {
  std::mt19937 rng(seed);
  SetupParams params;
  params.width = kWidth;
  params.height = kHeight;
  params.interpolation = interpolation;
  std::vector<Case> cases;
  for (int index = 0; int(cases.size()) < count; ++index) {
    const RandomTriangle rt = random_triangle(rng, int(cases.size()));
    Case c;
    if (setup_triangle(rt.v[0], rt.v[1], rt.v[2], params, c.tri) != SetupResult::kKept) continue;
    c.tri.flat_color = glm::vec4(0.3f, -0.2f, 1.7f, 1.0f);
    c.lights = random_lights(rng, int(cases.size()));
    // Offsets of random 1/256-pixel positions in (a little beyond) the box.
    std::uniform_int_distribution<int> fx(c.tri.min_x * 256, (c.tri.max_x + 1) * 256);
    std::uniform_int_distribution<int> fy(c.tri.min_y * 256, (c.tri.max_y + 1) * 256);
    for (int i = 0; i < kMaxStart + kMaxN; ++i) {
      c.dx.push_back(float(fx(rng) - c.tri.x[0]) / 256.0f);
      c.dy.push_back(float(fy(rng) - c.tri.y[0]) / 256.0f);
      c.w.push_back(1.0f / c.tri.inv_w.at(c.dx.back(), c.dy.back()));
    }
    std::mt19937 tex_rng(rng());  // the triangles and offsets stay those of the seed
    for (std::vector<float>& t : c.tex)
      for (int i = 0; i < kMaxStart + kMaxN; ++i) t.push_back(random_multiplier(tex_rng));
    cases.push_back(std::move(c));
  }
  return cases;
}

constexpr Shading kModes[] = {Shading::kUnlit, Shading::kGouraud, Shading::kFlat,
                              Shading::kBlinn, Shading::kPhong,   Shading::kNormal};
constexpr int kSizes[] = {0, 1, 3, 7, 8, 15, 16, 17, 100, 1000};

const char* mode_name(Shading m) {
  switch (m) {
    case Shading::kUnlit:
      return "unlit";
    case Shading::kGouraud:
      return "gouraud";
    case Shading::kFlat:
      return "flat";
    case Shading::kBlinn:
      return "blinn";
    case Shading::kPhong:
      return "phong";
    case Shading::kNormal:
      return "normal";
    default:
      return "?";
  }
}

// Every target against the scalar loop. The first kLadderCases triangles
// run every mode, facing and eye with every batch size; the rest run whole
// batches of kMaxN in the modes where the facing and the eye matter, for
// volume: a one-ulp difference before the 8-bit encode shows in only a few
// fragments per million.
// textured: with the base-colour multipliers of each case (tex_a left null
// in every other case: alpha never reaches the colour).
constexpr int kLadderCases = 8;
constexpr int kCases = 256;

void check_all_targets(Interpolation interpolation, uint32_t seed, bool textured = false,
                       int count = kCases) {
  const std::vector<Case> cases = make_cases(interpolation, seed, count);
  const std::vector<std::string> targets = simd_targets();
  ASSERT_FALSE(targets.empty());
  constexpr uint32_t kSentinel = 0xDEADBEEFu;
  constexpr int kDense[] = {kMaxN};
  std::vector<uint32_t> want(kMaxStart + kMaxN), got(kMaxStart + kMaxN + 1);
  int compared = 0;
  for (size_t c = 0; c < cases.size(); ++c) {
    const Case& cs = cases[c];
    const bool ladder = int(c) < kLadderCases;
    for (const Shading mode : kModes) {
      const bool lit = mode == Shading::kBlinn || mode == Shading::kPhong;
      for (const bool back : {false, true}) {
        for (const bool infinite : {false, true}) {
          if (!ladder && !lit && (back || infinite)) continue;  // the same fragments again
          if (!ladder && (mode == Shading::kGouraud || mode == Shading::kFlat)) continue;
          SetupTriangle tri = cs.tri;
          tri.back_facing = back;
          ShadeBatch b;
          b.tri = &tri;
          b.mode = mode;
          b.perspective = interpolation == Interpolation::kPerspective;
          b.lighting = infinite ? &cs.lights.infinite : &cs.lights.finite;
          if (textured) {
            b.tex_r = cs.tex[0].data();
            b.tex_g = cs.tex[1].data();
            b.tex_b = cs.tex[2].data();
            b.tex_a = c % 2 ? cs.tex[3].data() : nullptr;
            // Every other case (with perspective) gives the kernels each
            // fragment's w, as block_texture_points does.
            if (b.perspective && c % 4 < 2) b.tex_w = cs.w.data();
          }
          shade_scalar(b, cs.dx.data(), cs.dy.data(), kMaxStart + kMaxN, want.data());
          for (const std::string& target : targets) {
            ASSERT_TRUE(set_simd_target(target)) << target;
            ASSERT_EQ(simd_target(), target);
            for (const int n :
                 ladder ? std::span<const int>(kSizes) : std::span<const int>(kDense)) {
              const int start = n % (kMaxStart + 1);
              std::fill(got.begin(), got.end(), kSentinel);
              ShadeBatch bs = b;  // the multipliers start where the offsets do
              if (textured) {
                bs.tex_r += start;
                bs.tex_g += start;
                bs.tex_b += start;
                if (bs.tex_a) bs.tex_a += start;
                if (bs.tex_w) bs.tex_w += start;
              }
              shade_batch(bs, cs.dx.data() + start, cs.dy.data() + start, n, got.data());
              compared += n;
              int bad = 0;
              for (int i = 0; i < n && bad < 3; ++i) {
                if (got[i] != want[start + i]) {
                  ++bad;
                  ADD_FAILURE() << target << " " << mode_name(mode)
                                << (b.perspective ? " perspective" : " affine")
                                << (back ? " back" : " front")
                                << (infinite ? " eye-at-infinity" : " eye")
                                << (textured ? " textured" : "") << " case " << c << " n=" << n << " fragment " << i << " (dx " << cs.dx[start + i]
                                << ", dy " << cs.dy[start + i] << "): got 0x" << std::hex << got[i]
                                << ", want 0x" << want[start + i] << std::dec;
                }
              }
              EXPECT_EQ(got[n], kSentinel) << target << " wrote past n=" << n;
            }
          }
        }
      }
    }
  }
  set_simd_target("");
  EXPECT_GT(compared, count * 4000);
}

TEST(ShadeBatch, MatchesScalarOnEveryTargetPerspective) {
  check_all_targets(Interpolation::kPerspective, 1234u);
}

TEST(ShadeBatch, MatchesScalarOnEveryTargetAffine) {
  check_all_targets(Interpolation::kAffine, 98765u);
}

// With per-fragment base-colour multipliers (a base-colour texture's
// samples): base *= (tex_r, tex_g, tex_b, tex_a) before shading, exactly.
TEST(ShadeBatch, TexturedMatchesScalarOnEveryTargetPerspective) {
  check_all_targets(Interpolation::kPerspective, 4242u, true, 128);
}

TEST(ShadeBatch, TexturedMatchesScalarOnEveryTargetAffine) {
  check_all_targets(Interpolation::kAffine, 8484u, true, 128);
}

// The multiplication itself, by hand: unlit colour (0.5, 0.25, 1) times
// (0.5, 4, 0) is (0.25, 1, 0) -> sRGB (137, 255, 0) on every target, and a
// NaN multiplier gives 0 like a NaN colour.
TEST(ShadeBatch, TexturedUnlitByHand) {
  SetupTriangle tri;  // (its constructor leaves the fields to setup: set what is read)
  tri.back_facing = false;
  tri.inv_w = Plane{1.0f, 0.0f, 0.0f};
  tri.var[kVarColor] = Plane{0.5f, 0.0f, 0.0f};
  tri.var[kVarColor + 1] = Plane{0.25f, 0.0f, 0.0f};
  tri.var[kVarColor + 2] = Plane{1.0f, 0.0f, 0.0f};
  Lighting light;
  const float dx[2] = {0.0f, 1.0f}, dy[2] = {0.0f, 2.0f};
  const float tr[2] = {0.5f, NAN}, tg[2] = {4.0f, 1.0f}, tb[2] = {0.0f, 1.0f};
  const uint32_t want[2] = {0xFF00FF00u | uint32_t(encode_srgb8(0.25f)),
                            0xFF000000u | uint32_t(encode_srgb8(0.25f)) << 8 | 0xFF0000u};
  EXPECT_EQ(encode_srgb8(0.25f), 137);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (const bool perspective : {false, true}) {
      ShadeBatch b;
      b.tri = &tri;
      b.mode = Shading::kUnlit;
      b.perspective = perspective;
      b.lighting = &light;
      b.tex_r = tr;
      b.tex_g = tg;
      b.tex_b = tb;
      uint32_t got[2] = {};
      shade_batch(b, dx, dy, 2, got);
      EXPECT_EQ(got[0], want[0]) << target;
      EXPECT_EQ(got[1], want[1]) << target;
    }
  }
  set_simd_target("");
}

// ---- shade_block ------------------------------------------------------------

// The masks a block may come with: none, all, single pixels, whole rows and
// columns, checkerboards, the triangle-edge shapes (a staircase), holes, and
// random ones of several densities.
std::vector<uint64_t> block_masks(std::mt19937& rng) {
  std::vector<uint64_t> masks = {0,
                                 ~uint64_t{0},
                                 1,
                                 uint64_t{1} << 63,
                                 uint64_t{1} << 7,
                                 uint64_t{1} << 56,
                                 uint64_t{0xFF},
                                 uint64_t{0xFF} << 56,
                                 0x0101010101010101ull,
                                 0x8080808080808080ull,
                                 0xAA55AA55AA55AA55ull,
                                 0x55AA55AA55AA55AAull,
                                 0x00FF00FF00FF00FFull,
                                 0x0F0F0F0F0F0F0F0Full,
                                 0xF0F0F0F0F0F0F0F0ull,
                                 ~uint64_t{0} ^ (uint64_t{1} << 37)};
  uint64_t stair = 0;  // pixel (column, row) with column <= row
  for (int row = 0; row < 8; ++row) stair |= uint64_t((2u << row) - 1) << (8 * row);
  masks.push_back(stair);
  masks.push_back(~stair);
  std::uniform_int_distribution<int> bit(0, 63), row(0, 7);
  masks.push_back(uint64_t{1} << bit(rng));
  masks.push_back(uint64_t{0xFF} << (8 * row(rng)));
  std::uniform_int_distribution<uint64_t> any;
  masks.push_back(any(rng));
  masks.push_back(any(rng) & any(rng) & any(rng));  // sparse
  masks.push_back(any(rng) | any(rng) | any(rng));  // dense
  return masks;
}

// Every target: shade_block's block against shade_batch of the compacted
// mask, pixel by pixel, with the pixels outside the mask (and the bytes
// between rows, before and after the block) left at a sentinel.
void check_block_all_targets(Interpolation interpolation, uint32_t seed) {
  constexpr int kBlockCases = 24;
  const std::vector<Case> cases = make_cases(interpolation, seed, kBlockCases);
  const std::vector<std::string> targets = simd_targets();
  ASSERT_FALSE(targets.empty());
  std::mt19937 rng(seed ^ 0x5EEDu);
  constexpr uint8_t kSentinel = 0xA5;
  constexpr size_t kStrides[] = {32, 36, 44, 64, 1024};
  constexpr size_t kGuard = 16;  // sentinel bytes before and after the block
  std::vector<uint8_t> buffer;
  float dx[64], dy[64];
  uint32_t want[64];
  int compared = 0;
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    const Case& cs = cases[ci];
    const std::vector<uint64_t> masks = block_masks(rng);
    // A block of the bounding box, or (every fourth case) one far outside
    // it, where perspective 1/w changes sign and the varyings blow up.
    std::uniform_int_distribution<int> bx(cs.tri.min_x - 7, cs.tri.max_x);
    std::uniform_int_distribution<int> by(cs.tri.min_y - 7, cs.tri.max_y);
    int x0 = bx(rng), y0 = by(rng);
    if (ci % 4 == 3) {
      x0 += (ci % 8 == 3 ? -20000 : 20000);
      y0 += (ci % 8 == 3 ? 15000 : -15000);
    }
    const int32_t fx = int32_t(sample_fixed(x0) - cs.tri.x[0]);
    const int32_t fy = int32_t(sample_fixed(y0) - cs.tri.y[0]);
    for (const Shading mode : kModes) {
      const bool lit = mode == Shading::kBlinn || mode == Shading::kPhong;
      for (const bool back : {false, true}) {
        for (const bool infinite : {false, true}) {
          if (!lit && (back || infinite) && ci % 4 != 0) continue;
          SetupTriangle tri = cs.tri;
          tri.back_facing = back;
          ShadeBatch b;
          b.tri = &tri;
          b.mode = mode;
          b.perspective = interpolation == Interpolation::kPerspective;
          b.lighting = infinite ? &cs.lights.infinite : &cs.lights.finite;
          for (const std::string& target : targets) {
            ASSERT_TRUE(set_simd_target(target)) << target;
            for (size_t mi = 0; mi < masks.size(); ++mi) {
              const uint64_t mask = masks[mi];
              const size_t stride = kStrides[(ci + mi) % std::size(kStrides)];
              const size_t misalign = (ci + mi) % 5;  // 0..4 bytes: any alignment
              // The compacted list, as the tiled path builds it.
              int n = 0;
              for (uint64_t m = mask; m; m &= m - 1) {
                const int p = std::countr_zero(m);
                dx[n] = float(fx + 256 * (p % 8)) * (1.0f / 256);
                dy[n] = float(fy + 256 * (p / 8)) * (1.0f / 256);
                ++n;
              }
              shade_batch(b, dx, dy, n, want);
              buffer.assign(kGuard + misalign + 7 * stride + 32 + kGuard, kSentinel);
              uint8_t* block = buffer.data() + kGuard + misalign;
              shade_block(b, fx, fy, mask, block, stride);
              compared += n;
              // Expected bytes of the whole buffer.
              int k = 0, bad = 0;
              for (size_t i = 0; i < buffer.size() && bad < 3; ++i) {
                const ptrdiff_t off = ptrdiff_t(i) - ptrdiff_t(kGuard + misalign);
                uint8_t expect = kSentinel;
                int pixel = -1;
                if (off >= 0 && size_t(off) % stride < 32 && size_t(off) / stride < 8) {
                  const int p = int(size_t(off) / stride) * 8 + int(size_t(off) % stride) / 4;
                  if (mask >> p & 1) {
                    pixel = p;
                    k = std::popcount(mask & ((uint64_t{1} << p) - 1));
                    expect = uint8_t(want[k] >> (8 * (size_t(off) % 4)));
                  }
                }
                if (buffer[i] != expect) {
                  ++bad;
                  ADD_FAILURE() << target << " " << mode_name(mode)
                                << (b.perspective ? " perspective" : " affine")
                                << (back ? " back" : " front")
                                << (infinite ? " eye-at-infinity" : " eye") << " case " << ci
                                << " mask 0x" << std::hex << mask << std::dec << " stride "
                                << stride << " misalign " << misalign << ": byte " << i
                                << (pixel >= 0 ? " of pixel " + std::to_string(pixel)
                                               : std::string(" outside the mask"))
                                << " is " << int(buffer[i]) << ", want " << int(expect);
                }
              }
            }
          }
        }
      }
    }
  }
  set_simd_target("");
  EXPECT_GT(compared, 100000);
}

TEST(ShadeBlock, MatchesShadeBatchOnEveryTargetPerspective) {
  check_block_all_targets(Interpolation::kPerspective, 2468u);
}

TEST(ShadeBlock, MatchesShadeBatchOnEveryTargetAffine) {
  check_block_all_targets(Interpolation::kAffine, 13579u);
}

// A full block against the scalar path directly (shade_fragment at each
// pixel's offset_x/offset_y), so that the chain shade_block = shade_batch =
// scalar is checked end to end on every target.
// shade_owners: fragments of up to OwnerTable::kCapacity triangles on one
// list, each coloured as shade_batch colours it with its own triangle (the
// scalar statement above has no constant normal or colour; shade_batch,
// checked against it, reads those as the pipeline does), on every target: runs of 1 to 40 fragments a triangle (a vector spans
// several), triangles facing either way, some with a constant normal or a
// constant colour as setup stores them (plane (value, 0, 0)), and lights
// and eyes from several cases (the eye on a surface, L + V = 0).
TEST(ShadeOwners, EachFragmentAsItsTriangleAloneOnEveryTarget) {
  const std::vector<Case> cases = make_cases(Interpolation::kPerspective, 9191u, 40);
  std::mt19937 rng(5150);
  std::vector<SetupTriangle> tris;
  for (size_t k = 0; k < cases.size(); ++k) {
    SetupTriangle t = cases[k].tri;
    t.back_facing = (rng() & 1) != 0;
    if (k % 5 == 1) {
      t.constant_color = true;
      for (int c = 0; c < 4; ++c) t.var[kVarColor + c] = Plane{float(int(rng() % 9)) / 8.0f - 0.25f, 0.0f, 0.0f};
    }
    if (k % 3 == 2) {
      t.constant_normal = true;
      for (int c = 0; c < 3; ++c) t.var[kVarNormal + c] = Plane{float(int(rng() % 7)) / 3.0f - 1.0f, 0.0f, 0.0f};
    }
    tris.push_back(t);
  }
  int compared = 0;
  for (const size_t light_case : {size_t(0), size_t(6), size_t(7), size_t(13)}) {
    const Lighting& lighting = cases[light_case].lights.finite;
    for (size_t first = 0; first < tris.size(); first += OwnerTable::kCapacity / 2) {
      // The list: triangles first .. first + kCapacity - 1 (or to the end).
      OwnerTable table;
      std::vector<int32_t> owner;
      std::vector<float> dx, dy;
      struct Run {
        size_t k;
        int start, n;
      };
      std::vector<Run> runs;
      for (size_t k = first; k < std::min(tris.size(), first + OwnerTable::kCapacity); ++k) {
        const int index = add_owner(table, tris[k]);
        const int n = 1 + int(rng() % 40), from = int(rng() % 100);
        runs.push_back(Run{k, int(dx.size()), n});
        for (int i = 0; i < n; ++i) {
          owner.push_back(index);
          dx.push_back(cases[k].dx[size_t(from + i)]);
          dy.push_back(cases[k].dy[size_t(from + i)]);
        }
      }
      ShadeBatch b;
      b.mode = Shading::kBlinn;
      b.perspective = true;
      b.lighting = &lighting;
      ASSERT_TRUE(shade_owners_serves(b));
      const int total = int(dx.size());
      for (const std::string& target : simd_targets()) {
        ASSERT_TRUE(set_simd_target(target)) << target;
        // shade_owners over the whole list against shade_batch run by run,
        // with the same lists (`lists`: b, with texture multipliers and w
        // per fragment or without).
        auto check = [&](const ShadeBatch& lists, const char* what) {
          std::vector<uint32_t> want(static_cast<size_t>(total));
          for (const Run& r : runs) {
            ShadeBatch one = lists;
            one.tri = &tris[r.k];
            if (one.tex_r) one.tex_r += r.start, one.tex_g += r.start, one.tex_b += r.start, one.tex_w += r.start;
            shade_batch(one, dx.data() + r.start, dy.data() + r.start, r.n, want.data() + r.start);
          }
          std::vector<uint32_t> got(size_t(total) + 1, 0xDEADBEEFu);
          shade_owners(lists, table, owner.data(), dx.data(), dy.data(), total, got.data());
          int bad = 0;
          for (int i = 0; i < total && bad < 3; ++i) {
            if (got[size_t(i)] != want[size_t(i)]) {
              ++bad;
              ADD_FAILURE() << target << what << " light of case " << light_case << " fragment " << i
                            << " of triangle " << first + size_t(owner[size_t(i)]) << ": got 0x" << std::hex
                            << got[size_t(i)] << ", want 0x" << want[size_t(i)] << std::dec;
            }
          }
          EXPECT_EQ(got[size_t(total)], 0xDEADBEEFu) << target << what << " wrote past the list";
          compared += total;
        };
        check(b, "");
        // With a base-colour multiplier and w per fragment (a textured
        // list's).
        std::vector<float> tex[3], tw;
        std::mt19937 trng(uint32_t(first) * 31u + uint32_t(light_case));
        for (auto& c : tex) {
          for (int i = 0; i < total; ++i) c.push_back(float(trng() % 1025) / 1024.0f);
          c.resize(size_t(total) + 16, 0.0f);  // (masked loads may read a vector past the list)
        }
        for (int i = 0; i < total; ++i) {
          const SetupTriangle& t = tris[runs[0].k + size_t(owner[size_t(i)])];
          tw.push_back(1.0f / t.inv_w.at(dx[size_t(i)], dy[size_t(i)]));
        }
        tw.resize(size_t(total) + 16, 0.0f);
        ShadeBatch tb = b;
        tb.tex_r = tex[0].data();
        tb.tex_g = tex[1].data();
        tb.tex_b = tex[2].data();
        tb.tex_w = tw.data();
        check(tb, " textured,");
      }
    }
  }
  set_simd_target("");
  EXPECT_GT(compared, 5000);
  // The modes it does not serve.
  ShadeBatch other;
  other.lighting = &cases[0].lights.finite;
  other.mode = Shading::kPhong;
  EXPECT_FALSE(shade_owners_serves(other));
  other.mode = Shading::kBlinn;
  other.perspective = false;
  EXPECT_FALSE(shade_owners_serves(other));
  other.perspective = true;
  other.lighting = &cases[0].lights.infinite;
  EXPECT_FALSE(shade_owners_serves(other));
}

TEST(ShadeBlock, FullBlockMatchesScalar) {
  const std::vector<Case> cases = make_cases(Interpolation::kPerspective, 777u, 8);
  for (const Case& cs : cases) {
    const int x0 = cs.tri.min_x, y0 = cs.tri.min_y;
    const int32_t fx = int32_t(sample_fixed(x0) - cs.tri.x[0]);
    const int32_t fy = int32_t(sample_fixed(y0) - cs.tri.y[0]);
    float dx[64], dy[64];
    for (int p = 0; p < 64; ++p) {
      dx[p] = float(sample_fixed(x0 + p % 8) - cs.tri.x[0]) * (1.0f / kSubpixelScale);
      dy[p] = float(sample_fixed(y0 + p / 8) - cs.tri.y[0]) * (1.0f / kSubpixelScale);
    }
    for (const Shading mode : kModes) {
      ShadeBatch b;
      b.tri = &cs.tri;
      b.mode = mode;
      b.lighting = &cs.lights.finite;
      uint32_t want[64];
      shade_scalar(b, dx, dy, 64, want);
      for (const std::string& target : simd_targets()) {
        ASSERT_TRUE(set_simd_target(target));
        uint32_t got[64];
        shade_block(b, fx, fy, ~uint64_t{0}, reinterpret_cast<uint8_t*>(got), 32);
        for (int p = 0; p < 64; ++p)
          EXPECT_EQ(got[p], want[p]) << target << " " << mode_name(mode) << " pixel " << p;
      }
    }
  }
  set_simd_target("");
}

// sRGB encoding of a linear value, from the curve in double.
int srgb8_of(double linear) {
  linear = std::min(std::max(linear, 0.0), 1.0);
  const double e =
      linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
  return int(std::floor(e * 255.0 + 0.5));
}

// One triangle with the same varyings at every corner (affine: the planes
// are exactly constant), shaded by hand: the kernel must give the known
// Blinn-Phong colour on every target, not only agree with the scalar path.
TEST(ShadeBatch, HandComputedBlinnPhong) {
  ClipVertex v[3];
  const glm::vec4 clip[3] = {
      {-0.5f, -0.5f, 0.0f, 1.0f}, {0.5f, -0.5f, 0.0f, 1.0f}, {0.0f, 0.5f, 0.0f, 1.0f}};
  const glm::vec3 normal(0.0f, 5.0f, 12.0f);  // |n| = 13
  const glm::vec3 position(0.0f, 0.0f, -1.0f);
  const glm::vec4 colour(0.1f, 0.3f, 0.5f, 1.0f);
  for (int i = 0; i < 3; ++i) {
    v[i].clip = clip[i];
    for (float& x : v[i].var) x = 0.0f;
    for (int k = 0; k < 3; ++k) v[i].var[kVarNormal + k] = normal[k];
    for (int k = 0; k < 3; ++k) v[i].var[kVarPosition + k] = position[k];
    for (int k = 0; k < 4; ++k) v[i].var[kVarColor + k] = colour[k];
  }
  SetupParams params;
  params.width = params.height = 64;
  params.interpolation = Interpolation::kAffine;
  SetupTriangle tri;
  ASSERT_EQ(setup_triangle(v[0], v[1], v[2], params, tri), SetupResult::kKept);

  // Eye at infinity: L = V = H = (0, 0, 1); N.L = N.H = 12/13.
  Lighting inf;
  inf.light_dir = glm::vec3(0.0f, 0.0f, 1.0f);
  inf.eye_at_infinity = true;
  // Finite eye at (0, 4, 3): V = (0, 4, 4) / |.|, H = normalize(L + V).
  Lighting fin = inf;
  fin.eye_at_infinity = false;
  fin.eye = glm::vec3(0.0f, 4.0f, 3.0f);

  const auto expected = [&](const glm::dvec3& view) {
    const glm::dvec3 n(0.0, 5.0 / 13.0, 12.0 / 13.0), l(0.0, 0.0, 1.0);
    const glm::dvec3 h = glm::normalize(l + view);
    const double ndotl = glm::dot(n, l);
    const double spec = 0.3 * std::pow(glm::dot(n, h), 32.0);
    uint32_t px = 0xFF000000u;
    for (int k = 0; k < 3; ++k) {
      const double c = double(colour[k]) * (0.1 + ndotl) + spec;
      px |= uint32_t(srgb8_of(c)) << (8 * k);
    }
    return px;
  };
  const uint32_t want_inf = expected(glm::dvec3(0.0, 0.0, 1.0));
  const uint32_t want_fin = expected(glm::normalize(glm::dvec3(0.0, 4.0, 4.0)));
  // Sanity of the arithmetic above: red = 0.1 (0.1 + 12/13) + 0.3 (12/13)^32
  // = 0.1255, sRGB 99.26 -> 99; the finite eye adds 0.29998 of specular.
  EXPECT_EQ(want_inf, 0xFFC19B63u);  // (99, 155, 193)
  EXPECT_EQ(want_fin, 0xFFE9CCAAu);  // (170, 204, 233)

  const float dx[5] = {0.0f, 1.5f, 3.25f, 7.0f, 9.5f};
  const float dy[5] = {0.0f, 2.0f, 4.5f, 6.0f, 1.0f};
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (const bool finite : {false, true}) {
      ShadeBatch b;
      b.tri = &tri;
      b.mode = Shading::kBlinn;
      b.perspective = false;
      b.lighting = finite ? &fin : &inf;
      uint32_t got[5] = {};
      shade_batch(b, dx, dy, 5, got);
      for (int i = 0; i < 5; ++i)
        EXPECT_EQ(got[i], finite ? want_fin : want_inf)
            << target << (finite ? " finite eye" : " eye at infinity");
    }
    // kNormal: (0, 5, 12) / 13 * 0.5 + 0.5 -> (128, 177.04, 245.69) -> 128, 177, 245.
    ShadeBatch b;
    b.tri = &tri;
    b.mode = Shading::kNormal;
    b.perspective = false;
    b.lighting = &inf;
    uint32_t got = 0;
    shade_batch(b, dx, dy, 1, &got);
    EXPECT_EQ(got, 0xFFF5B180u) << target;
  }
  set_simd_target("");
}

// The sRGB encode on its own, against encode_srgb8 at every value where it
// could go wrong: each threshold and its neighbouring floats, the edges of
// encode_srgb8's buckets and of the kernel's own (2^15 float steps), random
// floats of [0, 1] and the specials. The colour planes are set by hand so
// that red is dx and green is dy, exactly.
TEST(ShadeBatch, SrgbEncodeMatchesAtEveryThreshold) {
  std::vector<float> values = {0.0f,
                               -0.0f,
                               1.0f,
                               std::nextafter(1.0f, 2.0f),
                               std::nextafter(1.0f, 0.0f),
                               2.0f,
                               -1.0f,
                               INFINITY,
                               -INFINITY,
                               NAN,
                               1e-45f,
                               1.17549435e-38f,
                               1e-30f,
                               0.5f,
                               1e30f,
                               -1e-45f};
  const auto around = [&](float v) {
    float lo = v, hi = v;
    values.push_back(v);
    for (int i = 0; i < 2; ++i) {
      lo = std::nextafter(lo, -1.0f);
      hi = std::nextafter(hi, 2.0f);
      values.push_back(lo);
      values.push_back(hi);
    }
  };
  const float* threshold = srgb8_thresholds();
  for (int k = 0; k < 255; ++k) around(threshold[k]);
  for (int b = 0; b <= 4096; ++b) around(float(b) / 4096.0f);
  for (uint32_t bits = 0x38000000u; bits <= 0x3F800000u; bits += 1u << 15) {
    float f;
    std::memcpy(&f, &bits, 4);
    around(f);
  }
  std::mt19937 rng(4321u);
  std::uniform_int_distribution<uint32_t> any(0u, 0x3F800000u);
  for (int i = 0; i < 100000; ++i) {
    const uint32_t bits = any(rng);
    float f;
    std::memcpy(&f, &bits, 4);
    values.push_back(f);
  }
  if (values.size() % 2) values.push_back(0.25f);
  const int n = int(values.size() / 2);
  std::vector<float> dx(n), dy(n);
  for (int i = 0; i < n; ++i) {
    dx[i] = values[2 * i];
    dy[i] = values[2 * i + 1];
  }

  SetupTriangle tri;  // (its constructor leaves the fields to setup: set what is read)
  tri.back_facing = false;
  tri.inv_w = Plane{1.0f, 0.0f, 0.0f};
  tri.var[kVarColor] = Plane{0.0f, 1.0f, 0.0f};      // red = dx
  tri.var[kVarColor + 1] = Plane{0.0f, 0.0f, 1.0f};  // green = dy
  tri.var[kVarColor + 2] = Plane{0.0f, 1.0f, 0.0f};  // blue = dx
  std::vector<uint32_t> want(n), affine(n), got(n);
  for (int i = 0; i < n; ++i) {
    // Plane::at, as the scalar path evaluates it (0 * inf is NaN there too).
    affine[i] = 0xFF000000u | uint32_t(encode_srgb8(tri.var[kVarColor].at(dx[i], dy[i]))) |
                uint32_t(encode_srgb8(tri.var[kVarColor + 1].at(dx[i], dy[i]))) << 8 |
                uint32_t(encode_srgb8(tri.var[kVarColor + 2].at(dx[i], dy[i]))) << 16;
  }
  Lighting light;
  for (const bool perspective : {false, true}) {
    ShadeBatch b;
    b.tri = &tri;
    b.mode = Shading::kUnlit;
    b.perspective = perspective;
    b.lighting = &light;
    // Perspective: w = 1 / 1, except where an infinite offset makes 1/w NaN.
    shade_scalar(b, dx.data(), dy.data(), n, want.data());
    if (!perspective) {
      EXPECT_TRUE(want == affine);
    }
    // The table read by gathers alone and by loads and permutations where
    // the entries are close (the values above are sorted in runs, so both
    // ways are taken), whichever this CPU would pick.
    for (const int gathers : {0, 1}) {
      set_srgb_gathers_for_test(gathers);
      for (const std::string& target : simd_targets()) {
        ASSERT_TRUE(set_simd_target(target));
        std::fill(got.begin(), got.end(), 0u);
        shade_batch(b, dx.data(), dy.data(), n, got.data());
        int bad = 0;
        for (int i = 0; i < n && bad < 10; ++i) {
          if (got[i] != want[i]) {
            ++bad;
            ADD_FAILURE() << target << (perspective ? " perspective" : " affine") << " gathers " << gathers
                          << " fragment " << i << ": dx " << dx[i] << " dy " << dy[i] << ": got 0x" << std::hex
                          << got[i] << ", want 0x" << want[i] << std::dec;
          }
        }
      }
    }
    set_srgb_gathers_for_test(-1);
  }
  set_simd_target("");
}

// NaN and out-of-range colours clamp like encode_srgb8: NaN and negative to
// 0, anything above 1 to 255.
TEST(ShadeBatch, UnlitClampsNanAndRange) {
  ClipVertex v[3];
  const glm::vec4 clip[3] = {
      {-0.5f, -0.5f, 0.0f, 1.0f}, {0.5f, -0.5f, 0.0f, 1.0f}, {0.0f, 0.5f, 0.0f, 1.0f}};
  for (int i = 0; i < 3; ++i) {
    v[i].clip = clip[i];
    for (float& x : v[i].var) x = 0.0f;
    v[i].var[kVarColor] = NAN;
    v[i].var[kVarColor + 1] = -2.0f;
    v[i].var[kVarColor + 2] = 3.0f;
  }
  SetupParams params;
  params.width = params.height = 64;
  SetupTriangle tri;
  ASSERT_EQ(setup_triangle(v[0], v[1], v[2], params, tri), SetupResult::kKept);
  Lighting light;
  const float dx[3] = {0.0f, 1.0f, 2.0f}, dy[3] = {0.0f, 0.5f, 1.0f};
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    ShadeBatch b;
    b.tri = &tri;
    b.mode = Shading::kUnlit;
    b.lighting = &light;
    uint32_t got[3] = {};
    shade_batch(b, dx, dy, 3, got);
    for (uint32_t px : got) EXPECT_EQ(px, 0xFFFF0000u) << target;
  }
  set_simd_target("");
}

}  // namespace
}  // namespace catmull::detail
