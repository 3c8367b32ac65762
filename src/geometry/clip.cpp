#include "geometry/clip.h"

#include <cmath>

#include "catmull/limits.h"

namespace catmull::detail {

ClipPlanes make_clip_planes(int width, int height, bool reversed_z, bool clip_far) {
  ClipPlanes p;
  // Window x in [-G, W + G]  <=>  -k w <= x_clip <= k w with k = 1 + 2G / W.
  const float kx = 1.0f + 2.0f * float(kGuardBandPixels) / float(width);
  const float ky = 1.0f + 2.0f * float(kGuardBandPixels) / float(height);
  if (reversed_z) {
    p.plane[p.count++] = glm::vec4(0, 0, -1, 1);  // near: z <= w
    if (clip_far) p.plane[p.count++] = glm::vec4(0, 0, 1, 0);  // far: z >= 0
  } else {
    p.plane[p.count++] = glm::vec4(0, 0, 1, 1);  // near: z >= -w
    if (clip_far) p.plane[p.count++] = glm::vec4(0, 0, -1, 1);  // far: z <= w
  }
  p.plane[p.count++] = glm::vec4(1, 0, 0, kx);
  p.plane[p.count++] = glm::vec4(-1, 0, 0, kx);
  p.plane[p.count++] = glm::vec4(0, 1, 0, ky);
  p.plane[p.count++] = glm::vec4(0, -1, 0, ky);
  return p;
}

namespace {

double plane_distance(const glm::vec4& p, const glm::vec4& c) {
  return double(p.x) * c.x + double(p.y) * c.y + double(p.z) * c.z + double(p.w) * c.w;
}

// The point of segment (inside a, outside b) on the plane: a + t (b - a).
ClipVertex intersect(const ClipVertex& a, double da, const ClipVertex& b, double db) {
  const double t = da / (da - db);
  ClipVertex r;
  for (int i = 0; i < 4; ++i) r.clip[i] = float(a.clip[i] + t * (double(b.clip[i]) - a.clip[i]));
  for (int i = 0; i < kNumVaryings; ++i) r.var[i] = float(a.var[i] + t * (double(b.var[i]) - a.var[i]));
  return r;
}

}  // namespace

uint32_t clip_outcode(const glm::vec4& clip, const ClipPlanes& planes) {
  // plane_distance without its zero terms: adding an exact zero changes
  // nothing but the sign of a zero result, which `< 0` does not see. Every
  // plane here has one or two non-zero coefficients.
  uint32_t code = 0;
  for (int k = 0; k < planes.count; ++k) {
    const glm::vec4& p = planes.plane[k];
    double d = 0.0;
    if (p.x != 0.0f) d += double(p.x) * clip.x;
    if (p.y != 0.0f) d += double(p.y) * clip.y;
    if (p.z != 0.0f) d += double(p.z) * clip.z;
    if (p.w != 0.0f) d += double(p.w) * clip.w;
    code |= uint32_t(d < 0.0) << k;
  }
  return code;
}

ClipResult clip_triangle(const ClipVertex in[3], const ClipPlanes& planes,
                         ClipVertex out[kMaxClipVertices], int& count) {
  const uint32_t oc[3] = {clip_outcode(in[0].clip, planes), clip_outcode(in[1].clip, planes),
                          clip_outcode(in[2].clip, planes)};
  if (oc[0] & oc[1] & oc[2]) return ClipResult::kOutside;
  const uint32_t any_out = oc[0] | oc[1] | oc[2];
  if (!any_out) return ClipResult::kInside;

  ClipVertex buf_a[kMaxClipVertices], buf_b[kMaxClipVertices];
  ClipVertex* src = buf_a;
  ClipVertex* dst = buf_b;
  int n = 3;
  for (int v = 0; v < 3; ++v) src[v] = in[v];
  for (int k = 0; k < planes.count; ++k) {
    if (!(any_out & (1u << k))) continue;
    const glm::vec4& pl = planes.plane[k];
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const ClipVertex& a = src[i];
      const ClipVertex& b = src[(i + 1) % n];
      const double da = plane_distance(pl, a.clip);
      const double db = plane_distance(pl, b.clip);
      if (da >= 0.0) dst[m++] = a;
      if ((da >= 0.0) != (db >= 0.0)) {
        dst[m++] = da >= 0.0 ? intersect(a, da, b, db) : intersect(b, db, a, da);
      }
    }
    n = m;
    std::swap(src, dst);
    if (n < 3) return ClipResult::kOutside;
  }
  for (int i = 0; i < n; ++i) out[i] = src[i];
  count = n;
  return ClipResult::kClipped;
}

}  // namespace catmull::detail
