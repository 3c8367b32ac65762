// Highway kernel of record_tiles.h, compiled once per SIMD target: integer
// operations only (snapped coordinates are below 2^25 in magnitude,
// limits.h, so sample_box's int64 arithmetic is exact in int32), the same
// values on every target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "pipeline/record_tiles.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>

#include "catmull/limits.h"
#include "pipeline/record_tiles.h"

HWY_BEFORE_NAMESPACE();
namespace catmull::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr int kWords = int(sizeof(BinRecord) / 4);  // a record's 32-bit words: x[3], y[3] first

void RecordTilesTarget(const BinRecord* r, size_t n, const TileGrid& g, uint32_t* tile) {
  const hn::ScalableTag<int32_t> di;
  const hn::RebindToUnsigned<decltype(di)> du;
  const size_t lanes = hn::Lanes(di);
  const int32_t* words = reinterpret_cast<const int32_t*>(r);
  const auto zero = hn::Zero(di);
  const auto s_hi = hn::Set(di, g.sample_hi), s_lo = hn::Set(di, g.sample_lo);
  const auto w1 = hn::Set(di, g.width - 1), h1 = hn::Set(di, g.height - 1);
  const auto tiles_x = hn::Set(di, g.tiles_x);
  const auto several = hn::Set(du, kSeveralTiles);
  const auto stride = hn::Mul(hn::Iota(di, 0), hn::Set(di, kWords));
  for (size_t first = 0; first < n; first += lanes) {
    const size_t live = std::min(lanes, n - first);
    // Lanes past n read the last record (their results are not stored).
    const auto idx = hn::Min(stride, hn::Set(di, int32_t(live - 1) * kWords));
    const int32_t* base = words + first * kWords;
    auto word = [&](int k) { return hn::GatherIndex(di, base + k, idx); };
    const auto x0 = word(0), x1 = word(1), x2 = word(2), y0 = word(3), y1 = word(4), y2 = word(5);
    // sample_box: max(0, -((hi - min) >> 8)) and min(size - 1, (max - lo) >> 8).
    const auto min_x = hn::Max(zero, hn::Neg(hn::ShiftRight<kSubpixelBits>(hn::Sub(s_hi, hn::Min(hn::Min(x0, x1), x2)))));
    const auto min_y = hn::Max(zero, hn::Neg(hn::ShiftRight<kSubpixelBits>(hn::Sub(s_hi, hn::Min(hn::Min(y0, y1), y2)))));
    const auto max_x = hn::Min(w1, hn::ShiftRight<kSubpixelBits>(hn::Sub(hn::Max(hn::Max(x0, x1), x2), s_lo)));
    const auto max_y = hn::Min(h1, hn::ShiftRight<kSubpixelBits>(hn::Sub(hn::Max(hn::Max(y0, y1), y2), s_lo)));
    // Tiles (box coordinates are >= 0: the shifts are the divisions).
    const auto tx = hn::ShiftRightSame(min_x, g.tile_log2), ty = hn::ShiftRightSame(min_y, g.tile_log2);
    const auto one = hn::And(hn::Eq(tx, hn::ShiftRightSame(max_x, g.tile_log2)),
                             hn::Eq(ty, hn::ShiftRightSame(max_y, g.tile_log2)));
    const auto b = hn::BitCast(du, hn::Add(hn::Mul(ty, tiles_x), tx));
    const auto out = hn::IfThenElse(hn::RebindMask(du, one), b, several);
    if (live == lanes) {
      hn::StoreU(out, du, tile + first);
    } else {
      HWY_ALIGN uint32_t buf[HWY_MAX_BYTES / 4];
      hn::Store(out, du, buf);
      std::copy_n(buf, live, tile + first);
    }
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace catmull::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace catmull::detail {

HWY_EXPORT(RecordTilesTarget);

void record_tiles(const BinRecord* r, size_t n, const TileGrid& grid, uint32_t* tile) {
  if (n) HWY_DYNAMIC_DISPATCH(RecordTilesTarget)(r, n, grid, tile);
}

void record_tiles_scalar(const BinRecord* r, size_t n, const TileGrid& grid, uint32_t* tile) {
  for (size_t i = 0; i < n; ++i) {
    const SampleBox box = sample_box(r[i].x, r[i].y, grid.sample_lo, grid.sample_hi, grid.width, grid.height);
    const int tx = box.min_x >> grid.tile_log2, ty = box.min_y >> grid.tile_log2;
    const bool one = tx == box.max_x >> grid.tile_log2 && ty == box.max_y >> grid.tile_log2;
    tile[i] = one ? uint32_t(ty * grid.tiles_x + tx) : kSeveralTiles;
  }
}

}  // namespace catmull::detail
#endif  // HWY_ONCE
