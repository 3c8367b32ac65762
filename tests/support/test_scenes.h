// Scene generators shared by the test programs (fixed seeds, deterministic).
#pragma once

#include <cstdint>
#include <vector>

#include "catmull/catmull.h"

namespace catmull::test {

// A mesh in clip coordinates with w = 1 (render with RenderOptions::ndc):
// a (cells_x + 1) x (cells_y + 1) grid of vertices spanning [-1.2, 1.2]^2
// (past every image edge) with interior vertices jittered by up to
// `jitter` of a cell, each quad split along a random diagonal (the other
// one where the random one would fold a triangle over its neighbour or make
// a needle), each triangle's winding random (so with culling off it covers every sample
// exactly once). z in (-1, 1) varies smoothly.
Mesh make_jittered_grid(int cells_x, int cells_y, uint32_t seed, float jitter = 0.45f);

enum class SoupKind {
  kTiny,      // sub-pixel to ~2 px
  kSmall,     // ~2 to 20 px
  kLarge,     // up to several times the screen
  kSliver,    // long and very thin
  kOffscreen, // partly or wholly outside the viewport (past the guard band too)
  kNearPlane, // crossing the near plane or behind the eye
  kMixed,     // all of the above
};

// `count` independent triangles in world space, seen by soup_camera().
Mesh make_soup(SoupKind kind, int count, uint32_t seed);

// The camera that make_soup's triangles are placed for: at (0, 0, 5) looking
// at the origin, 45 degrees, near 0.1, far 100.
Camera soup_camera();

// Renders with the given options (width, height, rasterizer, ...) and all
// AOVs; fails the calling test on error.
Framebuffer render_all_aovs(const Scene& scene, const Camera& camera, RenderOptions options);

}  // namespace catmull::test
