// block_points (a sparse block's samples appended to the shading list,
// compacted) against the scalar arithmetic it stands for, on every SIMD
// target: the offsets of offset_x / offset_y (rounding included) and the pixel index of each
// passing pixel, in bit order, for random block offsets, pixel bases and
// pass masks (fixed seed; empty, full, single-pixel, one-row, sparse and
// random masks).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "raster/block_kernels.h"

namespace catmull::detail {
namespace {

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(BlockPoints, EqualsTheScalarArithmeticOnEveryTarget) {
  std::mt19937 rng(20261218);
  struct Case {
    int32_t fx, fy, pixel0, stride;
    uint64_t pass;
  };
  std::vector<Case> cases;
  for (int i = 0; i < 2000; ++i) {
    Case c;
    // (Some beyond 2^24, where the conversion to float rounds.)
    const int32_t range = i % 4 == 3 ? (1 << 30) : 2000000;
    c.fx = int32_t(rng() % (2u * uint32_t(range))) - range;
    c.fy = int32_t(rng() % (2u * uint32_t(range))) - range;
    c.pixel0 = int32_t(rng() % 4096);
    c.stride = i % 2 ? 64 : int32_t(rng() % 1000) + 8;
    const uint64_t r = (uint64_t(rng()) << 32) | rng();
    switch (i % 6) {
      case 0: c.pass = ~uint64_t{0}; break;
      case 1: c.pass = uint64_t{1} << (rng() % 64); break;
      case 2: c.pass = uint64_t{0xFF} << (8 * (rng() % 8)); break;
      case 3: c.pass = r & (r >> 7); break;  // sparse
      case 4: c.pass = i % 12 == 4 ? 0 : r; break;
      default: c.pass = r; break;
    }
    cases.push_back(c);
  }
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      // Appended at `at` of lists with room for 64 more: what is before it
      // keeps its values.
      const int at = int(i % 3) * 61;
      float dx[256], dy[256];
      int32_t pixel[256];
      std::fill_n(dx, 256, -7.0f);
      std::fill_n(dy, 256, -7.0f);
      std::fill_n(pixel, 256, -7);
      const int n = block_points(c.fx, c.fy, c.pixel0, c.stride, c.pass, dx + at, dy + at, pixel + at);
      ASSERT_EQ(n, std::popcount(c.pass)) << target << " case " << i;
      for (int k = 0; k < at; ++k) {
        ASSERT_EQ(dx[k], -7.0f) << target << " case " << i;
        ASSERT_EQ(dy[k], -7.0f) << target << " case " << i;
        ASSERT_EQ(pixel[k], -7) << target << " case " << i;
      }
      int k = 0;
      for (uint64_t m = c.pass; m; m &= m - 1, ++k) {
        const int p = std::countr_zero(m);
        const int column = p % kBlockSize, row = p / kBlockSize;
        const float want_dx = float(c.fx + 256 * column) * (1.0f / 256.0f);
        const float want_dy = float(c.fy + 256 * row) * (1.0f / 256.0f);
        ASSERT_TRUE(same_bits(dx[at + k], want_dx)) << target << " case " << i << " entry " << k;
        ASSERT_TRUE(same_bits(dy[at + k], want_dy)) << target << " case " << i << " entry " << k;
        ASSERT_EQ(pixel[at + k], c.pixel0 + c.stride * row + column) << target << " case " << i << " entry " << k;
      }
    }
  }
  ASSERT_TRUE(set_simd_target(""));
}

// block_match finds exactly the entries equal to the value, on every target.
TEST(BlockMatch, FindsExactlyTheEqualEntriesOnEveryTarget) {
  std::mt19937 rng(20261221);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (int i = 0; i < 500; ++i) {
      alignas(64) uint32_t block[kBlockPixels];
      // Few distinct values (as a block's owners), some of them equal to
      // the one sought but in its other bits.
      const uint32_t value = uint32_t(rng());
      for (int p = 0; p < kBlockPixels; ++p) {
        const uint32_t r = rng() % 4;
        block[p] = r == 0 ? value : r == 1 ? value ^ (1u << (rng() % 32)) : uint32_t(rng() % 3);
      }
      if (i == 0) std::fill(std::begin(block), std::end(block), value);
      uint64_t want = 0;
      for (int p = 0; p < kBlockPixels; ++p)
        if (block[p] == value) want |= uint64_t{1} << p;
      ASSERT_EQ(block_match(block, value), want) << target << " case " << i;
    }
  }
  ASSERT_TRUE(set_simd_target(""));
}

// block_fill writes exactly the masked entries of a block, on every target.
TEST(BlockFill, WritesExactlyTheMaskedEntriesOnEveryTarget) {
  std::mt19937 rng(20261220);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (int i = 0; i < 500; ++i) {
      const uint64_t r = (uint64_t(rng()) << 32) | rng();
      const uint64_t mask = i == 0 ? 0 : i == 1 ? ~uint64_t{0} : i % 3 == 0 ? (r & (r >> 9)) : r;
      alignas(64) uint32_t block[kBlockPixels];
      for (int p = 0; p < kBlockPixels; ++p) block[p] = uint32_t(rng());
      uint32_t want[kBlockPixels];
      std::copy(std::begin(block), std::end(block), want);
      const uint32_t value = uint32_t(rng());
      for (int p = 0; p < kBlockPixels; ++p)
        if (mask >> p & 1) want[p] = value;
      block_fill(block, mask, value);
      for (int p = 0; p < kBlockPixels; ++p) ASSERT_EQ(block[p], want[p]) << target << " case " << i << " pixel " << p;
    }
  }
  ASSERT_TRUE(set_simd_target(""));
}

// Case i's mask for the row kernels' tests: empty, full, whole rows only
// (those of a random byte), sparse, random.
uint64_t row_test_mask(int i, std::mt19937& rng) {
  const uint64_t r = (uint64_t(rng()) << 32) | rng();
  uint64_t whole_rows = 0;
  for (int row = 0; row < kBlockSize; ++row)
    if (r >> row & 1) whole_rows |= uint64_t{0xFF} << (kBlockSize * row);
  return i == 0 ? 0 : i == 1 ? ~uint64_t{0} : i % 4 == 0 ? whole_rows : i % 4 == 1 ? (r & (r >> 9)) : r;
}

// block_fill_rows writes the value at exactly the mask's pixels of a block
// in a row-major image (the tile's id AOV), whole and partial rows, and
// nothing around them.
TEST(BlockFillRows, WritesExactlyTheMaskedPixelsOnEveryTarget) {
  std::mt19937 rng(20261221);
  constexpr size_t kStride = 19;  // rows of another width, unaligned
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (int i = 0; i < 500; ++i) {
      const uint64_t mask = row_test_mask(i, rng);
      uint32_t image[kStride * kBlockSize + 8];
      for (size_t p = 0; p < std::size(image); ++p) image[p] = uint32_t(rng());
      uint32_t want[std::size(image)];
      std::copy(std::begin(image), std::end(image), want);
      const uint32_t value = uint32_t(rng());
      const size_t at = 1 + size_t(i % 3);  // pixel (0, 0): not on a vector boundary
      for (int p = 0; p < kBlockPixels; ++p)
        if (mask >> p & 1) want[at + size_t(p / kBlockSize) * kStride + size_t(p % kBlockSize)] = value;
      block_fill_rows(image + at, kStride, mask, value);
      for (size_t p = 0; p < std::size(image); ++p) ASSERT_EQ(image[p], want[p]) << target << " case " << i << " entry " << p;
    }
  }
  ASSERT_TRUE(set_simd_target(""));
}

// block_expand_rows puts the next popcount(mask) values, in order, at
// exactly the mask's pixels of a block in a row-major image (a shading
// list's colours back to the tile), reads no value past them, and returns
// how many it took.
TEST(BlockExpandRows, WritesTheValuesInOrderAtExactlyTheMaskedPixelsOnEveryTarget) {
  std::mt19937 rng(20261222);
  constexpr size_t kStride = 21;
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (int i = 0; i < 500; ++i) {
      const uint64_t mask = row_test_mask(i, rng);
      // The values to take, then others that must not be read into the image.
      uint32_t src[kBlockPixels + 16];
      for (uint32_t& x : src) x = uint32_t(rng());
      const size_t first = size_t(i % 5);  // not on a vector boundary
      uint32_t image[kStride * kBlockSize + 8];
      for (size_t p = 0; p < std::size(image); ++p) image[p] = uint32_t(rng());
      uint32_t want[std::size(image)];
      std::copy(std::begin(image), std::end(image), want);
      const size_t at = 1 + size_t(i % 3);
      int taken = 0;
      for (int p = 0; p < kBlockPixels; ++p)
        if (mask >> p & 1) want[at + size_t(p / kBlockSize) * kStride + size_t(p % kBlockSize)] = src[first + size_t(taken++)];
      ASSERT_EQ(block_expand_rows(src + first, mask, image + at, kStride), taken) << target << " case " << i;
      for (size_t p = 0; p < std::size(image); ++p) ASSERT_EQ(image[p], want[p]) << target << " case " << i << " entry " << p;
    }
  }
  ASSERT_TRUE(set_simd_target(""));
}

}  // namespace
}  // namespace catmull::detail
