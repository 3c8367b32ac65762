// The fast path's per-block kernels (Google Highway, runtime dispatch): the
// coverage of an 8x8 pixel block by a triangle's edges, and the depth test
// of the covered samples against the block's stored depths. A block's 64
// pixels are numbered p = 8 * row + column; bit p of a mask is pixel p.
#pragma once

#include <cstdint>

#include "catmull/options.h"

namespace catmull::detail {

inline constexpr int kBlockSize = 8;
inline constexpr int kBlockPixels = kBlockSize * kBlockSize;

// One edge that crosses a block, reduced to 32 bits: pixel (column ii, row
// jj) of the block is inside iff a * jj + b * ii + c >= 0. The tiled
// rasterizer derives a, b, c exactly from the 64-bit edge function (see
// tiled_raster.cpp); every term stays below 2^31 in magnitude.
struct BlockEdge {
  int32_t a, b, c;
};

// Pixels of the block inside all `count` (1..3) edges.
uint64_t block_coverage(const BlockEdge* edges, int count);

struct BlockDepth {
  // The depth plane and polygon offset of SetupTriangle (sample_depth).
  float v0, dvdx, dvdy, offset;
  // Offsets from snapped vertex 0 of the block's pixel (0, 0) sample, in
  // 1/256 pixel: sample_fixed(x0) - x[0] and sample_fixed(y0) - y[0].
  int32_t fx, fy;
  DepthFunc func;
  bool write;  // store the depth of passing samples
  // Clamp each sample's depth to [0, 1] (sample_depth's std::clamp). The
  // caller may leave it out where no covered sample can fall outside
  // (TiledPath: the record's depth bounds over its pixels of the tile lie
  // in [0, 1]); the kernel's results are then the same.
  bool clamp = true;
};

// Depth test of the samples in `cover` against z[0..63] (the block's stored
// depths, 64-byte aligned); returns the samples that pass and, with
// args.write, stores their depth. zrange[0..1] receives the stored min and
// max after the call (NaN counts as -inf for the min and +inf for the max):
// with 16 lanes only the side hierarchical Z reads under args.func (the
// min for greater and gequal, the max for less and lequal, both for
// equal), the other -inf or +inf.
uint64_t block_depth(const BlockDepth& args, uint64_t cover, float* z, float zrange[2]);

// Min and max of z[0..63] (64-byte aligned), NaN as in block_depth.
void block_depth_range(const float* z, float zrange[2]);

// dst[0..n) = value, in whole vectors (dst aligned to the widest vector:
// the tile's depths, cleared per tile).
void fill_floats(float* dst, size_t n, float value);

// 1 / plane at every pixel of `mask` (the eye-depth AOV of a perspective
// camera: w = 1 / (1/w)), into out + row * stride + column (floats), with
// the block's offsets fx, fy as in BlockDepth. Plane::at's arithmetic.
void block_reciprocal(float v0, float dvdx, float dvdy, int32_t fx, int32_t fy, uint64_t mask, float* out,
                      size_t stride);

// What the texture sampler and the batch shader need of a block's passing
// pixels, compacted in bit order (entry i: the i-th set bit's pixel p).
// Room for the points of several blocks (a list of them, one block after
// another).
struct TexturePoints {
  static constexpr int kCapacity = 8 * kBlockPixels;
  float dx[kCapacity], dy[kCapacity];  // offsets from snapped vertex 0, pixels
  float u[kCapacity], v[kCapacity];    // uv at the pixel centre
  // uv_frame's quad differences (the block is 8-aligned, so each 2x2 quad
  // lies in it): d/dx = uv(q + 1) - uv(q), d/dy = uv(q + 8) - uv(q), q = p & ~9
  // the quad's top-left pixel.
  float dudx[kCapacity], dvdx[kCapacity], dudy[kCapacity], dvdy[kCapacity];
  // With `perspective`: 1 / W(dx, dy), by which uv were multiplied (the
  // shading kernels' w, ShadeBatch::tex_w). Else not written.
  float w[kCapacity];
};

// The texture inputs of the pixels `pass` of the block into `out` from
// entry `at` on (at <= kCapacity - kBlockPixels: the entries up to
// at + kBlockPixels may be written); returns their count. uv = U(dx, dy)
// * (1 / W(dx, dy)) with `perspective` (uv_at's
// arithmetic, and fragment_after_depth's q * w), else U(dx, dy), at every
// pixel centre (the quads' helper pixels outside the triangle included);
// dx = float(fx + 256 column) / 256 (offset_x, exactly). Offsets fx, fy as
// in BlockDepth.
int block_texture_points(const float u_plane[3], const float v_plane[3], const float w_plane[3], int32_t fx,
                         int32_t fy, bool perspective, uint64_t pass, TexturePoints& out, int at = 0);

// The pixels `pass` of the block, in bit order, into dx[0 ..), dy[0 ..)
// and pixel[0 ..): dx = float(fx + 256 column) / 256 and dy likewise
// (offset_x, offset_y, exactly; fx, fy as in BlockDepth), pixel = pixel0 +
// pixel_stride row + column. Returns their count; every array must have
// 64 entries (whole vectors are stored past the count).
int block_points(int32_t fx, int32_t fy, int32_t pixel0, int32_t pixel_stride, uint64_t pass, float* dx,
                 float* dy, int32_t* pixel);

// block[p] = value for every pixel p of `mask` (a block's 64 entries,
// 64-byte aligned); the others keep theirs.
void block_fill(uint32_t* block, uint64_t mask, uint32_t value);

// The pixels p of the block (64 entries, 64-byte aligned) with block[p] ==
// value.
uint64_t block_match(const uint32_t* block, uint32_t value);

// out[row * stride + column] = value for every pixel (column, row) of
// `mask` of a block whose pixel (0, 0) is out[0] in a row-major image (the
// tile's id AOV); the others keep theirs. No alignment needed.
void block_fill_rows(uint32_t* out, size_t stride, uint64_t mask, uint32_t value);

// The next popcount(mask) values of src, in order, to the pixels (column,
// row) of `mask` of a block whose pixel (0, 0) is out[0] in a row-major
// image (a shading list's colours back to the tile); the others keep
// theirs. Returns popcount(mask). No alignment needed. (AVX-512's expand
// loads and masked row stores; elsewhere pixel by pixel, a whole row in
// one copy.)
int block_expand_rows(const uint32_t* src, uint64_t mask, uint32_t* out, size_t stride);

// One edge of a triangle over whole pixels: pixel (i, j) of the image is
// inside iff e00 + a * i + b * j >= 0 (the fill rule's bias in e00).
struct PixelEdgeFn {
  int64_t e00, a, b;
};

// The number of pixels (i, j) in [x0, x0 + w) x [y0, y0 + h) inside all
// three edges: row by row, each edge's bound on i found by a division in
// double and made exact by testing the integer edge function next to it.
// Exact when |e00 + a i + b j| < 2^52 over the rectangle and its one-pixel
// border (limits.h keeps every edge function of the image below 2^51).
// Hierarchical Z counts with it the samples of a triangle hidden in a tile.
uint64_t count_covered(const PixelEdgeFn edges[3], int x0, int y0, int w, int h);

}  // namespace catmull::detail
