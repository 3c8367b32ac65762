// The edge-function rasterizer (the GPU way, and the reference path): walk
// the triangle's bounding box, evaluate the three integer edge functions at
// every sample, keep the samples inside all three under the top-left rule.
#pragma once

#include <algorithm>

#include "raster/edge_function.h"

namespace catmull::detail {

// Calls visit(x, y) for every pixel of rows [row_begin, row_end) whose
// sample the triangle covers, left to right, top to bottom. The sample lies
// at (sx, sy) in 1/256 pixel from the pixel's top-left corner: its centre
// unless an MSAA pattern asks for another position (the bounding box must
// then have been set up for that pattern: SetupParams::sample_lo/hi).
template <class Visit>
void raster_edge(const SetupTriangle& t, int row_begin, int row_end, Visit&& visit,
                 int sx = kSubpixelHalf, int sy = kSubpixelHalf) {
  const Edge e[3] = {triangle_edge(t, 0), triangle_edge(t, 1), triangle_edge(t, 2)};
  // Inside: E > 0, or E == 0 on a top-left edge; i.e. E + bias >= 0.
  const int64_t bias[3] = {e[0].top_left() ? 0 : -1, e[1].top_left() ? 0 : -1,
                           e[2].top_left() ? 0 : -1};
  const int y0 = std::max(row_begin, t.min_y);
  const int y1 = std::min(row_end, t.max_y + 1);
  for (int y = y0; y < y1; ++y) {
    const int64_t py = int64_t(y) * kSubpixelScale + sy;
    for (int x = t.min_x; x <= t.max_x; ++x) {
      const int64_t px = int64_t(x) * kSubpixelScale + sx;
      if (e[0].eval(px, py) + bias[0] >= 0 && e[1].eval(px, py) + bias[1] >= 0 &&
          e[2].eval(px, py) + bias[2] >= 0) {
        visit(x, y);
      }
    }
  }
}

}  // namespace catmull::detail
