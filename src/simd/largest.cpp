// largest_u32 (simd/largest.h). The library is compiled for baseline
// x86-64, whose SSE2 has no unsigned 32-bit max: the compiler's vector loop
// emulated one, 4 lanes at a time. Highway's targets have it (SSE4 on).
#include "simd/largest.h"

#include <algorithm>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "simd/largest.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace catmull::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

uint32_t LargestTarget(const uint32_t* p, size_t n) {
  const hn::ScalableTag<uint32_t> d;
  const size_t lanes = hn::Lanes(d);
  // Four accumulators: the maxima do not wait on each other.
  auto m0 = hn::Zero(d), m1 = hn::Zero(d), m2 = hn::Zero(d), m3 = hn::Zero(d);
  size_t i = 0;
  for (; i + 4 * lanes <= n; i += 4 * lanes) {
    m0 = hn::Max(m0, hn::LoadU(d, p + i));
    m1 = hn::Max(m1, hn::LoadU(d, p + i + lanes));
    m2 = hn::Max(m2, hn::LoadU(d, p + i + 2 * lanes));
    m3 = hn::Max(m3, hn::LoadU(d, p + i + 3 * lanes));
  }
  for (; i + lanes <= n; i += lanes) m0 = hn::Max(m0, hn::LoadU(d, p + i));
  uint32_t m = hn::GetLane(hn::MaxOfLanes(d, hn::Max(hn::Max(m0, m1), hn::Max(m2, m3))));
  for (; i < n; ++i) m = std::max(m, p[i]);
  return m;
}

}  // namespace catmull::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(LargestTarget);

uint32_t largest_u32(const uint32_t* p, size_t n) {
  return n == 0 ? 0u : HWY_DYNAMIC_DISPATCH(LargestTarget)(p, n);
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
