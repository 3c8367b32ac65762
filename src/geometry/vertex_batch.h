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

// For positions[0 .. n), with c = transform_to_clip(clip_from_world, p):
// clip[i] = c where `clip` is not null (the front end leaves it null and
// recomputes c, the same bits, for the few triangles it clips: storing 16
// bytes a vertex cost more than that); outcode[i] = kOutcodeNonFinite when
// p or c is not finite, else
// clip_outcode(c, planes); and, where outcode[i] == 0,
// snapped[i] = snap_vertex(c, params) (elsewhere snapped[i] is
// unspecified). The arithmetic is the scalar functions', operation for
// operation: float products and sums in their order, never fused, the
// outcodes' plane distances in double, and snapping's fused multiply-add
// fused on every target (in hardware where the target has it, else
// std::fma per lane).
void vertex_stage_simd(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                       const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, uint8_t* outcode,
                       SnappedVertex* snapped);

// The same, one vertex at a time with the scalar functions: the reference.
void vertex_stage_scalar(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                         const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, uint8_t* outcode,
                         SnappedVertex* snapped);

}  // namespace catmull::detail
