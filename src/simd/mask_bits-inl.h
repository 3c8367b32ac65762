// Highway helpers shared by the kernels, included by each kernel file once
// per SIMD target (after hwy/highway.h, inside foreach_target's loop; the
// guard below toggles with HWY_TARGET_TOGGLE as Highway's own -inl headers do).
#if defined(CATMULL_SIMD_MASK_BITS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef CATMULL_SIMD_MASK_BITS_INL_H_
#undef CATMULL_SIMD_MASK_BITS_INL_H_
#else
#define CATMULL_SIMD_MASK_BITS_INL_H_
#endif

#include <array>
#include <cstdint>
#include <cstring>

#include <hwy/highway.h>

#ifndef CATMULL_SIMD_COMPRESS_TABLES_
#define CATMULL_SIMD_COMPRESS_TABLES_
namespace catmull::detail {
// For compress_bits: entry b lists, first, the lanes whose bit is set in b.
// 8 lanes: one nibble a lane, lane k's index in bits 4k..4k+3.
inline constexpr std::array<uint32_t, 256> kCompressNibbles8 = [] {
  std::array<uint32_t, 256> t{};
  for (uint32_t b = 0; b < 256; ++b) {
    uint32_t packed = 0, k = 0;
    for (uint32_t i = 0; i < 8; ++i) {
      if (b & (1u << i)) packed |= i << (4 * k++);
    }
    t[b] = packed;
  }
  return t;
}();
// 4 lanes: the four int32 indices.
struct CompressIndices4 {
  alignas(16) int32_t lane[16][4];
};
inline constexpr CompressIndices4 kCompressIndices4 = [] {
  CompressIndices4 t{};
  for (int b = 0; b < 16; ++b) {
    int k = 0;
    for (int i = 0; i < 4; ++i) {
      if (b & (1 << i)) t.lane[b][k++] = i;
    }
  }
  return t;
}();
}  // namespace catmull::detail
#endif  // CATMULL_SIMD_COMPRESS_TABLES_

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {

// Bit i set where lane i of mask m is true (at most 64 lanes).
template <class D, class M>
HWY_INLINE uint64_t mask_bits(D d, M m) {
  namespace hn = hwy::HWY_NAMESPACE;
#if HWY_TARGET <= HWY_AVX3
  // An AVX-512 mask is its bits already (a k register): one move, where
  // GCC 12 makes of the bytes below a partial-register merge, a shift and
  // an and per call (1.7% of the engine's and the built-in scene's frames).
  const uint64_t bits = uint64_t(m.raw);
#else
  uint8_t bytes[8] = {};
  hn::StoreMaskBits(d, m, bytes);
  uint64_t bits = 0;
  std::memcpy(&bits, bytes, sizeof(bits));
#endif
  return bits & ((hn::Lanes(d) >= 64) ? ~uint64_t{0} : ((uint64_t{1} << hn::Lanes(d)) - 1));
}

// hn::Compress(v, mask of `bits`) for the lanes the callers read: the
// lanes whose bit is set, in order, first; the lanes after them are
// unspecified (the callers store whole vectors and read only the first
// popcount(bits) lanes). Highway 1.0's AVX2 and SSE4 Compress declare their
// index table as a local constexpr array, which GCC 12 builds on the stack
// at every call (1 KiB of stores for 8 lanes: that was a third of the
// instructions of a textured frame on AVX2): these read static tables.
// AVX-512 has the instruction, one lane needs nothing.
template <class D>
HWY_INLINE hwy::HWY_NAMESPACE::Vec<D> compress_bits(D d, hwy::HWY_NAMESPACE::Vec<D> v, uint64_t bits) {
  namespace hn = hwy::HWY_NAMESPACE;
  static_assert(sizeof(hn::TFromD<D>) == 4, "32-bit lanes");
#if HWY_TARGET > HWY_AVX3 && HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
  const hn::RebindToSigned<D> di;
  constexpr size_t kMax = hn::MaxLanes(D());
  if constexpr (kMax == 8) {
    const hn::RebindToUnsigned<D> du;
    const auto shifts = hn::ShiftLeft<2>(hn::Iota(du, 0));  // 4 k
    const auto packed = hn::Set(du, kCompressNibbles8[size_t(bits & 0xFF)]);
    const auto idx = hn::BitCast(di, hn::And(hn::Shr(packed, shifts), hn::Set(du, 7)));
    return hn::TableLookupLanes(v, hn::IndicesFromVec(d, idx));
  } else if constexpr (kMax == 4) {
    const auto idx = hn::Load(di, kCompressIndices4.lane[bits & 0xF]);
    return hn::TableLookupLanes(v, hn::IndicesFromVec(d, idx));
  }
#endif
  uint8_t bytes[8];
  std::memcpy(bytes, &bits, sizeof(bytes));
  return hn::Compress(v, hn::LoadMaskBits(d, bytes));
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#endif  // CATMULL_SIMD_MASK_BITS_INL_H_
