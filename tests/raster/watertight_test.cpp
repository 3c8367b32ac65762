// Watertightness: meshes that tile the whole image (every triangle sharing
// its edges exactly with its neighbours, windings mixed, culling off) must
// cover every pixel's sample exactly once, on both rasterizers and at every
// resolution: the top-left rule gives shared-edge samples to exactly one
// triangle, with no cracks and no double hits (conventions.md, "Fill rule").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <utility>

#include "catmull/catmull.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

constexpr Rasterizer kRasterizers[] = {Rasterizer::kEdge, Rasterizer::kScanline};

const char* name_of(Rasterizer r) { return r == Rasterizer::kEdge ? "edge" : "scanline"; }

// Renders `scene` (NDC positions) with the overdraw AOV only and returns a
// description of every pixel whose overdraw is not 1 (empty when watertight).
// One renderer and target for the whole program: large images are not
// allocated and faulted in again for every render.
std::string overdraw_defects(const Scene& scene, int width, int height, Rasterizer rasterizer) {
  static Renderer renderer;
  static Framebuffer fb;
  RenderOptions options;
  options.width = width;
  options.height = height;
  options.rasterizer = rasterizer;
  options.ndc = true;
  options.cull = CullMode::kNone;
  options.shading = Shading::kUnlit;
  options.aovs = kAovOverdraw;
  const Result<RenderStats> result = renderer.render(scene, Camera{}, options, fb);
  if (!result) return "render failed: " + result.error().message;
  if (fb.overdraw.size() != fb.pixel_count()) return "no overdraw buffer";
  size_t bad = 0;
  std::ostringstream first;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const uint32_t n = fb.overdraw[size_t(y) * size_t(width) + size_t(x)];
      if (n == 1) continue;
      if (bad < 8) first << " (" << x << "," << y << ")=" << n;
      ++bad;
    }
  }
  if (bad == 0) return "";
  std::ostringstream s;
  s << name_of(rasterizer) << " " << width << "x" << height << ": " << bad
    << " pixels with overdraw != 1, first:" << first.str();
  return s.str();
}

std::string overdraw_defects(Mesh mesh, int width, int height, Rasterizer rasterizer) {
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return overdraw_defects(scene, width, height, rasterizer);
}

void expect_watertight(Mesh mesh, int width, int height) {
  const size_t triangles = mesh.triangle_count();
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  for (Rasterizer r : kRasterizers) {
    EXPECT_EQ(overdraw_defects(scene, width, height, r), "") << triangles << " triangles";
  }
}

// Random winding for a triangle (a, b, c).
void add_triangle(Mesh& mesh, std::mt19937& rng, uint32_t a, uint32_t b, uint32_t c) {
  if (rng() & 1u) std::swap(b, c);
  mesh.indices.insert(mesh.indices.end(), {a, b, c});
}

// A regular grid in window coordinates: vertex columns at x_w = x0 + i * step
// (i = 0 .. nx), rows at y_w = y0 + j * step, converted to NDC exactly
// (x_ndc = 2 x_w / W - 1 and y_ndc = 1 - 2 y_w / H are exact in float for
// power-of-two W, H and steps that are multiples of 1/4 pixel). Random
// diagonals, random windings.
Mesh window_grid(int width, int height, float x0, float y0, float step, int nx, int ny, uint32_t seed) {
  std::mt19937 rng(seed);
  Mesh mesh;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      const float xw = x0 + float(i) * step;
      const float yw = y0 + float(j) * step;
      mesh.positions.emplace_back(2.0f * xw / float(width) - 1.0f, 1.0f - 2.0f * yw / float(height),
                                  0.0f);
    }
  }
  const uint32_t row = uint32_t(nx + 1);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const uint32_t v00 = uint32_t(j) * row + uint32_t(i);
      const uint32_t v10 = v00 + 1, v01 = v00 + row, v11 = v01 + 1;
      if (rng() & 1u) {
        add_triangle(mesh, rng, v00, v10, v11);
        add_triangle(mesh, rng, v00, v11, v01);
      } else {
        add_triangle(mesh, rng, v00, v10, v01);
        add_triangle(mesh, rng, v10, v11, v01);
      }
    }
  }
  return mesh;
}

// A closed fan of `n` thin sectors around `centre` (NDC), out to a radius
// of 4 (past every image corner), random windings.
Mesh sliver_fan(glm::vec2 centre, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  Mesh mesh;
  mesh.positions.emplace_back(centre.x, centre.y, 0.0f);
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * double(k) / double(n);
    mesh.positions.emplace_back(float(centre.x + 4.0 * std::cos(a)), float(centre.y + 4.0 * std::sin(a)),
                                0.25f);
  }
  for (int k = 0; k < n; ++k) {
    add_triangle(mesh, rng, 0, uint32_t(1 + k), uint32_t(1 + (k + 1) % n));
  }
  return mesh;
}

// ---- jittered grids (make_jittered_grid) -------------------------------------

// The smallest images: a grid of 40 x 40 cells over 2.4 NDC units gives
// cells of a few hundredths of a pixel on a 1x1 image, 0.2 pixel on 7x3.
TEST(WatertightGrid, OnePixel) {
  expect_watertight(test::make_jittered_grid(40, 40, 1), 1, 1);
  expect_watertight(test::make_jittered_grid(3, 2, 2), 1, 1);
}

TEST(WatertightGrid, SevenByThree) {
  expect_watertight(test::make_jittered_grid(40, 40, 3), 7, 3);
  expect_watertight(test::make_jittered_grid(5, 3, 4), 7, 3);
}

// Odd size, three grids: coarse (cells of tens of pixels), about a pixel,
// and finer than a pixel (500 x 300 cells: 0.8 x 0.84 pixel).
TEST(WatertightGrid, OddSize333x211) {
  expect_watertight(test::make_jittered_grid(9, 7, 5), 333, 211);
  expect_watertight(test::make_jittered_grid(200, 150, 6), 333, 211);
  expect_watertight(test::make_jittered_grid(500, 300, 7), 333, 211);
}

// Jitter close to half a cell makes many needle-like triangles.
TEST(WatertightGrid, OddSizeNearDegenerateJitter) {
  expect_watertight(test::make_jittered_grid(120, 90, 8, 0.499f), 333, 211);
}

// 1280x720 with cells of about 0.9 pixel (1700 x 960 cells, 3.3 million
// triangles) and a coarser one.
TEST(WatertightGrid, Hd1280x720) {
  expect_watertight(test::make_jittered_grid(64, 36, 9), 1280, 720);
  expect_watertight(test::make_jittered_grid(1700, 960, 10), 1280, 720);
}

// Slivers: cells hundreds of pixels wide and under a pixel high, and the
// transpose.
TEST(WatertightGrid, SliverGrids) {
  expect_watertight(test::make_jittered_grid(3, 900, 11), 1280, 720);
  expect_watertight(test::make_jittered_grid(1500, 2, 12), 1280, 720);
  expect_watertight(test::make_jittered_grid(2, 400, 13), 333, 211);
}

// 4096x4096: a coarser grid (cells of about 10 pixels) to keep time down,
// and a sliver grid (cells 0.98 x 2 458 pixels).
TEST(WatertightGrid, Large4096) {
  expect_watertight(test::make_jittered_grid(500, 500, 14), 4096, 4096);
  expect_watertight(test::make_jittered_grid(5000, 2, 16), 4096, 4096);
}

// ---- fans of slivers around one vertex ---------------------------------------

// 2000 sectors of 0.18 degrees meeting at one vertex at an arbitrary point.
TEST(WatertightFan, AtArbitraryPoint) {
  expect_watertight(sliver_fan({0.1234f, -0.0567f}, 2000, 20), 333, 211);
  expect_watertight(sliver_fan({-0.71f, 0.33f}, 720, 21), 1280, 720);
}

// The fan's centre exactly on a pixel centre (x_w = 100.5, y_w = 60.5 on a
// 256 x 128 image) and exactly on a pixel corner: every sector's edge starts
// on the sample, so the tie is decided by the rule at the shared vertex.
TEST(WatertightFan, CentreOnSample) {
  const glm::vec2 on_centre(2.0f * 100.5f / 256.0f - 1.0f, 1.0f - 2.0f * 60.5f / 128.0f);
  expect_watertight(sliver_fan(on_centre, 1000, 22), 256, 128);
  const glm::vec2 on_corner(2.0f * 100.0f / 256.0f - 1.0f, 1.0f - 2.0f * 60.0f / 128.0f);
  expect_watertight(sliver_fan(on_corner, 1000, 23), 256, 128);
  expect_watertight(sliver_fan({0.0f, 0.0f}, 4, 24), 256, 128);
  expect_watertight(sliver_fan({0.0f, 0.0f}, 8, 25), 256, 128);
}

// ---- grids with every vertex and edge on sample ties ----------------------

// Vertices every half pixel, starting on a pixel corner: every other vertex
// is a pixel centre, and horizontal, vertical and diagonal edges run
// through rows and columns of sample points.
TEST(WatertightTies, HalfPixelLattice) {
  expect_watertight(window_grid(64, 32, -2.0f, -2.0f, 0.5f, 136, 72, 30), 64, 32);
}

// Vertices exactly on pixel centres, one and two pixels apart: every
// sample is a vertex or lies on edges of the grid.
TEST(WatertightTies, PixelCentreLattice) {
  expect_watertight(window_grid(64, 32, -1.5f, -1.5f, 1.0f, 67, 35, 31), 64, 32);
  expect_watertight(window_grid(64, 32, -1.5f, -1.5f, 2.0f, 34, 18, 32), 64, 32);
  expect_watertight(window_grid(128, 128, -0.5f, -0.5f, 1.0f, 130, 130, 33), 128, 128);
}

// Quarter-pixel lattice: samples on vertices, on edges, and strictly inside.
TEST(WatertightTies, QuarterPixelLattice) {
  expect_watertight(window_grid(32, 16, -1.0f, -1.0f, 0.25f, 136, 72, 34), 32, 16);
}

// The check itself can fail: a grid with one triangle removed leaves a
// hole, and a triangle drawn twice double-hits.
TEST(WatertightSelfCheck, DetectsHoleAndDoubleHit) {
  Mesh mesh = window_grid(16, 16, -1.0f, -1.0f, 2.0f, 10, 10, 35);
  Mesh holed = mesh;
  holed.indices.erase(holed.indices.begin() + 60, holed.indices.begin() + 63);
  Mesh doubled = mesh;
  doubled.indices.insert(doubled.indices.end(), mesh.indices.begin() + 60, mesh.indices.begin() + 63);
  for (Rasterizer r : kRasterizers) {
    EXPECT_EQ(overdraw_defects(mesh, 16, 16, r), "");
    EXPECT_NE(overdraw_defects(holed, 16, 16, r), "");
    EXPECT_NE(overdraw_defects(doubled, 16, 16, r), "");
  }
}

}  // namespace
}  // namespace catmull
