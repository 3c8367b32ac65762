// Highway kernel of setup_batch.h, compiled once per SIMD target. Exact:
// snapped coordinates differ by less than 2^25 (limits.h), so the doubled
// area and the edge functions at pixel centres, products of two such
// differences and their difference, are below 2^52 and exact in double.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "setup/setup_batch.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "catmull/limits.h"
#include "setup/setup_batch.h"
#include "simd/mask_bits-inl.h"

#ifndef CATMULL_SETUP_BATCH_JOB
#define CATMULL_SETUP_BATCH_JOB
namespace catmull::detail {
struct TriageJob {
  const uint32_t* indices;
  size_t n;
  uint64_t vertex_base;
  VertexSlots vertices;
  const SetupParams* params;
  TriageCounts* counts;
};
static_assert(kWindowSpanFixed < (int64_t{1} << 25));
}  // namespace catmull::detail
#endif

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The snapped x and y of the corners of triangles [first, first + count)
// of the job, as lanes of tag D (lanes past count: zero, flagged), and
// each triangle's OR of its corners' outcodes (a consecutive group's three
// vector loads each, else gathered one corner at a time); a flagged
// triangle's corners are zero.
// outside: 1 where the triangle is wholly outside one clip plane (its
// corners' outcodes share a plane bit) and every corner is finite: the
// scalar front end's kOutside, decided here.
template <class D>
struct Corners {
  hn::Vec<D> x[3], y[3], flag, outside;
};

// Whether corners with outcodes a, b, c make a triangle the scalar front
// end drops as wholly outside (after its non-finite test).
HWY_INLINE int32_t wholly_outside(uint8_t a, uint8_t b, uint8_t c) {
  return ((a | b | c) & kOutcodeNonFinite) == 0 && (a & b & c & kOutcodePlanes) != 0;
}

// A corner outside, not finite or not snapped (outcode != 0) is the
// scalar front end's; its x and y are unspecified: zeroed, to keep the
// kernels' arithmetic in range.
template <class D>
HWY_INLINE void zero_flagged(D di, Corners<D>& c) {
  const auto flagged = hn::Ne(c.flag, hn::Zero(di));
  for (int k = 0; k < 3; ++k) c.x[k] = hn::IfThenZeroElse(flagged, c.x[k]), c.y[k] = hn::IfThenZeroElse(flagged, c.y[k]);
}

// A group's corners one array a field, staged before any vector reads
// them (entries past the job's n: zero, flagged): written lane by lane
// and loaded as a vector right after, a vector waited for its stores to
// reach the cache (a forward from several stores fails).
struct StagedCorners {
  static constexpr size_t kSize = 64 + HWY_MAX_BYTES / sizeof(int32_t);
  alignas(64) int32_t x[3][kSize], y[3][kSize], flag[kSize], outside[kSize];
};

HWY_INLINE void stage_corners(const TriageJob& job, size_t padded, StagedCorners& s) {
  const VertexSlots& vs = job.vertices;
  for (size_t i = 0; i < padded; ++i) {
    if (i >= job.n) {
      for (int k = 0; k < 3; ++k) s.x[k][i] = s.y[k][i] = 0;
      s.flag[i] = 1;  // past the end: handled by nobody (masked off by the caller)
      s.outside[i] = 0;
      continue;
    }
    const uint32_t* idx = job.indices + 3 * i;
    uint8_t oc[3];
    for (int k = 0; k < 3; ++k) {
      const uint64_t g = job.vertex_base + idx[k];
      oc[k] = vs.outcode[g];
      s.x[k][i] = vs.x[g];
      s.y[k][i] = vs.y[g];
    }
    s.flag[i] = int32_t(oc[0] | oc[1] | oc[2]);
    s.outside[i] = wholly_outside(oc[0], oc[1], oc[2]);
  }
}

// Triangles [first, first + count) of the job, from the staged corners
// unless the job's corners are consecutive and the vector whole.
template <class D>
HWY_INLINE void load_corners(D di, const TriageJob& job, bool consecutive, uint32_t i0, size_t first, size_t count,
                             const StagedCorners* staged, Corners<D>& c) {
  const size_t lanes = hn::Lanes(di);
  const VertexSlots& vs = job.vertices;
  if (consecutive && count == lanes) {
    const uint64_t v = job.vertex_base + i0 + 3 * first;
    hn::LoadInterleaved3(di, vs.x + v, c.x[0], c.x[1], c.x[2]);
    hn::LoadInterleaved3(di, vs.y + v, c.y[0], c.y[1], c.y[2]);
    // The outcodes likewise, in bytes (wholly_outside's tests lane by lane).
    const hn::Rebind<uint8_t, D> d8;
    hn::Vec<decltype(d8)> a, b, e;
    hn::LoadInterleaved3(d8, vs.outcode + v, a, b, e);
    const auto any = hn::Or(hn::Or(a, b), e), all = hn::And(hn::And(a, b), e);
    const auto zero8 = hn::Zero(d8);
    const auto finite = hn::Eq(hn::And(any, hn::Set(d8, uint8_t(kOutcodeNonFinite))), zero8);
    const auto shared = hn::Ne(hn::And(all, hn::Set(d8, uint8_t(kOutcodePlanes))), zero8);
    const hn::RebindToUnsigned<D> du;
    c.flag = hn::BitCast(di, hn::PromoteTo(du, any));
    c.outside = hn::BitCast(di, hn::PromoteTo(du, hn::IfThenElseZero(hn::And(finite, shared), hn::Set(d8, uint8_t(1)))));
    zero_flagged(di, c);
    return;
  }
  for (int k = 0; k < 3; ++k) c.x[k] = hn::LoadU(di, staged->x[k] + first), c.y[k] = hn::LoadU(di, staged->y[k] + first);
  c.flag = hn::LoadU(di, staged->flag + first);
  c.outside = hn::LoadU(di, staged->outside + first);
  zero_flagged(di, c);
}

// Of the corners c (zeroed where flagged) and the orientation swap
// (vertices 1 and 2 exchanged where area2 < 0): corners b and c of the
// clockwise triangle, and the pixel box of the samples it may cover
// (setup_geometry's sample_box, floor and ceiling by shifts), empty or not.
template <class D>
struct TriangleBox {
  hn::Vec<D> bx, by, cx, cy, x_lo, x_hi, y_lo, y_hi;
  hn::Mask<D> empty;
};

template <class D>
HWY_INLINE TriangleBox<D> triangle_box(D di, hn::Mask<D> swap, const Corners<D>& c, const SetupParams& p) {
  TriangleBox<D> t;
  t.bx = hn::IfThenElse(swap, c.x[2], c.x[1]), t.by = hn::IfThenElse(swap, c.y[2], c.y[1]);
  t.cx = hn::IfThenElse(swap, c.x[1], c.x[2]), t.cy = hn::IfThenElse(swap, c.y[1], c.y[2]);
  const auto izero = hn::Zero(di);
  const auto lo = hn::Set(di, p.sample_lo), hi = hn::Set(di, p.sample_hi);
  const auto min_x = hn::Min(c.x[0], hn::Min(c.x[1], c.x[2])), max_x = hn::Max(c.x[0], hn::Max(c.x[1], c.x[2]));
  const auto min_y = hn::Min(c.y[0], hn::Min(c.y[1], c.y[2])), max_y = hn::Max(c.y[0], hn::Max(c.y[1], c.y[2]));
  t.x_lo = hn::Max(izero, hn::Neg(hn::ShiftRight<kSubpixelBits>(hn::Sub(hi, min_x))));
  t.x_hi = hn::Min(hn::Set(di, p.width - 1), hn::ShiftRight<kSubpixelBits>(hn::Sub(max_x, lo)));
  t.y_lo = hn::Max(izero, hn::Neg(hn::ShiftRight<kSubpixelBits>(hn::Sub(hi, min_y))));
  t.y_hi = hn::Min(hn::Set(di, p.height - 1), hn::ShiftRight<kSubpixelBits>(hn::Sub(max_y, lo)));
  t.empty = hn::Or(hn::Gt(t.x_lo, t.x_hi), hn::Gt(t.y_lo, t.y_hi));
  return t;
}

// setup_geometry's reading of area2's sign, in area2's lanes: zero is
// degenerate; culled are back faces (area2 > 0) or front faces (area2 < 0),
// as asked; clockwise on screen is (a, b, c) = (0, 1, 2), or (0, 2, 1)
// (swap) when area2 < 0.
template <class D>
struct Orientation {
  hn::Mask<D> degenerate, culled, swap;
};

template <class D>
HWY_INLINE Orientation<D> orientation(D d, hn::Vec<D> area2, CullMode cull) {
  const auto zero = hn::Zero(d);
  const auto front = hn::Lt(area2, zero);
  return {hn::Eq(area2, zero),
          cull == CullMode::kBack ? hn::Gt(area2, zero) : cull == CullMode::kFront ? front : hn::FirstN(d, 0),
          front};
}

// The outcome setup_geometry would give the first `count` lanes, in its
// order: degenerate, culled, empty, kept (flagged lanes: not decided here).
// Counts the decided ones; returns the bits of the others.
template <class D, class M>
HWY_INLINE uint64_t outcomes(D d, M flagged, M outside, M degenerate, M culled, M empty, size_t count,
                             TriageCounts& counts) {
  const auto valid = hn::Not(flagged);
  const auto is_degenerate = hn::And(valid, degenerate);
  const auto is_culled = hn::AndNot(degenerate, hn::And(valid, culled));  // (culled excludes area2 == 0 anyway)
  const auto is_empty = hn::AndNot(degenerate, hn::AndNot(culled, hn::And(valid, empty)));
  // (outside lanes are flagged: none of the above)
  const auto decided = hn::Or(outside, hn::Or(is_degenerate, hn::Or(is_culled, is_empty)));
  const uint64_t live = count >= 64 ? ~uint64_t{0} : (uint64_t{1} << count) - 1;
  counts.outside += uint64_t(__builtin_popcountll(mask_bits(d, outside) & live));
  counts.degenerate += uint64_t(__builtin_popcountll(mask_bits(d, is_degenerate) & live));
  counts.culled += uint64_t(__builtin_popcountll(mask_bits(d, is_culled) & live));
  counts.empty += uint64_t(__builtin_popcountll(mask_bits(d, is_empty) & live));
  return ~mask_bits(d, decided) & live;
}

// Triangles [begin, end) of the job in double lanes, exact for every
// snapped coordinate; bits of the result as TriageTriangles'.
uint64_t TriageDouble(const TriageJob& job, bool consecutive, uint32_t i0, const StagedCorners* staged, size_t begin,
                      size_t end) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<int32_t, decltype(dd)> di;
  const size_t lanes = hn::Lanes(dd);
  const SetupParams& p = *job.params;
  const bool single_sample = p.sample_lo == kSubpixelHalf && p.sample_hi == kSubpixelHalf;
  const auto izero = hn::Zero(di);

  uint64_t scalar = 0;
  for (size_t first = begin; first < end; first += lanes) {
    const size_t count = std::min(lanes, end - first);
    Corners<std::remove_const_t<decltype(di)>> c;
    load_corners(di, job, consecutive, i0, first, count, staged, c);
    const auto x0 = c.x[0], x1 = c.x[1], x2 = c.x[2], y0 = c.y[0], y1 = c.y[1], y2 = c.y[2];
    const auto flagged_i = hn::Ne(c.flag, izero);  // the scalar front end's
    const auto to_d = [&](auto v) { return hn::PromoteTo(dd, v); };
    // Masks between the double lanes and the int32 lanes (same count, other width).
    const auto to_dmask = [&](auto mi) { return hn::Ne(to_d(hn::IfThenElseZero(mi, hn::Set(di, 1))), hn::Zero(dd)); };
    const auto to_imask = [&](auto md) { return hn::Ne(hn::DemoteTo(di, hn::IfThenElseZero(md, hn::Set(dd, 1.0))), izero); };
    // setup_geometry: area2 = (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0).
    const auto area2 = hn::Sub(hn::Mul(to_d(hn::Sub(x1, x0)), to_d(hn::Sub(y2, y0))),
                               hn::Mul(to_d(hn::Sub(x2, x0)), to_d(hn::Sub(y1, y0))));
    const auto zero = hn::Zero(dd);
    const auto orient = orientation(dd, area2, p.cull);
    const auto degenerate = orient.degenerate, culled = orient.culled;
    const TriangleBox<std::remove_const_t<decltype(di)>> tb = triangle_box(di, to_imask(orient.swap), c, p);
    const auto bx = tb.bx, by = tb.by, cx = tb.cx, cy = tb.cy;
    const auto x_lo = tb.x_lo, x_hi = tb.x_hi, y_lo = tb.y_lo, y_hi = tb.y_hi;
    auto empty = tb.empty;
    if (single_sample) {
      // At most 2x2 centres: empty unless one is covered (the rasterizers'
      // E + bias >= 0 on each edge a->b, b->c, c->a).
      const auto one = hn::Set(di, 1);
      const auto tiny = hn::AndNot(empty, hn::And(hn::Not(hn::Gt(hn::Sub(x_hi, x_lo), one)), hn::Not(hn::Gt(hn::Sub(y_hi, y_lo), one))));
      const auto ax = to_d(x0), ay = to_d(y0);
      const auto bxd = to_d(bx), byd = to_d(by), cxd = to_d(cx), cyd = to_d(cy);
      struct E {
        hn::Vec<decltype(dd)> xa, ya, dx, dy, bias;
      };
      auto edge = [&](auto xa, auto ya, auto xb, auto yb) {
        const auto dx = hn::Sub(xb, xa), dy = hn::Sub(yb, ya);
        // Top-left: dy < 0, or dy == 0 and dx > 0; else bias -1.
        const auto tl = hn::Or(hn::Lt(dy, zero), hn::And(hn::Eq(dy, zero), hn::Gt(dx, zero)));
        return E{xa, ya, dx, dy, hn::IfThenZeroElse(tl, hn::Set(dd, -1.0))};
      };
      const E e[3] = {edge(ax, ay, bxd, byd), edge(bxd, byd, cxd, cyd), edge(cxd, cyd, ax, ay)};
      auto covered = hn::Lt(zero, zero);  // none yet
      const auto scale = hn::Set(dd, double(kSubpixelScale)), half = hn::Set(dd, double(kSubpixelHalf));
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
          const auto sx = hn::Add(x_lo, hn::Set(di, i)), sy = hn::Add(y_lo, hn::Set(di, j));
          const auto in_box = to_dmask(hn::And(hn::Not(hn::Gt(sx, x_hi)), hn::Not(hn::Gt(sy, y_hi))));
          const auto px = hn::Add(hn::Mul(to_d(sx), scale), half), py = hn::Add(hn::Mul(to_d(sy), scale), half);
          auto in = in_box;
          for (const E& k : e) {
            // E = dx (py - ya) - dy (px - xa), exact.
            const auto v = hn::Sub(hn::Mul(k.dx, hn::Sub(py, k.ya)), hn::Mul(k.dy, hn::Sub(px, k.xa)));
            in = hn::And(in, hn::Ge(hn::Add(v, k.bias), zero));
          }
          covered = hn::Or(covered, in);
        }
      }
      empty = hn::Or(empty, hn::AndNot(to_imask(covered), tiny));
    }
    scalar |= outcomes(dd, to_dmask(flagged_i), to_dmask(hn::Ne(c.outside, izero)), degenerate, culled,
                       to_dmask(empty), count, *job.counts)
              << first;
  }
  return scalar;
}

uint64_t TriageTriangles(const TriageJob& job) {
  const hn::ScalableTag<int32_t> di;
  const size_t lanes = hn::Lanes(di);
  const SetupParams& p = *job.params;
  const bool single_sample = p.sample_lo == kSubpixelHalf && p.sample_hi == kSubpixelHalf;
  const auto izero = hn::Zero(di);

  // A soup's corners are consecutive (indices[j] == indices[0] + j): then
  // the x and y of a group's corners are three vector loads each.
  // (An OR of differences, which the compiler vectorizes.)
  const uint32_t i0 = job.n > 0 ? job.indices[0] : 0;
  uint32_t differs = 0;
  for (uint32_t j = 0; j < uint32_t(3 * job.n); ++j) differs |= job.indices[j] ^ (i0 + j);
  const bool consecutive = job.n > 0 && differs == 0;

  // Groups of int32 lanes, twice as many as TriageDouble's: exact in int32
  // when every corner lies within 2^13 (32 pixels) of corner 0 (the doubled
  // area is then below 2^27, and the centre test's terms below 2^29, see
  // there); a group with a larger triangle goes to TriageDouble.
  constexpr int32_t kSmall = int32_t{1} << 13;
  // Staged for every vector that is not a whole one of consecutive corners
  // (TriageDouble's vectors are half as wide: a multiple of these lanes
  // covers both).
  StagedCorners staged_corners;
  const bool stage = !consecutive || job.n % lanes != 0;
  if (stage) stage_corners(job, (job.n + lanes - 1) / lanes * lanes, staged_corners);
  const StagedCorners* staged = stage ? &staged_corners : nullptr;
  uint64_t scalar = 0;
  for (size_t first = 0; first < job.n; first += lanes) {
    const size_t count = std::min(lanes, job.n - first);
    Corners<std::remove_const_t<decltype(di)>> c;
    load_corners(di, job, consecutive, i0, first, count, staged, c);
    const auto x0 = c.x[0], x1 = c.x[1], x2 = c.x[2], y0 = c.y[0], y1 = c.y[1], y2 = c.y[2];
    const auto flagged = hn::Ne(c.flag, izero);  // the scalar front end's
    // (Snapped coordinates lie within 2^25 of each other: these differences
    // do not overflow.)
    const auto ex1 = hn::Sub(x1, x0), ex2 = hn::Sub(x2, x0), ey1 = hn::Sub(y1, y0), ey2 = hn::Sub(y2, y0);
    const auto lim = hn::Set(di, kSmall);
    const auto small = hn::And(hn::And(hn::Lt(hn::Abs(ex1), lim), hn::Lt(hn::Abs(ex2), lim)),
                               hn::And(hn::Lt(hn::Abs(ey1), lim), hn::Lt(hn::Abs(ey2), lim)));
    if (!hn::AllTrue(di, hn::Or(small, flagged))) {
      scalar |= TriageDouble(job, consecutive, i0, staged, first, first + count);
      continue;
    }
    // setup_geometry: area2 = (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0).
    const auto area2 = hn::Sub(hn::Mul(ex1, ey2), hn::Mul(ex2, ey1));
    const auto orient = orientation(di, area2, p.cull);
    const auto degenerate = orient.degenerate, culled = orient.culled;
    const TriangleBox<std::remove_const_t<decltype(di)>> tb = triangle_box(di, orient.swap, c, p);
    const auto bx = tb.bx, by = tb.by, cx = tb.cx, cy = tb.cy;
    const auto x_lo = tb.x_lo, x_hi = tb.x_hi, y_lo = tb.y_lo, y_hi = tb.y_hi;
    auto empty = tb.empty;
    if (single_sample) {
      // At most 2x2 centres: empty unless one is covered (the rasterizers'
      // E + bias >= 0 on each edge a->b, b->c, c->a), with coordinates
      // relative to the box's first centre. A small triangle's box reaches
      // within 2^14 of each of its corners (even clamped to the image, the
      // box keeps a corner on each side of it), so the relative coordinates
      // and differences are below 2^14 and each product below 2^28.
      const auto one = hn::Set(di, 1);
      const auto tiny = hn::AndNot(empty, hn::And(hn::Not(hn::Gt(hn::Sub(x_hi, x_lo), one)),
                                                  hn::Not(hn::Gt(hn::Sub(y_hi, y_lo), one))));
      // The first centre, and the corners relative to it (zero where not tiny).
      const auto px0 = hn::Add(hn::ShiftLeft<kSubpixelBits>(x_lo), hn::Set(di, kSubpixelHalf));
      const auto py0 = hn::Add(hn::ShiftLeft<kSubpixelBits>(y_lo), hn::Set(di, kSubpixelHalf));
      auto rel = [&](auto v, auto origin) { return hn::IfThenElseZero(tiny, hn::Sub(v, origin)); };
      const auto ax = rel(x0, px0), ay = rel(y0, py0), bxr = rel(bx, px0), byr = rel(by, py0);
      const auto cxr = rel(cx, px0), cyr = rel(cy, py0);
      struct E {
        hn::Vec<decltype(di)> e00, step_x, step_y;  // E at the first centre (bias in), per pixel in x and y
      };
      auto edge = [&](auto xa, auto ya, auto xb, auto yb) {
        const auto dx = hn::Sub(xb, xa), dy = hn::Sub(yb, ya);
        // Top-left: dy < 0, or dy == 0 and dx > 0; else bias -1.
        const auto tl = hn::Or(hn::Lt(dy, izero), hn::And(hn::Eq(dy, izero), hn::Gt(dx, izero)));
        // E = dx (py - ya) - dy (px - xa) at the first centre: (px, py) = (0, 0).
        const auto e = hn::Sub(hn::Mul(dy, xa), hn::Mul(dx, ya));
        return E{hn::Add(e, hn::IfThenZeroElse(tl, hn::Set(di, -1))), hn::Neg(hn::ShiftLeft<kSubpixelBits>(dy)),
                 hn::ShiftLeft<kSubpixelBits>(dx)};
      };
      const E e[3] = {edge(ax, ay, bxr, byr), edge(bxr, byr, cxr, cyr), edge(cxr, cyr, ax, ay)};
      auto covered = hn::FirstN(di, 0);
      const auto minus_one = hn::Set(di, -1);
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
          const auto in_box = hn::And(hn::Not(hn::Gt(hn::Add(x_lo, hn::Set(di, i)), x_hi)),
                                      hn::Not(hn::Gt(hn::Add(y_lo, hn::Set(di, j)), y_hi)));
          auto in = in_box;
          for (const E& k : e) {
            auto v = k.e00;
            if (i) v = hn::Add(v, k.step_x);
            if (j) v = hn::Add(v, k.step_y);
            in = hn::And(in, hn::Gt(v, minus_one));  // v >= 0
          }
          covered = hn::Or(covered, in);
        }
      }
      empty = hn::Or(empty, hn::AndNot(covered, tiny));
    }
    scalar |= outcomes(di, flagged, hn::Ne(c.outside, izero), degenerate, culled, empty, count, *job.counts) << first;
  }
  return scalar;
}

uint64_t RecordPlanesTarget(const uint32_t* indices, size_t n, uint64_t vertex_base, const VertexSlots& vs,
                            uint64_t which, RecordPlanes* out) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<int32_t, decltype(dd)> di;
  const hn::Rebind<float, decltype(dd)> df;
  constexpr size_t kMax = HWY_MAX_BYTES / sizeof(double);
  const size_t lanes = hn::Lanes(dd);
  // The triangles to make, in order: those of `which` with every corner's
  // outcode 0.
  uint32_t list[64];
  size_t count = 0;
  uint64_t made = 0;
  for (uint64_t m = which; m; m &= m - 1) {
    const uint32_t t = uint32_t(__builtin_ctzll(m));
    if (size_t(t) >= n) break;
    const uint32_t* idx = indices + 3 * t;
    const uint64_t v0 = vertex_base + idx[0], v1 = vertex_base + idx[1], v2 = vertex_base + idx[2];
    if ((vs.outcode[v0] | vs.outcode[v1] | vs.outcode[v2]) != 0) continue;
    list[count++] = t;
    made |= uint64_t{1} << t;
  }
  const auto sc = hn::Set(dd, 1.0 / kSubpixelScale);
  const auto one = hn::Set(dd, 1.0);
  // Every made triangle's corners first, one array a field (lanes past
  // `count` up to a whole vector: the first triangle again, results
  // dropped), and only then the vectors: loaded right after the scalar
  // stores that wrote them, a vector waited for those stores to reach the
  // cache (a forward from several stores fails), a sixth of this kernel.
  alignas(64) int32_t cx[3][64 + kMax], cy[3][64 + kMax];
  alignas(64) float cr[3][64 + kMax], cz[3][64 + kMax];
  const size_t padded = (count + lanes - 1) / lanes * lanes;
  for (size_t i = 0; i < padded; ++i) {
    const uint32_t* idx = indices + 3 * list[i < count ? i : 0];
    for (int k = 0; k < 3; ++k) {
      const uint64_t g = vertex_base + idx[k];
      cx[k][i] = vs.x[g], cy[k][i] = vs.y[g], cr[k][i] = vs.r[g], cz[k][i] = vs.depth[g];
    }
  }
  for (size_t first = 0; first < count; first += lanes) {
    const size_t live = std::min(lanes, count - first);
    hn::Vec<decltype(di)> x[3], y[3];
    hn::Vec<decltype(df)> r[3], z[3];
    for (int k = 0; k < 3; ++k) {
      x[k] = hn::Load(di, cx[k] + first), y[k] = hn::Load(di, cy[k] + first);
      r[k] = hn::Load(df, cr[k] + first), z[k] = hn::Load(df, cz[k] + first);
    }
    // setup_geometry: area2 = (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0), exact
    // in double; clockwise on screen is (0, 1, 2), or (0, 2, 1) where
    // area2 < 0.
    const auto to_d = [&](auto v) { return hn::PromoteTo(dd, v); };
    const auto area2 = hn::Sub(hn::Mul(to_d(hn::Sub(x[1], x[0])), to_d(hn::Sub(y[2], y[0]))),
                               hn::Mul(to_d(hn::Sub(x[2], x[0])), to_d(hn::Sub(y[1], y[0]))));
    // (Masks to the int32 and float lanes, same count, other width, as
    // TriageDouble does.)
    const auto swap_d = hn::Lt(area2, hn::Zero(dd));
    const auto swap_i = hn::Ne(hn::DemoteTo(di, hn::IfThenElseZero(swap_d, one)), hn::Zero(di));
    const auto swap_f = hn::RebindMask(df, swap_i);
    const auto bx = hn::IfThenElse(swap_i, x[2], x[1]), by = hn::IfThenElse(swap_i, y[2], y[1]);
    const auto ex = hn::IfThenElse(swap_i, x[1], x[2]), ey = hn::IfThenElse(swap_i, y[1], y[2]);
    const auto br = hn::IfThenElse(swap_f, r[2], r[1]), er = hn::IfThenElse(swap_f, r[1], r[2]);
    const auto bz = hn::IfThenElse(swap_f, z[2], z[1]), ez = hn::IfThenElse(swap_f, z[1], z[2]);
    // setup_planes: offsets of the clockwise corners from corner 0, in
    // pixels, and make_plane's arithmetic.
    const auto dx1 = hn::Mul(to_d(hn::Sub(bx, x[0])), sc), dy1 = hn::Mul(to_d(hn::Sub(by, y[0])), sc);
    const auto dx2 = hn::Mul(to_d(hn::Sub(ex, x[0])), sc), dy2 = hn::Mul(to_d(hn::Sub(ey, y[0])), sc);
    const auto inv_det = hn::Div(one, hn::Sub(hn::Mul(dx1, dy2), hn::Mul(dx2, dy1)));
    auto plane = [&](auto a0, auto a1, auto a2, float* dvdx, float* dvdy) {
      const auto d1 = hn::Sub(to_d(a1), to_d(a0));
      const auto d2 = hn::Sub(to_d(a2), to_d(a0));
      hn::Store(hn::DemoteTo(df, hn::Mul(hn::Sub(hn::Mul(d1, dy2), hn::Mul(d2, dy1)), inv_det)), df, dvdx);
      hn::Store(hn::DemoteTo(df, hn::Mul(hn::Sub(hn::Mul(d2, dx1), hn::Mul(d1, dx2)), inv_det)), df, dvdy);
    };
    alignas(64) float zdx[kMax], zdy[kMax], rdx[kMax], rdy[kMax];
    alignas(64) int32_t obx[kMax], oby[kMax], oex[kMax], oey[kMax];
    plane(z[0], bz, ez, zdx, zdy);
    plane(r[0], br, er, rdx, rdy);
    hn::Store(bx, di, obx), hn::Store(by, di, oby), hn::Store(ex, di, oex), hn::Store(ey, di, oey);
    for (size_t i = 0; i < live; ++i) {
      RecordPlanes& o = out[list[first + i]];
      o.x[0] = cx[0][first + i], o.x[1] = obx[i], o.x[2] = oex[i];
      o.y[0] = cy[0][first + i], o.y[1] = oby[i], o.y[2] = oey[i];
      o.depth = Plane{cz[0][first + i], zdx[i], zdy[i]};
      o.inv_w = Plane{cr[0][first + i], rdx[i], rdy[i]};
    }
  }
  return made;
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(TriageTriangles);
HWY_EXPORT(RecordPlanesTarget);

uint64_t record_planes(const uint32_t* indices, size_t n, uint64_t vertex_base, const VertexSlots& vertices,
                       uint64_t which, RecordPlanes* out) {
  if (which == 0) return 0;
  return HWY_DYNAMIC_DISPATCH(RecordPlanesTarget)(indices, n, vertex_base, vertices, which, out);
}

uint64_t triage_triangles(const uint32_t* indices, size_t n, uint64_t vertex_base, const VertexSlots& vertices,
                          const SetupParams& params, TriageCounts& counts) {
  return HWY_DYNAMIC_DISPATCH(TriageTriangles)(TriageJob{indices, n, vertex_base, vertices, &params, &counts});
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
