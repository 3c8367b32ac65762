// SIMD shading of many fragments of one triangle (shade_batch.h), with
// Google Highway's runtime dispatch: foreach_target.h compiles the part
// between HWY_BEFORE_NAMESPACE and HWY_AFTER_NAMESPACE once per target
// (HWY_COMPILE_ALL_ATTAINABLE: the portable SCALAR target included), and
// shade_batch picks the best one the CPU has, or the one
// catmull::set_simd_target chose.
//
// Bit-identical to the scalar path: every operation below is the IEEE
// float operation the scalar code performs, in the same order (Plane::at,
// 1 / (1/w), q * w, glm's dot as (x*x + y*y) + z*z, division by sqrt,
// blinn_phong's shared reciprocal, the squarings of blinn_phong and
// phong), with no fused multiply-add and no
// approximate reciprocal or square root; comparisons keep the scalar NaN
// behaviour (std::max(x, 0) returns x unless x < 0; clamps send NaN to 0).
// The sRGB encode reproduces encode_srgb8's table lookup with gathers.
//
// shade_batch and shade_block share everything but their loops (RunJob):
// the list loop loads the offsets (and, with ShadeBatch::tex_r, the
// base-colour multipliers: separate template instances, so the untextured
// loops are unchanged) and stores the colours contiguously, the
// block loop makes the offsets of 8x8 block pixels from lane iotas (exactly
// offset_x/offset_y) and stores each row of a vector straight into the
// framebuffer, whole when the mask covers it, else masked.
#include "shading/shade_batch.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstring>
#include <type_traits>

#include "simd/cpu_traits.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "shading/shade_batch.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#ifndef CATMULL_SHADE_BATCH_TYPES_
#define CATMULL_SHADE_BATCH_TYPES_
namespace catmull::detail {

// encode_srgb8 (shading.h) for the kernels. Its code for a clamped c in
// [0, 1] is the number of its thresholds t[k] <= c (they increase, and the
// bucket lookup then the ++code loop count exactly those), i.e. the number
// of k with bits(t[k]) <= bits(c), since the bit patterns of non-negative
// floats are in the order of their values. The kernels count them with one
// gather per value from a table indexed by the top bits of bits(c) (buckets
// of 2^15 float steps, 1/256 of a binade): each bucket holds at most one
// threshold, so an entry is the count at the bucket's start plus the offset
// at which that threshold (if any) adds one. Setup checks the property and
// falls back to encode_srgb8's own bucket + threshold walk (with gathers)
// if it ever failed.
struct SrgbTables {
  static constexpr int kShift = 15;
  static constexpr int kMaxEntries = 4096;
  bool one_gather = false;     // the table below is valid
  int32_t first = 0;           // bucket of entry 0; values below it encode to 0
  // count | (offset - 1) << 8, offset 2^15 when no threshold; zero beyond
  // the last (a window of up to 16 entries may be read past it).
  int32_t entry[kMaxEntries + 16] = {};
  // The general walk (one_gather false).
  const float* threshold = nullptr;  // 256 floats
  int32_t bucket[4097];
  int steps = 0;  // the most threshold steps any value needs after its bucket
};

// What the kernels read besides the fragment offsets, once per batch.
struct BatchContext {
  const SetupTriangle* tri;
  glm::vec3 light_dir;
  glm::vec3 eye;
  // Eye at infinity: blinn_phong's H and sqrt(b) (blinn_half(L, L)), the
  // same for all.
  glm::vec3 half_inf;
  float sqrt_b_inf;
  float normal_sign;   // -0.0f on back faces (n = -n flips the sign bit), else +0.0f
  // SetupTriangle::constant_normal: the normal safe_normalize'd once (the
  // back-face flip not applied), and blinn_phong's per-normal values of it
  // (flipped on back faces): n.l, sqrt(n.n) and whether 0 < n.n < inf.
  glm::vec3 unit_normal;
  float n_dot_l, sqrt_a;
  bool unit_a;
  const SrgbTables* srgb;
  bool srgb_gather;  // the one-gather table by a gather always (srgb_gathers)
};

enum class BatchKind { kColor, kBlinn, kPhong, kNormal };

// Where a kernel loop gets its fragment offsets and puts their colours: the
// compacted lists of shade_batch, or an 8x8 block of shade_block.
struct ListJob {
  const float* dx;
  const float* dy;
  size_t n;
  uint32_t* rgba;
  // Base-colour multipliers (ShadeBatch::tex_r..b), or null.
  const float* tex_r;
  const float* tex_g;
  const float* tex_b;
  const float* w;  // ShadeBatch::tex_w: each fragment's 1 / (1/w), or null
};
struct BlockJob {
  int32_t fx, fy;  // pixel (0, 0), in 1/256 pixel
  uint64_t mask;   // bit p: pixel (p % 8, p / 8)
  uint8_t* color;  // pixel (0, 0)
  size_t stride;   // bytes from one row to the next
};
// shade_owners' list: fragment i of the table's triangle owner[i].
struct OwnersJob {
  const OwnerTable* table;
  const int32_t* owner;
  const float* dx;
  const float* dy;
  size_t n;
  uint32_t* rgba;
  // A textured list's base-colour multipliers and w per fragment (or
  // null). These arrays, owner, dx and dy may be unaligned, and must be
  // readable a whole vector past n (LoadLanesU).
  const float* tex_r = nullptr;
  const float* tex_g = nullptr;
  const float* tex_b = nullptr;
  const float* w = nullptr;
};

}  // namespace catmull::detail
#endif  // CATMULL_SHADE_BATCH_TYPES_

HWY_BEFORE_NAMESPACE();
namespace catmull::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;

struct V3 {
  VF x, y, z;
};

// The base-colour multipliers of a vector of fragments (TexV), or none
// (NoTex: the untextured loops, which compile exactly as before).
struct NoTex {};
struct TexV {
  VF r, g, b;
};

HWY_INLINE V3 Broadcast(DF d, const glm::vec3& v) {
  return {hn::Set(d, v.x), hn::Set(d, v.y), hn::Set(d, v.z)};
}

// Plane::at: (v0 + dvdx * dx) + dvdy * dy.
HWY_INLINE VF PlaneAt(DF d, const Plane& p, VF dx, VF dy) {
  const VF a = hn::Mul(hn::Set(d, p.dvdx), dx);
  const VF b = hn::Mul(hn::Set(d, p.dvdy), dy);
  return hn::Add(hn::Add(hn::Set(d, p.v0), a), b);
}

// glm::dot: (a.x * b.x + a.y * b.y) + a.z * b.z.
HWY_INLINE VF Dot(const V3& a, const V3& b) {
  return hn::Add(hn::Add(hn::Mul(a.x, b.x), hn::Mul(a.y, b.y)), hn::Mul(a.z, b.z));
}

// std::max(x, 0.0f): x unless x < 0 (NaN and -0 pass through).
HWY_INLINE VF MaxZero(DF d, VF x) { return hn::IfThenElse(hn::Lt(x, hn::Zero(d)), hn::Zero(d), x); }

// safe_normalize: v * (1 / sqrt(len2)), or 0 unless 0 < len2 < inf.
HWY_INLINE V3 SafeNormalize(DF d, const V3& v) {
  const VF len2 = Dot(v, v);
  const auto ok = hn::And(hn::Lt(hn::Zero(d), len2), hn::Lt(len2, hn::Inf(d)));
  const VF inv = hn::Div(hn::Set(d, 1.0f), hn::Sqrt(len2));
  return {hn::IfThenElseZero(ok, hn::Mul(v.x, inv)), hn::IfThenElseZero(ok, hn::Mul(v.y, inv)),
          hn::IfThenElseZero(ok, hn::Mul(v.z, inv))};
}

// Lighting::view_dir for a finite eye: (eye - p) * (1 / length), or L when
// the length is not > 0.
HWY_INLINE V3 ViewDir(DF d, const BatchContext& c, const V3& p) {
  const V3 v = {hn::Sub(hn::Set(d, c.eye.x), p.x), hn::Sub(hn::Set(d, c.eye.y), p.y),
                hn::Sub(hn::Set(d, c.eye.z), p.z)};
  const VF len = hn::Sqrt(Dot(v, v));
  const auto ok = hn::Gt(len, hn::Zero(d));
  const VF inv = hn::Div(hn::Set(d, 1.0f), len);
  return {hn::IfThenElse(ok, hn::Mul(v.x, inv), hn::Set(d, c.light_dir.x)),
          hn::IfThenElse(ok, hn::Mul(v.y, inv), hn::Set(d, c.light_dir.y)),
          hn::IfThenElse(ok, hn::Mul(v.z, inv), hn::Set(d, c.light_dir.z))};
}

// x > 0 ? (x < 1 ? x : 1) : 0, NaN -> 0.
HWY_INLINE VF Clamp01(DF d, VF x) {
  const VF one = hn::Set(d, 1.0f);
  return hn::IfThenElseZero(hn::Gt(x, hn::Zero(d)), hn::IfThenElse(hn::Lt(x, one), x, one));
}

// Whether GatherIndex is one instruction here (AVX2, AVX-512), not a load a
// lane.
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
constexpr bool kNativeGather = true;
#else
constexpr bool kNativeGather = false;
#endif

// encode_srgb8 (see SrgbTables). gather: read the one-gather table by a
// gather always (BatchContext::srgb_gather).
HWY_INLINE VI EncodeSrgb(DF d, const SrgbTables& t, bool gather, VF x) {
  const DI di;
  const VF c = Clamp01(d, x);  // >= +0
  const VI bits = hn::BitCast(di, c);
  if (HWY_LIKELY(t.one_gather)) {
    const VI j = hn::Max(hn::Sub(hn::ShiftRight<SrgbTables::kShift>(bits), hn::Set(di, t.first)),
                         hn::Zero(di));
    VI e;
    if (kNativeGather && gather) {
      e = hn::GatherIndex(di, t.entry, j);
    } else {
      // Neighbouring fragments have nearly the same colour: where every
      // lane's entry is among the Lanes(d) around lane 0's, one load and a
      // lane permutation read them (the same entries as the gather, which
      // costs a load a lane on some cores). The test is a branch on the
      // data, mispredicted where the colours jump (a texture's edges): on
      // a core with fast gathers the gather alone is quicker.
      const int32_t lanes = int32_t(hn::Lanes(di));
      const int32_t j0 = std::max(hn::GetLane(j) - lanes / 2, 0);
      const VI rel = hn::Sub(j, hn::Set(di, j0));
      if (hn::AllTrue(di, hn::And(hn::Gt(rel, hn::Set(di, -1)), hn::Lt(rel, hn::Set(di, lanes))))) {
        e = hn::TableLookupLanes(hn::LoadU(di, t.entry + j0), hn::IndicesFromVec(di, rel));
      } else {
        e = hn::GatherIndex(di, t.entry, j);
      }
    }
    const VI offset = hn::And(bits, hn::Set(di, (1 << SrgbTables::kShift) - 1));
    const VI code = hn::And(e, hn::Set(di, 0xFF));
    return hn::Sub(code, hn::VecFromMask(di, hn::Gt(offset, hn::ShiftRight<8>(e))));  // true = -1
  }
  // encode_srgb8's walk: code = bucket[int(c * 4096)], then ++code while
  // c >= threshold[code] (at most `steps` times).
  VI code = hn::GatherIndex(di, t.bucket, hn::ConvertTo(di, hn::Mul(c, hn::Set(d, 4096.0f))));
  for (int s = 0; s < t.steps; ++s) {
    const VF th = hn::GatherIndex(d, t.threshold, code);
    code = hn::Sub(code, hn::BitCast(di, hn::VecFromMask(d, hn::Ge(c, th))));
  }
  return code;
}

// encode_unorm8: uint8(c * 255 + 0.5), truncated.
HWY_INLINE VI EncodeUnorm(DF d, VF x) {
  const DI di;
  return hn::ConvertTo(di, hn::Add(hn::Mul(Clamp01(d, x), hn::Set(d, 255.0f)), hn::Set(d, 0.5f)));
}

// RGBA8, r in the low byte, alpha 255.
HWY_INLINE VI Pack(VI r, VI g, VI b) {
  const DI di;
  return hn::Or(hn::Or(r, hn::ShiftLeft<8>(g)),
                hn::Or(hn::ShiftLeft<16>(b), hn::Set(di, static_cast<int32_t>(0xFF000000u))));
}

// Pack of the three channels' EncodeSrgb. Where every lane is grey (r = g
// = b: a grey material, a grey texture, white light on them) the one
// encode serves all three: the same function of the same values, so the
// same bits, for a third of the work (the encode is most of a lit
// kernel's time after the divisions). NaN lanes compare unequal and take
// the three encodes.
HWY_INLINE VI EncodeRgb(DF d, const SrgbTables& t, bool gather, VF r, VF g, VF b) {
  if (hn::AllTrue(d, hn::And(hn::Eq(r, g), hn::Eq(r, b)))) {
    const VI e = EncodeSrgb(d, t, gather, r);
    return Pack(e, e, e);
  }
  return Pack(EncodeSrgb(d, t, gather, r), EncodeSrgb(d, t, gather, g), EncodeSrgb(d, t, gather, b));
}

// A lit kernel's first stage, which RunJob can run as a pass of its own
// over many vectors: w = 1 / (1/w) and the view direction (a division,
// then square roots and, for Phong, a division, each waiting on the one
// before).
struct PreV {
  VF w;
  V3 v;   // Phong: the unit view direction; Blinn: blinn_phong's H
  VF sb;  // Blinn: sqrt(b)
};

// PreV for up to 64 fragments, between the two passes.
struct PreArrays {
  HWY_ALIGN float w[64], vx[64], vy[64], vz[64], sb[64];
  HWY_INLINE void store(DF d, const PreV& p, size_t k) {
    hn::Store(p.w, d, w + k);
    hn::Store(p.v.x, d, vx + k);
    hn::Store(p.v.y, d, vy + k);
    hn::Store(p.v.z, d, vz + k);
    hn::Store(p.sb, d, sb + k);
  }
  HWY_INLINE PreV load(DF d, size_t k) const {
    return {hn::Load(d, w + k), V3{hn::Load(d, vx + k), hn::Load(d, vy + k), hn::Load(d, vz + k)},
            hn::Load(d, sb + k)};
  }
};

// blinn_half(L, eye - p): blinn_phong's H and sqrt(b) (the view stage of
// the Blinn kernels, shade_batch's and shade_owners').
HWY_INLINE void BlinnHalf(DF d, const BatchContext& c, const V3& p, PreV& pre) {
  const V3 l = Broadcast(d, c.light_dir);
  const V3 dv = {hn::Sub(hn::Set(d, c.eye.x), p.x), hn::Sub(hn::Set(d, c.eye.y), p.y),
                 hn::Sub(hn::Set(d, c.eye.z), p.z)};
  const VF len = hn::Sqrt(Dot(dv, dv));
  const auto ok = hn::Gt(len, hn::Zero(d));
  V3 h = {hn::IfThenElse(ok, hn::Add(hn::Mul(l.x, len), dv.x), l.x),
          hn::IfThenElse(ok, hn::Add(hn::Mul(l.y, len), dv.y), l.y),
          hn::IfThenElse(ok, hn::Add(hn::Mul(l.z, len), dv.z), l.z)};
  const VF b = Dot(h, h);
  const auto finite = hn::And(hn::Lt(hn::Zero(d), b), hn::Lt(b, hn::Inf(d)));
  pre.v = {hn::IfThenElseZero(finite, h.x), hn::IfThenElseZero(finite, h.y), hn::IfThenElseZero(finite, h.z)};
  pre.sb = hn::IfThenElse(finite, hn::Sqrt(b), hn::Set(d, 1.0f));
}

// blinn_phong's max(N.L, 0) before the clamp and max(N.H, 0)^32, from n.l,
// n.h, sqrt(n.n) (sa), sqrt(b) (sb) and whether 0 < n.n < inf: one
// division for the three normalisations.
HWY_INLINE void BlinnTerms(DF d, VF nl, VF nh, VF sa, VF sb, hn::Mask<DF> unit, VF& ndotl, VF& x) {
  const VF r = hn::Div(hn::Set(d, 1.0f), hn::Mul(sa, sb));
  ndotl = hn::IfThenElseZero(unit, hn::Mul(hn::Mul(nl, sb), r));
  x = MaxZero(d, hn::IfThenElseZero(unit, hn::Mul(nh, r)));
  const VF x2 = hn::Mul(x, x), x4 = hn::Mul(x2, x2), x8 = hn::Mul(x4, x4), x16 = hn::Mul(x8, x8);
  x = hn::Mul(x16, x16);
}

// The lit modes' colour: base * (0.1 + max(N.L, 0)), plus 0.3 x where N.L
// > 0; then the sRGB encode, packed.
HWY_INLINE VI LitPixel(DF d, const BatchContext& c, V3 rgb, VF ndotl, VF x) {
  const VF s = hn::Add(hn::Set(d, 0.1f), MaxZero(d, ndotl));
  const VF spec = hn::Mul(hn::Set(d, 0.3f), x);
  const auto lit = hn::Gt(ndotl, hn::Zero(d));
  rgb = {hn::Mul(rgb.x, s), hn::Mul(rgb.y, s), hn::Mul(rgb.z, s)};
  rgb = {hn::IfThenElse(lit, hn::Add(rgb.x, spec), rgb.x), hn::IfThenElse(lit, hn::Add(rgb.y, spec), rgb.y),
         hn::IfThenElse(lit, hn::Add(rgb.z, spec), rgb.z)};
  const SrgbTables& srgb = *c.srgb;
  return EncodeRgb(d, srgb, c.srgb_gather, rgb.x, rgb.y, rgb.z);
}

// Whether the kernel has that stage (the lit kinds with a finite eye).
template <BatchKind kKind, bool kEyeAtInfinity>
constexpr bool kHasViewDir = (kKind == BatchKind::kBlinn || kKind == BatchKind::kPhong) && !kEyeAtInfinity;

// `w`: the fragments' 1 / (1/w) where the caller has them (ShadeBatch::tex_w),
// else null.
template <BatchKind kKind, bool kPerspective, bool kEyeAtInfinity>
HWY_INLINE PreV Prepare(DF d, const BatchContext& c, VF dx, VF dy, const VF* w) {
  const SetupTriangle& t = *c.tri;
  PreV pre{hn::Zero(d), V3{hn::Zero(d), hn::Zero(d), hn::Zero(d)}, hn::Set(d, 1.0f)};
  if constexpr (kPerspective) pre.w = w ? *w : hn::Div(hn::Set(d, 1.0f), PlaneAt(d, t.inv_w, dx, dy));
  if constexpr (kHasViewDir<kKind, kEyeAtInfinity>) {
    const auto var = [&](int k) {
      const VF q = PlaneAt(d, t.var[k], dx, dy);
      if constexpr (kPerspective) {
        return hn::Mul(q, pre.w);
      } else {
        return q;
      }
    };
    const V3 p{var(kVarPosition), var(kVarPosition + 1), var(kVarPosition + 2)};
    if constexpr (kKind == BatchKind::kPhong) {
      pre.v = ViewDir(d, c, p);
    } else {
      BlinnHalf(d, c, p, pre);
    }
  }
  return pre;
}

// The colour of Lanes(d) fragments at offsets (dx, dy), their base colour
// multiplied by `tex` when it is a TexV (glm's vec4 *=: one float multiply
// per component; alpha does not reach the output); `pre` is Prepare's.
template <BatchKind kKind, bool kPerspective, bool kEyeAtInfinity, class Tex>
HWY_INLINE VI ShadeVector(DF d, const BatchContext& c, VF dx, VF dy, const Tex& tex, const PreV& pre) {
  const SetupTriangle& t = *c.tri;
  const VF w = pre.w;
  const auto var = [&](int k) {
    const VF q = PlaneAt(d, t.var[k], dx, dy);
    if constexpr (kPerspective) {
      return hn::Mul(q, w);
    } else {
      return q;
    }
  };

  // The unit normal of Phong and kNormal: once a batch for a constant one
  // (safe_normalize's operations, in scalar), else per lane. (Blinn reads
  // the normal as it is: blinn_phong normalises inside.)
  const auto unit_normal = [&] {
    return t.constant_normal ? Broadcast(d, c.unit_normal)
                             : SafeNormalize(d, V3{var(kVarNormal), var(kVarNormal + 1), var(kVarNormal + 2)});
  };
  if constexpr (kKind == BatchKind::kNormal) {
    const V3 nrm = unit_normal();
    const VF half = hn::Set(d, 0.5f);
    return Pack(EncodeUnorm(d, hn::Add(hn::Mul(nrm.x, half), half)),
                EncodeUnorm(d, hn::Add(hn::Mul(nrm.y, half), half)),
                EncodeUnorm(d, hn::Add(hn::Mul(nrm.z, half), half)));
  } else {
    V3 rgb = t.constant_color ? V3{hn::Set(d, t.var[kVarColor].v0), hn::Set(d, t.var[kVarColor + 1].v0),
                                   hn::Set(d, t.var[kVarColor + 2].v0)}
                              : V3{var(kVarColor), var(kVarColor + 1), var(kVarColor + 2)};
    if constexpr (std::is_same_v<Tex, TexV>) {
      rgb = {hn::Mul(rgb.x, tex.r), hn::Mul(rgb.y, tex.g), hn::Mul(rgb.z, tex.b)};
    }
    if constexpr (kKind == BatchKind::kBlinn || kKind == BatchKind::kPhong) {
      const VF sign = hn::Set(d, c.normal_sign);  // back faces: n = -n
      const V3 l = Broadcast(d, c.light_dir);
      VF ndotl, x;
      if constexpr (kKind == BatchKind::kBlinn) {
        // blinn_phong (shading.cpp): the normal as interpolated, one
        // division for the three normalisations.
        V3 h;
        VF sb;
        if constexpr (kEyeAtInfinity) {
          h = Broadcast(d, c.half_inf);
          sb = hn::Set(d, c.sqrt_b_inf);
        } else {
          h = pre.v;
          sb = pre.sb;
        }
        VF nl, nh, sa;
        hn::Mask<DF> unit;
        if (t.constant_normal) {
          const V3 n = Broadcast(d, glm::vec3(t.var[kVarNormal].v0, t.var[kVarNormal + 1].v0, t.var[kVarNormal + 2].v0));
          nl = hn::Set(d, c.n_dot_l);
          nh = Dot(V3{hn::Xor(n.x, sign), hn::Xor(n.y, sign), hn::Xor(n.z, sign)}, h);
          sa = hn::Set(d, c.sqrt_a);
          unit = hn::FirstN(d, c.unit_a ? hn::Lanes(d) : 0);
        } else {
          V3 n = {var(kVarNormal), var(kVarNormal + 1), var(kVarNormal + 2)};
          n = {hn::Xor(n.x, sign), hn::Xor(n.y, sign), hn::Xor(n.z, sign)};
          const VF a = Dot(n, n);
          unit = hn::And(hn::Lt(hn::Zero(d), a), hn::Lt(a, hn::Inf(d)));
          nl = Dot(n, l);
          nh = Dot(n, h);
          sa = hn::Sqrt(a);
        }
        BlinnTerms(d, nl, nh, sa, sb, unit, ndotl, x);
      } else {
        V3 nrm = unit_normal();
        nrm = {hn::Xor(nrm.x, sign), hn::Xor(nrm.y, sign), hn::Xor(nrm.z, sign)};
        ndotl = Dot(nrm, l);
        V3 v;
        if constexpr (kEyeAtInfinity) {
          v = l;
        } else {
          v = pre.v;
        }
        const VF two_ndotl = hn::Mul(hn::Set(d, 2.0f), ndotl);
        const V3 r = {hn::Sub(hn::Mul(two_ndotl, nrm.x), l.x),
                      hn::Sub(hn::Mul(two_ndotl, nrm.y), l.y),
                      hn::Sub(hn::Mul(two_ndotl, nrm.z), l.z)};
        x = MaxZero(d, Dot(r, v));
        const VF x2 = hn::Mul(x, x), x4 = hn::Mul(x2, x2);
        x = hn::Mul(x4, x4);
      }
      return LitPixel(d, c, rgb, ndotl, x);
    }
    const SrgbTables& srgb = *c.srgb;
    return EncodeRgb(d, srgb, c.srgb_gather, rgb.x, rgb.y, rgb.z);
  }
}

// The shading of one vector, for the job loops below.
template <BatchKind kKind, bool kPerspective, bool kEyeAtInfinity>
struct Shader {
  static constexpr bool kTwoPass = kHasViewDir<kKind, kEyeAtInfinity>;
  const BatchContext* c;
  HWY_INLINE PreV prepare(DF d, VF dx, VF dy, const VF* w = nullptr) const {
    return Prepare<kKind, kPerspective, kEyeAtInfinity>(d, *c, dx, dy, w);
  }
  template <class Tex>
  HWY_INLINE VI operator()(DF d, VF dx, VF dy, const Tex& tex, const PreV& pre) const {
    return ShadeVector<kKind, kPerspective, kEyeAtInfinity>(d, *c, dx, dy, tex, pre);
  }
  template <class Tex>
  HWY_INLINE VI operator()(DF d, VF dx, VF dy, const Tex& tex, const VF* w = nullptr) const {
    return (*this)(d, dx, dy, tex, prepare(d, dx, dy, w));
  }
};

// shade_batch: whole vectors, then the tail padded with offset 0 (and
// multiplier 0) in stack arrays. kTex: load the base-colour multipliers.
template <bool kTex, class Shade>
HWY_INLINE void RunJob(const ListJob& job, const Shade& shade) {
  const DF d;
  const DU du;
  const float* HWY_RESTRICT dx = job.dx;
  const float* HWY_RESTRICT dy = job.dy;
  const float* HWY_RESTRICT tr = job.tex_r;
  const float* HWY_RESTRICT tg = job.tex_g;
  const float* HWY_RESTRICT tb = job.tex_b;
  // The fragments' w where the caller has them (textured lists only).
  const float* HWY_RESTRICT tw = kTex ? job.w : nullptr;
  uint32_t* HWY_RESTRICT rgba = job.rgba;
  const size_t n = job.n;
  const size_t lanes = hn::Lanes(d);
  size_t i = 0;
  if constexpr (Shade::kTwoPass) {
    // In two passes over up to 64 fragments: Prepare's stage of all
    // (whose divider operations then overlap from one vector to the
    // next), then the rest. In one pass each vector's chain through the
    // divider (a division and square roots, each waiting on the one
    // before) held back the next vector's. Same operations, same bits.
    // (The tail below, in one pass: taking it along by masked loads
    // measured no faster on the engine's short lists.)
    PreArrays pre;
    while (i + lanes <= n) {
      const size_t count = std::min<size_t>(64, (n - i) / lanes * lanes);
      for (size_t k = 0; k < count; k += lanes) {
        const VF w = tw ? hn::LoadU(d, tw + i + k) : hn::Zero(d);
        pre.store(d, shade.prepare(d, hn::LoadU(d, dx + i + k), hn::LoadU(d, dy + i + k), tw ? &w : nullptr), k);
      }
      for (size_t k = 0; k < count; k += lanes) {
        const size_t at = i + k;
        VI px;
        if constexpr (kTex) {
          px = shade(d, hn::LoadU(d, dx + at), hn::LoadU(d, dy + at),
                     TexV{hn::LoadU(d, tr + at), hn::LoadU(d, tg + at), hn::LoadU(d, tb + at)}, pre.load(d, k));
        } else {
          px = shade(d, hn::LoadU(d, dx + at), hn::LoadU(d, dy + at), NoTex{}, pre.load(d, k));
        }
        hn::StoreU(hn::BitCast(du, px), du, rgba + at);
      }
      i += count;
    }
  }
  for (; i + lanes <= n; i += lanes) {
    VI px;
    if constexpr (kTex) {
      const VF w = tw ? hn::LoadU(d, tw + i) : hn::Zero(d);
      px = shade(d, hn::LoadU(d, dx + i), hn::LoadU(d, dy + i),
                 TexV{hn::LoadU(d, tr + i), hn::LoadU(d, tg + i), hn::LoadU(d, tb + i)}, tw ? &w : nullptr);
    } else {
      px = shade(d, hn::LoadU(d, dx + i), hn::LoadU(d, dy + i), NoTex{});
    }
    hn::StoreU(hn::BitCast(du, px), du, rgba + i);
  }
  if (i < n) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
    // Masked loads and stores, which touch only the tail's lanes (the
    // others load as 0, the padding of the copies below): a short list was
    // paying more for the copies through the stack (memcpy calls of a
    // variable size) than for its shading.
    const auto m = hn::FirstN(d, n - i);
    VI px;
    if constexpr (kTex) {
      const VF w = tw ? hn::MaskedLoad(m, d, tw + i) : hn::Zero(d);
      px = shade(d, hn::MaskedLoad(m, d, dx + i), hn::MaskedLoad(m, d, dy + i),
                 TexV{hn::MaskedLoad(m, d, tr + i), hn::MaskedLoad(m, d, tg + i), hn::MaskedLoad(m, d, tb + i)},
                 tw ? &w : nullptr);
    } else {
      px = shade(d, hn::MaskedLoad(m, d, dx + i), hn::MaskedLoad(m, d, dy + i), NoTex{});
    }
    hn::BlendedStore(hn::BitCast(du, px), hn::RebindMask(du, m), du, rgba + i);
#else
    constexpr size_t kMax = hn::MaxLanes(DF());
    HWY_ALIGN float tx[kMax] = {};
    HWY_ALIGN float ty[kMax] = {};
    HWY_ALIGN uint32_t out[kMax];
    const size_t rest = n - i;
    std::memcpy(tx, dx + i, rest * sizeof(float));
    std::memcpy(ty, dy + i, rest * sizeof(float));
    VI px;
    if constexpr (kTex) {
      HWY_ALIGN float mr[kMax] = {};
      HWY_ALIGN float mg[kMax] = {};
      HWY_ALIGN float mb[kMax] = {};
      std::memcpy(mr, tr + i, rest * sizeof(float));
      std::memcpy(mg, tg + i, rest * sizeof(float));
      std::memcpy(mb, tb + i, rest * sizeof(float));
      HWY_ALIGN float mw[kMax] = {};
      if (tw) std::memcpy(mw, tw + i, rest * sizeof(float));
      const VF w = hn::Load(d, mw);
      px = shade(d, hn::Load(d, tx), hn::Load(d, ty),
                 TexV{hn::Load(d, mr), hn::Load(d, mg), hn::Load(d, mb)}, tw ? &w : nullptr);
    } else {
      px = shade(d, hn::Load(d, tx), hn::Load(d, ty), NoTex{});
    }
    hn::Store(hn::BitCast(du, px), du, out);
    std::memcpy(rgba + i, out, rest * sizeof(uint32_t));
#endif
  }
}

#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
#define CATMULL_SHADE_BLOCK_SEGMENTS 1
// Stores the pixels of `bits` (bit k: lane k) of a row segment of
// Lanes(ds) <= 8 pixels at dst: a whole-vector store when all are set,
// else a masked store where the target has a real one (it writes only the
// masked lanes), else pixel by pixel.
template <class DS>
HWY_INLINE void StoreSegment(DS ds, hn::Vec<DS> px, uint32_t bits, uint8_t* HWY_RESTRICT dst) {
  constexpr size_t kLanes = hn::MaxLanes(DS());
  static_assert(kLanes <= 8, "a segment lies in one row");
  if (bits == (1u << kLanes) - 1) {
    const hn::Repartition<uint8_t, DS> d8;  // no alignment needed
    hn::StoreU(hn::BitCast(d8, px), d8, dst);
    return;
  }
  if (bits == 0) return;
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
  // vpmaskmovd / vmovdqu32 with a mask: unaligned, writes nothing else.
  const uint8_t mask_bytes[8] = {uint8_t(bits)};
  hn::BlendedStore(px, hn::LoadMaskBits(ds, mask_bytes), ds, reinterpret_cast<uint32_t*>(dst));
#else
  HWY_ALIGN uint32_t out[kLanes];
  hn::Store(px, ds, out);
  for (uint32_t m = bits; m; m &= m - 1) {
    const int k = std::countr_zero(m);
    std::memcpy(dst + 4 * k, out + k, 4);
  }
#endif
}
#else
#define CATMULL_SHADE_BLOCK_SEGMENTS 0
#endif

// shade_block: the vectors of Lanes(d) pixels in block order (p = 8 row +
// column) that hold a pixel of the mask, offsets from integer iotas.
template <bool kTex, class Shade>
HWY_INLINE void RunJob(const BlockJob& job, const Shade& shade) {
  static_assert(!kTex, "shade_block has no base-colour multipliers");
  const DF d;
  const DI di;
  const DU du;
  constexpr size_t kMax = hn::MaxLanes(DF());
  const size_t lanes = hn::Lanes(d);
  const uint64_t mask = job.mask;
  const size_t stride = job.stride;
  uint8_t* HWY_RESTRICT color = job.color;
  // The offsets of lane k as pixel p = k (column k & 7, row k >> 3; beyond
  // row 7 on a target wider than the block: finite, never stored), i.e.
  // offset_x/offset_y: float(fx + 256 column) * (1 / 256), exactly. Vector
  // v (pixels v .. v + lanes - 1) adds v & 7 columns (lanes < 8) and v >> 3
  // rows: the sum of two multiples of 1/256 below 2^16 in magnitude, also
  // exact, so it is the offset of the pixel itself.
  const VI iota = hn::Iota(di, 0);
  const VF scale = hn::Set(d, 1.0f / 256.0f);
  const VF dx0 = hn::Mul(
      hn::ConvertTo(d, hn::Add(hn::Set(di, job.fx), hn::ShiftLeft<8>(hn::And(iota, hn::Set(di, 7))))),
      scale);
  const VF dy0 =
      hn::Mul(hn::ConvertTo(d, hn::Add(hn::Set(di, job.fy), hn::ShiftLeft<8>(hn::ShiftRight<3>(iota)))),
              scale);
  const uint64_t vector_bits = lanes >= 64 ? ~uint64_t{0} : (uint64_t{1} << lanes) - 1;
  const auto offsets = [&](size_t v, VF& dx, VF& dy) {
    dx = (v & 7) == 0 ? dx0 : hn::Add(dx0, hn::Set(d, float(v & 7)));
    dy = v < 8 ? dy0 : hn::Add(dy0, hn::Set(d, float(v >> 3)));
  };
  // The lit kernels' first stage as a pass over the block's vectors first,
  // as in the lists' RunJob.
  [[maybe_unused]] std::conditional_t<Shade::kTwoPass, PreArrays, char> pre;
  if constexpr (Shade::kTwoPass) {
    for (size_t v = 0; v < 64; v += lanes) {
      if (((mask >> v) & vector_bits) == 0) continue;
      VF dx, dy;
      offsets(v, dx, dy);
      pre.store(d, shade.prepare(d, dx, dy), v);
    }
  }
  for (size_t v = 0; v < 64; v += lanes) {
    const uint64_t bits = (mask >> v) & vector_bits;
    if (bits == 0) continue;
    VF dx, dy;
    offsets(v, dx, dy);
    VI shaded;
    if constexpr (Shade::kTwoPass) {
      shaded = shade(d, dx, dy, NoTex{}, pre.load(d, v));
    } else {
      shaded = shade(d, dx, dy, NoTex{});
    }
    const auto px = hn::BitCast(du, shaded);
    uint8_t* HWY_RESTRICT dst = color + (v / 8) * stride + 4 * (v % 8);
#if CATMULL_SHADE_BLOCK_SEGMENTS
    if constexpr (kMax <= 8) {  // one row or part of one
      StoreSegment(du, px, uint32_t(bits), dst);
    } else if constexpr (kMax == 16) {  // two rows
      const hn::Half<DU> dh;
      StoreSegment(dh, hn::LowerHalf(dh, px), uint32_t(bits) & 0xFF, dst);
      StoreSegment(dh, hn::UpperHalf(dh, px), uint32_t(bits >> 8), dst + stride);
    } else
#endif
    {
      // Any other width: through a stack copy, row by row.
      HWY_ALIGN uint32_t out[kMax];
      hn::Store(px, du, out);
      for (size_t k = 0; k < lanes && v + k < 64; k += 8) {
        const uint32_t row_bits = uint32_t(bits >> k) & 0xFF;
        uint8_t* HWY_RESTRICT row_dst = dst + (k / 8) * stride;
        if (row_bits == 0xFF) {
          std::memcpy(row_dst, out + k, 32);
        } else {
          for (uint32_t m = row_bits; m; m &= m - 1) {
            const int q = std::countr_zero(m);
            std::memcpy(row_dst + 4 * q, out + k + q, 4);
          }
        }
      }
    }
  }
}

template <BatchKind kKind, bool kPerspective, bool kEyeAtInfinity, bool kTex, class Job>
HWY_NOINLINE void ShadeLoop(const BatchContext& c, const Job& job) {
  RunJob<kTex>(job, Shader<kKind, kPerspective, kEyeAtInfinity>{&c});
}

template <BatchKind kKind, bool kTex, class Job>
void ShadeKind(const BatchContext& c, bool perspective, bool eye_at_infinity, const Job& job) {
  if (perspective) {
    if (eye_at_infinity) {
      ShadeLoop<kKind, true, true, kTex>(c, job);
    } else {
      ShadeLoop<kKind, true, false, kTex>(c, job);
    }
  } else {
    if (eye_at_infinity) {
      ShadeLoop<kKind, false, true, kTex>(c, job);
    } else {
      ShadeLoop<kKind, false, false, kTex>(c, job);
    }
  }
}

// kUnlit, kGouraud, kBlinn, kPhong, kNormal. kTex: multiply the base colour
// (kNormal has none: its loops are the untextured ones).
template <bool kTex, class Job>
void ShadeMode(const BatchContext& c, Shading mode, bool perspective, bool eye_at_infinity,
               const Job& job) {
  switch (mode) {
    case Shading::kBlinn:
      ShadeKind<BatchKind::kBlinn, kTex>(c, perspective, eye_at_infinity, job);
      break;
    case Shading::kPhong:
      ShadeKind<BatchKind::kPhong, kTex>(c, perspective, eye_at_infinity, job);
      break;
    case Shading::kNormal:  // no lighting: the eye does not matter; no base colour
      ShadeKind<BatchKind::kNormal, false>(c, perspective, true, job);
      break;
    default:  // kUnlit, kGouraud: the colour varyings
      ShadeKind<BatchKind::kColor, kTex>(c, perspective, true, job);
      break;
  }
}

// The lanes m of p, the others 0; p need not be aligned. Where the target
// has no masked load (SSE4 and below: Highway's MaskedLoad is an aligned
// whole-vector load there) a whole vector is read: the lists shade_owners
// reads are padded (OwnersJob).
template <class D, class M, typename T>
HWY_INLINE hn::Vec<D> LoadLanesU(M m, D d, const T* HWY_RESTRICT p) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
  return hn::MaskedLoad(m, d, p);
#else
  return hn::IfThenElseZero(m, hn::LoadU(d, p));
#endif
}

// shade_owners: the Blinn kernel (perspective, finite eye) with each lane's
// triangle values from the table's columns, by a permutation of the Lanes
// columns from the vector's first lane's triangle (the list's triangles
// are consecutive, so a vector's lie within them). The operations are
// ShadeVector's for kBlinn, lane by lane: a constant normal or colour
// goes through the same formulas (its plane is (value, 0, 0), read as it
// is), and the constant normal's n.l, sqrt(n.n) and unit test, which
// make_context works out once in scalar, are the same operations in the
// same order on the same values. Two passes over up to 64 fragments, as
// RunJob's list loop. kTex: the base colour multiplied by job.tex_r,
// tex_g, tex_b (as ShadeVector does with a TexV), and w read from job.w
// where it is given.
template <bool kTex>
HWY_INLINE void ShadeOwnersLoop(const BatchContext& c, const OwnersJob& job) {
  const DF d;
  const DI di;
  const DU du;
  const size_t lanes = hn::Lanes(d);
  const OwnerTable& tab = *job.table;
  const VF one = hn::Set(d, 1.0f);
  const V3 l = Broadcast(d, c.light_dir);
  // The lanes of vector i: their offsets, their columns' permutation (lanes
  // past n: column 0 and offsets 0, never stored).
  struct Lanes {
    VF dx, dy;
    size_t first;  // the first lane's triangle
    decltype(hn::IndicesFromVec(d, hn::Zero(di))) idx;
    size_t count;
  };
  auto lanes_at = [&](size_t i) {
    const size_t count = std::min(lanes, job.n - i);
    const auto m = hn::FirstN(d, count);
    const int32_t first = job.owner[i];
    const VI own = hn::IfThenElseZero(hn::RebindMask(di, m),
                                      hn::Sub(LoadLanesU(hn::RebindMask(di, m), di, job.owner + i),
                                              hn::Set(di, first)));
    return Lanes{LoadLanesU(m, d, job.dx + i), LoadLanesU(m, d, job.dy + i), size_t(first),
                 hn::IndicesFromVec(d, own), count};
  };
  auto row = [&](const Lanes& ln, int r) { return hn::TableLookupLanes(hn::LoadU(d, tab.v[r] + ln.first), ln.idx); };
  auto plane_at = [&](const Lanes& ln, int r) {  // Plane::at of the plane at rows r .. r + 2
    return hn::Add(hn::Add(row(ln, r), hn::Mul(row(ln, r + 1), ln.dx)), hn::Mul(row(ln, r + 2), ln.dy));
  };
  PreArrays pre;
  for (size_t i = 0; i < job.n;) {
    const size_t group = std::min<size_t>(64, (job.n - i + lanes - 1) / lanes * lanes);
    // Pass 1: w, H and sqrt(b) (Prepare's Blinn stage).
    for (size_t k = 0; k < group && i + k < job.n; k += lanes) {
      const Lanes ln = lanes_at(i + k);
      PreV pv;
      if (kTex && job.w) {
        pv.w = LoadLanesU(hn::FirstN(d, ln.count), d, job.w + i + k);
      } else {
        pv.w = hn::Div(one, plane_at(ln, 0));
      }
      BlinnHalf(d, c, V3{hn::Mul(plane_at(ln, 3), pv.w), hn::Mul(plane_at(ln, 6), pv.w), hn::Mul(plane_at(ln, 9), pv.w)},
                pv);
      pre.store(d, pv, k);
    }
    // Pass 2: the normal, the colour, the light and the encode.
    for (size_t k = 0; k < group && i + k < job.n; k += lanes) {
      const Lanes ln = lanes_at(i + k);
      const PreV pv = pre.load(d, k);
      const VF w = pv.w;
      const VI fli = hn::BitCast(di, hn::TableLookupLanes(hn::BitCast(d, hn::LoadU(di, tab.flags + ln.first)), ln.idx));
      const auto const_n = hn::RebindMask(d, hn::Ne(hn::And(fli, hn::Set(di, 1)), hn::Zero(di)));
      const auto const_c = hn::RebindMask(d, hn::Ne(hn::And(fli, hn::Set(di, 2)), hn::Zero(di)));
      const VF sign = hn::BitCast(d, hn::IfThenElseZero(hn::Ne(hn::And(fli, hn::Set(di, 4)), hn::Zero(di)),
                                                        hn::Set(di, int32_t(0x80000000u))));
      // A constant's value, else the interpolated one; where every lane's
      // is constant (a material colour, a flat face: most vectors), the
      // value alone, without the planes.
      auto attr3 = [&](const auto& cst, int r) {
        if (hn::AllTrue(d, cst)) return V3{row(ln, r), row(ln, r + 3), row(ln, r + 6)};
        auto one_attr = [&](int q) { return hn::IfThenElse(cst, row(ln, q), hn::Mul(plane_at(ln, q), w)); };
        return V3{one_attr(r), one_attr(r + 3), one_attr(r + 6)};
      };
      V3 rgb = attr3(const_c, 21);
      if constexpr (kTex) {
        const auto m = hn::FirstN(d, ln.count);
        const size_t at = i + k;
        rgb = {hn::Mul(rgb.x, LoadLanesU(m, d, job.tex_r + at)), hn::Mul(rgb.y, LoadLanesU(m, d, job.tex_g + at)),
               hn::Mul(rgb.z, LoadLanesU(m, d, job.tex_b + at))};
      }
      V3 n = attr3(const_n, 12);
      n = {hn::Xor(n.x, sign), hn::Xor(n.y, sign), hn::Xor(n.z, sign)};
      const VF a = Dot(n, n);
      const auto unit = hn::And(hn::Lt(hn::Zero(d), a), hn::Lt(a, hn::Inf(d)));
      const VF nl = Dot(n, l);
      const VF nh = Dot(n, pv.v);
      VF ndotl, x;
      BlinnTerms(d, nl, nh, hn::Sqrt(a), pv.sb, unit, ndotl, x);
      const VI px = LitPixel(d, c, rgb, ndotl, x);
      hn::BlendedStore(hn::BitCast(du, px), hn::FirstN(du, ln.count), du, job.rgba + i + k);
    }
    i += group;
  }
}

void ShadeOwnersTarget(const BatchContext& c, const OwnersJob& job) {
  if (job.tex_r) {
    ShadeOwnersLoop<true>(c, job);
  } else {
    ShadeOwnersLoop<false>(c, job);
  }
}

// The per-target entry points.
void ShadeBatchTarget(const BatchContext& c, Shading mode, bool perspective, bool eye_at_infinity,
                      const ListJob& job) {
  if (job.tex_r) {
    ShadeMode<true>(c, mode, perspective, eye_at_infinity, job);
  } else {
    ShadeMode<false>(c, mode, perspective, eye_at_infinity, job);
  }
}
void ShadeBlockTarget(const BatchContext& c, Shading mode, bool perspective, bool eye_at_infinity,
                      const BlockJob& job) {
  ShadeMode<false>(c, mode, perspective, eye_at_infinity, job);
}

#undef CATMULL_SHADE_BLOCK_SEGMENTS

}  // namespace catmull::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(ShadeBatchTarget);
HWY_EXPORT(ShadeBlockTarget);
HWY_EXPORT(ShadeOwnersTarget);

namespace {

uint32_t float_bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

SrgbTables make_srgb_tables() {
  SrgbTables t;
  t.threshold = srgb8_thresholds();
  const uint8_t* bucket = srgb8_buckets();
  for (int b = 0; b <= 4096; ++b) t.bucket[b] = bucket[b];
  for (int b = 0; b < 4096; ++b) t.steps = std::max(t.steps, t.bucket[b + 1] - t.bucket[b]);

  // The one-gather table, valid if the thresholds increase and no bucket
  // holds two of them (strictly inside: one exactly at a bucket's start is
  // counted at that start).
  bool ok = true;
  for (int k = 0; k + 1 < 255; ++k) ok = ok && t.threshold[k] < t.threshold[k + 1];
  ok = ok && t.threshold[0] > 0.0f && t.threshold[254] < 1.0f;
  const uint32_t size = 1u << SrgbTables::kShift;
  t.first = int32_t(float_bits(t.threshold[0]) >> SrgbTables::kShift) - 1;  // no threshold in it
  const int32_t last = int32_t(float_bits(1.0f) >> SrgbTables::kShift);
  ok = ok && last - t.first + 1 <= SrgbTables::kMaxEntries;
  int k = 0;  // thresholds with bits <= the current bucket's start
  for (int32_t j = t.first; ok && j <= last; ++j) {
    const uint32_t start = uint32_t(j) << SrgbTables::kShift;
    while (k < 255 && float_bits(t.threshold[k]) <= start) ++k;
    uint32_t offset = size;
    if (k < 255 && float_bits(t.threshold[k]) < start + size) {
      offset = float_bits(t.threshold[k]) - start;  // 1 .. size - 1
      ok = !(k + 1 < 255 && float_bits(t.threshold[k + 1]) < start + size);
    }
    t.entry[j - t.first] = int32_t(uint32_t(k) | (offset - 1) << 8);
  }
  t.one_gather = ok;
  return t;
}

const SrgbTables& srgb_tables() {
  static const SrgbTables tables = make_srgb_tables();
  return tables;
}

// set_srgb_gathers_for_test's choice: -1 auto (fast_gathers), 0, 1.
std::atomic<int> srgb_gather_mode{-1};

bool srgb_gathers() {
  const int mode = srgb_gather_mode.load(std::memory_order_relaxed);
  return mode < 0 ? fast_gathers() : mode != 0;
}

// The batches that are one colour: the built-in modes without varyings
// (kFlat, and those shade_fragment paints black), and kUnlit / kGouraud of a
// triangle whose colour is constant (SetupTriangle::constant_color) with no
// texture multiplier.
bool constant_colour(const ShadeBatch& b, const Lighting& lighting, uint32_t& px) {
  const SetupTriangle& t = *b.tri;
  float var[kNumVaryings] = {};
  glm::vec4 base(0.0f);
  if (b.mode == Shading::kUnlit || b.mode == Shading::kGouraud) {
    if (!t.constant_color || b.tex_r) return false;
    base = glm::vec4(t.var[kVarColor].v0, t.var[kVarColor + 1].v0, t.var[kVarColor + 2].v0, t.var[kVarColor + 3].v0);
  } else if (b.mode == Shading::kBlinn || b.mode == Shading::kPhong || b.mode == Shading::kNormal) {
    return false;
  }
  uint8_t out[4];
  shade_fragment(b.mode, var, base, t.back_facing, t.flat_color, lighting, out);
  std::memcpy(&px, out, 4);
  return true;
}

// constant_colour, once per ShadeBatch (ShadeBatch::constant_state).
bool cached_constant_colour(const ShadeBatch& b, const Lighting& lighting, uint32_t& px) {
  if (b.constant_state == 0) b.constant_state = constant_colour(b, lighting, b.constant_px) ? 1 : 2;
  px = b.constant_px;
  return b.constant_state == 1;
}

// The per-batch values, only those `mode` reads (a detailed model's
// batches are a few fragments each: their square roots and divisions are
// not made for nothing).
// What a batch context holds of the frame alone (the lighting, the sRGB
// encode); its triangle's fields empty (make_context fills them).
BatchContext lighting_context(const Lighting& lighting, Shading mode) {
  BatchContext c;
  c.tri = nullptr;
  c.light_dir = lighting.light_dir;
  c.eye = lighting.eye;
  c.half_inf = glm::vec3(0.0f);
  c.sqrt_b_inf = 1.0f;
  if (mode == Shading::kBlinn && lighting.eye_at_infinity) {
    const HalfVector inf = blinn_half(lighting.light_dir, lighting.light_dir);  // the same for all
    c.half_inf = inf.h;
    c.sqrt_b_inf = inf.sqrt_b;
  }
  c.normal_sign = 0.0f;
  c.unit_normal = glm::vec3(0.0f);
  c.n_dot_l = c.sqrt_a = 0.0f;
  c.unit_a = false;
  c.srgb = &srgb_tables();
  c.srgb_gather = srgb_gathers();
  return c;
}

BatchContext make_context(const SetupTriangle& t, const Lighting& lighting, Shading mode) {
  BatchContext c = lighting_context(lighting, mode);
  c.tri = &t;
  c.normal_sign = t.back_facing ? -0.0f : 0.0f;
  if (t.constant_normal) {
    const glm::vec3 raw(t.var[kVarNormal].v0, t.var[kVarNormal + 1].v0, t.var[kVarNormal + 2].v0);
    if (mode == Shading::kBlinn) {
      // (As blinn_phong computes them per sample from the flipped normal.)
      const glm::vec3 n = t.back_facing ? -raw : raw;
      const float a = glm::dot(n, n);
      c.n_dot_l = glm::dot(n, lighting.light_dir);
      c.sqrt_a = std::sqrt(a);
      c.unit_a = a > 0.0f && a < INFINITY;
    } else {
      c.unit_normal = safe_normalize(raw);
    }
  }
  return c;
}

const Lighting& lighting_of(const ShadeBatch& b) {
  static const Lighting kNoLighting;  // for a caller that leaves it null in an unlit mode
  return b.lighting ? *b.lighting : kNoLighting;
}

}  // namespace

void set_srgb_gathers_for_test(int mode) { srgb_gather_mode.store(mode < 0 ? -1 : mode != 0 ? 1 : 0); }

void shade_batch(const ShadeBatch& b, const float* dx, const float* dy, int n, uint32_t* rgba) {
  if (n <= 0) return;
  const Lighting& lighting = lighting_of(b);
  uint32_t px;
  if (cached_constant_colour(b, lighting, px)) {
    for (int i = 0; i < n; ++i) rgba[i] = px;
    return;
  }
  const BatchContext c = make_context(*b.tri, lighting, b.mode);
  HWY_DYNAMIC_DISPATCH(ShadeBatchTarget)
  (c, b.mode, b.perspective, lighting.eye_at_infinity,
   ListJob{dx, dy, size_t(n), rgba, b.tex_r, b.tex_g, b.tex_b, b.tex_r ? b.tex_w : nullptr});
}

bool shade_owners_serves(const ShadeBatch& b) {
  return b.mode == Shading::kBlinn && b.perspective && !lighting_of(b).eye_at_infinity;
}

int add_owner(OwnerTable& table, const SetupTriangle& t) {
  const int k = table.count++;
  auto put = [&](int r, const Plane& p) {
    table.v[r][k] = p.v0;
    table.v[r + 1][k] = p.dvdx;
    table.v[r + 2][k] = p.dvdy;
  };
  put(0, t.inv_w);
  for (int i = 0; i < 3; ++i) {
    put(3 + 3 * i, t.var[kVarPosition + i]);
    put(12 + 3 * i, t.var[kVarNormal + i]);
    put(21 + 3 * i, t.var[kVarColor + i]);
  }
  table.flags[k] = (t.constant_normal ? 1 : 0) | (t.constant_color ? 2 : 0) | (t.back_facing ? 4 : 0);
  return k;
}

void shade_owners(const ShadeBatch& b, const OwnerTable& table, const int32_t* owner, const float* dx,
                  const float* dy, int n, uint32_t* rgba) {
  if (n <= 0) return;
  const BatchContext c = lighting_context(lighting_of(b), b.mode);
  OwnersJob job{&table, owner, dx, dy, size_t(n), rgba};
  if (b.tex_r) {
    job.tex_r = b.tex_r;
    job.tex_g = b.tex_g;
    job.tex_b = b.tex_b;
    job.w = b.tex_w;
  }
  HWY_DYNAMIC_DISPATCH(ShadeOwnersTarget)(c, job);
}

void shade_block(const ShadeBatch& b, int32_t fx, int32_t fy, uint64_t mask, uint8_t* color,
                 size_t stride_bytes) {
  if (mask == 0) return;
  const Lighting& lighting = lighting_of(b);
  uint32_t px;
  if (cached_constant_colour(b, lighting, px)) {
    uint32_t row_px[8];
    for (uint32_t& q : row_px) q = px;
    for (int row = 0; row < 8; ++row) {
      const uint32_t bits = uint32_t(mask >> (8 * row)) & 0xFF;
      uint8_t* dst = color + size_t(row) * stride_bytes;
      if (bits == 0xFF) {
        std::memcpy(dst, row_px, sizeof(row_px));
      } else {
        for (uint32_t m = bits; m; m &= m - 1) std::memcpy(dst + 4 * std::countr_zero(m), &px, 4);
      }
    }
    return;
  }
  const BatchContext c = make_context(*b.tri, lighting, b.mode);
  HWY_DYNAMIC_DISPATCH(ShadeBlockTarget)
  (c, b.mode, b.perspective, lighting.eye_at_infinity,
   BlockJob{fx, fy, mask, color, stride_bytes});
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
