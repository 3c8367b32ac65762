// Transparency (issue 5): blend equations, the A-buffer's order
// independence, mesh sorting, the OIT budget's fallback, and what
// transparent surfaces leave alone (depth, AOVs). Scenes are in NDC
// (RenderOptions::ndc, standard depth, LESS): each transparent triangle
// lies at one depth, distinct per triangle, so "back to front" is one
// order for every pixel and a hand-sorted rendering exists.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/io/model.h"
#include "shading/shading.h"

namespace catmull {
namespace {

constexpr int kWidth = 96;
constexpr int kHeight = 80;

RenderOptions base_options() {
  RenderOptions o;
  o.width = kWidth;
  o.height = kHeight;
  o.ndc = true;
  o.depth_mode = DepthMode::kStandard;
  o.shading = Shading::kUnlit;
  o.background = glm::vec4(0.1f, 0.1f, 0.1f, 1.0f);
  o.threads = 1;
  return o;
}

void add_triangle(Mesh& m, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec4 color) {
  const uint32_t base = uint32_t(m.positions.size());
  for (const glm::vec3& p : {a, b, c}) {
    m.positions.push_back(p);
    m.colors.push_back(color);
  }
  m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
}

void add_quad(Mesh& m, float x0, float y0, float x1, float y1, float z, glm::vec4 color) {
  add_triangle(m, {x0, y0, z}, {x1, y0, z}, {x1, y1, z}, color);
  add_triangle(m, {x0, y0, z}, {x1, y1, z}, {x0, y1, z}, color);
}

Mesh opaque_backdrop() {
  Mesh m;
  m.name = "backdrop";
  add_quad(m, -0.9f, -0.9f, 0.9f, 0.9f, 0.95f, glm::vec4(0.2f, 0.4f, 0.6f, 1.0f));
  return m;
}

// `count` transparent triangles at distinct depths: a few large layers and
// many small ones, random colours and alphas (fixed seed).
struct Layer {
  glm::vec3 p[3];
  glm::vec4 color;
};
std::vector<Layer> make_layers(int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.1f, 1.1f), c(0.0f, 1.0f), a(0.15f, 0.85f);
  std::vector<float> depths(static_cast<size_t>(count), 0.0f);
  for (int i = 0; i < count; ++i) depths[size_t(i)] = -0.9f + 1.7f * float(i) / float(count);
  std::shuffle(depths.begin(), depths.end(), rng);
  std::vector<Layer> layers;
  for (int i = 0; i < count; ++i) {
    Layer l;
    const float z = depths[size_t(i)];
    const float scale = i < 6 ? 1.0f : 0.3f;
    const glm::vec2 centre(u(rng), u(rng));
    for (glm::vec3& p : l.p) p = glm::vec3(centre + scale * glm::vec2(u(rng), u(rng)), z);
    l.color = glm::vec4(c(rng), c(rng), c(rng), a(rng));
    layers.push_back(l);
  }
  return layers;
}

Scene scene_of(const std::vector<Layer>& layers, bool one_mesh_per_layer, AlphaMode mode = AlphaMode::kBlend) {
  Scene s;
  s.meshes.push_back(opaque_backdrop());
  Mesh glass;
  glass.name = "glass";
  glass.material.alpha_mode = mode;
  for (const Layer& l : layers) {
    add_triangle(glass, l.p[0], l.p[1], l.p[2], l.color);
    if (one_mesh_per_layer) {
      s.meshes.push_back(glass);
      glass.positions.clear();
      glass.colors.clear();
      glass.indices.clear();
    }
  }
  if (!one_mesh_per_layer) s.meshes.push_back(glass);
  return s;
}

Framebuffer render(const Scene& scene, const RenderOptions& o, RenderStats* stats = nullptr) {
  Renderer r;
  Framebuffer fb;
  auto result = r.render(scene, Camera{}, o, fb);
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  if (stats && result.ok()) *stats = result.value();
  return fb;
}

size_t differing_pixels(const Framebuffer& a, const Framebuffer& b) {
  size_t n = 0;
  if (a.color.size() != b.color.size()) return a.pixel_count();
  for (size_t p = 0; p < a.pixel_count(); ++p) n += std::memcmp(&a.color[4 * p], &b.color[4 * p], 4) != 0;
  return n;
}

// Back to front under standard depth: larger z first.
std::vector<Layer> back_to_front(std::vector<Layer> layers) {
  std::stable_sort(layers.begin(), layers.end(), [](const Layer& a, const Layer& b) { return a.p[0].z > b.p[0].z; });
  return layers;
}

struct Config {
  RenderPath path;
  int msaa;
  int threads;
};
const Config kConfigs[] = {{RenderPath::kReference, 1, 1}, {RenderPath::kFast, 1, 3},
                           {RenderPath::kReference, 4, 2}, {RenderPath::kFast, 4, 3},
                           {RenderPath::kFast, 8, 1}};

std::string name(const Config& c) {
  return std::string(c.path == RenderPath::kFast ? "fast" : "reference") + " msaa " + std::to_string(c.msaa) +
         " threads " + std::to_string(c.threads);
}

TEST(Transparency, OitIgnoresTriangleOrderAndMatchesHandSortedBlending) {
  const std::vector<Layer> layers = make_layers(40, 7);
  const Scene sorted = scene_of(back_to_front(layers), false);
  for (const Config& c : kConfigs) {
    RenderOptions o = base_options();
    o.path = c.path;
    o.msaa = c.msaa;
    o.threads = c.threads;
    // The hand-sorted rendering: blended in submission order, back to front.
    RenderOptions hand = o;
    hand.transparency = Transparency::kUnsorted;
    const Framebuffer want = render(sorted, hand);
    const Framebuffer background_only = render(scene_of({}, false), o);
    ASSERT_GT(differing_pixels(want, background_only), size_t(kWidth * kHeight / 2)) << name(c);
    o.transparency = Transparency::kOit;
    std::vector<Layer> shuffled = layers;
    std::mt19937 rng(11);
    for (int trial = 0; trial < 3; ++trial) {
      std::shuffle(shuffled.begin(), shuffled.end(), rng);
      RenderStats stats;
      const Framebuffer got = render(scene_of(shuffled, trial == 2), o, &stats);
      EXPECT_EQ(differing_pixels(want, got), 0u) << name(c) << ", shuffle " << trial;
      EXPECT_GT(stats.oit_fragments, uint64_t(kWidth * kHeight / 2)) << name(c);
      EXPECT_FALSE(stats.oit_overflow);
    }
    // Submission order matters without the A-buffer: the test can tell.
    RenderOptions unsorted = o;
    unsorted.transparency = Transparency::kUnsorted;
    EXPECT_GT(differing_pixels(want, render(scene_of(shuffled, false), unsorted)), size_t(100)) << name(c);
  }
}

TEST(Transparency, SortedModeOrdersMeshesBackToFront) {
  // Six full layers, one mesh each, submitted in a random order.
  std::vector<Layer> layers = make_layers(6, 3);
  const Framebuffer want = [&] {
    RenderOptions o = base_options();
    o.transparency = Transparency::kUnsorted;
    return render(scene_of(back_to_front(layers), true), o);
  }();
  for (const Config& c : kConfigs) {
    RenderOptions o = base_options();
    o.path = c.path;
    o.msaa = c.msaa;
    o.threads = c.threads;
    o.transparency = Transparency::kSorted;
    RenderOptions hand = o;
    hand.transparency = Transparency::kUnsorted;
    const Framebuffer hand_sorted = render(scene_of(back_to_front(layers), true), hand);
    if (c.msaa == 1) {
      EXPECT_EQ(differing_pixels(want, hand_sorted), 0u) << name(c);
    }
    std::mt19937 rng(5);
    std::shuffle(layers.begin(), layers.end(), rng);
    EXPECT_EQ(differing_pixels(hand_sorted, render(scene_of(layers, true), o)), 0u) << name(c);
  }
}

TEST(Transparency, BlendEquations) {
  // One full-screen layer of colour c, alpha 0.25, over the opaque backdrop.
  const glm::vec4 c(0.9f, 0.5f, 0.1f, 0.25f);
  Scene scene;
  scene.meshes.push_back(opaque_backdrop());
  Mesh glass;
  glass.material.alpha_mode = AlphaMode::kBlend;
  add_quad(glass, -1.0f, -1.0f, 1.0f, 1.0f, 0.0f, c);
  scene.meshes.push_back(glass);
  const glm::vec3 bg(0.2f, 0.4f, 0.6f);
  for (BlendMode mode : {BlendMode::kAlpha, BlendMode::kAdditive, BlendMode::kPremultiplied}) {
    scene.meshes[1].material.blend = mode;
    for (const Config& cfg : kConfigs) {
      RenderOptions o = base_options();
      o.path = cfg.path;
      o.msaa = cfg.msaa;
      o.threads = cfg.threads;
      const Framebuffer fb = render(scene, o);
      const size_t p = size_t(kHeight / 2) * kWidth + kWidth / 2;
      for (int k = 0; k < 3; ++k) {
        // The target holds sRGB8: the backdrop and the source are decoded
        // from their 8-bit values, as the blender sees them.
        const float d = detail::decode_srgb8(detail::encode_srgb8(bg[k]));
        const float s = detail::decode_srgb8(detail::encode_srgb8(c[k]));
        float want = 0.0f;
        switch (mode) {
          case BlendMode::kAlpha: want = s * c.a + d * (1.0f - c.a); break;
          case BlendMode::kAdditive: want = s * c.a + d; break;
          case BlendMode::kPremultiplied: want = s + d * (1.0f - c.a); break;
        }
        EXPECT_EQ(int(fb.color[4 * p + size_t(k)]), int(detail::encode_srgb8(want)))
            << "mode " << int(mode) << " channel " << k << " " << name(cfg);
      }
      EXPECT_EQ(int(fb.color[4 * p + 3]), 255);
    }
  }
  // Over a transparent background alpha composes as "over": 0.25 of 0.
  RenderOptions o = base_options();
  o.background = glm::vec4(0.0f);
  Scene alone;
  alone.meshes.push_back(glass);
  const Framebuffer fb = render(alone, o);
  const size_t p = size_t(kHeight / 2) * kWidth + kWidth / 2;
  EXPECT_EQ(int(fb.color[4 * p + 3]), int(detail::encode_unorm8(0.25f)));
  EXPECT_EQ(int(fb.color[4 * p + 0]), int(detail::encode_srgb8(detail::decode_srgb8(detail::encode_srgb8(c.r)))));
}

TEST(Transparency, WritesNoDepthNorAovsAndHidesBehindOpaque) {
  // The backdrop (z 0.95) behind a transparent layer (z 0) and an opaque
  // quad (z 0.5) in front of the backdrop, behind the layer; a second
  // transparent layer behind the opaque quad (z 0.7) must not show there.
  for (const Config& c : kConfigs) {
    Scene scene;
    scene.meshes.push_back(opaque_backdrop());
    Mesh front_glass, hidden_glass, opaque;
    front_glass.material.alpha_mode = AlphaMode::kBlend;
    hidden_glass.material.alpha_mode = AlphaMode::kBlend;
    add_quad(front_glass, -0.5f, -0.5f, 0.5f, 0.5f, 0.0f, glm::vec4(1.0f, 0.0f, 0.0f, 0.5f));
    add_quad(hidden_glass, -0.3f, -0.3f, 0.3f, 0.3f, 0.7f, glm::vec4(0.0f, 1.0f, 0.0f, 0.5f));
    add_quad(opaque, -0.4f, -0.4f, 0.4f, 0.4f, 0.5f, glm::vec4(0.0f, 0.0f, 1.0f, 1.0f));
    scene.meshes.push_back(front_glass);
    scene.meshes.push_back(hidden_glass);
    scene.meshes.push_back(opaque);
    RenderOptions o = base_options();
    o.path = c.path;
    o.msaa = c.msaa;
    o.threads = c.threads;
    o.aovs = kAovAll;
    const Framebuffer fb = render(scene, o);
    // Without the glass (collapsed to points, so that triangle ids stay):
    // the opaque surfaces' own AOVs.
    Scene opaque_only = scene;
    for (int m : {1, 2}) {
      for (glm::vec3& p : opaque_only.meshes[size_t(m)].positions) p = glm::vec3(0.0f);
    }
    const Framebuffer want = render(opaque_only, o);
    EXPECT_EQ(fb.id, want.id) << name(c);
    EXPECT_EQ(fb.depth, want.depth) << name(c);
    EXPECT_EQ(fb.zbuffer, want.zbuffer) << name(c);
    EXPECT_EQ(fb.bary, want.bary) << name(c);
    EXPECT_EQ(fb.normal, want.normal) << name(c);
    // Overdraw counts every triangle covering the centre: 4 layers at the middle.
    const size_t mid = size_t(kHeight / 2) * kWidth + kWidth / 2;
    EXPECT_EQ(fb.overdraw[mid], 4u) << name(c);
    // The hidden green layer changes nothing: the middle is the front glass over blue.
    Scene no_hidden = scene;
    no_hidden.meshes[2] = Mesh{};
    const Framebuffer without = render(no_hidden, o);
    EXPECT_EQ(0, std::memcmp(&fb.color[4 * mid], &without.color[4 * mid], 4)) << name(c);
    EXPECT_GT(int(fb.color[4 * mid]), int(fb.color[4 * mid + 1])) << "the red glass shows, " << name(c);
  }
}

TEST(Transparency, OitOverBudgetFallsBackToSorted) {
  const std::vector<Layer> layers = make_layers(30, 21);
  std::vector<Layer> per_mesh = layers;
  const Scene scene = scene_of(per_mesh, true);
  for (const Config& c : kConfigs) {
    RenderOptions o = base_options();
    o.path = c.path;
    o.msaa = c.msaa;
    o.threads = c.threads;
    o.oit_budget_bytes = 1000 * 32;  // about 1000 fragments: far too few
    RenderStats stats;
    const Framebuffer got = render(scene, o, &stats);
    EXPECT_TRUE(stats.oit_overflow) << name(c);
    EXPECT_GT(stats.oit_fragments, uint64_t(1000)) << name(c);
    RenderOptions sorted = o;
    sorted.transparency = Transparency::kSorted;
    RenderStats sorted_stats;
    EXPECT_EQ(differing_pixels(render(scene, sorted, &sorted_stats), got), 0u) << name(c);
    EXPECT_EQ(sorted_stats.oit_fragments, 0u);
    EXPECT_FALSE(sorted_stats.oit_overflow);
    // Within budget it does not fall back.
    o.oit_budget_bytes = size_t(64) << 20;
    render(scene, o, &stats);
    EXPECT_FALSE(stats.oit_overflow) << name(c);
  }
}

TEST(Transparency, BlendOptionMakesEveryMeshTransparent) {
  // Alpha 1 everywhere under OIT: the nearest surface wins as if opaque.
  const std::vector<Layer> layers = make_layers(20, 9);
  std::vector<Layer> opaque_layers = layers;
  for (Layer& l : opaque_layers) l.color.a = 1.0f;
  const Scene scene = scene_of(opaque_layers, false, AlphaMode::kOpaque);
  RenderOptions o = base_options();
  const Framebuffer opaque = render(scene, o);
  o.blend = BlendMode::kAlpha;
  RenderStats stats;
  const Framebuffer blended = render(scene, o, &stats);
  EXPECT_EQ(differing_pixels(opaque, blended), 0u);
  EXPECT_GT(stats.oit_fragments, 0u);
  // Additive: brighter than the opaque render wherever two layers overlap.
  o.blend = BlendMode::kAdditive;
  const Framebuffer added = render(scene, o);
  size_t brighter = 0;
  for (size_t p = 0; p < added.pixel_count(); ++p) brighter += added.color[4 * p] > opaque.color[4 * p];
  EXPECT_GT(brighter, size_t(kWidth * kHeight / 4));
}

TEST(Transparency, ImportedBlendMaterialIsBlended) {
  // A glTF alphaMode BLEND material, as assimp imports it: an OBJ whose
  // material has dissolve d < 1 (glTF BLEND comes through the same
  // AlphaMode). A red quad at half opacity over nothing: half the background.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "catmull_transparency_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "glass.mtl") << "newmtl glass\nKd 1 0 0\nd 0.5\n";
  std::ofstream(dir / "glass.obj") << "mtllib glass.mtl\nv -2 -2 0\nv 2 -2 0\nv 2 2 0\nv -2 2 0\n"
                                      "usemtl glass\nf 1 2 3 4\n";
  auto imported = io::load_model((dir / "glass.obj").string());
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  Scene& scene = imported.value().scene;
  ASSERT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.meshes[0].material.alpha_mode, AlphaMode::kBlend);
  RenderOptions o = base_options();
  o.background = glm::vec4(0.0f, 0.0f, 1.0f, 1.0f);
  const Framebuffer fb = render(scene, o);
  const size_t p = size_t(kHeight / 2) * kWidth + kWidth / 2;
  // Linear (0.5, 0, 0.5) whatever the shading's exact base: red and blue both show.
  EXPECT_GT(int(fb.color[4 * p]), 100);
  EXPECT_GT(int(fb.color[4 * p + 2]), 100);
  EXPECT_EQ(int(fb.color[4 * p + 1]), 0);
  std::filesystem::remove_all(dir);
}

TEST(Transparency, SecondFrameReusesTheLists) {
  // Same renderer, same scene, twice: the same image (lists reset per frame).
  const Scene scene = scene_of(make_layers(25, 4), false);
  RenderOptions o = base_options();
  o.msaa = 4;
  Renderer r;
  Framebuffer a, b;
  ASSERT_TRUE(r.render(scene, Camera{}, o, a).ok());
  ASSERT_TRUE(r.render(scene, Camera{}, o, b).ok());
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.sample_color, b.sample_color);
}

}  // namespace
}  // namespace catmull
