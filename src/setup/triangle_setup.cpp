#include "setup/triangle_setup.h"

#include <algorithm>
#include <cmath>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include "catmull/limits.h"
#include "raster/edge_function.h"  // the rasterizers' edge test, for tiny triangles

namespace catmull::detail {

namespace {

// Round to nearest, ties to even (the default rounding mode), as int32.
inline int32_t round_to_int(float v) {
#if defined(__SSE__)
  return _mm_cvtss_si32(_mm_set_ss(v));  // MXCSR's mode: round to nearest even
#else
  return int32_t(std::nearbyint(v));
#endif
}

}  // namespace

float polygon_offset(const Plane& depth, const float d[3], PolygonOffset offset, bool reversed) {
  if (offset.factor == 0.0f && offset.units == 0.0f) return 0.0f;
  const float dz = std::max(std::fabs(depth.dvdx), std::fabs(depth.dvdy));
  const float zmax = std::max({std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])});
  // r = 2^(e - 23), e the exponent of the largest |z| (float32 depth).
  const float r = zmax > 0.0f ? std::ldexp(1.0f, std::ilogb(zmax) - 23) : std::ldexp(1.0f, -149);
  const float o = offset.factor * dz + offset.units * r;
  return reversed ? -o : o;
}

SnappedVertex snap_vertex(const glm::vec4& clip, const SetupParams& p) {
  // conventions.md: r = 1 / w, x_ndc = x r, y_ndc = y r rounded to float32,
  // then x_w = fma(x_ndc, W/2, W/2), y_w = fma(-y_ndc, H/2, H/2).
  SnappedVertex s;
  s.r = 1.0f / clip.w;
  const float x_ndc = clip.x * s.r;
  const float y_ndc = clip.y * s.r;
  const float z_ndc = clip.z * s.r;
  const float hw = float(p.width) * 0.5f;
  const float hh = float(p.height) * 0.5f;
  const float xw = std::fma(x_ndc, hw, hw);
  const float yw = std::fma(-y_ndc, hh, hh);
  // Round to nearest, ties to even (the default rounding mode); the product
  // by 256 is exact. Clipping keeps xw, yw inside the guard band; the test
  // below only stops a vertex that slipped past it (w <= 0 or NaN) from
  // reaching the integer conversion.
  const float lo = float(kMinWindowCoord), hi = float(kMaxWindowCoord);
  s.valid = xw >= lo && xw <= hi && yw >= lo && yw <= hi;
  if (!s.valid) return s;
  s.x = round_to_int(xw * float(kSubpixelScale));
  s.y = round_to_int(yw * float(kSubpixelScale));
  if (p.reversed_z) {
    s.depth = z_ndc;  // clip z in [0, w]
  } else if (p.ndc_reversed) {
    s.depth = 0.5f - z_ndc * 0.5f;
  } else {
    s.depth = z_ndc * 0.5f + 0.5f;
  }
  return s;
}

SetupResult setup_geometry(const SnappedVertex s_in[3], const SetupParams& params, TriangleGeometry& out,
                           bool& swapped, bool known_kept) {
  if (!s_in[0].valid || !s_in[1].valid || !s_in[2].valid) return SetupResult::kDegenerate;
  int64_t area2 = int64_t(s_in[1].x - s_in[0].x) * (s_in[2].y - s_in[0].y) -
                  int64_t(s_in[2].x - s_in[0].x) * (s_in[1].y - s_in[0].y);
  if (area2 == 0) return SetupResult::kDegenerate;
  // Counter-clockwise in NDC (y up) is clockwise in window space (y down),
  // i.e. area2 < 0: that is a front face.
  const bool back = area2 > 0;
  if (!known_kept && ((params.cull == CullMode::kBack && back) || (params.cull == CullMode::kFront && !back)))
    return SetupResult::kCulled;
  swapped = area2 < 0;  // orient clockwise on screen, keeping vertex 0 first
  const SnappedVertex& a = s_in[0];
  const SnappedVertex& b = swapped ? s_in[2] : s_in[1];
  const SnappedVertex& c = swapped ? s_in[1] : s_in[2];
  if (swapped) area2 = -area2;

  // Bounding box of the samples it may cover.
  const int32_t vx[3] = {a.x, b.x, c.x}, vy[3] = {a.y, b.y, c.y};
  const SampleBox box = sample_box(vx, vy, params.sample_lo, params.sample_hi, params.width, params.height);
  const int64_t lo = params.sample_lo, hi = params.sample_hi;
  const int64_t x_lo = box.min_x, x_hi = box.max_x, y_lo = box.min_y, y_hi = box.max_y;
  if (x_lo > x_hi || y_lo > y_hi) return SetupResult::kEmpty;
  // A box of at most 2x2 pixel centres (single-sample rendering) that the
  // triangle covers none of is empty too: decided here with the
  // rasterizers' own edge test (E + bias >= 0 at each centre, top-left
  // rule), so such a triangle costs no planes, bin or raster work. Most of
  // a sub-pixel soup ends here.
  if (!known_kept && lo == kSubpixelHalf && hi == kSubpixelHalf && x_hi - x_lo <= 1 && y_hi - y_lo <= 1) {
    const Edge e[3] = {Edge{a.x, a.y, int64_t(b.x) - a.x, int64_t(b.y) - a.y},
                       Edge{b.x, b.y, int64_t(c.x) - b.x, int64_t(c.y) - b.y},
                       Edge{c.x, c.y, int64_t(a.x) - c.x, int64_t(a.y) - c.y}};
    const int64_t bias[3] = {e[0].top_left() ? 0 : -1, e[1].top_left() ? 0 : -1, e[2].top_left() ? 0 : -1};
    bool covers = false;
    for (int64_t y = y_lo; y <= y_hi && !covers; ++y) {
      const int64_t py = y * kSubpixelScale + kSubpixelHalf;
      for (int64_t x = x_lo; x <= x_hi && !covers; ++x) {
        const int64_t px = x * kSubpixelScale + kSubpixelHalf;
        covers = e[0].eval(px, py) + bias[0] >= 0 && e[1].eval(px, py) + bias[1] >= 0 &&
                 e[2].eval(px, py) + bias[2] >= 0;
      }
    }
    if (!covers) return SetupResult::kEmpty;
  }

  out.x[0] = a.x, out.x[1] = b.x, out.x[2] = c.x;
  out.y[0] = a.y, out.y[1] = b.y, out.y[2] = c.y;
  out.area2 = area2;
  out.min_x = int(x_lo);
  out.max_x = int(x_hi);
  out.min_y = int(y_lo);
  out.max_y = int(y_hi);
  out.back_facing = back;
  return SetupResult::kKept;
}

namespace {

// The caller's vertices in the oriented (clockwise) order: 1 and 2
// exchanged where setup_geometry swapped them.
struct Oriented {
  const SnappedVertex* s[3];
  const ClipVertex* v[3];
  Oriented(const SnappedVertex s_in[3], const ClipVertex* const v_in[3], bool swapped)
      : s{&s_in[0], swapped ? &s_in[2] : &s_in[1], swapped ? &s_in[1] : &s_in[2]},
        v{v_in[0], swapped ? v_in[2] : v_in[1], swapped ? v_in[1] : v_in[2]} {}
};

}  // namespace

void setup_planes(const SnappedVertex s_in[3], const ClipVertex* const v_in[3], bool swapped,
                  const SetupParams& params, SetupTriangle& out) {
  const Oriented o(s_in, v_in, swapped);
  const SnappedVertex* const* s = o.s;
  const PlaneBasis b = plane_basis(s);
  const float d[3] = {s[0]->depth, s[1]->depth, s[2]->depth};
  out.depth = make_plane(d, b.dx1, b.dy1, b.dx2, b.dy2, b.inv_det);
  out.depth_offset = polygon_offset(out.depth, d, params.offset, params.reversed_z || params.ndc_reversed);
  const float r[3] = {s[0]->r, s[1]->r, s[2]->r};
  out.inv_w = make_plane(r, b.dx1, b.dy1, b.dx2, b.dy2, b.inv_det);
  varying_planes(o.v, r, b, params, out);
}

void setup_varying_planes(const SnappedVertex s_in[3], const ClipVertex* const v_in[3], bool swapped,
                          const SetupParams& params, SetupTriangle& out) {
  const Oriented o(s_in, v_in, swapped);
  const SnappedVertex* const* s = o.s;
  const float r[3] = {s[0]->r, s[1]->r, s[2]->r};
  varying_planes(o.v, r, plane_basis(s), params, out);
}

SetupResult setup_triangle(const ClipVertex& a, const ClipVertex& b, const ClipVertex& c,
                           const SetupParams& params, SetupTriangle& out) {
  const SnappedVertex s[3] = {snap_vertex(a.clip, params), snap_vertex(b.clip, params),
                              snap_vertex(c.clip, params)};
  bool swapped = false;
  const SetupResult r = setup_geometry(s, params, out, swapped);
  if (r != SetupResult::kKept) return r;
  const ClipVertex* v[3] = {&a, &b, &c};
  setup_planes(s, v, swapped, params, out);
  return SetupResult::kKept;
}

}  // namespace catmull::detail
