// Clipping in homogeneous clip space, before the perspective divide.
// Planes: near always, far unless infinite or disabled, and x/y against the
// guard band (catmull/limits.h), never against the viewport.
#pragma once

#include <glm/glm.hpp>

#include "geometry/vertex_stage.h"

namespace catmull::detail {

// Each plane p keeps the points with dot(p, clip) >= 0.
struct ClipPlanes {
  glm::vec4 plane[6];
  int count = 0;
};

// `reversed_z`: clip z lies in [0, w] (catmull's reversed projection), else
// in [-w, w] (OpenGL). `clip_far`: include the far plane.
ClipPlanes make_clip_planes(int width, int height, bool reversed_z, bool clip_far);

// Sutherland-Hodgman against every plane: at most 3 + 6 vertices.
inline constexpr int kMaxClipVertices = 9;

enum class ClipResult { kInside, kOutside, kClipped };

// Bit k set: `clip` is outside plane k (the same test clip_triangle makes).
// A triangle is kOutside when its vertices' outcodes share a bit, kInside
// when their union is empty: the front end decides both from per-vertex
// outcodes computed once in the vertex stage.
uint32_t clip_outcode(const glm::vec4& clip, const ClipPlanes& planes);

// Clips triangle `in` into the convex polygon `out` (fan it from out[0]).
// kInside: untouched, out = in. kOutside: nothing left. kClipped: `count`
// vertices in out. New vertices interpolate clip position and varyings
// linearly in clip space, computed in double from the inside vertex toward
// the outside one, so a shared edge is cut at the same point from both sides.
ClipResult clip_triangle(const ClipVertex in[3], const ClipPlanes& planes,
                         ClipVertex out[kMaxClipVertices], int& count);

}  // namespace catmull::detail
