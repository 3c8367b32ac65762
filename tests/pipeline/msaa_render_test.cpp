// MSAA and SSAA through Renderer::render (conventions.md, "MSAA"; issue 5):
// shader invocation counts, every path and thread count giving the same
// buffers, the resolve (exact where a pixel's samples agree, linear light
// where they do not), the AOVs staying those of the 1x render, and bad
// sample counts refused. Per-sample coverage and depth are checked against
// the single-sample rasterizer in tests/raster/msaa_coverage_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/sample_pattern.h"
#include "catmull/simd.h"
#include "pipeline/fragment.h"
#include "pipeline/msaa.h"
#include "setup/triangle_setup.h"
#include "shading/shading.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

constexpr int kSampleCounts[] = {2, 4, 8, 16};

RenderOptions ndc_options(int width, int height) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.ndc = true;
  o.depth_mode = DepthMode::kStandard;
  o.cull = CullMode::kNone;
  return o;
}

// ---- comparisons -------------------------------------------------------------------

template <class T>
void diff_buffer(const char* name, const TargetVector<T>& want, const TargetVector<T>& got, std::vector<std::string>& out) {
  if (want.size() != got.size()) {
    out.push_back(std::string(name) + ": size " + std::to_string(got.size()) + ", expected " +
                  std::to_string(want.size()));
    return;
  }
  size_t bad = 0, first = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    if (std::memcmp(&want[i], &got[i], sizeof(T)) == 0) continue;
    if (bad++ == 0) first = i;
  }
  if (bad > 0)
    out.push_back(std::string(name) + ": " + std::to_string(bad) + " values differ, first at index " +
                  std::to_string(first));
}

// Every buffer (bit for bit) and every counter.
std::vector<std::string> differences(const Framebuffer& want, const Framebuffer& got, const RenderStats& ws,
                                     const RenderStats& gs) {
  std::vector<std::string> out;
  if (want.width != got.width || want.height != got.height) out.push_back("size differs");
  if (want.samples != got.samples) out.push_back("samples differ");
  if (want.aovs != got.aovs) out.push_back("aovs differ");
  diff_buffer("color", want.color, got.color, out);
  diff_buffer("zbuffer", want.zbuffer, got.zbuffer, out);
  diff_buffer("depth", want.depth, got.depth, out);
  diff_buffer("id", want.id, got.id, out);
  diff_buffer("bary", want.bary, got.bary, out);
  diff_buffer("normal", want.normal, got.normal, out);
  diff_buffer("overdraw", want.overdraw, got.overdraw, out);
  diff_buffer("sample_color", want.sample_color, got.sample_color, out);
  diff_buffer("sample_zbuffer", want.sample_zbuffer, got.sample_zbuffer, out);
  auto field = [&](const char* name, uint64_t a, uint64_t b) {
    if (a != b) out.push_back(std::string(name) + " " + std::to_string(b) + ", expected " + std::to_string(a));
  };
  field("triangles_empty", ws.triangles_empty, gs.triangles_empty);
  field("triangles_rasterized", ws.triangles_rasterized, gs.triangles_rasterized);
  field("fragments", ws.fragments, gs.fragments);
  field("fragments_shaded", ws.fragments_shaded, gs.fragments_shaded);
  field("shader_invocations", ws.shader_invocations, gs.shader_invocations);
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& l : v) s += "\n  " + l;
  return s;
}

// The AOVs (and the z-buffer of the pass that wrote them) of two renders.
std::vector<std::string> aov_differences(const Framebuffer& want, const Framebuffer& got) {
  std::vector<std::string> out;
  if (want.aovs != got.aovs) out.push_back("aovs differ");
  diff_buffer("zbuffer", want.zbuffer, got.zbuffer, out);
  diff_buffer("depth", want.depth, got.depth, out);
  diff_buffer("id", want.id, got.id, out);
  diff_buffer("bary", want.bary, got.bary, out);
  diff_buffer("normal", want.normal, got.normal, out);
  diff_buffer("overdraw", want.overdraw, got.overdraw, out);
  return out;
}

// ---- scenes ------------------------------------------------------------------------

// make_jittered_grid (NDC, past every image edge) with three vertices of its
// own per triangle, each with a random linear colour (alpha random too when
// `random_alpha`): colours are continuous inside a triangle, not across its
// edges.
Mesh grid_with_corner_colors(int cells_x, int cells_y, uint32_t seed, bool random_alpha = false) {
  const Mesh grid = test::make_jittered_grid(cells_x, cells_y, seed);
  std::mt19937 rng(seed + 1000);
  auto unit = [&] { return float(rng() >> 8) * 0x1p-24f; };
  Mesh m;
  m.name = "grid";
  for (uint32_t i : grid.indices) {
    m.indices.push_back(uint32_t(m.positions.size()));
    m.positions.push_back(grid.positions[i]);
    const float r = unit(), g = unit(), b = unit();
    const float a = random_alpha ? unit() : 1.0f;
    m.colors.push_back(glm::vec4(r, g, b, a));
  }
  return m;
}

// An alphaMode MASK grid (alpha from random corner colours, cutoff 0.5) in
// front of an opaque quad that shows through its holes.
Scene masked_scene() {
  Scene scene;
  Mesh front = grid_with_corner_colors(9, 7, 31, true);
  front.material.alpha_mode = AlphaMode::kMask;
  front.material.alpha_cutoff = 0.5f;
  front.material.double_sided = true;
  Mesh back;
  back.positions = {{-1.5f, -1.5f, 0.95f}, {1.5f, -1.5f, 0.95f}, {1.5f, 1.5f, 0.95f}, {-1.5f, 1.5f, 0.95f}};
  back.indices = {0, 1, 2, 0, 2, 3};
  back.colors.assign(4, glm::vec4(0.2f, 0.7f, 0.3f, 1.0f));
  scene.meshes.push_back(std::move(front));
  scene.meshes.push_back(std::move(back));
  return scene;
}

Scene soup_scene(int count, uint32_t seed) {
  Scene scene;
  scene.meshes.push_back(test::make_soup(test::SoupKind::kMixed, count, seed));
  return scene;
}

struct NamedScene {
  const char* name;
  Scene scene;
  Camera camera;
  bool ndc;
  Shading shading;
};

std::vector<NamedScene> scenes() {
  std::vector<NamedScene> v;
  v.push_back({"mixed soup, blinn", soup_scene(300, 41), test::soup_camera(), false, Shading::kBlinn});
  v.push_back({"alpha-masked grid, unlit", masked_scene(), Camera{}, true, Shading::kUnlit});
  return v;
}

RenderOptions options_for(const NamedScene& s, int width, int height) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.ndc = s.ndc;
  o.shading = s.shading;
  if (s.ndc) o.depth_mode = DepthMode::kStandard;
  return o;
}

// ---- 2: shader invocations --------------------------------------------------------

// A 3 x 2 jittered grid of large triangles (cells of about 100 pixels) over
// the whole image, one layer: at 1x one invocation per pixel; 4x MSAA adds
// one per pixel that an edge crosses (a few percent); 4x SSAA shades every
// sample (exactly four times as many).
TEST(MsaaShaderInvocations, NearSingleSampleCountUnderMsaaAndTimesFourUnderSsaa) {
  Scene scene;
  scene.meshes.push_back(grid_with_corner_colors(3, 2, 51));
  Renderer renderer;
  Framebuffer fb;
  for (RenderPath path : {RenderPath::kReference, RenderPath::kFast}) {
    for (Shading shading : {Shading::kUnlit, Shading::kBlinn}) {
      RenderOptions o = ndc_options(256, 192);
      o.path = path;
      o.shading = shading;
      const Result<RenderStats> one = renderer.render(scene, Camera{}, o, fb);
      ASSERT_TRUE(one);
      const double base = double(one.value().shader_invocations);
      ASSERT_EQ(one.value().shader_invocations, uint64_t(256 * 192)) << "one layer over every pixel";
      const char* label = path == RenderPath::kFast ? "fast" : "reference";
      for (int n : kSampleCounts) {
        o.msaa = n;
        o.ssaa = 1;
        const Result<RenderStats> m = renderer.render(scene, Camera{}, o, fb);
        ASSERT_TRUE(m);
        o.msaa = 1;
        o.ssaa = n;
        const Result<RenderStats> s = renderer.render(scene, Camera{}, o, fb);
        ASSERT_TRUE(s);
        const double rm = double(m.value().shader_invocations) / base;
        const double rs = double(s.value().shader_invocations) / base;
        std::printf("[ %s %s ] shader invocations %dx: msaa/1x=%.4f ssaa/1x=%.4f (1x %.0f)\n", label,
                    shading == Shading::kUnlit ? "unlit" : "blinn", n, rm, rs, base);
        // Every pixel is covered at some sample by some triangle: at least
        // one invocation per pixel.
        EXPECT_GE(rm, 1.0) << label << " " << n << "x";
        EXPECT_LE(rm, n == 4 ? 1.05 : 1.08) << label << " " << n << "x";
        EXPECT_GE(rs, 0.95 * n) << label << " " << n << "x";
        EXPECT_LE(rs, 1.05 * n) << label << " " << n << "x";
        // Every sample covered once, one layer: SSAA shades each.
        EXPECT_EQ(s.value().shader_invocations, uint64_t(256 * 192 * n)) << label << " " << n << "x";
        EXPECT_EQ(m.value().fragments_shaded, uint64_t(256 * 192 * n)) << label << " " << n << "x";
      }
    }
  }
  // Shading::kNone runs no shader at all.
  RenderOptions o = ndc_options(256, 192);
  o.msaa = 4;
  o.shading = Shading::kNone;
  const Result<RenderStats> none = renderer.render(scene, Camera{}, o, fb);
  ASSERT_TRUE(none);
  EXPECT_EQ(none.value().shader_invocations, 0u);
}

// ---- 4: paths and thread counts ---------------------------------------------------

// Reference edge, reference scanline and fast (on every SIMD target), on 1
// and 3 threads, give the same buffers (colour, z-buffer, per-sample colour
// and depth, AOVs) and counters, for every sample count under MSAA, and
// under SSAA 4x; with all AOVs and with none.
TEST(MsaaPaths, EveryPathAndThreadCountGivesTheSameBuffers) {
  struct Config {
    RenderPath path;
    Rasterizer rasterizer;
    int threads;
    const char* name;
  };
  const Config configs[] = {
      {RenderPath::kReference, Rasterizer::kEdge, 3, "reference edge, 3 threads"},
      {RenderPath::kReference, Rasterizer::kScanline, 1, "reference scanline, 1 thread"},
      {RenderPath::kReference, Rasterizer::kScanline, 3, "reference scanline, 3 threads"},
      {RenderPath::kFast, Rasterizer::kEdge, 1, "fast, 1 thread"},
      {RenderPath::kFast, Rasterizer::kEdge, 3, "fast, 3 threads"},
  };
  Renderer renderer;
  Framebuffer want, got;
  for (const NamedScene& s : scenes()) {
    for (int n : {2, 4, 8, 16, -4}) {  // -4: SSAA 4x
      for (uint32_t aovs : {uint32_t(kAovAll), uint32_t(kAovNone)}) {
        RenderOptions o = options_for(s, 160, 90);
        (n > 0 ? o.msaa : o.ssaa) = std::abs(n);
        o.aovs = aovs;
        o.path = RenderPath::kReference;
        o.rasterizer = Rasterizer::kEdge;
        o.threads = 1;
        const std::string label = std::string(s.name) + (n > 0 ? ", msaa " : ", ssaa ") +
                                  std::to_string(std::abs(n)) + (aovs ? ", all AOVs" : ", no AOVs");
        const Result<RenderStats> w = renderer.render(s.scene, s.camera, o, want);
        ASSERT_TRUE(w) << label;
        ASSERT_EQ(want.sample_color.size(), want.pixel_count() * size_t(std::abs(n)) * 4) << label;
        for (const Config& c : configs) {
          o.path = c.path;
          o.rasterizer = c.rasterizer;
          o.threads = c.threads;
          // The fast path on every SIMD target the CPU has, best first.
          const std::vector<std::string> targets =
              c.path == RenderPath::kFast ? simd_targets() : std::vector<std::string>{""};
          for (const std::string& target : targets) {
            ASSERT_TRUE(set_simd_target(target)) << target;
            const Result<RenderStats> g = renderer.render(s.scene, s.camera, o, got);
            set_simd_target("");
            ASSERT_TRUE(g) << label << ", " << c.name << " " << target;
            EXPECT_EQ(joined(differences(want, got, w.value(), g.value())), "")
                << label << ": " << c.name << (target.empty() ? "" : " on ") << target
                << " against reference edge, 1 thread";
          }
        }
      }
    }
  }
}

// ---- 5: the resolve ------------------------------------------------------------------

// Pixels whose samples and centre one triangle covers (no edge crosses
// them) keep the 1x colour exactly under MSAA: the shader ran once, at the
// centre, as at 1x, and a resolve of equal samples returns them. The mesh
// is one layer with colours discontinuous across edges, so pixels that an
// edge crosses do change.
TEST(MsaaResolve, PixelsNoEdgeCrossesKeepTheSingleSampleColour) {
  const int w = 128, h = 96;
  Scene scene;
  scene.meshes.push_back(grid_with_corner_colors(11, 9, 61));
  const Mesh& mesh = scene.meshes[0];
  Renderer renderer;
  Framebuffer one, msaa;
  for (Shading shading : {Shading::kUnlit, Shading::kBlinn}) {
    RenderOptions o = ndc_options(w, h);
    o.shading = shading;
    ASSERT_TRUE(renderer.render(scene, Camera{}, o, one));
    for (int n : kSampleCounts) {
      detail::FrameContext fc;
      detail::set_sample_pattern(fc, n, false);
      detail::SetupParams params;
      params.width = w;
      params.height = h;
      params.sample_lo = 255;
      params.sample_hi = 0;
      for (int s = 0; s < n; ++s) {
        params.sample_lo = std::min({params.sample_lo, fc.sample_x[s], fc.sample_y[s]});
        params.sample_hi = std::max({params.sample_hi, fc.sample_x[s], fc.sample_y[s]});
      }
      // Pixels that one triangle covers at every sample and at the centre.
      std::vector<uint8_t> whole(size_t(w) * size_t(h), 0);
      const uint32_t all = (1u << n) - 1u;
      for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        detail::ClipVertex v[3];
        for (int c = 0; c < 3; ++c) {
          v[c] = detail::ClipVertex{};
          v[c].clip = glm::vec4(mesh.positions[mesh.indices[3 * t + size_t(c)]], 1.0f);
        }
        detail::SetupTriangle st;
        if (detail::setup_triangle(v[0], v[1], v[2], params, st) != detail::SetupResult::kKept) continue;
        for (int y = st.min_y; y <= st.max_y; ++y) {
          for (int x = st.min_x; x <= st.max_x; ++x) {
            if (detail::pixel_coverage(fc, st, x, y) == all &&
                detail::covers_point(st, detail::sample_fixed(x), detail::sample_fixed(y)))
              whole[size_t(y) * size_t(w) + size_t(x)] = 1;
          }
        }
      }
      for (RenderPath path : {RenderPath::kReference, RenderPath::kFast}) {
        o.path = path;
        o.msaa = n;
        ASSERT_TRUE(renderer.render(scene, Camera{}, o, msaa));
        o.msaa = 1;
        size_t interior = 0, bad = 0, changed = 0;
        std::ostringstream first;
        for (size_t p = 0; p < one.pixel_count(); ++p) {
          const bool same = std::memcmp(&one.color[4 * p], &msaa.color[4 * p], 4) == 0;
          if (!whole[p]) {
            changed += !same;
            continue;
          }
          ++interior;
          if (!same && bad++ < 5)
            first << " (" << p % size_t(w) << "," << p / size_t(w) << ")";
        }
        const std::string label = std::string(shading == Shading::kUnlit ? "unlit " : "blinn ") +
                                  std::to_string(n) + "x " + (path == RenderPath::kFast ? "fast" : "reference");
        EXPECT_EQ(bad, 0u) << label << ": interior pixels whose colour changed:" << first.str();
        EXPECT_GT(interior, one.pixel_count() * 3 / 5) << label;
        EXPECT_GT(changed, one.pixel_count() / 50) << label << ": MSAA changed almost no edge pixel";
      }
    }
  }
}

// A white rectangle on black whose left edge runs through the middle of
// pixel column 20 and top edge through the middle of row 10. The patterns
// put exactly half their samples right of (and below) the middle, a sample
// on the middle line counting as inside (left and top edges are
// inclusive), so the column and the row resolve to linear 0.5:
// encode_srgb8(0.5) = 188 (the average of the encoded values would be
// 128). The corner pixel gets the samples right of and below both, k of n:
// encode_srgb8(k / n).
TEST(MsaaResolve, HalfCoveredWhitePixelIsLinearHalfGrey) {
  ASSERT_EQ(detail::encode_srgb8(0.5f), 188);
  const int w = 64, h = 32;
  // x_ndc = x_w / 32 - 1 and y_ndc = 1 - y_w / 16: exact.
  const float x0 = 20.5f / 32.0f - 1.0f, x1 = 1.5f, y0 = 1.0f - 10.5f / 16.0f, y1 = -1.5f;
  Mesh rect;
  rect.positions = {{x0, y0, 0.0f}, {x1, y0, 0.0f}, {x1, y1, 0.0f}, {x0, y1, 0.0f}};
  rect.indices = {0, 2, 1, 0, 3, 2};
  rect.colors.assign(4, glm::vec4(1.0f));
  Scene scene;
  scene.meshes.push_back(std::move(rect));
  Renderer renderer;
  Framebuffer fb;
  for (int n : kSampleCounts) {
    const SamplePattern& pat = sample_pattern(n);
    int right = 0, below = 0, corner = 0;
    for (int s = 0; s < n; ++s) {
      right += pat.x[s] >= 8;
      below += pat.y[s] >= 8;
      corner += pat.x[s] >= 8 && pat.y[s] >= 8;
    }
    ASSERT_EQ(2 * right, n);
    ASSERT_EQ(2 * below, n);
    const uint8_t corner_value = detail::encode_srgb8(float(corner) / float(n));
    for (RenderPath path : {RenderPath::kReference, RenderPath::kFast}) {
      for (bool ssaa : {false, true}) {
        RenderOptions o = ndc_options(w, h);
        o.shading = Shading::kUnlit;
        o.background = glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
        o.path = path;
        (ssaa ? o.ssaa : o.msaa) = n;
        ASSERT_TRUE(renderer.render(scene, Camera{}, o, fb));
        size_t bad = 0;
        std::ostringstream first;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            uint8_t want = 0;
            if (x > 20 && y > 10) want = 255;
            else if (x == 20 && y == 10) want = corner_value;
            else if ((x == 20 && y > 10) || (y == 10 && x > 20)) want = 188;
            const uint8_t* c = &fb.color[4 * (size_t(y) * size_t(w) + size_t(x))];
            if (c[0] == want && c[1] == want && c[2] == want && c[3] == 255) continue;
            if (bad++ < 5)
              first << " (" << x << "," << y << ")=" << int(c[0]) << "," << int(c[1]) << "," << int(c[2]) << ","
                    << int(c[3]) << " want " << int(want) << ";";
          }
        }
        EXPECT_EQ(bad, 0u) << n << "x " << (ssaa ? "ssaa " : "msaa ")
                           << (path == RenderPath::kFast ? "fast" : "reference") << ":" << first.str();
      }
    }
  }
}

// Shading::kNormal writes n * 0.5 + 0.5 without sRGB encoding (and kDepth
// its grey the same way: architecture.md), so "linear light" for those
// views is the stored value itself: a pixel half covered by a surface
// facing +z over black should hold half of (128, 128, 255), about
// (64, 64, 128). The resolve decodes every colour as sRGB, which gives
// about (92, 92, 188) instead. Disabled until the resolve knows which
// shadings are not sRGB-encoded (reported with the MSAA tests).
TEST(MsaaResolve, NormalViewAveragesTheStoredValues) {
  const int w = 64, h = 32;
  const float x0 = 20.5f / 32.0f - 1.0f;
  Mesh rect;
  rect.positions = {{x0, 1.5f, 0.0f}, {1.5f, 1.5f, 0.0f}, {1.5f, -1.5f, 0.0f}, {x0, -1.5f, 0.0f}};
  rect.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
  rect.indices = {0, 2, 1, 0, 3, 2};
  Scene scene;
  scene.meshes.push_back(std::move(rect));
  Renderer renderer;
  Framebuffer one, fb;
  RenderOptions o = ndc_options(w, h);
  o.shading = Shading::kNormal;
  o.background = glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  ASSERT_TRUE(renderer.render(scene, Camera{}, o, one));
  const uint8_t* inside = &one.color[4 * 30];
  ASSERT_EQ(inside[2], 255);
  for (int n : kSampleCounts) {
    o.msaa = n;
    ASSERT_TRUE(renderer.render(scene, Camera{}, o, fb));
    const uint8_t* c = &fb.color[4 * (size_t(h / 2) * size_t(w) + 20)];
    for (int k = 0; k < 3; ++k) {
      const int want = int(std::lround(inside[k] * 0.5));
      EXPECT_NEAR(int(c[k]), want, 1) << n << "x channel " << k;
    }
  }
}

// ---- 6: AOVs ---------------------------------------------------------------------------

// Under MSAA and SSAA the AOVs (depth, id, bary, normal, overdraw) and the
// z-buffer come from a single-sample pass at pixel centres: exactly those
// of the 1x render, on both paths, alpha-masked surfaces included.
TEST(MsaaAovs, EqualTheSingleSampleRenderExactly) {
  Renderer renderer;
  Framebuffer one, multi;
  for (const NamedScene& s : scenes()) {
    for (RenderPath path : {RenderPath::kReference, RenderPath::kFast}) {
      RenderOptions o = options_for(s, 150, 100);
      o.aovs = kAovAll;
      o.path = path;
      ASSERT_TRUE(renderer.render(s.scene, s.camera, o, one));
      size_t drawn = 0;
      for (uint32_t id : one.id) drawn += id != kNoTriangle;
      ASSERT_GT(drawn, one.pixel_count() / 2) << s.name;
      for (int n : {2, 4, 8, 16, -4}) {
        RenderOptions m = o;
        (n > 0 ? m.msaa : m.ssaa) = std::abs(n);
        ASSERT_TRUE(renderer.render(s.scene, s.camera, m, multi));
        const std::string label = std::string(s.name) + (n > 0 ? ", msaa " : ", ssaa ") +
                                  std::to_string(std::abs(n)) + (path == RenderPath::kFast ? ", fast" : ", reference");
        EXPECT_EQ(joined(aov_differences(one, multi)), "") << label;
        EXPECT_NE(one.color, multi.color) << label << ": anti-aliasing changed no pixel";
      }
    }
  }
}

// Without AOVs the single-sample pass does not run under MSAA: the
// (single-sample) z-buffer keeps its clear value, as framebuffer.h says.
TEST(MsaaAovs, NoAovsLeavesTheZBufferCleared) {
  const NamedScene s = std::move(scenes()[0]);
  Renderer renderer;
  Framebuffer fb;
  RenderOptions o = options_for(s, 96, 64);
  o.msaa = 4;
  ASSERT_TRUE(renderer.render(s.scene, s.camera, o, fb));
  const float clear = fb.zbuffer.empty() ? -1.0f : fb.zbuffer[0];
  EXPECT_EQ(clear, 0.0f) << "reversed depth clears to 0";
  EXPECT_TRUE(std::all_of(fb.zbuffer.begin(), fb.zbuffer.end(), [&](float z) { return z == clear; }));
  // ... while the per-sample z-buffer holds the scene.
  EXPECT_TRUE(std::any_of(fb.sample_zbuffer.begin(), fb.sample_zbuffer.end(), [](float z) { return z != 0.0f; }));
}

// ---- 7: bad input ------------------------------------------------------------------------

TEST(MsaaOptions, BadSampleCountsAreRefusedWithAClearError) {
  const NamedScene s = std::move(scenes()[0]);
  Renderer renderer;
  Framebuffer fb;
  struct Bad {
    int msaa, ssaa;
    const char* needle;
  };
  for (const Bad& b : {Bad{3, 1, "msaa must be 1, 2, 4, 8 or 16"}, Bad{32, 1, "msaa must be"},
                       Bad{0, 1, "msaa must be"}, Bad{-4, 1, "msaa must be"}, Bad{1, 0, "ssaa must be 1, 2, 4, 8 or 16"},
                       Bad{1, 6, "ssaa must be"}, Bad{4, 4, "msaa and ssaa cannot both be above 1"},
                       Bad{2, 16, "msaa and ssaa cannot both"}}) {
    RenderOptions o = options_for(s, 32, 24);
    o.msaa = b.msaa;
    o.ssaa = b.ssaa;
    const std::string label = "msaa " + std::to_string(b.msaa) + " ssaa " + std::to_string(b.ssaa);
    const Result<RenderStats> r = renderer.render(s.scene, s.camera, o, fb);
    ASSERT_FALSE(r) << label;
    EXPECT_NE(r.error().message.find(b.needle), std::string::npos) << label << ": " << r.error().message;
    const Result<void> v = validate(o, s.camera);
    ASSERT_FALSE(v) << label;
    EXPECT_EQ(v.error().message, r.error().message) << label;
  }
  // An absurd sample total is refused before anything is allocated.
  {
    RenderOptions o = options_for(s, 16384, 16384);
    o.msaa = 4;
    const Result<RenderStats> r = renderer.render(s.scene, s.camera, o, fb);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("too many samples"), std::string::npos) << r.error().message;
    o.msaa = 1;
    o.ssaa = 16;
    o.width = o.height = 8192;
    EXPECT_FALSE(validate(o, s.camera));
  }
  // The valid ones render.
  for (int n : {1, 2, 4, 8, 16}) {
    RenderOptions o = options_for(s, 32, 24);
    o.msaa = n;
    EXPECT_TRUE(renderer.render(s.scene, s.camera, o, fb)) << n;
    EXPECT_EQ(fb.samples, n);
    EXPECT_EQ(fb.sample_zbuffer.size(), n > 1 ? fb.pixel_count() * size_t(n) : 0u);
  }
}

}  // namespace
}  // namespace catmull
