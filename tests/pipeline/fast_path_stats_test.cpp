// The fast path's savings in RenderStats: hierarchical Z rejects the parts
// of screen-filling layers drawn front to back (and nothing drawn back to
// front, nothing with the overdraw AOV, nothing on the reference path), and
// setup on demand builds triangles only where a sample passes the depth
// test, and deferred shading shades a pixel once, by its last writer (also
// past a full list of owners); the image is the same either way.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "catmull/renderer.h"
#include "catmull/texture.h"
#include "pipeline/tiled_path.h"

namespace catmull {
namespace {

// `layers` quads over the whole view, in NDC (w = 1), nearest first when
// `front_to_back`, each a colour of its own.
Scene layers(int count, bool front_to_back) {
  Scene scene;
  Mesh mesh;
  for (int i = 0; i < count; ++i) {
    const int layer = front_to_back ? i : count - 1 - i;
    const float z = -0.9f + 1.6f * float(layer) / float(count);
    const uint32_t base = uint32_t(mesh.positions.size());
    for (glm::vec2 c : {glm::vec2(-1.2f, -1.2f), glm::vec2(1.2f, -1.2f), glm::vec2(1.2f, 1.2f), glm::vec2(-1.2f, 1.2f)}) {
      mesh.positions.emplace_back(c.x, c.y, z);
      mesh.normals.emplace_back(0.0f, 0.0f, -1.0f);
      mesh.colors.emplace_back(float(layer % 3) * 0.4f, float(layer % 5) * 0.2f, 0.5f, 1.0f);
    }
    for (uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(base + k);
  }
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

struct Rendered {
  RenderStats stats;
  TargetVector<uint8_t> color;
};

// render()'s image, and its tiles on the fast path.
constexpr int kWidth = 200, kHeight = 150;
constexpr uint32_t kTiles = uint32_t((kWidth + detail::kTileSize - 1) / detail::kTileSize) *
                            uint32_t((kHeight + detail::kTileSize - 1) / detail::kTileSize);

Rendered render(const Scene& scene, Shading shading, RenderPath path, uint32_t aovs = kAovNone,
                bool count_hidden = true) {
  RenderOptions o;
  o.count_hidden_fragments = count_hidden;
  o.width = kWidth;
  o.height = kHeight;
  o.ndc = true;
  o.shading = shading;
  o.path = path;
  o.aovs = aovs;
  o.threads = 2;
  Renderer renderer;
  Framebuffer fb;
  const auto r = renderer.render(scene, Camera{}, o, fb);
  EXPECT_TRUE(r.ok());
  return {r ? r.value() : RenderStats{}, fb.color};
}

TEST(FastPathStats, HierarchicalZRejectsHiddenLayers) {
  const Scene front = layers(12, true), back = layers(12, false);
  const Rendered f = render(front, Shading::kUnlit, RenderPath::kFast);
  // 11 hidden layers, 2 triangles each, over kTiles tiles.
  EXPECT_GT(f.stats.hiz_tiles_rejected, 0u);
  EXPECT_LE(f.stats.hiz_tiles_rejected, 11u * 2u * kTiles);
  // Drawn back to front, every layer is in front of what is there.
  const Rendered b = render(back, Shading::kUnlit, RenderPath::kFast);
  EXPECT_EQ(b.stats.hiz_tiles_rejected, 0u);
  EXPECT_EQ(b.stats.hiz_blocks_rejected, 0u);
  // Each sample's last writer is the nearest layer either way.
  EXPECT_EQ(f.color, b.color);
  // The overdraw AOV counts every covered sample: no rejection.
  const Rendered o = render(front, Shading::kUnlit, RenderPath::kFast, kAovOverdraw);
  EXPECT_EQ(o.stats.hiz_tiles_rejected + o.stats.hiz_blocks_rejected, 0u);
  EXPECT_EQ(o.stats.fragments, f.stats.fragments);
  const Rendered r = render(front, Shading::kUnlit, RenderPath::kReference);
  EXPECT_EQ(r.stats.hiz_tiles_rejected + r.stats.hiz_blocks_rejected + r.stats.setups_on_demand, 0u);
  EXPECT_EQ(r.color, f.color);
  EXPECT_EQ(r.stats.fragments, f.stats.fragments);
  EXPECT_EQ(r.stats.fragments_shaded, f.stats.fragments_shaded);
  // Not asked to count hidden samples (the default), the fast path leaves
  // out those of the parts hierarchical Z rejected whole, and nothing else.
  const Rendered q = render(front, Shading::kUnlit, RenderPath::kFast, kAovNone, false);
  EXPECT_EQ(q.color, f.color);
  EXPECT_EQ(q.stats.hiz_tiles_rejected, f.stats.hiz_tiles_rejected);
  EXPECT_EQ(q.stats.fragments_shaded, f.stats.fragments_shaded);
  EXPECT_LT(q.stats.fragments, f.stats.fragments);
  EXPECT_GE(q.stats.fragments, q.stats.fragments_shaded);
  // The reference path has no hierarchical Z: it counts every sample.
  const Rendered rq = render(front, Shading::kUnlit, RenderPath::kReference, kAovNone, false);
  EXPECT_EQ(rq.stats.fragments, r.stats.fragments);
}

TEST(FastPathStats, SetupOnDemandBuildsOnlyWhatPassesTheDepthTest) {
  const Scene front = layers(12, true), back = layers(12, false);
  // With the eye-depth AOV (which reads the triangle at every passing
  // sample, so shading is not deferred): front to back only the nearest
  // layer's 2 triangles pass, in at most the kTiles tiles each reaches; back
  // to front every layer does.
  const Rendered f = render(front, Shading::kBlinn, RenderPath::kFast, kAovDepth);
  const Rendered b = render(back, Shading::kBlinn, RenderPath::kFast, kAovDepth);
  EXPECT_GT(f.stats.setups_on_demand, 0u);
  EXPECT_LE(f.stats.setups_on_demand, 2u * kTiles);
  EXPECT_GT(b.stats.setups_on_demand, 11u * f.stats.setups_on_demand / 2u);
  EXPECT_EQ(f.stats.shading_skipped + b.stats.shading_skipped, 0u);
  EXPECT_EQ(f.color, b.color);
  // Visibility from the records alone (ids; the eye-depth AOV of --ndc
  // needs the full triangle) sets nothing up.
  const Rendered v = render(front, Shading::kNone, RenderPath::kFast, kAovId);
  EXPECT_EQ(v.stats.setups_on_demand, 0u);
  const Rendered r = render(front, Shading::kBlinn, RenderPath::kReference);
  EXPECT_EQ(r.color, f.color);
}

TEST(FastPathStats, DeferredShadingShadesEachPixelOnceByItsLastWriter) {
  const Scene front = layers(12, true), back = layers(12, false);
  const Rendered f = render(front, Shading::kBlinn, RenderPath::kFast);
  const Rendered b = render(back, Shading::kBlinn, RenderPath::kFast);
  const Rendered r = render(back, Shading::kBlinn, RenderPath::kReference);
  // Back to front every layer passes the depth test and is covered again,
  // but the nearest: only it is set up and shaded, as front to back.
  EXPECT_EQ(f.stats.shading_skipped, 0u);
  EXPECT_EQ(b.stats.fragments_shaded, r.stats.fragments_shaded);
  EXPECT_EQ(b.stats.shading_skipped, b.stats.fragments_shaded - f.stats.fragments_shaded);
  EXPECT_GT(b.stats.shading_skipped, 10u * f.stats.fragments_shaded);
  EXPECT_EQ(b.stats.shader_invocations, f.stats.shader_invocations);
  EXPECT_EQ(b.stats.shader_invocations + b.stats.shading_skipped, r.stats.shader_invocations);
  EXPECT_EQ(b.stats.setups_on_demand, f.stats.setups_on_demand);
  EXPECT_EQ(b.color, r.color);
  EXPECT_EQ(f.color, r.color);
  // The reference path, and the fast path with an AOV that reads the
  // triangle per sample, shade every passing sample.
  EXPECT_EQ(r.stats.shading_skipped, 0u);
  EXPECT_EQ(render(back, Shading::kBlinn, RenderPath::kFast, kAovNormal).stats.shading_skipped, 0u);
}

// The same with a base-colour texture on the layers (a checkerboard of
// 16 x 16 texels, four periods across the view: magnified) and an
// untextured quad nearest of all over the middle, drawn last: the textured
// owners are shaded at the tile's end through the textured list, beside
// the untextured ones, and only the pixels they still own.
TEST(FastPathStats, DeferredShadingOfTexturedSurfaces) {
  auto textured = [](bool front_to_back) {
    Scene scene = layers(12, front_to_back);
    std::vector<uint8_t> rgba(16 * 16 * 4);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        uint8_t* t = &rgba[size_t(y * 16 + x) * 4];
        t[0] = (x / 4 + y / 4) % 2 ? 230 : 40;
        t[1] = uint8_t(16 * x);
        t[2] = uint8_t(16 * y);
        t[3] = 255;
      }
    scene.textures.push_back(make_texture(16, 16, rgba.data(), ColorSpace::kSrgb));
    Mesh& m = scene.meshes[0];
    for (const glm::vec3& p : m.positions) m.uvs.emplace_back(2.0f * p.x + 0.25f, 2.0f * p.y);
    m.material.base_color_texture.texture = 0;
    Mesh quad;
    for (glm::vec2 c : {glm::vec2(-0.5f, -0.4f), glm::vec2(0.5f, -0.4f), glm::vec2(0.5f, 0.4f), glm::vec2(-0.5f, 0.4f)}) {
      quad.positions.emplace_back(c.x, c.y, -0.95f);
      quad.normals.emplace_back(0.0f, 0.0f, -1.0f);
      quad.colors.emplace_back(0.9f, 0.3f, 0.1f, 1.0f);
    }
    quad.indices = {0, 1, 2, 0, 2, 3};
    scene.meshes.push_back(std::move(quad));
    return scene;
  };
  const Scene front = textured(true), back = textured(false);
  const Rendered f = render(front, Shading::kBlinn, RenderPath::kFast);
  const Rendered b = render(back, Shading::kBlinn, RenderPath::kFast);
  const Rendered r = render(back, Shading::kBlinn, RenderPath::kReference);
  EXPECT_EQ(b.color, r.color);
  EXPECT_EQ(f.color, r.color);
  // Each pixel shaded once, by its last writer, in either order: the
  // 11 layers behind, and the nearest one under the quad, never.
  constexpr uint64_t kPixels = uint64_t(kWidth) * kHeight;
  EXPECT_EQ(f.stats.shader_invocations, kPixels);
  EXPECT_EQ(b.stats.shader_invocations, kPixels);
  EXPECT_GT(f.stats.shading_skipped, 0u);
  EXPECT_GT(b.stats.shading_skipped, 10u * kPixels);
  EXPECT_EQ(b.stats.shader_invocations + b.stats.shading_skipped, r.stats.shader_invocations);
  // With the normal AOV nothing is deferred; the colour is the same.
  const Rendered n = render(back, Shading::kBlinn, RenderPath::kFast, kAovNormal);
  EXPECT_EQ(n.stats.shading_skipped, 0u);
  EXPECT_EQ(n.color, r.color);
  // Unlit, the textured layers' colour is the texture's alone.
  EXPECT_EQ(render(back, Shading::kUnlit, RenderPath::kFast).color, render(back, Shading::kUnlit, RenderPath::kReference).color);
}

// More owners than a tile's deferred list holds (kMaxDeferredOwners, one a
// pixel): three layers of one-pixel quads drawn back to front, every
// triangle owning its pixel until the next layer takes it, three owners a
// pixel. The list is shaded and emptied when it is full, at a layer's end
// in a whole tile and in the middle of a layer in a narrower one: the
// image is the reference path's all the same, and every pixel is shaded
// once a list.
// DeferredShadingPastAFullOwnerList's shader invocations: per tile of p
// pixels, its 3p owners come pixel by pixel, layer after layer; the owner
// that finds the list full has the listed owners' pixels shaded first (as
// many as there are listed owners, at most p), and the tile's end shades
// the rest.
uint64_t invocations_past_full_list(int w, int h) {
  uint64_t total = 0;
  for (int ty = 0; ty < h; ty += detail::kTileSize) {
    for (int tx = 0; tx < w; tx += detail::kTileSize) {
      const uint64_t p = uint64_t(std::min(detail::kTileSize, w - tx)) * uint64_t(std::min(detail::kTileSize, h - ty));
      uint64_t listed = 0;
      for (uint64_t owner = 0; owner < 3 * p; ++owner) {
        if (listed == uint64_t(detail::kMaxDeferredOwners)) {
          total += std::min(listed, p);
          listed = 0;
        }
        ++listed;
      }
      total += std::min(listed, p);
    }
  }
  return total;
}

TEST(FastPathStats, DeferredShadingPastAFullOwnerList) {
  Scene scene;
  Mesh mesh;
  constexpr int kW = kWidth, kH = kHeight;
  for (int layer = 0; layer < 3; ++layer) {
    const float z = 0.5f - 0.3f * float(layer);  // nearer each layer
    for (int j = 0; j < kH; ++j) {
      for (int i = 0; i < kW; ++i) {
        const float x0 = -1.0f + 2.0f * float(i) / kW, x1 = -1.0f + 2.0f * float(i + 1) / kW;
        const float y0 = -1.0f + 2.0f * float(j) / kH, y1 = -1.0f + 2.0f * float(j + 1) / kH;
        const uint32_t base = uint32_t(mesh.positions.size());
        for (glm::vec2 c : {glm::vec2(x0, y0), glm::vec2(x1, y0), glm::vec2(x1, y1), glm::vec2(x0, y1)}) {
          mesh.positions.emplace_back(c.x, c.y, z);
          mesh.normals.emplace_back(0.0f, 0.0f, -1.0f);
          mesh.colors.emplace_back(float((i + layer) % 7) / 7.0f, float((j + 2 * layer) % 5) / 5.0f, 0.3f, 1.0f);
        }
        for (uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(base + k);
      }
    }
  }
  // Some list fills up (else every pixel would be shaded once).
  ASSERT_GT(invocations_past_full_list(kW, kH), uint64_t(kW * kH));
  // The same quads with a base-colour texture, as a scene of their own:
  // textured owners, resolved each time the owner list is full (the
  // textured list flushed inside the resolve, the owners set up on demand
  // in their ring of built triangles), shade as many samples.
  Mesh textured = mesh;
  for (const glm::vec3& p : textured.positions) textured.uvs.emplace_back(3.0f * p.x, 2.0f * p.y + 0.5f);
  textured.material.base_color_texture.texture = 0;
  std::vector<uint8_t> rgba(8 * 8 * 4);
  for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = uint8_t(i % 4 == 3 ? 255 : (i * 37) % 251);
  Scene textured_scene;
  textured_scene.textures.push_back(make_texture(8, 8, rgba.data(), ColorSpace::kSrgb));
  textured_scene.meshes.push_back(std::move(textured));
  scene.meshes.push_back(std::move(mesh));
  {
    const Rendered tf = render(textured_scene, Shading::kBlinn, RenderPath::kFast);
    const Rendered tr = render(textured_scene, Shading::kBlinn, RenderPath::kReference);
    EXPECT_EQ(tf.color, tr.color);
    EXPECT_EQ(tf.stats.shader_invocations, invocations_past_full_list(kW, kH));
    EXPECT_EQ(tf.stats.shader_invocations + tf.stats.shading_skipped, tr.stats.shader_invocations);
  }
  const Rendered f = render(scene, Shading::kBlinn, RenderPath::kFast);
  const Rendered r = render(scene, Shading::kBlinn, RenderPath::kReference);
  EXPECT_EQ(f.color, r.color);
  EXPECT_EQ(f.stats.fragments_shaded, r.stats.fragments_shaded);
  EXPECT_EQ(f.stats.fragments_shaded, uint64_t(3 * kW * kH));
  // A pixel is shaded once by each list that ended while it was owned
  // (more than once only where a full list was shaded): in a whole tile
  // once a layer (a layer's owners fill the list, shaded when the next
  // layer's first owner comes); in a narrower one, once a list, the list
  // full partway through a layer; in a tile of fewer than a third of the
  // list's pixels once (invocations_past_full_list counts it all).
  EXPECT_EQ(f.stats.shader_invocations, invocations_past_full_list(kW, kH));
  EXPECT_EQ(f.stats.shader_invocations + f.stats.shading_skipped, r.stats.shader_invocations);
}

}  // namespace
}  // namespace catmull
