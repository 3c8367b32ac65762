// catmull/renderer.h: the pipeline, scene -> vertex stage -> clip -> setup ->
// raster -> depth -> shade -> targets, behind one call.
#pragma once

#include <cstdint>
#include <memory>

#include "catmull/camera.h"
#include "catmull/framebuffer.h"
#include "catmull/options.h"
#include "catmull/result.h"
#include "catmull/scene.h"

namespace catmull {

struct RenderStats {
  uint64_t triangles_in = 0;         // triangles submitted
  uint64_t triangles_nonfinite = 0;  // dropped: a NaN/Inf position (input or clip space)
  uint64_t triangles_clipped = 0;    // crossed a clip plane (near, far, guard band)
  uint64_t triangles_culled = 0;     // dropped by face culling
  uint64_t triangles_degenerate = 0; // zero area after snapping
  // Found at setup to cover no sample: a bounding box between sample
  // positions (or outside the image), or, at 1x, a box of at most 2x2
  // pixels whose centres it misses. Not rasterized.
  uint64_t triangles_empty = 0;
  uint64_t triangles_rasterized = 0; // set up and sent to the rasterizer (after clipping)
  // Samples covered. The fast path leaves out those of the triangle parts
  // hierarchical Z rejects whole (hiz_tiles_rejected, hiz_blocks_rejected)
  // unless RenderOptions::count_hidden_fragments is set.
  uint64_t fragments = 0;
  uint64_t fragments_shaded = 0;     // samples that passed the depth test
  // Colour shader runs: one per shaded sample at 1x and under SSAA (less
  // shading_skipped), one per pixel per triangle under MSAA; 0 with
  // Shading::kNone. (Under MSAA `fragments` and `fragments_shaded` count
  // samples of the colour pass.)
  uint64_t shader_invocations = 0;
  // Transparency::kOit: fragments stored in the lists; overflow: the
  // budget was exceeded and the frame's transparent surfaces fell back to
  // kSorted.
  uint64_t oit_fragments = 0;
  bool oit_overflow = false;
  // The fast path's savings (0 on the reference path). Hierarchical Z's
  // rejections from depth ranges alone, no sample tested (off with the
  // overdraw AOV, which counts samples at every depth): a triangle's part
  // of a 128x128 tile, and an 8x8 block of a triangle's bounding box (one it
  // covers when RenderOptions::count_hidden_fragments is set).
  uint64_t hiz_tiles_rejected = 0;
  uint64_t hiz_blocks_rejected = 0;
  // SetupTriangles built by setup on demand: once per tile in which a
  // sample of the triangle passes the depth test (triangles_rasterized
  // minus the hidden ones, plus the repeats of those over several tiles);
  // under deferred shading (below), once per tile in which it still owns a
  // pixel when the tile is shaded.
  uint64_t setups_on_demand = 0;
  // Deferred shading (1x, the built-in shaders of opaque materials,
  // untextured or with a base-colour texture, no depth, bary or normal
  // AOV): samples that passed the depth
  // test and were covered again, by a later triangle, before their tile was
  // shaded, so were never shaded. fragments_shaded still counts them.
  uint64_t shading_skipped = 0;
};

// Checks what a render would be refused for, before anything is allocated:
// resolution (1..kMaxImageSide per side), thread count, camera.
Result<void> validate(const RenderOptions& options, const Camera& camera);

// Checks a scene: attribute arrays of the right length, indices in range.
// NaN/Inf positions are not an error (those triangles are dropped and counted).
Result<void> validate(const Scene& scene);

class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Clears `target` (resized to options.width x options.height, with the AOV
  // buffers of options.aovs) and renders `scene` into it. The camera is
  // ignored when options.ndc is set. Scratch memory is kept in the Renderer
  // and reused by the next call. Not thread-safe: one render at a time per
  // Renderer; it uses options.threads worker threads inside.
  Result<RenderStats> render(const Scene& scene, const Camera& camera,
                             const RenderOptions& options, Framebuffer& target);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace catmull
