#include "pipeline/transparency.h"

#include <algorithm>
#include <cmath>

#include "pipeline/msaa.h"
#include "raster/edge_raster.h"
#include "raster/scanline_raster.h"

namespace catmull::detail {

namespace {

constexpr int kBandRows = 16;          // as the reference path's bands
constexpr uint64_t kReserveNodes = 4096;  // budget reserved per thread at a time

// Window depth oriented so that larger is farther from the eye.
inline float far_key(float z, bool reversed) {
  const float k = reversed ? -z : z;
  return k == k ? k : 0.0f;  // NaN -> 0
}

}  // namespace

bool TransparentPass::needed(const std::vector<FrontEndChunk>& chunks) {
  for (const FrontEndChunk& c : chunks)
    if (!c.transparent.empty()) return true;
  return false;
}

void TransparentPass::run(const TransparentFrame& frame, const std::vector<FrontEndChunk>& chunks, int threads,
                          ThreadPool& pool, RenderStats& stats) {
  const FrameContext& fc = *frame.fc;
  const RenderOptions& o = *fc.options;
  const Framebuffer& fb = *fc.fb;
  chunks_ = &chunks;
  const int bands = (fb.height + kBandRows - 1) / kBandRows;
  threads = std::max(1, std::min(threads, bands));
  if (workers_.size() < size_t(threads)) workers_.resize(size_t(threads));
  const size_t band_pixels = size_t(kBandRows) * size_t(fb.width);
  for (int k = 0; k < threads; ++k) {
    Worker& w = workers_[size_t(k)];
    if (w.mask.size() != band_pixels) w.mask.assign(band_pixels, 0);
    w.nodes.clear();
    w.allowed = w.needed = 0;
    w.counters = ThreadCounters{};
  }

  // The triangles in submission order.
  items_.clear();
  for (uint32_t c = 0; c < uint32_t(chunks.size()); ++c)
    for (uint32_t i = 0; i < uint32_t(chunks[c].transparent.size()); ++i) items_.push_back(Item{c, i});

  auto sort_by_mesh_depth = [&] {
    // Meshes back to front by the eye-space depth of their bounds' centre
    // (ties: mesh order), a counting sort that keeps submission order
    // inside each mesh.
    const Scene& scene = *frame.scene;
    const size_t nm = scene.meshes.size();
    mesh_depth_.assign(nm, 0.0f);
    mesh_rank_.assign(nm, 0);
    rank_start_.assign(nm + 1, 0);
    for (size_t m = 0; m < nm; ++m) {
      const Mesh& mesh = scene.meshes[m];
      if (mesh.positions.empty()) continue;
      glm::vec3 lo(INFINITY), hi(-INFINITY);
      for (const glm::vec3& p : mesh.positions) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
      }
      if (!(lo.x <= hi.x)) continue;
      const glm::vec3 c = (lo + hi) * 0.5f;
      const glm::vec4 e = frame.eye_from_world * glm::vec4(c, 1.0f);
      mesh_depth_[m] = frame.ndc ? e.z : -e.z;  // distance along the view axis
    }
    std::vector<uint32_t>& by_depth = rank_start_;  // reused below; first the meshes in order
    for (size_t m = 0; m < nm; ++m) by_depth[m] = uint32_t(m);
    std::sort(by_depth.begin(), by_depth.begin() + long(nm), [&](uint32_t a, uint32_t b) {
      if (mesh_depth_[a] != mesh_depth_[b]) return mesh_depth_[a] > mesh_depth_[b];
      return a < b;
    });
    for (size_t r = 0; r < nm; ++r) mesh_rank_[by_depth[r]] = uint32_t(r);
    std::fill(rank_start_.begin(), rank_start_.end(), 0u);
    for (const Item& it : items_) ++rank_start_[mesh_rank_[chunks[it.chunk].transparent[it.index].mesh] + 1];
    for (size_t r = 0; r < nm; ++r) rank_start_[r + 1] += rank_start_[r];
    scratch_.resize(items_.size());
    for (const Item& it : items_) scratch_[rank_start_[mesh_rank_[chunks[it.chunk].transparent[it.index].mesh]]++] = it;
    items_.swap(scratch_);
  };

  bool oit = o.transparency == Transparency::kOit;
  if (oit) {
    const size_t n = fb.pixel_count();
    heads_.resize(n);  // each thread clears its own bands' heads
    budget_nodes_ = o.oit_budget_bytes / sizeof(Node);
    // Reservations come in blocks: a little room past the budget so that a
    // frame within it always fits, whichever thread reserves when.
    hard_cap_ = budget_nodes_ + uint64_t(threads) * kReserveNodes;
    reserved_.store(0);
    pool.run(threads, [&](int k) { draw(frame, true, k, threads, workers_[size_t(k)]); });
    uint64_t needed_total = 0;
    for (int k = 0; k < threads; ++k) needed_total += workers_[size_t(k)].needed;
    stats.oit_fragments = needed_total;
    if (needed_total > budget_nodes_) {
      // Over budget: no colour was written yet; draw the frame sorted by mesh.
      stats.oit_overflow = true;
      oit = false;
      for (int k = 0; k < threads; ++k) {
        workers_[size_t(k)].nodes.clear();
        workers_[size_t(k)].counters = ThreadCounters{};
      }
    } else {
      pool.run(threads, [&](int k) { composite(frame, k, threads, workers_[size_t(k)]); });
    }
  }
  if (!oit) {
    sort_by_mesh_depth();
    pool.run(threads, [&](int k) { draw(frame, false, k, threads, workers_[size_t(k)]); });
  }
  for (int k = 0; k < threads; ++k) {
    const ThreadCounters& c = workers_[size_t(k)].counters;
    stats.fragments += c.fragments;
    stats.fragments_shaded += c.shaded;
    stats.shader_invocations += c.invocations;
  }
}

void TransparentPass::draw(const TransparentFrame& frame, bool oit, int k, int threads, Worker& w) {
  const FrameContext& fc = *frame.fc;
  Framebuffer& fb = *fc.fb;
  const int n = fc.samples;
  const bool shade = fc.options->shading != Shading::kNone;
  const int bands = (fb.height + kBandRows - 1) / kBandRows;
  if (oit) {
    for (int b = k; b < bands; b += threads) {
      const size_t first = size_t(b) * kBandRows * size_t(fb.width);
      const size_t last = std::min(fb.pixel_count(), first + size_t(kBandRows) * size_t(fb.width));
      std::fill(heads_.begin() + long(first), heads_.begin() + long(last), kNoNode);
    }
  }
  auto raster = [&](const SetupTriangle& t, int row_begin, int row_end, auto&& visit, int sx, int sy) {
    if (frame.scanline) {
      raster_scanline(t, row_begin, row_end, visit, sx, sy);
    } else {
      raster_edge(t, row_begin, row_end, visit, sx, sy);
    }
  };

  // Stores one fragment in pixel p's list (kOit), within the budget.
  auto store = [&](size_t p, uint32_t seq, float z, const float src[3], float alpha, BlendMode mode,
                   uint32_t mask) {
    ++w.needed;
    if (w.nodes.size() >= w.allowed) {
      const uint64_t got = reserved_.fetch_add(kReserveNodes);
      if (got + kReserveNodes > hard_cap_) return;  // over budget: this frame falls back to kSorted
      w.allowed += kReserveNodes;
    }
    Node node;
    node.key = far_key(z, frame.reversed_depth);
    node.seq = seq;
    node.src[0] = src[0], node.src[1] = src[1], node.src[2] = src[2];
    node.alpha = alpha;
    node.next = heads_[p];
    node.mask = uint16_t(mask);
    node.blend = uint8_t(mode);
    node.unused = 0;
    heads_[p] = uint32_t(w.nodes.size());
    w.nodes.push_back(node);
  };

  // One pixel of one triangle: `cover` holds the samples it covers.
  auto fragment = [&](const SetupTriangle& t, uint32_t seq, int x, int y, uint32_t cover) {
    const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
    const MaterialBinding& mat = fc.materials[t.mesh];
    w.counters.fragments += uint64_t(__builtin_popcount(cover));
    float z[kMaxSamples];
    uint32_t pass = 0;
    if (n == 1) {
      z[0] = sample_depth(t, offset_x(t, x), offset_y(t, y));
      if (depth_passes(fc.depth_func, z[0], fb.zbuffer[p])) pass = 1;
    } else {
      const float* zs = fb.sample_zbuffer.data() + p * size_t(n);
      for (uint32_t m = cover; m; m &= m - 1) {
        const int s = __builtin_ctz(m);
        z[s] = sample_depth(t, sample_offset_x(fc, t, x, s), sample_offset_y(fc, t, y, s));
        if (depth_passes(fc.depth_func, z[s], zs[s])) pass |= 1u << s;
      }
    }
    if (pass == 0) return;
    w.counters.shaded += uint64_t(__builtin_popcount(pass));
    if (!shade) return;
    uint8_t* colors = n == 1 ? fb.color.data() + 4 * p : fb.sample_color.data() + 4 * p * size_t(n);
    float var[kNumVaryings];
    UvFrame uv;
    uint8_t rgba[4];
    float src[3];
    auto shade_at = [&](float dx, float dy) {
      interpolate_varyings(fc, t, dx, dy, var);
      const glm::vec4 base = base_color_at(fc, t, x, y, var, uv);
      shade_color(fc, t, var, base, uv, rgba);
      blend_source(rgba, src);
      ++w.counters.invocations;
      return base.a;
    };
    if (fc.sample_shading) {
      // SSAA: each passing sample is a fragment of its own.
      for (uint32_t m = pass; m; m &= m - 1) {
        const int s = __builtin_ctz(m);
        const float a = shade_at(sample_offset_x(fc, t, x, s), sample_offset_y(fc, t, y, s));
        if (oit) {
          store(p, seq, z[s], src, a, mat.blend, 1u << s);
        } else {
          blend_rgba8(colors + 4 * s, src, a, mat.blend);
        }
      }
      return;
    }
    float dx = offset_x(t, x), dy = offset_y(t, y);
    if (n > 1) msaa_shading_point(fc, t, x, y, cover, dx, dy);
    const float a = shade_at(dx, dy);
    if (oit) {
      store(p, seq, n == 1 ? z[0] : sample_depth(t, dx, dy), src, a, mat.blend, pass);
      return;
    }
    for (uint32_t m = pass; m; m &= m - 1) blend_rgba8(colors + 4 * __builtin_ctz(m), src, a, mat.blend);
  };

  const std::vector<FrontEndChunk>& chunks = *chunks_;
  for (uint32_t seq = 0; seq < uint32_t(items_.size()); ++seq) {
    const Item it = items_[seq];
    const SetupTriangle& t = chunks[it.chunk].transparent[it.index];
    const int first_band = t.min_y / kBandRows;
    const int last_band = t.max_y / kBandRows;
    int b = first_band + ((k - first_band % threads) + threads) % threads;
    for (; b <= last_band; b += threads) {
      const int row_begin = b * kBandRows, row_end = row_begin + kBandRows;
      // The overdraw AOV counts pixel-centre coverage, whatever the depth test.
      if (!fb.overdraw.empty()) {
        auto count = [&](int x, int y) { ++fb.overdraw[size_t(y) * size_t(fb.width) + size_t(x)]; };
        raster(t, row_begin, row_end, count, kSubpixelHalf, kSubpixelHalf);
      }
      if (n == 1) {
        auto visit = [&](int x, int y) { fragment(t, seq, x, y, 1u); };
        raster(t, row_begin, row_end, visit, kSubpixelHalf, kSubpixelHalf);
      } else {
        for_each_covered_pixel(fc, t, row_begin, row_end, w.mask.data(), raster,
                               [&](int x, int y, uint32_t cover) { fragment(t, seq, x, y, cover); });
      }
    }
  }
}

void TransparentPass::composite(const TransparentFrame& frame, int k, int threads, Worker& w) {
  const FrameContext& fc = *frame.fc;
  Framebuffer& fb = *fc.fb;
  const int n = fc.samples;
  const int bands = (fb.height + kBandRows - 1) / kBandRows;
  const Node* nodes = w.nodes.data();
  for (int b = k; b < bands; b += threads) {
    const size_t first = size_t(b) * kBandRows * size_t(fb.width);
    const size_t last = std::min(fb.pixel_count(), first + size_t(kBandRows) * size_t(fb.width));
    for (size_t p = first; p < last; ++p) {
      if (heads_[p] == kNoNode) continue;
      w.order.clear();
      for (uint32_t i = heads_[p]; i != kNoNode; i = nodes[i].next) w.order.push_back(i);
      // Back to front; at equal depth, in submission order.
      std::sort(w.order.begin(), w.order.end(), [&](uint32_t a, uint32_t c) {
        if (nodes[a].key != nodes[c].key) return nodes[a].key > nodes[c].key;
        return nodes[a].seq < nodes[c].seq;
      });
      uint8_t* colors = n == 1 ? fb.color.data() + 4 * p : fb.sample_color.data() + 4 * p * size_t(n);
      for (int s = 0; s < n; ++s) {
        for (uint32_t i : w.order) {
          const Node& node = nodes[i];
          if (node.mask & (1u << s)) blend_rgba8(colors + 4 * s, node.src, node.alpha, BlendMode(node.blend));
        }
      }
    }
  }
}

}  // namespace catmull::detail
