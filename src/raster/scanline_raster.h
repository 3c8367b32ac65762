// The scanline rasterizer: sort the vertices by y, split the triangle at the
// middle vertex into a top and a bottom half, walk the long edge and the
// half's short edge row by row, and fill the span between them.
//
// Each span end is the exact solution of that edge's inequality at the row's
// sample y (integer ceiling division on the snapped coordinates), with the
// tie going the way the top-left rule sends it. So the scanline path covers
// exactly the samples the edge-function path covers: bit for bit, on every
// input, which tests/equivalence checks.
#pragma once

#include <algorithm>
#include <utility>

#include "raster/edge_function.h"

namespace catmull::detail {

// Calls visit(x, y) for every pixel of rows [row_begin, row_end) whose
// sample the triangle covers, left to right, top to bottom. The sample lies
// at (sx, sy) in 1/256 pixel from the pixel's top-left corner (raster_edge).
template <class Visit>
void raster_scanline(const SetupTriangle& t, int row_begin, int row_end, Visit&& visit,
                     int sx = kSubpixelHalf, int sy = kSubpixelHalf) {
  // Vertices top to bottom.
  int top = 0, mid = 1, bot = 2;
  if (t.y[mid] < t.y[top]) std::swap(mid, top);
  if (t.y[bot] < t.y[mid]) std::swap(bot, mid);
  if (t.y[mid] < t.y[top]) std::swap(mid, top);

  // The triangle's edge joining vertices p and q, in the triangle's own
  // (clockwise) direction: that direction says left (going up) or right.
  auto edge_between = [&](int p, int q) {
    const int k = (p + 1) % 3 == q ? p : q;  // edge k runs k -> k + 1
    return triangle_edge(t, k);
  };
  const Edge long_edge = edge_between(top, bot);

  // Pixel rows whose sample y lies in [ya, yb), in 1/256 pixel.
  auto rows = [&](int64_t ya, int64_t yb) {
    int first = int(ceil_div64(ya - sy, kSubpixelScale));
    int last = int(ceil_div64(yb - sy, kSubpixelScale));  // exclusive
    first = std::max({first, row_begin, t.min_y});
    last = std::min({last, row_end, t.max_y + 1});
    return std::pair<int, int>(first, last);
  };

  auto fill_half = [&](const Edge& short_edge, int64_t ya, int64_t yb) {
    // In a non-empty half neither edge is horizontal; the one going up is
    // the left boundary (inclusive), the one going down the right
    // (exclusive). The third edge is implied inside the half.
    const Edge& left = long_edge.dy < 0 ? long_edge : short_edge;
    const Edge& right = long_edge.dy < 0 ? short_edge : long_edge;
    const auto [y0, y1] = rows(ya, yb);
    for (int y = y0; y < y1; ++y) {
      const int64_t py = int64_t(y) * kSubpixelScale + sy;
      // Left: E >= 0  <=>  px >= xa + ceil(-dx (py - ya) / -dy).
      const int64_t lx = left.xa + ceil_div64(-left.dx * (py - left.ya), -left.dy);
      // Right: E > 0  <=>  px < xa + ceil(dx (py - ya) / dy).
      const int64_t rx = right.xa + ceil_div64(right.dx * (py - right.ya), right.dy);
      // Pixels whose sample i * 256 + sx lies in [lx, rx).
      const int x0 = int(std::max<int64_t>(t.min_x, ceil_div64(lx - sx, kSubpixelScale)));
      const int x1 = int(std::min<int64_t>(t.max_x + 1, ceil_div64(rx - sx, kSubpixelScale)));
      for (int x = x0; x < x1; ++x) visit(x, y);
    }
  };

  if (t.y[top] < t.y[mid]) fill_half(edge_between(top, mid), t.y[top], t.y[mid]);
  if (t.y[mid] < t.y[bot]) fill_half(edge_between(mid, bot), t.y[mid], t.y[bot]);
}

}  // namespace catmull::detail
