// Clipping in homogeneous clip space (conventions.md, "Space and camera"):
// the near plane (w > 0 never assumed), the guard band (clipped there,
// never at the viewport, and still watertight), huge but finite vertices,
// and NaN/Inf vertices (dropped and counted, the rest unaffected).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "catmull/catmull.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

constexpr DepthMode kModes[] = {DepthMode::kReversed, DepthMode::kStandard};
constexpr Rasterizer kRasterizers[] = {Rasterizer::kEdge, Rasterizer::kScanline};

std::string name_of(DepthMode m, Rasterizer r) {
  return std::string(m == DepthMode::kReversed ? "reversed" : "standard") +
         (r == Rasterizer::kEdge ? " edge" : " scanline");
}

struct Rendered {
  Framebuffer fb;
  RenderStats stats;
};

Rendered render(const Scene& scene, const Camera& camera, RenderOptions options) {
  Rendered r;
  Renderer renderer;
  options.shading = Shading::kUnlit;
  options.aovs = kAovDepth | kAovId | kAovBary | kAovOverdraw;
  const Result<RenderStats> result = renderer.render(scene, camera, options, r.fb);
  EXPECT_TRUE(result.ok()) << (result ? "" : result.error().message);
  if (result) r.stats = result.value();
  return r;
}

Scene scene_of(Mesh mesh) {
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

// Every depth and barycentric value is finite; depth is > 0 exactly where
// something was drawn. Returns the number of offending pixels.
size_t non_finite_outputs(const Framebuffer& fb) {
  size_t bad = 0;
  for (size_t p = 0; p < fb.pixel_count(); ++p) {
    const bool drawn = fb.id[p] != kNoTriangle;
    bad += !std::isfinite(fb.depth[p]) || !std::isfinite(fb.bary[2 * p]) || !std::isfinite(fb.bary[2 * p + 1]) ||
           (drawn != (fb.depth[p] > 0.0f));
  }
  return bad;
}

// ---- the near plane ---------------------------------------------------------------

// A ground quad y = 0 from 10 000 units behind the eye to 10 000 in front
// (and 10^6 to each side), eye 1 unit above it looking horizontally, far
// plane at infinity. The quad's far edge is the line z = -L, at window
// y_w = H/2 (1 + h / (L tan(fovy/2))); every pixel whose centre is below it
// is covered (exactly once), every other pixel is empty.
TEST(ClipNearPlane, GroundQuadThroughTheEyeCoversBelowHorizon) {
  constexpr int kW = 320, kH = 240;
  constexpr float kL = 10000.0f, kSide = 1e6f;
  Mesh ground;
  ground.positions = {{-kSide, 0.0f, kL}, {kSide, 0.0f, kL}, {kSide, 0.0f, -kL}, {-kSide, 0.0f, -kL}};
  ground.indices = {0, 1, 2, 0, 2, 3};  // facing up (counter-clockwise from above)
  Camera camera;
  camera.position = glm::vec3(0.0f, 1.0f, 0.0f);
  camera.focal_point = glm::vec3(0.0f, 1.0f, -1.0f);
  camera.view_angle_deg = 45.0f;
  camera.near = 0.1f;
  camera.far = std::numeric_limits<float>::infinity();
  const double tan_half = std::tan(22.5 * 3.14159265358979323846 / 180.0);
  const double far_edge_y = kH / 2.0 * (1.0 + 1.0 / (double(kL) * tan_half));
  ASSERT_GT(far_edge_y, 120.01);  // clear of the row 119 / 120 samples by far more
  ASSERT_LT(far_edge_y, 120.49);  // than the snapping error

  const Scene scene = scene_of(ground);
  for (DepthMode mode : kModes) {
    for (Rasterizer r : kRasterizers) {
      RenderOptions options;
      options.width = kW;
      options.height = kH;
      options.depth_mode = mode;
      options.rasterizer = r;
      const Rendered out = render(scene, camera, options);
      EXPECT_GT(out.stats.triangles_clipped, 0u);
      size_t wrong = 0;
      for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
          const size_t p = size_t(y) * kW + size_t(x);
          const bool want = y + 0.5 > far_edge_y;
          wrong += (out.fb.id[p] != kNoTriangle) != want || out.fb.overdraw[p] != (want ? 1u : 0u);
        }
      }
      EXPECT_EQ(wrong, 0u) << name_of(mode, r);
      EXPECT_EQ(non_finite_outputs(out.fb), 0u) << name_of(mode, r);
    }
  }
}

// A triangle wholly behind the eye draws nothing, though dividing by a
// negative w would put its mirror image in the middle of the screen.
TEST(ClipNearPlane, TriangleBehindTheEyeDrawsNothing) {
  Mesh behind;
  behind.positions = {{-1.0f, -1.0f, 10.0f}, {1.0f, -1.0f, 10.0f}, {0.0f, 1.0f, 10.0f}};  // eye at z = 5
  behind.indices = {0, 1, 2};
  for (DepthMode mode : kModes) {
    for (Rasterizer r : kRasterizers) {
      RenderOptions options;
      options.width = 64;
      options.height = 64;
      options.depth_mode = mode;
      options.rasterizer = r;
      options.clip_far = false;
      const Rendered out = render(scene_of(behind), test::soup_camera(), options);
      EXPECT_EQ(out.stats.fragments, 0u) << name_of(mode, r);
      EXPECT_EQ(out.stats.triangles_rasterized, 0u) << name_of(mode, r);
      for (uint32_t id : out.fb.id) ASSERT_EQ(id, kNoTriangle) << name_of(mode, r);
    }
  }
}

// A triangle that straddles the near plane with one vertex behind the eye
// keeps its part in front: barycentrics still describe the original
// triangle (they sum to at most 1 and are >= 0), depth is >= near.
TEST(ClipNearPlane, StraddlingTriangleKeepsOriginalBarycentrics) {
  Mesh tri;
  tri.positions = {{-2.0f, -1.0f, 0.0f}, {2.0f, -1.0f, 0.0f}, {0.0f, -0.5f, 20.0f}};  // eye at z = 5
  tri.indices = {0, 1, 2};
  for (DepthMode mode : kModes) {
    RenderOptions options;
    options.width = 128;
    options.height = 96;
    options.depth_mode = mode;
    const Rendered out = render(scene_of(tri), test::soup_camera(), options);
    EXPECT_GT(out.stats.triangles_clipped, 0u);
    EXPECT_EQ(non_finite_outputs(out.fb), 0u);
    size_t covered = 0;
    for (size_t p = 0; p < out.fb.pixel_count(); ++p) {
      if (out.fb.id[p] == kNoTriangle) continue;
      ++covered;
      const float b1 = out.fb.bary[2 * p], b2 = out.fb.bary[2 * p + 1];
      EXPECT_GE(b1, -1e-6f);
      EXPECT_GE(b2, -1e-6f);
      EXPECT_LE(b1 + b2, 1.0f + 1e-6f);
      EXPECT_GE(out.fb.depth[p], 0.1f * (1.0f - 1e-5f));
      if (HasFailure()) return;
    }
    EXPECT_GT(covered, size_t(500));
  }
}

// ---- huge finite vertices ------------------------------------------------------------

// One vertex at x = 1e30 (world), the others at (-1, -1, -5) and (-1, 1, -5),
// eye at the origin looking down -z. The edges to the far vertex are
// horizontal to within 1e-29 pixel, so the triangle covers the half-strip
// x_ndc > -s, |y_ndc| < s with s = 1 / (5 tan(fovy/2)): checked on every
// pixel whose centre is more than one pixel from that boundary. Depth is 5
// everywhere it is drawn, and nothing is NaN or infinite.
TEST(ClipHugeVertex, VertexAt1e30CoversHalfStrip) {
  constexpr int kSide = 128;
  Mesh tri;
  tri.positions = {{1e30f, 0.0f, -5.0f}, {-1.0f, -1.0f, -5.0f}, {-1.0f, 1.0f, -5.0f}};
  tri.indices = {0, 1, 2};
  Camera camera;
  camera.position = glm::vec3(0.0f);
  camera.focal_point = glm::vec3(0.0f, 0.0f, -1.0f);
  camera.view_angle_deg = 45.0f;
  const double s = 1.0 / (5.0 * std::tan(22.5 * 3.14159265358979323846 / 180.0));
  const double left = (1.0 - s) * kSide / 2.0, top = (1.0 - s) * kSide / 2.0, bottom = (1.0 + s) * kSide / 2.0;

  for (DepthMode mode : kModes) {
    for (Rasterizer r : kRasterizers) {
      RenderOptions options;
      options.width = kSide;
      options.height = kSide;
      options.depth_mode = mode;
      options.rasterizer = r;
      const Rendered out = render(scene_of(tri), camera, options);
      EXPECT_EQ(out.stats.triangles_nonfinite, 0u);
      EXPECT_GT(out.stats.triangles_clipped, 0u);  // by the guard band
      EXPECT_EQ(non_finite_outputs(out.fb), 0u) << name_of(mode, r);
      size_t covered = 0, wrong = 0;
      for (int y = 0; y < kSide; ++y) {
        for (int x = 0; x < kSide; ++x) {
          const size_t p = size_t(y) * kSide + size_t(x);
          const double cx = x + 0.5, cy = y + 0.5;
          const bool drawn = out.fb.id[p] != kNoTriangle;
          covered += drawn;
          if (drawn) {
            EXPECT_NEAR(out.fb.depth[p], 5.0f, 5e-5f);
          }
          const bool inside = cx > left + 1 && cy > top + 1 && cy < bottom - 1;
          const bool outside = cx < left - 1 || cy < top - 1 || cy > bottom + 1;
          wrong += (inside && !drawn) || (outside && drawn);
        }
      }
      EXPECT_GT(covered, size_t(0));
      EXPECT_EQ(wrong, 0u) << name_of(mode, r);
    }
  }
}

// ---- the guard band ----------------------------------------------------------------

// A jittered grid over [-0.5, 0.5]^2 (NDC), surrounded by a ring of huge
// triangles fanning from the grid's border to the corners (+-4000, +-4000),
// far past the guard band (+-513 NDC units at 64 pixels wide). The ring
// triangles cover the rest of the screen and are clipped to the guard band
// in clip space; shared edges must still meet exactly: overdraw 1 on every
// pixel.
Mesh grid_with_far_ring(uint32_t seed) {
  constexpr int kN = 24;  // inner cells per side
  constexpr float kFar = 4000.0f;
  std::mt19937 rng(seed);
  auto jitter = [&] { return (float(rng() >> 8) * 0x1p-24f - 0.5f) * 0.4f / kN; };
  Mesh mesh;
  auto vertex = [&](int i, int j) { return uint32_t(j * (kN + 1) + i); };
  for (int j = 0; j <= kN; ++j) {
    for (int i = 0; i <= kN; ++i) {
      const bool border = i == 0 || j == 0 || i == kN || j == kN;
      const float x = -0.5f + float(i) / kN + (border ? 0.0f : jitter());
      const float y = -0.5f + float(j) / kN + (border ? 0.0f : jitter());
      mesh.positions.emplace_back(x, y, 0.1f * x - 0.2f * y);
    }
  }
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (rng() & 1u) std::swap(b, c);
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  };
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < kN; ++i) {
      if (rng() & 1u) {
        add(vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1));
        add(vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1));
      } else {
        add(vertex(i, j), vertex(i + 1, j), vertex(i, j + 1));
        add(vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1));
      }
    }
  }
  // Outer corners, counter-clockwise from bottom-left.
  const uint32_t corner0 = uint32_t(mesh.positions.size());
  for (const glm::vec2 c : {glm::vec2(-kFar, -kFar), glm::vec2(kFar, -kFar), glm::vec2(kFar, kFar),
                            glm::vec2(-kFar, kFar)}) {
    mesh.positions.emplace_back(c.x, c.y, 0.3f);
  }
  // The border walked counter-clockwise, side by side: side s runs from
  // inner corner s to inner corner s + 1, outer corners s and s + 1.
  const int corner_i[5] = {0, kN, kN, 0, 0};
  const int corner_j[5] = {0, 0, kN, kN, 0};
  for (int s = 0; s < 4; ++s) {
    std::vector<uint32_t> side;
    for (int k = 0; k <= kN; ++k) {
      const int i = corner_i[s] + (corner_i[s + 1] - corner_i[s]) / kN * k;
      const int j = corner_j[s] + (corner_j[s + 1] - corner_j[s]) / kN * k;
      side.push_back(vertex(i, j));
    }
    const uint32_t o0 = corner0 + uint32_t(s), o1 = corner0 + uint32_t((s + 1) % 4);
    for (int k = 0; k < kN; ++k) add(side[size_t(k)], side[size_t(k) + 1], k < kN / 2 ? o0 : o1);
    add(side[kN / 2], o1, o0);
  }
  return mesh;
}

TEST(ClipGuardBand, FarRingIsClippedAndWatertight) {
  const Scene scene = scene_of(grid_with_far_ring(5));
  for (const auto& [w, h] : {std::pair{64, 48}, std::pair{333, 211}}) {
    for (Rasterizer r : kRasterizers) {
      RenderOptions options;
      options.width = w;
      options.height = h;
      options.ndc = true;
      options.rasterizer = r;
      const Rendered out = render(scene, Camera{}, options);
      EXPECT_GT(out.stats.triangles_clipped, 0u);
      size_t bad = 0;
      for (uint32_t o : out.fb.overdraw) bad += o != 1;
      EXPECT_EQ(bad, 0u) << w << "x" << h << (r == Rasterizer::kEdge ? " edge" : " scanline");
    }
  }
}

// The same ring through a perspective camera: the corners at 4000 units
// to the side, on the plane z = -5, are beyond the guard band in clip
// space too.
TEST(ClipGuardBand, FarRingWatertightInPerspective) {
  Mesh mesh = grid_with_far_ring(6);
  for (glm::vec3& p : mesh.positions) p = glm::vec3(p.x * 4.0f, p.y * 4.0f, -5.0f + p.z);
  Camera camera;
  camera.position = glm::vec3(0.0f);
  camera.focal_point = glm::vec3(0.0f, 0.0f, -1.0f);
  camera.view_angle_deg = 60.0f;
  for (DepthMode mode : kModes) {
    for (Rasterizer r : kRasterizers) {
      RenderOptions options;
      options.width = 200;
      options.height = 150;
      options.depth_mode = mode;
      options.rasterizer = r;
      const Rendered out = render(scene_of(mesh), camera, options);
      EXPECT_GT(out.stats.triangles_clipped, 0u);
      size_t bad = 0;
      for (uint32_t o : out.fb.overdraw) bad += o != 1;
      EXPECT_EQ(bad, 0u) << name_of(mode, r);
      EXPECT_EQ(non_finite_outputs(out.fb), 0u) << name_of(mode, r);
    }
  }
}

// ---- NaN and Inf ---------------------------------------------------------------------

// Triangles with a NaN, +Inf or -Inf coordinate, interleaved with a
// watertight grid: each is dropped and counted in triangles_nonfinite, and
// the grid renders exactly as it does alone (ids mapped back past the
// dropped ones).
TEST(ClipNonFinite, NanAndInfTrianglesDroppedRestUnchanged) {
  const Mesh grid = test::make_jittered_grid(30, 20, 77);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  Mesh mixed = grid;
  const uint32_t bad0 = uint32_t(mixed.positions.size());
  mixed.positions.insert(mixed.positions.end(),
                         {{nan, 0.0f, 0.0f}, {0.0f, inf, 0.0f}, {0.0f, 0.0f, -inf}, {nan, nan, nan}});
  mixed.indices.clear();
  std::vector<uint32_t> original;  // original[new id]: grid id, or kNoTriangle for a bad one
  uint32_t bad_count = 0;
  for (uint32_t t = 0; t < grid.triangle_count(); ++t) {
    if (t % 25 == 3) {
      const uint32_t* g = &grid.indices[3 * t];
      mixed.indices.insert(mixed.indices.end(), {g[0], bad0 + bad_count % 4, g[2]});
      original.push_back(kNoTriangle);
      ++bad_count;
    }
    mixed.indices.insert(mixed.indices.end(), grid.indices.begin() + 3 * t, grid.indices.begin() + 3 * t + 3);
    original.push_back(t);
  }
  for (Rasterizer r : kRasterizers) {
    RenderOptions options;
    options.width = 160;
    options.height = 90;
    options.ndc = true;
    options.rasterizer = r;
    const Rendered clean = render(scene_of(grid), Camera{}, options);
    const Rendered got = render(scene_of(mixed), Camera{}, options);
    EXPECT_EQ(got.stats.triangles_in, grid.triangle_count() + bad_count);
    EXPECT_EQ(got.stats.triangles_nonfinite, bad_count);
    EXPECT_EQ(clean.stats.triangles_nonfinite, 0u);
    size_t differ = 0;
    for (size_t p = 0; p < got.fb.pixel_count(); ++p) {
      const uint32_t id = got.fb.id[p];
      const uint32_t mapped = id == kNoTriangle ? kNoTriangle : original[id];
      differ += mapped != clean.fb.id[p] || got.fb.overdraw[p] != 1;
    }
    EXPECT_EQ(differ, 0u);
    EXPECT_EQ(non_finite_outputs(got.fb), 0u);
  }
}

// A finite world position whose clip coordinates overflow (x = 3e38 times
// the projection's 2.4 is past FLT_MAX) is dropped too, and counted.
TEST(ClipNonFinite, ClipSpaceOverflowDropped) {
  Mesh mesh;
  mesh.positions = {{-1.0f, -1.0f, 0.0f}, {1.0f, -1.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {3e38f, 0.0f, 0.0f}};
  mesh.indices = {0, 1, 2, 0, 1, 3};
  RenderOptions options;
  options.width = 64;
  options.height = 64;
  const Rendered out = render(scene_of(mesh), test::soup_camera(), options);
  EXPECT_EQ(out.stats.triangles_nonfinite, 1u);
  size_t covered = 0;
  for (uint32_t id : out.fb.id) {
    EXPECT_TRUE(id == 0 || id == kNoTriangle) << id;
    covered += id == 0;
  }
  EXPECT_GT(covered, size_t(100));
  EXPECT_EQ(non_finite_outputs(out.fb), 0u);
}

}  // namespace
}  // namespace catmull
