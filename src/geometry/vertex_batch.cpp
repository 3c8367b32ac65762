// Highway kernel of vertex_batch.h, compiled once per SIMD target. Vertices
// go through in groups of as many lanes as a vector of doubles has (the
// outcodes' plane distances are double, as clip_outcode computes them), the
// positions transposed into lanes and each result field stored as a vector.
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
  VertexSlots out;
};

}  // namespace catmull::detail
#endif

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The outcodes of the vertices in (c0, c1, c2, c3), float tag DF, as
// int32 lanes: per plane, the double sum of the products of its non-zero
// coefficients in x, y, z, w order (each product exact), as clip_outcode
// skips the zero ones. kSplit: DF's vector is twice as wide as a vector of
// doubles with its lane count, so its halves go through one at a time.
struct PlaneTerms {
  int count;
  int comp[4];
  double coef[4];
};

template <class DD, class V>
HWY_INLINE hn::Vec<DD> plane_bits(DD dd, const V (&dc)[4], const PlaneTerms* terms, int count) {
  auto oc = hn::Zero(dd);
  for (int k = 0; k < count; ++k) {
    const PlaneTerms& pt = terms[k];
    auto d = hn::Mul(hn::Set(dd, pt.coef[0]), dc[pt.comp[0]]);
    for (int i = 1; i < pt.count; ++i) d = hn::Add(d, hn::Mul(hn::Set(dd, pt.coef[i]), dc[pt.comp[i]]));
    oc = hn::Add(oc, hn::IfThenElseZero(hn::Lt(d, hn::Zero(dd)), hn::Set(dd, double(1u << k))));
  }
  return oc;
}

template <bool kSplit, class DF, class VF>
HWY_INLINE hn::Vec<hn::RebindToSigned<DF>> outcodes(DF df, VF c0, VF c1, VF c2, VF c3, const PlaneTerms* terms,
                                                    int count) {
  const hn::RebindToSigned<DF> di;
#if HWY_TARGET != HWY_SCALAR  // (no halves there)
  if constexpr (kSplit) {
    const hn::Half<DF> dh;
    const hn::Rebind<double, decltype(dh)> dd;
    const hn::Rebind<int32_t, decltype(dd)> dhi;
    auto half_codes = [&](auto x, auto y, auto z, auto w) {
      const hn::Vec<decltype(dd)> dc[4] = {hn::PromoteTo(dd, x), hn::PromoteTo(dd, y), hn::PromoteTo(dd, z),
                                           hn::PromoteTo(dd, w)};
      return hn::DemoteTo(dhi, plane_bits(dd, dc, terms, count));
    };
    const auto lo = half_codes(hn::LowerHalf(dh, c0), hn::LowerHalf(dh, c1), hn::LowerHalf(dh, c2),
                               hn::LowerHalf(dh, c3));
    const auto hi = half_codes(hn::UpperHalf(dh, c0), hn::UpperHalf(dh, c1), hn::UpperHalf(dh, c2),
                               hn::UpperHalf(dh, c3));
    return hn::Combine(di, hi, lo);
  } else
#endif
  {
    const hn::Rebind<double, DF> dd;
    const hn::Vec<decltype(dd)> dc[4] = {hn::PromoteTo(dd, c0), hn::PromoteTo(dd, c1), hn::PromoteTo(dd, c2),
                                         hn::PromoteTo(dd, c3)};
    (void)df;
    return hn::DemoteTo(di, plane_bits(dd, dc, terms, count));
  }
}

template <bool kSplit, class DF>
void VertexStageT(const VertexJob& job, DF df) {
  const hn::RebindToSigned<DF> di;
  constexpr size_t kMax = HWY_MAX_BYTES / sizeof(float);
  const size_t lanes = hn::Lanes(df);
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
  PlaneTerms terms[6];
  for (int k = 0; k < planes.count; ++k) {
    PlaneTerms& pt = terms[k];
    pt.count = 0;
    for (int i = 0; i < 4; ++i)
      if (planes.plane[k][i] != 0.0f) pt.comp[pt.count] = i, pt.coef[pt.count++] = double(planes.plane[k][i]);
    if (pt.count == 0) pt.comp[0] = 0, pt.coef[0] = 0.0, pt.count = 1;
  }
  // A quick test in float that every vertex of a vector is inside every
  // plane, which spares the double outcodes (most vectors): possible when
  // each plane is s c + t w (c one of x, y, z; s = +-1; t >= 0), as
  // make_clip_planes' are. t = 0: s c >= 0, and t = 1: fl(s c + w) >= 0, are
  // exact (a rounded sum has the sign of the exact one). Other t: with t'
  // just below t and w a positive normal float, fl(t' w) < t w, so
  // fl(s c + fl(t' w)) >= 0 implies s c + t w > 0.
  struct QuickPlane {
    int comp;
    bool negate;
    int kind;  // 0: t = 0, 1: t = 1, 2: t' = tq
    float tq;
    float tq_hi;  // just above t (the outside test, below)
  };
  QuickPlane quick[6];
  bool quick_ok = true, quick_w = false;
  for (int k = 0; k < planes.count && quick_ok; ++k) {
    const glm::vec4& pl = planes.plane[k];
    int comp = -1, nonzero = 0;
    for (int i = 0; i < 3; ++i)
      if (pl[i] != 0.0f) comp = i, ++nonzero;
    quick_ok = nonzero == 1 && (pl[comp] == 1.0f || pl[comp] == -1.0f) && pl.w >= 0.0f && std::isfinite(pl.w);
    if (!quick_ok) break;
    QuickPlane& q = quick[k];
    q.comp = comp;
    q.negate = pl[comp] < 0.0f;
    q.kind = pl.w == 0.0f ? 0 : pl.w == 1.0f ? 1 : 2;
    q.tq = float(double(pl.w) * (1.0 - 0x1p-20));
    q.tq_hi = float(double(pl.w) * (1.0 + 0x1p-20));
    quick_w |= q.kind == 2;
  }

  alignas(64) float px[kMax], py[kMax], pz[kMax];
  alignas(64) float cx[kMax], cy[kMax], cz[kMax], cw[kMax];
  const hn::Rebind<uint8_t, DF> d8;
  const auto izero = hn::Zero(di);
  // The last, partial group goes through these.
  alignas(64) float r[kMax], depth[kMax];
  alignas(64) int32_t sx[kMax], sy[kMax];
  alignas(64) uint8_t code[kMax];
  const VertexSlots& out = job.out;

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
    const auto ok_i = hn::RebindMask(di, ok);
    hn::Vec<decltype(di)> ix, iy;
#if HWY_TARGET == HWY_SCALAR
    // (Highway's scalar NearestInt adds 0.5 in float, which can round up
    // below a tie: round as snap_vertex does.)
    const bool valid = hn::GetLane(hn::VecFromMask(di, ok_i)) != 0;
    ix = hn::Set(di, valid ? int32_t(std::nearbyint(hn::GetLane(vxw) * float(kSubpixelScale))) : 0);
    iy = hn::Set(di, valid ? int32_t(std::nearbyint(hn::GetLane(vyw) * float(kSubpixelScale))) : 0);
    (void)scale;
#else
    // cvtps2dq: to nearest, ties to even (MXCSR's default), as snap_vertex.
    ix = hn::IfThenElseZero(ok_i, hn::NearestInt(hn::Mul(vxw, scale)));
    iy = hn::IfThenElseZero(ok_i, hn::NearestInt(hn::Mul(vyw, scale)));
#endif
    hn::Vec<decltype(df)> dep;
    if (p.reversed_z) dep = zn;
    else if (p.ndc_reversed) dep = hn::Sub(half, hn::Mul(zn, half));
    else dep = hn::Add(hn::Mul(zn, half), half);
    dep = hn::IfThenElseZero(ok, dep);
    // The outcode: the planes' bits, kOutcodeUnsnapped where none is set
    // but the snapping failed, kOutcodeNonFinite over everything.
    bool all_inside = quick_ok;
    if (quick_ok) {
      const auto fzero = hn::Zero(df);
      // (w a normal float of at least 2^-100 where a plane needs t' w.)
      auto inside = quick_w ? hn::Gt(c3, hn::Set(df, 0x1p-100f)) : hn::Eq(c3, c3);
      for (int k = 0; k < planes.count; ++k) {
        const QuickPlane& q = quick[k];
        const auto c = q.comp == 0 ? c0 : q.comp == 1 ? c1 : c2;
        const auto sc = q.negate ? hn::Neg(c) : c;
        const auto d = q.kind == 0 ? sc : q.kind == 1 ? hn::Add(sc, c3) : hn::Add(sc, hn::Mul(hn::Set(df, q.tq), c3));
        inside = hn::And(inside, hn::Not(hn::Lt(d, fzero)));
      }
      all_inside = hn::AllTrue(df, inside);
    }
    // Where some vertex is not inside: each plane's bit from float bounds
    // where every lane is decided, else the double outcodes. t = 0 and t =
    // 1 decide exactly (the sign of a rounded sum is the exact one's); for
    // other t, fl(tq w) and fl(tq_hi w) lie on either side of t w for a
    // normal w of either sign (tq < t < tq_hi by 2^-20 relative, more than
    // a rounding), so s c + t w lies strictly between s c + the smaller and
    // s c + the larger: the bit is 0 where fl(s c + smaller) >= 0, 1 where
    // fl(s c + larger) < 0 (w = 0: both are s c itself, exact).
    bool decided = false;
    auto quick_codes = izero;
    if (quick_ok && !all_inside) {
      const auto fzero = hn::Zero(df);
      const auto aw = hn::Abs(c3);
      auto known = quick_w ? hn::Or(hn::And(hn::Ge(aw, hn::Set(df, 0x1p-100f)), hn::Le(aw, hn::Set(df, 0x1p100f))),
                                    hn::Eq(c3, fzero))
                           : hn::Eq(c3, c3);
      for (int k = 0; k < planes.count; ++k) {
        const QuickPlane& q = quick[k];
        const auto c = q.comp == 0 ? c0 : q.comp == 1 ? c1 : c2;
        const auto sc = q.negate ? hn::Neg(c) : c;
        hn::Mask<decltype(df)> in_k, out_k;
        if (q.kind == 2) {
          const auto a = hn::Mul(hn::Set(df, q.tq), c3), b = hn::Mul(hn::Set(df, q.tq_hi), c3);
          in_k = hn::Not(hn::Lt(hn::Add(sc, hn::Min(a, b)), fzero));
          out_k = hn::Lt(hn::Add(sc, hn::Max(a, b)), fzero);
        } else {
          const auto d = q.kind == 0 ? sc : hn::Add(sc, c3);
          in_k = hn::Not(hn::Lt(d, fzero));
          out_k = hn::Lt(d, fzero);
        }
        known = hn::And(known, hn::Or(in_k, out_k));
        quick_codes = hn::Or(quick_codes, hn::IfThenElseZero(hn::RebindMask(di, out_k), hn::Set(di, int32_t(1u << k))));
      }
      decided = hn::AllTrue(df, known);
    }
    auto oci = all_inside ? izero : decided ? quick_codes : outcodes<kSplit>(df, c0, c1, c2, c3, terms, planes.count);
    oci = hn::Or(oci, hn::IfThenZeroElse(hn::Or(ok_i, hn::Ne(oci, izero)), hn::Set(di, kOutcodeUnsnapped)));
    oci = hn::IfThenElse(hn::RebindMask(di, fin), oci, hn::Set(di, kOutcodeNonFinite));
    const auto oc8 = hn::DemoteTo(d8, oci);
    if (count == lanes) {
      hn::StoreU(oc8, d8, out.outcode + first);
      hn::StoreU(ix, di, out.x + first);
      hn::StoreU(iy, di, out.y + first);
      hn::StoreU(rw, df, out.r + first);
      hn::StoreU(dep, df, out.depth + first);
    } else {
      hn::Store(oc8, d8, code);
      hn::Store(ix, di, sx);
      hn::Store(iy, di, sy);
      hn::Store(rw, df, r);
      hn::Store(dep, df, depth);
      std::memcpy(out.outcode + first, code, count);
      std::memcpy(out.x + first, sx, count * sizeof(int32_t));
      std::memcpy(out.y + first, sy, count * sizeof(int32_t));
      std::memcpy(out.r + first, r, count * sizeof(float));
      std::memcpy(out.depth + first, depth, count * sizeof(float));
    }
  }
}

// Whole float vectors, their outcodes in two halves of doubles; on the
// scalar target, one vertex at a time.
void VertexStage(const VertexJob& job) {
#if HWY_TARGET == HWY_SCALAR
  VertexStageT<false>(job, hn::Rebind<float, hn::ScalableTag<double>>());
#else
  VertexStageT<true>(job, hn::ScalableTag<float>());
#endif
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(VertexStage);

void vertex_stage_simd(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                       const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, const VertexSlots& out) {
  float m[16];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[4 * c + r] = clip_from_world[c][r];
  HWY_DYNAMIC_DISPATCH(VertexStage)(VertexJob{positions, n, m, &planes, &params, clip, out});
}

void vertex_stage_scalar(const glm::vec3* positions, size_t n, const glm::mat4& clip_from_world,
                         const ClipPlanes& planes, const SetupParams& params, glm::vec4* clip, const VertexSlots& out) {
  for (size_t i = 0; i < n; ++i) {
    const glm::vec3& p = positions[i];
    const glm::vec4 c = transform_to_clip(clip_from_world, p);
    if (clip) clip[i] = c;
    if (!is_finite(p) || !is_finite(c)) {
      out.outcode[i] = kOutcodeNonFinite;
      continue;
    }
    const uint8_t code = uint8_t(clip_outcode(c, planes));
    out.store(i, code, code == 0 ? snap_vertex(c, params) : SnappedVertex{});
  }
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
