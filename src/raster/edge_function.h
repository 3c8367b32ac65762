// Integer edge functions and the top-left fill rule, shared by both
// rasterizers (conventions.md, "Window and pixels").
#pragma once

#include <cstdint>

#include "catmull/limits.h"
#include "setup/triangle_setup.h"

namespace catmull::detail {

// Sample of pixel i along one axis, in 1/256 pixel: its centre.
inline int64_t sample_fixed(int i) { return int64_t(i) * kSubpixelScale + kSubpixelHalf; }

// Edge from vertex a to vertex b of a clockwise-on-screen triangle (y down):
// E(p) = (xb - xa)(py - ya) - (yb - ya)(px - xa), > 0 strictly inside.
struct Edge {
  int64_t xa, ya, dx, dy;
  // Top-left rule: a sample with E == 0 is inside only on a left edge
  // (going up, dy < 0) or a top edge (horizontal, going right: the third
  // vertex is below it).
  // (Bitwise, not short-circuit: the compiler made a branch of `||`, which
  // mispredicts on every other edge of a model's triangles.)
  bool top_left() const { return (dy < 0) | ((dy == 0) & (dx > 0)); }
  int64_t eval(int64_t px, int64_t py) const { return dx * (py - ya) - dy * (px - xa); }
};

// Edge k runs from vertex k to vertex k + 1 (mod 3).
inline Edge triangle_edge(const SetupTriangle& t, int k) {
  const int k1 = k == 2 ? 0 : k + 1;
  return Edge{t.x[k], t.y[k], int64_t(t.x[k1]) - t.x[k], int64_t(t.y[k1]) - t.y[k]};
}

inline int64_t floor_div64(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
inline int64_t ceil_div64(int64_t a, int64_t b) { return -floor_div64(-a, b); }

}  // namespace catmull::detail
