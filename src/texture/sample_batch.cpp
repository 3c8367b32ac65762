// SIMD texture sampling (sample_batch.h), with Google Highway's runtime
// dispatch: foreach_target.h compiles the part between HWY_BEFORE_NAMESPACE
// and HWY_AFTER_NAMESPACE once per target, and sample_batch runs the best
// one the CPU has, or the one catmull::set_simd_target chose.
//
// Bit-identical to Texture::sample (texture.cpp, sampling.h): every lane
// performs the scalar code's IEEE float operations in the same order, with
// no fused multiply-add (the library is built with -ffp-contract=off) and no
// approximate reciprocal or square root:
// - select_lod: footprint_length2 as (x*x) + (y*y), the x-major choice
//   !(py2 > px2), N = min(max_n, int(ceil(sqrt(ratio2)))), lambda =
//   clamp_lambda(0.5f * log2_fixed(major2 / float(N * N))), with the same
//   NaN behaviour of every comparison;
// - floor_exact, reduce_coord and wrap_texel: floor_exact is the same
//   truncate-and-fix (so floor(-0) is +0 as there); wrap_texel is computed
//   for the texel coordinates reduce_coord can produce (see WrapTexel);
// - bilinear: (t00 * (1 - a) + t10 * a) * (1 - b) + (t01 * (1 - a) + t11 * a) * b;
// - trilinear: fine * (1 - f) + coarse * f, the coarse level read only
//   where f != 0 (and skipped when no lane needs it);
// - anisotropic probes: the sum from +0 of probe i = 1..N at uv + axis *
//   (float(i) / float(N + 1) - 0.5f), divided by float(N); N = 1 is the
//   plain trilinear sample at uv.
// Texel indices are 32-bit, into the float RGBA texels of all levels (at
// most 4/3 * 16384^2 * 4 < 2^31 floats); each texel is read as one 128-bit
// block (Fetch).
#include "texture/sample_batch.h"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>

#include "texture/sampling.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "texture/sample_batch.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#ifndef CATMULL_SAMPLE_BATCH_TYPES_
#define CATMULL_SAMPLE_BATCH_TYPES_
namespace catmull::detail {

static_assert(sizeof(glm::vec4) == 4 * sizeof(float), "texels are 4 packed floats");

// What the kernels read of the texture and the sampler, once per batch.
struct BatchTexture {
  const float* texels = nullptr;  // RGBA floats of every level
  int32_t levels = 1;
  // Per level, padded to 16 entries: size in texels, first float's index.
  int32_t width[16] = {};
  int32_t height[16] = {};
  int32_t offset4[16] = {};  // 4 * Level::offset
  Wrap wrap_u = Wrap::kRepeat;
  Wrap wrap_v = Wrap::kRepeat;
  TextureFilter filter = TextureFilter::kTrilinear;
  int32_t max_n = 1;  // clamp(max_anisotropy, 1, kMaxAnisotropy)
  // log2(width[0]) when it is a power of two (the texel rows' offsets are
  // then shifts), else -1.
  int32_t width_log2 = -1;
  bool height_pow2 = false;  // height[0] a power of two (so every level's)
};

struct TextureAccess {
  static void fill(const Texture& t, const SamplerState& s, BatchTexture& out) {
    out.texels = &t.texels_[0].x;
    out.levels = t.level_count_;
    for (int l = 0; l < t.level_count_; ++l) {
      const Texture::Level& level = t.levels_[size_t(l)];
      out.width[l] = level.width;
      out.height[l] = level.height;
      out.offset4[l] = int32_t(level.offset * 4);
    }
    out.wrap_u = s.wrap_u;
    out.wrap_v = s.wrap_v;
    out.filter = s.filter;
    out.max_n = std::clamp(s.max_anisotropy, 1, kMaxAnisotropy);
    const int32_t w0 = out.width[0];
    out.width_log2 = w0 > 0 && (w0 & (w0 - 1)) == 0 ? std::countr_zero(uint32_t(w0)) : -1;
    const int32_t h0 = out.height[0];
    out.height_pow2 = h0 > 0 && (h0 & (h0 - 1)) == 0;
  }
};

struct BatchPointers {
  const float *u, *v, *dudx, *dvdx, *dudy, *dvdy;
  float *r, *g, *b, *a;
};

}  // namespace catmull::detail
#endif  // CATMULL_SAMPLE_BATCH_TYPES_

HWY_BEFORE_NAMESPACE();
namespace catmull::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;
using MI = hn::Mask<DI>;

struct V4 {
  VF r, g, b, a;
};

// detail::floor_exact: |x| < 2^23 truncated towards zero, minus 1 where
// that went up; anything else (huge, inf, NaN) returned as it is.
HWY_INLINE VF FloorExact(DF d, VF x) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_SSE4
  // The rounding instruction (SSE4.1 roundps, AVX-512 vrndscaleps) gives
  // the same floor, huge, infinite and NaN lanes unchanged, except that it
  // keeps floor(-0) = -0 where the truncation gives +0: adding +0 turns
  // -0 into +0 and leaves every other value as it is.
  return hn::Add(hn::Floor(x), hn::Zero(d));
#else
  const DI di;
  const MF small = hn::Lt(hn::Abs(x), hn::Set(d, 8388608.0f));  // false for NaN
  // Only small lanes convert (no NaN or out-of-range float -> int anywhere).
  const VF t = hn::ConvertTo(d, hn::ConvertTo(di, hn::IfThenElseZero(small, x)));
  const VF fl = hn::IfThenElse(hn::Gt(t, x), hn::Sub(t, hn::Set(d, 1.0f)), t);
  return hn::IfThenElse(small, fl, x);
#endif
}

// FloorExact of an x that is never -0, the one input where the rounding
// instruction's floor differs from it: that instruction alone.
HWY_INLINE VF FloorNotMinusZero(DF d, VF x) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_SSE4
  (void)d;
  return hn::Floor(x);
#else
  return FloorExact(d, x);
#endif
}

// detail::reduce_coord.
HWY_INLINE VF ReduceCoord(DF d, VF u, Wrap mode) {
  VF r;
  switch (mode) {
    case Wrap::kRepeat:
      r = hn::Sub(u, FloorExact(d, u));
      break;
    case Wrap::kMirroredRepeat:
      r = hn::Sub(u, hn::Mul(hn::Set(d, 2.0f), FloorExact(d, hn::Mul(u, hn::Set(d, 0.5f)))));
      break;
    case Wrap::kClampToEdge:
    default: {
      const VF lo = hn::Set(d, -1.0f);
      const VF hi = hn::Set(d, 2.0f);
      r = hn::IfThenElse(hn::Lt(u, lo), lo, hn::IfThenElse(hn::Gt(u, hi), hi, u));
      break;
    }
  }
  const MF ok = hn::And(hn::Ge(r, hn::Set(d, -1.0f)), hn::Le(r, hn::Set(d, 2.0f)));
  return hn::IfThenElseZero(ok, r);
}

// detail::wrap_texel for the texel coordinates i that a reduced coordinate
// r can give, x = r * size (nearest) or r * size - 0.5 and its i + 1
// (bilinear), i = floor(x):
// - repeat: r in [0, 1] (u - floor(u) >= 0, and <= 1 after rounding), so
//   i in [-1, size]: i mod size is i + size, i or i - size;
// - mirrored repeat: r in [-tiny, 2] (a tiny negative u may keep itself
//   when u * 0.5 rounds to -0), so i in [-1, 2 size]: i mod 2 size is one
//   add or subtract of the period, then the mirror;
// - clamp-to-edge: a clamp, for any i.
HWY_INLINE VI WrapTexel(DI di, VI i, VI size, Wrap mode) {
  const VI zero = hn::Zero(di);
  switch (mode) {
    case Wrap::kRepeat: {
      const VI r = hn::IfThenElse(hn::Lt(i, zero), hn::Add(i, size), i);
      return hn::IfThenElse(hn::Lt(r, size), r, hn::Sub(r, size));
    }
    case Wrap::kMirroredRepeat: {
      const VI period = hn::Add(size, size);
      VI r = hn::IfThenElse(hn::Lt(i, zero), hn::Add(i, period), i);
      r = hn::IfThenElse(hn::Lt(r, period), r, hn::Sub(r, period));
      // r < size: r itself; else (size - 1) - (r - size) = period - 1 - r.
      return hn::IfThenElse(hn::Lt(r, size), r, hn::Sub(hn::Sub(period, hn::Set(di, 1)), r));
    }
    case Wrap::kClampToEdge:
    default:
      return hn::Min(hn::Max(i, zero), hn::Sub(size, hn::Set(di, 1)));
  }
}

// detail::log2_fixed, lane by lane.
HWY_INLINE VF Log2Fixed(DF d, VF x) {
  const DI di;
  const VI sqrt_half = hn::Set(di, 0x3F3504F3);
  const VI t = hn::Sub(hn::BitCast(di, x), sqrt_half);  // wraps as the scalar uint32 does
  const VI k = hn::ShiftRight<23>(t);                   // arithmetic
  const VF m = hn::BitCast(d, hn::Add(hn::And(t, hn::Set(di, 0x007FFFFF)), sqrt_half));
  const VF one = hn::Set(d, 1.0f);
  const VF s = hn::Div(hn::Sub(m, one), hn::Add(m, one));
  const VF s2 = hn::Mul(s, s);
  VF q = hn::Mul(s2, hn::Set(d, 0.11111111f));
  q = hn::Mul(s2, hn::Add(hn::Set(d, 0.14285715f), q));
  q = hn::Mul(s2, hn::Add(hn::Set(d, 0.2f), q));
  q = hn::Mul(s2, hn::Add(hn::Set(d, 0.33333334f), q));
  const VF ts = hn::Mul(s, hn::Set(d, 2.8853900817779268f));
  return hn::Add(hn::ConvertTo(d, k), hn::Add(ts, hn::Mul(ts, q)));
}

// One texel per lane: idx4 = 4 * (texel index in texels).
#if HWY_TARGET == HWY_SCALAR
HWY_INLINE V4 Fetch(DF d, const float* texels, VI idx4) {
  return {hn::GatherIndex(d, texels, idx4), hn::GatherIndex(d, texels + 1, idx4),
          hn::GatherIndex(d, texels + 2, idx4), hn::GatherIndex(d, texels + 3, idx4)};
}
HWY_INLINE V4 FetchAt(DF d, const float* texels, const int32_t* idx) {
  return Fetch(d, texels, hn::LoadU(DI(), idx));
}
#else
// A texel is 4 packed floats, one 128-bit block: each is read with one
// block load and the lanes are transposed to channels, instead of 4
// gathers of one float a lane (a 16-lane gather costs about 16 loads,
// and the sampler was spending most of its time in them). Lane
// 4 b + k of the result comes from block b of q[k], which holds texel
// 4 b + k whole; the 4 x 4 transpose inside each block then gives r, g,
// b, a in lane order. Loads only, the same floats: the values are those
// of the gathers.
//
// The vector whose block b is texel idx[4 b + k], built by halves
// (blending broadcast block loads instead made GCC 12 fail with an
// internal compiler error on AVX3).
template <class D>
HWY_INLINE hn::Vec<D> TexelBlocks(D d, const float* texels, const int32_t* idx, size_t k) {
  if constexpr (hn::MaxLanes(d) <= 4) {
    return hn::LoadU(d, texels + idx[k]);
  } else {
    const hn::Half<D> dh;
    return hn::Combine(d, TexelBlocks(dh, texels, idx + hn::MaxLanes(dh), k),
                       TexelBlocks(dh, texels, idx, k));
  }
}

// q[k]'s block b holds texel 4 b + k (4 floats r g b a): the 4 x 4
// transpose inside each block gives r, g, b, a in lane order.
HWY_INLINE V4 Transpose(DF d, const VF q[4]) {
  const hn::RepartitionToWide<DF> dd;
  const VF lo01 = hn::InterleaveLower(d, q[0], q[1]);  // r0 r1 g0 g1 per block
  const VF lo23 = hn::InterleaveLower(d, q[2], q[3]);
  const VF hi01 = hn::InterleaveUpper(d, q[0], q[1]);  // b0 b1 a0 a1
  const VF hi23 = hn::InterleaveUpper(d, q[2], q[3]);
  const auto pairs = [&](VF x) { return hn::BitCast(dd, x); };
  return {hn::BitCast(d, hn::InterleaveLower(dd, pairs(lo01), pairs(lo23))),
          hn::BitCast(d, hn::InterleaveUpper(dd, pairs(lo01), pairs(lo23))),
          hn::BitCast(d, hn::InterleaveLower(dd, pairs(hi01), pairs(hi23))),
          hn::BitCast(d, hn::InterleaveUpper(dd, pairs(hi01), pairs(hi23)))};
}

// The lanes of idx4 into idx, for the loads of their texels. On AVX-512
// by 64-bit extracts into general registers rather than a vector store
// and 16 reloads: 6-8% off a sample on an Intel core. (On AVX2 the
// extracts, on the shuffle port with the transposes, were slower.)
HWY_INLINE void LaneIndices(VI idx4, int32_t* idx) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
  constexpr size_t kLanes = hn::MaxLanes(DI());
  static_assert(kLanes == 16);
  __m128i q[kLanes / 4];
  q[0] = _mm512_castsi512_si128(idx4.raw);
  q[1] = _mm512_extracti32x4_epi32(idx4.raw, 1);
  q[2] = _mm512_extracti32x4_epi32(idx4.raw, 2);
  q[3] = _mm512_extracti32x4_epi32(idx4.raw, 3);
  for (size_t j = 0; j < kLanes / 4; ++j) {
    const uint64_t lo = uint64_t(_mm_cvtsi128_si64(q[j])), hi = uint64_t(_mm_extract_epi64(q[j], 1));
    idx[4 * j] = int32_t(uint32_t(lo));
    idx[4 * j + 1] = int32_t(uint32_t(lo >> 32));
    idx[4 * j + 2] = int32_t(uint32_t(hi));
    idx[4 * j + 3] = int32_t(uint32_t(hi >> 32));
  }
#else
  hn::Store(idx4, DI(), idx);
#endif
}

// The texels at idx[0 .. Lanes), each idx 4 * a texel index.
HWY_INLINE V4 FetchAt(DF d, const float* texels, const int32_t* idx) {
  const VF q[4] = {TexelBlocks(d, texels, idx, 0), TexelBlocks(d, texels, idx, 1),
                   TexelBlocks(d, texels, idx, 2), TexelBlocks(d, texels, idx, 3)};
  return Transpose(d, q);
}

HWY_INLINE V4 Fetch(DF d, const float* texels, VI idx4) {
  constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(float);
  HWY_ALIGN int32_t idx[kMaxLanes];
  LaneIndices(idx4, idx);
  return FetchAt(d, texels, idx);
}

// Fetch of the texels at idx4 (left) and of their right neighbours, 4
// floats on (right): each lane's pair is one 256-bit load where the
// target has them (half the loads and index reads of two Fetches), split
// into the blocks Transpose wants.
HWY_INLINE void FetchPairAt(DF d, const float* texels, const int32_t* idx, V4& left, V4& right) {
  VF l[4], r[4];
  for (size_t k = 0; k < 4; ++k) {
    if constexpr (hn::MaxLanes(d) == 16) {
      // a: pairs of lanes k and 8 + k; b: of 4 + k and 12 + k (each pair
      // is two blocks: the texel, then its neighbour).
      const hn::Half<DF> dh;
      const VF a = hn::Combine(d, hn::LoadU(dh, texels + idx[8 + k]), hn::LoadU(dh, texels + idx[k]));
      const VF b = hn::Combine(d, hn::LoadU(dh, texels + idx[12 + k]), hn::LoadU(dh, texels + idx[4 + k]));
      l[k] = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(b), a);  // texels k, 4 + k, 8 + k, 12 + k
      r[k] = hn::OddEvenBlocks(b, hn::SwapAdjacentBlocks(a));  // their neighbours
    } else if constexpr (hn::MaxLanes(d) == 8) {
      const VF a = hn::LoadU(d, texels + idx[k]);      // lane k's pair
      const VF b = hn::LoadU(d, texels + idx[4 + k]);  // lane 4 + k's
      l[k] = hn::ConcatLowerLower(d, b, a);
      r[k] = hn::ConcatUpperUpper(d, b, a);
    } else {
      l[k] = hn::LoadU(d, texels + idx[k]);
      r[k] = hn::LoadU(d, texels + idx[k] + 4);
    }
  }
  left = Transpose(d, l);
  right = Transpose(d, r);
}

HWY_INLINE void FetchPair(DF d, const float* texels, VI idx4, V4& left, V4& right) {
  constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(float);
  HWY_ALIGN int32_t idx[kMaxLanes];
  LaneIndices(idx4, idx);
  FetchPairAt(d, texels, idx, left, right);
}
#endif

// a * wa + b * wb, per channel.
HWY_INLINE V4 Mix(V4 x, VF wx, V4 y, VF wy) {
  return {hn::Add(hn::Mul(x.r, wx), hn::Mul(y.r, wy)), hn::Add(hn::Mul(x.g, wx), hn::Mul(y.g, wy)),
          hn::Add(hn::Mul(x.b, wx), hn::Mul(y.b, wy)), hn::Add(hn::Mul(x.a, wx), hn::Mul(y.a, wy))};
}

HWY_INLINE V4 Select(MF m, V4 x, V4 y) {
  return {hn::IfThenElse(m, x.r, y.r), hn::IfThenElse(m, x.g, y.g), hn::IfThenElse(m, x.b, y.b),
          hn::IfThenElse(m, x.a, y.a)};
}

// One level per lane (width w, height h, first float off4; log2 w where
// BatchTexture::width_log2 says the widths are powers of two).
struct LevelV {
  VI w, h, off4, w_log2;
};

// Row j's first texel of the level: j * w, by a shift where w is a power
// of two (an int32 vector product has ten cycles of latency, on the chain
// from the coordinates to the loads).
HWY_INLINE VI RowStart(const BatchTexture& t, const LevelV& l, VI j) {
  return t.width_log2 >= 0 ? hn::Shl(j, l.w_log2) : hn::Mul(j, l.w);
}

// The OpenGL sizes max(1, floor(size / 2)) per level are max(1, size0 >> level).
// The first floats come from a table lookup in a vector of them where the
// levels fit in one (a 16-lane gather costs 16 loads), else a gather.
HWY_INLINE LevelV LevelOf(DI di, const BatchTexture& t, VI level) {
  const VI one = hn::Set(di, 1);
  const VI off4 = t.levels <= int32_t(hn::Lanes(di))
                      ? hn::TableLookupLanes(hn::LoadU(di, t.offset4), hn::IndicesFromVec(di, level))
                      : hn::GatherIndex(di, t.offset4, level);
  // (Past the last power-of-two level the width stays 1: log2 0.)
  return {hn::Max(hn::Set(di, t.width[0]) >> level, one), hn::Max(hn::Set(di, t.height[0]) >> level, one),
          off4, hn::Max(hn::Sub(hn::Set(di, t.width_log2), level), hn::Zero(di))};
}

HWY_INLINE LevelV Level0(DI di, const BatchTexture& t) {
  return {hn::Set(di, t.width[0]), hn::Set(di, t.height[0]), hn::Set(di, t.offset4[0]),
          hn::Set(di, t.width_log2)};
}

// WrapTexel, with `pow2` where size is a power of two: repeat is then i &
// (size - 1) for every i in [-1, size] (two's complement: -1 & (size - 1)
// = size - 1), one operation for its four. (Every level's size is a power
// of two where level 0's is: max(1, size >> level).)
HWY_INLINE VI WrapTexel(DI di, VI i, VI size, Wrap mode, bool pow2) {
  if (pow2 && mode == Wrap::kRepeat) return hn::And(i, hn::Sub(size, hn::Set(di, 1)));
  return WrapTexel(di, i, size, mode);
}

// texture.cpp's nearest_tap.
HWY_INLINE VI NearestTap(DF d, VF u, VI size, Wrap mode, bool pow2) {
  const DI di;
  const VF x = hn::Mul(ReduceCoord(d, u, mode), hn::ConvertTo(d, size));
  return WrapTexel(di, hn::ConvertTo(di, FloorExact(d, x)), size, mode, pow2);
}

HWY_INLINE V4 Nearest(DF d, const BatchTexture& t, const LevelV& l, VF u, VF v) {
  const VI i = NearestTap(d, u, l.w, t.wrap_u, t.width_log2 >= 0);
  const VI j = NearestTap(d, v, l.h, t.wrap_v, t.height_pow2);
  return Fetch(d, t.texels, hn::Add(l.off4, hn::ShiftLeft<2>(hn::Add(RowStart(t, l, j), i))));
}

// texture.cpp's linear_taps, for r = ReduceCoord(u) (which does not
// depend on the level: Trilinear reduces once for both).
struct TapsV {
  VI i0, i1;
  VF a;
};

HWY_INLINE TapsV LinearTaps(DF d, VF r, VI size, Wrap mode, bool pow2) {
  const DI di;
  const VF x = hn::Sub(hn::Mul(r, hn::ConvertTo(d, size)), hn::Set(d, 0.5f));
  const VF fx = FloorNotMinusZero(d, x);  // (a difference is never -0 in round-to-nearest)
  const VI i = hn::ConvertTo(di, fx);
  return {WrapTexel(di, i, size, mode, pow2), WrapTexel(di, hn::Add(i, hn::Set(di, 1)), size, mode, pow2),
          hn::Sub(x, fx)};
}

// Texture::bilinear's four taps at the reduced coordinates ru, rv: the
// first floats of its two rows and offsets of its two columns (4 * texel
// index), the column and row weights.
struct BilinearTapsV {
  VI row0, row1, c0, c1;
  VF a, b;
};

HWY_INLINE BilinearTapsV BilinearTaps(DF d, const BatchTexture& t, const LevelV& l, VF ru, VF rv) {
  const TapsV tu = LinearTaps(d, ru, l.w, t.wrap_u, t.width_log2 >= 0);
  const TapsV tv = LinearTaps(d, rv, l.h, t.wrap_v, t.height_pow2);
  return {hn::Add(l.off4, hn::ShiftLeft<2>(RowStart(t, l, tv.i0))),
          hn::Add(l.off4, hn::ShiftLeft<2>(RowStart(t, l, tv.i1))),
          hn::ShiftLeft<2>(tu.i0),
          hn::ShiftLeft<2>(tu.i1),
          tu.a,
          tv.a};
}

// Texture::bilinear at the reduced coordinates ru, rv.
HWY_INLINE V4 Bilinear(DF d, const BatchTexture& t, const LevelV& l, VF ru, VF rv) {
  const BilinearTapsV p = BilinearTaps(d, t, l, ru, rv);
  const VF one = hn::Set(d, 1.0f);
  const VF au = hn::Sub(one, p.a);
#if HWY_TARGET != HWY_SCALAR
  // Every lane's second column the texel after its first (no wrap or
  // clamp between them, the common case): the pairs come in one load.
  if (hn::AllTrue(DI(), hn::Eq(p.c1, hn::Add(p.c0, hn::Set(DI(), 4))))) {
    V4 t00, t10, t01, t11;
    FetchPair(d, t.texels, hn::Add(p.row0, p.c0), t00, t10);
    FetchPair(d, t.texels, hn::Add(p.row1, p.c0), t01, t11);
    return Mix(Mix(t00, au, t10, p.a), hn::Sub(one, p.b), Mix(t01, au, t11, p.a), p.b);
  }
#endif
  const V4 top =
      Mix(Fetch(d, t.texels, hn::Add(p.row0, p.c0)), au, Fetch(d, t.texels, hn::Add(p.row0, p.c1)), p.a);
  const V4 bottom =
      Mix(Fetch(d, t.texels, hn::Add(p.row1, p.c0)), au, Fetch(d, t.texels, hn::Add(p.row1, p.c1)), p.a);
  return Mix(top, hn::Sub(one, p.b), bottom, p.b);
}

// Texture::trilinear; lambda in [0, levels - 1].
HWY_INLINE V4 Trilinear(DF d, const BatchTexture& t, VF u, VF v, VF lambda) {
  const DI di;
  const VF fd = FloorExact(d, lambda);
  const VI level = hn::ConvertTo(di, fd);
  const VF f = hn::Sub(lambda, fd);
  const VF ru = ReduceCoord(d, u, t.wrap_u);
  const VF rv = ReduceCoord(d, v, t.wrap_v);
  const V4 fine = Bilinear(d, t, LevelOf(di, t, level), ru, rv);
  const VI next = hn::Add(level, hn::Set(di, 1));
  const VI levels = hn::Set(di, t.levels);
  const MF blend = hn::And(hn::Ne(f, hn::Zero(d)), hn::RebindMask(d, hn::Lt(next, levels)));
  if (hn::AllFalse(d, blend)) return fine;
  // Lanes that do not blend read a valid level too (their result is dropped).
  const VI coarse_level = hn::Min(next, hn::Sub(levels, hn::Set(di, 1)));
  const V4 coarse = Bilinear(d, t, LevelOf(di, t, coarse_level), ru, rv);
  return Select(blend, Mix(fine, hn::Sub(hn::Set(d, 1.0f), f), coarse, f), fine);
}

// detail::select_lod's footprint: the squared lengths of the two
// derivative vectors in texels of level 0, the longer one (major2; x on
// ties and NaN) and the other.
struct FootprintV {
  VF major2, minor2;
  MF x_major;
  MF minified;  // rho > 1; false for NaN
  MF finite;    // major2 not inf or NaN
};

HWY_INLINE FootprintV FootprintOf(DF d, const BatchTexture& t, VF dudx, VF dvdx, VF dudy, VF dvdy) {
  const VF w0 = hn::Set(d, float(t.width[0]));
  const VF h0 = hn::Set(d, float(t.height[0]));
  const VF xx = hn::Mul(dudx, w0), xy = hn::Mul(dvdx, h0);
  const VF yx = hn::Mul(dudy, w0), yy = hn::Mul(dvdy, h0);
  const VF px2 = hn::Add(hn::Mul(xx, xx), hn::Mul(xy, xy));
  const VF py2 = hn::Add(hn::Mul(yx, yx), hn::Mul(yy, yy));
  FootprintV f;
  f.x_major = hn::Not(hn::Gt(py2, px2));
  f.major2 = hn::IfThenElse(f.x_major, px2, py2);
  f.minor2 = hn::IfThenElse(f.x_major, py2, px2);
  f.minified = hn::Gt(f.major2, hn::Set(d, 1.0f));
  f.finite = hn::Le(f.major2, hn::Set(d, 3.0e38f));
  return f;
}

// lambda from ratio = major2 / (N * N): half its log2, clamp_lambda'd
// (!(l > 0) -> 0, l > top -> top); 0 where not minified, top where the
// footprint is not finite.
HWY_INLINE VF LambdaOf(DF d, const BatchTexture& t, const FootprintV& f, VF ratio) {
  const VF top = hn::Set(d, float(t.levels - 1));
  const VF l = hn::Mul(hn::Set(d, 0.5f), Log2Fixed(d, ratio));
  const VF clamped =
      hn::IfThenElse(hn::Gt(l, hn::Zero(d)), hn::IfThenElse(hn::Gt(l, top), top, l), hn::Zero(d));
  return hn::IfThenElseZero(f.minified, hn::IfThenElse(f.finite, clamped, top));
}

// TrilinearSample's lambda without anisotropy (max_n 1, N 1 in every
// lane: the quotient is major2 itself).
HWY_INLINE VF IsotropicLambda(DF d, const BatchTexture& t, VF dudx, VF dvdx, VF dudy, VF dvdy) {
  const FootprintV f = FootprintOf(d, t, dudx, dvdx, dudy, dvdy);
  if (hn::AllFalse(d, f.minified)) return hn::Zero(d);  // magnified: no logarithm
  return LambdaOf(d, t, f, f.major2);
}

// Isotropic trilinear in passes over a chunk of up to kPlanChunk points
// (SampleAll): the levels of detail of all, then the texel indices and
// weights of all (PlanTrilinear), then the reads and the filtering
// (PlannedTrilinear). Done a vector at a time, each vector was one long
// chain of dependent operations, from its coordinates through the indices
// to the loads and the shuffles, and the next vector's could not start
// before most of it was done; a pass's vectors do not depend on each
// other, and the reads' pass has only short chains (index, texel load,
// transpose, mix). The operations are those of Trilinear, so the bits
// are.
constexpr size_t kPlanChunk = 64;

// One level's bilinear taps for a chunk's points (Bilinear's).
struct LevelPlan {
  HWY_ALIGN int32_t i00[kPlanChunk], i10[kPlanChunk];  // 4 * texel index: row 0's two columns
  HWY_ALIGN int32_t i01[kPlanChunk], i11[kPlanChunk];  // row 1's
  HWY_ALIGN float a[kPlanChunk], b[kPlanChunk];        // the column and row weights
  bool pairs[kPlanChunk];  // per vector: every lane's second column the texel after its first
};

struct TrilinearPlan {
  LevelPlan fine, coarse;
  HWY_ALIGN float f[kPlanChunk];        // the coarse level's weight
  HWY_ALIGN int32_t blend[kPlanChunk];  // -1 where the coarse level blends in, else 0
  bool blends[kPlanChunk];              // per vector: some lane blends
};

HWY_INLINE void PlanBilinear(DF d, const BatchTexture& t, const LevelV& l, VF ru, VF rv, LevelPlan& p,
                             size_t k, size_t vec) {
  const DI di;
  const BilinearTapsV taps = BilinearTaps(d, t, l, ru, rv);
  hn::Store(hn::Add(taps.row0, taps.c0), di, p.i00 + k);
  hn::Store(hn::Add(taps.row0, taps.c1), di, p.i10 + k);
  hn::Store(hn::Add(taps.row1, taps.c0), di, p.i01 + k);
  hn::Store(hn::Add(taps.row1, taps.c1), di, p.i11 + k);
  hn::Store(taps.a, d, p.a + k);
  hn::Store(taps.b, d, p.b + k);
  p.pairs[vec] =
      HWY_TARGET != HWY_SCALAR && hn::AllTrue(di, hn::Eq(taps.c1, hn::Add(taps.c0, hn::Set(di, 4))));
}

// Bilinear from a LevelPlan's vector at k.
HWY_INLINE V4 PlannedBilinear(DF d, const float* texels, const LevelPlan& p, size_t k, size_t vec) {
  const VF one = hn::Set(d, 1.0f);
  const VF a = hn::Load(d, p.a + k), b = hn::Load(d, p.b + k);
  const VF au = hn::Sub(one, a);
#if HWY_TARGET != HWY_SCALAR
  if (p.pairs[vec]) {
    V4 t00, t10, t01, t11;
    FetchPairAt(d, texels, p.i00 + k, t00, t10);
    FetchPairAt(d, texels, p.i01 + k, t01, t11);
    return Mix(Mix(t00, au, t10, a), hn::Sub(one, b), Mix(t01, au, t11, a), b);
  }
#else
  (void)vec;
#endif
  const V4 top = Mix(FetchAt(d, texels, p.i00 + k), au, FetchAt(d, texels, p.i10 + k), a);
  const V4 bottom = Mix(FetchAt(d, texels, p.i01 + k), au, FetchAt(d, texels, p.i11 + k), a);
  return Mix(top, hn::Sub(one, b), bottom, b);
}

// Trilinear's taps and weights at a lambda from IsotropicLambda, for the
// vector at k of a chunk. Where lambda is 0 in every lane (a magnified
// surface), level 0's bilinear alone, which is what Trilinear gives there
// (level 0, f = 0, no blend), without its level lookups.
HWY_INLINE void PlanTrilinear(DF d, const BatchTexture& t, VF u, VF v, VF lambda, TrilinearPlan& p, size_t k,
                              size_t vec) {
  const DI di;
  const VF ru = ReduceCoord(d, u, t.wrap_u);
  const VF rv = ReduceCoord(d, v, t.wrap_v);
  p.blends[vec] = false;
  if (hn::AllTrue(d, hn::Eq(lambda, hn::Zero(d)))) {  // magnified: level 0 alone
    PlanBilinear(d, t, Level0(di, t), ru, rv, p.fine, k, vec);
    return;
  }
  const VF fd = FloorNotMinusZero(d, lambda);  // (IsotropicLambda's lambda: +0 or above)
  const VI level = hn::ConvertTo(di, fd);
  const VF f = hn::Sub(lambda, fd);
  PlanBilinear(d, t, LevelOf(di, t, level), ru, rv, p.fine, k, vec);
  const VI next = hn::Add(level, hn::Set(di, 1));
  const VI levels = hn::Set(di, t.levels);
  const MI blend = hn::And(hn::RebindMask(di, hn::Ne(f, hn::Zero(d))), hn::Lt(next, levels));
  if (hn::AllFalse(di, blend)) return;
  p.blends[vec] = true;
  const VI coarse_level = hn::Min(next, hn::Sub(levels, hn::Set(di, 1)));
  PlanBilinear(d, t, LevelOf(di, t, coarse_level), ru, rv, p.coarse, k, vec);
  hn::Store(f, d, p.f + k);
  hn::Store(hn::VecFromMask(di, blend), di, p.blend + k);
}

HWY_INLINE V4 PlannedTrilinear(DF d, const float* texels, const TrilinearPlan& p, size_t k, size_t vec) {
  const V4 fine = PlannedBilinear(d, texels, p.fine, k, vec);
  if (!p.blends[vec]) return fine;
  const V4 coarse = PlannedBilinear(d, texels, p.coarse, k, vec);
  const VF f = hn::Load(d, p.f + k);
  const MF blend = hn::RebindMask(d, hn::Ne(hn::Load(DI(), p.blend + k), hn::Zero(DI())));
  return Select(blend, Mix(fine, hn::Sub(hn::Set(d, 1.0f), f), coarse, f), fine);
}

// detail::select_lod, lane by lane, then the probes of Texture::sample.
HWY_INLINE V4 TrilinearSample(DF d, const BatchTexture& t, VF u, VF v, VF dudx, VF dvdx, VF dudy,
                              VF dvdy) {
  const DI di;
  const FootprintV fp = FootprintOf(d, t, dudx, dvdx, dudy, dvdy);
  const VF major2 = fp.major2, minor2 = fp.minor2;
  const MF x_major = fp.x_major, minified = fp.minified;
  // No lane minified (a magnified surface, most of a view's near ground):
  // lambda is 0 in every lane, N is 1, and Trilinear reads level 0 alone
  // (f = 0, no blend). That is its bilinear of level 0, without the
  // logarithm and the level lookups, which were the first half of the
  // vector's chain of dependent operations.
  if (hn::AllFalse(d, minified))
    return Bilinear(d, t, Level0(di, t), ReduceCoord(d, u, t.wrap_u), ReduceCoord(d, v, t.wrap_v));
  const MF lod_lanes = hn::And(minified, fp.finite);  // lambda from the log

  VI n = hn::Set(di, 1);
  if (t.max_n > 1) {
    const VI max_n = hn::Set(di, t.max_n);
    const VF ratio2 = hn::Div(major2, minor2);
    const MF many = hn::Not(hn::Lt(ratio2, hn::Set(d, float(t.max_n * t.max_n))));
    // Lanes with many (NaN or huge ratio2) take max_n; they convert 0 instead.
    const VF fewer = hn::IfThenZeroElse(many, ratio2);
    const VI ceil_n = hn::Min(max_n, hn::ConvertTo(di, hn::Ceil(hn::Sqrt(fewer))));
    n = hn::IfThenElse(hn::RebindMask(di, many), max_n, ceil_n);
    n = hn::IfThenElse(hn::RebindMask(di, lod_lanes), n, hn::Set(di, 1));
  }
  // major2 / (N * N); N = 1 everywhere without anisotropy, where the
  // quotient is major2 itself (a NaN quotient's lanes are not minified, so
  // its bits do not matter).
  VF ratio = major2;
  if (t.max_n > 1) ratio = hn::Div(major2, hn::ConvertTo(d, hn::Mul(n, n)));
  VF lambda = LambdaOf(d, t, fp, ratio);

  const MI single = hn::Eq(n, hn::Set(di, 1));
  if (hn::AllTrue(di, single)) return Trilinear(d, t, u, v, lambda);

  // Probes along the major axis; lanes with N = 1 sample uv itself once.
  const MF single_f = hn::RebindMask(d, single);
  const VF ax = hn::IfThenElse(x_major, dudx, dudy);
  const VF ay = hn::IfThenElse(x_major, dvdx, dvdy);
  const VF n1 = hn::ConvertTo(d, hn::Add(n, hn::Set(di, 1)));
  const int32_t most = hn::GetLane(hn::MaxOfLanes(di, n));
  const VF half = hn::Set(d, 0.5f);
  V4 sum = {hn::Zero(d), hn::Zero(d), hn::Zero(d), hn::Zero(d)};
  V4 first = sum;
  for (int32_t i = 1; i <= most; ++i) {
    const VF ts = hn::Sub(hn::Div(hn::Set(d, float(i)), n1), half);
    VF pu = hn::Add(u, hn::Mul(ax, ts));
    VF pv = hn::Add(v, hn::Mul(ay, ts));
    if (i == 1) {
      pu = hn::IfThenElse(single_f, u, pu);
      pv = hn::IfThenElse(single_f, v, pv);
    }
    const V4 s = Trilinear(d, t, pu, pv, lambda);
    if (i == 1) first = s;
    const MF active = hn::RebindMask(d, hn::Lt(hn::Set(di, i - 1), n));  // i <= N
    sum = Select(
        active,
        V4{hn::Add(sum.r, s.r), hn::Add(sum.g, s.g), hn::Add(sum.b, s.b), hn::Add(sum.a, s.a)},
        sum);
  }
  const VF nf = hn::ConvertTo(d, n);
  const V4 mean = {hn::Div(sum.r, nf), hn::Div(sum.g, nf), hn::Div(sum.b, nf), hn::Div(sum.a, nf)};
  return Select(single_f, first, mean);
}

// One vector of points: `load` reads lanes of an input array at i, `store`
// writes lanes of an output array (whole vectors, or the masked tail).
template <bool kAlpha, class Load, class Store>
HWY_INLINE void SampleVector(DF d, const BatchTexture& t, const BatchPointers& p, size_t i, const Load& load,
                             const Store& store) {
  const DI di;
  const VF u = load(p.u + i);
  const VF v = load(p.v + i);
  V4 c;
  switch (t.filter) {
    case TextureFilter::kNearest:
      c = Nearest(d, t, Level0(di, t), u, v);
      break;
    case TextureFilter::kBilinear:
      c = Bilinear(d, t, Level0(di, t), ReduceCoord(d, u, t.wrap_u), ReduceCoord(d, v, t.wrap_v));
      break;
    case TextureFilter::kTrilinear:
    default:
      c = TrilinearSample(d, t, u, v, load(p.dudx + i), load(p.dvdx + i), load(p.dudy + i), load(p.dvdy + i));
      break;
  }
  store(c.r, p.r + i);
  store(c.g, p.g + i);
  store(c.b, p.b + i);
  // (Without alpha its arithmetic is dead code, which the compiler drops.)
  if constexpr (kAlpha) store(c.a, p.a + i);
}

template <bool kAlpha>
HWY_INLINE void SampleVector(DF d, const BatchTexture& t, const BatchPointers& p, size_t i) {
  SampleVector<kAlpha>(
      d, t, p, i, [&](const float* x) { return hn::LoadU(d, x); },
      [&](VF x, float* out) { hn::StoreU(x, d, out); });
}

template <bool kAlpha>
HWY_INLINE void SampleAll(const BatchTexture& t, const BatchPointers& p, size_t n) {
  const DF d;
  const size_t lanes = hn::Lanes(d);
  size_t i = 0;
  if (t.filter == TextureFilter::kTrilinear && t.max_n == 1) {
    // In three passes over up to kPlanChunk points (see kPlanChunk). With
    // masked loads and stores the last, partial vector goes along (its
    // other lanes load as 0: uv = 0 and zero derivatives, valid inputs
    // whose results are dropped); else the tail below takes it.
    constexpr bool kMasked = HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2;
    const auto load = [&](const float* x, size_t rest) {
      if constexpr (kMasked) {
        if (rest < lanes) return hn::MaskedLoad(hn::FirstN(d, rest), d, x);
      }
      return hn::LoadU(d, x);
    };
    const auto store = [&](VF x, float* out, size_t rest) {
      if constexpr (kMasked) {
        if (rest < lanes) return hn::BlendedStore(x, hn::FirstN(d, rest), d, out);
      }
      hn::StoreU(x, d, out);
    };
    HWY_ALIGN float lambda[kPlanChunk];
    TrilinearPlan plan;
    while (kMasked ? i < n : i + lanes <= n) {
      const size_t count = kMasked ? std::min(kPlanChunk, n - i) : std::min(kPlanChunk, (n - i) / lanes * lanes);
      for (size_t k = 0; k < count; k += lanes) {
        const size_t at = i + k, rest = count - k;
        hn::Store(IsotropicLambda(d, t, load(p.dudx + at, rest), load(p.dvdx + at, rest), load(p.dudy + at, rest),
                                  load(p.dvdy + at, rest)),
                  d, lambda + k);
      }
      for (size_t k = 0, vec = 0; k < count; k += lanes, ++vec) {
        const size_t at = i + k, rest = count - k;
        PlanTrilinear(d, t, load(p.u + at, rest), load(p.v + at, rest), hn::Load(d, lambda + k), plan, k, vec);
      }
      for (size_t k = 0, vec = 0; k < count; k += lanes, ++vec) {
        const size_t at = i + k, rest = count - k;
        const V4 c = PlannedTrilinear(d, t.texels, plan, k, vec);
        store(c.r, p.r + at, rest);
        store(c.g, p.g + at, rest);
        store(c.b, p.b + at, rest);
        if constexpr (kAlpha) store(c.a, p.a + at, rest);
      }
      i += count;
    }
  }
  for (; i + lanes <= n; i += lanes) SampleVector<kAlpha>(d, t, p, i);
  if (i == n) return;
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
  // The tail by masked loads and stores, which touch only its lanes (the
  // others load as 0: uv = 0 and zero derivatives, valid inputs whose
  // results are dropped), instead of copies through the stack.
  const auto m = hn::FirstN(d, n - i);
  SampleVector<kAlpha>(
      d, t, p, i, [&](const float* x) { return hn::MaskedLoad(m, d, x); },
      [&](VF x, float* out) { hn::BlendedStore(x, m, d, out); });
#else
  // The tail: through buffers of one whole vector, padded with uv = 0 and
  // zero derivatives (valid inputs whose results are dropped).
  constexpr size_t kMax = HWY_MAX_BYTES / sizeof(float);
  HWY_ALIGN float in[6][kMax];
  HWY_ALIGN float out[4][kMax];
  const size_t rest = n - i;
  const bool derivatives = t.filter == TextureFilter::kTrilinear;
  // Vector stores of zeros (an = {} initializer became a rep stos, slow
  // for the short tails most batches have).
  for (size_t j = 0; j < (derivatives ? 6 : 2); ++j) {
    for (size_t k = 0; k < kMax; k += lanes) hn::Store(hn::Zero(d), d, in[j] + k);
  }
  for (size_t k = 0; k < rest; ++k) {
    in[0][k] = p.u[i + k];
    in[1][k] = p.v[i + k];
    if (derivatives) {
      in[2][k] = p.dudx[i + k];
      in[3][k] = p.dvdx[i + k];
      in[4][k] = p.dudy[i + k];
      in[5][k] = p.dvdy[i + k];
    }
  }
  const BatchPointers tail{in[0], in[1],  in[2],  in[3],  in[4],
                           in[5], out[0], out[1], out[2], out[3]};
  SampleVector<kAlpha>(d, t, tail, 0);
  for (size_t k = 0; k < rest; ++k) {
    p.r[i + k] = out[0][k];
    p.g[i + k] = out[1][k];
    p.b[i + k] = out[2][k];
    if constexpr (kAlpha) p.a[i + k] = out[3][k];
  }
#endif
}

void SampleBatchTarget(const BatchTexture& t, const BatchPointers& p, size_t n) {
  if (p.a) {
    SampleAll<true>(t, p, n);
  } else {
    SampleAll<false>(t, p, n);
  }
}

}  // namespace catmull::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(SampleBatchTarget);

void sample_batch(const Texture& texture, const SamplerState& sampler, int n, const float* u,
                  const float* v, const float* dudx, const float* dvdx, const float* dudy,
                  const float* dvdy, float* r, float* g, float* b, float* a) {
  if (n <= 0) return;
  BatchTexture t;
  TextureAccess::fill(texture, sampler, t);
  const BatchPointers p{u, v, dudx, dvdx, dudy, dvdy, r, g, b, a};
  HWY_DYNAMIC_DISPATCH(SampleBatchTarget)(t, p, size_t(n));
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
