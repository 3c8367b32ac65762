// The fast path's raster stage: triangles binned into 128x128 tiles, tiles
// dealt to threads, and inside a tile each triangle walked 8x8 block by 8x8
// block (whole-block accept and reject from the 64-bit edge functions, SIMD
// coverage for the blocks an edge crosses, hierarchical Z per block and per
// tile, SIMD depth test, batch shading). A tile sees its triangles in
// submission order (the chunks in order, each chunk's bin in order), so the
// image cannot depend on the thread count or on which thread took a tile.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "pipeline/fragment.h"
#include "pipeline/front_end.h"
#include "threading/pool.h"

namespace catmull::detail {

// Tiles of 128 x 128 pixels, 256 blocks of 8 x 8. Against 64 x 64 (the
// size llvmpipe bins into) a small triangle straddles a tile border half
// as often, and every per-tile cost (the walk over the chunks' bins, the
// resolve, a hidden layer's whole-tile rejection) comes a quarter as
// often: the engine's frame walks 9% fewer records and sets up 9% fewer
// triangles on demand, and takes 0.94 of the time at 2 threads (the
// built-in scene 0.95, the 50 layers 0.65; docs/PERFORMANCE.md, seventh
// session). 256 measured the same as 128, with four times the per-thread
// tile state.
inline constexpr int kTileSize = 128;
// A tile's deferred owners at most: one a pixel (TiledPath's resolve
// shades them all when the list is full).
inline constexpr int kMaxDeferredOwners = kTileSize * kTileSize;

// The tiles of tile row `ty` that triangle r reaches (edges_reach: no edge
// negative over the whole tile, the tile clipped to the width x height
// image), within its bounding box `box`: [lo, hi], empty when lo > hi. Each edge
// is linear in the tile column, so the tiles it allows form a half-line and
// the three meet in one interval, found without testing tile by tile.
void touched_tile_span(const BinRecord& r, const SampleBox& box, int ty, int width, int height, int& lo, int& hi);

class TiledPath {
 public:
  TiledPath();
  ~TiledPath();

  // Binning, in three steps: begin_bins sets the frame's width x height
  // image, whose pixels' samples lie at [sample_lo, sample_hi]
  // (SetupParams); bin_chunk bins one chunk's records into its tiles (on
  // any thread, one call per chunk: the front end calls it on the thread
  // that set the chunk up, while its records are in that core's cache,
  // ChunkHook); finish_bins, once every chunk is binned, orders
  // the tiles for raster().
  void begin_bins(int width, int height, int sample_lo, int sample_hi);
  void bin_chunk(FrontEndChunk& chunk, ChunkRecords& records) const;
  void finish_bins(const std::vector<FrontEndChunk>& chunks);

  // Rasterizes, depth-tests and shades every tile into fc.fb; adds the
  // fragment counters to `counters` (one per thread). `front_end` (whose
  // chunks these are) builds the records kept for setup on demand.
  void raster(const FrameContext& fc, const FrontEnd& front_end, const std::vector<FrontEndChunk>& chunks,
              int threads, ThreadPool& pool, std::vector<ThreadCounters>& counters);

  // The MSAA / SSAA colour pass (fc.samples > 1), tiles dealt to threads as
  // in raster(). Per tile: the tile's samples are cleared (and fb.zbuffer
  // too with `clear_zbuffer`: no single-sample pass ran before); for each
  // binned triangle in order, each 8x8 block of its bounding box gets every
  // pixel's sample mask from the edge functions at the sample positions
  // (whole-block accept and reject over all samples, else block_coverage
  // once per sample position), and every covered pixel goes through
  // process_pixel_msaa (or, for the materials raster() batch-shades, the
  // same per-pixel steps with the shader run in SIMD over a block), which
  // count into `counters`. The resolve into fb.color is left to the caller
  // (resolve_rows), after anything else drawn into the samples.
  void raster_msaa(const FrameContext& fc, const std::vector<FrontEndChunk>& chunks, int threads,
                   ThreadPool& pool, std::vector<ThreadCounters>& counters, bool clear_zbuffer);

  struct TileState;

  // raster_tile's body, one explicit specialization per SIMD target
  // (tiled_path.cpp), K that target's block kernels, called inline; not
  // defined for any other K.
  template <class K>
  void raster_tile_with(const FrameContext& fc, const FrontEnd& front_end, const std::vector<FrontEndChunk>& chunks,
                        int tile, TileState& ts, ThreadCounters& counters) const;

 private:
  // The tile's records walked into ts and fc.fb, on the chosen SIMD
  // target's raster_tile_with.
  void raster_tile(const FrameContext& fc, const FrontEnd& front_end, const std::vector<FrontEndChunk>& chunks,
                   int tile, TileState& ts, ThreadCounters& counters) const;
  void raster_msaa_tile(const FrameContext& fc, const std::vector<FrontEndChunk>& chunks, int tile,
                        bool clear_zbuffer, TileState& ts, ThreadCounters& counters) const;

  // Writes the colour and depths of the tile raster_tile left in ts to the
  // framebuffer, if any.
  void write_out(TileState& ts) const;

  // fn(tile, state, thread) for every tile, tiles dealt to `threads`
  // threads in tile_order_, each thread with its own TileState.
  template <class Fn>
  void for_each_tile(int threads, ThreadPool& pool, Fn&& fn);

  // A record's bounding box (setup's, from its vertices).
  [[gnu::always_inline]] SampleBox box_of(const BinRecord& r) const {
    return sample_box(r.x, r.y, sample_lo_, sample_hi_, width_, height_);
  }

  int width_ = 0, height_ = 0;
  int sample_lo_ = kSubpixelHalf, sample_hi_ = kSubpixelHalf;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::atomic<int> next_tile_{0};
  std::vector<uint32_t> tile_cost_;   // binned triangles per tile, this frame
  std::vector<uint32_t> tile_order_;  // tiles in the order threads take them
  std::vector<std::unique_ptr<TileState>> states_;  // one per thread, reused
};

}  // namespace catmull::detail
