// catmull/framebuffer.h: the render targets. Memory is kept across frames:
// a render at the same size and AOV set allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "catmull/memory.h"
#include "catmull/options.h"

namespace catmull {

inline constexpr uint32_t kNoTriangle = 0xFFFFFFFFu;

struct Framebuffer {
  int width = 0;
  int height = 0;
  uint32_t aovs = kAovNone;  // which AOV buffers below are live

  // Row 0 is the top image row. Index of pixel (x, y): y * width + x.
  TargetVector<uint8_t> color;      // RGBA8, sRGB-encoded, straight alpha (4 per pixel)
  TargetVector<float> zbuffer;      // float32 window depth, the z-buffer itself
  TargetVector<float> depth;        // kAovDepth: eye-space depth along the view axis
  TargetVector<uint32_t> id;        // kAovId
  TargetVector<float> bary;         // kAovBary: (b1, b2) per pixel
  TargetVector<float> normal;       // kAovNormal: (x, y, z) per pixel
  TargetVector<uint32_t> overdraw;  // kAovOverdraw

  // Multisampled targets (RenderOptions::msaa or ssaa above 1), released
  // otherwise: `samples` per pixel, sample s of pixel p at p * samples + s,
  // at the positions of sample_pattern(samples) (catmull/sample_pattern.h).
  // `color` above holds their resolve. Under MSAA `zbuffer` is the depth of
  // the single-sample AOV pass when one ran (any AOV asked), else the clear
  // value.
  int samples = 1;
  TargetVector<uint8_t> sample_color;  // RGBA8, sRGB-encoded, straight alpha (4 per sample)
  TargetVector<float> sample_zbuffer;  // float32 window depth per sample

  size_t pixel_count() const { return size_t(width) * size_t(height); }
};

}  // namespace catmull
