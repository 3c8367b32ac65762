// The largest of an array of 32-bit unsigned integers, in SIMD (Google
// Highway, runtime dispatch): scene validation's index scan, every frame.
#pragma once

#include <cstddef>
#include <cstdint>

namespace catmull::detail {

// max(p[0], ..., p[n - 1]), 0 for n == 0. p needs no alignment.
uint32_t largest_u32(const uint32_t* p, size_t n);

}  // namespace catmull::detail
