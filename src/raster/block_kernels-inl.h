// Highway kernels of block_kernels.h, included once per SIMD target (after
// hwy/highway.h, inside foreach_target's loop; the guard toggles with
// HWY_TARGET_TOGGLE as Highway's own -inl headers do): by block_kernels.cpp,
// which exports them for dispatch, and by tiled_path.cpp, whose per-target
// raster_tile calls them inline (a call per block through a function
// pointer, with the tile loop's registers spilled around it, cost 2-5% of
// the engine's and the built-in scene's frames).
// Integer coverage is exact; the depth plane is evaluated as Plane::at does
// it ((v0 + dvdx dx) + dvdy dy in float32, no fused multiply-add), so every
// target gives the reference path's values bit for bit.
#if defined(CATMULL_RASTER_BLOCK_KERNELS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef CATMULL_RASTER_BLOCK_KERNELS_INL_H_
#undef CATMULL_RASTER_BLOCK_KERNELS_INL_H_
#else
#define CATMULL_RASTER_BLOCK_KERNELS_INL_H_
#endif

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include <hwy/highway.h>

#include "raster/block_kernels.h"
#include "simd/mask_bits-inl.h"

#ifndef CATMULL_BLOCK_KERNELS_TABLES_
#define CATMULL_BLOCK_KERNELS_TABLES_
namespace catmull::detail {
// Column and row of each pixel of a block, as int32 lanes.
struct BlockLanes {
  alignas(64) int32_t column[kBlockPixels] = {};
  alignas(64) int32_t row[kBlockPixels] = {};
  alignas(64) float column_f[kBlockPixels] = {};  // the same as floats
  alignas(64) float row_f[kBlockPixels] = {};
  constexpr BlockLanes() {
    for (int p = 0; p < kBlockPixels; ++p) {
      column[p] = p % kBlockSize;
      row[p] = p / kBlockSize;
      column_f[p] = float(column[p]);
      row_f[p] = float(row[p]);
    }
  }
};
inline constexpr BlockLanes kLanes{};
}  // namespace catmull::detail
#endif  // CATMULL_BLOCK_KERNELS_TABLES_

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// A block's pixel offsets, offset_x/offset_y: float(f + 256 column) / 256
// (f = sample_fixed(x0) - x[0], |f| + 256 * 7 < 2^24), which is exactly
// f / 256 + column: both are multiples of 1/256 below 2^16 in magnitude,
// and so is their sum, all exact in float. This is the f / 256 a kernel
// adds its lanes' column (or row) to: one add a vector, where the integer
// form took a multiply, an add, a conversion and a multiply.
template <class DF>
HWY_INLINE hn::Vec<DF> BlockOffset(DF df, int32_t f) {
  return hn::Set(df, float(f) * (1.0f / 256.0f));
}

template <class D>
HWY_INLINE hn::Mask<D> bits_mask(D d, uint64_t bits) {
  uint8_t bytes[8];
  std::memcpy(bytes, &bits, sizeof(bytes));
  return hn::LoadMaskBits(d, bytes);
}

// Stores the lanes of x, pixels v .. v + Lanes(d) - 1 of a block (bits:
// which of them, bit k for lane k), into a row-major image at
// out + row * stride + column: a vector of 8 or more lanes is whole rows,
// a narrower one part of a row. Masked stores (AVX2 and AVX-512 have real
// ones; elsewhere Highway blends with what is there, which only this
// thread writes); a whole row in one plain store.
template <class D>
HWY_INLINE void store_rows(D d, hn::Vec<D> x, uint64_t bits, hn::TFromD<D>* out, size_t stride, size_t v) {
  constexpr size_t kMax = hn::MaxLanes(d);
#if HWY_TARGET != HWY_SCALAR  // (no halves there)
  if constexpr (kMax > size_t(kBlockSize)) {
    static_assert(kMax == 2 * size_t(kBlockSize), "two rows a vector");
    const hn::Half<D> dh;
    hn::TFromD<D>* row = out + (v / kBlockSize) * stride;
    const uint64_t lo = bits & 0xFF, hi = (bits >> 8) & 0xFF;
    if (lo == 0xFF) hn::StoreU(hn::LowerHalf(dh, x), dh, row);
    else if (lo) hn::BlendedStore(hn::LowerHalf(dh, x), bits_mask(dh, lo), dh, row);
    if (hi == 0xFF) hn::StoreU(hn::UpperHalf(dh, x), dh, row + stride);
    else if (hi) hn::BlendedStore(hn::UpperHalf(dh, x), bits_mask(dh, hi), dh, row + stride);
  } else
#endif
  {
    static_assert(kMax <= size_t(kBlockSize), "part of a row, or one");
    const uint64_t all = (uint64_t{1} << hn::Lanes(d)) - 1;
    hn::TFromD<D>* at = out + (v / kBlockSize) * stride + v % kBlockSize;
    if (bits == all) hn::StoreU(x, d, at);
    else if (bits) hn::BlendedStore(x, bits_mask(d, bits), d, at);
  }
}

// Each edge's values at the first vector's pixels by two products, then
// vector by vector by one add: a vector of n lanes is n / 8 rows further
// on (n >= 8), so its values are the previous ones plus a * (n / 8) (exact:
// every value of the block fits int32, see BlockEdge). 32-bit products
// cost two micro-ops and ten cycles on some cores; adds cost one.
// BlockCoverageRows: for kCount edges, with vectors of whole rows. A pixel
// is inside iff no edge is negative there, iff the edges' OR is not (its
// sign bit is theirs ORed): one compare a vector whatever the count.
template <int kCount>
HWY_INLINE uint64_t BlockCoverageRows(const BlockEdge* edges) {
  const hn::ScalableTag<int32_t> d;
  const size_t n = hn::Lanes(d);
  const auto ii = hn::Load(d, kLanes.column);
  const auto jj = hn::Load(d, kLanes.row);
  const int32_t rows = int32_t(n / kBlockSize);  // rows a vector spans
  hn::Vec<decltype(d)> e[kCount], step[kCount];
  for (int k = 0; k < kCount; ++k) {
    e[k] = hn::Add(hn::Add(hn::Mul(hn::Set(d, edges[k].a), jj), hn::Mul(hn::Set(d, edges[k].b), ii)),
                   hn::Set(d, edges[k].c));
    step[k] = hn::Set(d, edges[k].a * rows);
  }
  const auto minus_one = hn::Set(d, -1);
  uint64_t bits = 0;
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    auto any = e[0];
    for (int k = 1; k < kCount; ++k) any = hn::Or(any, e[k]);
    bits |= mask_bits(d, hn::Gt(any, minus_one)) << v;
    for (int k = 0; k < kCount; ++k) e[k] = hn::Add(e[k], step[k]);
  }
  return bits;
}

HWY_INLINE uint64_t BlockCoverage(const BlockEdge* edges, int count) {
  const hn::ScalableTag<int32_t> d;
  if constexpr (hn::MaxLanes(d) >= size_t(kBlockSize)) {
    // (One loop a count: the loop for any count branched on the count in
    // every vector and spilled its edges to the stack.)
    if (count == 1) return BlockCoverageRows<1>(edges);
    if (count == 2) return BlockCoverageRows<2>(edges);
    return BlockCoverageRows<3>(edges);
  } else {
    const size_t n = hn::Lanes(d);
    const auto minus_one = hn::Set(d, -1);
    uint64_t bits = 0;
    for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
      const auto ii = hn::Load(d, kLanes.column + v);
      const auto jj = hn::Load(d, kLanes.row + v);
      auto e = hn::Add(hn::Add(hn::Mul(hn::Set(d, edges[0].a), jj), hn::Mul(hn::Set(d, edges[0].b), ii)),
                       hn::Set(d, edges[0].c));
      auto inside = hn::Gt(e, minus_one);
      for (int k = 1; k < count; ++k) {
        e = hn::Add(hn::Add(hn::Mul(hn::Set(d, edges[k].a), jj), hn::Mul(hn::Set(d, edges[k].b), ii)),
                    hn::Set(d, edges[k].c));
        inside = hn::And(inside, hn::Gt(e, minus_one));
      }
      bits |= mask_bits(d, inside) << v;
    }
    return bits;
  }
}

template <class D>
HWY_INLINE void range_of(D d, const float* z, float zrange[2]) {
  const size_t n = hn::Lanes(d);
  const auto inf = hn::Set(d, INFINITY);
  const auto ninf = hn::Set(d, -INFINITY);
  auto lo = inf, hi = ninf;
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    const auto s = hn::Load(d, z + v);
    const auto nan = hn::IsNaN(s);
    lo = hn::Min(lo, hn::IfThenElse(nan, ninf, s));
    hi = hn::Max(hi, hn::IfThenElse(nan, inf, s));
  }
  zrange[0] = hn::GetLane(hn::MinOfLanes(d, lo));
  zrange[1] = hn::GetLane(hn::MaxOfLanes(d, hi));
}

inline void BlockDepthRange(const float* z, float zrange[2]) {
  const hn::ScalableTag<float> d;
  range_of(d, z, zrange);
}

template <DepthFunc kFunc>
HWY_INLINE uint64_t depth_test(const BlockDepth& a, uint64_t cover, float* z, float zrange[2]) {
  const hn::ScalableTag<float> df;
  const size_t n = hn::Lanes(df);
  const auto v0 = hn::Set(df, a.v0), dvdx = hn::Set(df, a.dvdx), dvdy = hn::Set(df, a.dvdy);
  const auto offset = hn::Set(df, a.offset);
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f);
  const auto fx = BlockOffset(df, a.fx), fy = BlockOffset(df, a.fy);
  // With 16 lanes (4 vectors a block): every vector, without branches on
  // its coverage or its result (they mispredict on a model's small
  // triangles), and the block's depth range from the values stored
  // (range_of's, without reading them back). Narrower vectors skip those
  // without a covered lane, then those without a passing one: over twice
  // as many vectors a block, skipping saves more than it mispredicts.
  constexpr bool kEveryVector = hn::MaxLanes(df) >= 16;
  // The sides of the range that kFunc's hierarchical-Z test reads (the
  // min for greater, the max for less, both for equal); the other is
  // reported infinite, which costs no reduction across the lanes.
  constexpr bool kLo = kFunc == DepthFunc::kEqual || kFunc == DepthFunc::kGreater || kFunc == DepthFunc::kGEqual;
  constexpr bool kHi = kFunc == DepthFunc::kEqual || kFunc == DepthFunc::kLess || kFunc == DepthFunc::kLEqual;
  const auto inf = hn::Set(df, INFINITY), ninf = hn::Set(df, -INFINITY);
  auto lo = inf, hi = ninf;
  // Vectors of whole rows (8 lanes or more) all have the columns 0..7 in
  // the same lanes: v0 + dvdx dx is the same for every one, made once.
  constexpr bool kWholeRows = hn::MaxLanes(df) >= size_t(kBlockSize);
  const auto x_part = hn::Add(v0, hn::Mul(dvdx, hn::Add(fx, hn::Load(df, kLanes.column_f))));
  uint64_t pass_bits = 0;
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    const uint64_t lane_bits = (cover >> v) & ((n >= 64) ? ~uint64_t{0} : ((uint64_t{1} << n) - 1));
    if (!kEveryVector && lane_bits == 0) continue;
    const auto covered = bits_mask(df, lane_bits);
    const auto dy = hn::Add(fy, hn::Load(df, kLanes.row_f + v));
    auto zs = hn::Add(kWholeRows ? x_part : hn::Add(v0, hn::Mul(dvdx, hn::Add(fx, hn::Load(df, kLanes.column_f + v)))),
                      hn::Mul(dvdy, dy));
    zs = hn::Add(zs, offset);
    // std::clamp(z, 0, 1): z < 0 ? 0 : (1 < z ? 1 : z), NaN passing through.
    if (a.clamp) zs = hn::IfThenElse(hn::Lt(zs, zero), zero, hn::IfThenElse(hn::Lt(one, zs), one, zs));
    const auto stored = hn::Load(df, z + v);
    hn::Mask<decltype(df)> ok;
    if constexpr (kFunc == DepthFunc::kLess) ok = hn::Lt(zs, stored);
    else if constexpr (kFunc == DepthFunc::kLEqual) ok = hn::Le(zs, stored);
    else if constexpr (kFunc == DepthFunc::kEqual) ok = hn::Eq(zs, stored);
    else if constexpr (kFunc == DepthFunc::kGreater) ok = hn::Gt(zs, stored);
    else if constexpr (kFunc == DepthFunc::kGEqual) ok = hn::Ge(zs, stored);
    else ok = hn::Eq(zero, zero);  // kAlways
    const auto pass = hn::And(covered, ok);
    const uint64_t bits = mask_bits(df, pass);
    if (!kEveryVector && bits == 0) continue;
    pass_bits |= bits << v;
    if (a.write) {
      const auto kept = hn::IfThenElse(pass, zs, stored);
      hn::Store(kept, df, z + v);
      if constexpr (kEveryVector) {
        const auto nan = hn::IsNaN(kept);
        if constexpr (kLo) lo = hn::Min(lo, hn::IfThenElse(nan, ninf, kept));
        if constexpr (kHi) hi = hn::Max(hi, hn::IfThenElse(nan, inf, kept));
      }
    }
  }
  if (a.write && pass_bits) {
    if constexpr (kEveryVector) {
      zrange[0] = kLo ? hn::GetLane(hn::MinOfLanes(df, lo)) : -INFINITY;
      zrange[1] = kHi ? hn::GetLane(hn::MaxOfLanes(df, hi)) : INFINITY;
    } else {
      range_of(df, z, zrange);  // (skipped vectors count too)
    }
  }
  return pass_bits;
}

HWY_INLINE uint64_t BlockDepthTest(const BlockDepth& a, uint64_t cover, float* z, float zrange[2]) {
  switch (a.func) {
    case DepthFunc::kNever: return 0;
    case DepthFunc::kLess: return depth_test<DepthFunc::kLess>(a, cover, z, zrange);
    case DepthFunc::kLEqual: return depth_test<DepthFunc::kLEqual>(a, cover, z, zrange);
    case DepthFunc::kEqual: return depth_test<DepthFunc::kEqual>(a, cover, z, zrange);
    case DepthFunc::kGreater: return depth_test<DepthFunc::kGreater>(a, cover, z, zrange);
    case DepthFunc::kGEqual: return depth_test<DepthFunc::kGEqual>(a, cover, z, zrange);
    case DepthFunc::kAlways: return depth_test<DepthFunc::kAlways>(a, cover, z, zrange);
  }
  return 0;
}

inline void BlockReciprocal(float pv0, float pdvdx, float pdvdy, int32_t pfx, int32_t pfy, uint64_t mask, float* out,
                     size_t stride) {
  const hn::ScalableTag<float> df;
  const size_t n = hn::Lanes(df);
  const auto v0 = hn::Set(df, pv0), dvdx = hn::Set(df, pdvdx), dvdy = hn::Set(df, pdvdy);
  const auto one = hn::Set(df, 1.0f);
  const auto fx = BlockOffset(df, pfx), fy = BlockOffset(df, pfy);
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    const uint64_t lane_bits = (mask >> v) & ((n >= 64) ? ~uint64_t{0} : ((uint64_t{1} << n) - 1));
    if (lane_bits == 0) continue;
    const auto dx = hn::Add(fx, hn::Load(df, kLanes.column_f + v));
    const auto dy = hn::Add(fy, hn::Load(df, kLanes.row_f + v));
    const auto q = hn::Add(hn::Add(v0, hn::Mul(dvdx, dx)), hn::Mul(dvdy, dy));
    store_rows(df, hn::Div(one, q), lane_bits, out, stride, v);
  }
}

inline int BlockExpandRows(const uint32_t* src, uint64_t mask, uint32_t* out, size_t stride) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
  // A row a 256-bit expand load and masked store (a mask of 0 loads and
  // stores nothing), every row of a dense block. (Not a 512-bit load
  // split in halves: GCC 12's extract of the upper half warns of an
  // uninitialised variable inside its own header where this is inlined.)
  int n = 0;
  auto row = [&](int r) {
    const __mmask8 bits = __mmask8(mask >> (r * kBlockSize));
    const __m256i x = _mm256_maskz_expandloadu_epi32(bits, src + n);
    n += __builtin_popcount(unsigned(bits));
    _mm256_mask_storeu_epi32(out + size_t(r) * stride, bits, x);
  };
  if (__builtin_popcountll(mask) > kBlockPixels / 2) {
    for (int r = 0; r < kBlockSize; ++r) row(r);
    return n;
  }
  // A sparse block (most of a small triangle's): its rows with a pixel
  // only, one bit each in `rows` (bit r: row r has one).
  uint64_t any = mask | (mask >> 4);
  any |= any >> 2;
  any |= any >> 1;
  for (uint32_t rows = uint32_t(_pext_u64(any, 0x0101010101010101ull)); rows; rows &= rows - 1)
    row(__builtin_ctz(rows));
  return n;
#else
  int n = 0;
  for (uint64_t m = mask; m;) {
    const int p = std::countr_zero(m);
    uint32_t* dst = out + size_t(p / kBlockSize) * stride + size_t(p % kBlockSize);
    if (p % kBlockSize == 0 && ((m >> p) & 0xFFu) == 0xFFu) {
      std::memcpy(dst, src + n, sizeof(uint32_t) * kBlockSize);
      n += kBlockSize;
      m &= ~(uint64_t{0xFF} << p);
      continue;
    }
    std::memcpy(dst, src + n++, sizeof(uint32_t));  // (out may be a byte image's storage)
    m &= m - 1;
  }
  return n;
#endif
}

inline void BlockFillRows(uint32_t* out, size_t stride, uint64_t mask, uint32_t value) {
  const hn::ScalableTag<uint32_t> d;
  const size_t n = hn::Lanes(d);
  const auto x = hn::Set(d, value);
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    const uint64_t lane_bits = (mask >> v) & ((n >= 64) ? ~uint64_t{0} : ((uint64_t{1} << n) - 1));
    store_rows(d, x, lane_bits, out, stride, v);
  }
}

inline int BlockTexturePoints(const float* up, const float* vp, const float* wp, int32_t pfx, int32_t pfy,
                       bool perspective, uint64_t pass, TexturePoints* out, int first) {
  const hn::ScalableTag<float> df;
  constexpr size_t kMax = hn::MaxLanes(df);
  static_assert(kMax <= 8 || kMax == 16, "a vector is part of a row, or two rows");
  const size_t n = hn::Lanes(df);
  const auto one = hn::Set(df, 1.0f);
  const auto fx = BlockOffset(df, pfx), fy = BlockOffset(df, pfy);
  // Offsets and uv at every pixel centre (the quads' helper pixels
  // included) of the pairs of rows that hold a passing pixel: a quad lies
  // in one pair, and the loop below reads no other (most blocks of a
  // small triangle's edges leave some pairs empty).
  HWY_ALIGN float bdx[kBlockPixels], bdy[kBlockPixels], bu[kBlockPixels], bv[kBlockPixels], bw[kBlockPixels];
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    if (((pass >> (v & ~size_t{2 * kBlockSize - 1})) & 0xFFFF) == 0) continue;
    const auto dx = hn::Add(fx, hn::Load(df, kLanes.column_f + v));
    const auto dy = hn::Add(fy, hn::Load(df, kLanes.row_f + v));
    hn::Store(dx, df, bdx + v);
    hn::Store(dy, df, bdy + v);
    // Plane::at: (v0 + dvdx dx) + dvdy dy.
    auto at = [&](const float* pl) {
      return hn::Add(hn::Add(hn::Set(df, pl[0]), hn::Mul(hn::Set(df, pl[1]), dx)), hn::Mul(hn::Set(df, pl[2]), dy));
    };
    auto u = at(up), w = at(vp);
    if (perspective) {
      const auto r = hn::Div(one, at(wp));
      u = hn::Mul(u, r);
      w = hn::Mul(w, r);
      hn::Store(r, df, bw + v);
    }
    hn::Store(u, df, bu + v);
    hn::Store(w, df, bv + v);
  }
  // Per vector: the quad derivatives, then the passing lanes compacted.
  // Stores are whole vectors at `count`, which is at most the vector's
  // first pixel, so they stay inside the 64 entries from `first`.
  int count = first;
  const uint64_t vector_bits = (uint64_t{1} << n) - 1;
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    const uint64_t bits = (pass >> v) & vector_bits;
    if (bits == 0) continue;
    // Quad (top-left q = p & ~9) values: e = at q, o = at q + 1, d = at q + 8.
    struct Quad {
      hn::Vec<decltype(df)> self, e, o, d;
    };
    auto quad = [&](auto d, const float* a) {
      Quad r;
#if HWY_TARGET == HWY_SCALAR  // one lane
      const size_t q = v & ~size_t{kBlockSize + 1};
      r.self = hn::Set(d, a[v]);
      r.e = hn::Set(d, a[q]);
      r.o = hn::Set(d, a[q + 1]);
      r.d = hn::Set(d, a[q + kBlockSize]);
#else
      if constexpr (kMax == 16) {  // rows 2k and 2k + 1: one row of quads
        r.self = hn::Load(d, a + v);
        const auto top = hn::ConcatLowerLower(d, r.self, r.self);
        r.e = hn::DupEven(top);
        r.o = hn::DupOdd(top);
        r.d = hn::DupEven(hn::ConcatUpperUpper(d, r.self, r.self));
      } else {  // part of one row
        const size_t column = v % kBlockSize, row = v / kBlockSize;
        const float* top = a + (row & ~size_t{1}) * kBlockSize + column;
        r.self = hn::Load(d, a + v);
        const auto t = hn::LoadU(d, top);
        r.e = hn::DupEven(t);
        r.o = hn::DupOdd(t);
        r.d = hn::DupEven(hn::LoadU(d, top + kBlockSize));
      }
#endif
      return r;
    };
    const Quad qu = quad(df, bu), qv = quad(df, bv);
    auto put = [&](hn::Vec<decltype(df)> x, float* dst) { hn::StoreU(compress_bits(df, x, bits), df, dst + count); };
    put(hn::Load(df, bdx + v), out->dx);
    put(hn::Load(df, bdy + v), out->dy);
    put(qu.self, out->u);
    put(qv.self, out->v);
    put(hn::Sub(qu.o, qu.e), out->dudx);
    put(hn::Sub(qv.o, qv.e), out->dvdx);
    put(hn::Sub(qu.d, qu.e), out->dudy);
    put(hn::Sub(qv.d, qv.e), out->dvdy);
    if (perspective) put(hn::Load(df, bw + v), out->w);
    count += __builtin_popcountll(bits);
  }
  return count - first;
}

inline int BlockPoints(int32_t pfx, int32_t pfy, int32_t pixel0, int32_t pixel_stride, uint64_t pass, float* dx_out,
                float* dy_out, int32_t* pixel_out) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const size_t n = hn::Lanes(df);
  const auto fx = BlockOffset(df, pfx), fy = BlockOffset(df, pfy);
  const auto p0 = hn::Set(di, pixel0), stride = hn::Set(di, pixel_stride);
  // Whole-vector stores at `count`, at most the vector's first pixel: they
  // stay inside the 64 entries.
  int count = 0;
  const uint64_t vector_bits = n >= 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1;
  for (size_t v = 0; v < size_t(kBlockPixels); v += n) {
    const uint64_t bits = (pass >> v) & vector_bits;
    if (bits == 0) continue;
    const auto column = hn::Load(di, kLanes.column + v), row = hn::Load(di, kLanes.row + v);
    const auto dx = hn::Add(fx, hn::Load(df, kLanes.column_f + v));
    const auto dy = hn::Add(fy, hn::Load(df, kLanes.row_f + v));
    const auto pixel = hn::Add(p0, hn::Add(hn::Mul(row, stride), column));
    hn::StoreU(compress_bits(df, dx, bits), df, dx_out + count);
    hn::StoreU(compress_bits(df, dy, bits), df, dy_out + count);
    hn::StoreU(compress_bits(di, pixel, bits), di, pixel_out + count);
    count += __builtin_popcountll(bits);
  }
  return count;
}

// The edges given cross the rectangle (count_covered drops the others).
inline uint64_t CountCovered(const PixelEdgeFn* edges, int count, int x0, int y0, int w, int h) {
  const hn::ScalableTag<double> d;
  const size_t lanes = hn::Lanes(d);
  const auto lo = hn::Set(d, double(x0)), hi = hn::Set(d, double(x0 + w - 1));
  const auto zero = hn::Zero(d), one = hn::Set(d, 1.0);
  auto total = zero;
  for (int j0 = 0; j0 < h; j0 += int(lanes)) {
    const auto j = hn::Add(hn::Set(d, double(y0 + j0)), hn::Iota(d, 0.0));
    auto left = lo, right = hi;  // the row's covered span [left, right]
    for (int k = 0; k < count; ++k) {
      const PixelEdgeFn& e = edges[k];
      const auto a = hn::Set(d, double(e.a));
      // E at pixel (0, j) (exact: integers below 2^53), and at column t.
      const auto c = hn::Add(hn::Set(d, double(e.e00)), hn::Mul(hn::Set(d, double(e.b)), j));
      auto at = [&](auto t) { return hn::Add(c, hn::Mul(a, t)); };
      if (e.a == 0) {
        // Inside on the whole row or nowhere on it.
        right = hn::IfThenElse(hn::Ge(c, zero), right, hn::Sub(lo, one));
      } else if (e.a > 0) {
        // Inside for i >= ceil(-c / a), within one of the quotient's
        // ceiling; clamped to [lo, hi + 1], then corrected.
        auto t = hn::Ceil(hn::Mul(hn::Neg(c), hn::Set(d, 1.0 / double(e.a))));
        t = hn::Min(hn::Max(t, lo), hn::Add(hi, one));
        t = hn::IfThenElse(hn::And(hn::Gt(t, lo), hn::Ge(at(hn::Sub(t, one)), zero)), hn::Sub(t, one), t);
        t = hn::IfThenElse(hn::And(hn::Le(t, hi), hn::Lt(at(t), zero)), hn::Add(t, one), t);
        left = hn::Max(left, t);
      } else {
        // Inside for i <= floor(c / -a); clamped to [lo - 1, hi], corrected.
        auto t = hn::Floor(hn::Mul(c, hn::Set(d, 1.0 / -double(e.a))));
        t = hn::Min(hn::Max(t, hn::Sub(lo, one)), hi);
        t = hn::IfThenElse(hn::And(hn::Lt(t, hi), hn::Ge(at(hn::Add(t, one)), zero)), hn::Add(t, one), t);
        t = hn::IfThenElse(hn::And(hn::Ge(t, lo), hn::Lt(at(t), zero)), hn::Sub(t, one), t);
        right = hn::Min(right, t);
      }
    }
    const auto n = hn::Max(zero, hn::Add(hn::Sub(right, left), one));
    total = hn::Add(total, hn::IfThenElseZero(hn::FirstN(d, size_t(h - j0)), n));
  }
  return uint64_t(hn::GetLane(hn::SumOfLanes(d, total)));
}

inline void BlockFill(uint32_t* block, uint64_t mask, uint32_t value) {
  const hn::ScalableTag<uint32_t> d;
  const size_t n = hn::Lanes(d);
  const auto v = hn::Set(d, value);
  for (size_t i = 0; i < size_t(kBlockPixels); i += n) {
    const uint64_t lane_bits = (mask >> i) & ((n >= 64) ? ~uint64_t{0} : ((uint64_t{1} << n) - 1));
    if (lane_bits == 0) continue;
    hn::BlendedStore(v, bits_mask(d, lane_bits), d, block + i);
  }
}

inline uint64_t BlockMatch(const uint32_t* block, uint32_t value) {
  const hn::ScalableTag<uint32_t> d;
  const size_t n = hn::Lanes(d);
  const auto v = hn::Set(d, value);
  uint64_t bits = 0;
  for (size_t i = 0; i < size_t(kBlockPixels); i += n) bits |= mask_bits(d, hn::Eq(hn::Load(d, block + i), v)) << i;
  return bits;
}

inline void FillFloats(float* dst, size_t n, float value) {
  const hn::ScalableTag<float> d;
  const size_t lanes = hn::Lanes(d);
  const auto v = hn::Set(d, value);
  size_t i = 0;
  for (; i + lanes <= n; i += lanes) hn::Store(v, d, dst + i);
  for (; i < n; ++i) dst[i] = value;
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#endif  // CATMULL_RASTER_BLOCK_KERNELS_INL_H_
