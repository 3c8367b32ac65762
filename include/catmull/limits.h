// catmull/limits.h: every fixed-point width and range bound of the pipeline,
// derived in one place (conventions.md: 8-bit sub-pixel snapping, guard band).
#pragma once

#include <cstdint>

namespace catmull {

// Vertices snap to 1/256 pixel (round to nearest, ties to even).
inline constexpr int kSubpixelBits = 8;
inline constexpr int kSubpixelScale = 1 << kSubpixelBits;       // 256
inline constexpr int kSubpixelHalf = kSubpixelScale / 2;        // sample at pixel centre

// Largest accepted image side, in pixels. Larger requests are refused before
// anything is allocated.
inline constexpr int kMaxImageSide = 16384;
// Largest number of samples an image may hold (width x height x MSAA or
// SSAA samples): per-sample colour and depth take 8 bytes each, so this
// bounds them at 2 GiB. Larger requests are refused before allocating.
inline constexpr int64_t kMaxImageSamples = int64_t{1} << 28;

// Guard band: triangles are clipped in clip space to
// [-kGuardBandPixels, side + kGuardBandPixels] in window x and y, never to
// the viewport. Inside it, no clipping happens, so shared edges stay exact.
inline constexpr int kGuardBandPixels = 1 << 14;

// Range of window coordinates after clipping, in pixels (one pixel of slack
// for the rounding of clipped vertices).
inline constexpr int64_t kMinWindowCoord = -int64_t{kGuardBandPixels} - 1;
inline constexpr int64_t kMaxWindowCoord = int64_t{kMaxImageSide} + kGuardBandPixels + 1;
inline constexpr int64_t kWindowSpanFixed = (kMaxWindowCoord - kMinWindowCoord) * kSubpixelScale;

// Snapped coordinates fit int32 ...
static_assert(kMaxWindowCoord * kSubpixelScale < (int64_t{1} << 31));
// ... and the difference of two of them is exact in float32 (24-bit
// mantissa), so a sample's offset dx, dy from vertex 0 is exact in the plane
// evaluation v0 + dvdx * dx + dvdy * dy.
static_assert(kWindowSpanFixed < (int64_t{1} << 24));
// Edge functions are sums of two products of coordinate differences: int64
// is exact (and so is the doubled area).
static_assert(kWindowSpanFixed * kWindowSpanFixed * 4 < (int64_t{1} << 62));

}  // namespace catmull
