// The transparent pass: the triangles of transparent meshes (BLEND
// materials, or every mesh under RenderOptions::blend), drawn after every
// opaque one over its colour and tested against its depth, never writing
// depth or AOVs. Two modes (RenderOptions::transparency):
//   - kSorted: meshes back to front by the eye-space depth of their bounds'
//     centre (ties in mesh order), each mesh's triangles in submission
//     order, blended directly;
//   - kOit: an A-buffer (Carpenter 1984). Every fragment that passes the
//     opaque depth test is stored in its pixel's list (its depth at the
//     shading point, colour, alpha, blend equation, the samples it covers
//     and its place in submission order); then each pixel's list is sorted
//     back to front, ties in submission order, and blended into the pixel
//     (each sample, under MSAA) layer by layer with blend_rgba8. The image
//     does not depend on triangle order, except among fragments at equal
//     depth, which keep it. The lists live in a budget
//     (RenderOptions::oit_budget_bytes); a frame that needs more falls back
//     to kSorted for its transparent surfaces and says so in RenderStats.
// (kUnsorted never comes here: the front end keeps those triangles in the
// opaque stream, where fragment_after_depth blends them.)
//
// Rows are dealt to threads in bands, as on the reference path, and both
// paths run this same pass, so the image is the same on every path and
// thread count.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/renderer.h"
#include "catmull/scene.h"
#include "pipeline/fragment.h"
#include "pipeline/front_end.h"
#include "threading/pool.h"

namespace catmull::detail {

struct TransparentFrame {
  const Scene* scene = nullptr;
  const FrameContext* fc = nullptr;
  glm::mat4 eye_from_world{1.0f};
  bool ndc = false;             // NDC positions: the viewer looks down +z
  bool reversed_depth = false;  // farther is smaller window depth
  bool scanline = false;        // Rasterizer::kScanline
};

class TransparentPass {
 public:
  // True when some chunk holds transparent triangles.
  static bool needed(const std::vector<FrontEndChunk>& chunks);

  // Draws the chunks' transparent triangles into frame.fc->fb (colour, or
  // the per-sample colour before the resolve under MSAA) and adds to `stats`.
  void run(const TransparentFrame& frame, const std::vector<FrontEndChunk>& chunks, int threads, ThreadPool& pool,
           RenderStats& stats);

  // A stored fragment of the A-buffer.
  struct Node {
    float key;       // window depth at the shading point, oriented so that larger is farther
    uint32_t seq;    // place in submission order among the transparent triangles
    float src[3];    // linear colour
    float alpha;
    uint32_t next;   // next node of the pixel's list (in the owning thread's pool), or kNoNode
    uint16_t mask;   // the samples it covers and that passed the depth test
    uint8_t blend;   // BlendMode
    uint8_t unused;
  };
  static constexpr uint32_t kNoNode = 0xFFFFFFFFu;

 private:
  struct Item {
    uint32_t chunk, index;
  };
  struct Worker {
    std::vector<uint16_t> mask;   // a band's MSAA coverage
    std::vector<Node> nodes;      // kOit: this thread's fragments
    uint64_t allowed = 0;         // nodes it may store (reserved from the budget)
    uint64_t needed = 0;          // fragments it had to store
    std::vector<uint32_t> order;  // one pixel's nodes, sorted
    ThreadCounters counters;
  };

  void draw(const TransparentFrame& frame, bool oit, int k, int threads, Worker& w);
  void composite(const TransparentFrame& frame, int k, int threads, Worker& w);

  std::vector<Item> items_;        // transparent triangles in drawing order
  std::vector<Item> scratch_;      // kSorted: the same, before sorting
  std::vector<uint32_t> mesh_rank_, rank_start_;
  std::vector<float> mesh_depth_;
  std::vector<uint32_t> heads_;    // kOit: per pixel, its list's first node
  std::vector<Worker> workers_;
  std::atomic<uint64_t> reserved_{0};
  uint64_t budget_nodes_ = 0;
  uint64_t hard_cap_ = 0;
  const std::vector<FrontEndChunk>* chunks_ = nullptr;
};

}  // namespace catmull::detail
