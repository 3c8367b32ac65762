// MSAA coverage and depth, sample by sample (conventions.md, "MSAA"; issue 5).
//
// What is checked against what:
// - The renderer's per-sample z-buffer (Framebuffer::sample_zbuffer) under
//   msaa / ssaa N against the single-sample rasterizer run at each sample's
//   position: every triangle set up on its own for that one position
//   (SetupParams::sample_lo/hi = the sample), raster_edge or raster_scanline
//   at (sx, sy), and the depth plane evaluated at the sample's exact offset
//   from vertex 0 with a z-test written here; bit for bit.
// - The same, end to end through the public API only: sample s of an MSAA
//   render equals the 1x render of the scene translated by (1/2 - s) pixel
//   (on a power-of-two image whose NDC <-> window conversions are exact), on
//   both paths; the 1x fast path is the tiled SIMD rasterizer, a computation
//   that shares nothing with the reference path's per-sample loop.
// - pixel_coverage (pipeline/msaa.h, what every MSAA rasterizer reproduces)
//   against raster_edge and raster_scanline at each offset, for every pixel
//   around the bounding box; nothing covered outside the widened box.
// - Watertight meshes under MSAA: every sample covered exactly once, counted
//   through the rasterizers at each offset, through pixel_coverage, and
//   through the renderer (first and last triangle to reach each sample,
//   from two renders with per-triangle depths, must be the same triangle).
//
// Soups: tiny, small, large, slivers, axis-aligned right triangles on the
// sample grid, triangles sharing an edge with the previous one, and
// vertices on the 1/16 pixel grid (where every pattern's samples lie), on
// pixel edges and on pixel centres, so that samples fall exactly on edges
// and vertices and the top-left rule decides.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <random>
#include <sstream>
#include <span>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/sample_pattern.h"
#include "pipeline/fragment.h"
#include "pipeline/msaa.h"
#include "raster/edge_raster.h"
#include "raster/scanline_raster.h"
#include "setup/triangle_setup.h"
#include "shading/shading.h"

namespace catmull {
namespace {

using detail::ClipVertex;
using detail::SetupParams;
using detail::SetupResult;
using detail::SetupTriangle;

constexpr int kSampleCounts[] = {2, 4, 8, 16};

// A triangle in window coordinates (pixels, y down), NDC z per corner.
struct WinTri {
  double x[3], y[3];
  float z[3];
};

struct Soup {
  int width = 0, height = 0;
  std::vector<WinTri> tris;
};

glm::vec3 to_ndc(const Soup& s, double xw, double yw, float z) {
  return {float(2.0 * xw / s.width - 1.0), float(1.0 - 2.0 * yw / s.height), z};
}

// The unlit colour of triangle i, RGBA8: distinct for i < 65536. The
// vertex colours are its decoded values, constant over the triangle, so
// interpolation returns them exactly and encoding gives these bytes back.
std::array<uint8_t, 4> triangle_rgba(size_t i) {
  return {uint8_t(i & 255u), uint8_t((i >> 8) & 255u), uint8_t((i * 37u + 11u) & 255u), 255};
}

// One mesh, three vertices of its own per triangle, in submission order,
// coloured triangle_rgba(i).
Scene scene_of(const Soup& s) {
  Mesh mesh;
  mesh.name = "soup";
  for (size_t i = 0; i < s.tris.size(); ++i) {
    const WinTri& t = s.tris[i];
    const std::array<uint8_t, 4> c = triangle_rgba(i);
    const glm::vec4 linear(detail::decode_srgb8(c[0]), detail::decode_srgb8(c[1]), detail::decode_srgb8(c[2]), 1.0f);
    for (int k = 0; k < 3; ++k) {
      mesh.indices.push_back(uint32_t(mesh.positions.size()));
      mesh.positions.push_back(to_ndc(s, t.x[k], t.y[k], t.z[k]));
      mesh.colors.push_back(linear);
    }
  }
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

ClipVertex clip_vertex(const glm::vec3& p) {
  ClipVertex v{};
  v.clip = glm::vec4(p, 1.0f);
  return v;
}

// The renderer's setup parameters for an NDC frame in standard depth, with
// the samples' positions spanning [lo, hi] (1/256 pixel) on both axes.
SetupParams params_for(const Soup& s, int lo, int hi) {
  SetupParams p;
  p.width = s.width;
  p.height = s.height;
  p.sample_lo = lo;
  p.sample_hi = hi;
  return p;
}

SetupResult setup(const Soup& s, const WinTri& w, const SetupParams& p, SetupTriangle& t) {
  const ClipVertex a = clip_vertex(to_ndc(s, w.x[0], w.y[0], w.z[0]));
  const ClipVertex b = clip_vertex(to_ndc(s, w.x[1], w.y[1], w.z[1]));
  const ClipVertex c = clip_vertex(to_ndc(s, w.x[2], w.y[2], w.z[2]));
  return detail::setup_triangle(a, b, c, p, t);
}

// Sample s of `n` in 1/256 pixel from the pixel's top-left corner.
int sample_x256(int n, int s) { return sample_pattern(n).x[s] * 16; }
int sample_y256(int n, int s) { return sample_pattern(n).y[s] * 16; }

// ---- soups ---------------------------------------------------------------------

class Rng {
 public:
  explicit Rng(uint32_t seed) : gen_(seed) {}
  double unit() { return double(gen_() >> 5) * 0x1p-27; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  uint32_t below(uint32_t n) { return uint32_t((uint64_t(gen_()) * n) >> 32); }

 private:
  std::mt19937 gen_;
};

// A coordinate moved onto one of the grids that make ties: the 1/16 pixel
// grid of the sample patterns, pixel edges, pixel centres; or left on the
// 1/256 snapping grid. `grid_only`: always on the 1/256 grid (exact NDC on
// power-of-two images).
double on_grid(Rng& rng, double v) {
  switch (rng.below(6)) {
    case 0:
    case 1: return std::round(v * 16.0) / 16.0;  // sample positions
    case 2: return std::round(v);                // pixel edges
    case 3: return std::floor(v) + 0.5;          // pixel centres
    default: return std::round(v * 256.0) / 256.0;
  }
}

// kAxis: right triangles with a horizontal and a vertical leg and a 45 or
// arbitrary degree hypotenuse, corners on the 1/16 pixel grid: their legs
// run along rows and columns of sample positions.
enum class Kind { kTiny, kSmall, kLarge, kSliver, kAxis, kMixed };

// `count` triangles on a width x height image; about a sixth of them share
// an edge with the triangle before (the other side of it), and a tenth are
// at the same constant depth as the one before (depth ties).
Soup make_soup(int width, int height, Kind kind, int count, uint32_t seed, double margin = 0.0) {
  Rng rng(seed);
  Soup s;
  s.width = width;
  s.height = height;
  const double lo_x = -margin, hi_x = width + margin, lo_y = -margin, hi_y = height + margin;
  auto clamp_x = [&](double v) { return std::clamp(v, lo_x, hi_x); };
  auto clamp_y = [&](double v) { return std::clamp(v, lo_y, hi_y); };
  for (int i = 0; i < count; ++i) {
    WinTri t{};
    Kind k = kind;
    if (k == Kind::kMixed) k = Kind(rng.below(5));
    const bool share = i > 0 && rng.below(6) == 0;
    if (share) {
      // Edge (b, a) of the previous triangle, the new corner across it.
      const WinTri& p = s.tris.back();
      const int e = int(rng.below(3));
      const int a = e, b = (e + 1) % 3, c = (e + 2) % 3;
      t.x[0] = p.x[b], t.y[0] = p.y[b], t.z[0] = p.z[b];
      t.x[1] = p.x[a], t.y[1] = p.y[a], t.z[1] = p.z[a];
      const double f = rng.uniform(0.3, 1.2);
      const double mx = 0.5 * (p.x[a] + p.x[b]), my = 0.5 * (p.y[a] + p.y[b]);
      t.x[2] = on_grid(rng, clamp_x(mx + f * (mx - p.x[c])));
      t.y[2] = on_grid(rng, clamp_y(my + f * (my - p.y[c])));
      t.z[2] = float(rng.uniform(-0.9, 0.9));
    } else {
      const double cx = rng.uniform(0, width), cy = rng.uniform(0, height);
      double size = 1.0;
      switch (k) {
        case Kind::kTiny: size = rng.uniform(0.1, 2.0); break;
        case Kind::kSmall: size = rng.uniform(2.0, 20.0); break;
        case Kind::kLarge: size = rng.uniform(0.5, 1.5) * std::max(width, height); break;
        default: break;
      }
      if (k == Kind::kAxis) {
        const double ax = std::round(cx * 16.0) / 16.0, ay = std::round(cy * 16.0) / 16.0;
        const double lx = std::round(rng.uniform(-30.0, 30.0) * 16.0) / 16.0;
        const double ly = rng.below(2) ? std::abs(lx) : std::round(rng.uniform(-30.0, 30.0) * 16.0) / 16.0;
        const double sy = rng.below(2) ? 1.0 : -1.0;
        t.x[0] = ax, t.y[0] = ay;
        t.x[1] = ax + lx, t.y[1] = ay;
        t.x[2] = ax, t.y[2] = ay + sy * ly;
        for (int c = 0; c < 3; ++c) t.z[c] = float(rng.uniform(-0.9, 0.9));
        s.tris.push_back(t);
        continue;
      }
      if (k == Kind::kSliver) {
        const double angle = rng.uniform(0.0, 2.0 * std::numbers::pi);
        const double length = rng.uniform(0.3, 1.2) * std::max(width, height);
        const double thick = std::exp2(rng.uniform(-8.0, -1.0));
        const double ax = std::cos(angle), ay = std::sin(angle), along = rng.uniform(-0.5, 0.5);
        t.x[0] = cx - 0.5 * length * ax, t.y[0] = cy - 0.5 * length * ay;
        t.x[1] = cx + 0.5 * length * ax, t.y[1] = cy + 0.5 * length * ay;
        t.x[2] = cx + along * length * ax - thick * ay, t.y[2] = cy + along * length * ay + thick * ax;
      } else {
        for (int c = 0; c < 3; ++c) {
          t.x[c] = cx + rng.uniform(-size, size);
          t.y[c] = cy + rng.uniform(-size, size);
        }
      }
      for (int c = 0; c < 3; ++c) {
        t.x[c] = on_grid(rng, clamp_x(t.x[c]));
        t.y[c] = on_grid(rng, clamp_y(t.y[c]));
        t.z[c] = float(rng.uniform(-0.9, 0.9));
      }
    }
    if (i > 0 && rng.below(10) == 0) {
      const float z = s.tris.back().z[0];
      t.z[0] = t.z[1] = t.z[2] = z;
    }
    s.tris.push_back(t);
  }
  return s;
}

// ---- the single-sample rasterizer at each sample position -------------------------

struct SampleReference {
  std::vector<float> z;  // window depth, index p * n + s
  std::vector<int> winner;  // the triangle whose colour the sample holds, -1: none
  uint64_t covered = 0;  // samples covered, any depth
  uint64_t passed = 0;   // samples that passed the test
};

bool passes(DepthFunc f, float z, float stored) {
  switch (f) {
    case DepthFunc::kLess: return z < stored;
    case DepthFunc::kAlways: return true;
    default: ADD_FAILURE() << "unsupported depth function here"; return false;
  }
}

// Every triangle set up for the one position of sample s and rasterized
// there (edge or scanline), the depth plane evaluated at that position's
// exact offset from snapped vertex 0, tested with `func` against a buffer
// cleared to 1 (standard depth), in submission order.
SampleReference rasterize_per_sample(const Soup& soup, int n, DepthFunc func, bool scanline) {
  SampleReference r;
  const size_t pixels = size_t(soup.width) * size_t(soup.height);
  r.z.assign(pixels * size_t(n), 1.0f);
  r.winner.assign(pixels * size_t(n), -1);
  for (int s = 0; s < n; ++s) {
    const int sx = sample_x256(n, s), sy = sample_y256(n, s);
    const SetupParams p = params_for(soup, std::min(sx, sy), std::max(sx, sy));
    for (size_t i = 0; i < soup.tris.size(); ++i) {
      SetupTriangle t;
      if (setup(soup, soup.tris[i], p, t) != SetupResult::kKept) continue;
      auto visit = [&](int x, int y) {
        // Offsets in 1/256 pixel are exact integers; as pixels, exact floats.
        const double ox = (double(x) * 256.0 + sx - t.x[0]) / 256.0;
        const double oy = (double(y) * 256.0 + sy - t.y[0]) / 256.0;
        float z = t.depth.at(float(ox), float(oy)) + t.depth_offset;
        z = std::clamp(z, 0.0f, 1.0f);
        const size_t slot = (size_t(y) * size_t(soup.width) + size_t(x)) * size_t(n) + size_t(s);
        ++r.covered;
        if (passes(func, z, r.z[slot])) {
          r.z[slot] = z;
          r.winner[slot] = int(i);
          ++r.passed;
        }
      };
      if (scanline) {
        detail::raster_scanline(t, 0, soup.height, visit, sx, sy);
      } else {
        detail::raster_edge(t, 0, soup.height, visit, sx, sy);
      }
    }
  }
  return r;
}

// Where two per-sample depth buffers differ, bit for bit: "" when identical.
std::string depth_differences(const std::vector<float>& want, std::span<const float> got, int width, int n) {
  if (want.size() != got.size())
    return "size " + std::to_string(got.size()) + ", expected " + std::to_string(want.size());
  size_t bad = 0;
  std::ostringstream first;
  for (size_t i = 0; i < want.size(); ++i) {
    if (std::bit_cast<uint32_t>(want[i]) == std::bit_cast<uint32_t>(got[i])) continue;
    if (bad < 6) {
      const size_t p = i / size_t(n);
      first << " pixel (" << p % size_t(width) << "," << p / size_t(width) << ") sample " << i % size_t(n)
            << ": " << got[i] << " expected " << want[i] << ";";
    }
    ++bad;
  }
  if (bad == 0) return "";
  return std::to_string(bad) + " samples differ:" + first.str();
}

// Where the per-sample colours differ from those of the triangles that
// `winner` names (transparent black where none): "" when identical.
std::string color_differences(const std::vector<int>& winner, std::span<const uint8_t> got, int width, int n) {
  if (got.size() != winner.size() * 4)
    return "size " + std::to_string(got.size()) + ", expected " + std::to_string(winner.size() * 4);
  size_t bad = 0;
  std::ostringstream first;
  for (size_t i = 0; i < winner.size(); ++i) {
    const std::array<uint8_t, 4> want = winner[i] < 0 ? std::array<uint8_t, 4>{0, 0, 0, 0} : triangle_rgba(size_t(winner[i]));
    if (std::memcmp(want.data(), &got[4 * i], 4) == 0) continue;
    if (bad < 6) {
      const size_t p = i / size_t(n);
      first << " pixel (" << p % size_t(width) << "," << p / size_t(width) << ") sample " << i % size_t(n)
            << ": " << int(got[4 * i]) << "," << int(got[4 * i + 1]) << "," << int(got[4 * i + 2]) << ","
            << int(got[4 * i + 3]) << ", expected triangle " << winner[i] << ";";
    }
    ++bad;
  }
  if (bad == 0) return "";
  return std::to_string(bad) + " sample colours differ:" + first.str();
}

struct RenderCase {
  RenderPath path;
  Rasterizer rasterizer;
  int threads;
  const char* name;
};
constexpr RenderCase kRenderCases[] = {
    {RenderPath::kReference, Rasterizer::kEdge, 1, "reference edge, 1 thread"},
    {RenderPath::kReference, Rasterizer::kScanline, 3, "reference scanline, 3 threads"},
    {RenderPath::kFast, Rasterizer::kEdge, 2, "fast, 2 threads"},
};

RenderOptions ndc_options(const Soup& soup) {
  RenderOptions o;
  o.width = soup.width;
  o.height = soup.height;
  o.ndc = true;
  o.depth_mode = DepthMode::kStandard;
  o.cull = CullMode::kNone;
  o.shading = Shading::kUnlit;
  o.background = glm::vec4(0.0f);
  return o;
}

// The renderer against rasterize_per_sample, for every sample count, under
// MSAA and SSAA, LESS and ALWAYS, both rasterizers and both paths.
void expect_samples_match(const Soup& soup, const std::string& label) {
  for (int v = 0; v < 256; ++v) ASSERT_EQ(detail::encode_srgb8(detail::decode_srgb8(uint8_t(v))), v);
  Renderer renderer;
  Framebuffer fb;
  const Scene scene = scene_of(soup);
  for (int n : kSampleCounts) {
    for (DepthFunc func : {DepthFunc::kLess, DepthFunc::kAlways}) {
      const SampleReference want = rasterize_per_sample(soup, n, func, false);
      const SampleReference scan = rasterize_per_sample(soup, n, func, true);
      EXPECT_EQ(depth_differences(want.z, scan.z, soup.width, n), "")
          << label << ": raster_scanline differs from raster_edge at the " << n << "x sample positions";
      EXPECT_EQ(want.covered, scan.covered) << label << " " << n << "x";
      EXPECT_GT(want.covered, uint64_t(n) * 100) << label << ": the soup covers too few samples";
      for (const RenderCase& c : kRenderCases) {
        for (bool ssaa : {false, true}) {
          RenderOptions o = ndc_options(soup);
          o.depth_func = func;
          o.path = c.path;
          o.rasterizer = c.rasterizer;
          o.threads = c.threads;
          (ssaa ? o.ssaa : o.msaa) = n;
          const std::string what = label + ", " + (ssaa ? "ssaa " : "msaa ") + std::to_string(n) + ", " +
                                   (func == DepthFunc::kLess ? "LESS" : "ALWAYS") + ", " + c.name;
          const Result<RenderStats> r = renderer.render(scene, Camera{}, o, fb);
          ASSERT_TRUE(r) << what << ": " << r.error().message;
          ASSERT_EQ(fb.samples, n) << what;
          EXPECT_EQ(depth_differences(want.z, fb.sample_zbuffer, soup.width, n), "") << what;
          EXPECT_EQ(color_differences(want.winner, fb.sample_color, soup.width, n), "") << what;
          EXPECT_EQ(r.value().fragments, want.covered) << what << ": covered samples";
          EXPECT_EQ(r.value().fragments_shaded, want.passed) << what << ": samples that passed";
        }
      }
    }
  }
}

TEST(MsaaCoverage, MixedSoupMatchesSingleSampleRasterizerAtEachOffset) {
  expect_samples_match(make_soup(96, 80, Kind::kMixed, 400, 101, 24.0), "mixed 96x80");
  expect_samples_match(make_soup(77, 53, Kind::kMixed, 300, 111, 60.0), "mixed 77x53");
}

TEST(MsaaCoverage, TinyAndSmallTrianglesMatchAtEachOffset) {
  expect_samples_match(make_soup(61, 47, Kind::kTiny, 1000, 102), "tiny 61x47");
  expect_samples_match(make_soup(61, 47, Kind::kSmall, 120, 103), "small 61x47");
}

TEST(MsaaCoverage, LargeSliverAndAxisAlignedTrianglesMatchAtEachOffset) {
  expect_samples_match(make_soup(128, 96, Kind::kLarge, 30, 104, 200.0), "large 128x96");
  expect_samples_match(make_soup(128, 96, Kind::kSliver, 80, 105, 40.0), "slivers 128x96");
  expect_samples_match(make_soup(128, 96, Kind::kAxis, 200, 108, 10.0), "axis-aligned 128x96");
}

// Sample s of an MSAA render (its depth and colour) is the 1x render of the
// scene moved by (128 - sx, 128 - sy) / 256 pixel: the centre of every pixel
// then lies where sample s was, relative to every vertex, and edge
// functions, the top-left rule and depth planes are translation invariant. On a 128 x 128 image with
// vertices on the 1/256 grid every conversion is exact, so the two must
// agree bit for bit. The 1x renders run on both paths (the fast path's
// tiled SIMD rasterizer at 1x is an independent implementation of coverage).
TEST(MsaaCoverage, EachSampleIsTheSingleSampleRenderMovedOntoIt) {
  Soup soup = make_soup(128, 128, Kind::kMixed, 300, 106, 40.0);
  for (WinTri& t : soup.tris) {  // every vertex on the 1/256 grid
    for (int c = 0; c < 3; ++c) {
      t.x[c] = std::round(t.x[c] * 256.0) / 256.0;
      t.y[c] = std::round(t.y[c] * 256.0) / 256.0;
    }
  }
  Renderer renderer;
  Framebuffer msaa_fb, single_fb;
  const Scene scene = scene_of(soup);
  for (int n : kSampleCounts) {
    RenderOptions o = ndc_options(soup);
    o.msaa = n;
    ASSERT_TRUE(renderer.render(scene, Camera{}, o, msaa_fb));
    ASSERT_EQ(msaa_fb.sample_zbuffer.size(), msaa_fb.pixel_count() * size_t(n));
    size_t covered = 0;
    for (int s = 0; s < n; ++s) {
      Soup moved = soup;
      const double mx = (128 - sample_x256(n, s)) / 256.0, my = (128 - sample_y256(n, s)) / 256.0;
      for (WinTri& t : moved.tris) {
        for (int c = 0; c < 3; ++c) t.x[c] += mx, t.y[c] += my;
      }
      const Scene moved_scene = scene_of(moved);
      for (RenderPath path : {RenderPath::kFast, RenderPath::kReference}) {
        RenderOptions o1 = ndc_options(soup);
        o1.path = path;
        ASSERT_TRUE(renderer.render(moved_scene, Camera{}, o1, single_fb));
        size_t bad = 0;
        std::ostringstream first;
        for (size_t p = 0; p < single_fb.pixel_count(); ++p) {
          const float want = single_fb.zbuffer[p];
          const float got = msaa_fb.sample_zbuffer[p * size_t(n) + size_t(s)];
          if (path == RenderPath::kFast && want != 1.0f) ++covered;
          const bool same_color =
              std::memcmp(&single_fb.color[4 * p], &msaa_fb.sample_color[4 * (p * size_t(n) + size_t(s))], 4) == 0;
          if (std::bit_cast<uint32_t>(want) == std::bit_cast<uint32_t>(got) && same_color) continue;
          if (bad++ < 5)
            first << " (" << p % 128 << "," << p / 128 << "): " << got << " vs " << want
                  << (same_color ? "" : ", colour differs") << ";";
        }
        EXPECT_EQ(bad, 0u) << n << "x sample " << s << " against the 1x "
                           << (path == RenderPath::kFast ? "fast" : "reference") << " render:" << first.str();
      }
    }
    EXPECT_GT(covered, msaa_fb.pixel_count() * size_t(n) / 2) << n << "x: the soup covers too little";
  }
}

// pixel_coverage (with the bounding box widened for the pattern, as the
// renderer sets it up) against raster_edge and raster_scanline run at each
// sample position with a box set up for that position alone, for every
// pixel within 3 of the widened box; and nothing covered outside it.
TEST(MsaaCoverage, PixelCoverageMatchesRasterizersAtEachOffset) {
  const Soup soup = make_soup(96, 80, Kind::kMixed, 200, 107, 24.0);
  const int w = soup.width, h = soup.height;
  for (int n : kSampleCounts) {
    detail::FrameContext fc;
    detail::set_sample_pattern(fc, n, false);
    ASSERT_EQ(fc.samples, n);
    int lo = 255, hi = 0;
    for (int s = 0; s < n; ++s) {
      ASSERT_EQ(fc.sample_x[s], sample_x256(n, s));
      ASSERT_EQ(fc.sample_y[s], sample_y256(n, s));
      lo = std::min({lo, fc.sample_x[s], fc.sample_y[s]});
      hi = std::max({hi, fc.sample_x[s], fc.sample_y[s]});
    }
    const SetupParams wide = params_for(soup, lo, hi);
    size_t mismatches = 0, on_edge = 0, covered = 0, triangles = 0;
    std::ostringstream first;
    std::vector<uint32_t> edge_mask(size_t(w) * size_t(h)), scan_mask(size_t(w) * size_t(h));
    for (size_t i = 0; i < soup.tris.size(); ++i) {
      std::fill(edge_mask.begin(), edge_mask.end(), 0u);
      std::fill(scan_mask.begin(), scan_mask.end(), 0u);
      for (int s = 0; s < n; ++s) {
        const int sx = sample_x256(n, s), sy = sample_y256(n, s);
        SetupTriangle t;
        if (setup(soup, soup.tris[i], params_for(soup, std::min(sx, sy), std::max(sx, sy)), t) !=
            SetupResult::kKept)
          continue;
        detail::raster_edge(t, 0, h, [&](int x, int y) { edge_mask[size_t(y) * size_t(w) + size_t(x)] |= 1u << s; },
                            sx, sy);
        detail::raster_scanline(
            t, 0, h, [&](int x, int y) { scan_mask[size_t(y) * size_t(w) + size_t(x)] |= 1u << s; }, sx, sy);
      }
      SetupTriangle t;
      if (setup(soup, soup.tris[i], wide, t) != SetupResult::kKept) {
        for (uint32_t m : edge_mask) EXPECT_EQ(m, 0u) << "triangle " << i << " dropped by the wide setup";
        continue;
      }
      ++triangles;
      for (int y = std::max(0, t.min_y - 3); y <= std::min(h - 1, t.max_y + 3); ++y) {
        for (int x = std::max(0, t.min_x - 3); x <= std::min(w - 1, t.max_x + 3); ++x) {
          const bool inside_box = x >= t.min_x && x <= t.max_x && y >= t.min_y && y <= t.max_y;
          const uint32_t got = detail::pixel_coverage(fc, t, x, y);
          const uint32_t want = edge_mask[size_t(y) * size_t(w) + size_t(x)];
          const uint32_t scan = scan_mask[size_t(y) * size_t(w) + size_t(x)];
          covered += size_t(std::popcount(got));
          if (got != want || scan != want || (!inside_box && want != 0)) {
            if (mismatches++ < 5)
              first << " triangle " << i << " pixel (" << x << "," << y << "): pixel_coverage " << got
                    << ", raster_edge " << want << ", raster_scanline " << scan
                    << (inside_box ? "" : " (outside the widened box)") << ";";
          }
          // Samples exactly on an edge's line: the ties the soup is made for.
          for (int s = 0; s < n; ++s) {
            const int64_t px = int64_t(x) * 256 + fc.sample_x[s], py = int64_t(y) * 256 + fc.sample_y[s];
            for (int k = 0; k < 3; ++k) {
              if (detail::triangle_edge(t, k).eval(px, py) == 0) {
                ++on_edge;
                break;
              }
            }
          }
        }
      }
    }
    EXPECT_EQ(mismatches, 0u) << n << "x:" << first.str();
    EXPECT_GT(triangles, 100u) << n << "x";
    EXPECT_GT(covered, size_t(w) * size_t(h)) << n << "x";
    EXPECT_GT(on_edge, 100u) << n << "x: the soup has too few samples exactly on an edge";
  }
}

// ---- watertight meshes ---------------------------------------------------------------

// A mesh as window-space vertices and triangles (shared vertices), turned
// into a soup whose triangles each get a distinct constant depth so that a
// render tells which triangle reached a sample: triangle i at NDC z
// -0.9 + 1.8 i / n.
struct WinMesh {
  std::vector<glm::dvec2> v;
  std::vector<std::array<uint32_t, 3>> tris;
};

Soup soup_with_distinct_depths(const WinMesh& m, int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  Soup s;
  s.width = width;
  s.height = height;
  const float n = float(m.tris.size());
  for (size_t i = 0; i < m.tris.size(); ++i) {
    std::array<uint32_t, 3> t = m.tris[i];
    if (rng() & 1u) std::swap(t[1], t[2]);  // random winding: culling is off
    WinTri w{};
    const float z = -0.9f + 1.8f * float(i) / n;
    for (int c = 0; c < 3; ++c) w.x[c] = m.v[t[c]].x, w.y[c] = m.v[t[c]].y, w.z[c] = z;
    s.tris.push_back(w);
  }
  return s;
}

// A grid of nx x ny cells from (x0, y0) with cells of `step` pixels,
// interior vertices jittered by up to `jitter` of a cell and put on the
// 1/16 pixel grid (so on sample positions), random diagonals.
WinMesh grid_mesh(double x0, double y0, double step, int nx, int ny, double jitter, uint32_t seed) {
  Rng rng(seed);
  WinMesh m;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      double x = x0 + i * step, y = y0 + j * step;
      if (i > 0 && i < nx) x = std::round((x + rng.uniform(-jitter, jitter) * step) * 16.0) / 16.0;
      if (j > 0 && j < ny) y = std::round((y + rng.uniform(-jitter, jitter) * step) * 16.0) / 16.0;
      m.v.emplace_back(x, y);
    }
  }
  const uint32_t row = uint32_t(nx + 1);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const uint32_t a = uint32_t(j) * row + uint32_t(i), b = a + 1, c = a + row, d = c + 1;
      // Doubled area of (p, q, r) in cells (y down: clockwise on screen is
      // positive). The jittered quad is simple, so at least one diagonal
      // gives two positive triangles; random where both do.
      auto area = [&](uint32_t p, uint32_t q, uint32_t r) {
        const glm::dvec2 u = m.v[q] - m.v[p], v = m.v[r] - m.v[p];
        return (u.x * v.y - u.y * v.x) / (step * step);
      };
      const double q_main = std::min(area(a, b, d), area(a, d, c));
      const double q_anti = std::min(area(a, b, c), area(b, d, c));
      bool main_diagonal = rng.below(2) != 0;
      if (q_main < 0.02 || q_anti < 0.02) main_diagonal = q_main > q_anti;
      if (main_diagonal) {
        m.tris.push_back({a, b, d});
        m.tris.push_back({a, d, c});
      } else {
        m.tris.push_back({a, b, c});
        m.tris.push_back({b, d, c});
      }
    }
  }
  return m;
}

// A closed fan of `sectors` around `centre` out to `radius` (a polygon).
WinMesh fan_mesh(glm::dvec2 centre, double radius, int sectors) {
  WinMesh m;
  m.v.push_back(centre);
  for (int k = 0; k < sectors; ++k) {
    const double a = 2.0 * std::numbers::pi * k / sectors + 0.1;
    m.v.emplace_back(centre.x + radius * std::cos(a), centre.y + radius * std::sin(a));
  }
  for (int k = 0; k < sectors; ++k) m.tris.push_back({0, uint32_t(1 + k), uint32_t(1 + (k + 1) % sectors)});
  return m;
}

// How many triangles of `soup` cover each sample (index p * n + s), through
// raster_edge, raster_scanline and pixel_coverage (three counts).
struct Counts {
  std::vector<uint8_t> edge, scan, mask;
};

Counts count_coverage(const Soup& soup, int n) {
  const size_t total = size_t(soup.width) * size_t(soup.height) * size_t(n);
  Counts c{std::vector<uint8_t>(total), std::vector<uint8_t>(total), std::vector<uint8_t>(total)};
  detail::FrameContext fc;
  detail::set_sample_pattern(fc, n, false);
  int lo = 255, hi = 0;
  for (int s = 0; s < n; ++s) {
    lo = std::min({lo, fc.sample_x[s], fc.sample_y[s]});
    hi = std::max({hi, fc.sample_x[s], fc.sample_y[s]});
  }
  auto slot = [&](int x, int y, int s) { return (size_t(y) * size_t(soup.width) + size_t(x)) * size_t(n) + size_t(s); };
  for (const WinTri& w : soup.tris) {
    SetupTriangle t;
    if (setup(soup, w, params_for(soup, lo, hi), t) != SetupResult::kKept) continue;
    for (int s = 0; s < n; ++s) {
      detail::raster_edge(t, 0, soup.height, [&](int x, int y) { ++c.edge[slot(x, y, s)]; }, fc.sample_x[s],
                          fc.sample_y[s]);
      detail::raster_scanline(t, 0, soup.height, [&](int x, int y) { ++c.scan[slot(x, y, s)]; }, fc.sample_x[s],
                              fc.sample_y[s]);
    }
    for (int y = t.min_y; y <= t.max_y; ++y) {
      for (int x = t.min_x; x <= t.max_x; ++x) {
        const uint32_t m = detail::pixel_coverage(fc, t, x, y);
        for (int s = 0; s < n; ++s) c.mask[slot(x, y, s)] += (m >> s) & 1u;
      }
    }
  }
  return c;
}

// Asserts every sample of `soup` is covered once where `interior(x, y)` (in
// pixels, the sample's position) says it is inside the mesh, and at most
// once anywhere: through the three counts above, and through the renderer:
// with depth ALWAYS the z-buffer keeps the last triangle to reach a sample,
// with LESS (depths rising in submission order) the first; they are the
// same triangle, with a depth of its own, exactly when one triangle covers
// the sample. Both paths, both rasterizers, MSAA and SSAA.
template <class Interior>
void expect_covered_once(const Soup& soup, Interior interior, const std::string& label) {
  Renderer renderer;
  Framebuffer last, first;
  const Scene scene = scene_of(soup);
  for (int n : kSampleCounts) {
    const Counts c = count_coverage(soup, n);
    size_t inside = 0, bad = 0;
    std::ostringstream where;
    for (int y = 0; y < soup.height; ++y) {
      for (int x = 0; x < soup.width; ++x) {
        for (int s = 0; s < n; ++s) {
          const size_t i = (size_t(y) * size_t(soup.width) + size_t(x)) * size_t(n) + size_t(s);
          const bool in = interior(x + sample_x256(n, s) / 256.0, y + sample_y256(n, s) / 256.0);
          inside += in;
          const bool ok = c.edge[i] <= 1 && c.scan[i] == c.edge[i] && c.mask[i] == c.edge[i] && (!in || c.edge[i] == 1);
          if (!ok && bad++ < 5)
            where << " (" << x << "," << y << ") sample " << s << ": edge " << int(c.edge[i]) << " scanline "
                  << int(c.scan[i]) << " pixel_coverage " << int(c.mask[i]) << (in ? " (interior)" : "") << ";";
        }
      }
    }
    EXPECT_EQ(bad, 0u) << label << " " << n << "x:" << where.str();
    EXPECT_GT(inside, size_t(soup.width) * size_t(soup.height) * size_t(n) / 4) << label;

    uint64_t covered_once = 0;
    for (uint8_t k : c.edge) covered_once += k;
    for (const RenderCase& rc : kRenderCases) {
      for (bool ssaa : {false, true}) {
        RenderOptions o = ndc_options(soup);
        o.shading = Shading::kNone;
        o.path = rc.path;
        o.rasterizer = rc.rasterizer;
        o.threads = rc.threads;
        (ssaa ? o.ssaa : o.msaa) = n;
        const std::string what = label + ", " + (ssaa ? "ssaa " : "msaa ") + std::to_string(n) + ", " + rc.name;
        o.depth_func = DepthFunc::kAlways;
        const Result<RenderStats> ra = renderer.render(scene, Camera{}, o, last);
        ASSERT_TRUE(ra) << what;
        o.depth_func = DepthFunc::kLess;
        const Result<RenderStats> rl = renderer.render(scene, Camera{}, o, first);
        ASSERT_TRUE(rl) << what;
        EXPECT_EQ(ra.value().fragments, covered_once) << what << ": covered samples";
        EXPECT_EQ(rl.value().fragments_shaded, covered_once) << what << ": every covered sample passes LESS once";
        size_t wrong = 0;
        std::ostringstream w;
        for (int y = 0; y < soup.height; ++y) {
          for (int x = 0; x < soup.width; ++x) {
            for (int s = 0; s < n; ++s) {
              const size_t i = (size_t(y) * size_t(soup.width) + size_t(x)) * size_t(n) + size_t(s);
              const bool in = interior(x + sample_x256(n, s) / 256.0, y + sample_y256(n, s) / 256.0);
              const float zl = last.sample_zbuffer[i], zf = first.sample_zbuffer[i];
              // Same triangle first and last: at most one covers it; not the
              // clear value inside: at least one does.
              const bool ok = zl == zf && (!in || zl != 1.0f);
              if (!ok && wrong++ < 5)
                w << " (" << x << "," << y << ") sample " << s << ": last " << zl << " first " << zf
                  << (in ? " (interior)" : "") << ";";
            }
          }
        }
        EXPECT_EQ(wrong, 0u) << what << ":" << w.str();
      }
    }
  }
}

bool everywhere(double, double) { return true; }

// A jittered grid past every image edge: every sample covered exactly once.
TEST(MsaaWatertight, JitteredGridCoversEverySampleOnce) {
  const int w = 96, h = 80;
  expect_covered_once(soup_with_distinct_depths(grid_mesh(-7.3, -5.1, 9.0, 13, 11, 0.45, 201), w, h, 202),
                      everywhere, "grid of 9 px cells");
  // Cells of under 2 pixels: most pixels see several triangles.
  expect_covered_once(soup_with_distinct_depths(grid_mesh(-2.0, -2.0, 1.75, 58, 49, 0.4, 203), w, h, 204),
                      everywhere, "grid of 1.75 px cells");
}

// Fans whose centre is exactly on a sample of the 4x, 8x and 16x patterns
// (and on a pixel corner): every sector's edge starts on that sample. The
// fan is a 64-gon; samples more than 1/2 pixel inside it are covered once,
// and none anywhere twice.
TEST(MsaaWatertight, FansAroundSamplePositionsCoverOnce) {
  const int w = 96, h = 80;
  const struct {
    double x, y;
  } centres[] = {{40.0 + 6.0 / 16, 41.0 + 2.0 / 16},   // 4x sample 0
                 {47.0 + 9.0 / 16, 39.0 + 5.0 / 16},   // 8x and 16x sample 0
                 {50.0, 37.0}};                         // a pixel corner
  constexpr int kSectors = 64;
  constexpr double kRadius = 33.0;
  for (const auto& c : centres) {
    const glm::dvec2 centre(c.x, c.y);
    // The 64-gon's inscribed radius is R cos(pi / 64); half a pixel of margin.
    const double inner = kRadius * std::cos(std::numbers::pi / kSectors) - 0.5;
    auto interior = [&](double x, double y) { return std::hypot(x - centre.x, y - centre.y) < inner; };
    std::ostringstream label;
    label << "fan at (" << c.x << "," << c.y << ")";
    expect_covered_once(soup_with_distinct_depths(fan_mesh(centre, kRadius, kSectors), w, h, 205), interior,
                        label.str());
  }
}

}  // namespace
}  // namespace catmull
