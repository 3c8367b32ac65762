#include "setup/triangle_setup.h"

#include <algorithm>
#include <cmath>

#include "catmull/limits.h"

namespace catmull::detail {

namespace {

// Floor and ceiling of a / b for b > 0.
int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int64_t ceil_div(int64_t a, int64_t b) { return -floor_div(-a, b); }

struct Snapped {
  int32_t x, y;
  float r;      // 1 / w_clip
  float depth;  // window depth
  bool valid;   // inside the snapping range (false only for w <= 0 or NaN)
};

Snapped project(const ClipVertex& v, const SetupParams& p) {
  // conventions.md: r = 1 / w, x_ndc = x r, y_ndc = y r rounded to float32,
  // then x_w = fma(x_ndc, W/2, W/2), y_w = fma(-y_ndc, H/2, H/2).
  Snapped s;
  s.r = 1.0f / v.clip.w;
  const float x_ndc = v.clip.x * s.r;
  const float y_ndc = v.clip.y * s.r;
  const float z_ndc = v.clip.z * s.r;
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
  s.x = int32_t(std::nearbyint(xw * float(kSubpixelScale)));
  s.y = int32_t(std::nearbyint(yw * float(kSubpixelScale)));
  if (p.reversed_z) {
    s.depth = z_ndc;  // clip z in [0, w]
  } else if (p.ndc_reversed) {
    s.depth = 0.5f - z_ndc * 0.5f;
  } else {
    s.depth = z_ndc * 0.5f + 0.5f;
  }
  return s;
}

// Plane through values a[0..2] at the snapped vertices, in double, rounded
// once to float.
Plane make_plane(const float a[3], double dx1, double dy1, double dx2, double dy2, double inv_det) {
  const double d1 = double(a[1]) - a[0];
  const double d2 = double(a[2]) - a[0];
  Plane p;
  p.v0 = a[0];
  p.dvdx = float((d1 * dy2 - d2 * dy1) * inv_det);
  p.dvdy = float((d2 * dx1 - d1 * dx2) * inv_det);
  return p;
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

SetupResult setup_triangle(const ClipVertex& a, const ClipVertex& b, const ClipVertex& c,
                           const SetupParams& params, SetupTriangle& out) {
  const ClipVertex* v[3] = {&a, &b, &c};
  Snapped s[3] = {project(a, params), project(b, params), project(c, params)};
  if (!s[0].valid || !s[1].valid || !s[2].valid) return SetupResult::kDegenerate;

  int64_t area2 = int64_t(s[1].x - s[0].x) * (s[2].y - s[0].y) -
                  int64_t(s[2].x - s[0].x) * (s[1].y - s[0].y);
  if (area2 == 0) return SetupResult::kDegenerate;
  // Counter-clockwise in NDC (y up) is clockwise in window space (y down),
  // i.e. area2 < 0: that is a front face.
  const bool back = area2 > 0;
  if ((params.cull == CullMode::kBack && back) || (params.cull == CullMode::kFront && !back))
    return SetupResult::kCulled;
  if (area2 < 0) {  // orient clockwise on screen, keeping vertex 0 first
    std::swap(s[1], s[2]);
    std::swap(v[1], v[2]);
    area2 = -area2;
  }

  // Bounding box of the samples (i + 1/2, j + 1/2) it may cover.
  const int64_t min_xf = std::min({s[0].x, s[1].x, s[2].x});
  const int64_t max_xf = std::max({s[0].x, s[1].x, s[2].x});
  const int64_t min_yf = std::min({s[0].y, s[1].y, s[2].y});
  const int64_t max_yf = std::max({s[0].y, s[1].y, s[2].y});
  const int64_t x_lo = std::max<int64_t>(0, ceil_div(min_xf - kSubpixelHalf, kSubpixelScale));
  const int64_t x_hi = std::min<int64_t>(params.width - 1, floor_div(max_xf - kSubpixelHalf, kSubpixelScale));
  const int64_t y_lo = std::max<int64_t>(0, ceil_div(min_yf - kSubpixelHalf, kSubpixelScale));
  const int64_t y_hi = std::min<int64_t>(params.height - 1, floor_div(max_yf - kSubpixelHalf, kSubpixelScale));
  if (x_lo > x_hi || y_lo > y_hi) return SetupResult::kEmpty;

  for (int i = 0; i < 3; ++i) {
    out.x[i] = s[i].x;
    out.y[i] = s[i].y;
  }
  out.area2 = area2;
  out.min_x = int(x_lo);
  out.max_x = int(x_hi);
  out.min_y = int(y_lo);
  out.max_y = int(y_hi);
  out.back_facing = back;

  const double sc = 1.0 / kSubpixelScale;
  const double dx1 = (s[1].x - s[0].x) * sc, dy1 = (s[1].y - s[0].y) * sc;
  const double dx2 = (s[2].x - s[0].x) * sc, dy2 = (s[2].y - s[0].y) * sc;
  const double inv_det = 1.0 / (dx1 * dy2 - dx2 * dy1);

  const float d[3] = {s[0].depth, s[1].depth, s[2].depth};
  out.depth = make_plane(d, dx1, dy1, dx2, dy2, inv_det);
  out.depth_offset = polygon_offset(out.depth, d, params.offset, params.reversed_z || params.ndc_reversed);
  const float r[3] = {s[0].r, s[1].r, s[2].r};
  out.inv_w = make_plane(r, dx1, dy1, dx2, dy2, inv_det);
  const bool perspective = params.interpolation == Interpolation::kPerspective;
  for (int k = 0; k < kNumVaryings; ++k) {
    float q[3];
    for (int i = 0; i < 3; ++i) q[i] = perspective ? v[i]->var[k] * s[i].r : v[i]->var[k];
    out.var[k] = make_plane(q, dx1, dy1, dx2, dy2, inv_det);
  }
  return SetupResult::kKept;
}

}  // namespace catmull::detail
