// write_exr: round trips through tinyexr's reader bit for bit (FLOAT and
// UINT channels, 1 to 4 channels, odd sizes), channel names and order, the
// simple LoadEXR API, refusals, and no file left behind on error.
#include <gtest/gtest.h>

#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "catmull/output.h"
#include "support/exr_read.h"

namespace fs = std::filesystem;

namespace {

class ExrOutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("catmull_exr_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  size_t file_count() const {
    return size_t(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

// The names in file order, for `channels` channels, and the interleaved
// channel each one holds.
const std::vector<std::pair<std::string, int>>& expected_channels(int channels) {
  static const std::vector<std::pair<std::string, int>> kNames[4] = {
      {{"Y", 0}},
      {{"G", 1}, {"R", 0}},
      {{"B", 2}, {"G", 1}, {"R", 0}},
      {{"A", 3}, {"B", 2}, {"G", 1}, {"R", 0}}};
  return kNames[channels - 1];
}

// Finite values of every magnitude, and the special ones (signed zero,
// denormals, infinities, a NaN with a payload), as raw bits.
std::vector<float> tricky_floats(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  const float specials[] = {0.0f, -0.0f, 1.0f, -1.0f, std::numeric_limits<float>::denorm_min(),
                            std::numeric_limits<float>::max(), std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(), std::bit_cast<float>(0x7fc01234u),
                            1e-30f, 3.14159274f, 65504.0f, 65520.0f};
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) {
    v[i] = i < std::size(specials) ? specials[i] : std::bit_cast<float>(uint32_t(rng()));
  }
  return v;
}

TEST_F(ExrOutputTest, FloatChannelsRoundTripBitForBit) {
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{17, 5}, std::pair{40, 30}, std::pair{3, 100}}) {
    for (int channels = 1; channels <= 4; ++channels) {
      SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(channels));
      const size_t n = size_t(w) * size_t(h) * size_t(channels);
      const std::vector<float> data = tricky_floats(n, uint32_t(w * 131 + h * 7 + channels));
      const std::string file = path("f.exr");
      ASSERT_TRUE(catmull::write_exr(file, w, h, channels, data.data()));
      catmull::test::ExrImage image;
      std::string error;
      ASSERT_TRUE(catmull::test::read_exr(file, image, error)) << error;
      EXPECT_EQ(image.width, w);
      EXPECT_EQ(image.height, h);
      const auto& names = expected_channels(channels);
      ASSERT_EQ(image.names.size(), names.size());
      for (size_t k = 0; k < names.size(); ++k) {
        EXPECT_EQ(image.names[k], names[k].first);
        EXPECT_EQ(image.pixel_types[k], TINYEXR_PIXELTYPE_FLOAT);
        const size_t source = size_t(names[k].second);
        size_t mismatches = 0;
        for (size_t p = 0; p < size_t(w) * size_t(h); ++p) {
          mismatches += image.planes[k][p] != std::bit_cast<uint32_t>(data[p * size_t(channels) + source]);
        }
        EXPECT_EQ(mismatches, 0u) << names[k].first;
      }
    }
  }
}

TEST_F(ExrOutputTest, UintChannelsRoundTripAsUint) {
  std::mt19937 rng(7);
  const int w = 33, h = 21;
  std::vector<uint32_t> ids(size_t(w) * size_t(h));
  for (size_t i = 0; i < ids.size(); ++i) ids[i] = i % 5 == 0 ? 0xFFFFFFFFu : uint32_t(rng());
  ids[1] = 0;
  ASSERT_TRUE(catmull::write_exr(path("id.exr"), w, h, 1, ids.data()));
  catmull::test::ExrImage image;
  std::string error;
  ASSERT_TRUE(catmull::test::read_exr(path("id.exr"), image, error)) << error;
  ASSERT_EQ(image.names, std::vector<std::string>{"Y"});
  EXPECT_EQ(image.pixel_types[0], TINYEXR_PIXELTYPE_UINT);
  EXPECT_EQ(image.planes[0], ids);

  std::vector<uint32_t> pairs(size_t(w) * size_t(h) * 2);
  for (size_t i = 0; i < pairs.size(); ++i) pairs[i] = uint32_t(i * 2654435761u);
  ASSERT_TRUE(catmull::write_exr(path("p.exr"), w, h, 2, pairs.data()));
  ASSERT_TRUE(catmull::test::read_exr(path("p.exr"), image, error)) << error;
  const auto* r = catmull::test::exr_channel(image, "R");
  const auto* g = catmull::test::exr_channel(image, "G");
  ASSERT_TRUE(r && g);
  for (size_t p = 0; p < size_t(w) * size_t(h); ++p) {
    ASSERT_EQ((*r)[p], pairs[2 * p]) << p;
    ASSERT_EQ((*g)[p], pairs[2 * p + 1]) << p;
  }
}

// What viewers use: LoadEXR's RGBA floats hold channel 0 in R, 1 in G, 2 in B.
TEST_F(ExrOutputTest, SimpleLoaderSeesRgbInOrder) {
  const int w = 20, h = 18;
  std::vector<float> rgb(size_t(w) * size_t(h) * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = float(i % 3) + 0.25f * float(i / 3);
  ASSERT_TRUE(catmull::write_exr(path("n.exr"), w, h, 3, rgb.data()));
  float* rgba = nullptr;
  int lw = 0, lh = 0;
  const char* err = nullptr;
  ASSERT_EQ(LoadEXR(&rgba, &lw, &lh, path("n.exr").c_str(), &err), TINYEXR_SUCCESS) << (err ? err : "");
  ASSERT_EQ(lw, w);
  ASSERT_EQ(lh, h);
  for (size_t p = 0; p < size_t(w) * size_t(h); ++p) {
    for (size_t c = 0; c < 3; ++c) ASSERT_EQ(rgba[4 * p + c], rgb[3 * p + c]) << p << "," << c;
  }
  std::free(rgba);
}

TEST_F(ExrOutputTest, RefusesBadArgumentsAndLeavesNoFile) {
  const std::vector<float> data(64, 1.0f);
  EXPECT_FALSE(catmull::write_exr(path("a.exr"), 4, 4, 0, data.data()));
  EXPECT_FALSE(catmull::write_exr(path("a.exr"), 2, 2, 5, data.data()));
  EXPECT_FALSE(catmull::write_exr(path("a.exr"), 0, 4, 1, data.data()));
  EXPECT_FALSE(catmull::write_exr(path("a.exr"), 4, 4, 1, static_cast<const float*>(nullptr)));
  const auto missing = catmull::write_exr(path("no/such/dir/a.exr"), 4, 4, 1, data.data());
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("a.exr"), std::string::npos) << missing.error().message;
  EXPECT_EQ(file_count(), 0u);
}

TEST_F(ExrOutputTest, ReplacesAnExistingFileWhole) {
  std::ofstream(path("d.exr")) << "an old file that is not an EXR at all";
  const std::vector<float> depth = {1.5f, 2.5f, 0.0f, 4.0f};
  ASSERT_TRUE(catmull::write_exr(path("d.exr"), 2, 2, 1, depth.data()));
  catmull::test::ExrImage image;
  std::string error;
  ASSERT_TRUE(catmull::test::read_exr(path("d.exr"), image, error)) << error;
  EXPECT_EQ(std::bit_cast<float>(image.planes[0][3]), 4.0f);
  EXPECT_EQ(file_count(), 1u);  // no temporary left beside it
}

}  // namespace
