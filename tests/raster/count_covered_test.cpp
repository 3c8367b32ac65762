// count_covered (hierarchical Z's count of the pixels a hidden triangle
// covers in a tile) against the per-pixel edge test it stands for, on every
// SIMD target: random small, large and window-sized triangles (fixed seed),
// vertices on pixel centres (ties of the fill rule on every row), axis-
// aligned edges, slivers, and rectangles inside, across and outside them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>

#include "catmull/limits.h"
#include "catmull/simd.h"
#include "raster/block_kernels.h"
#include "raster/edge_function.h"

namespace catmull::detail {
namespace {

// The edges of the clockwise triangle (x, y) as the tiled rasterizer forms
// them: at pixel centres, the top-left rule's bias folded into e00.
bool make_edges(int64_t x[3], int64_t y[3], PixelEdgeFn out[3]) {
  const int64_t area2 = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
  if (area2 == 0) return false;
  if (area2 < 0) std::swap(x[1], x[2]), std::swap(y[1], y[2]);
  for (int k = 0; k < 3; ++k) {
    const int k1 = k == 2 ? 0 : k + 1;
    const Edge e{x[k], y[k], x[k1] - x[k], y[k1] - y[k]};
    out[k] = PixelEdgeFn{e.eval(kSubpixelHalf, kSubpixelHalf) + (e.top_left() ? 0 : -1), -e.dy * kSubpixelScale,
                         e.dx * kSubpixelScale};
  }
  return true;
}

uint64_t brute_force(const PixelEdgeFn e[3], int x0, int y0, int w, int h) {
  uint64_t n = 0;
  for (int j = y0; j < y0 + h; ++j)
    for (int i = x0; i < x0 + w; ++i) {
      bool in = true;
      for (int k = 0; k < 3; ++k) in &= e[k].e00 + e[k].a * i + e[k].b * j >= 0;
      n += in;
    }
  return n;
}

TEST(CountCovered, EqualsThePerPixelTestOnEveryTarget) {
  std::mt19937 rng(20261218);
  const int64_t lo = kMinWindowCoord * kSubpixelScale, hi = kMaxWindowCoord * kSubpixelScale;
  struct Case {
    PixelEdgeFn e[3];
    int x0, y0, w, h;
    int kind;
  };
  std::vector<Case> cases;
  uint64_t covered = 0, partial = 0;
  for (int i = 0; cases.size() < 3000; ++i) {
    Case c;
    int64_t x[3], y[3];
    const int kind = i % 5;
    c.kind = kind;
    // The rectangle: a tile-sized one somewhere near the triangle.
    c.w = 1 + int(rng() % 64), c.h = 1 + int(rng() % 64);
    c.x0 = int(rng() % 300) - 20, c.y0 = int(rng() % 200) - 20;
    for (int k = 0; k < 3; ++k) {
      if (kind == 0) {  // small, around the rectangle
        x[k] = int64_t(c.x0) * 256 + int64_t(rng() % (256 * 80)) - 256 * 8;
        y[k] = int64_t(c.y0) * 256 + int64_t(rng() % (256 * 80)) - 256 * 8;
      } else if (kind == 1) {  // on pixel centres: ties on every row
        x[k] = (int64_t(c.x0) + int64_t(rng() % 80) - 8) * 256 + 128;
        y[k] = (int64_t(c.y0) + int64_t(rng() % 80) - 8) * 256 + 128;
      } else if (kind == 2) {  // window-sized and beyond
        x[k] = lo + int64_t(rng() % uint64_t(hi - lo));
        y[k] = lo + int64_t(rng() % uint64_t(hi - lo));
      } else if (kind == 3) {  // axis-aligned edges
        x[k] = (int64_t(c.x0) + (k == 1 ? 70 : -5)) * 256 + int64_t(rng() % 3) * 128;
        y[k] = (int64_t(c.y0) + (k == 2 ? 70 : -5)) * 256 + int64_t(rng() % 3) * 128;
      } else {  // slivers through the rectangle
        const int64_t t = int64_t(rng() % (256 * 64));
        x[k] = int64_t(c.x0) * 256 + (k == 0 ? -t : k == 1 ? 256 * 64 + t : t / 2);
        y[k] = int64_t(c.y0) * 256 + (k == 2 ? 256 * 64 - int64_t(rng() % 300) : int64_t(rng() % 300));
      }
    }
    if (!make_edges(x, y, c.e)) continue;
    const uint64_t n = brute_force(c.e, c.x0, c.y0, c.w, c.h);
    covered += n;
    partial += n > 0 && n < uint64_t(c.w) * uint64_t(c.h);
    cases.push_back(c);
  }
  // Most cases cover part of their rectangle.
  EXPECT_GT(partial, 1000u);
  EXPECT_GT(covered, 100000u);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      ASSERT_EQ(count_covered(c.e, c.x0, c.y0, c.w, c.h), brute_force(c.e, c.x0, c.y0, c.w, c.h))
          << target << " case " << i << " (kind " << c.kind << ")";
    }
    EXPECT_EQ(count_covered(cases[0].e, 0, 0, 0, 5), 0u);
  }
  ASSERT_TRUE(set_simd_target(""));
}

}  // namespace
}  // namespace catmull::detail
