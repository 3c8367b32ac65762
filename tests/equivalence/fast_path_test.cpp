// The fast path (RenderPath::kFast: 128x128 tiles binned in submission order,
// 8x8 blocks with trivial accept/reject, Highway SIMD kernels, hierarchical
// Z, threads over tiles, parallel setup) promises the reference path's
// buffers bit for bit: colour, z-buffer and every AOV, and the same
// RenderStats, on every SIMD target (catmull::simd_targets()) and at every
// thread count. Every case here renders once with RenderPath::kReference on
// one thread and then with kFast for each target x threads {1, 2, 3}, and
// compares byte for byte (check_fast_path below).
//
// The cases aim at what a tiled, hierarchical, SIMD rasterizer gets wrong:
// tile and block borders (sizes that are not multiples of kTileSize or 8, edges
// placed on tile and block boundaries), ties (vertices on pixel centres,
// duplicate triangles, depth equal to the clear value), hierarchical Z
// (50 layers front to back and back to front, every depth function, depth
// writes off), clipping (near plane, behind the eye, guard band), non-finite
// input, 2x2-quad texture derivatives at block and image borders, alpha-mask
// discards, per-mesh state across setup chunks, and scratch memory reused
// from one render to the next.
#include <gtest/gtest.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <ostream>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/simd.h"
#include "pipeline/tiled_path.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

using test::SoupKind;

// A new RenderStats field or Framebuffer buffer must be compared below.
static_assert(sizeof(RenderStats) == 16 * sizeof(uint64_t),
              "RenderStats changed: compare the new field in stats_differences()");
static_assert(sizeof(Framebuffer) <= 4 * sizeof(int) + alignof(std::vector<float>) + 9 * sizeof(std::vector<float>),
              "Framebuffer changed: compare the new buffer in differences()");

constexpr int kThreadCounts[] = {1, 2, 3};

// Puts the kernels back on the best target however the test leaves.
class SimdTargetGuard {
 public:
  SimdTargetGuard() = default;
  SimdTargetGuard(const SimdTargetGuard&) = delete;
  SimdTargetGuard& operator=(const SimdTargetGuard&) = delete;
  ~SimdTargetGuard() { set_simd_target(""); }
};

// ---- comparing -------------------------------------------------------------

std::string show(uint8_t v) { return std::to_string(int(v)); }
std::string show(uint32_t v) {
  char b[40];
  std::snprintf(b, sizeof b, "%" PRIu32 " (0x%08" PRIx32 ")", v, v);
  return b;
}
std::string show(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  char b[48];
  std::snprintf(b, sizeof b, "%.9g [0x%08" PRIx32 "]", double(v), bits);
  return b;
}

template <class T>
std::string show_pixel(const TargetVector<T>& v, size_t pixel, int channels) {
  std::string s = channels > 1 ? "(" : "";
  for (int c = 0; c < channels; ++c) {
    if (c) s += ", ";
    s += show(v[pixel * size_t(channels) + size_t(c)]);
  }
  return s + (channels > 1 ? ")" : "");
}

// One line when `got` differs from `want` anywhere (bitwise: -0 is not +0,
// NaN payloads count): how many values, and the first differing pixel with
// both values.
template <class T>
void diff_buffer(const char* name, const TargetVector<T>& want, const TargetVector<T>& got, int width,
                 int channels, std::vector<std::string>& out) {
  if (want.size() != got.size()) {
    out.push_back(std::string(name) + ": " + std::to_string(got.size()) + " values, reference has " +
                  std::to_string(want.size()));
    return;
  }
  if (want.empty() || std::memcmp(want.data(), got.data(), want.size() * sizeof(T)) == 0) return;
  size_t first = want.size(), count = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    if (std::memcmp(&want[i], &got[i], sizeof(T)) != 0) {
      if (first == want.size()) first = i;
      ++count;
    }
  }
  const size_t pixel = first / size_t(channels);
  const size_t x = pixel % size_t(width), y = pixel / size_t(width);
  out.push_back(std::string(name) + ": " + std::to_string(count) + " of " + std::to_string(want.size()) +
                " values differ; first at pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                "): reference " + show_pixel(want, pixel, channels) + ", fast " + show_pixel(got, pixel, channels));
}

void stats_differences(const RenderStats& want, const RenderStats& got, std::vector<std::string>& out) {
  auto field = [&](const char* name, uint64_t a, uint64_t b) {
    if (a != b)
      out.push_back(std::string("stats.") + name + ": reference " + std::to_string(a) + ", fast " +
                    std::to_string(b));
  };
  field("triangles_in", want.triangles_in, got.triangles_in);
  field("triangles_nonfinite", want.triangles_nonfinite, got.triangles_nonfinite);
  field("triangles_clipped", want.triangles_clipped, got.triangles_clipped);
  field("triangles_culled", want.triangles_culled, got.triangles_culled);
  field("triangles_degenerate", want.triangles_degenerate, got.triangles_degenerate);
  field("triangles_empty", want.triangles_empty, got.triangles_empty);
  field("triangles_rasterized", want.triangles_rasterized, got.triangles_rasterized);
  field("fragments", want.fragments, got.fragments);
  field("fragments_shaded", want.fragments_shaded, got.fragments_shaded);
  // (Deferred shading runs the shader fewer times, and says how many fewer.)
  field("shader_invocations", want.shader_invocations, got.shader_invocations + got.shading_skipped);
  field("oit_fragments", want.oit_fragments, got.oit_fragments);
  field("oit_overflow", want.oit_overflow, got.oit_overflow);
  // (hiz_tiles_rejected, hiz_blocks_rejected, setups_on_demand and
  // shading_skipped count the fast path's own savings: the reference
  // path's are 0. FastPathStats checks them.)
}

// Every way `got` differs from `want`, one line each; empty when identical.
std::vector<std::string> differences(const Framebuffer& want, const Framebuffer& got) {
  std::vector<std::string> out;
  if (want.width != got.width || want.height != got.height) {
    out.push_back("size " + std::to_string(got.width) + "x" + std::to_string(got.height) + ", reference " +
                  std::to_string(want.width) + "x" + std::to_string(want.height));
    return out;
  }
  if (want.aovs != got.aovs)
    out.push_back("aovs " + std::to_string(got.aovs) + ", reference " + std::to_string(want.aovs));
  const int w = want.width;
  diff_buffer("color", want.color, got.color, w, 4, out);
  diff_buffer("zbuffer", want.zbuffer, got.zbuffer, w, 1, out);
  diff_buffer("depth", want.depth, got.depth, w, 1, out);
  diff_buffer("id", want.id, got.id, w, 1, out);
  diff_buffer("bary", want.bary, got.bary, w, 2, out);
  diff_buffer("normal", want.normal, got.normal, w, 3, out);
  diff_buffer("overdraw", want.overdraw, got.overdraw, w, 1, out);
  if (want.samples != got.samples)
    out.push_back("samples " + std::to_string(got.samples) + ", reference " + std::to_string(want.samples));
  diff_buffer("sample_color", want.sample_color, got.sample_color, w * want.samples, 4, out);
  diff_buffer("sample_zbuffer", want.sample_zbuffer, got.sample_zbuffer, w * want.samples, 1, out);
  return out;
}

// Gives `fb` the reference's size and AOV set with every byte garbage: what
// a renderer that "allocates nothing" at the same size gets back, so a
// buffer the fast path forgets to clear shows. Reuses fb's memory.
void poison_like(const Framebuffer& ref, Framebuffer& fb) {
  fb.width = ref.width;
  fb.height = ref.height;
  fb.aovs = ref.aovs;
  auto fill = [](auto& dst, const auto& src) {
    dst.resize(src.size());
    if (!dst.empty()) std::memset(dst.data(), 0xA5, dst.size() * sizeof(dst[0]));
  };
  fill(fb.color, ref.color);
  fill(fb.zbuffer, ref.zbuffer);
  fill(fb.depth, ref.depth);
  fill(fb.id, ref.id);
  fill(fb.bary, ref.bary);
  fill(fb.normal, ref.normal);
  fill(fb.overdraw, ref.overdraw);
  fb.samples = ref.samples;
  fill(fb.sample_color, ref.sample_color);
  fill(fb.sample_zbuffer, ref.sample_zbuffer);
}

struct Reference {
  bool ok = false;
  Framebuffer fb;
  RenderStats stats;
};

Reference render_reference(const Scene& scene, const Camera& camera, RenderOptions options) {
  options.path = RenderPath::kReference;
  options.threads = 1;
  Reference ref;
  Renderer renderer;
  const Result<RenderStats> r = renderer.render(scene, camera, options, ref.fb);
  if (!r) {
    ADD_FAILURE() << "reference render failed: " << r.error().message;
    return ref;
  }
  ref.ok = true;
  ref.stats = r.value();
  return ref;
}

// Renders (scene, camera, options) with kReference on one thread, then with
// kFast on every SIMD target x threads {1, 2, 3} (one Renderer, so its
// scratch memory is reused), and fails with the first differing variant in
// detail and the others by name. Returns the reference render, for the
// caller's checks that the case is not vacuous.
Reference check_fast_path(const Scene& scene, const Camera& camera, RenderOptions options,
                          const std::string& label) {
  SimdTargetGuard guard;
  EXPECT_TRUE(set_simd_target(""));
  Reference ref = render_reference(scene, camera, options);
  if (!ref.ok) {
    ADD_FAILURE() << label << ": no reference";
    return ref;
  }
  const std::vector<std::string> targets = simd_targets();
  EXPECT_FALSE(targets.empty()) << label;

  Renderer fast;
  Framebuffer got;
  std::string first_failure;
  std::vector<std::string> other_failures;
  int variants = 0;
  for (const std::string& target : targets) {
    if (!set_simd_target(target)) {
      ADD_FAILURE() << label << ": set_simd_target(\"" << target << "\") refused a listed target";
      continue;
    }
    for (int threads : kThreadCounts) {
      options.path = RenderPath::kFast;
      options.threads = threads;
      const std::string variant = "target " + target + ", threads " + std::to_string(threads);
      poison_like(ref.fb, got);
      const Result<RenderStats> r = fast.render(scene, camera, options, got);
      ++variants;
      std::vector<std::string> diffs;
      if (!r) {
        diffs.push_back("render failed: " + r.error().message);
      } else {
        diffs = differences(ref.fb, got);
        stats_differences(ref.stats, r.value(), diffs);
      }
      if (diffs.empty()) continue;
      if (first_failure.empty()) {
        first_failure = variant + ":";
        for (const std::string& d : diffs) first_failure += "\n    " + d;
      } else {
        std::string names;
        for (const std::string& d : diffs) names += (names.empty() ? "" : ", ") + d.substr(0, d.find(':'));
        other_failures.push_back(variant + " (" + names + ")");
      }
    }
  }
  EXPECT_EQ(variants, int(targets.size() * std::size(kThreadCounts))) << label;
  if (!first_failure.empty()) {
    std::string others;
    for (const std::string& o : other_failures) others += "\n    " + o;
    ADD_FAILURE() << label << ": the fast path differs from the reference (" << ref.fb.width << "x"
                  << ref.fb.height << ")\n  " << first_failure
                  << (others.empty() ? std::string("\n  no other variant differs")
                                     : "\n  also differing:" + others);
  }
  return ref;
}

// ---- looking at a reference ------------------------------------------------

size_t covered_pixels(const Framebuffer& fb) {
  size_t n = 0;
  for (uint32_t id : fb.id) n += id != kNoTriangle;
  return n;
}

size_t pixels_with_id_in(const Framebuffer& fb, uint32_t lo, uint32_t hi) {
  size_t n = 0;
  for (uint32_t id : fb.id) n += id >= lo && id < hi;
  return n;
}

// Distinct colours in the image: shading that did something.
size_t distinct_colors(const Framebuffer& fb) {
  std::set<uint32_t> s;
  for (size_t i = 0; i < fb.pixel_count(); ++i) {
    uint32_t c;
    std::memcpy(&c, &fb.color[4 * i], 4);
    s.insert(c);
  }
  return s.size();
}

// ---- scenes ----------------------------------------------------------------

// Uniform in [0, 1) from 24 bits of mt19937 (fixed by the standard), one
// draw per statement so that the order is fixed too.
class Rng {
 public:
  explicit Rng(uint32_t seed) : gen_(seed) {}
  float unit() { return float(gen_() >> 8) * 0x1p-24f; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * unit(); }
  uint32_t below(uint32_t n) { return uint32_t((uint64_t(gen_()) * n) >> 32); }
  bool coin() { return (gen_() >> 31) != 0; }
  glm::vec4 color() {
    const float r = unit();
    const float g = unit();
    const float b = unit();
    return {r, g, b, 1.0f};
  }

 private:
  std::mt19937 gen_;
};

// NDC (clip with w = 1) of a window position: the renderer's viewport
// transform (fma(x_ndc, W/2, W/2)) lands within 1e-4 pixel of it, well
// inside the 1/512-pixel snapping tolerance, so multiples of 1/256 pixel
// come back exactly.
float ndc_x(double xw, int width) { return float(xw * 2.0 / width - 1.0); }
float ndc_y(double yw, int height) { return float(1.0 - yw * 2.0 / height); }

void add_triangle(Mesh& mesh, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, Rng& rng,
                  bool random_winding = true) {
  const uint32_t base = uint32_t(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), {a, b, c});
  for (int k = 0; k < 3; ++k) mesh.colors.push_back(rng.color());
  if (random_winding && rng.coin()) {
    mesh.indices.insert(mesh.indices.end(), {base, base + 2, base + 1});
  } else {
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
  }
}

// NDC mesh: a grid of `step`-pixel square cells whose every vertex is a
// pixel centre, reaching a cell past each image side; each cell split along
// one diagonal or the other (both pass through pixel centres) or into four
// around its centre (also a pixel centre, for even steps), windings random.
// Every edge runs through samples: the top-left rule decides thousands of
// ties, and the grid still covers every sample exactly once.
Mesh make_pixel_centre_grid(int width, int height, int step, uint32_t seed) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "pixel_centre_grid";
  const int nx = width / step + 2, ny = height / step + 2;
  auto vertex = [&](int i, int j, float z) {
    mesh.positions.emplace_back(ndc_x(0.5 + double(step) * i, width), ndc_y(0.5 + double(step) * j, height), z);
    mesh.colors.push_back(rng.color());
    return uint32_t(mesh.positions.size() - 1);
  };
  std::vector<uint32_t> grid;
  for (int j = -1; j <= ny; ++j)
    for (int i = -1; i <= nx; ++i) grid.push_back(vertex(i, j, rng.uniform(-0.9f, 0.9f)));
  const int row = nx + 2;
  auto at = [&](int i, int j) { return grid[size_t(j + 1) * size_t(row) + size_t(i + 1)]; };
  auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (rng.coin()) std::swap(b, c);
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  };
  for (int j = -1; j < ny; ++j) {
    for (int i = -1; i < nx; ++i) {
      const uint32_t v00 = at(i, j), v10 = at(i + 1, j), v01 = at(i, j + 1), v11 = at(i + 1, j + 1);
      const uint32_t split = rng.below(step % 2 == 0 ? 3 : 2);
      if (split == 0) {
        tri(v00, v10, v11);
        tri(v00, v11, v01);
      } else if (split == 1) {
        tri(v00, v10, v01);
        tri(v10, v11, v01);
      } else {
        const glm::vec3 a = mesh.positions[v00], d = mesh.positions[v11];
        const float zc = (a.z + d.z) * 0.5f;
        const uint32_t c = uint32_t(mesh.positions.size());
        mesh.positions.emplace_back(ndc_x(0.5 + double(step) * (i + 0.5), width),
                                    ndc_y(0.5 + double(step) * (j + 0.5), height), zc);
        mesh.colors.push_back(rng.color());
        tri(v00, v10, c);
        tri(v10, v11, c);
        tri(v11, v01, c);
        tri(v01, v00, c);
      }
    }
  }
  return mesh;
}

// NDC mesh: axis-aligned rectangles (two triangles each) whose sides lie on
// multiples of 8 and kTileSize pixels (block and tile borders, which are pixel
// borders, not samples), or 1/256 pixel or half a pixel off them, or 1/512
// off (a snapping tie, exact when the width is a power of two); random z.
Mesh make_tile_edge_rects(int width, int height, int count, uint32_t seed) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "tile_edge_rects";
  const double offsets[] = {0.0, 0.0, 0.5, 1.0 / 256, -1.0 / 256, 1.0 / 512, -1.0 / 512, 3.0 / 512};
  auto coord = [&](int limit) {
    const int unit = rng.coin() ? detail::kTileSize : 8;
    const double base = double(unit) * double(int(rng.below(uint32_t(limit / unit + 3))) - 1);
    return base + offsets[rng.below(std::size(offsets))];
  };
  for (int r = 0; r < count; ++r) {
    double x0 = coord(width), x1 = coord(width), y0 = coord(height), y1 = coord(height);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    if (x1 - x0 < 1.0) x1 = x0 + 8.0;
    if (y1 - y0 < 1.0) y1 = y0 + 8.0;
    const float z = rng.uniform(-0.95f, 0.95f);
    const glm::vec3 a(ndc_x(x0, width), ndc_y(y0, height), z), b(ndc_x(x1, width), ndc_y(y0, height), z),
        c(ndc_x(x1, width), ndc_y(y1, height), z), d(ndc_x(x0, width), ndc_y(y1, height), z);
    if (rng.coin()) {
      add_triangle(mesh, a, b, c, rng);
      add_triangle(mesh, a, c, d, rng);
    } else {
      add_triangle(mesh, a, b, d, rng);
      add_triangle(mesh, b, c, d, rng);
    }
  }
  // A single 8x8 block and a single tile, exactly.
  add_triangle(mesh, {ndc_x(8, width), ndc_y(8, height), 0.9f}, {ndc_x(16, width), ndc_y(8, height), 0.9f},
               {ndc_x(8, width), ndc_y(16, height), 0.9f}, rng);
  constexpr int kT = detail::kTileSize;
  add_triangle(mesh, {ndc_x(kT, width), ndc_y(0, height), 0.8f}, {ndc_x(2 * kT, width), ndc_y(0, height), 0.8f},
               {ndc_x(kT, width), ndc_y(kT, height), 0.8f}, rng);
  return mesh;
}

// NDC scene for the depth functions: random triangles at random depths,
// exact duplicates of some of them (depth ties: kEqual, kLEqual and kGEqual
// differ there), a few at z = 1 (whose stored depth equals the clear value
// in both NDC depth modes), and a few screen-covering ones.
Mesh make_layered_ndc(int count, uint32_t seed) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "layered";
  auto point = [&](float cx, float cy, float size, float z) {
    const float x = cx + rng.uniform(-size, size);
    const float y = cy + rng.uniform(-size, size);
    return glm::vec3(x, y, z);
  };
  for (int t = 0; t < count; ++t) {
    const uint32_t kind = rng.below(20);
    if (kind < 3 && t > 0) {  // an exact copy of an earlier triangle
      const uint32_t src = rng.below(uint32_t(t));
      const glm::vec3 a = mesh.positions[mesh.indices[3 * src]], b = mesh.positions[mesh.indices[3 * src + 1]],
                      c = mesh.positions[mesh.indices[3 * src + 2]];
      add_triangle(mesh, a, b, c, rng, false);
      continue;
    }
    const float cx = rng.uniform(-1.0f, 1.0f), cy = rng.uniform(-1.0f, 1.0f);
    if (kind < 5) {  // on the far plane: depth equal to the clear value
      const glm::vec3 a = point(cx, cy, 0.6f, 1.0f);
      const glm::vec3 b = point(cx, cy, 0.6f, 1.0f);
      const glm::vec3 c = point(cx, cy, 0.6f, 1.0f);
      add_triangle(mesh, a, b, c, rng);
    } else if (kind < 6) {  // covers the screen
      const float z = rng.uniform(-0.9f, 0.9f);
      add_triangle(mesh, {-3.0f, -3.0f, z}, {5.0f, -3.0f, z + 0.05f}, {-3.0f, 5.0f, z - 0.05f}, rng);
    } else {
      const float size = rng.uniform(0.02f, 0.5f);
      const float z0 = rng.uniform(-0.99f, 0.99f);
      const float z1 = rng.uniform(-0.99f, 0.99f);
      const float z2 = rng.uniform(-0.99f, 0.99f);
      const glm::vec3 a = point(cx, cy, size, z0);
      const glm::vec3 b = point(cx, cy, size, z1);
      const glm::vec3 c = point(cx, cy, size, z2);
      add_triangle(mesh, a, b, c, rng);
    }
  }
  return mesh;
}

// NDC: `layers` screen-covering quads (past every image side) at distinct
// depths, nearest first or farthest first, or shuffled.
enum class LayerOrder { kFrontToBack, kBackToFront, kShuffled };
Mesh make_layers_ndc(int layers, LayerOrder order, uint32_t seed) {
  Rng rng(seed);
  std::vector<int> index(static_cast<size_t>(layers), 0);
  for (int i = 0; i < layers; ++i) index[size_t(i)] = order == LayerOrder::kBackToFront ? layers - 1 - i : i;
  if (order == LayerOrder::kShuffled)
    for (int i = layers - 1; i > 0; --i) std::swap(index[size_t(i)], index[rng.below(uint32_t(i + 1))]);
  Mesh mesh;
  mesh.name = "layers";
  for (int i : index) {
    const float z = -0.9f + 1.8f * float(i) / float(layers);  // i = 0 nearest
    const glm::vec3 a(-1.1f, -1.1f, z), b(1.1f, -1.1f, z), c(1.1f, 1.1f, z), d(-1.1f, 1.1f, z);
    add_triangle(mesh, a, b, c, rng);
    add_triangle(mesh, a, c, d, rng);
  }
  return mesh;
}

// World space: `layers` quads facing +z that fill soup_camera()'s view, at
// eye distances 4.0, 4.02, ... (distinct in float32 depth in both modes).
Mesh make_layers_world(int layers, bool front_to_back, uint32_t seed) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "world_layers";
  for (int k = 0; k < layers; ++k) {
    const int i = front_to_back ? k : layers - 1 - k;
    const float z = 5.0f - (4.0f + 0.02f * float(i));
    const glm::vec3 a(-8, -5, z), b(8, -5, z), c(8, 5, z), d(-8, 5, z);
    add_triangle(mesh, a, b, c, rng, false);
    add_triangle(mesh, a, c, d, rng, false);
  }
  return mesh;
}

// A horizontal grid of quads at y = 0 centred on the origin, `n` x `n`
// quads of `cell` units, uv = xz / uv_period, normals up, tangents along +x.
Mesh make_floor(int n, float cell, float uv_period) {
  Mesh mesh;
  mesh.name = "floor";
  const float origin = -0.5f * float(n) * cell;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const glm::vec3 p(origin + float(i) * cell, 0.0f, origin + float(j) * cell);
      mesh.positions.push_back(p);
      mesh.normals.emplace_back(0.0f, 1.0f, 0.0f);
      mesh.uvs.emplace_back(p.x / uv_period, p.z / uv_period);
      mesh.tangents.emplace_back(1.0f, 0.0f, 0.0f, 1.0f);
    }
  }
  const uint32_t row = uint32_t(n + 1);
  for (uint32_t j = 0; j < uint32_t(n); ++j) {
    for (uint32_t i = 0; i < uint32_t(n); ++i) {
      const uint32_t v00 = j * row + i, v10 = v00 + 1, v01 = v00 + row, v11 = v01 + 1;
      // Seen from +y, v00 v01 v11 v10 is counter-clockwise.
      mesh.indices.insert(mesh.indices.end(), {v00, v01, v11, v00, v11, v10});
    }
  }
  return mesh;
}

// An upright grid of quads in the plane z = `z`, facing +z, spanning
// [x0, x1] x [y0, y1], uv (0..uv_max) with v down.
Mesh make_wall(float x0, float x1, float y0, float y1, float z, int n, float uv_max) {
  Mesh mesh;
  mesh.name = "wall";
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const float u = float(i) / float(n), v = float(j) / float(n);
      mesh.positions.emplace_back(x0 + (x1 - x0) * u, y1 - (y1 - y0) * v, z);
      mesh.normals.emplace_back(0.0f, 0.0f, 1.0f);
      mesh.uvs.emplace_back(u * uv_max, v * uv_max);
    }
  }
  const uint32_t row = uint32_t(n + 1);
  for (uint32_t j = 0; j < uint32_t(n); ++j) {
    for (uint32_t i = 0; i < uint32_t(n); ++i) {
      const uint32_t v00 = j * row + i, v10 = v00 + 1, v01 = v00 + row, v11 = v01 + 1;
      // v down the wall: v00 v01 v11 v10 is counter-clockwise seen from +z.
      mesh.indices.insert(mesh.indices.end(), {v00, v01, v11, v00, v11, v10});
    }
  }
  return mesh;
}

// A width x height RGBA8 texture of random colours; alpha from `alphas`
// (cycled in 3x3-texel blocks) when given, else opaque.
std::shared_ptr<const Texture> make_random_texture(int width, int height, uint32_t seed, ColorSpace space,
                                                   const std::vector<uint8_t>& alphas = {}) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> rgba(size_t(width) * size_t(height) * 4);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      uint8_t* t = &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
      t[0] = uint8_t(rng() >> 24);
      t[1] = uint8_t(rng() >> 24);
      t[2] = uint8_t(rng() >> 24);
      t[3] = alphas.empty() ? 255 : alphas[size_t((x / 3) + 7 * (y / 3)) % alphas.size()];
    }
  }
  return make_texture(width, height, rgba.data(), space);
}

Camera floor_camera() {
  Camera camera;
  camera.position = glm::vec3(0.3f, 1.4f, 6.0f);
  camera.focal_point = glm::vec3(0.0f, 0.2f, -10.0f);
  camera.view_angle_deg = 50.0f;
  camera.near = 0.1f;
  camera.far = 200.0f;
  return camera;
}

// The teapot and a textured floor under floor_camera(): every varying
// (colours, normals, uvs, tangents), a mesh without normals (face normals),
// and one with vertex colours.
Scene make_shading_scene() {
  Scene scene;
  scene.textures.push_back(make_random_texture(37, 23, 7, ColorSpace::kSrgb));
  Mesh floor = make_floor(24, 1.0f, 2.5f);
  floor.material.base_color_texture.texture = 0;
  scene.meshes.push_back(std::move(floor));
  Mesh teapot = make_teapot(6);
  teapot.material.base_color = glm::vec4(0.8f, 0.3f, 0.1f, 1.0f);
  scene.meshes.push_back(std::move(teapot));
  Mesh soup = test::make_soup(SoupKind::kSmall, 400, 31);  // vertex colours, no normals
  for (glm::vec3& p : soup.positions) p = p * 0.5f + glm::vec3(0.0f, 1.5f, 0.0f);
  scene.meshes.push_back(std::move(soup));
  return scene;
}

Camera teapot_camera(const Scene& scene, int width, int height) {
  Camera camera = frame_bounds(scene.bounds(), float(width) / float(height));
  camera = camera_elevation(camera_azimuth(camera, 30.0f), 20.0f);
  return camera;
}

Scene scene_of(Mesh mesh) {
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

RenderOptions sized(int width, int height, uint32_t aovs = kAovAll) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.aovs = aovs;
  // The counters are compared with the reference path's: every covered
  // sample counted, hidden or not.
  o.count_hidden_fragments = true;
  return o;
}

std::string mode_name(DepthMode mode) { return mode == DepthMode::kReversed ? "reversed" : "standard"; }

// ---- the comparison itself -----------------------------------------------------

// differences() finds a single flipped bit, says where, and tells -0 from +0.
TEST(FastPathCompare, ReportsTheFirstDifferingPixel) {
  RenderOptions o = sized(13, 7);
  o.ndc = true;
  const Scene scene = scene_of(make_layers_ndc(3, LayerOrder::kBackToFront, 1));
  const Reference a = render_reference(scene, Camera{}, o);
  ASSERT_TRUE(a.ok);
  EXPECT_TRUE(differences(a.fb, a.fb).empty());
  Framebuffer b = a.fb;
  b.color[4 * (2 * 13 + 5) + 1] ^= 1;    // pixel (5, 2), green
  b.color[4 * (6 * 13 + 12) + 0] ^= 1;   // pixel (12, 6)
  b.bary[2 * (3 * 13 + 4) + 1] += 1.0f;  // pixel (4, 3), b2
  const std::vector<std::string> d = differences(a.fb, b);
  ASSERT_EQ(d.size(), 2u) << ::testing::PrintToString(d);
  EXPECT_EQ(d[0].rfind("color: 2 of 364 values differ; first at pixel (5, 2)", 0), 0u) << d[0];
  EXPECT_EQ(d[1].rfind("bary: 1 of 182 values differ; first at pixel (4, 3)", 0), 0u) << d[1];
  Framebuffer c = a.fb;
  c.id.pop_back();
  EXPECT_EQ(differences(a.fb, c).size(), 1u);
  std::vector<std::string> s;
  RenderStats st = a.stats;
  stats_differences(a.stats, st, s);
  EXPECT_TRUE(s.empty());
  ++st.fragments_shaded;
  stats_differences(a.stats, st, s);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].rfind("stats.fragments_shaded", 0), 0u) << s[0];
  // Bitwise: -0 is not +0.
  Framebuffer z;
  z.width = 2;
  z.height = 1;
  z.depth = {0.0f, 1.0f};
  Framebuffer nz = z;
  nz.depth[0] = -0.0f;
  const std::vector<std::string> dz = differences(z, nz);
  ASSERT_EQ(dz.size(), 1u);
  EXPECT_EQ(dz[0].rfind("depth: 1 of 2 values differ; first at pixel (0, 0)", 0), 0u) << dz[0];
}

// ---- the SIMD targets --------------------------------------------------------

TEST(FastPathSimd, EveryListedTargetCanBeSelected) {
  SimdTargetGuard guard;
  const std::vector<std::string> targets = simd_targets();
  ASSERT_FALSE(targets.empty());
  EXPECT_EQ(std::set<std::string>(targets.begin(), targets.end()).size(), targets.size()) << "duplicates";
  // simd.h: the portable target is always compiled in. simd.h calls it
  // EMU128; Highway 1.0 (Debian 12) compiles and names it SCALAR.
  const bool portable = std::find(targets.begin(), targets.end(), "EMU128") != targets.end() ||
                        std::find(targets.begin(), targets.end(), "SCALAR") != targets.end();
  EXPECT_TRUE(portable) << "no portable target (EMU128 or SCALAR) among " << ::testing::PrintToString(targets);
  for (const std::string& t : targets) {
    EXPECT_TRUE(set_simd_target(t)) << t;
    EXPECT_EQ(simd_target(), t);
    // Asking for the list does not change the selection.
    EXPECT_EQ(simd_targets(), targets) << t;
    EXPECT_EQ(simd_target(), t);
  }
  EXPECT_TRUE(set_simd_target(""));
  EXPECT_EQ(simd_target(), targets.front());
  EXPECT_TRUE(set_simd_target(targets.back()));
  EXPECT_TRUE(set_simd_target("best"));
  EXPECT_EQ(simd_target(), targets.front());
}

TEST(FastPathSimd, UnknownTargetIsRefusedAndChangesNothing) {
  SimdTargetGuard guard;
  const std::vector<std::string> targets = simd_targets();
  ASSERT_FALSE(targets.empty());
  EXPECT_FALSE(set_simd_target("bogus"));
  EXPECT_EQ(simd_target(), targets.front());
  ASSERT_TRUE(set_simd_target(targets.back()));
  EXPECT_FALSE(set_simd_target("bogus"));
  EXPECT_FALSE(set_simd_target("avx2"));  // names are exact (Highway's spelling)
  EXPECT_FALSE(set_simd_target(" EMU128"));
  EXPECT_EQ(simd_target(), targets.back());
}

// The reference path is scalar: the selected target does not change it.
TEST(FastPathSimd, ReferencePathIgnoresTheTarget) {
  SimdTargetGuard guard;
  const Scene scene = make_shading_scene();
  RenderOptions o = sized(211, 133);
  o.shading = Shading::kPbr;
  const Camera camera = floor_camera();
  const Reference best = render_reference(scene, camera, o);
  ASSERT_TRUE(best.ok);
  EXPECT_GT(covered_pixels(best.fb), best.fb.pixel_count() / 2);
  for (const std::string& t : simd_targets()) {
    ASSERT_TRUE(set_simd_target(t));
    const Reference r = render_reference(scene, camera, o);
    ASSERT_TRUE(r.ok);
    const std::vector<std::string> d = differences(best.fb, r.fb);
    EXPECT_TRUE(d.empty()) << t << ": " << (d.empty() ? "" : d.front());
  }
}

// ---- random soups ------------------------------------------------------------

struct SoupCase {
  const char* name;
  SoupKind kind;
  int count;
  uint32_t seed;
  int width, height;
};

// Sizes off the 64 and 8 grids (and one on it), counts for time.
constexpr SoupCase kSoups[] = {
    {"Tiny", SoupKind::kTiny, 6000, 201, 333, 211},
    {"Small", SoupKind::kSmall, 3000, 202, 257, 129},
    {"Large", SoupKind::kLarge, 60, 203, 320, 180},
    {"Sliver", SoupKind::kSliver, 2500, 204, 301, 157},
    {"Offscreen", SoupKind::kOffscreen, 1500, 205, 256, 192},
    {"NearPlane", SoupKind::kNearPlane, 400, 206, 199, 113},
    {"Mixed", SoupKind::kMixed, 1500, 207, 400, 225},
};

void PrintTo(const SoupCase& c, std::ostream* os) { *os << c.name; }

class FastPathSoup : public ::testing::TestWithParam<SoupCase> {};

TEST_P(FastPathSoup, MatchesReferenceInBothDepthModes) {
  const SoupCase& c = GetParam();
  const Scene scene = scene_of(test::make_soup(c.kind, c.count, c.seed));
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    RenderOptions o = sized(c.width, c.height);
    o.depth_mode = mode;
    const Reference ref = check_fast_path(scene, test::soup_camera(), o, std::string(c.name) + " " + mode_name(mode));
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(ref.stats.triangles_in, uint64_t(c.count));
    EXPECT_GT(covered_pixels(ref.fb), size_t(50)) << mode_name(mode);
    if (c.kind == SoupKind::kNearPlane || c.kind == SoupKind::kOffscreen || c.kind == SoupKind::kLarge) {
      EXPECT_GT(ref.stats.triangles_clipped, uint64_t(0)) << "no clipping exercised";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Soups, FastPathSoup, ::testing::ValuesIn(kSoups),
                         [](const ::testing::TestParamInfo<SoupCase>& p) { return std::string(p.param.name); });

// Visibility rendering (Shading::kNone) of sub-pixel and small soups, the
// peer benchmark's case: tiny triangles go pixel by pixel there, and a mesh
// with as many indices as positions runs its vertex stage group by group
// in setup, in place when its corners are consecutive (as generated),
// gathered when they are permuted. The same soup with one unused vertex
// more takes the frame-wide vertex stage.
TEST(FastPathVisibility, SoupsWithDepthAndIds) {
  Mesh consecutive = test::make_soup(SoupKind::kTiny, 12000, 231);
  const Mesh small = test::make_soup(SoupKind::kSmall, 300, 232);
  for (const uint32_t i : small.indices) {
    consecutive.indices.push_back(uint32_t(consecutive.positions.size()));
    consecutive.positions.push_back(small.positions[i]);
    consecutive.colors.push_back(small.colors[i]);
    consecutive.uvs.push_back(small.uvs[i]);
  }
  Mesh permuted = consecutive;
  for (size_t t = 1; t < permuted.indices.size() / 3; t += 2) std::swap(permuted.indices[3 * t + 1], permuted.indices[3 * t + 2]);
  Mesh global = consecutive;
  global.positions.push_back(glm::vec3(0.0f));
  global.colors.push_back(glm::vec4(1.0f));
  global.uvs.push_back(glm::vec2(0.0f));
  const std::pair<const char*, const Mesh*> meshes[] = {{"consecutive", &consecutive}, {"permuted", &permuted}, {"global", &global}};
  for (const auto& [name, mesh] : meshes) {
    const Scene scene = scene_of(*mesh);
    for (const uint32_t aovs : {uint32_t(kAovDepth | kAovId), uint32_t(kAovDepth), uint32_t(kAovId), uint32_t(kAovNone)}) {
      for (const int msaa : {1, 4}) {
        if (msaa == 4 && aovs != (kAovDepth | kAovId)) continue;
        RenderOptions o = sized(999, 601, aovs);
        o.shading = Shading::kNone;
        o.cull = aovs == kAovId ? CullMode::kBack : CullMode::kNone;
        o.msaa = msaa;
        const std::string label = std::string(name) + " aovs " + std::to_string(aovs) + " msaa " + std::to_string(msaa);
        const Reference ref = check_fast_path(scene, test::soup_camera(), o, label);
        ASSERT_TRUE(ref.ok);
        EXPECT_GT(ref.stats.triangles_rasterized, 500u) << label;
        EXPECT_GT(ref.stats.triangles_empty, 1000u) << label;
        EXPECT_GT(ref.stats.fragments_shaded, 1000u) << label;
      }
    }
  }
}

// One full-size frame (1280x720: 20 x 11.25 tiles), enough triangles for
// several setup chunks.
TEST(FastPathFullFrame, Mixed1280x720) {
  Scene scene = scene_of(test::make_soup(SoupKind::kMixed, 500, 208));
  scene.meshes.push_back(test::make_soup(SoupKind::kTiny, 8000, 209));
  scene.meshes.push_back(test::make_soup(SoupKind::kSmall, 3000, 210));
  RenderOptions o = sized(1280, 720);
  const Reference ref = check_fast_path(scene, test::soup_camera(), o, "1280x720 mixed");
  ASSERT_TRUE(ref.ok);
  EXPECT_EQ(ref.stats.triangles_in, 11500u);
  EXPECT_GT(covered_pixels(ref.fb), ref.fb.pixel_count() / 4);
}

// ---- ties and borders ----------------------------------------------------------

TEST(FastPathTies, PixelCentreGridCoversEverySampleOnce) {
  struct Size {
    int w, h, step;
  };
  for (const Size s : {Size{333, 211, 6}, Size{256, 128, 8}, Size{130, 66, 5}}) {
    const Scene scene = scene_of(make_pixel_centre_grid(s.w, s.h, s.step, uint32_t(300 + s.w)));
    for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
      RenderOptions o = sized(s.w, s.h);
      o.ndc = true;
      o.depth_mode = mode;
      o.shading = Shading::kGouraud;
      const std::string label = "grid " + std::to_string(s.w) + "x" + std::to_string(s.h) + " " + mode_name(mode);
      const Reference ref = check_fast_path(scene, Camera{}, o, label);
      ASSERT_TRUE(ref.ok);
      // Watertight: every sample is covered exactly once.
      size_t not_once = 0;
      for (uint32_t n : ref.fb.overdraw) not_once += n != 1;
      EXPECT_EQ(not_once, 0u) << label;
      EXPECT_EQ(ref.stats.fragments, ref.fb.pixel_count()) << label;
    }
  }
}

TEST(FastPathTies, JitteredGridInNdc) {
  const Scene scene = scene_of(test::make_jittered_grid(40, 24, 310));
  for (DepthMode mode : {DepthMode::kStandard, DepthMode::kReversed}) {
    RenderOptions o = sized(320, 200);
    o.ndc = true;
    o.depth_mode = mode;
    o.shading = Shading::kNormal;
    const Reference ref = check_fast_path(scene, Camera{}, o, "jittered grid " + mode_name(mode));
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(ref.stats.fragments, ref.fb.pixel_count());
  }
}

TEST(FastPathTies, RectanglesOnTileAndBlockBorders) {
  for (const auto& [w, h] : {std::pair{256, 128}, std::pair{200, 131}, std::pair{129, 65}}) {
    const Scene scene = scene_of(make_tile_edge_rects(w, h, 150, uint32_t(320 + w)));
    for (DepthMode mode : {DepthMode::kStandard, DepthMode::kReversed}) {
      RenderOptions o = sized(w, h);
      o.ndc = true;
      o.depth_mode = mode;
      o.shading = Shading::kUnlit;
      const std::string label = "rects " + std::to_string(w) + "x" + std::to_string(h) + " " + mode_name(mode);
      const Reference ref = check_fast_path(scene, Camera{}, o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GT(covered_pixels(ref.fb), ref.fb.pixel_count() / 2) << label;
    }
  }
}

// ---- scenes of the project ------------------------------------------------------

TEST(FastPathScenes, BuiltinScene) {
  const Scene scene = make_builtin_scene();
  ASSERT_TRUE(scene.camera.has_value());
  for (const auto& [w, h] : {std::pair{320, 180}, std::pair{203, 97}}) {
    RenderOptions o = sized(w, h);
    o.shading = w == 320 ? Shading::kBlinn : Shading::kPbr;
    const Reference ref = check_fast_path(scene, *scene.camera, o, "builtin " + std::to_string(w));
    ASSERT_TRUE(ref.ok);
    EXPECT_GT(covered_pixels(ref.fb), ref.fb.pixel_count() / 2);
    EXPECT_GT(distinct_colors(ref.fb), size_t(50));
  }
}

TEST(FastPathScenes, Teapot) {
  const Scene scene = scene_of(make_teapot(10));
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    RenderOptions o = sized(300, 260);
    o.depth_mode = mode;
    o.shading = mode == DepthMode::kReversed ? Shading::kPhong : Shading::kBlinn;
    const Reference ref = check_fast_path(scene, teapot_camera(scene, o.width, o.height), o, "teapot " + mode_name(mode));
    ASSERT_TRUE(ref.ok);
    EXPECT_GT(covered_pixels(ref.fb), ref.fb.pixel_count() / 10);
  }
}

// ---- every shading mode, with all AOVs and none ---------------------------------

TEST(FastPathOptions, EveryShadingModeWithAllAndNoAovs) {
  const Scene scene = make_shading_scene();
  const Camera camera = floor_camera();
  for (Shading shading : {Shading::kUnlit, Shading::kFlat, Shading::kGouraud, Shading::kPhong, Shading::kBlinn,
                          Shading::kNormal, Shading::kDepth, Shading::kPbr, Shading::kNone}) {
    for (uint32_t aovs : {uint32_t(kAovAll), uint32_t(kAovNone)}) {
      RenderOptions o = sized(197, 131, aovs);
      o.shading = shading;
      const std::string label = "shading " + std::to_string(int(shading)) + (aovs ? " all aovs" : " no aovs");
      const Reference ref = check_fast_path(scene, camera, o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GT(ref.stats.fragments_shaded, uint64_t(10000)) << label;
      if (shading == Shading::kNone) {
        EXPECT_EQ(distinct_colors(ref.fb), 1u) << label;  // the background only
      } else {
        EXPECT_GT(distinct_colors(ref.fb), 10u) << label;
      }
    }
  }
}

// A subset of AOVs: each buffer alone.
TEST(FastPathOptions, EachAovAlone) {
  const Scene scene = make_shading_scene();
  for (uint32_t aov : {uint32_t(kAovDepth), uint32_t(kAovId), uint32_t(kAovBary), uint32_t(kAovNormal),
                       uint32_t(kAovOverdraw)}) {
    RenderOptions o = sized(130, 70, aov);
    o.shading = Shading::kUnlit;
    const Reference ref = check_fast_path(scene, floor_camera(), o, "aov " + std::to_string(aov));
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(ref.fb.aovs, aov);
  }
}

// ---- depth -------------------------------------------------------------------------

constexpr DepthFunc kDepthFuncs[] = {DepthFunc::kLess,    DepthFunc::kLEqual, DepthFunc::kGreater,
                                     DepthFunc::kGEqual,  DepthFunc::kEqual,  DepthFunc::kAlways,
                                     DepthFunc::kNever};

TEST(FastPathDepth, EveryFunctionBothModesWriteOnAndOffInNdc) {
  const Scene scene = scene_of(make_layered_ndc(240, 400));
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    for (DepthFunc func : kDepthFuncs) {
      for (bool write : {true, false}) {
        RenderOptions o = sized(131, 97);
        o.ndc = true;
        o.depth_mode = mode;
        o.depth_func = func;
        o.depth_write = write;
        o.shading = Shading::kUnlit;
        const std::string label = "ndc " + mode_name(mode) + " func " + std::to_string(int(func)) +
                                  (write ? " write" : " no write");
        const Reference ref = check_fast_path(scene, Camera{}, o, label);
        ASSERT_TRUE(ref.ok);
        // Nothing is farther than the clear value (depth is clamped to [0, 1]).
        const bool impossible = func == DepthFunc::kNever ||
                                (mode == DepthMode::kStandard && func == DepthFunc::kGreater) ||
                                (mode == DepthMode::kReversed && func == DepthFunc::kLess);
        if (impossible) {
          EXPECT_EQ(ref.stats.fragments_shaded, 0u) << label;
          EXPECT_EQ(covered_pixels(ref.fb), 0u) << label;
        } else {
          // Even kEqual passes somewhere: the triangles at z = 1 meet the
          // clear value (and their copies meet them).
          EXPECT_GT(ref.stats.fragments_shaded, uint64_t(100)) << label;
        }
        if (func == DepthFunc::kAlways) {
          EXPECT_EQ(ref.stats.fragments_shaded, ref.stats.fragments) << label;
        }
      }
    }
  }
}

TEST(FastPathDepth, EveryFunctionBothModesWithACamera) {
  Scene scene = scene_of(test::make_soup(SoupKind::kMixed, 1200, 410));
  // Duplicates: exact depth ties.
  Mesh copy = scene.meshes[0];
  copy.indices.resize(copy.indices.size() / 3);
  scene.meshes.push_back(copy);
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    for (DepthFunc func : kDepthFuncs) {
      RenderOptions o = sized(128, 77);
      o.depth_mode = mode;
      o.depth_func = func;
      o.depth_write = func != DepthFunc::kGEqual;  // one without writes
      const std::string label = "camera " + mode_name(mode) + " func " + std::to_string(int(func));
      const Reference ref = check_fast_path(scene, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GT(ref.stats.fragments, uint64_t(1000)) << label;
    }
  }
}

// Coplanar meshes: the one with negative polygon offset must win, the one
// with positive offset lose; a huge offset saturates the clamp to [0, 1].
TEST(FastPathDepth, PolygonOffset) {
  Scene scene;
  // A tilted plane (depth slope matters for the factor term).
  Mesh base = make_wall(-2.0f, 2.0f, -1.5f, 1.5f, 0.0f, 12, 1.0f);
  for (glm::vec3& p : base.positions) p.z = 0.4f * p.x - 0.3f * p.y;
  base.material.base_color = glm::vec4(0.9f, 0.1f, 0.1f, 1.0f);
  const uint32_t n = uint32_t(base.triangle_count());
  Mesh pulled = base, pushed = base, saturated = base;
  pushed.material.base_color = glm::vec4(0.1f, 0.1f, 0.9f, 1.0f);
  pushed.polygon_offset = PolygonOffset{2.0f, 2.0f};
  pulled.material.base_color = glm::vec4(0.1f, 0.9f, 0.1f, 1.0f);
  pulled.polygon_offset = PolygonOffset{-1.0f, -1.0f};
  saturated.material.base_color = glm::vec4(0.9f, 0.9f, 0.1f, 1.0f);
  saturated.polygon_offset = PolygonOffset{0.0f, -1e9f};
  for (glm::vec3& p : saturated.positions) p = p * 0.3f + glm::vec3(0.0f, 0.0f, -0.5f);  // behind, but pulled
  scene.meshes = {base, pushed, pulled, saturated};
  Camera camera = test::soup_camera();
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    RenderOptions o = sized(241, 150);
    o.depth_mode = mode;
    o.shading = Shading::kUnlit;
    const Reference ref = check_fast_path(scene, camera, o, "polygon offset " + mode_name(mode));
    ASSERT_TRUE(ref.ok);
    const size_t base_px = pixels_with_id_in(ref.fb, 0, n), pushed_px = pixels_with_id_in(ref.fb, n, 2 * n),
                 pulled_px = pixels_with_id_in(ref.fb, 2 * n, 3 * n),
                 saturated_px = pixels_with_id_in(ref.fb, 3 * n, 4 * n);
    EXPECT_GT(pulled_px, 10 * (base_px + pushed_px)) << mode_name(mode);
    EXPECT_GT(saturated_px, size_t(100)) << mode_name(mode);
  }
  // The same in NDC.
  Scene ndc = scene_of(make_layers_ndc(2, LayerOrder::kFrontToBack, 420));
  Mesh over = make_layers_ndc(1, LayerOrder::kFrontToBack, 421);
  over.polygon_offset = PolygonOffset{0.0f, -4.0f};  // at the nearest layer's depth, pulled
  ndc.meshes.push_back(over);
  RenderOptions o = sized(96, 80);
  o.ndc = true;
  const Reference ref = check_fast_path(ndc, Camera{}, o, "polygon offset ndc");
  ASSERT_TRUE(ref.ok);
  EXPECT_EQ(pixels_with_id_in(ref.fb, 4, 6), ref.fb.pixel_count());
}

// Hierarchical-Z territory: 50 screen-covering layers.
TEST(FastPathDepth, DeepOverdrawFrontToBackAndBackToFront) {
  constexpr int kLayers = 50;
  for (const auto& [w, h] : {std::pair{128, 128}, std::pair{141, 83}}) {
    for (LayerOrder order : {LayerOrder::kFrontToBack, LayerOrder::kBackToFront, LayerOrder::kShuffled}) {
      const Scene scene = scene_of(make_layers_ndc(kLayers, order, 430));
      for (DepthMode mode : {DepthMode::kStandard, DepthMode::kReversed}) {
        if (order == LayerOrder::kShuffled && mode == DepthMode::kReversed) continue;
        RenderOptions o = sized(w, h);
        o.ndc = true;
        o.depth_mode = mode;
        o.shading = Shading::kUnlit;
        const std::string label = "layers " + std::to_string(w) + " order " + std::to_string(int(order)) + " " +
                                  mode_name(mode);
        const Reference ref = check_fast_path(scene, Camera{}, o, label);
        ASSERT_TRUE(ref.ok);
        const uint64_t pixels = ref.fb.pixel_count();
        EXPECT_EQ(ref.stats.fragments, kLayers * pixels) << label;
        size_t not_all = 0;
        for (uint32_t c : ref.fb.overdraw) not_all += c != kLayers;
        EXPECT_EQ(not_all, 0u) << label;
        if (order == LayerOrder::kFrontToBack) {
          EXPECT_EQ(ref.stats.fragments_shaded, pixels) << label;
        }
        if (order == LayerOrder::kBackToFront) {
          EXPECT_EQ(ref.stats.fragments_shaded, kLayers * pixels) << label;
        }
        // The nearest layer (its two triangles) is what is seen.
        const uint32_t nearest = order == LayerOrder::kFrontToBack ? 0 : order == LayerOrder::kBackToFront ? 2 * (kLayers - 1) : 0;
        if (order != LayerOrder::kShuffled) {
          EXPECT_EQ(pixels_with_id_in(ref.fb, nearest, nearest + 2), pixels) << label;
        }
        // The overdraw AOV turns hierarchical Z off: without it (and with
        // no AOV at all) the hidden layers are rejected per tile and per
        // block, and their covered samples still counted exactly.
        for (const uint32_t aovs : {uint32_t(kAovAll & ~kAovOverdraw), uint32_t(kAovNone)}) {
          o.aovs = aovs;
          const std::string hiz_label = label + " aovs " + std::to_string(aovs);
          const Reference hiz = check_fast_path(scene, Camera{}, o, hiz_label);
          ASSERT_TRUE(hiz.ok);
          EXPECT_EQ(hiz.stats.fragments, kLayers * pixels) << hiz_label;
        }
        o.aovs = kAovAll;
      }
    }
  }
  // With a camera and a perspective depth, and with depth writes off (every
  // layer passes against the clear value: no hierarchical rejection).
  for (bool front_to_back : {true, false}) {
    constexpr int kWorldLayers = 24;
    const Scene scene = scene_of(make_layers_world(kWorldLayers, front_to_back, 440));
    for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
      for (bool write : {true, false}) {
        RenderOptions o = sized(104, 66);
        o.depth_mode = mode;
        o.depth_write = write;
        o.shading = write ? Shading::kBlinn : Shading::kUnlit;
        const std::string label = std::string("world layers ") + (front_to_back ? "front first " : "back first ") +
                                  mode_name(mode) + (write ? "" : " no write");
        const Reference ref = check_fast_path(scene, test::soup_camera(), o, label);
        ASSERT_TRUE(ref.ok);
        const uint64_t pixels = ref.fb.pixel_count();
        EXPECT_EQ(ref.stats.fragments, kWorldLayers * pixels) << label;
        EXPECT_EQ(ref.stats.fragments_shaded, (front_to_back && write) ? pixels : kWorldLayers * pixels) << label;
      }
    }
  }
}

// No far plane (infinite far in reversed mode; clip_far off in standard).
TEST(FastPathDepth, InfiniteFarAndNoFarClip) {
  const Scene scene = scene_of(test::make_soup(SoupKind::kLarge, 40, 450));
  Camera camera = test::soup_camera();
  camera.far = std::numeric_limits<float>::infinity();
  RenderOptions o = sized(150, 100);
  const Reference inf = check_fast_path(scene, camera, o, "infinite far");
  ASSERT_TRUE(inf.ok);
  EXPECT_GT(covered_pixels(inf.fb), size_t(1000));
  camera = test::soup_camera();
  camera.far = 12.0f;  // cuts through the soup
  o.clip_far = false;
  o.depth_mode = DepthMode::kStandard;
  const Reference ref = check_fast_path(scene, camera, o, "no far clip");
  ASSERT_TRUE(ref.ok);
  EXPECT_GT(covered_pixels(ref.fb), size_t(1000));
}

// ---- culling, interpolation, projection ------------------------------------

TEST(FastPathOptions, CullModes) {
  const Scene scene = scene_of(test::make_soup(SoupKind::kMixed, 2000, 500));
  for (CullMode cull : {CullMode::kNone, CullMode::kBack, CullMode::kFront}) {
    RenderOptions o = sized(222, 125);
    o.cull = cull;
    const Reference ref = check_fast_path(scene, test::soup_camera(), o, "cull " + std::to_string(int(cull)));
    ASSERT_TRUE(ref.ok);
    if (cull == CullMode::kNone) {
      EXPECT_EQ(ref.stats.triangles_culled, 0u);
    } else {
      EXPECT_GT(ref.stats.triangles_culled, 300u);
    }
  }
  // The fast path decides culled, degenerate and empty triangles in SIMD
  // (triage_triangles), the reference one by one: a tiny soup (most
  // triangles empty at 1x) with zero-area and non-finite triangles mixed
  // in, every culling mode, 1x and 4x MSAA (no centre test there).
  Mesh tiny = test::make_soup(SoupKind::kTiny, 5000, 501);
  const size_t base = tiny.positions.size();
  for (int i = 0; i < 300; ++i) {
    const uint32_t a = uint32_t(7 * i % base), b = uint32_t((7 * i + 1) % base);
    const uint32_t zero_area[3] = {a, b, a};  // a repeated corner
    for (uint32_t v : zero_area) tiny.indices.push_back(v);
  }
  tiny.positions.push_back(glm::vec3(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f));
  if (!tiny.normals.empty()) tiny.normals.push_back(glm::vec3(0.0f, 0.0f, 1.0f));
  if (!tiny.colors.empty()) tiny.colors.push_back(glm::vec4(1.0f));
  if (!tiny.uvs.empty()) tiny.uvs.push_back(glm::vec2(0.0f));
  if (!tiny.tangents.empty()) tiny.tangents.push_back(glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
  for (int i = 0; i < 70; ++i) {
    tiny.indices.push_back(uint32_t(i));
    tiny.indices.push_back(uint32_t(base));
    tiny.indices.push_back(uint32_t(i + 1));
  }
  const Scene tiny_scene = scene_of(std::move(tiny));
  for (const int msaa : {1, 4}) {
    for (CullMode cull : {CullMode::kNone, CullMode::kBack, CullMode::kFront}) {
      RenderOptions o = sized(801, 451);
      o.cull = cull;
      o.msaa = msaa;
      const std::string label = "tiny cull " + std::to_string(int(cull)) + " msaa " + std::to_string(msaa);
      const Reference ref = check_fast_path(tiny_scene, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GE(ref.stats.triangles_degenerate, 300u) << label;
      EXPECT_EQ(ref.stats.triangles_nonfinite, 70u) << label;
      if (cull != CullMode::kNone) {
        EXPECT_GT(ref.stats.triangles_culled, 1000u) << label;
      }
      EXPECT_GT(ref.stats.triangles_rasterized, 50u) << label;
      // Nothing here is clipped, so every triangle is counted exactly once.
      EXPECT_EQ(ref.stats.triangles_clipped, 0u) << label;
      EXPECT_EQ(ref.stats.triangles_nonfinite + ref.stats.triangles_culled + ref.stats.triangles_degenerate +
                    ref.stats.triangles_empty + ref.stats.triangles_rasterized,
                ref.stats.triangles_in)
          << label;
      if (msaa == 1) {
        EXPECT_GT(ref.stats.triangles_empty, 1000u) << label;
      }
    }
  }
  // Single-sided PBR materials are back-face culled without an explicit mode.
  Scene pbr = make_shading_scene();
  pbr.meshes[1].material.pbr = true;
  pbr.meshes[1].material.metallic = 0.3f;
  pbr.meshes[1].material.roughness = 0.4f;
  RenderOptions o = sized(160, 100);
  o.shading = Shading::kPbr;
  const Reference ref = check_fast_path(pbr, floor_camera(), o, "cull single sided");
  ASSERT_TRUE(ref.ok);
  EXPECT_GT(ref.stats.triangles_culled, 0u);
}

TEST(FastPathOptions, AffineInterpolation) {
  const Scene scene = make_shading_scene();
  for (Shading shading : {Shading::kUnlit, Shading::kBlinn}) {
    RenderOptions o = sized(181, 103);
    o.interpolation = Interpolation::kAffine;
    o.shading = shading;
    const Reference ref = check_fast_path(scene, floor_camera(), o, "affine " + std::to_string(int(shading)));
    ASSERT_TRUE(ref.ok);
    // Not the perspective-correct image.
    o.interpolation = Interpolation::kPerspective;
    const Reference persp = render_reference(scene, floor_camera(), o);
    ASSERT_TRUE(persp.ok);
    EXPECT_FALSE(differences(ref.fb, persp.fb).empty());
  }
  const Scene soup = scene_of(test::make_soup(SoupKind::kMixed, 1500, 501));
  RenderOptions o = sized(190, 110);
  o.interpolation = Interpolation::kAffine;
  o.shading = Shading::kGouraud;
  check_fast_path(soup, test::soup_camera(), o, "affine soup");
}

TEST(FastPathOptions, OrthographicCamera) {
  const Scene scene = scene_of(make_teapot(8));
  Camera camera = teapot_camera(scene, 240, 170);
  camera.projection = Projection::kOrthographic;
  camera.ortho_height = 4.0f;
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    for (Shading shading : {Shading::kBlinn, Shading::kDepth}) {
      RenderOptions o = sized(240, 170);
      o.depth_mode = mode;
      o.shading = shading;
      const std::string label = "ortho " + mode_name(mode) + " " + std::to_string(int(shading));
      const Reference ref = check_fast_path(scene, camera, o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GT(covered_pixels(ref.fb), ref.fb.pixel_count() / 5) << label;
    }
  }
}

TEST(FastPathOptions, BackgroundAndNdcReversedFlat) {
  const Scene scene = scene_of(test::make_jittered_grid(9, 7, 510, 0.3f));
  RenderOptions o = sized(111, 77);
  o.ndc = true;
  o.depth_mode = DepthMode::kReversed;
  o.shading = Shading::kFlat;
  o.background = glm::vec4(0.2f, 0.4f, 0.6f, 0.0f);
  const Reference ref = check_fast_path(scene, Camera{}, o, "ndc reversed flat");
  ASSERT_TRUE(ref.ok);
  EXPECT_EQ(covered_pixels(ref.fb), ref.fb.pixel_count());
}

// ---- textures and alpha ---------------------------------------------------------

TEST(FastPathTextures, BaseColourTextureEveryFilter) {
  const Scene scene = make_shading_scene();
  struct Variant {
    std::optional<TextureFilter> filter;
    int anisotropy;
  };
  for (const Variant v : {Variant{std::nullopt, 1}, Variant{TextureFilter::kNearest, 1},
                          Variant{TextureFilter::kBilinear, 1}, Variant{TextureFilter::kTrilinear, 8}}) {
    RenderOptions o = sized(255, 143);  // odd: 2x2 quads cross the last column and row
    o.shading = Shading::kUnlit;
    o.texture_filter = v.filter;
    o.anisotropy = v.anisotropy;
    const std::string label =
        "texture filter " + (v.filter ? std::to_string(int(*v.filter)) : std::string("default")) + " aniso " +
        std::to_string(v.anisotropy);
    const Reference ref = check_fast_path(scene, floor_camera(), o, label);
    ASSERT_TRUE(ref.ok);
    EXPECT_GT(distinct_colors(ref.fb), size_t(200)) << label;
  }
}

// The textured list runs on over consecutive records of one material
// (raster_tile's flush_textured): their colours must still land in the
// records' order, each record shaded with its own triangle. A floor folded
// over itself (one indexed mesh, so set up on demand: each record's
// triangle is rebuilt into one slot that the next overwrites), its second
// half above the first and drawn after it, so that its records overwrite
// earlier ones of the same list; a textured soup whose tiny triangles
// (which shade at once) come between its other ones, followed by a soup of
// another texture (its list must not join the first's) and an untextured
// one.
TEST(FastPathTextures, ConsecutiveTexturedRecordsKeepTheirOrder) {
  // The folded floor, under floor_camera().
  Scene floors;
  floors.textures.push_back(make_random_texture(16, 16, 23, ColorSpace::kSrgb));
  Mesh floor = make_floor(16, 1.0f, 1.7f);
  const Mesh upper = make_floor(12, 1.1f, 0.9f);
  const uint32_t base = uint32_t(floor.positions.size());
  for (size_t v = 0; v < upper.positions.size(); ++v) {
    floor.positions.push_back(upper.positions[v] + glm::vec3(0.4f, 0.35f, -0.3f));
    floor.normals.push_back(upper.normals[v]);
    floor.uvs.push_back(upper.uvs[v]);
    floor.tangents.push_back(upper.tangents[v]);
  }
  for (uint32_t i : upper.indices) floor.indices.push_back(base + i);
  floor.material.base_color_texture.texture = 0;
  floors.meshes.push_back(std::move(floor));
  // The soups, under soup_camera(): small and tiny triangles of one mesh,
  // alternating (vertex colours and uvs), then a soup of another textured
  // material, then an untextured one.
  Scene soups;
  soups.textures.push_back(make_random_texture(16, 16, 25, ColorSpace::kSrgb));
  soups.textures.push_back(make_random_texture(8, 8, 24, ColorSpace::kSrgb));
  const Mesh small = test::make_soup(SoupKind::kSmall, 3000, 77);
  const Mesh tiny = test::make_soup(SoupKind::kTiny, 3000, 76);
  Mesh soup;
  for (size_t t = 0; t < small.triangle_count() + tiny.triangle_count(); ++t) {
    const Mesh& from = t % 2 ? tiny : small;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = from.indices[3 * (t / 2) + size_t(k)];
      soup.indices.push_back(uint32_t(soup.positions.size()));
      soup.positions.push_back(from.positions[v]);
      soup.colors.push_back(from.colors[v]);
      soup.uvs.push_back(from.uvs[v]);
    }
  }
  soup.material.base_color_texture.texture = 0;
  Mesh other = test::make_soup(SoupKind::kSmall, 800, 79);
  other.material.base_color_texture.texture = 1;
  other.material.base_color = glm::vec4(0.5f, 0.9f, 0.7f, 1.0f);
  Mesh plain = test::make_soup(SoupKind::kSmall, 800, 78);
  // Each triangle moved to a quarter of its distance from the view axis, its
  // size kept: the soups overlap.
  for (Mesh* m : {&soup, &plain, &other}) {
    for (size_t t = 0; t + 2 < m->positions.size(); t += 3) {
      const glm::vec3 c = (m->positions[t] + m->positions[t + 1] + m->positions[t + 2]) / 3.0f;
      const glm::vec3 shift(-c.x * 0.75f, -c.y * 0.75f, 0.0f);
      for (size_t k = 0; k < 3; ++k) m->positions[t + k] += shift;
    }
  }
  soups.meshes.push_back(std::move(soup));
  soups.meshes.push_back(std::move(other));
  soups.meshes.push_back(std::move(plain));

  struct Case {
    const Scene* scene;
    Camera camera;
    const char* name;
    int width, height;
  };
  for (const Case& c : {Case{&floors, floor_camera(), "folded floor", 320, 200},
                        Case{&soups, test::soup_camera(), "soups", 960, 540}}) {
    for (const Shading shading : {Shading::kUnlit, Shading::kBlinn}) {
      for (const uint32_t aovs : {0u, uint32_t(kAovId)}) {
        RenderOptions o = sized(c.width, c.height, aovs);
        o.shading = shading;
        const std::string label = std::string(c.name) + (shading == Shading::kBlinn ? " blinn" : " unlit") +
                                  (aovs ? " with ids" : " without aovs");
        const Reference ref = check_fast_path(*c.scene, c.camera, o, label);
        ASSERT_TRUE(ref.ok) << label;
        EXPECT_GT(distinct_colors(ref.fb), size_t(500)) << label;
        // Not vacuous: the records overlap (more fragments than covered
        // pixels), and the fast path set the floor up on demand.
        if (aovs) {
          EXPECT_GT(ref.stats.fragments, covered_pixels(ref.fb) + 5000) << label;
        }
        if (c.scene == &floors) {
          Renderer fast;
          Framebuffer fb;
          o.path = RenderPath::kFast;
          const Result<RenderStats> r = fast.render(*c.scene, c.camera, o, fb);
          ASSERT_TRUE(r) << label;
          EXPECT_GT(r.value().setups_on_demand, 100u) << label;
        }
      }
    }
  }
}

// Every PBR texture slot, with tangents (normal mapping), and the wrap modes.
TEST(FastPathTextures, PbrMaterialWithEveryTexture) {
  Scene scene;
  scene.textures.push_back(make_random_texture(40, 30, 11, ColorSpace::kSrgb));    // base colour
  scene.textures.push_back(make_random_texture(16, 16, 12, ColorSpace::kLinear));  // metallic-roughness
  scene.textures.push_back(make_random_texture(21, 13, 13, ColorSpace::kLinear));  // normal
  scene.textures.push_back(make_random_texture(8, 8, 14, ColorSpace::kLinear));    // occlusion
  scene.textures.push_back(make_random_texture(5, 9, 15, ColorSpace::kSrgb));      // emissive
  Mesh floor = make_floor(16, 1.5f, 3.0f);
  Material& m = floor.material;
  m.pbr = true;
  m.double_sided = true;
  m.metallic = 0.7f;
  m.roughness = 0.35f;
  m.base_color = glm::vec4(1.0f);
  m.base_color_texture.texture = 0;
  m.metallic_roughness_texture.texture = 1;
  m.normal_texture.texture = 2;
  m.normal_texture.scale = 0.8f;
  m.occlusion_texture.texture = 3;
  m.emissive_texture.texture = 4;
  m.emissive = glm::vec3(0.2f, 0.1f, 0.05f);
  m.base_color_texture.sampler.wrap_u = Wrap::kMirroredRepeat;
  m.base_color_texture.sampler.wrap_v = Wrap::kClampToEdge;
  m.normal_texture.sampler.filter = TextureFilter::kBilinear;
  m.emissive_texture.sampler.filter = TextureFilter::kNearest;
  scene.meshes.push_back(std::move(floor));
  // Without the barycentric AOV too: setup on demand then reads every
  // varying, tangents included, straight from the mesh (CornerSources).
  for (uint32_t aovs : {uint32_t(kAovAll), uint32_t(kAovNone)}) {
    RenderOptions o = sized(210, 150, aovs);
    o.shading = Shading::kPbr;
    const std::string label = aovs ? "pbr textures, all aovs" : "pbr textures, no aovs";
    const Reference ref = check_fast_path(scene, floor_camera(), o, label);
    ASSERT_TRUE(ref.ok);
    EXPECT_GT(distinct_colors(ref.fb), size_t(500)) << label;
  }
}

// alphaMode MASK: texels below the cutoff are discarded before the depth
// write, so a wall drawn after the masked one shows through its holes.
// A textured wall with holes where its alpha is below the cutoff (under
// kMask), in front of an opaque wall drawn after it.
Scene make_masked_walls(AlphaMode alpha_mode) {
  Scene scene;
  // Alpha 127 is below the 0.5 cutoff, 128 above.
  scene.textures.push_back(make_random_texture(12, 12, 21, ColorSpace::kSrgb, {0, 255, 127, 128, 40, 255, 0}));
  Mesh front = make_wall(-1.5f, 1.5f, -1.0f, 1.0f, 0.0f, 6, 2.0f);
  front.material.alpha_mode = alpha_mode;
  front.material.alpha_cutoff = 0.5f;
  front.material.base_color_texture.texture = 0;
  front.material.base_color_texture.sampler.filter = TextureFilter::kNearest;
  Mesh back = make_wall(-3.0f, 3.0f, -2.0f, 2.0f, -1.0f, 2, 1.0f);
  back.material.base_color = glm::vec4(0.2f, 0.8f, 0.3f, 1.0f);
  scene.meshes.push_back(std::move(front));
  scene.meshes.push_back(std::move(back));  // drawn after: needs the holes' depth untouched
  return scene;
}

// Deferred shading: untextured opaque walls take their pixels and are
// shaded at the tile's end, unless a record that writes its colour at once
// (a textured wall, opaque or alpha-masked) comes between: the pixels owned
// before it must be shaded before it, or their late colour would cover it.
// Walls drawn back, textured middle, front, and the other way round, with
// no AOV (where shading is deferred) and with ids.
TEST(FastPathTextures, DeferredShadingAroundTexturedWalls) {
  for (AlphaMode alpha_mode : {AlphaMode::kOpaque, AlphaMode::kMask}) {
    for (bool back_first : {true, false}) {
      Scene scene;
      scene.textures.push_back(make_random_texture(12, 12, 22, ColorSpace::kSrgb, {0, 255, 127, 128, 40, 255, 0}));
      Mesh back = make_wall(-3.0f, 3.0f, -2.0f, 2.0f, -1.0f, 5, 1.0f);
      back.material.base_color = glm::vec4(0.2f, 0.8f, 0.3f, 1.0f);
      Mesh middle = make_wall(-1.5f, 1.5f, -1.0f, 1.0f, 0.0f, 6, 2.0f);
      middle.material.alpha_mode = alpha_mode;
      middle.material.alpha_cutoff = 0.5f;
      middle.material.base_color_texture.texture = 0;
      Mesh front = make_wall(-0.5f, 0.7f, -0.4f, 1.4f, 0.5f, 3, 1.0f);
      front.material.base_color = glm::vec4(0.9f, 0.2f, 0.6f, 1.0f);
      if (back_first) {
        scene.meshes.push_back(std::move(back));
        scene.meshes.push_back(std::move(middle));
        scene.meshes.push_back(std::move(front));
      } else {
        scene.meshes.push_back(std::move(front));
        scene.meshes.push_back(std::move(middle));
        scene.meshes.push_back(std::move(back));
      }
      for (Shading shading : {Shading::kBlinn, Shading::kUnlit}) {
        for (uint32_t aovs : {uint32_t(kAovNone), uint32_t(kAovId)}) {
          RenderOptions o = sized(203, 141, aovs);
          o.shading = shading;
          const std::string label = std::string(back_first ? "back first" : "front first") +
                                    (alpha_mode == AlphaMode::kMask ? " mask" : " opaque") + " shading " +
                                    std::to_string(int(shading)) + " aovs " + std::to_string(aovs);
          const Reference ref = check_fast_path(scene, Camera{}, o, label);
          ASSERT_TRUE(ref.ok) << label;
          EXPECT_GT(distinct_colors(ref.fb), size_t(20)) << label;
        }
      }
    }
  }
}

TEST(FastPathTextures, AlphaMaskDiscards) {
  const auto make = make_masked_walls;
  const Scene masked = make(AlphaMode::kMask);
  const uint32_t front_tris = uint32_t(masked.meshes[0].triangle_count());
  const uint32_t all_tris = uint32_t(masked.triangle_count());
  // (Visibility rendering with only the depth and id AOVs is what the fast
  // path draws from bin records alone, opaque meshes only: the masked wall
  // must not be.)
  for (const auto& [shading, aovs] : {std::pair{Shading::kUnlit, uint32_t(kAovAll)}, std::pair{Shading::kPbr, uint32_t(kAovAll)},
                                      std::pair{Shading::kNone, uint32_t(kAovAll)},
                                      std::pair{Shading::kNone, uint32_t(kAovDepth | kAovId)}}) {
    for (std::optional<TextureFilter> filter : {std::optional<TextureFilter>{}, std::optional{TextureFilter::kTrilinear}}) {
      RenderOptions o = sized(199, 123, aovs);
      o.shading = shading;
      o.texture_filter = filter;
      const std::string label = "alpha mask " + std::to_string(int(shading)) + (filter ? " trilinear" : "") +
                                " aovs " + std::to_string(aovs);
      const Reference ref = check_fast_path(masked, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      const Reference opaque = render_reference(make(AlphaMode::kOpaque), test::soup_camera(), o);
      ASSERT_TRUE(opaque.ok);
      EXPECT_GT(pixels_with_id_in(ref.fb, 0, front_tris), size_t(1000)) << label;
      EXPECT_GT(pixels_with_id_in(ref.fb, front_tris, all_tris),
                pixels_with_id_in(opaque.fb, front_tris, all_tris) + 1000)
          << label << ": the back wall does not show through the holes";
      // Coverage does not depend on alpha.
      EXPECT_EQ(ref.stats.fragments, opaque.stats.fragments) << label;
    }
  }
}

// ---- hostile input ---------------------------------------------------------------

TEST(FastPathHostile, NonFinitePositions) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Mesh mesh = test::make_soup(SoupKind::kSmall, 1500, 600);
  Mesh huge = test::make_soup(SoupKind::kLarge, 30, 601);
  uint64_t poisoned = 0;
  for (size_t t = 0; t < mesh.triangle_count(); t += 7) {
    glm::vec3& p = mesh.positions[mesh.indices[3 * t + t % 3]];
    const float bad[] = {nan, inf, -inf};
    p[int(t % 3)] = bad[(t / 7) % 3];
    ++poisoned;
  }
  // Finite but enormous: infinite (or not) only in clip space.
  for (size_t v = 0; v < huge.positions.size(); v += 5) huge.positions[v] *= (v % 2 ? 1e30f : 3e38f);
  Scene scene;
  scene.meshes = {mesh, huge};
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    RenderOptions o = sized(213, 120);
    o.depth_mode = mode;
    const Camera camera = test::soup_camera();
    const Reference ref = check_fast_path(scene, camera, o, "non-finite " + mode_name(mode));
    ASSERT_TRUE(ref.ok);
    // The huge triangles that overflow in clip space count too.
    const glm::mat4 m = clip_matrix(camera, o.width, o.height, mode);
    uint64_t overflow = 0;
    for (size_t t = 0; t < huge.triangle_count(); ++t) {
      bool finite = true;
      for (int k = 0; k < 3; ++k) {
        const glm::vec4 c = transform_to_clip(m, huge.positions[huge.indices[3 * t + size_t(k)]]);
        finite = finite && std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w);
      }
      overflow += !finite;
    }
    EXPECT_GT(overflow, 0u);
    EXPECT_EQ(ref.stats.triangles_nonfinite, poisoned + overflow) << mode_name(mode);
    EXPECT_GT(covered_pixels(ref.fb), size_t(1000));
  }
  // In NDC too.
  Scene ndc = scene_of(test::make_jittered_grid(10, 6, 602));
  ndc.meshes[0].positions[17].x = nan;
  ndc.meshes[0].positions[23].y = inf;
  RenderOptions o = sized(97, 61);
  o.ndc = true;
  const Reference ref = check_fast_path(ndc, Camera{}, o, "non-finite ndc");
  ASSERT_TRUE(ref.ok);
  EXPECT_GT(ref.stats.triangles_nonfinite, 0u);
}

// NaN and infinite attributes on finite triangles: whatever the shading
// makes of them, the fast path must make the same (SIMD min/max and
// comparisons treat NaN differently from std::min/std::max/std::clamp).
TEST(FastPathHostile, NonFiniteAttributes) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Scene scene = make_shading_scene();
  Mesh& soup = scene.meshes[2];
  soup.normals.assign(soup.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
  for (size_t v = 0; v < soup.positions.size(); v += 4) {
    const int which = int(v / 4) % 4;
    if (which == 0) soup.colors[v].g = nan;
    if (which == 1) soup.colors[v].r = inf;
    if (which == 2) soup.uvs[v].x = nan;
    if (which == 3) soup.normals[v].y = -inf;
  }
  Mesh& teapot = scene.meshes[1];
  for (size_t v = 0; v < teapot.normals.size(); v += 9) teapot.normals[v] = glm::vec3(0.0f);  // zero normals
  for (Shading shading : {Shading::kUnlit, Shading::kGouraud, Shading::kBlinn, Shading::kPbr, Shading::kNormal}) {
    RenderOptions o = sized(150, 90);
    o.shading = shading;
    const Reference ref = check_fast_path(scene, floor_camera(), o, "nan attributes " + std::to_string(int(shading)));
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(ref.stats.triangles_nonfinite, 0u);
  }
}

// Triangles reaching far outside the view: inside the 2^14-pixel guard
// band (no clipping, huge edge-function ranges), just past it, and a
// million pixels out (clipped to the guard band in clip space), long thin
// ones among them, whose visible part is a sliver across some tiles only.
TEST(FastPathHostile, GuardBand) {
  constexpr int kW = 203, kH = 117;
  Rng rng(620);
  Mesh mesh;
  const double reaches[] = {16000.0, 16384.0, 16500.0, 40000.0, 1.0e6};
  for (int t = 0; t < 120; ++t) {
    const double reach = reaches[rng.below(std::size(reaches))];
    // One corner far out in a random direction, two near or in the image.
    const double angle = rng.uniform(0.0f, 6.2831853f);
    const double fx = kW * 0.5 + reach * std::cos(angle), fy = kH * 0.5 + reach * std::sin(angle);
    const double ax = rng.uniform(-20.0f, kW + 20.0f), ay = rng.uniform(-20.0f, kH + 20.0f);
    const double spread = rng.coin() ? rng.uniform(0.2f, 3.0f) : rng.uniform(5.0f, 80.0f);
    const double bx = ax + spread * std::sin(angle), by = ay - spread * std::cos(angle);
    const float z0 = rng.uniform(-0.9f, 0.9f);
    const float z1 = rng.uniform(-0.9f, 0.9f);
    const float z2 = rng.uniform(-0.9f, 0.9f);
    add_triangle(mesh, {ndc_x(fx, kW), ndc_y(fy, kH), z0}, {ndc_x(ax, kW), ndc_y(ay, kH), z1},
                 {ndc_x(bx, kW), ndc_y(by, kH), z2}, rng);
  }
  // Every corner out: one triangle around the whole image, past the band.
  add_triangle(mesh, {-400.0f, -400.0f, 0.95f}, {800.0f, -400.0f, 0.95f}, {-400.0f, 800.0f, 0.95f}, rng);
  const Scene scene = scene_of(std::move(mesh));
  for (DepthMode mode : {DepthMode::kStandard, DepthMode::kReversed}) {
    RenderOptions o = sized(kW, kH);
    o.ndc = true;
    o.depth_mode = mode;
    o.shading = Shading::kGouraud;
    const Reference ref = check_fast_path(scene, Camera{}, o, "guard band " + mode_name(mode));
    ASSERT_TRUE(ref.ok);
    EXPECT_GT(ref.stats.triangles_clipped, 40u);
    EXPECT_EQ(covered_pixels(ref.fb), ref.fb.pixel_count());
    EXPECT_GT(pixels_with_id_in(ref.fb, 0, 120), ref.fb.pixel_count() / 20);
  }
}

TEST(FastPathHostile, EmptyScenes) {
  Scene none;
  Scene empty_mesh;
  empty_mesh.meshes.emplace_back();
  Scene behind;  // everything behind the eye
  behind.meshes.push_back(test::make_soup(SoupKind::kSmall, 50, 610));
  for (glm::vec3& p : behind.meshes[0].positions) p.z += 40.0f;
  struct Case {
    const char* name;
    const Scene* scene;
  };
  for (const Case c : {Case{"no meshes", &none}, Case{"empty mesh", &empty_mesh}, Case{"behind the eye", &behind}}) {
    for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
      RenderOptions o = sized(77, 45);
      o.depth_mode = mode;
      o.background = glm::vec4(0.3f, 0.2f, 0.1f, 0.5f);
      const std::string label = std::string(c.name) + " " + mode_name(mode);
      const Reference ref = check_fast_path(*c.scene, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_EQ(ref.stats.fragments, 0u) << label;
      EXPECT_EQ(ref.stats.triangles_rasterized, 0u) << label;
      EXPECT_EQ(covered_pixels(ref.fb), 0u) << label;
      EXPECT_EQ(distinct_colors(ref.fb), 1u) << label;
      const float clear = mode == DepthMode::kReversed ? 0.0f : 1.0f;
      EXPECT_EQ(std::count(ref.fb.zbuffer.begin(), ref.fb.zbuffer.end(), clear), ptrdiff_t(ref.fb.pixel_count()));
    }
  }
}

// ---- image sizes -------------------------------------------------------------------

TEST(FastPathSizes, TinyAndOddImages) {
  const Scene scene = scene_of(test::make_soup(SoupKind::kMixed, 800, 700));
  struct Size {
    int w, h;
  };
  constexpr int kT = detail::kTileSize;
  for (const Size s : {Size{1, 1}, Size{7, 3}, Size{8, 8}, Size{9, 1}, Size{1, 2 * kT + 2}, Size{kT, kT},
                       Size{kT + 1, kT - 1}, Size{2 * kT - 1, 9}}) {
    RenderOptions o = sized(s.w, s.h);
    const std::string label = "size " + std::to_string(s.w) + "x" + std::to_string(s.h);
    const Reference ref = check_fast_path(scene, test::soup_camera(), o, label);
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(ref.stats.triangles_in, 800u);
  }
  // A 1x1 image that is covered, and one under 50 layers.
  for (const Size s : {Size{1, 1}, Size{7, 3}}) {
    const Scene layers = scene_of(make_layers_ndc(50, LayerOrder::kBackToFront, 701));
    RenderOptions o = sized(s.w, s.h);
    o.ndc = true;
    const Reference ref = check_fast_path(layers, Camera{}, o, "layers " + std::to_string(s.w));
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(covered_pixels(ref.fb), ref.fb.pixel_count());
    EXPECT_EQ(ref.stats.fragments, 50u * ref.fb.pixel_count());
  }
}

// ---- per-mesh state, scratch reuse ---------------------------------------------

// Many meshes of uneven sizes with their own materials, offsets and
// culling, so that setup chunks straddle meshes: ids, per-mesh state and
// submission order must survive the chunking.
TEST(FastPathState, ManyMeshesWithTheirOwnState) {
  const Mesh all = test::make_soup(SoupKind::kMixed, 3000, 800);
  Scene scene;
  Rng rng(801);
  size_t first = 0;
  for (int m = 0; first < all.triangle_count(); ++m) {
    const size_t count = std::min<size_t>(all.triangle_count() - first, 1 + rng.below(m % 5 == 0 ? 600 : 90));
    Mesh mesh;
    for (size_t t = first; t < first + count; ++t) {
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = all.indices[3 * t + size_t(k)];
        mesh.indices.push_back(uint32_t(mesh.positions.size()));
        mesh.positions.push_back(all.positions[i]);
        if (m % 3 != 0) mesh.colors.push_back(all.colors[i]);
        mesh.uvs.push_back(all.uvs[i]);
      }
    }
    mesh.material.base_color = rng.color();
    if (m % 4 == 1) mesh.polygon_offset = PolygonOffset{rng.uniform(-3.0f, 3.0f), rng.uniform(-50.0f, 50.0f)};
    if (m % 6 == 2) mesh.material.pbr = true;  // single-sided: back faces culled
    if (m % 7 == 3) {
      mesh.material.pbr = true;
      mesh.material.double_sided = true;
    }
    scene.meshes.push_back(std::move(mesh));
    first += count;
    if (m % 9 == 4) scene.meshes.emplace_back();  // an empty mesh in between
  }
  ASSERT_GT(scene.meshes.size(), 20u);
  for (Shading shading : {Shading::kUnlit, Shading::kPbr}) {
    RenderOptions o = sized(350, 197);
    o.shading = shading;
    const Reference ref = check_fast_path(scene, test::soup_camera(), o, "many meshes " + std::to_string(int(shading)));
    ASSERT_TRUE(ref.ok);
    EXPECT_EQ(ref.stats.triangles_in, 3000u);
    EXPECT_GT(ref.stats.triangles_culled, 0u);
  }
}

// kFast with the scanline rasterizer runs the reference path (options.h):
// the same buffers either way.
TEST(FastPathState, ScanlineRasterizerRequest) {
  const Scene scene = scene_of(test::make_soup(SoupKind::kMixed, 1500, 810));
  RenderOptions o = sized(210, 118);
  o.rasterizer = Rasterizer::kScanline;
  const Reference ref = check_fast_path(scene, test::soup_camera(), o, "scanline");
  ASSERT_TRUE(ref.ok);
  EXPECT_GT(covered_pixels(ref.fb), size_t(1000));
}

// One Renderer and one Framebuffer through a sequence of different frames
// (sizes, AOV sets, scenes, thread counts, including 0: all cores): scratch
// memory kept from one frame must not leak into the next.
TEST(FastPathState, RendererAndFramebufferReusedAcrossFrames) {
  const Scene soup = scene_of(test::make_soup(SoupKind::kMixed, 2000, 820));
  const Scene layers = scene_of(make_layers_ndc(20, LayerOrder::kShuffled, 821));
  const Scene shading = make_shading_scene();
  struct Frame {
    const Scene* scene;
    bool ndc;
    int w, h;
    uint32_t aovs;
    Shading shading;
    int threads;
  };
  const Frame frames[] = {
      {&soup, false, 400, 225, kAovAll, Shading::kBlinn, 3},
      {&soup, false, 130, 70, kAovId | kAovOverdraw, Shading::kUnlit, 2},
      {&layers, true, 333, 211, kAovAll, Shading::kUnlit, 0},
      {&shading, false, 64, 64, kAovNone, Shading::kPbr, 7},
      {&soup, false, 400, 225, kAovAll, Shading::kBlinn, 1},
      {&layers, true, 1, 1, kAovAll, Shading::kUnlit, 3},
      {&shading, false, 257, 129, kAovAll, Shading::kDepth, 2},
      {&soup, false, 130, 70, kAovId | kAovOverdraw, Shading::kNone, 3},
  };
  SimdTargetGuard guard;
  Renderer fast;
  Framebuffer fb;
  int frame = 0;
  for (const Frame& f : frames) {
    RenderOptions o = sized(f.w, f.h, f.aovs);
    o.ndc = f.ndc;
    o.shading = f.shading;
    const Camera camera = f.scene == &shading ? floor_camera() : test::soup_camera();
    ASSERT_TRUE(set_simd_target(""));
    const Reference ref = render_reference(*f.scene, camera, o);
    ASSERT_TRUE(ref.ok);
    const std::vector<std::string> targets = simd_targets();
    ASSERT_TRUE(set_simd_target(targets[size_t(frame) % targets.size()]));
    o.path = RenderPath::kFast;
    o.threads = f.threads;
    const Result<RenderStats> r = fast.render(*f.scene, camera, o, fb);
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::vector<std::string> d = differences(ref.fb, fb);
    stats_differences(ref.stats, r.value(), d);
    std::string all;
    for (const std::string& line : d) all += "\n  " + line;
    EXPECT_TRUE(d.empty()) << "frame " << frame << " (" << f.w << "x" << f.h << ", target " << simd_target()
                           << ", threads " << f.threads << "):" << all;
    ++frame;
  }
}

// ---- MSAA and SSAA ---------------------------------------------------------------
//
// Under RenderOptions::msaa / ssaa the fast path runs its tiled raster for
// the single-sample AOV pass, then builds each pixel's sample mask from its
// block edge functions at every sample position and hands it to the
// reference path's per-pixel code; sample_color, sample_zbuffer, the
// resolved colour, the z-buffer, the AOVs and the counters must all match.

struct SampleMode {
  int samples;
  bool ssaa;
};
constexpr SampleMode kSampleModes[] = {{2, false}, {4, false}, {8, false}, {16, false}, {4, true}};

RenderOptions multisampled(int width, int height, SampleMode m, uint32_t aovs) {
  RenderOptions o = sized(width, height, aovs);
  (m.ssaa ? o.ssaa : o.msaa) = m.samples;
  return o;
}

std::string mode_name(SampleMode m) { return (m.ssaa ? "ssaa " : "msaa ") + std::to_string(m.samples); }

// Pixels whose samples do not all hold the same colour (edges: the case is
// not vacuous).
size_t mixed_pixels(const Framebuffer& fb) {
  size_t count = 0;
  const size_t n = size_t(fb.samples);
  for (size_t p = 0; p < fb.pixel_count(); ++p) {
    const uint8_t* c = fb.sample_color.data() + 4 * p * n;
    for (size_t s = 1; s < n; ++s) {
      if (std::memcmp(c, c + 4 * s, 4) != 0) {
        ++count;
        break;
      }
    }
  }
  return count;
}

// The checks of every multisampled case: the reference is what was asked
// for, and exercises edges.
void expect_multisampled(const Reference& ref, SampleMode m, const std::string& label) {
  EXPECT_EQ(ref.fb.samples, m.samples) << label;
  EXPECT_EQ(ref.fb.sample_color.size(), 4 * ref.fb.pixel_count() * size_t(m.samples)) << label;
  EXPECT_GT(mixed_pixels(ref.fb), size_t(10)) << label;
  if (m.ssaa) {
    EXPECT_EQ(ref.stats.shader_invocations, ref.stats.fragments_shaded) << label;
  } else {
    EXPECT_LE(ref.stats.shader_invocations, ref.stats.fragments_shaded) << label;
    EXPECT_GT(ref.stats.shader_invocations, 0u) << label;
  }
}

// Soups of tiny, small, large and sliver triangles at sizes off the 8 and
// 64 grids, every sample count, with and without AOVs, both depth modes.
TEST(FastPathMsaa, SoupsEverySampleCount) {
  struct Case {
    const char* name;
    SoupKind kind;
    int count;
    uint32_t seed;
    int w, h;
  };
  const Case cases[] = {{"small", SoupKind::kSmall, 1200, 901, 141, 83},
                        {"large", SoupKind::kLarge, 40, 902, 130, 75},
                        {"tiny", SoupKind::kTiny, 3000, 903, 203, 121},
                        {"sliver", SoupKind::kSliver, 800, 904, 99, 67}};
  int variant = 0;
  for (const Case& c : cases) {
    const Scene scene = scene_of(test::make_soup(c.kind, c.count, c.seed));
    for (const SampleMode m : kSampleModes) {
      RenderOptions o = multisampled(c.w, c.h, m, variant % 2 == 0 ? kAovAll : kAovNone);
      o.depth_mode = variant % 3 == 0 ? DepthMode::kStandard : DepthMode::kReversed;
      const std::string label = std::string(c.name) + " " + mode_name(m) + " aovs " + std::to_string(o.aovs) + " " +
                                mode_name(o.depth_mode);
      const Reference ref = check_fast_path(scene, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      expect_multisampled(ref, m, label);
      ++variant;
    }
  }
}

// Ties: every edge of the grid runs through pixel centres, and the
// rectangles' sides lie on block and tile borders, where the 16x pattern
// has samples (x = 0 and y = 0 of its pixel).
TEST(FastPathMsaa, TiesOnPixelCentresAndTileBorders) {
  const Scene grid = scene_of(make_pixel_centre_grid(130, 66, 5, 911));
  const Scene rects = scene_of(make_tile_edge_rects(200, 131, 80, 912));
  for (const SampleMode m : {SampleMode{4, false}, SampleMode{16, false}, SampleMode{8, true}}) {
    RenderOptions o = multisampled(130, 66, m, kAovAll);
    o.ndc = true;
    o.shading = Shading::kGouraud;
    const Reference g = check_fast_path(grid, Camera{}, o, "grid " + mode_name(m));
    ASSERT_TRUE(g.ok);
    // Watertight at every sample.
    EXPECT_EQ(g.stats.fragments, g.fb.pixel_count() * size_t(m.samples)) << mode_name(m);
    o = multisampled(200, 131, m, m.samples == 4 ? kAovAll : kAovNone);
    o.ndc = true;
    o.shading = Shading::kUnlit;
    const Reference r = check_fast_path(rects, Camera{}, o, "rects " + mode_name(m));
    ASSERT_TRUE(r.ok);
    expect_multisampled(r, m, "rects " + mode_name(m));
  }
}

// The built-in scene at a small size, and a textured floor (2x2-quad
// derivatives at the shading point), under the built-in shaders and PBR.
TEST(FastPathMsaa, BuiltinAndTexturedScenes) {
  const Scene builtin = make_builtin_scene();
  ASSERT_TRUE(builtin.camera.has_value());
  const Scene shading = make_shading_scene();
  int variant = 0;
  for (const SampleMode m : {SampleMode{4, false}, SampleMode{8, false}, SampleMode{4, true}}) {
    RenderOptions o = multisampled(161, 91, m, variant == 1 ? kAovNone : kAovAll);
    o.shading = variant == 2 ? Shading::kPbr : Shading::kBlinn;
    const Reference b = check_fast_path(builtin, *builtin.camera, o, "builtin " + mode_name(m));
    ASSERT_TRUE(b.ok);
    expect_multisampled(b, m, "builtin " + mode_name(m));
    o = multisampled(131, 77, m, variant == 0 ? kAovNone : kAovAll);
    o.shading = variant == 1 ? Shading::kPbr : Shading::kUnlit;
    o.texture_filter = variant == 2 ? std::optional{TextureFilter::kTrilinear} : std::nullopt;
    const Reference t = check_fast_path(shading, floor_camera(), o, "textured " + mode_name(m));
    ASSERT_TRUE(t.ok);
    expect_multisampled(t, m, "textured " + mode_name(m));
    ++variant;
  }
}

// alphaMode MASK: alpha to coverage under MSAA, the alpha test per sample
// under SSAA; and with the colour shader off (visibility only).
TEST(FastPathMsaa, AlphaMask) {
  const Scene masked = make_masked_walls(AlphaMode::kMask);
  for (const SampleMode m : {SampleMode{4, false}, SampleMode{16, false}, SampleMode{2, true}}) {
    for (Shading shading : {Shading::kUnlit, Shading::kNone}) {
      RenderOptions o = multisampled(119, 73, m, shading == Shading::kNone ? kAovId : kAovNone);
      o.shading = shading;
      const std::string label = "alpha mask " + mode_name(m) + " shading " + std::to_string(int(shading));
      const Reference ref = check_fast_path(masked, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GT(ref.stats.fragments_shaded, uint64_t(1000)) << label;
      if (shading == Shading::kNone) {
        EXPECT_EQ(ref.stats.shader_invocations, 0u) << label;
      } else {
        expect_multisampled(ref, m, label);
      }
    }
  }
}

// Every depth function, depth writes on and off, in NDC (ties with the
// clear value and between duplicates), with the AOV pass and without, and
// a few with the colour shader off.
TEST(FastPathMsaa, DepthFunctionsAndWritesOff) {
  const Scene scene = scene_of(make_layered_ndc(120, 921));
  int variant = 0;
  for (DepthFunc func : kDepthFuncs) {
    for (bool write : {true, false}) {
      const SampleMode m = variant % 3 == 2 ? SampleMode{2, true} : SampleMode{4, false};
      RenderOptions o = multisampled(77, 53, m, variant % 2 == 0 ? kAovAll : kAovNone);
      o.ndc = true;
      o.depth_mode = variant % 4 < 2 ? DepthMode::kStandard : DepthMode::kReversed;
      o.depth_func = func;
      o.depth_write = write;
      o.shading = variant % 5 == 3 ? Shading::kNone : Shading::kUnlit;  // visibility only, now and then
      const std::string label = "depth func " + std::to_string(int(func)) + (write ? " write " : " no write ") +
                                mode_name(m) + " " + mode_name(o.depth_mode) + " shading " +
                                std::to_string(int(o.shading));
      const Reference ref = check_fast_path(scene, Camera{}, o, label);
      ASSERT_TRUE(ref.ok);
      ++variant;
    }
  }
}

// One Renderer and Framebuffer through 1x, MSAA and SSAA frames of
// different sizes: the per-sample targets are resized and cleared, the
// single-sample ones too when no AOV pass runs.
TEST(FastPathMsaa, SampleCountChangesAcrossFrames) {
  const Scene soup = scene_of(test::make_soup(SoupKind::kMixed, 1000, 930));
  struct Frame {
    int w, h;
    SampleMode m;
    uint32_t aovs;
    int threads;
  };
  const Frame frames[] = {
      {150, 90, {4, false}, kAovAll, 2}, {150, 90, {1, false}, kAovAll, 3}, {150, 90, {8, false}, kAovNone, 1},
      {97, 130, {8, false}, kAovNone, 3}, {97, 130, {4, true}, kAovDepth, 2}, {150, 90, {4, false}, kAovNone, 2},
  };
  SimdTargetGuard guard;
  Renderer fast;
  Framebuffer fb;
  int frame = 0;
  for (const Frame& f : frames) {
    RenderOptions o = f.m.samples > 1 ? multisampled(f.w, f.h, f.m, f.aovs) : sized(f.w, f.h, f.aovs);
    ASSERT_TRUE(set_simd_target(""));
    const Reference ref = render_reference(soup, test::soup_camera(), o);
    ASSERT_TRUE(ref.ok);
    o.path = RenderPath::kFast;
    o.threads = f.threads;
    const Result<RenderStats> r = fast.render(soup, test::soup_camera(), o, fb);
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::vector<std::string> d = differences(ref.fb, fb);
    stats_differences(ref.stats, r.value(), d);
    std::string all;
    for (const std::string& line : d) all += "\n  " + line;
    EXPECT_TRUE(d.empty()) << "frame " << frame << " (" << f.w << "x" << f.h << ", " << mode_name(f.m) << "):" << all;
    ++frame;
  }
}

}  // namespace
}  // namespace catmull

// ---- transparency ------------------------------------------------------------

namespace catmull {
namespace {

// Blending on the fast path (opaque tiles, then the transparent pass or,
// unsorted, blending inside the tiles) equals the reference on every SIMD
// target and thread count: the textured front wall as BLEND over the
// opaque back wall, and the built-in scene with every mesh transparent.
TEST(FastPathTransparency, EveryModeAtOneAndFourSamples) {
  const Scene walls = make_masked_walls(AlphaMode::kBlend);
  const Scene builtin = make_builtin_scene();
  for (Transparency mode : {Transparency::kOit, Transparency::kSorted, Transparency::kUnsorted}) {
    for (int samples : {1, 4}) {
      RenderOptions o = multisampled(131, 77, SampleMode{samples, false}, samples == 1 ? kAovAll : kAovId);
      o.transparency = mode;
      const std::string label = "walls transparency " + std::to_string(int(mode)) + " msaa " + std::to_string(samples);
      const Reference ref = check_fast_path(walls, test::soup_camera(), o, label);
      ASSERT_TRUE(ref.ok);
      EXPECT_GT(ref.stats.fragments_shaded, uint64_t(1000)) << label;
      if (mode == Transparency::kOit) {
        EXPECT_GT(ref.stats.oit_fragments, uint64_t(1000)) << label;
      }
      RenderOptions b = multisampled(97, 55, SampleMode{samples, false}, kAovNone);
      b.transparency = mode;
      b.blend = samples == 1 ? BlendMode::kAdditive : BlendMode::kAlpha;
      ASSERT_TRUE(check_fast_path(builtin, *builtin.camera, b, "builtin " + label).ok);
      // Visibility rendering with the depth and id AOVs alone, which the
      // fast path draws from bin records for opaque meshes only: a
      // transparent surface writes neither. (The opaque wall first.)
      Scene swapped = walls;
      std::swap(swapped.meshes[0], swapped.meshes[1]);
      ASSERT_FALSE(swapped.meshes[0].material.alpha_mode == AlphaMode::kBlend);
      RenderOptions v = multisampled(131, 77, SampleMode{samples, false}, kAovDepth | kAovId);
      v.transparency = mode;
      v.shading = Shading::kNone;
      const Reference vis = check_fast_path(swapped, test::soup_camera(), v, label + " visibility");
      ASSERT_TRUE(vis.ok);
      EXPECT_GT(vis.stats.fragments_shaded, uint64_t(1000)) << label;
    }
  }
}

}  // namespace
}  // namespace catmull
