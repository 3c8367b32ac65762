// The vertex stage of the fast path in SIMD (Google Highway, runtime
// dispatch): clip position, clip outcode and snapped window position of many
// vertices at once, equal bit for bit to the scalar functions it replaces
// (transform_to_clip, clip_outcode, snap_vertex), which the reference path
// keeps calling one vertex at a time (vertex_stage_scalar).
#pragma once

#include <cstddef>
#include <cstdint>

#include <glm/glm.hpp>

#include "geometry/clip.h"
#include "setup/triangle_setup.h"

namespace catmull::detail {

// Outcode of a vertex with a NaN or infinite position (input or clip
// space): its triangles are dropped and counted.
inline constexpr uint8_t kOutcodeNonFinite = 0x80;
// Added to the outcode of a vertex inside every clip plane whose snapping
// failed (SnappedVertex::valid false: w = 0 on the eye, or NaN after the
// divide). Its triangles are degenerate, as setup_geometry finds them.
inline constexpr uint8_t kOutcodeUnsnapped = 0x40;
// The clip planes' bits of an outcode (clip_outcode: at most six planes).
inline constexpr uint8_t kOutcodePlanes = 0x3f;

// Where the vertex stage writes, one array a field, so that the setup
// triage reads 8 bytes a vertex (x, y), and the x and y of consecutive
// vertices as vectors. Vertex i is outcode[i], x[i], ...
struct VertexSlots {
  uint8_t* outcode = nullptr;
  int32_t* x = nullptr;  // snapped, 1/256 pixel
  int32_t* y = nullptr;
  float* r = nullptr;      // 1 / w_clip
  float* depth = nullptr;  // window depth

  VertexSlots at(size_t i) const { return {outcode + i, x + i, y + i, r + i, depth + i}; }
  // Vertex i as snap_vertex gave it (meaningful where outcode[i] has no
  // plane bit: the vertex stage stores the snapped fields only there).
  SnappedVertex snapped(size_t i) const {
    return SnappedVertex{x[i], y[i], r[i], depth[i], (outcode[i] & kOutcodeUnsnapped) == 0};
  }
  void store(size_t i, uint8_t code, const SnappedVertex& s) const {
    outcode[i] = code != 0 || s.valid ? code : kOutcodeUnsnapped;
    if (outcode[i] != 0) return;
    x[i] = s.x, y[i] = s.y, r[i] = s.r, depth[i] = s.depth;
  }
};

// For positions[0 .. n), with c = transform_to_clip(clip_from_world, p):
// clip[i] = c where `clip` is not null (the front end leaves it null and
// recomputes c, the same bits, for the few triangles it clips: storing 16
// bytes a vertex cost more than that); out.outcode[i] = kOutcodeNonFinite
// when p or c is not finite, else clip_outcode(c, planes), plus
// kOutcodeUnsnapped when that is 0 and snap_vertex(c, params) is not
// valid; and, where out.outcode[i] == 0, the fields of out hold
// snap_vertex(c, params) (elsewhere they are unspecified). The arithmetic is the scalar functions',
// operation for operation: float products and sums in their order, never
// fused, the outcodes' plane distances in double, and snapping's fused
// multiply-add fused on every target (in hardware where the target has
// it, else std::fma per lane).
void vertex_stage_simd(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                       const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, const VertexSlots& out);

// The same, one vertex at a time with the scalar functions: the reference.
void vertex_stage_scalar(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                         const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, const VertexSlots& out);

}  // namespace catmull::detail
