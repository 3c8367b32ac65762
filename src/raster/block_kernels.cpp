// Highway kernels of block_kernels.h (block_kernels-inl.h), compiled once
// per SIMD target here and dispatched at run time.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/block_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>

#include "raster/block_kernels-inl.h"


#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(BlockCoverage);
HWY_EXPORT(BlockDepthTest);
HWY_EXPORT(BlockDepthRange);
HWY_EXPORT(BlockReciprocal);
HWY_EXPORT(BlockTexturePoints);
HWY_EXPORT(BlockPoints);
HWY_EXPORT(CountCovered);
HWY_EXPORT(FillFloats);
HWY_EXPORT(BlockFill);
HWY_EXPORT(BlockMatch);
HWY_EXPORT(BlockFillRows);
HWY_EXPORT(BlockExpandRows);

void fill_floats(float* dst, size_t n, float value) { HWY_DYNAMIC_DISPATCH(FillFloats)(dst, n, value); }

void block_fill_rows(uint32_t* out, size_t stride, uint64_t mask, uint32_t value) {
  HWY_DYNAMIC_DISPATCH(BlockFillRows)(out, stride, mask, value);
}

int block_expand_rows(const uint32_t* src, uint64_t mask, uint32_t* out, size_t stride) {
  return HWY_DYNAMIC_DISPATCH(BlockExpandRows)(src, mask, out, stride);
}

void block_fill(uint32_t* block, uint64_t mask, uint32_t value) {
  HWY_DYNAMIC_DISPATCH(BlockFill)(block, mask, value);
}

uint64_t block_match(const uint32_t* block, uint32_t value) {
  return HWY_DYNAMIC_DISPATCH(BlockMatch)(block, value);
}

uint64_t count_covered(const PixelEdgeFn all_edges[3], int x0, int y0, int w, int h) {
  if (w <= 0 || h <= 0) return 0;
  // Only the edges that cross the rectangle bound a row's span: one that
  // is >= 0 at every pixel of it (at its smallest corner) changes no span,
  // one that is < 0 at every pixel leaves none. Found here, exactly (int64,
  // limits.h), so that a rectangle no edge crosses (a hidden layer over a
  // whole tile) costs no dispatch; a hidden layer's diagonal tile has one
  // crossing edge of three.
  // (Without a branch per edge, which would mispredict: every edge is
  // written and kept where it crosses.)
  PixelEdgeFn edges[3];
  int count = 0;
  bool outside = false;
  for (int k = 0; k < 3; ++k) {
    const PixelEdgeFn& e = all_edges[k];
    const int64_t e0 = e.e00 + e.a * x0 + e.b * y0;
    const int64_t ax = e.a * (w - 1), by = e.b * (h - 1);
    const int64_t lowest = e0 + std::min<int64_t>(ax, 0) + std::min<int64_t>(by, 0);
    const int64_t highest = e0 + std::max<int64_t>(ax, 0) + std::max<int64_t>(by, 0);
    outside |= highest < 0;
    edges[count] = e;
    count += int(lowest < 0);
  }
  if (outside) return 0;
  if (count == 0) return uint64_t(w) * uint64_t(h);
  return HWY_DYNAMIC_DISPATCH(CountCovered)(edges, count, x0, y0, w, h);
}

int block_texture_points(const float u_plane[3], const float v_plane[3], const float w_plane[3], int32_t fx,
                         int32_t fy, bool perspective, uint64_t pass, TexturePoints& out, int at) {
  if (pass == 0) return 0;
  return HWY_DYNAMIC_DISPATCH(BlockTexturePoints)(u_plane, v_plane, w_plane, fx, fy, perspective, pass, &out, at);
}

int block_points(int32_t fx, int32_t fy, int32_t pixel0, int32_t pixel_stride, uint64_t pass, float* dx,
                 float* dy, int32_t* pixel) {
  if (pass == 0) return 0;
  return HWY_DYNAMIC_DISPATCH(BlockPoints)(fx, fy, pixel0, pixel_stride, pass, dx, dy, pixel);
}

void block_reciprocal(float v0, float dvdx, float dvdy, int32_t fx, int32_t fy, uint64_t mask, float* out,
                      size_t stride) {
  HWY_DYNAMIC_DISPATCH(BlockReciprocal)(v0, dvdx, dvdy, fx, fy, mask, out, stride);
}

uint64_t block_coverage(const BlockEdge* edges, int count) {
  return HWY_DYNAMIC_DISPATCH(BlockCoverage)(edges, count);
}

uint64_t block_depth(const BlockDepth& args, uint64_t cover, float* z, float zrange[2]) {
  return HWY_DYNAMIC_DISPATCH(BlockDepthTest)(args, cover, z, zrange);
}

void block_depth_range(const float* z, float zrange[2]) { HWY_DYNAMIC_DISPATCH(BlockDepthRange)(z, zrange); }

}  // namespace catmull::detail
#endif
