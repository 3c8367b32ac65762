// The fast path's raster stage: triangles binned into 64x64 tiles, tiles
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

inline constexpr int kTileSize = 64;

class TiledPath {
 public:
  TiledPath();
  ~TiledPath();

  // Bins every chunk's triangles into tiles of a width x height image.
  void bin(std::vector<FrontEndChunk>& chunks, int width, int height, int threads, ThreadPool& pool);

  // Rasterizes, depth-tests and shades every tile into fc.fb; adds the
  // fragment counters to `counters` (one per thread).
  void raster(const FrameContext& fc, const std::vector<FrontEndChunk>& chunks, int threads,
              ThreadPool& pool, std::vector<ThreadCounters>& counters);

  struct TileState;

 private:
  void raster_tile(const FrameContext& fc, const std::vector<FrontEndChunk>& chunks, int tile,
                   TileState& ts, ThreadCounters& counters) const;

  int width_ = 0, height_ = 0;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::atomic<int> next_tile_{0};
  std::vector<std::unique_ptr<TileState>> states_;  // one per thread, reused
};

}  // namespace catmull::detail
