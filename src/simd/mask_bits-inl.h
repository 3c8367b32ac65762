// Highway helpers shared by the kernels, included by each kernel file once
// per SIMD target (after hwy/highway.h, inside foreach_target's loop; the
// guard below toggles with HWY_TARGET_TOGGLE as Highway's own -inl headers do).
#if defined(CATMULL_SIMD_MASK_BITS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef CATMULL_SIMD_MASK_BITS_INL_H_
#undef CATMULL_SIMD_MASK_BITS_INL_H_
#else
#define CATMULL_SIMD_MASK_BITS_INL_H_
#endif

#include <cstdint>
#include <cstring>

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {

// Bit i set where lane i of mask m is true (at most 64 lanes).
template <class D, class M>
HWY_INLINE uint64_t mask_bits(D d, M m) {
  namespace hn = hwy::HWY_NAMESPACE;
  uint8_t bytes[8] = {};
  hn::StoreMaskBits(d, m, bytes);
  uint64_t bits = 0;
  std::memcpy(&bits, bytes, sizeof(bits));
  return bits & ((hn::Lanes(d) >= 64) ? ~uint64_t{0} : ((uint64_t{1} << hn::Lanes(d)) - 1));
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#endif  // CATMULL_SIMD_MASK_BITS_INL_H_
