// touched_tile_span (the fast path's binning of triangles over many tiles)
// against the brute force it replaces: a tile is touched iff no edge of the
// triangle is negative at every point of the tile (clipped to the image).
// Random large and huge triangles (fixed seed) over odd and even image
// sizes, both windings' orders of vertices, and edges through tile corners.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>

#include "pipeline/tiled_path.h"
#include "raster/edge_function.h"

namespace catmull::detail {
namespace {

// Brute force: edge k's largest value over the tile's four corners.
bool reaches(const BinRecord& r, int x0, int y0, int x1, int y1) {
  for (int k = 0; k < 3; ++k) {
    const int k1 = k == 2 ? 0 : k + 1;
    const Edge e{r.x[k], r.y[k], int64_t(r.x[k1]) - r.x[k], int64_t(r.y[k1]) - r.y[k]};
    int64_t best = INT64_MIN;
    for (int64_t px : {int64_t(x0) * kSubpixelScale, int64_t(x1) * kSubpixelScale})
      for (int64_t py : {int64_t(y0) * kSubpixelScale, int64_t(y1) * kSubpixelScale})
        best = std::max(best, e.eval(px, py));
    if (best < 0) return false;
  }
  return true;
}

// A clockwise (area2 > 0) triangle with its bounding box clamped to the image.
bool make_record(int32_t xs[3], int32_t ys[3], int width, int height, BinRecord& r, SampleBox& box) {
  const int64_t area2 = (int64_t(xs[1]) - xs[0]) * (int64_t(ys[2]) - ys[0]) -
                        (int64_t(xs[2]) - xs[0]) * (int64_t(ys[1]) - ys[0]);
  if (area2 == 0) return false;
  if (area2 < 0) std::swap(xs[1], xs[2]), std::swap(ys[1], ys[2]);
  for (int k = 0; k < 3; ++k) r.x[k] = xs[k], r.y[k] = ys[k];
  const int lo_x = std::max(0, *std::min_element(xs, xs + 3) / kSubpixelScale);
  const int hi_x = std::min(width - 1, *std::max_element(xs, xs + 3) / kSubpixelScale);
  const int lo_y = std::max(0, *std::min_element(ys, ys + 3) / kSubpixelScale);
  const int hi_y = std::min(height - 1, *std::max_element(ys, ys + 3) / kSubpixelScale);
  if (lo_x > hi_x || lo_y > hi_y) return false;
  box = SampleBox{lo_x, lo_y, hi_x, hi_y};
  return true;
}

void check(const BinRecord& r, const SampleBox& box, int width, int height, int& touched) {
  for (int ty = box.min_y / kTileSize; ty <= box.max_y / kTileSize; ++ty) {
    int lo = 0, hi = 0;
    touched_tile_span(r, box, ty, width, height, lo, hi);
    for (int tx = box.min_x / kTileSize; tx <= box.max_x / kTileSize; ++tx) {
      const bool expect = reaches(r, tx * kTileSize, ty * kTileSize, std::min(width, (tx + 1) * kTileSize),
                                  std::min(height, (ty + 1) * kTileSize));
      ASSERT_EQ(expect, tx >= lo && tx <= hi) << "tile (" << tx << ", " << ty << ") of " << width << "x" << height;
      touched += expect;
    }
  }
}

TEST(TouchedTileSpan, MatchesBruteForceOnRandomTriangles) {
  std::mt19937 rng(20261218);
  int touched = 0, checked = 0;
  for (const auto& [width, height] : {std::pair{1920, 1080}, std::pair{1000, 777}, std::pair{kTileSize, kTileSize},
                                      std::pair{kTileSize + 1, 2 * kTileSize + 2}}) {
    // Vertices up to a third of the image past each side, in 1/256 pixel.
    std::uniform_int_distribution<int32_t> px(-width / 3 * kSubpixelScale, (width + width / 3) * kSubpixelScale);
    std::uniform_int_distribution<int32_t> py(-height / 3 * kSubpixelScale, (height + height / 3) * kSubpixelScale);
    for (int i = 0; i < 3000; ++i) {
      int32_t xs[3], ys[3];
      for (int k = 0; k < 3; ++k) xs[k] = px(rng), ys[k] = py(rng);
      if (i % 3 == 0)  // vertices on tile corners: edges through the corners that decide
        for (int k = 0; k < 3; ++k) xs[k] -= xs[k] % (kTileSize * kSubpixelScale), ys[k] -= ys[k] % (kTileSize * kSubpixelScale);
      BinRecord r{};
      SampleBox box{};
      if (!make_record(xs, ys, width, height, r, box)) continue;
      check(r, box, width, height, touched);
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
  EXPECT_GT(touched, 100000);  // the spans are not trivially empty
}

TEST(TouchedTileSpan, HorizontalAndVerticalEdges) {
  // Axis-aligned right triangles in each orientation: edges with dy == 0 or dx == 0.
  int touched = 0;
  const int w = 1000, h = 700, s = kSubpixelScale;
  const int32_t a = 100 * s + 17, b = 900 * s + 3, c = 50 * s, d = 650 * s + 255;
  const int32_t tris[4][6] = {{a, c, b, c, a, d}, {b, c, b, d, a, d}, {a, c, b, c, b, d}, {a, c, b, d, a, d}};
  for (const auto& t : tris) {
    int32_t xs[3] = {t[0], t[2], t[4]}, ys[3] = {t[1], t[3], t[5]};
    BinRecord r{};
    SampleBox box{};
    ASSERT_TRUE(make_record(xs, ys, w, h, r, box));
    check(r, box, w, h, touched);
  }
  // Each triangle is half of its 800 x 600 rectangle: it touches at least
  // half of the tiles inside that.
  EXPECT_GT(touched, 4 * (800 / kTileSize) * (600 / kTileSize) / 2);
}

}  // namespace
}  // namespace catmull::detail
