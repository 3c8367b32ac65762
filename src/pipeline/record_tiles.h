// Binning's first pass over a chunk's records (TiledPath::bin_chunk): the
// one tile each record's bounding box lies in, or kSeveralTiles. In SIMD,
// many records at once (Google Highway): one record at a time, its box
// and tile cost a third of bin_chunk.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pipeline/front_end.h"

namespace catmull::detail {

// record_tiles' value for a record whose box spans more than one tile.
inline constexpr uint32_t kSeveralTiles = ~0u;

// The image, its tiles and sample_box's parameters.
struct TileGrid {
  int width, height;
  int sample_lo, sample_hi;  // SetupParams::sample_lo, sample_hi
  int tiles_x;
  int tile_log2;  // tiles of 1 << tile_log2 pixels a side
};

// tile[i] for records r[0 .. n): with box = sample_box(r[i].x, r[i].y,
// sample_lo, sample_hi, width, height), the tile index ty * tiles_x + tx
// when box.min and box.max fall in the same tile (tx, ty), else
// kSeveralTiles. Every record's box is nonempty (setup keeps no other).
void record_tiles(const BinRecord* r, size_t n, const TileGrid& grid, uint32_t* tile);
void record_tiles_scalar(const BinRecord* r, size_t n, const TileGrid& grid, uint32_t* tile);

}  // namespace catmull::detail
