// validate(scene) and Renderer::render on indices out of range: the error
// names the mesh, the index, its triangle and the vertex count, whether the
// mesh is small or large enough that render checks its indices on several
// threads, and wherever the bad index lies in it; nothing is rendered.
#include <gtest/gtest.h>

#include <string>

#include "catmull/renderer.h"

namespace catmull {
namespace {

// A soup of `triangles` triangles (as many indices as positions), all
// visible; index `bad` (if any) set to `value`.
Scene soup(size_t triangles, size_t bad = SIZE_MAX, uint32_t value = 0) {
  Mesh mesh;
  mesh.name = "soup";
  for (size_t t = 0; t < triangles; ++t) {
    const float x = float(t % 64) / 32.0f - 1.0f, y = float(t / 64 % 64) / 32.0f - 1.0f;
    mesh.positions.insert(mesh.positions.end(), {{x, y, 0.0f}, {x + 0.02f, y, 0.0f}, {x, y + 0.02f, 0.0f}});
    for (uint32_t k = 0; k < 3; ++k) mesh.indices.push_back(uint32_t(3 * t + k));
  }
  if (bad != SIZE_MAX) mesh.indices[bad] = value;
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

RenderOptions options(int threads) {
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.ndc = true;
  o.threads = threads;
  return o;
}

TEST(ValidateScene, IndexOutOfRangeIsNamed) {
  const Scene small = soup(2, 4, 7);
  const Result<void> v = validate(small);
  ASSERT_FALSE(v);
  EXPECT_EQ(v.error().message, "mesh 0 (soup): index 7 of triangle 1 is out of range (6 vertices)");
  Renderer renderer;
  Framebuffer fb;
  const Result<RenderStats> r = renderer.render(small, Camera{}, options(2), fb);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, v.error().message);
}

TEST(ValidateScene, LargeMeshesAreCheckedOnEveryThread) {
  // Over 2^20 indices: render splits the check over its threads. The bad
  // index in the first, a middle and the last part.
  const size_t triangles = 400000, n = 3 * triangles;
  Renderer renderer;
  Framebuffer fb;
  for (const size_t bad : {size_t(5), n / 2 + 1, n - 1}) {
    const Scene scene = soup(triangles, bad, uint32_t(n));
    const std::string want = "mesh 0 (soup): index " + std::to_string(n) + " of triangle " +
                             std::to_string(bad / 3) + " is out of range (" + std::to_string(n) + " vertices)";
    const Result<void> v = validate(scene);
    ASSERT_FALSE(v) << bad;
    EXPECT_EQ(v.error().message, want);
    for (const int threads : {1, 2, 3}) {
      const Result<RenderStats> r = renderer.render(scene, Camera{}, options(threads), fb);
      ASSERT_FALSE(r) << bad << " threads " << threads;
      EXPECT_EQ(r.error().message, want) << threads;
    }
  }
  const Scene good = soup(triangles);
  EXPECT_TRUE(validate(good));
  const Result<RenderStats> r = renderer.render(good, Camera{}, options(2), fb);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r.value().triangles_in, triangles);
}

}  // namespace
}  // namespace catmull
