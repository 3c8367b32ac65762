// catmull/framebuffer.h: the render targets. Memory is kept across frames:
// a render at the same size and AOV set allocates nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "catmull/options.h"

namespace catmull {

inline constexpr uint32_t kNoTriangle = 0xFFFFFFFFu;

struct Framebuffer {
  int width = 0;
  int height = 0;
  uint32_t aovs = kAovNone;  // which AOV buffers below are live

  // Row 0 is the top image row. Index of pixel (x, y): y * width + x.
  std::vector<uint8_t> color;      // RGBA8, sRGB-encoded, straight alpha (4 per pixel)
  std::vector<float> zbuffer;      // float32 window depth, the z-buffer itself
  std::vector<float> depth;        // kAovDepth: eye-space depth along the view axis
  std::vector<uint32_t> id;        // kAovId
  std::vector<float> bary;         // kAovBary: (b1, b2) per pixel
  std::vector<float> normal;       // kAovNormal: (x, y, z) per pixel
  std::vector<uint32_t> overdraw;  // kAovOverdraw

  size_t pixel_count() const { return size_t(width) * size_t(height); }
};

}  // namespace catmull
