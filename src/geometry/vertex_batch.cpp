// Highway kernel of vertex_batch.h, compiled once per SIMD target. Vertices
// go through in groups of as many lanes as a vector of doubles has (the
// outcodes' plane distances are double, as clip_outcode computes them), the
// positions transposed into lanes and the results back out by plain loops.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "geometry/vertex_batch.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "catmull/camera.h"
#include "catmull/limits.h"
#include "geometry/vertex_batch.h"
#include "geometry/vertex_stage.h"

#ifndef CATMULL_VERTEX_BATCH_JOB
#define CATMULL_VERTEX_BATCH_JOB
namespace catmull::detail {
struct VertexJob {
  const glm::vec3* positions;
  size_t n;
  const float* m;  // column-major 4x4: m[4 * column + row]
  const ClipPlanes* planes;
  const SetupParams* params;
  glm::vec4* clip;
  uint8_t* outcode;
  SnappedVertex* snapped;
};

}  // namespace catmull::detail
#endif

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void VertexStage(const VertexJob& job) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<float, decltype(dd)> df;
  const hn::Rebind<int32_t, decltype(dd)> di;
  constexpr size_t kMax = HWY_MAX_BYTES / sizeof(double);
  const size_t lanes = hn::Lanes(dd);
  const float* m = job.m;
  const SetupParams& p = *job.params;
  const ClipPlanes& planes = *job.planes;
  const float hw = float(p.width) * 0.5f;
  const float hh = float(p.height) * 0.5f;
  const auto one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const auto lo = hn::Set(df, float(kMinWindowCoord)), hi = hn::Set(df, float(kMaxWindowCoord));
  const auto scale = hn::Set(df, float(kSubpixelScale));

  // Each plane's non-zero coefficients, in component order. (A plane with
  // none gives d = 0 for every vertex, never outside: a zero term stands in.)
  struct PlaneTerms {
    int count;
    int comp[4];
    double coef[4];
  };
  PlaneTerms terms[6];
  for (int k = 0; k < planes.count; ++k) {
    PlaneTerms& pt = terms[k];
    pt.count = 0;
    for (int i = 0; i < 4; ++i)
      if (planes.plane[k][i] != 0.0f) pt.comp[pt.count] = i, pt.coef[pt.count++] = double(planes.plane[k][i]);
    if (pt.count == 0) pt.comp[0] = 0, pt.coef[0] = 0.0, pt.count = 1;
  }

  alignas(64) float px[kMax], py[kMax], pz[kMax];
  alignas(64) float cx[kMax], cy[kMax], cz[kMax], cw[kMax];
  alignas(64) float r[kMax], depth[kMax];
  alignas(64) int32_t sx[kMax], sy[kMax], valid[kMax], finite[kMax];
  alignas(64) double code[kMax];

  for (size_t first = 0; first < job.n; first += lanes) {
    const size_t count = std::min(lanes, job.n - first);
    hn::Vec<decltype(df)> x, y, z;
    if (count == lanes) {
      hn::LoadInterleaved3(df, &job.positions[first].x, x, y, z);
    } else {
      for (size_t i = 0; i < lanes; ++i) {
        const glm::vec3 q = i < count ? job.positions[first + i] : glm::vec3(0.0f);
        px[i] = q.x, py[i] = q.y, pz[i] = q.z;
      }
      x = hn::Load(df, px), y = hn::Load(df, py), z = hn::Load(df, pz);
    }
    // transform_to_clip: ((m0 x + m1 y) + m2 z) + m3 per row.
    auto row = [&](int i) {
      return hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(df, m[i]), x), hn::Mul(hn::Set(df, m[4 + i]), y)),
                             hn::Mul(hn::Set(df, m[8 + i]), z)),
                     hn::Set(df, m[12 + i]));
    };
    const auto c0 = row(0), c1 = row(1), c2 = row(2), c3 = row(3);
    if (!job.clip) {
    } else if (count == lanes) {
      hn::StoreInterleaved4(c0, c1, c2, c3, df, &job.clip[first].x);
    } else {
      hn::Store(c0, df, cx);
      hn::Store(c1, df, cy);
      hn::Store(c2, df, cz);
      hn::Store(c3, df, cw);
      for (size_t i = 0; i < count; ++i) job.clip[first + i] = glm::vec4(cx[i], cy[i], cz[i], cw[i]);
    }
    const auto fin = hn::And(hn::And(hn::And(hn::IsFinite(x), hn::IsFinite(y)), hn::And(hn::IsFinite(z), hn::IsFinite(c0))),
                             hn::And(hn::IsFinite(c1), hn::And(hn::IsFinite(c2), hn::IsFinite(c3))));
    hn::Store(hn::VecFromMask(di, hn::RebindMask(di, fin)), di, finite);

    // clip_outcode: per plane, the double sum of the products of its
    // non-zero coefficients in x, y, z, w order (each product exact), as
    // clip_outcode skips the zero ones.
    const hn::Vec<decltype(dd)> dc[4] = {hn::PromoteTo(dd, c0), hn::PromoteTo(dd, c1), hn::PromoteTo(dd, c2),
                                         hn::PromoteTo(dd, c3)};
    auto oc = hn::Zero(dd);
    for (int k = 0; k < planes.count; ++k) {
      const PlaneTerms& pt = terms[k];
      auto d = hn::Mul(hn::Set(dd, pt.coef[0]), dc[pt.comp[0]]);
      for (int i = 1; i < pt.count; ++i) d = hn::Add(d, hn::Mul(hn::Set(dd, pt.coef[i]), dc[pt.comp[i]]));
      oc = hn::Add(oc, hn::IfThenElseZero(hn::Lt(d, hn::Zero(dd)), hn::Set(dd, double(1u << k))));
    }
    hn::Store(oc, dd, code);

    // snap_vertex.
    const auto rw = hn::Div(one, c3);
    const auto xn = hn::Mul(c0, rw), yn = hn::Mul(c1, rw), zn = hn::Mul(c2, rw);
#if HWY_NATIVE_FMA
    const auto vxw = hn::MulAdd(xn, hn::Set(df, hw), hn::Set(df, hw));
    const auto vyw = hn::MulAdd(hn::Neg(yn), hn::Set(df, hh), hn::Set(df, hh));
#else
    alignas(64) float xs[kMax], ys[kMax];
    hn::Store(xn, df, xs);
    hn::Store(yn, df, ys);
    for (size_t i = 0; i < lanes; ++i) {
      xs[i] = std::fma(xs[i], hw, hw);
      ys[i] = std::fma(-ys[i], hh, hh);
    }
    const auto vxw = hn::Load(df, xs), vyw = hn::Load(df, ys);
#endif
    const auto ok = hn::And(hn::And(hn::Ge(vxw, lo), hn::Le(vxw, hi)), hn::And(hn::Ge(vyw, lo), hn::Le(vyw, hi)));
    hn::Store(hn::VecFromMask(di, hn::RebindMask(di, ok)), di, valid);
#if HWY_TARGET == HWY_SCALAR
    // (Highway's scalar NearestInt adds 0.5 in float, which can round up
    // below a tie: round as snap_vertex does.)
    sx[0] = valid[0] ? int32_t(std::nearbyint(hn::GetLane(vxw) * float(kSubpixelScale))) : 0;
    sy[0] = valid[0] ? int32_t(std::nearbyint(hn::GetLane(vyw) * float(kSubpixelScale))) : 0;
    (void)scale;
#else
    // cvtps2dq: to nearest, ties to even (MXCSR's default), as snap_vertex.
    hn::Store(hn::IfThenElseZero(hn::RebindMask(di, ok), hn::NearestInt(hn::Mul(vxw, scale))), di, sx);
    hn::Store(hn::IfThenElseZero(hn::RebindMask(di, ok), hn::NearestInt(hn::Mul(vyw, scale))), di, sy);
#endif
    hn::Store(rw, df, r);
    hn::Vec<decltype(df)> dep;
    if (p.reversed_z) dep = zn;
    else if (p.ndc_reversed) dep = hn::Sub(half, hn::Mul(zn, half));
    else dep = hn::Add(hn::Mul(zn, half), half);
    hn::Store(hn::IfThenElseZero(ok, dep), df, depth);

    for (size_t i = 0; i < count; ++i) {
      const size_t g = first + i;
      const uint8_t c = finite[i] ? uint8_t(code[i]) : kOutcodeNonFinite;
      job.outcode[g] = c;
      if (c != 0) continue;
      SnappedVertex& s = job.snapped[g];
      s.x = sx[i];
      s.y = sy[i];
      s.r = r[i];
      s.depth = depth[i];
      s.valid = valid[i] != 0;
    }
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(VertexStage);

void vertex_stage_simd(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                       const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, uint8_t* outcode,
                       SnappedVertex* snapped) {
  float m[16];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[4 * c + r] = clip_from_world[c][r];
  HWY_DYNAMIC_DISPATCH(VertexStage)(VertexJob{positions, n, m, &planes, &params, clip, outcode, snapped});
}

void vertex_stage_scalar(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                         const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, uint8_t* outcode,
                         SnappedVertex* snapped) {
  for (size_t i = 0; i < n; ++i) {
    const glm::vec3& p = positions[i];
    const glm::vec4 c = transform_to_clip(clip_from_world, p);
    if (clip) clip[i] = c;
    if (!is_finite(p) || !is_finite(c)) {
      outcode[i] = kOutcodeNonFinite;
      continue;
    }
    outcode[i] = uint8_t(clip_outcode(c, planes));
    if (outcode[i] == 0) snapped[i] = snap_vertex(c, params);
  }
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
