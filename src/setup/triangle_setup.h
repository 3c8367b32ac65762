// Triangle setup: perspective divide, viewport, snapping to 1/256 pixel,
// orientation and culling, bounding box, and the plane equations of depth,
// 1/w and every varying (conventions.md, "Window and pixels" and
// "Interpolation arithmetic"). Runs once per (clipped) triangle; every
// rasterizer and every path consumes the same SetupTriangle, so they all
// evaluate the same planes at the same sample offsets.
//
// It comes in two halves so that the front end can reject a triangle from
// its positions alone: setup_geometry (snapped vertices -> orientation,
// culling, bounding box) and setup_planes (the varyings' planes, only for a
// triangle that is kept). setup_triangle runs both.
#pragma once

#include <algorithm>
#include <cstdint>

#include "catmull/limits.h"
#include "catmull/options.h"
#include "catmull/scene.h"
#include "geometry/vertex_stage.h"

namespace catmull::detail {

// v(dx, dy) = v0 + dvdx * dx + dvdy * dy, in float32, in that order; dx, dy
// are the sample's offsets from snapped vertex 0 in pixels (exact: multiples
// of 1/256 below 2^16).
// (No default member initializers: setup writes the planes a frame needs
// and nothing else, and a SetupTriangle is not zeroed for the others.)
struct Plane {
  float v0;
  float dvdx;
  float dvdy;
  float at(float dx, float dy) const {
    const float a = dvdx * dx;
    const float b = dvdy * dy;
    return (v0 + a) + b;
  }
};

// Where a triangle is on screen: all that the rasterizers' coverage needs.
struct TriangleGeometry {
  // Snapped window coordinates in 1/256 pixel, y down, ordered so that the
  // doubled signed area (x1-x0)(y2-y0) - (x2-x0)(y1-y0) is > 0 (clockwise
  // on screen). Vertex 0 is the triangle's first vertex.
  int32_t x[3];
  int32_t y[3];
  int64_t area2;
  // Pixel bounding box of the samples it may cover, clamped to the image,
  // inclusive; never empty for a triangle that setup keeps.
  int min_x, min_y, max_x, max_y;
  bool back_facing;   // clockwise in NDC
};

struct SetupTriangle : TriangleGeometry {
  SetupTriangle() {}  // leaves every field to setup (no zeroing of 336 bytes)
  explicit SetupTriangle(const TriangleGeometry& g) : TriangleGeometry(g) {}
  uint32_t id;        // triangle id in the flattened scene
  uint32_t mesh;      // index of the mesh it came from
  Plane depth;        // window depth, before polygon offset
  float depth_offset; // added to depth per sample, then clamped to [0, 1]
  Plane inv_w;        // 1 / w_clip
  glm::vec4 flat_color;     // Shading::kFlat only: linear RGBA
  // The four colour varyings are equal at the three corners (a material
  // colour, a one-colour mesh): their planes are (c, 0, 0) and every path
  // reads c as it is, without the perspective divide, so a constant colour
  // stays exactly constant (and costs no interpolation).
  bool constant_color = false;
  // Likewise the three normal varyings (a flat face's corners share their
  // normal, as a whole floor's or a CAD model's faces do): planes (n, 0,
  // 0), read as they are on every path, so that the shading normal is
  // exactly the face's and is normalised once a batch, not per sample.
  bool constant_normal = false;
  // Last: a frame sets up only the slots it needs, and the fields above
  // fill the first two cache lines, all that visibility rendering writes.
  Plane var[kNumVaryings];  // varying / w (perspective) or varying (affine)
};

struct SetupParams {
  int width = 0;
  int height = 0;
  bool reversed_z = false;    // window depth = z_clip / w (else (z_ndc + 1) / 2)
  bool ndc_reversed = false;  // --ndc with reversed depth: (1 - z_ndc) / 2
  Interpolation interpolation = Interpolation::kPerspective;
  CullMode cull = CullMode::kNone;
  PolygonOffset offset;
  // The samples' positions inside a pixel span [sample_lo, sample_hi] in
  // 1/256 pixel from its top-left corner, on both axes: the centre (128)
  // at 1x, the extremes of the MSAA pattern otherwise. The bounding box
  // covers every pixel one of those samples may fall in.
  int sample_lo = 128;
  int sample_hi = 128;
  // Planes are set up for these varying slots only (bit k: slot k); the
  // others are left as they were. A frame evaluates only the slots it needs.
  uint32_t varying_mask = ~0u;
};

enum class SetupResult { kKept, kCulled, kDegenerate, kEmpty };

// Pixel bounding box, inclusive, of the samples a triangle with snapped
// vertices (x[k], y[k]) may cover, clamped to the image: pixel i's samples
// lie at i * 256 + [lo, hi] (SetupParams::sample_lo, sample_hi). Empty when
// min > max on an axis. (Floor and ceiling division by 256 as arithmetic
// shifts: exact for negative values too.)
struct SampleBox {
  int min_x, min_y, max_x, max_y;
};
[[gnu::always_inline]] inline SampleBox sample_box(const int32_t x[3], const int32_t y[3], int lo, int hi, int width,
                                                  int height) {
  const int64_t min_xf = std::min({x[0], x[1], x[2]}), max_xf = std::max({x[0], x[1], x[2]});
  const int64_t min_yf = std::min({y[0], y[1], y[2]}), max_yf = std::max({y[0], y[1], y[2]});
  constexpr int kBits = 8;
  static_assert(kSubpixelScale == 1 << kBits);
  return SampleBox{int(std::max<int64_t>(0, -((hi - min_xf) >> kBits))),
                   int(std::max<int64_t>(0, -((hi - min_yf) >> kBits))),
                   int(std::min<int64_t>(width - 1, (max_xf - lo) >> kBits)),
                   int(std::min<int64_t>(height - 1, (max_yf - lo) >> kBits))};
}

// One vertex after the perspective divide and the viewport, snapped.
struct SnappedVertex {
  int32_t x = 0, y = 0;  // 1/256 pixel
  float r = 0.0f;        // 1 / w_clip
  float depth = 0.0f;    // window depth
  bool valid = false;    // inside the snapping range (false only for w <= 0 or NaN)
};

SnappedVertex snap_vertex(const glm::vec4& clip, const SetupParams& params);

// Orientation, culling and bounding box of the triangle s[0..2] into `out`
// (x, y, area2, bbox, back_facing). `swapped`: vertices 1 and 2 were
// exchanged to make the triangle clockwise on screen. `known_kept`: the
// caller has already found it kept (the fast path's SIMD triage decides
// exactly this function's outcome), so the culling and empty tests are
// skipped and only `out` is filled.
SetupResult setup_geometry(const SnappedVertex s[3], const SetupParams& params, TriangleGeometry& out,
                           bool& swapped, bool known_kept = false);

// The planes of depth (with polygon offset), 1/w and the varyings of
// params.varying_mask, for a triangle setup_geometry kept. `s` and `v` are
// in the caller's vertex order (before the swap).
void setup_planes(const SnappedVertex s[3], const ClipVertex* const v[3], bool swapped,
                  const SetupParams& params, SetupTriangle& out);

// setup_planes without depth, depth_offset and 1/w (the caller has them:
// setup on demand, from the triangle's bin record); of s only x, y and r
// are read.
void setup_varying_planes(const SnappedVertex s[3], const ClipVertex* const v[3], bool swapped,
                          const SetupParams& params, SetupTriangle& out);

// Plane through values a[0..2] at the snapped vertices, in double, rounded
// once to float.
inline Plane make_plane(const float a[3], double dx1, double dy1, double dx2, double dy2, double inv_det) {
  const double d1 = double(a[1]) - a[0];
  const double d2 = double(a[2]) - a[0];
  Plane p;
  p.v0 = a[0];
  p.dvdx = float((d1 * dy2 - d2 * dy1) * inv_det);
  p.dvdy = float((d2 * dx1 - d1 * dx2) * inv_det);
  return p;
}

// The snapped vertices' offsets from vertex 0, in pixels, and the inverse
// determinant every plane divides by (in the oriented order).
struct PlaneBasis {
  double dx1, dy1, dx2, dy2, inv_det;
};

inline PlaneBasis plane_basis(int32_t x0, int32_t y0, int32_t x1, int32_t y1, int32_t x2, int32_t y2) {
  const double sc = 1.0 / kSubpixelScale;
  PlaneBasis b;
  b.dx1 = (x1 - x0) * sc, b.dy1 = (y1 - y0) * sc;
  b.dx2 = (x2 - x0) * sc, b.dy2 = (y2 - y0) * sc;
  b.inv_det = 1.0 / (b.dx1 * b.dy2 - b.dx2 * b.dy1);
  return b;
}

inline PlaneBasis plane_basis(const SnappedVertex* const s[3]) {
  return plane_basis(s[0]->x, s[0]->y, s[1]->x, s[1]->y, s[2]->x, s[2]->y);
}

// setup_planes' varyings (those of params.varying_mask), in the oriented
// order: corner(i, k) is slot k's value at oriented corner i, r[i] that
// corner's 1/w. One body for every source of the corner values (the
// ClipVertex ones of setup_planes, the mesh's arrays of setup on
// demand), so that all give the same bits.
template <class Corner>
inline void varying_planes_of(const Corner& corner, const float r[3], const PlaneBasis& b, const SetupParams& params,
                              SetupTriangle& out) {
  const bool perspective = params.interpolation == Interpolation::kPerspective;
  uint32_t varyings = params.varying_mask & ((1u << kNumVaryings) - 1);
  // Slots first .. first + count - 1, all needed and equal at the three
  // corners: planes (c, 0, 0), read as they are (constant_color,
  // constant_normal), and taken out of the interpolated ones.
  auto constant = [&](int first, int count) {
    const uint32_t slots = ((1u << count) - 1) << first;
    if ((varyings & slots) != slots) return false;
    for (int k = first; k < first + count; ++k)
      if (!(corner(0, k) == corner(1, k) && corner(0, k) == corner(2, k))) return false;
    for (int k = first; k < first + count; ++k) out.var[k] = Plane{corner(0, k), 0.0f, 0.0f};
    varyings &= ~slots;
    return true;
  };
  out.constant_color = constant(kVarColor, 4);
  out.constant_normal = constant(kVarNormal, 3);
  for (uint32_t mask = varyings; mask; mask &= mask - 1) {
    const int k = __builtin_ctz(mask);
    float q[3];
    for (int i = 0; i < 3; ++i) q[i] = perspective ? corner(i, k) * r[i] : corner(i, k);
    out.var[k] = make_plane(q, b.dx1, b.dy1, b.dx2, b.dy2, b.inv_det);
  }
}

inline void varying_planes(const ClipVertex* const v[3], const float r[3], const PlaneBasis& b,
                           const SetupParams& params, SetupTriangle& out) {
  varying_planes_of([&](int i, int k) { return v[i]->var[k]; }, r, b, params, out);
}

// Sets up triangle (a, b, c) into `out`. kDegenerate: zero area after
// snapping; kEmpty: covers no sample of the image's bounding box (or, in
// single-sample rendering with a box of at most 2x2 pixels, none of them).
SetupResult setup_triangle(const ClipVertex& a, const ClipVertex& b, const ClipVertex& c,
                           const SetupParams& params, SetupTriangle& out);

// The offset (signed, in window-depth units) that polygon offset adds for
// depth plane `depth` with vertex depths d[3] (conventions.md, "Polygon
// offset"): factor * max(|dz/dx|, |dz/dy|) + units * r, negated for
// reversed depth so that positive values always push away from the eye.
float polygon_offset(const Plane& depth, const float d[3], PolygonOffset offset, bool reversed);

}  // namespace catmull::detail
