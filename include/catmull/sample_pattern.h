// catmull/sample_pattern.h: where the samples of a pixel lie under MSAA and
// SSAA (conventions.md, "MSAA"): the standard Direct3D / Vulkan patterns,
// in 1/16 pixel from the pixel's top-left corner (y down).
#pragma once

#include <cstdint>

namespace catmull {

inline constexpr int kMaxSamples = 16;

struct SamplePattern {
  int count = 1;
  uint8_t x[kMaxSamples];  // 0..15, 1/16 pixel
  uint8_t y[kMaxSamples];
};

// True for the sample counts catmull renders: 1, 2, 4, 8 and 16.
constexpr bool valid_sample_count(int n) { return n == 1 || n == 2 || n == 4 || n == 8 || n == 16; }

// The pattern of `count` samples (valid_sample_count); 1 is the pixel
// centre (8, 8). Vulkan's standard sample locations times 16, which are
// Direct3D 11's standard patterns shifted by 8.
inline const SamplePattern& sample_pattern(int count) {
  static constexpr SamplePattern k1{1, {8}, {8}};
  static constexpr SamplePattern k2{2, {12, 4}, {12, 4}};
  static constexpr SamplePattern k4{4, {6, 14, 2, 10}, {2, 6, 10, 14}};
  static constexpr SamplePattern k8{8, {9, 7, 13, 5, 3, 1, 11, 15}, {5, 11, 9, 3, 13, 7, 15, 1}};
  static constexpr SamplePattern k16{
      16,
      {9, 7, 5, 12, 3, 10, 13, 11, 6, 8, 4, 2, 0, 15, 14, 1},
      {9, 5, 10, 7, 6, 13, 11, 3, 14, 1, 2, 12, 8, 4, 15, 0}};
  switch (count) {
    case 2: return k2;
    case 4: return k4;
    case 8: return k8;
    case 16: return k16;
    default: return k1;
  }
}

}  // namespace catmull
