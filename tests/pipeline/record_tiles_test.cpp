// record_tiles (binning's one-tile test, in SIMD) against its scalar form,
// sample_box and the tile division, on every SIMD target: random records
// (fixed seed) small and large, inside the image, on its edges and in the
// guard band, every record count from 1 to past two vectors; and the cases
// that decide it by hand (a box on a tile's last column, one pixel past
// it, the image's edge clamping a box into the last tile).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "catmull/limits.h"
#include "catmull/simd.h"
#include "pipeline/record_tiles.h"

namespace catmull::detail {
namespace {

BinRecord record(int32_t x0, int32_t y0, int32_t x1, int32_t y1, int32_t x2, int32_t y2) {
  BinRecord r{};
  r.x[0] = x0, r.x[1] = x1, r.x[2] = x2;
  r.y[0] = y0, r.y[1] = y1, r.y[2] = y2;
  return r;
}

// A pixel's centre in 1/256 pixel.
int32_t centre(int pixel) { return pixel * kSubpixelScale + kSubpixelHalf; }

TEST(RecordTiles, EqualsScalarOnEveryTarget) {
  const TileGrid grid{1920, 1080, kSubpixelHalf, kSubpixelHalf, 30, 6};
  std::mt19937 rng(20261221);
  std::vector<BinRecord> records;
  for (int i = 0; i < 4000; ++i) {
    // Mostly small triangles near each other, some spanning tiles, some
    // reaching into the guard band on every side.
    const int kind = i % 7;
    const int32_t span = kind == 0 ? (1 << 20) : kind == 1 ? (1 << 15) : (1 << 11);
    const int32_t cx = int32_t(rng() % uint32_t(1920 * kSubpixelScale));
    const int32_t cy = int32_t(rng() % uint32_t(1080 * kSubpixelScale));
    auto jitter = [&] { return int32_t(rng() % uint32_t(2 * span)) - span; };
    records.push_back(record(cx + jitter(), cy + jitter(), cx + jitter(), cy + jitter(), cx + jitter(), cy + jitter()));
  }
  std::vector<uint32_t> expected(records.size());
  record_tiles_scalar(records.data(), records.size(), grid, expected.data());
  size_t one_tile = 0;
  for (uint32_t t : expected) one_tile += t != kSeveralTiles;
  ASSERT_GT(one_tile, records.size() / 4);  // both outcomes are common
  ASSERT_LT(one_tile, records.size() * 3 / 4);

  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    // Every count from 1 to 40 from several starts (whole vectors, tails),
    // then all at once.
    for (size_t n = 1; n <= 40; ++n) {
      for (size_t first : {size_t(0), size_t(13), size_t(1000)}) {
        std::vector<uint32_t> got(n + 1, 12345u);
        record_tiles(records.data() + first, n, grid, got.data());
        for (size_t i = 0; i < n; ++i)
          ASSERT_EQ(got[i], expected[first + i]) << target << " n=" << n << " record " << first + i;
        ASSERT_EQ(got[n], 12345u) << target << ": wrote past n = " << n;
      }
    }
    std::vector<uint32_t> got(records.size());
    record_tiles(records.data(), records.size(), grid, got.data());
    EXPECT_EQ(got, expected) << target;
  }
  set_simd_target("");
}

TEST(RecordTiles, DecidesByTheSampleBox) {
  const TileGrid grid{200, 100, kSubpixelHalf, kSubpixelHalf, 4, 6};  // tiles 0..3 x 0..1
  const std::vector<BinRecord> records = {
      // Pixels 1..63 of row 5: tile 0.
      record(centre(1), centre(5), centre(63), centre(5), centre(1), centre(6)),
      // One past the tile's last pixel centre (64): two tiles.
      record(centre(1), centre(5), centre(64), centre(5), centre(1), centre(6)),
      // Just before pixel 64's centre: its samples end at pixel 63.
      record(centre(1), centre(5), centre(64) - 1, centre(5), centre(1), centre(6)),
      // Left of the image and below it, clamped into tile (0, 1).
      record(-centre(900), centre(70), centre(10), centre(99) + 5000, centre(3), centre(80)),
      // Right of the image: clamped to pixel 199, tile 3 of row 0.
      record(centre(195), centre(2), centre(5000), centre(3), centre(196), centre(9)),
  };
  const std::vector<uint32_t> expected = {0, kSeveralTiles, 0, 4, 3};
  std::vector<uint32_t> scalar(records.size());
  record_tiles_scalar(records.data(), records.size(), grid, scalar.data());
  EXPECT_EQ(scalar, expected);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    std::vector<uint32_t> got(records.size());
    record_tiles(records.data(), records.size(), grid, got.data());
    EXPECT_EQ(got, expected) << target;
  }
  set_simd_target("");
}

}  // namespace
}  // namespace catmull::detail
