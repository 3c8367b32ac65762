// Triangle setup of the fast path in SIMD (Google Highway, runtime
// dispatch): the geometry half of setup (setup_geometry) over many
// triangles at once, to find the few that setup must look at. In a
// sub-pixel soup most triangles are empty (their box holds no sample, or
// at 1x none of its at most 2x2 pixel centres is covered), and a mesh seen
// edge-on is half culled; those are decided here, eight or sixteen at a
// time, and only the others go through the scalar front end.
#pragma once

#include <cstddef>
#include <cstdint>

#include "geometry/vertex_batch.h"
#include "setup/triangle_setup.h"

namespace catmull::detail {

struct TriageCounts {
  uint64_t outside = 0;     // wholly outside a clip plane (clip_triangle's kOutside: counted as clipped)
  uint64_t culled = 0;      // setup_geometry would return kCulled
  uint64_t degenerate = 0;  // kDegenerate (zero area after snapping)
  uint64_t empty = 0;       // kEmpty (covers no sample)
};

// Triangles t in [0, n), n <= 64, with corners vertex_base + indices[3t + k]
// into `vertices` (as the front end's vertex stage left them). Bit t of the
// result is set when the front end must process triangle t one by one: a
// corner outside a clip plane, not finite or not snapped (outcode != 0),
// or a triangle setup_geometry keeps. The others are wholly outside one
// clip plane (with every corner finite: the scalar front end's kOutside),
// culled, degenerate or empty, counted into `counts`, exactly as the
// scalar front end and setup_geometry decide them with `params`.
uint64_t triage_triangles(const uint32_t* indices, size_t n, uint64_t vertex_base, const VertexSlots& vertices,
                          const SetupParams& params, TriageCounts& counts);

// What setup makes of a kept triangle inside every clip plane when no
// varying is needed (a bin record's fields): the vertices in clockwise
// order (setup_geometry's swap) and the planes of depth and 1/w
// (setup_planes; no polygon offset).
struct RecordPlanes {
  int32_t x[3], y[3];
  Plane depth, inv_w;
};

// For the triangles t of `which` (bits of [0, n), n <= 64, each kept by
// triage_triangles, with corners as there) whose three corners have
// outcode 0: out[t], bit for bit what setup_geometry and setup_planes
// give. Returns the bits of `which` it made (the others: a corner's
// outcode is not 0, for the scalar front end).
uint64_t record_planes(const uint32_t* indices, size_t n, uint64_t vertex_base, const VertexSlots& vertices,
                       uint64_t which, RecordPlanes* out);

}  // namespace catmull::detail
