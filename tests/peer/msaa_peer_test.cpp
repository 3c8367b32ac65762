// catmull's 4x MSAA against Mesa's llvmpipe (tests/peer/gl_reference.h,
// render_multisampled): how many of each pixel's samples are covered, from
// one-colour unlit renders of on-screen triangle soups, white (linear 1)
// over black (linear 0, alpha 1), standard depth, no culling. 4x is the
// only count llvmpipe 22.3 has (llvmpipe-notes.md, "Limits and traps").
//
// The resolves differ (conventions.md, "MSAA"): catmull averages the
// samples' linear-light colours and encodes the average, so a pixel with k
// of 4 samples white holds encode_srgb(k / 4) (0, 137, 188, 225, 255) and
// k = round(decode_srgb(v) * 4). llvmpipe's glBlitFramebuffer resolve
// depends on GL_FRAMEBUFFER_SRGB during the blit (measured in
// ResolveOfLlvmpipe below; gl_reference.h, GlResolve): off, it averages
// the stored sRGB-encoded bytes, round(255 k / 4) (0, 64, 128, 191, 255),
// so k = round(4 v / 255); on, it averages in linear light as catmull does
// (0, 137, 187, 225, 255), so k = round(decode_srgb(v) * 4). The required
// check compares catmull's count with the count from llvmpipe's encoded
// resolve, resolve against resolve, on every pixel (kMinAgreement); the
// count from llvmpipe's linear resolve is held to the same figure. Also
// checked, or printed:
//   - an exact integer rasterization of each scene by conventions.md's
//     rules (snapped vertices, integer edge functions at the standard 4x
//     positions, top-left rule; the union of all triangles, since every one
//     is white): llvmpipe's samples must equal it (the GL side checked on
//     its own, LlvmpipeMatchesExactCoverage), and catmull's per-sample
//     colours are compared with it sample by sample, so that a disagreement
//     names the samples and pixels it is on;
//   - catmull's per-sample colours (Framebuffer::sample_color) against its
//     own resolve: the count from the samples equals the count recovered
//     from the resolve, on every pixel; and against llvmpipe's samples:
//     the same samples covered on kMinAgreement of the pixels
//     (same_samples).
//
// Every case prints one line, easy to grep (the first fields are the
// headline figures, diagnostics follow):
//   msaa: case=NAME pixels=N agree=M agree_pct=P edge_px=E full=F empty=Z ...
// (agree: catmull against llvmpipe's encoded resolve; agree_linear: against
// its linear one; edge_px: pixels with k in 1..3 in llvmpipe's image).
// NAME is scene/WIDTHxHEIGHT/path/rasterizer.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/sample_pattern.h"
#include "peer/gl_reference.h"

namespace catmull {
namespace {

using peer::GlBatch;
using peer::GlImage;
using peer::GlReference;

constexpr int kSamples = 4;
// The figure: the recovered counts agree on this share of the pixels.
constexpr double kMinAgreement = 0.9995;
// Each scene must test edges: at least this many pixels partly covered
// (k in 1..3) in both images.
constexpr size_t kMinEdgePixels = 1000;

struct Resolution {
  int width;
  int height;
};
// A power-of-two size (W/2, H/2 exact: lattice vertices land exactly) and
// one whose viewport scale is not a power of two.
constexpr Resolution kResolutions[] = {{256, 256}, {320, 240}};

const glm::vec4 kWhite(1.0f, 1.0f, 1.0f, 1.0f);
const glm::vec4 kBlack(0.0f, 0.0f, 0.0f, 1.0f);

const char* name_of(Rasterizer r) { return r == Rasterizer::kEdge ? "edge" : "scanline"; }
const char* name_of(RenderPath p) { return p == RenderPath::kFast ? "fast" : "reference"; }

// Random numbers straight from std::mt19937 (its sequence is fixed by the
// standard; std::uniform_*_distribution is not), as tests/support does;
// never two draws as arguments of one call (unspecified order).
class Bits {
 public:
  explicit Bits(uint32_t seed) : gen_(seed) {}
  float unit() { return float(gen_() >> 8) * 0x1p-24f; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * unit(); }
  bool chance(float p) { return unit() < p; }

 private:
  std::mt19937 gen_;
};

// ---- sRGB and the two resolves ---------------------------------------------------

double decode_srgb(uint8_t v) {
  const double c = v / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

double encode_srgb(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

// catmull: the encoded average of linear samples, v = encode(k / 4).
int count_from_linear_resolve(uint8_t v) { return int(std::lround(decode_srgb(v) * kSamples)); }
// llvmpipe: the average of the encoded bytes, v = 255 k / 4 rounded.
int count_from_encoded_resolve(uint8_t v) { return int(std::lround(v * double(kSamples) / 255.0)); }

// ---- scenes: on-screen soups given in window pixels, drawn as --ndc positions ----

// Three corners per triangle, window pixels (x right, y down) plus NDC z.
struct Soup {
  std::string name;
  std::vector<glm::vec3> corners;
};

// Window position -> NDC, in double with one rounding to float. The float32
// viewport transform (conventions.md) maps it back within far less than
// 1/512 px, so both renderers snap it to the 1/256 px nearest the given
// position; on 1/16 px lattice points exactly there.
glm::vec3 ndc_of(const glm::vec3& w, int width, int height) {
  return {float(2.0 * double(w.x) / width - 1.0), float(1.0 - 2.0 * double(w.y) / height), w.z};
}

// Keeps corners off the outermost pixel: llvmpipe clips what crosses the
// viewport for real (llvmpipe-notes.md), so only on-screen geometry
// compares exactly.
constexpr float kMargin = 1.0f;

glm::vec3 clamp_on_screen(glm::vec3 p, int width, int height) {
  p.x = std::clamp(p.x, kMargin, float(width) - kMargin);
  p.y = std::clamp(p.y, kMargin, float(height) - kMargin);
  return p;
}

// Triangles of a few pixels (corners within 0.5 to 4 px of a centre).
Soup small_soup(int width, int height, int count, uint32_t seed) {
  Bits bits(seed);
  Soup s{"small", {}};
  for (int t = 0; t < count; ++t) {
    const float cx = bits.uniform(kMargin + 4.0f, float(width) - kMargin - 4.0f);
    const float cy = bits.uniform(kMargin + 4.0f, float(height) - kMargin - 4.0f);
    const float size = bits.uniform(0.5f, 4.0f);
    for (int k = 0; k < 3; ++k) {
      const float dx = bits.uniform(-size, size);
      const float dy = bits.uniform(-size, size);
      const float z = bits.uniform(-0.9f, 0.9f);
      s.corners.push_back(glm::vec3(cx + dx, cy + dy, z));
    }
  }
  return s;
}

// The same, every corner on the 1/8 px lattice that the 4x positions lie
// on (odd multiples of 1/8 px): many samples exactly on an edge, decided by
// the top-left rule. (With the rule turned to bottom-left, ~820 pixels of
// this scene change count: 1.1%, where kMinAgreement allows 0.05%.)
Soup lattice_soup(int width, int height, int count, uint32_t seed) {
  Soup s = small_soup(width, height, count, seed);
  s.name = "lattice";
  for (glm::vec3& p : s.corners) {
    p.x = std::round(p.x * 8.0f) / 8.0f;
    p.y = std::round(p.y * 8.0f) / 8.0f;
  }
  return s;
}

// Triangles of 8 to 40 px.
Soup medium_soup(int width, int height, int count, uint32_t seed) {
  Bits bits(seed);
  Soup s{"medium", {}};
  for (int t = 0; t < count; ++t) {
    const float cx = bits.uniform(0.0f, float(width));
    const float cy = bits.uniform(0.0f, float(height));
    const float size = bits.uniform(4.0f, 20.0f);
    for (int k = 0; k < 3; ++k) {
      const float dx = bits.uniform(-size, size);
      const float dy = bits.uniform(-size, size);
      const float z = bits.uniform(-0.9f, 0.9f);
      s.corners.push_back(clamp_on_screen(glm::vec3(cx + dx, cy + dy, z), width, height));
    }
  }
  return s;
}

// Long (10 to 120 px) and thin (1/64 to 2 px at the apex): pixels where a
// single sample or two are covered, far from any vertex.
Soup sliver_soup(int width, int height, int count, uint32_t seed) {
  Bits bits(seed);
  Soup s{"sliver", {}};
  for (int t = 0; t < count; ++t) {
    const float cx = bits.uniform(0.0f, float(width));
    const float cy = bits.uniform(0.0f, float(height));
    const float angle = bits.uniform(0.0f, 2.0f * std::numbers::pi_v<float>);
    const float length = bits.uniform(10.0f, 120.0f);
    const float thick = std::exp2(bits.uniform(-6.0f, 1.0f));
    const float along_t = bits.uniform(-0.5f, 0.5f);
    const glm::vec2 along(std::cos(angle), std::sin(angle)),
        across(-std::sin(angle), std::cos(angle));
    const glm::vec2 c(cx, cy);
    const glm::vec2 p[3] = {c - 0.5f * length * along, c + 0.5f * length * along,
                            c + along_t * length * along + thick * across};
    for (const glm::vec2& q : p) {
      const float z = bits.uniform(-0.9f, 0.9f);
      s.corners.push_back(clamp_on_screen(glm::vec3(q, z), width, height));
    }
  }
  return s;
}

// Meshes whose triangles share edges: a jittered grid over most of the
// image and fans around a few centres, with a share of their triangles
// left out so that the shared-edge mesh has boundaries (edge pixels) as
// well as interior edges, which must leave no sample uncovered (4 of 4
// inside). Corners are shared exactly (the same position each time).
Soup shared_edge_soup(int width, int height, uint32_t seed) {
  Bits bits(seed);
  Soup s{"grid_fan", {}};
  constexpr int kCells = 24;
  const float x0 = 0.06f * float(width), x1 = 0.62f * float(width);
  const float y0 = 0.06f * float(height), y1 = 0.94f * float(height);
  const float cw = (x1 - x0) / kCells, ch = (y1 - y0) / kCells;
  std::vector<glm::vec3> grid;
  for (int j = 0; j <= kCells; ++j) {
    for (int i = 0; i <= kCells; ++i) {
      const bool interior = i > 0 && i < kCells && j > 0 && j < kCells;
      const float jx = interior ? bits.uniform(-0.3f, 0.3f) : 0.0f;
      const float jy = interior ? bits.uniform(-0.3f, 0.3f) : 0.0f;
      const float z = bits.uniform(-0.9f, 0.9f);
      grid.push_back(glm::vec3(x0 + cw * (float(i) + jx), y0 + ch * (float(j) + jy), z));
    }
  }
  auto at = [&](int i, int j) { return grid[size_t(j) * (kCells + 1) + size_t(i)]; };
  auto add = [&](const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
    s.corners.insert(s.corners.end(), {a, b, c});
  };
  for (int j = 0; j < kCells; ++j) {
    for (int i = 0; i < kCells; ++i) {
      const bool main_diagonal = bits.chance(0.5f);
      const bool drop_first = bits.chance(0.15f);
      const bool drop_second = bits.chance(0.15f);
      if (main_diagonal) {
        if (!drop_first) add(at(i, j), at(i + 1, j), at(i + 1, j + 1));
        if (!drop_second) add(at(i, j), at(i + 1, j + 1), at(i, j + 1));
      } else {
        if (!drop_first) add(at(i, j), at(i + 1, j), at(i, j + 1));
        if (!drop_second) add(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
      }
    }
  }
  // Fans: a centre and a ring of corners, spokes shared by neighbours.
  const float r = 0.16f * float(std::min(width, height));
  const glm::vec2 centres[] = {{0.81f * float(width), 0.25f * float(height)},
                               {0.81f * float(width), 0.75f * float(height)}};
  for (const glm::vec2& c : centres) {
    constexpr int kSpokes = 40;
    std::vector<glm::vec3> ring;
    for (int k = 0; k < kSpokes; ++k) {
      const float a =
          2.0f * std::numbers::pi_v<float> * (float(k) + bits.uniform(-0.3f, 0.3f)) / kSpokes;
      const float rr = r * bits.uniform(0.6f, 1.0f);
      const float z = bits.uniform(-0.9f, 0.9f);
      ring.push_back(glm::vec3(c.x + rr * std::cos(a), c.y + rr * std::sin(a), z));
    }
    const glm::vec3 hub(c, 0.0f);
    for (int k = 0; k < kSpokes; ++k) {
      if (bits.chance(0.1f)) continue;
      add(hub, ring[size_t(k)], ring[size_t(k + 1) % kSpokes]);
    }
  }
  return s;
}

// One large triangle with edges at various slopes: the plainest check that
// llvmpipe samples where sample_pattern(4) says.
Soup single_triangle(int width, int height) {
  Soup s{"single", {}};
  s.corners = {glm::vec3(0.1f * float(width) + 0.3f, 0.2f * float(height) + 0.1f, 0.0f),
               glm::vec3(0.93f * float(width) + 0.05f, 0.07f * float(height) + 0.7f, 0.0f),
               glm::vec3(0.4f * float(width) + 0.45f, 0.95f * float(height) + 0.2f, 0.0f)};
  return s;
}

std::vector<Soup> scenes(int width, int height) {
  return {single_triangle(width, height),        small_soup(width, height, 3000, 51),
          lattice_soup(width, height, 3000, 52), medium_soup(width, height, 300, 53),
          sliver_soup(width, height, 600, 54),   shared_edge_soup(width, height, 55)};
}

// ---- the exact coverage: conventions.md's rules in integers ------------------------

struct Snapped {
  int64_t x, y;  // 1/256 px
};

// As llvmpipe_test.cpp's to_window: r = 1/w (here w = 1), NDC in float32,
// viewport by fma in float32, snap to 1/256 px, ties to even.
Snapped snap(const glm::vec3& ndc, int width, int height) {
  const float hw = float(width) * 0.5f, hh = float(height) * 0.5f;
  const float xw = std::fma(ndc.x, hw, hw), yw = std::fma(-ndc.y, hh, hh);
  return {int64_t(std::nearbyint(xw * float(kSubpixelScale))),
          int64_t(std::nearbyint(yw * float(kSubpixelScale)))};
}

// Per pixel, a bit per sample index: which of the 4 samples some triangle
// covers (every triangle is white, so a pixel's count is that union's size,
// whatever the depth test keeps).
std::vector<uint8_t> exact_masks(const std::vector<glm::vec3>& ndc, int width, int height) {
  std::vector<uint8_t> mask(size_t(width) * size_t(height), 0);
  const SamplePattern& pat = sample_pattern(kSamples);
  constexpr int64_t kStep = kSubpixelScale / 16;  // pattern units -> 1/256 px
  for (size_t t = 0; t + 2 < ndc.size(); t += 3) {
    Snapped v[3];
    for (int k = 0; k < 3; ++k) v[k] = snap(ndc[t + size_t(k)], width, height);
    int64_t area2 = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if (area2 == 0) continue;
    if (area2 < 0) std::swap(v[1], v[2]);
    const int64_t min_x = std::min({v[0].x, v[1].x, v[2].x}),
                  max_x = std::max({v[0].x, v[1].x, v[2].x});
    const int64_t min_y = std::min({v[0].y, v[1].y, v[2].y}),
                  max_y = std::max({v[0].y, v[1].y, v[2].y});
    const int px0 = std::max(0, int(min_x / kSubpixelScale) - 1);
    const int px1 = std::min(width - 1, int(max_x / kSubpixelScale) + 1);
    const int py0 = std::max(0, int(min_y / kSubpixelScale) - 1);
    const int py1 = std::min(height - 1, int(max_y / kSubpixelScale) + 1);
    for (int py = py0; py <= py1; ++py) {
      for (int px = px0; px <= px1; ++px) {
        uint8_t bits = 0;
        for (int s = 0; s < kSamples; ++s) {
          const int64_t sx = int64_t(px) * kSubpixelScale + int64_t(pat.x[s]) * kStep;
          const int64_t sy = int64_t(py) * kSubpixelScale + int64_t(pat.y[s]) * kStep;
          bool inside = true;
          for (int i = 0; i < 3 && inside; ++i) {
            const int j = (i + 1) % 3;
            const int64_t dx = v[j].x - v[i].x, dy = v[j].y - v[i].y;
            const int64_t e = dx * (sy - v[i].y) - dy * (sx - v[i].x);
            const bool top_left = dy < 0 || (dy == 0 && dx > 0);
            inside = e > 0 || (e == 0 && top_left);
          }
          if (inside) bits = uint8_t(bits | (1u << s));
        }
        mask[size_t(py) * size_t(width) + size_t(px)] |= bits;
      }
    }
  }
  return mask;
}

// Per pixel, a bit per sample whose stored red byte is white (the scenes
// store only 0 and 255); empty when the per-sample colours are absent.
std::vector<uint8_t> sample_masks(std::span<const uint8_t> sample_color, size_t pixels) {
  std::vector<uint8_t> mask;
  if (sample_color.size() != pixels * kSamples * 4) return mask;
  mask.resize(pixels, 0);
  for (size_t p = 0; p < pixels; ++p) {
    for (int s = 0; s < kSamples; ++s) {
      if (sample_color[(p * kSamples + size_t(s)) * 4] > 127)
        mask[p] = uint8_t(mask[p] | (1u << s));
    }
  }
  return mask;
}

int popcount(uint8_t m) { return __builtin_popcount(m); }

std::string mask_text(uint8_t m) {
  std::string t;
  for (int s = 0; s < kSamples; ++s) t += (m >> s) & 1u ? char('0' + s) : '.';
  return t;
}

// ---- the fixture -----------------------------------------------------------------

struct Prepared {
  std::string name;
  std::vector<glm::vec3> ndc;  // three per triangle
  std::vector<uint8_t> exact;  // exact_masks
};

Prepared prepare(const Soup& soup, int width, int height) {
  Prepared p;
  p.name = soup.name;
  for (const glm::vec3& w : soup.corners) p.ndc.push_back(ndc_of(w, width, height));
  p.exact = exact_masks(p.ndc, width, height);
  return p;
}

class MsaaPeerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<GlReference*> r = GlReference::shared_llvmpipe();
    if (!r) GTEST_SKIP() << r.error().message;
    gl_ = r.value();
    static bool printed = false;
    if (!printed) {
      std::printf("msaa: reference renderer: %s\n", gl_->renderer().c_str());
      printed = true;
    }
  }

  // llvmpipe's 4x render of a scene, resolved as asked, and its samples.
  GlImage render_gl(const Prepared& scene, int width, int height, peer::GlResolve resolve) {
    GlBatch b;
    for (const glm::vec3& p : scene.ndc) b.clip.push_back(glm::vec4(p, 1.0f));
    b.color = kWhite;
    Result<GlImage> gl = gl_->render_multisampled(width, height, kSamples, {b}, resolve, kBlack,
                                                  /*with_sample_color=*/true);
    EXPECT_TRUE(gl.ok()) << gl.error().message;
    return gl.ok() ? std::move(gl.value()) : GlImage{};
  }

  // catmull's 4x render of the same clip coordinates (--ndc positions).
  Framebuffer render_catmull(const Prepared& scene, int width, int height, RenderPath path,
                             Rasterizer rasterizer) {
    Scene s;
    Mesh mesh;
    mesh.name = scene.name;
    mesh.positions = scene.ndc;
    for (uint32_t i = 0; i < uint32_t(scene.ndc.size()); ++i) mesh.indices.push_back(i);
    mesh.material.base_color = kWhite;
    s.meshes.push_back(std::move(mesh));
    RenderOptions options;
    options.width = width;
    options.height = height;
    options.path = path;
    options.rasterizer = rasterizer;
    options.depth_mode = DepthMode::kStandard;
    options.shading = Shading::kUnlit;
    options.cull = CullMode::kNone;
    options.ndc = true;
    options.background = kBlack;
    options.msaa = kSamples;
    Framebuffer fb;
    Result<RenderStats> stats = renderer_.render(s, Camera{}, options, fb);
    EXPECT_TRUE(stats.ok()) << stats.error().message;
    return fb;
  }

  // Every scene at every size against llvmpipe (the check).
  void run_against_catmull(RenderPath path, Rasterizer rasterizer) {
    for (const Resolution& r : kResolutions) {
      for (const Soup& soup : scenes(r.width, r.height)) {
        const Prepared scene = prepare(soup, r.width, r.height);
        const GlImage gl = render_gl(scene, r.width, r.height, peer::GlResolve::kEncoded);
        const GlImage gl_linear = render_gl(scene, r.width, r.height, peer::GlResolve::kLinear);
        if (gl.color.empty() || gl_linear.color.empty()) return;  // failed, and said why
        const Framebuffer fb = render_catmull(scene, r.width, r.height, path, rasterizer);
        if (fb.color.empty()) return;
        const std::string name = scene.name + "/" + std::to_string(r.width) + "x" +
                                 std::to_string(r.height) + "/" + name_of(path) + "/" +
                                 name_of(rasterizer);
        compare(name, scene, gl, gl_linear, fb);
      }
    }
  }

  // gl: llvmpipe with GlResolve::kEncoded, gl_linear: with kLinear.
  void compare(const std::string& name, const Prepared& scene, const GlImage& gl,
               const GlImage& gl_linear, const Framebuffer& fb) {
    const size_t pixels = size_t(gl.width) * size_t(gl.height);
    ASSERT_EQ(gl.color.size(), pixels * 4) << name;
    ASSERT_EQ(gl_linear.color.size(), pixels * 4) << name;
    ASSERT_EQ(fb.color.size(), pixels * 4) << name;
    const std::vector<uint8_t> gl_mask = sample_masks(gl.sample_color, pixels);
    ASSERT_EQ(gl_mask.size(), pixels) << name << ": no per-sample colours from llvmpipe";
    // catmull's per-sample colours are there only when it rendered 4x.
    const bool have_samples = fb.samples == kSamples;
    const std::vector<uint8_t> cm_mask =
        have_samples ? sample_masks(fb.sample_color, pixels) : std::vector<uint8_t>{};
    EXPECT_TRUE(have_samples && cm_mask.size() == pixels)
        << name << ": catmull's Framebuffer has samples = " << fb.samples << " and "
        << fb.sample_color.size()
        << " bytes of sample colour after a render with msaa = " << kSamples;

    size_t agree = 0, agree_linear = 0, gl_edge = 0, cm_edge = 0, gl_full = 0, cm_full = 0,
           gl_empty = 0, cm_empty = 0;
    size_t cm_vs_exact = 0;  // pixels whose catmull resolve count differs from the exact count
    size_t cm_samples_vs_resolve = 0;  // catmull's sample count differs from its own resolve's
    size_t cm_sample_diff[kSamples] =
        {};  // per sample index: catmull's sample differs from the exact one
    size_t cm_extra = 0,
           cm_missing = 0;    // samples catmull covers and the exact rule does not, and back
    size_t same_samples = 0;  // pixels whose 4 samples are the same in both renderers
    std::array<size_t, kSamples + 1> gl_hist{}, cm_hist{};
    std::string examples;
    int shown = 0;
    for (size_t p = 0; p < pixels; ++p) {
      const int kg = count_from_encoded_resolve(gl.color[4 * p]);
      const int kc = count_from_linear_resolve(fb.color[4 * p]);
      const int ke = popcount(scene.exact[p]);
      agree_linear += count_from_linear_resolve(gl_linear.color[4 * p]) == kc ? 1 : 0;
      ++gl_hist[size_t(kg)];
      ++cm_hist[size_t(kc)];
      gl_edge += kg > 0 && kg < kSamples ? 1 : 0;
      cm_edge += kc > 0 && kc < kSamples ? 1 : 0;
      gl_full += kg == kSamples ? 1 : 0;
      cm_full += kc == kSamples ? 1 : 0;
      gl_empty += kg == 0 ? 1 : 0;
      cm_empty += kc == 0 ? 1 : 0;
      cm_vs_exact += kc != ke ? 1 : 0;
      if (!cm_mask.empty()) {
        cm_samples_vs_resolve += popcount(cm_mask[p]) != kc ? 1 : 0;
        same_samples += cm_mask[p] == gl_mask[p] ? 1 : 0;
        const uint8_t diff = uint8_t(cm_mask[p] ^ scene.exact[p]);
        for (int s = 0; s < kSamples; ++s) cm_sample_diff[s] += (diff >> s) & 1u;
        cm_extra += size_t(popcount(uint8_t(diff & cm_mask[p])));
        cm_missing += size_t(popcount(uint8_t(diff & scene.exact[p])));
      }
      if (kg == kc) {
        ++agree;
        continue;
      }
      if (shown++ < 8) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "  (x=%zu, y=%zu) llvmpipe k=%d (byte %u, samples %s) catmull k=%d (byte %u, "
                      "samples %s) "
                      "exact samples %s\n",
                      p % size_t(gl.width), p / size_t(gl.width), kg, unsigned(gl.color[4 * p]),
                      mask_text(gl_mask[p]).c_str(), kc, unsigned(fb.color[4 * p]),
                      cm_mask.empty() ? "n/a" : mask_text(cm_mask[p]).c_str(),
                      mask_text(scene.exact[p]).c_str());
        examples += line;
      }
    }
    const double agree_pct = 100.0 * double(agree) / double(pixels);
    std::printf(
        "msaa: case=%s pixels=%zu agree=%zu agree_pct=%.4f edge_px=%zu full=%zu empty=%zu "
        "agree_linear=%zu "
        "catmull_edge_px=%zu catmull_full=%zu catmull_empty=%zu hist_llvmpipe=%zu/%zu/%zu/%zu/%zu "
        "hist_catmull=%zu/%zu/%zu/%zu/%zu catmull_vs_exact=%zu catmull_samples_vs_resolve=%s "
        "catmull_sample_diff=%s extra=%zu missing=%zu same_samples=%zu\n",
        name.c_str(), pixels, agree, agree_pct, gl_edge, gl_full, gl_empty, agree_linear, cm_edge,
        cm_full, cm_empty, gl_hist[0], gl_hist[1], gl_hist[2], gl_hist[3], gl_hist[4], cm_hist[0],
        cm_hist[1], cm_hist[2], cm_hist[3], cm_hist[4], cm_vs_exact,
        cm_mask.empty() ? "n/a" : std::to_string(cm_samples_vs_resolve).c_str(),
        cm_mask.empty()
            ? "n/a"
            : (std::to_string(cm_sample_diff[0]) + "/" + std::to_string(cm_sample_diff[1]) + "/" +
               std::to_string(cm_sample_diff[2]) + "/" + std::to_string(cm_sample_diff[3]))
                  .c_str(),
        cm_extra, cm_missing, same_samples);
    if (agree != pixels) std::printf("%s", examples.c_str());
    std::string property = name + ".agree_pct";
    std::replace(property.begin(), property.end(), '/', '.');
    RecordProperty(property, std::to_string(agree_pct));

    EXPECT_GE(double(agree), kMinAgreement * double(pixels))
        << name << ": covered-sample counts agree on " << agree << " of " << pixels << " pixels";
    EXPECT_GE(double(agree_linear), kMinAgreement * double(pixels))
        << name << ": counts from llvmpipe's linear resolve agree on " << agree_linear << " of "
        << pixels << " pixels";
    // The single triangle has only its three edges (~500 edge pixels).
    if (scene.name != "single") {
      EXPECT_GT(gl_edge, kMinEdgePixels)
          << name << ": too few partly covered pixels in llvmpipe's image";
      EXPECT_GT(cm_edge, kMinEdgePixels)
          << name << ": too few partly covered pixels in catmull's image";
    }
    EXPECT_GT(gl_full, 0u) << name;
    EXPECT_GT(gl_empty, 0u) << name;
    EXPECT_GT(cm_full, 0u) << name;
    EXPECT_GT(cm_empty, 0u) << name;
    // The stricter checks: catmull's own samples against its own resolve,
    // and sample by sample against llvmpipe's (which are the exact rule's,
    // LlvmpipeMatchesExactCoverage), at the same figure.
    if (!cm_mask.empty()) {
      EXPECT_EQ(cm_samples_vs_resolve, 0u)
          << name << ": catmull's resolve does not hold encode(k / 4) of its own samples' count";
      EXPECT_GE(double(same_samples), kMinAgreement * double(pixels))
          << name << ": the covered samples are the same on only " << same_samples << " of "
          << pixels
          << " pixels (catmull_sample_diff: per sample index, samples unlike the exact rule's)";
    }
  }

  GlReference* gl_ = nullptr;
  Renderer renderer_;
};

// What llvmpipe's resolve does, measured, in both GlResolve modes: pixels
// with k = 1, 2, 3, 4 of 4 samples white, on black, made exactly (vertical
// right edges on the 1/16 px lattice between the samples' x offsets 2, 6,
// 10, 14), then every pixel of a soup against the two models of its own
// four stored samples: the average of the encoded bytes, and the encoded
// average of the decoded (linear) samples.
TEST_F(MsaaPeerTest, ResolveOfLlvmpipe) {
  constexpr int kW = 64, kH = 16;
  // Rectangles from x = 8 to x = 40 + f, f = 4/16, 8/16, 12/16, 1: pixel
  // column 40 then has the samples with x offset < f covered.
  std::vector<glm::vec3> corners;
  const float rights[] = {40.0f + 4.0f / 16.0f, 40.0f + 8.0f / 16.0f, 40.0f + 12.0f / 16.0f, 41.0f};
  for (int band = 0; band < 4; ++band) {
    const float y0 = 2.0f + 3.0f * float(band), y1 = y0 + 2.0f, x0 = 8.0f, x1 = rights[band];
    const glm::vec3 q[4] = {{x0, y0, 0.0f}, {x1, y0, 0.0f}, {x1, y1, 0.0f}, {x0, y1, 0.0f}};
    for (int k : {0, 1, 2, 0, 2, 3}) corners.push_back(ndc_of(q[k], kW, kH));
  }
  GlBatch b;
  for (const glm::vec3& p : corners) b.clip.push_back(glm::vec4(p, 1.0f));
  b.color = kWhite;
  const Prepared soup = prepare(small_soup(256, 256, 3000, 51), 256, 256);

  for (peer::GlResolve resolve : {peer::GlResolve::kEncoded, peer::GlResolve::kLinear}) {
    const bool encoded = resolve == peer::GlResolve::kEncoded;
    const char* mode =
        encoded ? "encoded (GL_FRAMEBUFFER_SRGB off)" : "linear (GL_FRAMEBUFFER_SRGB on)";
    Result<GlImage> gl = gl_->render_multisampled(kW, kH, kSamples, {b}, resolve, kBlack, true);
    ASSERT_TRUE(gl.ok()) << gl.error().message;
    const std::vector<uint8_t> masks = sample_masks(gl.value().sample_color, size_t(kW) * kH);
    ASSERT_FALSE(masks.empty());
    for (int band = 0; band < 4; ++band) {
      const int k = band + 1;
      const size_t p = size_t(3 + 3 * band) * kW + 40;
      const unsigned v = gl.value().color[4 * p];
      const double encoded_average = 255.0 * k / kSamples;
      const double linear_average = 255.0 * encode_srgb(double(k) / kSamples);
      std::printf(
          "msaa: resolve of llvmpipe, %s: %d of 4 samples white -> %u (average of encoded bytes "
          "%.2f, "
          "encoded linear average %.2f)\n",
          mode, k, v, encoded_average, linear_average);
      EXPECT_EQ(popcount(masks[p]), k);
      EXPECT_LE(std::fabs(v - (encoded ? encoded_average : linear_average)), 1.0)
          << mode << ", " << k << " of 4";
      if (k < kSamples) {
        EXPECT_GT(std::fabs(v - (encoded ? linear_average : encoded_average)), 30.0)
            << mode << ", " << k << " of 4";
      }
    }

    const GlImage image = render_gl(soup, 256, 256, resolve);
    ASSERT_FALSE(image.color.empty());
    double max_encoded_model = 0.0, max_linear_model = 0.0;
    size_t partial = 0;
    for (size_t p = 0; p < size_t(256) * 256; ++p) {
      double encoded_sum = 0.0, linear_sum = 0.0;
      for (int s = 0; s < kSamples; ++s) {
        const uint8_t byte = image.sample_color[(p * kSamples + size_t(s)) * 4];
        encoded_sum += byte;
        linear_sum += decode_srgb(byte);
      }
      const double v = image.color[4 * p];
      partial += encoded_sum > 0.0 && encoded_sum < 255.0 * kSamples ? 1 : 0;
      max_encoded_model = std::max(max_encoded_model, std::fabs(v - encoded_sum / kSamples));
      max_linear_model =
          std::max(max_linear_model, std::fabs(v - 255.0 * encode_srgb(linear_sum / kSamples)));
    }
    std::printf(
        "msaa: resolve of llvmpipe, %s, over %zu partly covered pixels: max |resolve - encoded "
        "average| = "
        "%.2f, max |resolve - encoded linear average| = %.2f\n",
        mode, partial, max_encoded_model, max_linear_model);
    EXPECT_GT(partial, kMinEdgePixels);
    EXPECT_LE(encoded ? max_encoded_model : max_linear_model, 1.0) << mode;
    EXPECT_GT(encoded ? max_linear_model : max_encoded_model, 30.0) << mode;
  }
}

// The GL side on its own: every sample llvmpipe stores is the one the exact
// integer rasterization gives (standard 4x positions in order, top-left
// rule, 1/256 px snapping), and the counts recovered from both its
// resolves are its samples' counts.
TEST_F(MsaaPeerTest, LlvmpipeMatchesExactCoverage) {
  for (const Resolution& r : kResolutions) {
    for (const Soup& soup : scenes(r.width, r.height)) {
      const Prepared scene = prepare(soup, r.width, r.height);
      const GlImage gl = render_gl(scene, r.width, r.height, peer::GlResolve::kEncoded);
      const GlImage gl_linear = render_gl(scene, r.width, r.height, peer::GlResolve::kLinear);
      ASSERT_FALSE(gl.color.empty() || gl_linear.color.empty());
      const size_t pixels = size_t(r.width) * size_t(r.height);
      const std::vector<uint8_t> mask = sample_masks(gl.sample_color, pixels);
      ASSERT_EQ(mask.size(), pixels);
      size_t sample_diff[kSamples] = {}, pixel_diff = 0, resolve_diff = 0, edge = 0;
      std::string examples;
      for (size_t p = 0; p < pixels; ++p) {
        const uint8_t diff = uint8_t(mask[p] ^ scene.exact[p]);
        for (int s = 0; s < kSamples; ++s) sample_diff[s] += (diff >> s) & 1u;
        const int k = count_from_encoded_resolve(gl.color[4 * p]);
        resolve_diff += k != popcount(mask[p]) ? 1 : 0;
        resolve_diff +=
            count_from_linear_resolve(gl_linear.color[4 * p]) != popcount(mask[p]) ? 1 : 0;
        edge += k > 0 && k < kSamples ? 1 : 0;
        if (diff != 0 && pixel_diff++ < 6) {
          examples += "  (x=" + std::to_string(p % size_t(r.width)) +
                      ", y=" + std::to_string(p / size_t(r.width)) + ") llvmpipe " +
                      mask_text(mask[p]) + " exact " + mask_text(scene.exact[p]) + "\n";
        }
      }
      const std::string name =
          scene.name + "/" + std::to_string(r.width) + "x" + std::to_string(r.height);
      std::printf(
          "msaa: llvmpipe vs exact: case=%s triangles=%zu pixels=%zu pixels_differ=%zu "
          "sample_diff=%zu/%zu/%zu/%zu resolve_vs_samples=%zu edge_px=%zu\n",
          name.c_str(), scene.ndc.size() / 3, pixels, pixel_diff, sample_diff[0], sample_diff[1],
          sample_diff[2], sample_diff[3], resolve_diff, edge);
      if (pixel_diff > 0) std::printf("%s", examples.c_str());
      EXPECT_EQ(pixel_diff, 0u) << name << ": llvmpipe's samples differ from the exact coverage";
      EXPECT_EQ(resolve_diff, 0u) << name
                                  << ": a count from llvmpipe's resolves is not its samples' count";
    }
  }
}

// llvmpipe rounds a request for 2 samples up to 4 (llvmpipe-notes.md): the
// peer refuses it rather than compare another count without a word.
TEST_F(MsaaPeerTest, OtherSampleCountsRefused) {
  GlBatch b;
  b.clip = {{-0.5f, -0.5f, 0.0f, 1.0f}, {0.5f, -0.5f, 0.0f, 1.0f}, {0.0f, 0.5f, 0.0f, 1.0f}};
  for (int n : {2, 8}) {
    Result<GlImage> gl = gl_->render_multisampled(32, 32, n, {b}, peer::GlResolve::kEncoded);
    EXPECT_FALSE(gl.ok()) << n << " samples";
    if (!gl.ok()) std::printf("msaa: %d samples: %s\n", n, gl.error().message.c_str());
  }
  Result<GlImage> gl = gl_->render_multisampled(32, 32, kSamples, {b}, peer::GlResolve::kEncoded);
  EXPECT_TRUE(gl.ok()) << gl.error().message;
}

// The check on the reference path, both rasterizers.
TEST_F(MsaaPeerTest, CoverageCountsReferencePath) {
  run_against_catmull(RenderPath::kReference, Rasterizer::kEdge);
  run_against_catmull(RenderPath::kReference, Rasterizer::kScanline);
}

// The same on the fast path (the default): tiled, per-block sample masks.
TEST_F(MsaaPeerTest, CoverageCountsFastPath) {
  run_against_catmull(RenderPath::kFast, Rasterizer::kEdge);
}

}  // namespace
}  // namespace catmull
