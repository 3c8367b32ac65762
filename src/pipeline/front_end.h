// The front end of both paths: vertex stage, clipping and triangle setup,
// parallel over chunks of triangles. Chunk c holds the set-up triangles of a
// contiguous range of the scene's triangles, in submission order, so
// reading the chunks in order is reading the scene in order, whatever the
// thread count.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/limits.h"
#include "catmull/memory.h"
#include "catmull/renderer.h"
#include "geometry/clip.h"
#include "geometry/vertex_batch.h"
#include "pipeline/fragment.h"
#include "setup/triangle_setup.h"
#include "threading/pool.h"

namespace catmull::detail {

// What the fast path's tiles read of a triangle until a sample passes the
// depth test: one cache line, stored in the bins themselves so that a tile
// walks its triangles as a sequential stream (the full SetupTriangle, five
// times larger, is read only for the samples that are shaded).
// (Its bounding box is not stored: sample_box gives it from x, y.) Aligned
// to its line: the 1M soup and the 50 layers measured 1-2% faster.
struct alignas(64) BinRecord {
  int32_t x[3], y[3];  // SetupTriangle::x, y
  Plane depth;
  float depth_offset;
  Plane inv_w;  // for the eye-depth AOV of visibility rendering
  uint32_t id;
  uint32_t mesh;
  uint32_t index;  // of the SetupTriangle in its chunk, or kNoSetupTriangle, kSetupOnDemand
};
static_assert(sizeof(BinRecord) == 64);

// BinRecord::index of a triangle kept as a record alone.
inline constexpr uint32_t kNoSetupTriangle = ~0u;
// BinRecord::index of a triangle whose SetupTriangle is built when a sample
// of it passes the depth test (FrontEnd::setup_on_demand).
inline constexpr uint32_t kSetupOnDemand = ~0u - 1;
// Whether a record's SetupTriangle is stored in its chunk's `triangles`.
inline bool has_stored_triangle(const BinRecord& r) { return r.index < kSetupOnDemand; }

inline BinRecord bin_record(const SetupTriangle& t, uint32_t index) {
  BinRecord r;
  for (int v = 0; v < 3; ++v) r.x[v] = t.x[v], r.y[v] = t.y[v];
  r.depth = t.depth;
  r.depth_offset = t.depth_offset;
  r.inv_w = t.inv_w;
  r.id = t.id;
  r.mesh = t.mesh;
  r.index = index;
  return r;
}

// (On its own cache lines: threads fill neighbouring chunks, and the
// vectors' end pointers and the counters are written per triangle.)
struct alignas(64) FrontEndChunk {
  std::vector<SetupTriangle> triangles;  // capacity kept across frames
  // Triangles of transparent meshes under Transparency::kOit and kSorted,
  // in order: drawn after every opaque one by TransparentPass. (Under
  // kUnsorted they stay in `triangles`, blended where they are drawn.)
  std::vector<SetupTriangle> transparent;
  RenderStats stats;                     // the triangle counters of this chunk
  uint64_t records_only = 0;             // triangles with a record and no SetupTriangle
  // Fast path: bin b holds bin_items[bin_start[b] .. bin_start[b + 1]), the
  // records of the triangles whose bounding box touches tile b, in order.
  std::vector<uint32_t> bin_start;
  TargetVector<BinRecord> bin_items;  // (large ones on huge pages: allocate_lines)
};

// The fast path's records of the chunk a thread of FrontEnd::run is on,
// one per kept triangle in order (binning's input, made as each triangle
// is set up), and binning's scratch: per thread, reused chunk after chunk,
// so that they stay in that core's cache (a record is dead once binned).
struct alignas(64) ChunkRecords {
  TargetVector<BinRecord> records;
  std::vector<uint32_t> record_tile;  // binning's: the one tile of records[i], if one
  size_t most = 0;                     // the most records of one chunk this frame
};

// Per-frame inputs of the front end.
struct FrontEndFrame {
  const Scene* scene = nullptr;
  const RenderOptions* options = nullptr;
  const FrameContext* fc = nullptr;
  glm::mat4 clip_from_world{1.0f};
  glm::mat4 eye_from_world{1.0f};
  ClipPlanes planes;
  SetupParams params;  // width, height, depth mode, interpolation, varying mask
  bool simd = false;   // the vertex stage in SIMD (the fast path), else scalar
  // The fast path's visibility rendering from the records alone: an
  // opaque mesh's triangles get a BinRecord (index kNoSetupTriangle) and
  // no SetupTriangle.
  bool records_only = false;
  // Setup on demand (the fast path at one sample a pixel): an opaque
  // mesh's triangle inside every clip plane gets a BinRecord (index
  // kSetupOnDemand) and no SetupTriangle; the raster builds one with
  // setup_on_demand once a sample of it passes the depth test. (The front
  // end's SetupTriangle stores, 344 bytes a triangle, cost more than their
  // arithmetic, and a third of a detailed model's kept triangles are
  // hidden: this saves both.)
  bool on_demand = false;
};

// Called by FrontEnd::run for each chunk on the thread that set it up,
// right after (the fast path bins it there, while its records are in that
// core's cache).
struct ChunkHook {
  void (*fn)(void* context, FrontEndChunk& chunk, ChunkRecords& records) = nullptr;
  void* context = nullptr;
};

class FrontEnd {
 public:

  // Runs the vertex stage and setup of the whole scene into chunks()
  // (resized to `chunk_count`), on `threads` threads of `pool`.
  void run(const FrontEndFrame& frame, int threads, int chunk_count, ThreadPool& pool, ChunkHook hook = {});

  std::vector<FrontEndChunk>& chunks() { return chunks_; }
  RenderStats stats() const;  // summed over the chunks

  // The SetupTriangle of record r (index kSetupOnDemand) of the last run(),
  // bit for bit what setup_chunk would have stored: its geometry, depth
  // and 1/w planes from the record (which setup made from the same
  // vertex-stage output), the corner varyings and setup_varying_planes.
  // Safe on any thread until the next run().
  void setup_on_demand(const BinRecord& r, SetupTriangle& out) const;
  // Prefetches for setup_on_demand(r), in two steps a few records apart:
  // step 0 asks for r's indices; step 1 reads them and asks for the
  // vertex-stage output and the mesh attributes the setup will read.
  void prefetch_setup(const BinRecord& r, int step) const;

 private:
  void setup_chunk(const FrontEndFrame& frame, FrontEndChunk& chunk, TargetVector<BinRecord>& records, uint64_t first,
                   uint64_t last) const;
  // Triangle t of mesh m: its corners' varyings (those the frame needs;
  // with the clip positions too unless `inside`) and its flat colour.
  void corner_varyings(const FrontEndFrame& frame, size_t m, uint64_t t, bool inside, ClipVertex cv[3],
                       glm::vec4& flat_color) const;

  struct CornerSources;
  static void corner_sources(const FrontEndFrame& frame, const Mesh& mesh, CornerSources& out);

  FrontEndFrame frame_;  // run()'s, for setup_on_demand

  // Per vertex of the flattened scene, reused across frames: the vertex
  // stage's output (vertex_batch.h), one array a field, and vertices_
  // pointing into them.
  // (On huge pages when large, allocate_lines: setup on demand reads them
  // out of order.)
  TargetVector<uint8_t> outcode_;
  TargetVector<int32_t> snapped_x_, snapped_y_;
  TargetVector<float> snapped_r_, snapped_depth_;
  VertexSlots vertices_;
  // Per mesh.
  std::vector<uint8_t> own_vertex_stage_;  // its vertex stage in setup_chunk, per group
  std::vector<uint64_t> vertex_base_;
  std::vector<uint64_t> triangle_base_;
  std::vector<SetupParams> mesh_params_;
  // Per mesh, for setup_on_demand (run() fills it): where each varying
  // slot the frame needs comes from when every one is a vertex attribute
  // read as it is, or a constant (positions, normals, colours, uvs,
  // tangents): slot k's value at vertex i is base[k][stride[k] * i], read
  // straight from the mesh. Not `direct` (face normals, Gouraud or flat
  // colours, barycentrics, eye depth): corner_varyings builds them.
  struct CornerSources {
    bool direct = false;
    const float* base[kNumVaryings] = {};
    uint32_t stride[kNumVaryings] = {};
    float constant[kNumVaryings] = {};  // the stride-0 sources' values
  };
  std::vector<CornerSources> sources_;
  std::vector<FrontEndChunk> chunks_;
  std::vector<ChunkRecords> thread_records_;  // one per thread of run()
  std::atomic<int> next_chunk_{0};  // the next chunk a thread of run() takes
};

}  // namespace catmull::detail
