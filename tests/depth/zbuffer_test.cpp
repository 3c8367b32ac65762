// The z-buffer (conventions.md, "Space and camera" and "Polygon offset"):
// draw-order independence, the precision reversed-Z exists for, its own
// projection (never 1 - d), every depth function, depth writes, and
// polygon offset in both depth modes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "setup/triangle_setup.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

constexpr DepthMode kModes[] = {DepthMode::kReversed, DepthMode::kStandard};

const char* name_of(DepthMode m) { return m == DepthMode::kReversed ? "reversed" : "standard"; }

Framebuffer render(const Scene& scene, const Camera& camera, RenderOptions options, RenderStats* stats = nullptr) {
  Framebuffer fb;
  Renderer renderer;
  options.shading = Shading::kUnlit;
  const Result<RenderStats> result = renderer.render(scene, camera, options, fb);
  EXPECT_TRUE(result.ok()) << (result ? "" : result.error().message);
  if (result && stats) *stats = result.value();
  return fb;
}

Scene scene_of(Mesh mesh) {
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

// Float spacing above |x| (at least that of the smallest normal float).
double ulp(double x) {
  const float a = std::max(float(std::fabs(x)), std::numeric_limits<float>::min());
  return double(std::nextafter(a, INFINITY)) - double(a);
}

// ---- (a) draw-order independence ---------------------------------------------

// 3000 triangles, each parallel to the image plane at its own eye depth
// (1.5 to 48 units, 0.0155 apart: at least 10 float ulps apart in either
// depth mode, so no sample ever sees two equal depths), overlapping heavily.
// Without ties, the nearest triangle wins whatever the order.
Mesh layered_triangles(uint32_t seed) {
  constexpr int kCount = 3000;
  std::mt19937 rng(seed);
  auto unit = [&] { return float(rng() >> 8) * 0x1p-24f; };
  std::vector<int> layer(kCount);
  std::iota(layer.begin(), layer.end(), 0);
  for (int i = kCount - 1; i > 0; --i) std::swap(layer[size_t(i)], layer[rng() % uint32_t(i + 1)]);
  const Camera camera = test::soup_camera();
  const float tan_half = std::tan(camera.view_angle_deg * 0.5f * 3.14159265f / 180.0f);
  Mesh mesh;
  for (int t = 0; t < kCount; ++t) {
    const float d = 1.5f + 0.0155f * float(layer[size_t(t)]);
    const float h = d * tan_half;  // half the visible height at d
    const float z = camera.position.z - d;
    const float cx = (unit() * 2.0f - 1.0f) * h * 1.33f, cy = (unit() * 2.0f - 1.0f) * h;
    const float size = (0.02f + 0.3f * unit()) * h;
    for (int k = 0; k < 3; ++k) {
      mesh.indices.push_back(uint32_t(mesh.positions.size()));
      const float x = cx + size * (unit() * 2.0f - 1.0f);
      const float y = cy + size * (unit() * 2.0f - 1.0f);
      mesh.positions.emplace_back(x, y, z);
    }
  }
  return mesh;
}

// The mesh with its triangles in the order `order` (new triangle k is old
// triangle order[k]).
Mesh reordered(const Mesh& mesh, const std::vector<uint32_t>& order) {
  Mesh out = mesh;
  for (size_t k = 0; k < order.size(); ++k) {
    for (int c = 0; c < 3; ++c) out.indices[3 * k + size_t(c)] = mesh.indices[3 * order[k] + size_t(c)];
  }
  return out;
}

TEST(ZBufferOrder, ShuffledAndReversedOrderGiveSameImage) {
  const Mesh mesh = layered_triangles(7);
  const size_t n = mesh.triangle_count();
  std::vector<uint32_t> reverse(n), shuffle(n);
  for (size_t i = 0; i < n; ++i) reverse[i] = uint32_t(n - 1 - i);
  std::iota(shuffle.begin(), shuffle.end(), 0u);
  std::mt19937 rng(99);
  for (size_t i = n - 1; i > 0; --i) std::swap(shuffle[i], shuffle[rng() % uint32_t(i + 1)]);

  for (DepthMode mode : kModes) {
    RenderOptions options;
    options.width = 320;
    options.height = 240;
    options.depth_mode = mode;
    options.aovs = kAovId | kAovOverdraw;
    const Framebuffer ref = render(scene_of(mesh), test::soup_camera(), options);
    uint32_t max_overdraw = 0;
    for (uint32_t o : ref.overdraw) max_overdraw = std::max(max_overdraw, o);
    EXPECT_GE(max_overdraw, 10u) << "the layers overlap";

    for (const std::vector<uint32_t>* order : {&reverse, &shuffle}) {
      const Framebuffer got = render(scene_of(reordered(mesh, *order)), test::soup_camera(), options);
      size_t differ = 0;
      for (size_t p = 0; p < ref.pixel_count(); ++p) {
        const uint32_t mapped = got.id[p] == kNoTriangle ? kNoTriangle : (*order)[got.id[p]];
        differ += mapped != ref.id[p];
      }
      EXPECT_EQ(differ, 0u) << name_of(mode) << (order == &reverse ? " reversed order" : " shuffled order");
      EXPECT_EQ(got.zbuffer, ref.zbuffer) << name_of(mode);
    }
  }
}

// ---- (b) reversed-Z precision -------------------------------------------------

// Near 0.1, far 10000, two parallel planes 0.01 apart about 1000 units
// away, tilted 20 degrees so that depth varies over the image. Standard
// depth cannot separate them: 0.01 at 1000 units moves d by ~1e-9, a
// sixtieth of a float ulp near 1. Reversed-Z (d ~ n / z in float32, where
// floats are dense) separates them by ~100 ulps.
Camera far_camera() {
  Camera camera;
  camera.position = glm::vec3(0.0f);
  camera.focal_point = glm::vec3(0.0f, 0.0f, -1.0f);
  camera.near = 0.1f;
  camera.far = 10000.0f;
  camera.view_angle_deg = 45.0f;
  return camera;
}

// The plane through (0, 0, -1000) + offset * normal, as a 3000 x 3000 quad
// that fills the view.
Mesh tilted_plane(double offset) {
  const double tilt = 20.0 * 3.14159265358979323846 / 180.0;
  const glm::dvec3 normal(0.0, std::sin(tilt), std::cos(tilt));  // towards the eye
  const glm::dvec3 along(0.0, std::cos(tilt), -std::sin(tilt));  // in the plane, up and away
  const glm::dvec3 across(1.0, 0.0, 0.0);
  const glm::dvec3 centre = glm::dvec3(0.0, 0.0, -1000.0) + offset * normal;
  Mesh m;
  for (const glm::dvec2& c : {glm::dvec2(-1500, -1500), glm::dvec2(1500, -1500), glm::dvec2(1500, 1500),
                              glm::dvec2(-1500, 1500)}) {
    m.positions.emplace_back(centre + c.x * across + c.y * along);
  }
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

constexpr double kPlaneGap = 0.01;

// Each plane rendered alone: the fraction of pixels where the farther
// plane's stored depth is not strictly farther than the nearer one's.
TEST(ZBufferPrecision, OnlyReversedStoresTheTwoPlanesApart) {
  double unresolved[2] = {0, 0};
  for (int m = 0; m < 2; ++m) {
    RenderOptions options;
    options.width = 256;
    options.height = 256;
    options.depth_mode = kModes[m];
    const bool rev = kModes[m] == DepthMode::kReversed;
    const Framebuffer near_fb = render(scene_of(tilted_plane(0.0)), far_camera(), options);
    const Framebuffer far_fb = render(scene_of(tilted_plane(-kPlaneGap)), far_camera(), options);
    size_t bad = 0;
    for (size_t p = 0; p < near_fb.pixel_count(); ++p) {
      const float dn = near_fb.zbuffer[p], df = far_fb.zbuffer[p];
      bad += rev ? !(df < dn) : !(df > dn);
    }
    unresolved[m] = double(bad) / double(near_fb.pixel_count());
  }
  EXPECT_GT(unresolved[1], 0.10) << "standard depth should not resolve 0.01 at 1000 units";
  EXPECT_EQ(unresolved[0], 0.0) << "reversed-Z should resolve every pixel";
}

// Both planes in one image, the farther one drawn last, with the mode's
// non-strict test (LEQUAL standard, GEQUAL reversed: with a strict test a
// tie keeps whatever came first, and draw order would hide the lost
// precision). Standard depth lets the farther plane through on many
// pixels; reversed-Z on none.
TEST(ZBufferPrecision, ReversedSeparatesPlanesStandardCannot) {
  Scene scene;
  scene.meshes.push_back(tilted_plane(0.0));         // ids 0, 1: the nearer plane
  scene.meshes.push_back(tilted_plane(-kPlaneGap));  // ids 2, 3: farther, drawn last
  double wrong_fraction[2] = {0, 0};
  for (int m = 0; m < 2; ++m) {
    RenderOptions options;
    options.width = 256;
    options.height = 256;
    options.depth_mode = kModes[m];
    options.depth_func = kModes[m] == DepthMode::kReversed ? DepthFunc::kGEqual : DepthFunc::kLEqual;
    options.aovs = kAovId;
    const Framebuffer fb = render(scene, far_camera(), options);
    size_t covered = 0, wrong = 0;
    for (uint32_t id : fb.id) {
      covered += id != kNoTriangle;
      wrong += id == 2 || id == 3;
    }
    EXPECT_EQ(covered, fb.pixel_count()) << "the planes fill the image";
    wrong_fraction[m] = double(wrong) / double(covered);
  }
  const double reversed = wrong_fraction[0], standard = wrong_fraction[1];
  EXPECT_GT(standard, 0.10) << "standard depth should z-fight";
  EXPECT_LT(reversed, 0.001) << "reversed-Z should keep the nearer plane";
  EXPECT_GT(standard - reversed, 0.09);
}

// ---- (c) reversed-Z's own projection -------------------------------------------

// clip z / w of projection_matrix equals n (f - z) / (z (f - n)) for eye
// distance z, to float32 precision: the error allowed is that of rounding
// the two matrix entries and the two operations, relative to the terms'
// size (z_clip = m22 (-z) + m32 cancels as z approaches f).
TEST(ZBufferReversedProjection, MatrixGivesNFminusZOverZFminusN) {
  Camera camera;
  camera.near = 0.1f;
  camera.far = 10000.0f;
  const double n = camera.near, f = camera.far;
  for (DepthMode mode : kModes) {
    const glm::mat4 p = projection_matrix(camera, 3, 2, mode);
    for (double z : {0.1, 0.25, 1.0, 3.0, 10.0, 100.0, 1000.0, 5000.0, 9999.0, 10000.0}) {
      const glm::vec4 c = transform_to_clip(p, glm::vec3(0.0f, 0.0f, float(-z)));
      EXPECT_EQ(c.w, float(z));
      const double got = double(c.z / c.w);
      const double want_rev = n * (f - z) / (z * (f - n));
      const double want_std = (f + n) / (f - n) - 2.0 * f * n / ((f - n) * z);  // z_ndc
      const double want = mode == DepthMode::kReversed ? want_rev : want_std;
      const double terms = (std::fabs(double(p[2][2]) * z) + std::fabs(double(p[3][2]))) / z;
      const double tol = 4.0 * 0x1p-24 * terms + 2.0 * ulp(want);
      EXPECT_NEAR(got, want, tol) << name_of(mode) << " z = " << z;
    }
  }
  // Near maps to 1 and far to 0.
  const glm::mat4 p = projection_matrix(camera, 3, 2, DepthMode::kReversed);
  const glm::vec4 at_near = transform_to_clip(p, glm::vec3(0.0f, 0.0f, -camera.near));
  const glm::vec4 at_far = transform_to_clip(p, glm::vec3(0.0f, 0.0f, -camera.far));
  EXPECT_NEAR(at_near.z / at_near.w, 1.0f, 1e-6f);
  EXPECT_NEAR(at_far.z / at_far.w, 0.0f, 1e-9f);
}

// Infinite far plane: clip z = n, so d = n / z, exact to one rounding.
TEST(ZBufferReversedProjection, InfiniteFarGivesNOverZ) {
  Camera camera;
  camera.near = 0.1f;
  camera.far = std::numeric_limits<float>::infinity();
  const glm::mat4 p = projection_matrix(camera, 1, 1, DepthMode::kReversed);
  for (float z : {0.1f, 1.0f, 7.0f, 1000.0f, 1e6f}) {
    const glm::vec4 c = transform_to_clip(p, glm::vec3(0.0f, 0.0f, -z));
    EXPECT_EQ(c.z, camera.near);
    EXPECT_EQ(c.z / c.w, camera.near / z);
  }
}

// The z-buffer of a plane 1000 units away holds n (f - z) / (z (f - n))
// (double, within 4 ulps), and not 1 - d_standard, which in float32 lands
// hundreds of ulps away: the test can tell the two apart.
TEST(ZBufferReversedProjection, StoredDepthIsTheFormulaNotOneMinusStandard) {
  Camera camera;
  camera.position = glm::vec3(0.0f);
  camera.focal_point = glm::vec3(0.0f, 0.0f, -1.0f);
  camera.near = 0.1f;
  camera.far = 10000.0f;
  Mesh wall;
  wall.positions = {{-5000.0f, -5000.0f, -1000.0f}, {5000.0f, -5000.0f, -1000.0f},
                    {5000.0f, 5000.0f, -1000.0f}, {-5000.0f, 5000.0f, -1000.0f}};
  wall.indices = {0, 1, 2, 0, 2, 3};
  const Scene scene = scene_of(wall);
  RenderOptions options;
  options.width = 64;
  options.height = 64;
  options.depth_mode = DepthMode::kReversed;
  const float d_rev = render(scene, camera, options).zbuffer[32 * 64 + 32];
  options.depth_mode = DepthMode::kStandard;
  const float d_std = render(scene, camera, options).zbuffer[32 * 64 + 32];

  const double n = camera.near, f = camera.far, z = 1000.0;
  const double want = n * (f - z) / (z * (f - n));
  const double unit = ulp(want);
  EXPECT_LE(std::fabs(d_rev - want), 4.0 * unit) << "reversed z-buffer vs formula, in ulps: "
                                                 << (d_rev - want) / unit;
  const float one_minus = 1.0f - d_std;
  EXPECT_GT(std::fabs(one_minus - want), 100.0 * unit) << "1 - d_standard would be indistinguishable";
  EXPECT_NE(d_rev, one_minus);
  // The standard value itself is right: d = f (z - n) / (z (f - n)).
  EXPECT_NEAR(d_std, f * (z - n) / (z * (f - n)), 4.0 * ulp(d_std));
}

// ---- (d) depth functions and depth writes ---------------------------------------

// Three quads on a 16x16 NDC image, edges on pixel boundaries (coverage
// exact), drawn in order A, B, C: A at z_ndc 0, B at z_ndc 0.5 (farther),
// C at z_ndc 0 (equal to A). Every pixel is checked against a model of the
// depth test written from conventions.md ("LESS means stored-new <
// stored-old, whatever the mode").
struct Quad {
  int x0, y0, x1, y1;  // pixel rectangle [x0, x1) x [y0, y1)
  float z_ndc;
};
constexpr Quad kQuads[] = {{0, 0, 10, 10, 0.0f}, {6, 0, 16, 10, 0.5f}, {3, 6, 13, 16, 0.0f}};
constexpr int kSide = 16;

Mesh quads_mesh() {
  Mesh mesh;
  for (const Quad& q : kQuads) {
    const uint32_t b = uint32_t(mesh.positions.size());
    auto ndc = [](int xw, int yw, float z) {
      return glm::vec3(float(xw) / 8.0f - 1.0f, 1.0f - float(yw) / 8.0f, z);  // exact
    };
    mesh.positions.push_back(ndc(q.x0, q.y0, q.z_ndc));
    mesh.positions.push_back(ndc(q.x1, q.y0, q.z_ndc));
    mesh.positions.push_back(ndc(q.x1, q.y1, q.z_ndc));
    mesh.positions.push_back(ndc(q.x0, q.y1, q.z_ndc));
    mesh.indices.insert(mesh.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
  return mesh;
}

bool model_passes(DepthFunc func, float incoming, float stored) {
  switch (func) {
    case DepthFunc::kNever: return false;
    case DepthFunc::kLess: return incoming < stored;
    case DepthFunc::kLEqual: return incoming <= stored;
    case DepthFunc::kEqual: return incoming == stored;
    case DepthFunc::kGreater: return incoming > stored;
    case DepthFunc::kGEqual: return incoming >= stored;
    case DepthFunc::kAlways: return true;
  }
  return false;
}

TEST(ZBufferDepthFunc, EveryFunctionBothModesWithAndWithoutWrites) {
  const Scene scene = scene_of(quads_mesh());
  const DepthFunc funcs[] = {DepthFunc::kNever,   DepthFunc::kLess,   DepthFunc::kLEqual, DepthFunc::kEqual,
                             DepthFunc::kGreater, DepthFunc::kGEqual, DepthFunc::kAlways};
  for (DepthMode mode : kModes) {
    // --ndc: standard stores (z + 1) / 2 and clears to 1; reversed stores
    // (1 - z) / 2 and clears to 0.
    const bool rev = mode == DepthMode::kReversed;
    const float clear = rev ? 0.0f : 1.0f;
    for (DepthFunc func : funcs) {
      for (bool write : {true, false}) {
        RenderOptions options;
        options.width = kSide;
        options.height = kSide;
        options.ndc = true;
        options.depth_mode = mode;
        options.depth_func = func;
        options.depth_write = write;
        options.aovs = kAovId;
        const Framebuffer fb = render(scene, Camera{}, options);
        const std::string what = std::string(name_of(mode)) + " func " + std::to_string(int(func)) +
                                 (write ? " write" : " no write");
        int mismatches = 0;
        for (int y = 0; y < kSide; ++y) {
          for (int x = 0; x < kSide; ++x) {
            float stored = clear;
            uint32_t winner = kNoTriangle;
            for (uint32_t q = 0; q < 3; ++q) {
              const Quad& k = kQuads[q];
              if (x < k.x0 || x >= k.x1 || y < k.y0 || y >= k.y1) continue;
              const float d = rev ? 0.5f - k.z_ndc * 0.5f : k.z_ndc * 0.5f + 0.5f;
              if (!model_passes(func, d, stored)) continue;
              winner = q;
              if (write) stored = d;
            }
            const size_t p = size_t(y * kSide + x);
            const uint32_t got = fb.id[p] == kNoTriangle ? kNoTriangle : fb.id[p] / 2;
            if (got != winner || fb.zbuffer[p] != stored) {
              if (++mismatches <= 3) {
                ADD_FAILURE() << what << " pixel (" << x << "," << y << "): quad " << int(got) << " depth "
                              << fb.zbuffer[p] << ", model quad " << int(winner) << " depth " << stored;
              }
            }
          }
        }
        EXPECT_EQ(mismatches, 0) << what;
      }
    }
  }
}

// Spot checks of the model's meaning, so that it cannot be vacuous: with
// the mode's default function the nearer quad wins the A-B overlap; with
// depth writes off, the last quad drawn wins wherever it passes against the
// cleared buffer.
TEST(ZBufferDepthFunc, DefaultFunctionKeepsNearerAndNoWriteKeepsLast) {
  const Scene scene = scene_of(quads_mesh());
  for (DepthMode mode : kModes) {
    RenderOptions options;
    options.width = kSide;
    options.height = kSide;
    options.ndc = true;
    options.depth_mode = mode;
    options.aovs = kAovId;
    const size_t ab = 2 * kSide + 8;  // pixel (8, 2): A and B
    const size_t ac = 8 * kSide + 4;  // pixel (4, 8): A and C, equal depth
    Framebuffer fb = render(scene, Camera{}, options);
    EXPECT_EQ(fb.id[ab] / 2, 0u) << name_of(mode);  // A is nearer
    EXPECT_EQ(fb.id[ac] / 2, 0u) << name_of(mode);  // C ties A and fails a strict test
    options.depth_write = false;
    fb = render(scene, Camera{}, options);
    EXPECT_EQ(fb.id[ab] / 2, 1u) << name_of(mode);
    EXPECT_EQ(fb.id[ac] / 2, 2u) << name_of(mode);
    const float clear = mode == DepthMode::kReversed ? 0.0f : 1.0f;
    for (float z : fb.zbuffer) ASSERT_EQ(z, clear);
  }
}

// ---- (e) polygon offset -----------------------------------------------------------

// Two coplanar quads on a slanted plane (y = 0 seen from above at an
// angle), overlapping in the square |x|, |z| <= 1; the second drawn with
// polygon offset. Returns, over the overlap (overdraw 2), how many pixels
// the second quad won, and the overlap's size.
struct OffsetResult {
  size_t second_wins = 0;
  size_t overlap = 0;
};

OffsetResult coplanar_pair(DepthMode mode, PolygonOffset offset, bool offset_quad_first) {
  auto quad = [](float x0, float z0, float x1, float z1) {
    Mesh m;
    m.positions = {{x0, 0.0f, z0}, {x0, 0.0f, z1}, {x1, 0.0f, z1}, {x1, 0.0f, z0}};
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
  };
  Mesh first = quad(-3.0f, -3.0f, 1.0f, 1.0f);
  Mesh second = quad(-1.0f, -1.0f, 3.0f, 3.0f);
  second.polygon_offset = offset;
  Scene scene;
  if (offset_quad_first) {
    scene.meshes.push_back(second);  // ids 0, 1
    scene.meshes.push_back(first);   // ids 2, 3
  } else {
    scene.meshes.push_back(first);
    scene.meshes.push_back(second);
  }
  Camera camera;
  camera.position = glm::vec3(0.5f, 3.0f, 7.0f);
  camera.focal_point = glm::vec3(0.0f, 0.0f, 0.0f);
  camera.near = 0.5f;
  camera.far = 50.0f;
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  options.depth_mode = mode;
  options.aovs = kAovId | kAovOverdraw;
  const Framebuffer fb = render(scene, camera, options);
  const uint32_t second_lo = offset_quad_first ? 0u : 2u;
  OffsetResult r;
  for (size_t p = 0; p < fb.pixel_count(); ++p) {
    if (fb.overdraw[p] != 2) continue;
    ++r.overlap;
    r.second_wins += fb.id[p] == second_lo || fb.id[p] == second_lo + 1;
  }
  return r;
}

TEST(ZBufferPolygonOffset, NegativeOffsetWinsEverywhere) {
  for (DepthMode mode : kModes) {
    for (bool first : {false, true}) {
      const OffsetResult r = coplanar_pair(mode, {-1.0f, -1.0f}, first);
      EXPECT_GT(r.overlap, size_t(2000)) << name_of(mode);
      EXPECT_EQ(r.second_wins, r.overlap) << name_of(mode) << (first ? " offset quad first" : "");
    }
  }
}

TEST(ZBufferPolygonOffset, PositiveOffsetLosesEverywhere) {
  for (DepthMode mode : kModes) {
    for (bool first : {false, true}) {
      const OffsetResult r = coplanar_pair(mode, {1.0f, 1.0f}, first);
      EXPECT_GT(r.overlap, size_t(2000)) << name_of(mode);
      EXPECT_EQ(r.second_wins, 0u) << name_of(mode) << (first ? " offset quad first" : "");
    }
  }
}

// ---- (f) the offset value -----------------------------------------------------------

// offset = factor * max(|dz/dx|, |dz/dy|) + units * r, r = 2^(e - 23) with e
// the exponent of the largest |z|; negated for reversed depth. Values are
// chosen so that every result is exact in float.
TEST(ZBufferPolygonOffset, ValueIsFactorTimesSlopePlusUnitsTimesR) {
  detail::Plane plane;
  plane.v0 = 0.3f;
  plane.dvdx = 0.25f;
  plane.dvdy = -0.5f;  // DZ = 0.5
  const float d[3] = {0.3f, 0.7f, 0.6f};  // largest 0.7 = 1.4 * 2^-1: r = 2^-24
  const float want = 0.5f * 0.5f + 4.0f * 0x1p-24f;  // 0.25 + 2^-22, exact
  EXPECT_EQ(detail::polygon_offset(plane, d, {0.5f, 4.0f}, false), want);
  EXPECT_EQ(detail::polygon_offset(plane, d, {0.5f, 4.0f}, true), -want);
  EXPECT_EQ(detail::polygon_offset(plane, d, {0.0f, 0.0f}, false), 0.0f);
  EXPECT_EQ(detail::polygon_offset(plane, d, {-2.0f, 0.0f}, false), -1.0f);

  const float at_one[3] = {1.0f, 0.5f, 0.5f};  // e = 0: r = 2^-23
  EXPECT_EQ(detail::polygon_offset(plane, at_one, {0.0f, 1.0f}, false), 0x1p-23f);
  const float small[3] = {0x1.8p-14f, 1e-5f, 0.0f};  // largest 1.5 * 2^-14: r = 2^-37
  EXPECT_EQ(detail::polygon_offset(plane, small, {0.0f, -3.0f}, false), -3.0f * 0x1p-37f);
  EXPECT_EQ(detail::polygon_offset(plane, small, {0.0f, -3.0f}, true), 3.0f * 0x1p-37f);
}

}  // namespace
}  // namespace catmull
