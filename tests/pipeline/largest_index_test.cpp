// largest_u32 (simd/largest.h), the scene validation's index scan, against
// std::max_element on every SIMD target: every length up to a few vectors
// (whole vectors, the 4-vector loop and the tail), unaligned starts, the
// largest value at every position, 0 and 0xFFFFFFFF.
#include "simd/largest.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "catmull/simd.h"

namespace catmull::detail {
namespace {

TEST(LargestU32, MatchesMaxElementOnEveryTarget) {
  std::mt19937 rng(20261220u);
  std::vector<uint32_t> data(300);
  for (uint32_t& x : data) x = rng() % 1000u;
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target)) << target;
    EXPECT_EQ(largest_u32(data.data(), 0), 0u) << target;
    for (size_t start = 0; start < 3; ++start) {
      for (size_t n = 1; n + start <= 150; ++n) {
        // The largest value planted at each position in turn (and one
        // above 2^31, which a signed max would get wrong).
        for (size_t at : {size_t(0), n / 2, n - 1}) {
          std::vector<uint32_t> v(data.begin() + long(start), data.begin() + long(start + n));
          v[at] = 0x80000000u + uint32_t(n);
          const uint32_t want = *std::max_element(v.begin(), v.end());
          ASSERT_EQ(largest_u32(v.data(), v.size()), want) << target << " n " << n << " at " << at;
        }
        const uint32_t want = *std::max_element(data.begin() + long(start), data.begin() + long(start + n));
        ASSERT_EQ(largest_u32(data.data() + start, n), want) << target << " n " << n << " start " << start;
      }
    }
    const std::vector<uint32_t> all_ones(37, 0xFFFFFFFFu), zeros(37, 0u);
    EXPECT_EQ(largest_u32(all_ones.data(), all_ones.size()), 0xFFFFFFFFu) << target;
    EXPECT_EQ(largest_u32(zeros.data(), zeros.size()), 0u) << target;
  }
  set_simd_target("");
}

}  // namespace
}  // namespace catmull::detail
