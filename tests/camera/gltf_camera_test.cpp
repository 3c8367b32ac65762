// Camera equivalence to the pixel, the glTF leg: the perspective camera of
// assimp-testmodels' glTF2/cameras/Cameras.gltf (a node at (0.5, 0.5, 3)
// looking down -Z, yfov 0.7 rad, znear 0.01, zfar 100), the same camera typed
// as a look-at camera, and the same camera as OpenCV K and [R|t] render the
// same triangle ids and depth on every pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "catmull/catmull.h"
#include "catmull/io/model.h"

namespace catmull {
namespace {

constexpr const char* kCamerasModel = "/usr/share/assimp/models/glTF2/cameras/Cameras.gltf";
constexpr int kW = 240, kH = 240;  // glTF aspectRatio 1.0

Framebuffer render(const Scene& scene, const Camera& camera, DepthMode mode) {
  RenderOptions o;
  o.width = kW;
  o.height = kH;
  o.depth_mode = mode;
  o.shading = Shading::kUnlit;
  o.aovs = kAovId | kAovDepth;
  Renderer r;
  Framebuffer fb;
  auto stats = r.render(scene, camera, o, fb);
  EXPECT_TRUE(stats.ok()) << (stats.ok() ? "" : stats.error().message);
  return fb;
}

TEST(GltfCamera, MatchesLookAtAndOpenCvToThePixel) {
  if (!std::filesystem::exists(kCamerasModel)) GTEST_SKIP() << "assimp-testmodels not installed";
  auto imported = io::load_model(kCamerasModel);
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  const Scene& scene = imported.value().scene;
  ASSERT_GE(scene.cameras.size(), 1u);
  const Camera& gltf = scene.cameras[0];

  Camera look;
  look.position = glm::vec3(0.5f, 0.5f, 3.0f);
  look.focal_point = glm::vec3(0.5f, 0.5f, 2.0f);
  look.view_up = glm::vec3(0.0f, 1.0f, 0.0f);
  look.view_angle_deg = float(0.7 * 180.0 / M_PI);
  look.near = 0.01f;
  look.far = 100.0f;

  Camera cv;
  const double fy = (kH / 2.0) / std::tan(0.35);
  cv.intrinsics = glm::vec4(float(fy), float(fy), kW / 2.0f - 0.5f, kH / 2.0f - 0.5f);
  set_opencv_pose(cv, opencv_pose(look));
  cv.near = look.near;
  cv.far = look.far;
  ASSERT_STREQ(camera_problem(cv), "");

  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    const Framebuffer a = render(scene, gltf, mode);
    const Framebuffer b = render(scene, look, mode);
    const Framebuffer c = render(scene, cv, mode);
    size_t covered = 0, id_ab = 0, id_ac = 0, depth_ab = 0, depth_ac = 0;
    for (size_t i = 0; i < a.pixel_count(); ++i) {
      covered += a.id[i] != kNoTriangle;
      id_ab += a.id[i] != b.id[i];
      id_ac += a.id[i] != c.id[i];
      depth_ab += a.depth[i] != b.depth[i];
      // The OpenCV form builds the same matrices up to float rounding, so
      // depth may differ in the last bits: compare it to 1e-6 relative.
      depth_ac += std::fabs(a.depth[i] - c.depth[i]) > 1e-6f * std::fabs(a.depth[i]);
    }
    EXPECT_GT(covered, size_t(kW * kH / 20)) << "the square should fill part of the view";
    EXPECT_EQ(id_ab, 0u);
    EXPECT_EQ(depth_ab, 0u);
    EXPECT_EQ(id_ac, 0u);
    EXPECT_EQ(depth_ac, 0u);
  }
}

}  // namespace
}  // namespace catmull
