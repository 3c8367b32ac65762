// The fast path's raster stage (tiled_path.h). raster_tile, which walks a
// tile's records block by block, is compiled once per SIMD target
// (Highway's foreach_target, as the kernel files are), with the block
// kernels (block_kernels-inl.h) inline: everything else here is compiled
// once.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "pipeline/tiled_path.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "raster/block_kernels-inl.h"

#ifndef CATMULL_PIPELINE_TILED_PATH_ONCE_
#define CATMULL_PIPELINE_TILED_PATH_ONCE_
#include "pipeline/tiled_path.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "catmull/limits.h"
#include "pipeline/msaa.h"
#include "pipeline/record_tiles.h"
#include "raster/block_kernels.h"
#include "raster/edge_function.h"
#include "shading/shade_batch.h"
#include "texture/sample_batch.h"

namespace catmull::detail {

// (The helpers raster_tile calls per record or per block are always
// inlined, so that each target's raster_tile has its own copy in its own
// instructions: called out of line, their SSE code ran after the AVX-512
// loop's without a vzeroupper between, and the first SSE instruction of
// each call stalled; the frame took twice as long.)
namespace {

constexpr int kTileBlocks = kTileSize / kBlockSize;  // blocks per tile side
constexpr int kBlocksPerTile = kTileBlocks * kTileBlocks;
static_assert(kTileSize % kBlockSize == 0);

// The reduction of BlockEdge: an edge's per-pixel steps within a block are
// dx, -dy (1/256-pixel units, |.| < 2^24 by limits.h), so a * jj + b * ii
// stays below 7 * 2^25 and c, which only matters for an edge that crosses
// the block, below that too: every term fits int32.
static_assert(kWindowSpanFixed * 2 * (kBlockSize - 1) + 1 < (int64_t{1} << 30));

// One edge of a triangle as a function of pixel indices (i, j):
// E(i, j) = e00 + a * i + b * j, plus the fill-rule bias, >= 0 inside.
struct PixelEdge {
  int64_t e00;  // at pixel (0, 0), bias included
  int64_t a;    // per pixel in x: -256 dy
  int64_t b;    // per pixel in y: +256 dx
  int32_t dx, dy;
};

[[gnu::always_inline]] inline PixelEdge pixel_edge(const BinRecord& t, int k) {
  const int k1 = k == 2 ? 0 : k + 1;
  const Edge e{t.x[k], t.y[k], int64_t(t.x[k1]) - t.x[k], int64_t(t.y[k1]) - t.y[k]};
  PixelEdge p;
  p.e00 = e.eval(sample_fixed(0), sample_fixed(0)) + (e.top_left() ? 0 : -1);
  p.a = -e.dy * kSubpixelScale;
  p.b = e.dx * kSubpixelScale;
  p.dx = int32_t(e.dx);
  p.dy = int32_t(e.dy);
  return p;
}

// The three edges as count_covered takes them.
struct EdgeFns {
  PixelEdgeFn fn[3];
  operator const PixelEdgeFn*() const { return fn; }
};
[[gnu::always_inline]] inline EdgeFns edge_fns(const PixelEdge e[3]) {
  return {{{e[0].e00, e[0].a, e[0].b}, {e[1].e00, e[1].a, e[1].b}, {e[2].e00, e[2].a, e[2].b}}};
}

// Smallest and largest of e0 + a * i + b * j over i in [0, w], j in [0, h].
[[gnu::always_inline]] inline int64_t edge_min(int64_t e0, int64_t a, int64_t b, int w, int h) {
  return e0 + std::min<int64_t>(0, a * w) + std::min<int64_t>(0, b * h);
}
[[gnu::always_inline]] inline int64_t edge_max(int64_t e0, int64_t a, int64_t b, int w, int h) {
  return e0 + std::max<int64_t>(0, a * w) + std::max<int64_t>(0, b * h);
}

// False when triangle r covers no point of the pixels [x0, x1) x [y0, y1)
// (so no sample of any pattern): one of its edges is negative over the
// whole rectangle, corners included. Exact int64 (limits.h).
inline bool edges_reach(const BinRecord& r, int x0, int y0, int x1, int y1) {
  const int64_t px0 = int64_t(x0) * kSubpixelScale, px1 = int64_t(x1) * kSubpixelScale;
  const int64_t py0 = int64_t(y0) * kSubpixelScale, py1 = int64_t(y1) * kSubpixelScale;
  for (int k = 0; k < 3; ++k) {
    const int k1 = k == 2 ? 0 : k + 1;
    const int64_t dx = int64_t(r.x[k1]) - r.x[k], dy = int64_t(r.y[k1]) - r.y[k];
    // E = dx (py - ya) - dy (px - xa) at the corner that maximises it.
    const int64_t e = dx * ((dx > 0 ? py1 : py0) - r.y[k]) - dy * ((dy > 0 ? px0 : px1) - r.x[k]);
    if (e < 0) return false;
  }
  return true;
}

// The stored SetupTriangle of record t. A triangle kept as a record alone
// (kNoSetupTriangle: visibility rendering that reads nothing else) gives a
// zeroed stand-in, never read, so that no path forms a reference past the
// end of ch.triangles. (A kSetupOnDemand record's is built by raster_tile.)
const SetupTriangle kNoSetupTriangleStandIn{};  // (at namespace scope: no guard on each read)
[[gnu::always_inline]] inline const SetupTriangle& full_triangle(const FrontEndChunk& ch, const BinRecord& t) {
  return has_stored_triangle(t) ? ch.triangles[t.index] : kNoSetupTriangleStandIn;
}

// Triangles over at most this many pixels of a tile are rasterized pixel by
// pixel (raster_tile's raster_tiny).
constexpr int kTinyPixels = 4;

// Bits set in m. On baseline x86-64 std::popcount compiles to a library
// call, and this file is not one of the dispatched kernels: the popcnt
// instruction (every x86-64 core since 2008 has it, the CPU says which)
// by inline assembly, else the bit arithmetic. (The arithmetic had become
// 3.5% of the engine's frame.)
#if defined(__x86_64__) && !defined(__POPCNT__) && defined(__GNUC__)
const bool kHardwarePopcount = [] {
  __builtin_cpu_init();
  return __builtin_cpu_supports("popcnt") != 0;
}();
#endif
[[gnu::always_inline]] inline int bit_count(uint64_t m) {
#if defined(__POPCNT__)
  return __builtin_popcountll(m);
#else
#if defined(__x86_64__) && defined(__GNUC__)
  if (kHardwarePopcount) {
    uint64_t n;
    asm("popcntq %1, %0" : "=r"(n) : "rm"(m) : "cc");
    return int(n);
  }
#endif
  m = m - ((m >> 1) & 0x5555555555555555ull);
  m = (m & 0x3333333333333333ull) + ((m >> 2) & 0x3333333333333333ull);
  m = (m + (m >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return int((m * 0x0101010101010101ull) >> 56);
#endif
}

// Pixels of a block that lie in the image: `cols` columns and `rows` rows.
[[gnu::always_inline]] inline uint64_t valid_mask(int cols, int rows) {
  const uint64_t row = (uint64_t{1} << cols) - 1;
  uint64_t m = 0;
  for (int r = 0; r < rows; ++r) m |= row << (8 * r);
  return m;
}

// The triangle's depth (plane + offset, clamped) over a rectangle of pixel
// centres, widened by more than the float rounding of sample_depth, so that
// every sample's depth lies inside [lo, hi].
struct DepthBounds {
  float lo, hi;
  // Every sample's depth lies in [0, 1] before the clamp (so the clamp
  // changes none: BlockDepth::clamp may be off).
  bool in_unit = false;
};
[[gnu::always_inline]] inline DepthBounds depth_bounds(const BinRecord& t, int x0, int y0, int w, int h) {
  const Plane& pl = t.depth;
  const double dx0 = double(sample_fixed(x0) - t.x[0]) / kSubpixelScale;
  const double dy0 = double(sample_fixed(y0) - t.y[0]) / kSubpixelScale;
#if defined(__SSE2__)
  // The scalar form below with x and y in the two lanes of one register
  // (_mm_min_pd(b, a) is std::min(a, b), NaN included; likewise max).
  const __m128d g = _mm_set_pd(double(pl.dvdy), double(pl.dvdx));
  const __m128d p0 = _mm_mul_pd(g, _mm_set_pd(dy0, dx0));                  // ax, by
  const __m128d p1 = _mm_mul_pd(g, _mm_set_pd(dy0 + h, dx0 + w));          // axw, byh
  const __m128d mn = _mm_min_pd(p1, p0), mx = _mm_max_pd(p1, p0);
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d am = _mm_max_pd(_mm_andnot_pd(sign, p1), _mm_andnot_pd(sign, p0));
  auto lane0 = [](__m128d v) { return _mm_cvtsd_f64(v); };
  auto lane1 = [](__m128d v) { return _mm_cvtsd_f64(_mm_unpackhi_pd(v, v)); };
  double lo = double(pl.v0) + lane0(mn) + lane1(mn) + t.depth_offset;
  double hi = double(pl.v0) + lane0(mx) + lane1(mx) + t.depth_offset;
  const double mag = std::fabs(pl.v0) + lane0(am) + lane1(am) + std::fabs(t.depth_offset);
#else
  const double ax = double(pl.dvdx) * dx0, axw = double(pl.dvdx) * (dx0 + w);
  const double by = double(pl.dvdy) * dy0, byh = double(pl.dvdy) * (dy0 + h);
  double lo = double(pl.v0) + std::min(ax, axw) + std::min(by, byh) + t.depth_offset;
  double hi = double(pl.v0) + std::max(ax, axw) + std::max(by, byh) + t.depth_offset;
  const double mag = std::fabs(pl.v0) + std::max(std::fabs(ax), std::fabs(axw)) +
                     std::max(std::fabs(by), std::fabs(byh)) + std::fabs(t.depth_offset);
#endif
  const double margin = mag * 0x1p-20 + 0x1p-126;
  if (!std::isfinite(mag)) return {NAN, NAN};  // never rejects
  const bool in_unit = lo - margin >= 0.0 && hi + margin <= 1.0;
  lo = std::clamp(lo - margin, 0.0, 1.0);
  hi = std::clamp(hi + margin, 0.0, 1.0);
  return {float(lo), float(hi), in_unit};
}

// The smallest of a tile's block minima and the largest of its maxima (no
// NaN among them: a block's range widens to infinities instead), as
// std::min and std::max folded over them would give, but four lanes at a
// time in four chains (one chain of 64 dependent minimums was 1-2% of a
// frame: it runs after every record that writes depth, for the next one
// that covers more than four blocks).
[[gnu::always_inline]] inline void tile_range(const float* zmin, const float* zmax, float& lo, float& hi) {
#if defined(__SSE2__)
  __m128 mn[4], mx[4];
  for (int j = 0; j < 4; ++j) {
    mn[j] = _mm_loadu_ps(zmin + 4 * j);
    mx[j] = _mm_loadu_ps(zmax + 4 * j);
  }
  for (int i = 16; i < kBlocksPerTile; i += 16)
    for (int j = 0; j < 4; ++j) {
      mn[j] = _mm_min_ps(_mm_loadu_ps(zmin + i + 4 * j), mn[j]);
      mx[j] = _mm_max_ps(_mm_loadu_ps(zmax + i + 4 * j), mx[j]);
    }
  __m128 a = _mm_min_ps(_mm_min_ps(mn[0], mn[1]), _mm_min_ps(mn[2], mn[3]));
  __m128 b = _mm_max_ps(_mm_max_ps(mx[0], mx[1]), _mm_max_ps(mx[2], mx[3]));
  a = _mm_min_ps(a, _mm_movehl_ps(a, a));
  b = _mm_max_ps(b, _mm_movehl_ps(b, b));
  lo = _mm_cvtss_f32(_mm_min_ss(a, _mm_shuffle_ps(a, a, 1)));
  hi = _mm_cvtss_f32(_mm_max_ss(b, _mm_shuffle_ps(b, b, 1)));
#else
  lo = INFINITY;
  hi = -INFINITY;
  for (int b = 0; b < kBlocksPerTile; ++b) {
    lo = std::min(lo, zmin[b]);
    hi = std::max(hi, zmax[b]);
  }
#endif
}

// True when no sample of depth in [b.lo, b.hi] can pass `func` against
// stored depths in [smin, smax].
[[gnu::always_inline]] inline bool hiz_rejects(DepthFunc func, DepthBounds b, float smin, float smax) {
  switch (func) {
    case DepthFunc::kNever: return true;
    case DepthFunc::kLess: return b.lo >= smax;
    case DepthFunc::kLEqual: return b.lo > smax;
    case DepthFunc::kEqual: return b.hi < smin || b.lo > smax;
    case DepthFunc::kGreater: return b.hi <= smin;
    case DepthFunc::kGEqual: return b.hi < smin;
    case DepthFunc::kAlways: return false;
  }
  return false;
}

// Copies `bytes` from src to dst, the cache lines of dst that it covers
// whole with non-temporal stores, the rest (a partial first and last line)
// with plain ones. The tiles write their colour and depth out once, at the
// end, into lines no one reads this frame: streaming them skips reading each
// line into the cache first, which was a fifth of a frame of screen-filling
// layers. A streamed line must be whole: one written in part costs the
// memory a read-modify-write (16-byte-misaligned rows wrote at a quarter of
// the speed of aligned ones). (for_each_tile fences before the join.)
[[gnu::always_inline]] inline void stream_copy(void* dst, const void* src, size_t bytes) {
#if defined(__SSE2__)
  auto* d = static_cast<uint8_t*>(dst);
  const auto* s = static_cast<const uint8_t*>(src);
  const uintptr_t a = reinterpret_cast<uintptr_t>(d);
  const size_t head = std::min(bytes, size_t((64 - a % 64) % 64));
  const size_t lines = (bytes - head) / 64;
  std::memcpy(d, s, head);
  d += head, s += head;
  for (size_t i = 0; i < lines; ++i, d += 64, s += 64) {
    for (int k = 0; k < 64; k += 16)
      _mm_stream_si128(reinterpret_cast<__m128i*>(d + k), _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + k)));
  }
  std::memcpy(d, s, bytes - head - 64 * lines);
#else
  std::memcpy(dst, src, bytes);
#endif
}

}  // namespace

struct TiledPath::TileState {
  alignas(64) float z[kTileSize * kTileSize];  // block-linear: block b at z + 64 b
  // The tile's colour, row-major (kTileSize pixels a row), RGBA8: shaded
  // here, written to fb.color once the tile is done.
  alignas(64) uint8_t color[4 * kTileSize * kTileSize];
  // The depth and id AOVs likewise (when asked for), row-major.
  alignas(64) float depth[kTileSize * kTileSize];
  alignas(64) uint32_t id[kTileSize * kTileSize];
  float zmin[kBlocksPerTile], zmax[kBlocksPerTile];
  uint64_t valid[kBlocksPerTile];
  float tile_min = 0.0f, tile_max = 0.0f;
  bool range_dirty = false;
  // Batch scratch: samples to shade as one batch, compacted (their
  // offsets, and the texture inputs of textured ones), the base colours
  // sampled and the colours shaded. raster_tile keeps a record's list of
  // samples here, gathered over its blocks (a small triangle's blocks hold
  // a few samples each) and shaded as one batch:
  // - a textured record's blocks in pt, r..a and rgba, with each block's
  //   place (list_block);
  // - the others' sparse blocks in list_dx, list_dy and list_rgba, with
  //   each sample's pixel in the tile (list_pixel): kept apart from pt
  //   and rgba, and scattered pixel by pixel, both measured faster there.
  static constexpr int kListCap = TexturePoints::kCapacity;
  alignas(64) uint32_t rgba[kListCap];
  struct ListBlock {
    uint64_t pass;  // its samples on the list, in bit order
    int x0, y0;     // the block's top-left pixel (image coordinates)
  };
  ListBlock list_block[kListCap];
  alignas(64) float list_dx[kListCap], list_dy[kListCap];
  uint32_t list_rgba[kListCap];
  alignas(64) int32_t list_pixel[kListCap];
  alignas(64) TexturePoints pt;
  float r[kListCap], g[kListCap], b[kListCap];  // sampled base colour (no alpha: not read)
  // The textured list holds the blocks of consecutive records of one
  // material (raster_tile's flush_textured), sampled as one batch: each
  // record's part of it (a segment) is shaded with its own triangle, the
  // record's SetupTriangle, or, for one set up on demand, its slot of
  // `built`, which the segment keeps (see built).
  struct TexSegment {
    const SetupTriangle* tri;
    int start, n;  // its samples on the list
  };
  static constexpr int kMaxTexSegments = 32;
  TexSegment tex_segment[kMaxTexSegments];
  // A run of short segments shaded in one call (shade_owners, under the
  // headlight Blinn-Phong): their triangles, and each sample's column.
  static_assert(kMaxTexSegments <= OwnerTable::kCapacity);
  OwnerTable tex_owners;
  alignas(64) int32_t tex_owner[kListCap];
  // MSAA batch shading: where each shading point's colour goes (its pixel's
  // first sample and the samples that passed; SSAA: the sample itself).
  uint8_t* target[kBlockPixels];
  uint32_t target_samples[kBlockPixels];
  // The SetupTriangle of the record being drawn, when it is kept for setup
  // on demand (built once a sample of it passes the depth test), in slot
  // built_at of a ring. A textured segment keeps its record's slot, and the
  // next record builds into the next one: the segments since the last
  // flush hold at most kMaxTexSegments slots, so the slot built into is
  // never one of theirs (no copy of the 320 bytes a record).
  SetupTriangle built[kMaxTexSegments + 1];
  int built_at = 0;
  // Deferred shading (raster_tile's `defer`): a batch-shaded record's
  // samples that pass the depth test take their pixels (owner: an index
  // into deferred[], where `owned` has the pixel's bit), and the tile's
  // pixels are shaded once, by their last owners, when the tile is done or
  // before a record that writes colour another way (resolve). A block whose
  // owned pixels all have one owner has it in block_owner (else kMixed).
  // resolve's lists, one of each per owner: its blocks of its own (head,
  // next_block), and its parts of mixed blocks (part_head, parts: a
  // block's pixels of one owner).
  struct Deferred {
    const FrontEndChunk* ch;
    const BinRecord* rec;
  };
  static constexpr int kMaxDeferred = kMaxDeferredOwners;
  // (head, next_block and live hold owner and block indices in int16_t.)
  static_assert(kMaxDeferred <= 32768 && kBlocksPerTile <= 32768);
  Deferred deferred[kMaxDeferred];
  int deferred_n = 0;
  alignas(64) uint32_t owner[kTileSize * kTileSize];  // block-linear, as z
  uint64_t owned[kBlocksPerTile];
  static constexpr int32_t kMixed = -1;
  int32_t block_owner[kBlocksPerTile];
  int16_t head[kMaxDeferred];
  int16_t next_block[kBlocksPerTile];
  struct Part {
    uint64_t mask;
    int32_t block;
    int32_t next;  // the owner's next part, or -1
  };
  int32_t part_head[kMaxDeferred];
  int16_t live[kMaxDeferred];  // resolve's owners with a part, in order
  Part parts[kTileSize * kTileSize];  // at most one a pixel
  // resolve's owners under the headlight Blinn-Phong (shade_owners_serves):
  // their sparse samples on one list (list_dx, list_dy, list_pixel), each
  // with its owner's column of owner_table (list_owner), shaded in one
  // call, the vectors full across owners.
  alignas(64) int32_t list_owner[kListCap];
  OwnerTable owner_table;
  // raster_tile's last tile, whose colour and depths (color, z) are still
  // to be written to *pending_fb (write_out): -1 when none. Deferred until
  // the thread has claimed its next tile, because the claim (an atomic
  // read-modify-write) waits for the streaming stores before it to drain.
  int pending_tile = -1;
  Framebuffer* pending_fb = nullptr;
  // Visibility rendering leaves the colour the background: `color` is then
  // not filled, and write_out streams this value instead.
  bool color_is_clear = false;
  uint32_t clear_color = 0;
};

void touched_tile_span(const BinRecord& r, const SampleBox& box, int ty, int width, int height, int& lo, int& hi) {
  constexpr int64_t kTileFixed = int64_t{kTileSize} * kSubpixelScale;
  lo = box.min_x / kTileSize;
  hi = box.max_x / kTileSize;
  const int64_t py0 = int64_t(ty) * kTileFixed;
  const int64_t py1 = int64_t(std::min(height, (ty + 1) * kTileSize)) * kSubpixelScale;
  for (int k = 0; k < 3 && lo <= hi; ++k) {
    const int k1 = k == 2 ? 0 : k + 1;
    const int64_t dx = int64_t(r.x[k1]) - r.x[k], dy = int64_t(r.y[k1]) - r.y[k];
    // E at the tile corner that maximises it (edges_reach), y part first.
    const int64_t ey = dx * ((dx > 0 ? py1 : py0) - r.y[k]);
    if (dy > 0) {
      // Corner x = tx * kTileFixed: ey - dy (tx kTileFixed - xa) >= 0.
      const int64_t q = floor_div64(ey + dy * r.x[k], dy * kTileFixed);  // |q| < 2^35: clamped before narrowing
      hi = int(std::clamp<int64_t>(q, int64_t(lo) - 1, hi));
    } else if (dy < 0) {
      // Corner x = (tx + 1) kTileFixed (the last column's is clipped to the
      // image, smaller: tested exactly below): ey - dy ((tx + 1) kTileFixed - xa) >= 0.
      const int64_t q = ceil_div64(-dy * r.x[k] - ey, -dy * kTileFixed) - 1;
      lo = int(std::clamp<int64_t>(q, lo, int64_t(hi) + 1));
    } else if (ey < 0) {
      hi = lo - 1;
    }
  }
  const int last = (width - 1) / kTileSize;
  if (lo <= hi && hi == last && (last + 1) * kTileSize > width &&
      !edges_reach(r, last * kTileSize, ty * kTileSize, width, std::min(height, (ty + 1) * kTileSize)))
    --hi;
}

TiledPath::TiledPath() = default;
TiledPath::~TiledPath() = default;

void TiledPath::begin_bins(int width, int height, int sample_lo, int sample_hi) {
  width_ = width;
  height_ = height;
  sample_lo_ = sample_lo;
  sample_hi_ = sample_hi;
  tiles_x_ = (width + kTileSize - 1) / kTileSize;
  tiles_y_ = (height + kTileSize - 1) / kTileSize;
}

void TiledPath::bin_chunk(FrontEndChunk& ch, ChunkRecords& cr) const {
  const size_t tiles = size_t(tiles_x_) * size_t(tiles_y_);
  const int width = width_, height = height_;
  // fn(tile index) for every tile of r's bounding box that its edges reach
  // (for a triangle over more than two tiles, touched_tile_span row by row:
  // a large one is not binned, and then walked block by block, where it
  // covers nothing). The count and the fill below make the same calls.
  auto for_each_touched_tile = [&](const BinRecord& r, auto&& fn) {
    const SampleBox box = box_of(r);
    const int tx_lo = box.min_x / kTileSize, tx_hi = box.max_x / kTileSize;
    const int ty_lo = box.min_y / kTileSize, ty_hi = box.max_y / kTileSize;
    const bool test = (tx_hi - tx_lo) + (ty_hi - ty_lo) >= 2;
    for (int ty = ty_lo; ty <= ty_hi; ++ty) {
      int lo = tx_lo, hi = tx_hi;
      if (test) touched_tile_span(r, box, ty, width, height, lo, hi);
      for (int tx = lo; tx <= hi; ++tx) fn(size_t(ty) * size_t(tiles_x_) + size_t(tx));
    }
  };
  ch.bin_start.assign(tiles + 1, 0);
  // Count, prefix-sum, fill: each bin lists its triangles in order, from
  // the records the front end made. record_tiles notes the tile of each
  // triangle inside one (most of them), for the count and the fill.
  static_assert(std::has_single_bit(unsigned(kTileSize)));
  cr.record_tile.resize(cr.records.size());
  const TileGrid grid{width, height, sample_lo_, sample_hi_, tiles_x_, std::countr_zero(unsigned(kTileSize))};
  const size_t n = cr.records.size();
  const BinRecord* records = cr.records.data();
  uint32_t* record_tile = cr.record_tile.data();
  record_tiles(records, n, grid, record_tile);
  // (Through local pointers: stored through, the vectors' own would be
  // read again after every store.)
  uint32_t* start = ch.bin_start.data();
  for (size_t i = 0; i < n; ++i) {
    if (const uint32_t b = record_tile[i]; b != kSeveralTiles) {
      ++start[b + 1];
    } else {
      for_each_touched_tile(records[i], [&](size_t t) { ++start[t + 1]; });
    }
  }
  for (size_t b = 0; b < tiles; ++b) start[b + 1] += start[b];
  ch.bin_items.resize(start[tiles]);
  // Fill from a running cursor per tile (bin_start shifted by one).
  for (size_t b = tiles; b > 0; --b) start[b] = start[b - 1];
  start[0] = 0;
  BinRecord* items = ch.bin_items.data();
  for (size_t i = 0; i < n; ++i) {
    const BinRecord& r = records[i];
    if (record_tile[i] != kSeveralTiles)
      items[start[record_tile[i] + 1]++] = r;
    else
      for_each_touched_tile(r, [&](size_t b) { items[start[b + 1]++] = r; });
  }
}

void TiledPath::finish_bins(const std::vector<FrontEndChunk>& chunks) {
  const size_t tiles = size_t(tiles_x_) * size_t(tiles_y_);
  // Tiles are dealt busiest first (most binned triangles; ties in index
  // order), so that a heavy tile taken last does not leave the other
  // threads idle. Which thread renders a tile never changes its pixels.
  tile_cost_.assign(tiles, 0);
  for (const FrontEndChunk& ch : chunks)
    for (size_t b = 0; b < tiles; ++b) tile_cost_[b] += ch.bin_start[b + 1] - ch.bin_start[b];
  tile_order_.resize(tiles);
  for (size_t b = 0; b < tiles; ++b) tile_order_[b] = uint32_t(b);
  std::sort(tile_order_.begin(), tile_order_.end(), [&](uint32_t a, uint32_t b) {
    return tile_cost_[a] != tile_cost_[b] ? tile_cost_[a] > tile_cost_[b] : a < b;
  });
}

template <class Fn>
void TiledPath::for_each_tile(int threads, ThreadPool& pool, Fn&& fn) {
  while (int(states_.size()) < threads) states_.push_back(std::make_unique<TileState>());
  next_tile_.store(0);
  const int tiles = tiles_x_ * tiles_y_;
  pool.run(threads, [&](int k) {
    TileState& ts = *states_[size_t(k)];
    for (int i = next_tile_.fetch_add(1); i < tiles; i = next_tile_.fetch_add(1))
      fn(int(tile_order_[size_t(i)]), ts, k);
    write_out(ts);
#if defined(__SSE2__)
    _mm_sfence();  // stream_copy's stores, before the join
#endif
  });
}

void TiledPath::raster(const FrameContext& fc, const FrontEnd& front_end, const std::vector<FrontEndChunk>& chunks,
                       int threads, ThreadPool& pool, std::vector<ThreadCounters>& counters) {
  for_each_tile(threads, pool, [&](int tile, TileState& ts, int k) {
    raster_tile(fc, front_end, chunks, tile, ts, counters[size_t(k)]);
  });
}

}  // namespace catmull::detail
#endif  // CATMULL_PIPELINE_TILED_PATH_ONCE_

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {

// The block kernels raster_tile calls (block_kernels.h's, by short names),
// this target's functions called directly, inline.
struct TileKernels {
  static HWY_INLINE uint64_t coverage(const BlockEdge* edges, int count) { return BlockCoverage(edges, count); }
  static HWY_INLINE uint64_t depth(const BlockDepth& args, uint64_t cover, float* z, float zrange[2]) {
    return BlockDepthTest(args, cover, z, zrange);
  }
  static HWY_INLINE int points(int32_t fx, int32_t fy, int32_t pixel0, int32_t pixel_stride, uint64_t pass,
                               float* dx, float* dy, int32_t* pixel) {
    return BlockPoints(fx, fy, pixel0, pixel_stride, pass, dx, dy, pixel);
  }
  static HWY_INLINE void fill(uint32_t* block, uint64_t mask, uint32_t value) { BlockFill(block, mask, value); }
  static HWY_INLINE uint64_t match(const uint32_t* block, uint32_t value) { return BlockMatch(block, value); }
  static HWY_INLINE void fill_rows(uint32_t* out, size_t stride, uint64_t mask, uint32_t value) {
    BlockFillRows(out, stride, mask, value);
  }
  static HWY_INLINE int expand_rows(const uint32_t* src, uint64_t mask, uint32_t* out, size_t stride) {
    return BlockExpandRows(src, mask, out, stride);
  }
  static HWY_INLINE int texture_points(const float* u_plane, const float* v_plane, const float* w_plane, int32_t fx,
                                       int32_t fy, bool perspective, uint64_t pass, TexturePoints* out, int at) {
    return BlockTexturePoints(u_plane, v_plane, w_plane, fx, fy, perspective, pass, out, at);
  }
  static HWY_INLINE void reciprocal(float v0, float dvdx, float dvdy, int32_t fx, int32_t fy, uint64_t mask,
                                    float* out, size_t stride) {
    BlockReciprocal(v0, dvdx, dvdy, fx, fy, mask, out, stride);
  }
};

}  // namespace HWY_NAMESPACE

template <>
void TiledPath::raster_tile_with<HWY_NAMESPACE::TileKernels>(const FrameContext& fc, const FrontEnd& front_end,
                                                             const std::vector<FrontEndChunk>& chunks, int tile,
                                                             TileState& ts, ThreadCounters& counters) const {
  Framebuffer& fb = *fc.fb;
  const RenderOptions& o = *fc.options;
  const int tx0 = (tile % tiles_x_) * kTileSize;
  const int ty0 = (tile / tiles_x_) * kTileSize;
  const int tw = std::min(kTileSize, width_ - tx0);
  const int th = std::min(kTileSize, height_ - ty0);
  // The frame's constants as locals: read through fb, o and fc they were
  // loaded again after every store into the tile (byte stores may alias
  // anything).
  const bool bary_aov = !fb.bary.empty(), normal_aov = !fb.normal.empty(), overdraw_aov = !fb.overdraw.empty();
  const bool depth_write = o.depth_write;
  const bool perspective = fc.perspective;
  const MaterialBinding* const materials = fc.materials;

  // Clear the tile's part of every target (prepare_framebuffer only sized
  // them); the colour and depth are kept in `ts` and written out at the end.
  uint32_t clear_row[kTileSize];
  std::fill(std::begin(clear_row), std::end(clear_row), fc.clear_color);
  for (int y = ty0; y < ty0 + th; ++y) {
    const size_t row = size_t(y) * size_t(width_) + size_t(tx0);
    if (bary_aov) std::fill_n(fb.bary.data() + 2 * row, 2 * tw, 0.0f);
    if (normal_aov) std::fill_n(fb.normal.data() + 3 * row, 3 * tw, 0.0f);
    if (overdraw_aov) std::fill_n(fb.overdraw.data() + row, tw, 0u);
  }
  const float clear = fc.clear_depth;
  size_t total = 0;
  for (const FrontEndChunk& ch : chunks) total += ch.bin_start[size_t(tile) + 1] - ch.bin_start[size_t(tile)];
  const bool depth_aov = !fb.depth.empty(), id_aov = !fb.id.empty();
  if (total == 0) {
    float clear_z[kTileSize], clear_depth[kTileSize];
    uint32_t clear_id[kTileSize];
    std::fill(std::begin(clear_z), std::end(clear_z), clear);
    std::fill(std::begin(clear_depth), std::end(clear_depth), 0.0f);
    std::fill(std::begin(clear_id), std::end(clear_id), kNoTriangle);
    for (int y = ty0; y < ty0 + th; ++y) {
      const size_t row = size_t(y) * size_t(width_) + size_t(tx0);
      stream_copy(fb.color.data() + 4 * row, clear_row, 4 * size_t(tw));
      stream_copy(fb.zbuffer.data() + row, clear_z, sizeof(float) * size_t(tw));
      if (depth_aov) stream_copy(fb.depth.data() + row, clear_depth, sizeof(float) * size_t(tw));
      if (id_aov) stream_copy(fb.id.data() + row, clear_id, sizeof(uint32_t) * size_t(tw));
    }
    return;
  }
  // (Under Shading::kNone nothing writes the colour: not even the blending
  // of transparent surfaces, which fragment_after_depth skips.)
  ts.color_is_clear = o.shading == Shading::kNone;
  ts.clear_color = fc.clear_color;
  for (int y = 0; y < th; ++y) {
    if (!ts.color_is_clear) std::memcpy(ts.color + 4 * kTileSize * y, clear_row, 4 * size_t(tw));
    if (depth_aov) std::fill_n(ts.depth + kTileSize * y, tw, 0.0f);
    if (id_aov) std::fill_n(ts.id + kTileSize * y, tw, kNoTriangle);
  }
  // A pixel's slots in the tile's colour, depth and id.
  auto tile_index = [&](int x, int y) { return size_t(y - ty0) * kTileSize + size_t(x - tx0); };
  auto color_at = [&](int x, int y) { return ts.color + 4 * tile_index(x, y); };
  auto depth_at = [&](int x, int y) { return depth_aov ? ts.depth + tile_index(x, y) : nullptr; };
  auto aov_at = [&](int x, int y) {
    return AovSlots{depth_at(x, y), id_aov ? ts.id + tile_index(x, y) : nullptr};
  };
  const HWY_NAMESPACE::TileKernels kernels;  // (this target's, inline)
  // The id AOV of the pixels `pass` of the block at (x0, y0).
  auto write_ids = [&](int x0, int y0, uint64_t pass, uint32_t id) {
    if (id_aov) kernels.fill_rows(ts.id + tile_index(x0, y0), size_t(kTileSize), pass, id);
  };

  fill_floats(ts.z, std::size(ts.z), clear);  // (std::fill: 16-byte stores on baseline x86-64)
  for (int b = 0; b < kBlocksPerTile; ++b) {
    const int bx = b % kTileBlocks, by = b / kTileBlocks;
    const int cols = std::clamp(tw - bx * kBlockSize, 0, kBlockSize);
    const int rows = std::clamp(th - by * kBlockSize, 0, kBlockSize);
    ts.valid[b] = valid_mask(cols, rows);
    // A block outside the image (a partial tile's) never gets a sample: its
    // range is empty, so that the tile's range is over all 64 (tile_range).
    ts.zmin[b] = ts.valid[b] ? clear : INFINITY;
    ts.zmax[b] = ts.valid[b] ? clear : -INFINITY;
  }
  ts.tile_min = ts.tile_max = clear;
  ts.range_dirty = false;

  // Hierarchical Z cannot skip samples whose coverage must be counted per
  // pixel (the overdraw AOV counts every covered sample, at any depth).
  const bool hiz = !overdraw_aov;
  const bool count_hidden_fragments = o.count_hidden_fragments;
  const DepthFunc func = fc.depth_func;
  const bool shade = o.shading != Shading::kNone;
  // The eye-depth AOV alone (no bary, no normal), perspective camera: SIMD.
  const bool simd_eye_depth = depth_aov && !bary_aov && !normal_aov && !o.ndc && !fc.ortho;

  // The batch shader's job for triangle `full` under the frame's shading.
  auto batch_of = [&](const SetupTriangle& full) {
    ShadeBatch sb;
    sb.tri = &full;
    sb.mode = o.shading;
    sb.perspective = perspective;
    sb.lighting = &fc.lighting;
    return sb;
  };
  // Record t's SetupTriangle: its chunk's, or, kept for setup on demand,
  // its slot of ts.built, which `build` fills the first time a sample passes.
  auto full_of = [&](const FrontEndChunk& ch, const BinRecord& t) -> const SetupTriangle& {
    return t.index == kSetupOnDemand ? ts.built[ts.built_at] : full_triangle(ch, t);
  };
  auto build = [&](const BinRecord& t, bool& built) {
    if (built) return;
    front_end.setup_on_demand(t, ts.built[ts.built_at]);
    built = true;
    ++counters.setups;
  };
  // The untextured list's first n samples (ts.list_dx, list_dy: offsets;
  // list_pixel: where each goes in the tile) shaded and written.
  auto shade_list = [&](const ShadeBatch& sb, int n) {
    shade_batch(sb, ts.list_dx, ts.list_dy, n, ts.list_rgba);
    for (int i = 0; i < n; ++i) std::memcpy(ts.color + 4 * size_t(ts.list_pixel[i]), &ts.list_rgba[i], 4);
  };
  // A batch record's passing pixels `pass` (`count` of them) of the block
  // at (x0, y0), with the block's offsets fx, fy: dense, shaded in place;
  // sparse, onto the record's list (list_n samples so far), which is
  // shaded first when it is full, and by the caller when the record is done.
  auto batch_block = [&](const ShadeBatch& sb, int32_t fx, int32_t fy, uint64_t pass, int count, int x0, int y0,
                         int& list_n) {
    if (count > kBlockPixels / 2) {
      shade_block(sb, fx, fy, pass, color_at(x0, y0), 4 * size_t(kTileSize));
      return;
    }
    if (list_n > TileState::kListCap - kBlockPixels) {
      shade_list(sb, list_n);
      list_n = 0;
    }
    list_n += kernels.points(fx, fy, int32_t(tile_index(x0, y0)), kTileSize, pass, ts.list_dx + list_n,
                             ts.list_dy + list_n, ts.list_pixel + list_n);
  };

  // The textured list (TileState::TexSegment): tex_n samples in tex_blocks
  // blocks from tex_segments records, all of material tex_mat; tex_open:
  // the last segment is the current record's. Sampled, shaded and written
  // before any other record writes a colour (the next record of another
  // material, a tiny one, the tile's end), so that the colours still land
  // in the records' order. Under deferred shading (`defer`, below) the
  // resolve fills it instead, from the textured owners' pixels.
  int tex_n = 0, tex_blocks = 0, tex_segments = 0;
  const MaterialBinding* tex_mat = nullptr;
  bool tex_open = false;
  auto flush_textured = [&] {
    tex_open = false;
    if (tex_n == 0) return;
    // (No alpha: the batch shaders do not read it.)
    sample_batch(*tex_mat->base_color.texture, tex_mat->base_color.sampler, tex_n, ts.pt.u, ts.pt.v, ts.pt.dudx,
                 ts.pt.dvdx, ts.pt.dudy, ts.pt.dvdy, ts.r, ts.g, ts.b, nullptr);
    // Each segment with its own triangle; under the headlight Blinn-Phong
    // a run of consecutive short ones (a small triangle's few samples, or
    // a large one's corner of the tile: most segments, few samples) in one
    // call with per-sample triangle values, which costs more a vector but
    // saves a call's set-up and a part-empty vector a segment.
    auto with_texture = [&](ShadeBatch tb, int start) {
      tb.tex_r = ts.r + start;
      tb.tex_g = ts.g + start;
      tb.tex_b = ts.b + start;
      tb.tex_w = perspective ? ts.pt.w + start : nullptr;  // (block_texture_points' 1 / (1/w))
      return tb;
    };
    const bool runs = shade_owners_serves(batch_of(*ts.tex_segment[0].tri));
    constexpr int kShortSegment = 32;
    for (int k = 0; k < tex_segments;) {
      const TileState::TexSegment& seg = ts.tex_segment[k];
      int end = k;
      if (runs)
        while (end < tex_segments && ts.tex_segment[end].n < kShortSegment) ++end;
      if (end - k >= 2) {
        ts.tex_owners.count = 0;
        int n = 0;
        for (int j = k; j < end; ++j) {
          const TileState::TexSegment& sj = ts.tex_segment[j];
          if (sj.n == 0) continue;  // (owner columns step by one)
          std::fill_n(ts.tex_owner + sj.start, sj.n, add_owner(ts.tex_owners, *sj.tri));
          n += sj.n;
        }
        shade_owners(with_texture(batch_of(*seg.tri), seg.start), ts.tex_owners, ts.tex_owner + seg.start,
                     ts.pt.dx + seg.start, ts.pt.dy + seg.start, n, ts.rgba + seg.start);
        k = end;
        continue;
      }
      shade_batch(with_texture(batch_of(*seg.tri), seg.start), ts.pt.dx + seg.start, ts.pt.dy + seg.start, seg.n,
                  ts.rgba + seg.start);
      ++k;
    }
    // The colours back to their blocks' pixels, in the records' order.
    int n = 0;
    for (int k = 0; k < tex_blocks; ++k) {
      const TileState::ListBlock& lb = ts.list_block[k];
      n += kernels.expand_rows(&ts.rgba[n], lb.pass, reinterpret_cast<uint32_t*>(color_at(lb.x0, lb.y0)),
                               size_t(kTileSize));
    }
    tex_n = tex_blocks = tex_segments = 0;
    tex_mat = nullptr;
  };
  // A record's segment of the textured list, open (flush_textured, when
  // the list is full, first) before its points are written: `full` is its
  // triangle, `mat` the list's material.
  auto open_tex_segment = [&](const SetupTriangle& full, const MaterialBinding& mat) {
    if (tex_n > TileState::kListCap - kBlockPixels) flush_textured();
    if (tex_open) return;
    if (tex_segments == TileState::kMaxTexSegments) flush_textured();
    // (Set up on demand: the segment keeps the record's slot.)
    if (&full == &ts.built[ts.built_at]) ts.built_at = (ts.built_at + 1) % (TileState::kMaxTexSegments + 1);
    ts.tex_segment[tex_segments++] = TileState::TexSegment{&full, tex_n, 0};
    tex_mat = &mat;
    tex_open = true;
  };
  // Block (x0, y0)'s samples `pass` (count of them, just written at tex_n)
  // on the open segment.
  auto add_tex_block = [&](int x0, int y0, uint64_t pass, int count) {
    ts.list_block[tex_blocks++] = TileState::ListBlock{pass, x0, y0};
    ts.tex_segment[tex_segments - 1].n += count;
    tex_n += count;
  };
  // A textured record's samples `pass` of block (x0, y0), whose offsets
  // from the record's vertex 0 are fx, fy: its uv, derivatives and w onto
  // the textured list. Returns how many.
  auto tex_block = [&](const SetupTriangle& full, const MaterialBinding& mat, int32_t fx, int32_t fy, uint64_t pass,
                       int x0, int y0) {
    open_tex_segment(full, mat);
    const int n = kernels.texture_points(&full.var[kVarUv].v0, &full.var[kVarUv + 1].v0, &full.inv_w.v0, fx, fy,
                                         perspective, pass, &ts.pt, tex_n);
    add_tex_block(x0, y0, pass, n);
    return n;
  };

  // A base-colour texture under a built-in shader: uv and derivatives per
  // sample (uv_frame), then the batch sampler and the batch shader.
  auto textured_batch = [&](const MaterialBinding& mat) {
    return shade && !mat.alpha_mask && !mat.transparent && can_shade_batch(o.shading) && bool(mat.base_color) &&
           mat.needs_uv_derivatives;
  };
  // Deferred shading. A pixel's colour is its last depth-passing writer's,
  // and the batch shader's colour is a function of the triangle and the
  // pixel alone, so the records that shade as a batch (opaque, untextured,
  // a built-in shader) only take their pixels, and each pixel is shaded
  // once, by its owner at the end: an overwritten sample is never shaded
  // and a triangle that keeps no pixel is never set up. Not with an AOV
  // that reads the triangle per sample (depth, bary, normal). The records
  // of an opaque material with a base-colour texture under a built-in
  // shader are deferred too: their uv and derivatives at a pixel are a
  // function of the triangle and the pixel's quad alone (the quad lies in
  // the pixel's 8x8 block), so a pixel's colour is the same sampled at the
  // end, through the textured list, as at once.
  const bool defer = shade && can_shade_batch(o.shading) && !depth_aov && !bary_aov && !normal_aov;
  std::fill(std::begin(ts.owned), std::end(ts.owned), uint64_t{0});
  ts.deferred_n = 0;
  // The owned pixels shaded by their owners, owner by owner: a block of one
  // owner goes on that owner's list, a mixed block is split into its
  // owners' parts (block_match), each on its owner's list; then each
  // owner's part of a block is shaded as the blocks' own path does
  // (batch_block). (Which
  // pixels are shaded together, and in which order, changes no colour:
  // each is its own lane.)
  auto resolve = [&] {
    const int n = ts.deferred_n;
    if (n == 0) return;
    std::fill_n(ts.head, n, int16_t{-1});
    std::fill_n(ts.part_head, n, int32_t{-1});
    int parts = 0;
    for (int b = 0; b < kBlocksPerTile; ++b) {
      if (ts.owned[b] == 0) continue;
      if (const int32_t whole = ts.block_owner[b]; whole != TileState::kMixed) {
        ts.next_block[b] = ts.head[whole];
        ts.head[whole] = int16_t(b);
        continue;
      }
      // Two owners at a time, the first and the last pixel's: each match
      // waited on the one before it (its owner is a pixel left by it), and
      // a mixed block has a few owners (the built-in scene's: 2 in 42%, 3
      // in 15%, 5 or more in 35%). (An owner's parts stay in block order:
      // each block gives it at most one.)
      const uint32_t* owners = ts.owner + size_t(b) * kBlockPixels;
      auto add_part = [&](uint32_t id, uint64_t mask) {
        ts.parts[parts] = TileState::Part{mask, b, ts.part_head[id]};
        ts.part_head[id] = parts++;
      };
      for (uint64_t rest = ts.owned[b]; rest;) {
        const uint32_t first = owners[std::countr_zero(rest)], last = owners[kBlockPixels - 1 - std::countl_zero(rest)];
        const uint64_t first_mask = kernels.match(owners, first) & rest;
        add_part(first, first_mask);
        rest &= ~first_mask;
        if (last == first) continue;
        const uint64_t last_mask = kernels.match(owners, last) & rest;
        add_part(last, last_mask);
        rest &= ~last_mask;
      }
    }
    // Under the headlight Blinn-Phong, one list for all owners
    // (shade_owners): shared_n samples, of the owners in owner_table.
    // (frame_batch: the frame's mode and lighting; its triangle is not read.)
    const ShadeBatch frame_batch = batch_of(ts.built[0]);
    const bool one_list = shade_owners_serves(frame_batch);
    int shared_n = 0;
    ts.owner_table.count = 0;
    auto shade_shared = [&] {
      if (shared_n) {
        shade_owners(frame_batch, ts.owner_table, ts.list_owner, ts.list_dx, ts.list_dy, shared_n, ts.list_rgba);
        for (int k = 0; k < shared_n; ++k) std::memcpy(ts.color + 4 * size_t(ts.list_pixel[k]), &ts.list_rgba[k], 4);
      }
      shared_n = 0;
      ts.owner_table.count = 0;
    };
    // The owners that kept a pixel, in order (under overdraw most of the
    // deferred records kept none).
    int live_n = 0;
    for (int i = 0; i < n; ++i)
      if (ts.head[i] >= 0 || ts.part_head[i] >= 0) ts.live[live_n++] = i;
    // Setup on demand reads the mesh out of order: its lines are asked for
    // a few owners ahead (the indices 16 ahead, what they point to 6).
    auto prefetch = [&](int j, int step) {
      if (j >= live_n) return;
      const BinRecord& t = *ts.deferred[ts.live[j]].rec;
      if (t.index == kSetupOnDemand) front_end.prefetch_setup(t, step);
    };
    for (int j = 0; j < 16; ++j) prefetch(j, 0);
    for (int j = 0; j < 6; ++j) prefetch(j, 1);
    for (int j = 0; j < live_n; ++j) {
      prefetch(j + 16, 0);
      prefetch(j + 6, 1);
      const int i = ts.live[j];
      const BinRecord& t = *ts.deferred[i].rec;
      bool built = t.index != kSetupOnDemand;
      build(t, built);
      const SetupTriangle& full = full_of(*ts.deferred[i].ch, t);
      const ShadeBatch sb = batch_of(full);
      // A textured owner's parts go on the textured list, in a segment of
      // its own (one list while the material stays the same).
      const MaterialBinding& mat = materials[t.mesh];
      const bool textured_owner = bool(mat.base_color);
      tex_open = false;
      if (textured_owner && tex_n != 0 && &mat != tex_mat) flush_textured();
      int list_n = 0;
      int column = -1;  // one_list: the owner's column of owner_table, once it has one
      auto shade_part = [&](int b, uint64_t pass) {
        const int count = bit_count(pass);
        counters.deferred_skipped -= uint64_t(count);
        const int x0 = tx0 + b % kTileBlocks * kBlockSize, y0 = ty0 + b / kTileBlocks * kBlockSize;
        const int32_t fx = int32_t(sample_fixed(x0) - t.x[0]), fy = int32_t(sample_fixed(y0) - t.y[0]);
        if (textured_owner) {
          tex_block(full, mat, fx, fy, pass, x0, y0);
          return;
        }
        if (!one_list || count > kBlockPixels / 2) {
          batch_block(sb, fx, fy, pass, count, x0, y0, list_n);
          return;
        }
        // (A full list or table is shaded first; the owner then takes a
        // column of the emptied table.)
        if (shared_n > TileState::kListCap - kBlockPixels ||
            (column < 0 && ts.owner_table.count == OwnerTable::kCapacity)) {
          shade_shared();
          column = -1;
        }
        if (column < 0) column = add_owner(ts.owner_table, full);
        const int got = kernels.points(fx, fy, int32_t(tile_index(x0, y0)), kTileSize, pass, ts.list_dx + shared_n,
                                       ts.list_dy + shared_n, ts.list_pixel + shared_n);
        std::fill_n(ts.list_owner + shared_n, got, column);
        shared_n += got;
      };
      for (int b = ts.head[i]; b >= 0; b = ts.next_block[b]) shade_part(b, ts.owned[b]);
      for (int k = ts.part_head[i]; k >= 0; k = ts.parts[k].next) shade_part(ts.parts[k].block, ts.parts[k].mask);
      if (list_n) shade_list(sb, list_n);
    }
    shade_shared();
    flush_textured();
    std::fill(std::begin(ts.owned), std::end(ts.owned), uint64_t{0});
    ts.deferred_n = 0;
  };
  // Record t's index in ts.deferred, given it at its first owned pixel
  // (`index` < 0 until then).
  auto owner_index = [&](const FrontEndChunk& ch, const BinRecord& t, int& index) {
    if (index < 0) {
      if (ts.deferred_n == TileState::kMaxDeferred) resolve();
      index = ts.deferred_n++;
      ts.deferred[index] = TileState::Deferred{&ch, &t};
    }
    return uint32_t(index);
  };
  // Block b's pixels `pass` (a nonempty mask, `count` pixels) to owner
  // `index`. While one owner has all of a block's owned pixels, block_owner
  // says so and the pixels' owner entries are not written; they are, for
  // every owned pixel, once a second owner comes (a screen-filling layer's
  // blocks are taken whole, and writing 64 entries a block cost a tenth of
  // its frame). A single pixel (the tiny path's) is one store.
  auto write_owner = [&](int b, uint64_t bits, uint32_t index) {
    uint32_t* block = ts.owner + size_t(b) * kBlockPixels;
    if ((bits & (bits - 1)) == 0) {
      block[std::countr_zero(bits)] = index;
    } else {
      kernels.fill(block, bits, index);
    }
  };
  auto own = [&](int b, uint64_t pass, int count, uint32_t index) {
    counters.deferred_skipped += uint64_t(count);
    const uint64_t others = ts.owned[b] & ~pass;
    ts.owned[b] |= pass;
    if (others == 0) {
      ts.block_owner[b] = int32_t(index);  // every owned pixel is index's
      return;
    }
    if (ts.block_owner[b] == int32_t(index)) return;  // still so
    if (ts.block_owner[b] != TileState::kMixed) {
      write_owner(b, others, uint32_t(ts.block_owner[b]));
      ts.block_owner[b] = TileState::kMixed;
    }
    write_owner(b, pass, index);
  };

  // A tiny triangle's pixels [x_lo, x_hi] x [y_lo, y_hi] of this tile, one
  // by one: visibility rendering of an opaque material from the record
  // alone; the batch shader's materials with their passing pixels shaded
  // as one batch (shade_batch, as the blocks' sparse case); anything else
  // through fragment_after_depth. The blocks' depth ranges grow to take
  // the new depths (no longer the exact range: hierarchical Z stays
  // conservative).
  auto raster_tiny = [&](const FrontEndChunk& ch, const BinRecord& t, const PixelEdge* e, int x_lo, int y_lo,
                         int x_hi, int y_hi) {
    const MaterialBinding& mat = materials[t.mesh];
    const bool opaque = !mat.alpha_mask && !mat.transparent;
    const bool record_only = !shade && opaque && (!depth_aov || simd_eye_depth) && !bary_aov && !normal_aov;
    const bool batch = shade && opaque && can_shade_batch(o.shading) && !mat.base_color;
    const bool writes = depth_write && !mat.transparent;
    const SetupTriangle& full = full_of(ch, t);  // (a reference: read only when used)
    bool built = t.index != kSetupOnDemand;
    // (Textured records defer as the batch ones: see `defer`.)
    const bool deferred = defer && (batch || textured_batch(mat));
    int index = -1;  // deferred: t's owner index, once it has one
    int n = 0;  // batch: passing pixels so far, on the untextured list
    for (int y = y_lo; y <= y_hi; ++y) {
      for (int x = x_lo; x <= x_hi; ++x) {
        if (e[0].e00 + e[0].a * x + e[0].b * y < 0 || e[1].e00 + e[1].a * x + e[1].b * y < 0 ||
            e[2].e00 + e[2].a * x + e[2].b * y < 0)
          continue;
        ++counters.fragments;
        if (overdraw_aov) ++fb.overdraw[size_t(y) * size_t(width_) + size_t(x)];
        const int lx = x - tx0, ly = y - ty0;
        const int b = (ly / kBlockSize) * kTileBlocks + lx / kBlockSize;
        float* zslot = ts.z + size_t(b) * kBlockPixels + size_t((ly % kBlockSize) * kBlockSize + lx % kBlockSize);
        // sample_depth, from the record.
        const float dx = offset_x(t, x), dy = offset_y(t, y);
        const float z = std::clamp(t.depth.at(dx, dy) + t.depth_offset, 0.0f, 1.0f);
        if (!depth_passes(func, z, *zslot)) continue;
        if (!record_only && !deferred) build(t, built);
        if (record_only || batch || deferred) {
          if (depth_write) *zslot = z;
          ++counters.shaded;
          if (id_aov) ts.id[tile_index(x, y)] = t.id;
          if (record_only) {
            if (depth_aov) ts.depth[tile_index(x, y)] = 1.0f / t.inv_w.at(dx, dy);  // fragment_aovs' w
          } else if (deferred) {
            own(b, uint64_t{1} << ((ly % kBlockSize) * kBlockSize + lx % kBlockSize), 1, owner_index(ch, t, index));
          } else {
            fragment_aovs(fc, full, x, y, depth_at(x, y));
            ts.list_dx[n] = dx, ts.list_dy[n] = dy, ts.list_pixel[n] = int32_t(tile_index(x, y));
            ++n;
          }
        } else {
          fragment_after_depth(fc, full, x, y, z, zslot, color_at(x, y), aov_at(x, y), counters);
        }
        if (writes) {
          const float v = *zslot;  // (as block_depth_range: NaN widens the range to everything)
          ts.zmin[b] = v == v ? std::min(ts.zmin[b], v) : -INFINITY;
          ts.zmax[b] = v == v ? std::max(ts.zmax[b], v) : INFINITY;
          ts.range_dirty = true;
        }
      }
    }
    if (n > 0) shade_list(batch_of(full), n);
  };

  // The tile's records lie in one run per chunk, each a cache miss to
  // start: their first lines are asked for at once, and each record's
  // successors eight ahead (four left the engine's loop waiting on the
  // record two ahead, which the stored-triangle test below reads: 14% of
  // raster_tile's time).
  for (const FrontEndChunk& ch : chunks) {
    const size_t at = ch.bin_start[size_t(tile)];
    if (at != ch.bin_start[size_t(tile) + 1]) __builtin_prefetch(ch.bin_items.data() + at);
  }
  for (const FrontEndChunk& ch : chunks) {
    const BinRecord* it = ch.bin_items.data() + ch.bin_start[size_t(tile)];
    const BinRecord* end = ch.bin_items.data() + ch.bin_start[size_t(tile) + 1];
    for (; it != end; ++it) {
      if (end - it > 8) __builtin_prefetch(it + 8);
      // A stored SetupTriangle (a shaded soup's) was written by the front
      // end long before and is out of the cache: the lines shading reads
      // are asked for two records ahead (the tiny path shades at once).
      if (shade && end - it > 2 && has_stored_triangle(it[2])) {
        const char* base = reinterpret_cast<const char*>(&full_triangle(ch, it[2]));
        for (int line = 0; line < 5; ++line) __builtin_prefetch(base + 64 * line);
      }
      const BinRecord& t = *it;
      const MaterialBinding& mat = materials[t.mesh];
      const bool textured = textured_batch(mat);
      // The textured list goes on only with another record of its material.
      tex_open = false;
      if (tex_n != 0 && (&mat != tex_mat || !textured)) flush_textured();
      // A record that does not shade as a batch writes (or blends) its
      // colour at once: the pixels owned so far are shaded first.
      if (ts.deferred_n != 0 && (mat.alpha_mask || mat.transparent || (mat.base_color && !(defer && textured))))
        resolve();
      // The three pixel edges, made once they are needed: not for a record
      // hierarchical Z hides (below), unless its samples are counted.
      PixelEdge e[3];
      auto make_edges = [&] {
        for (int k = 0; k < 3; ++k) e[k] = pixel_edge(t, k);
      };

      // Blocks of the tile that the bounding box touches.
      const SampleBox box = box_of(t);
      const int bx_lo = (std::max<int>(box.min_x, tx0) - tx0) / kBlockSize;
      const int bx_hi = (std::min<int>(box.max_x, tx0 + tw - 1) - tx0) / kBlockSize;
      const int by_lo = (std::max<int>(box.min_y, ty0) - ty0) / kBlockSize;
      const int by_hi = (std::min<int>(box.max_y, ty0 + th - 1) - ty0) / kBlockSize;

      // A triangle over at most kTinyPixels pixels of the tile (most of a
      // sub-pixel soup, many of a detailed model) goes pixel by pixel: the
      // edge test, the depth test and fragment_after_depth, the reference
      // path's own steps, without a block kernel over 64 pixels.
      const int px_lo = std::max<int>(box.min_x, tx0), px_hi = std::min<int>(box.max_x, tx0 + tw - 1);
      const int py_lo = std::max<int>(box.min_y, ty0), py_hi = std::min<int>(box.max_y, ty0 + th - 1);
      if ((px_hi - px_lo + 1) * (py_hi - py_lo + 1) <= kTinyPixels) {
        make_edges();
        flush_textured();  // (it writes its colours at once)
        raster_tiny(ch, t, e, px_lo, py_lo, px_hi, py_hi);
        continue;
      }

      // Hidden by hierarchical Z (below): its blocks are not walked. The
      // samples it covers in the tile are counted only when the options ask
      // (count_hidden_fragments), row by row (count_covered: the whole
      // rectangle at once when no edge crosses it).
      auto count_hidden = [&] {
        ++counters.hiz_tiles;
        if (count_hidden_fragments) {
          make_edges();
          counters.fragments += count_covered(edge_fns(e), px_lo, py_lo, px_hi - px_lo + 1, py_hi - py_lo + 1);
        }
      };
      // The record's depth range over its pixels in the tile, for
      // hierarchical Z: once per record (per block it cost about as much as
      // the exact depth test it would save).
      const DepthBounds record_bounds =
          hiz ? depth_bounds(t, px_lo, py_lo, px_hi - px_lo, py_hi - py_lo) : DepthBounds{NAN, NAN};
      // Whole-tile depth test for a triangle over several blocks: its depth
      // range against the tile's stored range.
      const int blocks = (bx_hi - bx_lo + 1) * (by_hi - by_lo + 1);
      if (hiz && blocks > 4) {
        if (ts.range_dirty) {
          tile_range(ts.zmin, ts.zmax, ts.tile_min, ts.tile_max);
          ts.range_dirty = false;
        }
        if (hiz_rejects(func, record_bounds, ts.tile_min, ts.tile_max)) {
          // Over the whole tile (a screen-filling layer's, mostly): every
          // pixel, without the call.
          bool tile_inside = count_hidden_fragments && box.min_x <= tx0 && box.max_x >= tx0 + tw - 1 &&
                             box.min_y <= ty0 && box.max_y >= ty0 + th - 1;
          if (tile_inside) make_edges();
          for (int k = 0; k < 3 && tile_inside; ++k) {
            const PixelEdge& pe = e[k];
            tile_inside &= edge_min(pe.e00 + pe.a * tx0 + pe.b * ty0, pe.a, pe.b, tw - 1, th - 1) >= 0;
          }
          if (!tile_inside) {
            count_hidden();
          } else {
            ++counters.hiz_tiles;
            counters.fragments += uint64_t(tw) * uint64_t(th);
          }
          continue;
        }
      }

      // A triangle over a few blocks, against their stored ranges together:
      // hidden in all of them (a model's back faces behind its front ones,
      // mostly), it is counted as above instead of walked block by block.
      if (hiz && blocks <= 16) {
        float smin = INFINITY, smax = -INFINITY;
        for (int by = by_lo; by <= by_hi; ++by)
          for (int bx = bx_lo; bx <= bx_hi; ++bx) {
            smin = std::min(smin, ts.zmin[by * kTileBlocks + bx]);
            smax = std::max(smax, ts.zmax[by * kTileBlocks + bx]);
          }
        if (hiz_rejects(func, record_bounds, smin, smax)) {
          count_hidden();
          continue;
        }
      }
      make_edges();

      // Batch shading: the built-in shaders of untextured materials, or no
      // colour at all; textures, alpha cutoff and PBR go sample by sample.
      // (Transparent triangles here are Transparency::kUnsorted's: blended
      // sample by sample in fragment_after_depth.)
      const bool batch = !mat.alpha_mask && !mat.transparent &&
                         (!shade || (can_shade_batch(o.shading) && !mat.base_color));
      const bool kernel_writes = depth_write && (batch || textured);

      // The full record, read only once a sample is to be shaded.
      const SetupTriangle& full = full_of(ch, t);
      bool built = t.index != kSetupOnDemand;
      const bool need_full = shade || depth_aov || bary_aov || normal_aov;
      const bool deferred = defer && batch;
      const bool deferred_textured = defer && textured;  // (see `defer`)
      int index = -1;  // deferred: t's owner index, once it has one
      bool want_full = shade && ((textured && !deferred_textured) || (batch && !deferred)) && has_stored_triangle(t);
      ShadeBatch sb = batch_of(full);
      // The record's untextured list (TileState): its blocks' pixels are
      // disjoint and no other record writes them before it is done.
      int list_n = 0;  // samples

      // Each edge at the blocks' top-left pixels, stepped block by block
      // (exact int64), and its smallest and largest offset over a block.
      int64_t e_row[3], step_x[3], step_y[3], off_min[3], off_max[3];
      for (int k = 0; k < 3; ++k) {
        const PixelEdge& pe = e[k];
        e_row[k] = pe.e00 + pe.a * (tx0 + bx_lo * kBlockSize) + pe.b * (ty0 + by_lo * kBlockSize);
        step_x[k] = pe.a * kBlockSize;
        step_y[k] = pe.b * kBlockSize;
        off_min[k] = edge_min(0, pe.a, pe.b, kBlockSize - 1, kBlockSize - 1);
        off_max[k] = edge_max(0, pe.a, pe.b, kBlockSize - 1, kBlockSize - 1);
      }
      for (int by = by_lo; by <= by_hi; ++by) {
        const int y0 = ty0 + by * kBlockSize;
        int64_t e_blk[3] = {e_row[0], e_row[1], e_row[2]};
        for (int k = 0; k < 3; ++k) e_row[k] += step_y[k];
        for (int bx = bx_lo; bx <= bx_hi;
             ++bx, e_blk[0] += step_x[0], e_blk[1] += step_x[1], e_blk[2] += step_x[2]) {
          const int b = by * kTileBlocks + bx;
          const int x0 = tx0 + bx * kBlockSize;
          // Without branches per edge (they mispredict on a model's small
          // triangles): every edge is written, and kept where it crosses.
          BlockEdge crossing[3];
          int crossing_count = 0;
          bool outside = false;
          for (int k = 0; k < 3; ++k) {
            const int64_t e0 = e_blk[k];
            outside |= e0 + off_max[k] < 0;
            // Inside iff e0 + 256 (dx jj - dy ii) >= 0, i.e.
            // dx jj - dy ii >= ceil(-e0 / 256) = -(e0 >> 8), exactly.
            crossing[crossing_count] = BlockEdge{e[k].dx, -e[k].dy, int32_t(e0 >> kSubpixelBits)};
            crossing_count += int(e0 + off_min[k] < 0);
          }
          if (outside) continue;
          // Hierarchical Z per block: first, unless the hidden samples are
          // counted (then after the coverage, below).
          if (hiz && !count_hidden_fragments && hiz_rejects(func, record_bounds, ts.zmin[b], ts.zmax[b])) {
            ++counters.hiz_blocks;
            continue;
          }
          uint64_t cover = ts.valid[b];
          if (crossing_count) cover &= kernels.coverage(crossing, crossing_count);
          if (cover == 0) continue;
          if (want_full) {
            // The record covers a sample: ask for the lines shading reads
            // (the depth test runs while they come).
            const char* base = reinterpret_cast<const char*>(&full);
            for (int line = 0; line < 5; ++line) __builtin_prefetch(base + 64 * line);
            want_full = false;
          }
          counters.fragments += cover == ~uint64_t{0} ? uint64_t(kBlockPixels) : uint64_t(bit_count(cover));
          if (overdraw_aov) {
            for (uint64_t m = cover; m; m &= m - 1) {
              const int p = std::countr_zero(m);
              ++fb.overdraw[size_t(y0 + p / kBlockSize) * size_t(width_) + size_t(x0 + p % kBlockSize)];
            }
          }
          if (hiz && count_hidden_fragments && hiz_rejects(func, record_bounds, ts.zmin[b], ts.zmax[b])) {
            ++counters.hiz_blocks;
            continue;
          }

          float* zb = ts.z + size_t(b) * kBlockPixels;
          BlockDepth args;
          args.v0 = t.depth.v0;
          args.dvdx = t.depth.dvdx;
          args.dvdy = t.depth.dvdy;
          args.offset = t.depth_offset;
          args.fx = int32_t(sample_fixed(x0) - t.x[0]);
          args.fy = int32_t(sample_fixed(y0) - t.y[0]);
          args.func = func;
          args.write = kernel_writes;
          args.clamp = !record_bounds.in_unit;
          float range[2];
          const uint64_t pass = kernels.depth(args, cover, zb, range);
          if (pass == 0) continue;
          // (batch without need_full: no colour or AOV; deferred: built if it keeps a pixel)
          if (!deferred_textured && ((need_full && !deferred) || !batch)) build(t, built);
          if (kernel_writes) {
            ts.zmin[b] = range[0];
            ts.zmax[b] = range[1];
            ts.range_dirty = true;
          }

          if (batch) {
            write_ids(x0, y0, pass, t.id);
            const int passed = bit_count(pass);
            counters.shaded += uint64_t(passed);
            if (!need_full) continue;
            if (deferred) {
              own(b, pass, passed, owner_index(ch, t, index));
              continue;
            }
            if (simd_eye_depth) {
              // The common visibility output: eye depth w of a perspective camera.
              kernels.reciprocal(t.inv_w.v0, t.inv_w.dvdx, t.inv_w.dvdy, args.fx, args.fy, pass, depth_at(x0, y0),
                                 size_t(kTileSize));
            } else if (depth_aov || bary_aov || normal_aov) {
              for (uint64_t m = pass; m; m &= m - 1) {
                const int p = std::countr_zero(m);
                fragment_aovs(fc, full, x0 + p % kBlockSize, y0 + p / kBlockSize,
                              depth_at(x0 + p % kBlockSize, y0 + p / kBlockSize));
              }
            }
            if (!shade) continue;
            batch_block(sb, args.fx, args.fy, pass, passed, x0, y0, list_n);  // (the list: shade_list at the end)
          } else if (textured) {
            write_ids(x0, y0, pass, t.id);
            if (deferred_textured) {
              const int passed = bit_count(pass);
              counters.shaded += uint64_t(passed);
              own(b, pass, passed, owner_index(ch, t, index));
              continue;
            }
            const int n = tex_block(full, mat, args.fx, args.fy, pass, x0, y0);
            if (depth_aov || bary_aov || normal_aov) {
              for (uint64_t m = pass; m; m &= m - 1) {
                const int p = std::countr_zero(m);
                const int x = x0 + p % kBlockSize, y = y0 + p / kBlockSize;
                fragment_aovs(fc, full, x, y, depth_at(x, y));
              }
            }
            counters.shaded += uint64_t(n);
          } else {
            for (uint64_t m = pass; m; m &= m - 1) {
              const int p = std::countr_zero(m);
              const int x = x0 + p % kBlockSize, y = y0 + p / kBlockSize;
              const float z = sample_depth(full, offset_x(full, x), offset_y(full, y));
              fragment_after_depth(fc, full, x, y, z, zb + p, color_at(x, y), aov_at(x, y), counters);
            }
            if (depth_write) {
              block_depth_range(zb, range);
              ts.zmin[b] = range[0];
              ts.zmax[b] = range[1];
              ts.range_dirty = true;
            }
          }
        }
      }
      if (list_n) shade_list(sb, list_n);
    }
  }

  flush_textured();
  resolve();
  // The colour, depths and depth and id AOVs go to the framebuffer when
  // this thread has taken its next tile (write_out).
  ts.pending_tile = tile;
  ts.pending_fb = &fb;
}

namespace HWY_NAMESPACE {

void RasterTileTarget(const TiledPath& path, const FrameContext& fc, const FrontEnd& front_end,
                      const std::vector<FrontEndChunk>& chunks, int tile, TiledPath::TileState& ts,
                      ThreadCounters& counters) {
  path.raster_tile_with<TileKernels>(fc, front_end, chunks, tile, ts, counters);
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(RasterTileTarget);

void TiledPath::raster_tile(const FrameContext& fc, const FrontEnd& front_end,
                            const std::vector<FrontEndChunk>& chunks, int tile, TileState& ts,
                            ThreadCounters& counters) const {
  write_out(ts);  // the previous tile, before ts is reused (here: it is baseline code)
  HWY_DYNAMIC_DISPATCH(RasterTileTarget)(*this, fc, front_end, chunks, tile, ts, counters);
}

void TiledPath::write_out(TileState& ts) const {
  if (ts.pending_tile < 0) return;
  Framebuffer& fb = *ts.pending_fb;
  const int tx0 = (ts.pending_tile % tiles_x_) * kTileSize;
  const int ty0 = (ts.pending_tile / tiles_x_) * kTileSize;
  const int tw = std::min(kTileSize, width_ - tx0);
  const int th = std::min(kTileSize, height_ - ty0);
  ts.pending_tile = -1;
  alignas(16) uint32_t clear_row[kTileSize];
  if (ts.color_is_clear) std::fill(std::begin(clear_row), std::end(clear_row), ts.clear_color);
  // Row by row (a depth row gathered from its blocks first).
  for (int y = 0; y < th; ++y) {
    const size_t row = size_t(ty0 + y) * size_t(width_) + size_t(tx0);
    stream_copy(fb.color.data() + 4 * row,
                ts.color_is_clear ? static_cast<const void*>(clear_row) : ts.color + 4 * kTileSize * size_t(y),
                4 * size_t(tw));
    const float* src = ts.z + size_t(y / kBlockSize) * kTileBlocks * kBlockPixels + size_t(y % kBlockSize) * kBlockSize;
    float* z_out = fb.zbuffer.data() + row;
#if defined(__SSE2__)
    if (tw == kTileSize && reinterpret_cast<uintptr_t>(z_out) % 64 == 0) {
      // A whole row of whole lines (any image width a multiple of 16):
      // streamed straight from the blocks' rows, two blocks a line.
      for (int x = 0; x < kTileSize; x += 2 * kBlockSize) {
        const float* a = src + size_t(x / kBlockSize) * kBlockPixels;
        const float* b = a + kBlockPixels;
        _mm_stream_ps(z_out + x, _mm_load_ps(a));
        _mm_stream_ps(z_out + x + 4, _mm_load_ps(a + 4));
        _mm_stream_ps(z_out + x + 8, _mm_load_ps(b));
        _mm_stream_ps(z_out + x + 12, _mm_load_ps(b + 4));
      }
    } else
#endif
    {
      alignas(16) float z_row[kTileSize];
      for (int x = 0; x < kTileSize; x += kBlockSize)
        std::memcpy(z_row + x, src + size_t(x / kBlockSize) * kBlockPixels, sizeof(float) * kBlockSize);
      stream_copy(z_out, z_row, sizeof(float) * size_t(tw));
    }
    if (!fb.depth.empty()) stream_copy(fb.depth.data() + row, ts.depth + kTileSize * size_t(y), sizeof(float) * size_t(tw));
    if (!fb.id.empty()) stream_copy(fb.id.data() + row, ts.id + kTileSize * size_t(y), sizeof(uint32_t) * size_t(tw));
  }
}

// ---- MSAA / SSAA ---------------------------------------------------------------

namespace {

// One edge of a triangle under MSAA: E at the top-left corner of pixel
// (i, j) is e00 + a * i + b * j (fill-rule bias included), and at sample s
// of that pixel E + off[s] (off[s] = dx sy[s] - dy sx[s], exact).
struct SampleEdge {
  int64_t e00;
  int64_t a, b;  // per pixel in x and y: -256 dy, +256 dx
  int32_t dx, dy;
  int64_t off_lo, off_hi;  // the smallest and largest off[s]
  int64_t off[kMaxSamples];
};

SampleEdge sample_edge(const FrameContext& fc, const BinRecord& t, int k) {
  const int k1 = k == 2 ? 0 : k + 1;
  const Edge e{t.x[k], t.y[k], int64_t(t.x[k1]) - t.x[k], int64_t(t.y[k1]) - t.y[k]};
  SampleEdge se;
  se.e00 = e.eval(0, 0) + (e.top_left() ? 0 : -1);
  se.a = -e.dy * kSubpixelScale;
  se.b = e.dx * kSubpixelScale;
  se.dx = int32_t(e.dx);
  se.dy = int32_t(e.dy);
  se.off_lo = INT64_MAX;
  se.off_hi = INT64_MIN;
  for (int s = 0; s < fc.samples; ++s) {
    se.off[s] = e.dx * fc.sample_y[s] - e.dy * fc.sample_x[s];
    se.off_lo = std::min(se.off_lo, se.off[s]);
    se.off_hi = std::max(se.off_hi, se.off[s]);
  }
  return se;
}

// process_pixel_msaa for the pixels `any` of the 8x8 block at (x0, y0)
// (cover[p]: pixel p's covered samples; zeroed on return) of a triangle
// whose material the batch shader handles (no alpha cutoff, opaque, a
// built-in shader): the same depth test per sample, shading point, counters
// and writes, with the shader run over the block's shading points at once
// (shade_batch, and sample_batch for a base-colour texture: the scalar
// path's values bit for bit, as in raster_tile). Under Shading::kNone only
// the depth test, the z writes and the counters remain.
void msaa_block_batched(const FrameContext& fc, const SetupTriangle& t, const ShadeBatch& sb, int x0, int y0,
                        uint64_t any, uint32_t* cover, TiledPath::TileState& ts, ThreadCounters& counters) {
  Framebuffer& fb = *fc.fb;
  const MaterialBinding& mat = fc.materials[t.mesh];
  const int n = fc.samples;
  const bool write = fc.options->depth_write;
  const bool shade = fc.options->shading != Shading::kNone;
  int points = 0;
  auto flush = [&] {
    if (points == 0) return;
    if (sb.tex_r)
      sample_batch(*mat.base_color.texture, mat.base_color.sampler, points, ts.pt.u, ts.pt.v, ts.pt.dudx, ts.pt.dvdx, ts.pt.dudy,
                   ts.pt.dvdy, ts.r, ts.g, ts.b, nullptr);
    shade_batch(sb, ts.pt.dx, ts.pt.dy, points, ts.rgba);
    for (int i = 0; i < points; ++i)
      for (uint32_t m = ts.target_samples[i]; m; m &= m - 1)
        std::memcpy(ts.target[i] + 4 * __builtin_ctz(m), &ts.rgba[i], 4);
    points = 0;
  };
  // A shading point at offset (dx, dy) of pixel (x, y), whose colour goes
  // to samples `samples` of the pixel at `target`.
  auto add = [&](int x, int y, float dx, float dy, uint8_t* target, uint32_t samples) {
    ts.pt.dx[points] = dx;
    ts.pt.dy[points] = dy;
    ts.target[points] = target;
    ts.target_samples[points] = samples;
    if (sb.tex_r) {
      // base_color_at's uv (interpolate_varyings: q * w per slot), then uv_frame.
      const float w = 1.0f / t.inv_w.at(dx, dy);
      float qu = t.var[kVarUv].at(dx, dy), qv = t.var[kVarUv + 1].at(dx, dy);
      if (fc.perspective) qu *= w, qv *= w;
      ts.pt.w[points] = w;
      const UvFrame f = shading_uv_frame(fc, t, x, y, glm::vec2(qu, qv));
      ts.pt.u[points] = f.uv.x;
      ts.pt.v[points] = f.uv.y;
      ts.pt.dudx[points] = f.dx.x;
      ts.pt.dvdx[points] = f.dx.y;
      ts.pt.dudy[points] = f.dy.x;
      ts.pt.dvdy[points] = f.dy.y;
    }
    if (++points == kBlockPixels) flush();
  };
  for (uint64_t m = any; m; m &= m - 1) {
    const int p = std::countr_zero(m);
    const int x = x0 + p % kBlockSize, y = y0 + p / kBlockSize;
    const uint32_t covered = cover[p];
    cover[p] = 0;
    const size_t px = size_t(y) * size_t(fb.width) + size_t(x);
    float* zs = fb.sample_zbuffer.data() + px * size_t(n);
    uint8_t* cs = fb.sample_color.data() + 4 * px * size_t(n);
    counters.fragments += uint64_t(bit_count(covered));
    float z[kMaxSamples];
    const uint32_t pass = msaa_depth_test(fc, t, x, y, covered, zs, z);
    if (pass == 0) continue;
    if (write) {
      for (uint32_t c = pass; c; c &= c - 1) zs[__builtin_ctz(c)] = z[__builtin_ctz(c)];
    }
    if (!shade) {
      counters.shaded += uint64_t(bit_count(pass));
    } else if (fc.sample_shading) {
      for (uint32_t c = pass; c; c &= c - 1) {
        const int s = __builtin_ctz(c);
        ++counters.shaded;
        ++counters.invocations;
        add(x, y, sample_offset_x(fc, t, x, s), sample_offset_y(fc, t, y, s), cs + 4 * s, 1u);
      }
    } else {
      float dx, dy;
      msaa_shading_point(fc, t, x, y, covered, dx, dy);
      ++counters.invocations;
      counters.shaded += uint64_t(bit_count(pass));
      add(x, y, dx, dy, cs, pass);
    }
  }
  flush();
}

}  // namespace

void TiledPath::raster_msaa(const FrameContext& fc, const std::vector<FrontEndChunk>& chunks, int threads,
                            ThreadPool& pool, std::vector<ThreadCounters>& counters, bool clear_zbuffer) {
  for_each_tile(threads, pool, [&](int tile, TileState& ts, int k) {
    raster_msaa_tile(fc, chunks, tile, clear_zbuffer, ts, counters[size_t(k)]);
  });
}

void TiledPath::raster_msaa_tile(const FrameContext& fc, const std::vector<FrontEndChunk>& chunks, int tile,
                                 bool clear_zbuffer, TileState& ts, ThreadCounters& counters) const {
  Framebuffer& fb = *fc.fb;
  const RenderOptions& o = *fc.options;
  const int n = fc.samples;
  const bool shade = o.shading != Shading::kNone;
  const uint32_t all_samples = n >= 32 ? ~0u : (1u << n) - 1u;
  const int tx0 = (tile % tiles_x_) * kTileSize;
  const int ty0 = (tile / tiles_x_) * kTileSize;
  const int tw = std::min(kTileSize, width_ - tx0);
  const int th = std::min(kTileSize, height_ - ty0);

  // Clear the tile's samples (prepare_framebuffer only sized them), and the
  // single-sample z-buffer when no AOV pass did.
  for (int y = ty0; y < ty0 + th; ++y) {
    const size_t row = size_t(y) * size_t(width_) + size_t(tx0);
    const size_t count = size_t(tw) * size_t(n);
    std::fill_n(fb.sample_zbuffer.data() + row * size_t(n), count, fc.clear_depth);
    uint8_t* c = fb.sample_color.data() + 4 * row * size_t(n);
    for (size_t i = 0; i < count; ++i) std::memcpy(c + 4 * i, &fc.clear_color, 4);
    if (clear_zbuffer) std::fill_n(fb.zbuffer.data() + row, tw, fc.clear_depth);
  }

  // Per block pixel, the samples the current triangle covers (0 between blocks).
  uint32_t mask[kBlockPixels] = {};
  for (const FrontEndChunk& ch : chunks) {
    const BinRecord* it = ch.bin_items.data() + ch.bin_start[size_t(tile)];
    const BinRecord* end = ch.bin_items.data() + ch.bin_start[size_t(tile) + 1];
    for (; it != end; ++it) {
      const BinRecord& t = *it;
      const SetupTriangle& full = full_triangle(ch, t);
      const MaterialBinding& mat = fc.materials[t.mesh];
      const SampleEdge e[3] = {sample_edge(fc, t, 0), sample_edge(fc, t, 1), sample_edge(fc, t, 2)};
      // Batch shading for what raster_tile batches (the built-in shaders of
      // opaque materials without alpha cutoff, base-colour texture or not,
      // or no colour at all); everything else goes pixel by pixel through
      // process_pixel_msaa.
      const bool batch = !mat.alpha_mask && !mat.transparent && (!shade || can_shade_batch(o.shading));
      const bool textured = shade && batch && bool(mat.base_color);
      ShadeBatch sb;
      sb.tri = &full;
      sb.mode = o.shading;
      sb.perspective = fc.perspective;
      sb.lighting = &fc.lighting;
      if (textured) {
        sb.tex_r = ts.r;
        sb.tex_g = ts.g;
        sb.tex_b = ts.b;
        sb.tex_w = fc.perspective ? ts.pt.w : nullptr;  // (add's 1 / (1/w))
      }
      const SampleBox box = box_of(t);
      const int bx_lo = (std::max<int>(box.min_x, tx0) - tx0) / kBlockSize;
      const int bx_hi = (std::min<int>(box.max_x, tx0 + tw - 1) - tx0) / kBlockSize;
      const int by_lo = (std::max<int>(box.min_y, ty0) - ty0) / kBlockSize;
      const int by_hi = (std::min<int>(box.max_y, ty0 + th - 1) - ty0) / kBlockSize;
      for (int by = by_lo; by <= by_hi; ++by) {
        const int y0 = ty0 + by * kBlockSize;
        const int rows = std::min(kBlockSize, ty0 + th - y0);
        for (int bx = bx_lo; bx <= bx_hi; ++bx) {
          const int x0 = tx0 + bx * kBlockSize;
          const uint64_t valid = valid_mask(std::min(kBlockSize, tx0 + tw - x0), rows);
          // Over every sample of the block at once: an edge that rejects
          // them all, or accepts them all (then it is left out below).
          int64_t e0[3];
          int partial[3];
          int partial_count = 0;
          bool outside = false;
          for (int k = 0; k < 3; ++k) {
            const SampleEdge& se = e[k];
            e0[k] = se.e00 + se.a * x0 + se.b * y0;
            if (edge_max(e0[k], se.a, se.b, kBlockSize - 1, kBlockSize - 1) + se.off_hi < 0) {
              outside = true;
              break;
            }
            if (edge_min(e0[k], se.a, se.b, kBlockSize - 1, kBlockSize - 1) + se.off_lo >= 0) continue;
            partial[partial_count++] = k;
          }
          if (outside) continue;
          uint64_t any = 0;
          if (partial_count == 0) {
            any = valid;
            for (uint64_t m = valid; m; m &= m - 1) mask[std::countr_zero(m)] = all_samples;
          } else {
            // Sample by sample: the same accept and reject, then the SIMD
            // coverage of the edges that cross the block at that sample,
            // reduced to 32 bits as in raster_tile (BlockEdge).
            for (int s = 0; s < n; ++s) {
              BlockEdge crossing[3];
              int crossing_count = 0;
              bool out = false;
              for (int i = 0; i < partial_count; ++i) {
                const SampleEdge& se = e[partial[i]];
                const int64_t es = e0[partial[i]] + se.off[s];  // at sample s of the block's pixel (0, 0)
                if (edge_max(es, se.a, se.b, kBlockSize - 1, kBlockSize - 1) < 0) {
                  out = true;
                  break;
                }
                if (edge_min(es, se.a, se.b, kBlockSize - 1, kBlockSize - 1) >= 0) continue;
                crossing[crossing_count++] = BlockEdge{se.dx, -se.dy, int32_t(es >> kSubpixelBits)};
              }
              if (out) continue;
              uint64_t cover = valid;
              if (crossing_count) cover &= block_coverage(crossing, crossing_count);
              any |= cover;
              const uint32_t bit = 1u << s;
              for (uint64_t m = cover; m; m &= m - 1) mask[std::countr_zero(m)] |= bit;
            }
          }
          if (batch) {
            msaa_block_batched(fc, full, sb, x0, y0, any, mask, ts, counters);
          } else {
            for (uint64_t m = any; m; m &= m - 1) {
              const int p = std::countr_zero(m);
              process_pixel_msaa(fc, full, x0 + p % kBlockSize, y0 + p / kBlockSize, mask[p], counters);
              mask[p] = 0;
            }
          }
        }
      }
    }
  }
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
