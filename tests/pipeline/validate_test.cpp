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

TEST(ValidateScene, ManyMeshesAreCheckedAsOneRangeInMeshOrder) {
  // Many small meshes over 2^16 indices in all: render splits their index
  // ranges over its threads (a part boundary falls inside a mesh); the
  // error is still the first one in mesh order, an attribute count before
  // a later mesh's index.
  auto scene_of = [](size_t bad_mesh, size_t bad_index, size_t short_normals_mesh) {
    Scene scene;
    for (size_t m = 0; m < 7; ++m) {
      Scene one = soup(4000 + 331 * m, m == bad_mesh ? bad_index : SIZE_MAX, 999999);
      one.meshes[0].name = "part" + std::to_string(m);
      if (m == short_normals_mesh) one.meshes[0].normals.assign(5, glm::vec3(0.0f, 0.0f, 1.0f));
      scene.meshes.push_back(std::move(one.meshes[0]));
    }
    return scene;
  };
  Renderer renderer;
  Framebuffer fb;
  for (const size_t bad_mesh : {size_t(0), size_t(3), size_t(6)}) {
    for (const size_t bad_index : {size_t(2), size_t(6001)}) {
      const Scene scene = scene_of(bad_mesh, bad_index, SIZE_MAX);
      const size_t vertices = 3 * (4000 + 331 * bad_mesh);
      const std::string want = "mesh " + std::to_string(bad_mesh) + " (part" + std::to_string(bad_mesh) +
                               "): index 999999 of triangle " + std::to_string(bad_index / 3) +
                               " is out of range (" + std::to_string(vertices) + " vertices)";
      const Result<void> v = validate(scene);
      ASSERT_FALSE(v);
      EXPECT_EQ(v.error().message, want);
      for (const int threads : {1, 2, 3}) {
        const Result<RenderStats> r = renderer.render(scene, Camera{}, options(threads), fb);
        ASSERT_FALSE(r) << threads;
        EXPECT_EQ(r.error().message, want) << threads;
      }
    }
  }
  // Mesh 2's normals are reported before mesh 5's index, and mesh 5's
  // index before mesh 6's normals.
  for (const int threads : {1, 2}) {
    const Result<RenderStats> early = renderer.render(scene_of(5, 10, 2), Camera{}, options(threads), fb);
    ASSERT_FALSE(early);
    EXPECT_EQ(early.error().message.rfind("mesh 2 (part2): 5 normals for", 0), 0u) << early.error().message;
    const Result<RenderStats> late = renderer.render(scene_of(5, 10, 6), Camera{}, options(threads), fb);
    ASSERT_FALSE(late);
    EXPECT_EQ(late.error().message.rfind("mesh 5 (part5): index 999999 of triangle 3", 0), 0u)
        << late.error().message;
  }
  EXPECT_TRUE(renderer.render(scene_of(SIZE_MAX, 0, SIZE_MAX), Camera{}, options(2), fb));
}

}  // namespace
}  // namespace catmull
