// Cameras (docs/cameras.md): OpenCV intrinsics and extrinsics against the
// equivalent look-at camera (same matrices, same image to the pixel) and
// against OpenCV's own pinhole formula (tiny triangles found at the pixel
// the formula names), orthographic depth and ids in both depth modes,
// azimuth and elevation in VTK's sense, camera_problem, the camera sidecar
// (round trip and unprojection of the depth AOV), and the CLI flags.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "catmull/catmull.h"
#include "support/cli_run.h"
#include "support/npy_read.h"

namespace catmull {
namespace {

namespace fs = std::filesystem;

constexpr DepthMode kModes[] = {DepthMode::kReversed, DepthMode::kStandard};

const char* name_of(DepthMode m) { return m == DepthMode::kReversed ? "reversed" : "standard"; }

Framebuffer render(const Scene& scene, const Camera& camera, int width, int height, DepthMode mode,
                   Rasterizer rasterizer = Rasterizer::kEdge) {
  RenderOptions options;
  options.width = width;
  options.height = height;
  options.depth_mode = mode;
  options.rasterizer = rasterizer;
  options.shading = Shading::kUnlit;
  options.aovs = kAovAll;
  Framebuffer fb;
  Renderer renderer;
  const Result<RenderStats> result = renderer.render(scene, camera, options, fb);
  EXPECT_TRUE(result.ok()) << (result ? "" : result.error().message);
  return fb;
}

Scene scene_of(Mesh mesh) {
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

// Window position of a world point through catmull's clip matrix, computed
// as setup does it (conventions.md, "Window and pixels").
glm::dvec2 window_of(const glm::mat4& clip_from_world, const glm::vec3& p, int width, int height) {
  const glm::vec4 c = transform_to_clip(clip_from_world, p);
  const float r = 1.0f / c.w;
  const float x_ndc = c.x * r, y_ndc = c.y * r;
  const float w2 = float(width) * 0.5f, h2 = float(height) * 0.5f;
  return glm::dvec2(std::fma(x_ndc, w2, w2), std::fma(-y_ndc, h2, h2));
}

// OpenCV's X_cam = R X + t and its inverse, in double, from the float pose.
glm::dvec3 cam_from_world(const OpencvPose& pose, const glm::dvec3& x) {
  return glm::dmat3(pose.r) * x + glm::dvec3(pose.t);
}
glm::dvec3 world_from_cam(const OpencvPose& pose, const glm::dvec3& x) {
  return glm::inverse(glm::dmat3(pose.r)) * (x - glm::dvec3(pose.t));
}

// A proper rotation (world to camera) from an axis and angle, rounded to float.
glm::mat3 rotation(glm::dvec3 axis, double degrees) {
  return glm::mat3(glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(degrees), glm::normalize(axis))));
}

// OpenCV pose of a look-at camera, built by hand in double: the rows of R are
// the camera's right, down and forward axes in world space; t = -R eye.
OpencvPose hand_pose(glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up) {
  const glm::dvec3 f = glm::normalize(target - eye);
  const glm::dvec3 s = glm::normalize(glm::cross(f, up));
  const glm::dvec3 u = glm::cross(s, f);
  glm::dmat3 r;
  for (int col = 0; col < 3; ++col) {
    r[col][0] = s[col];
    r[col][1] = -u[col];
    r[col][2] = f[col];
  }
  OpencvPose pose;
  pose.r = glm::mat3(r);
  pose.t = glm::vec3(-(r * eye));
  return pose;
}

// Float spacing above |x|.
double ulp(double x) {
  const float a = std::max(float(std::fabs(x)), std::numeric_limits<float>::min());
  return double(std::nextafter(a, INFINITY)) - double(a);
}

// ---- projection matrices ---------------------------------------------------

// A look-at camera and the OpenCV camera with fx = fy = (H/2) / tan(fovy/2),
// cx = W/2 - 0.5, cy = H/2 - 0.5 have the same projection, entry by entry,
// within float precision (the off-centre terms exactly 0), in both depth
// modes and with an infinite far plane.
TEST(CameraProjection, IntrinsicsMatrixEqualsLookAtMatrix) {
  for (float fov : {20.0f, 37.5f, 60.0f, 90.0f, 120.0f}) {
    for (auto [w, h] : {std::pair{64, 48}, std::pair{1280, 720}, std::pair{97, 131}}) {
      for (float far : {100.0f, std::numeric_limits<float>::infinity()}) {
        Camera look;
        look.view_angle_deg = fov;
        look.near = 0.25f;
        look.far = far;
        Camera cv = look;
        const float fy = float(0.5 * h / std::tan(glm::radians(double(fov)) * 0.5));
        cv.intrinsics = glm::vec4(fy, fy, 0.5f * float(w) - 0.5f, 0.5f * float(h) - 0.5f);
        const glm::dvec4 k = pinhole_intrinsics(look, w, h);
        EXPECT_NEAR(k.x, fy, 1e-4 * fy);
        EXPECT_EQ(k.z, 0.5 * w - 0.5);
        EXPECT_EQ(k.w, 0.5 * h - 0.5);
        for (DepthMode mode : kModes) {
          const glm::mat4 a = projection_matrix(look, w, h, mode);
          const glm::mat4 b = projection_matrix(cv, w, h, mode);
          for (int col = 0; col < 4; ++col) {
            for (int row = 0; row < 4; ++row) {
              const double x = a[col][row], y = b[col][row];
              EXPECT_NEAR(x, y, 2.0 * ulp(std::max(std::fabs(x), std::fabs(y))))
                  << "fov " << fov << " " << w << "x" << h << " " << name_of(mode) << " [" << col << "][" << row << "]";
              if (x == 0.0) {
                EXPECT_EQ(y, 0.0);
              }
            }
          }
        }
      }
    }
  }
}

// Through catmull's clip matrix and window transform, any camera-space point
// lands at x_w = fx X / Z + cx + 0.5, y_w = fy Y / Z + cy + 0.5 (non-square
// pixels, principal point far off centre, a general rotation), to float
// precision; both depth modes put it at the same place.
TEST(CameraProjection, PointsLandWhereOpenCvSays) {
  constexpr int kW = 200, kH = 120;
  Camera camera;
  camera.intrinsics = glm::vec4(180.0f, 130.0f, 71.25f, 80.5f);
  OpencvPose pose;
  pose.r = rotation(glm::dvec3(0.3, -1.0, 0.4), 35.0);
  pose.t = glm::vec3(0.4f, -0.3f, 6.0f);
  set_opencv_pose(camera, pose);
  camera.near = 0.5f;
  camera.far = 50.0f;
  ASSERT_STREQ(camera_problem(camera), "");
  const glm::mat4 rev = clip_matrix(camera, kW, kH, DepthMode::kReversed);
  const glm::mat4 std_ = clip_matrix(camera, kW, kH, DepthMode::kStandard);
  const glm::vec4 k = *camera.intrinsics;
  double worst = 0.0;
  for (int iu = 0; iu <= 10; ++iu) {
    for (int iv = 0; iv <= 10; ++iv) {
      for (double z : {0.7, 3.0, 11.0, 40.0}) {
        const double u = -20.0 + 24.0 * iu, v = -10.0 + 14.0 * iv;  // some outside the image
        const glm::dvec3 xc((u - k.z) * z / k.x, (v - k.w) * z / k.y, z);
        const glm::vec3 p(world_from_cam(pose, xc));
        const glm::dvec3 back = cam_from_world(pose, glm::dvec3(p));  // the float point's own projection
        const glm::dvec2 want(k.x * back.x / back.z + k.z + 0.5, k.y * back.y / back.z + k.w + 0.5);
        const glm::dvec2 got = window_of(rev, p, kW, kH);
        worst = std::max({worst, std::fabs(got.x - want.x), std::fabs(got.y - want.y)});
        EXPECT_EQ(got, window_of(std_, p, kW, kH));
        const glm::vec4 c = transform_to_clip(rev, p);
        EXPECT_NEAR(c.w, back.z, 1e-5 * back.z);  // w_clip = Z
      }
    }
  }
  EXPECT_LT(worst, 2e-4) << "pixels";
}

// ---- the same image, to the pixel --------------------------------------------

Mesh teapot_on_floor() {
  Mesh mesh = make_teapot(10);
  const uint32_t base = uint32_t(mesh.positions.size());
  // The floor just below the teapot's base, so that no two surfaces coincide.
  for (glm::vec3 p : {glm::vec3(-4, -0.05f, -4), glm::vec3(4, -0.05f, -4), glm::vec3(4, -0.05f, 4),
                      glm::vec3(-4, -0.05f, 4)})
    mesh.positions.push_back(p);
  mesh.normals.resize(mesh.positions.size(), glm::vec3(0, 1, 0));
  for (uint32_t i : {0u, 2u, 1u, 0u, 3u, 2u}) mesh.indices.push_back(base + i);
  return mesh;
}

void expect_same_pixels(const Framebuffer& a, const Framebuffer& b, const std::string& what) {
  ASSERT_EQ(a.id.size(), b.id.size());
  size_t differ = 0, covered = 0;
  for (size_t i = 0; i < a.id.size(); ++i) {
    if (a.id[i] != b.id[i] || a.depth[i] != b.depth[i]) ++differ;
    if (a.id[i] != kNoTriangle) ++covered;
  }
  EXPECT_EQ(differ, 0u) << what;
  EXPECT_GT(covered, a.id.size() / 10) << what << ": the scene should fill the view";
}

// The OpenCV camera (intrinsics + extrinsics) equivalent to a look-at
// camera gives the same ids and depths at every pixel, for a general pose
// whose R and t are built by hand, and for two axis-aligned poses typed in
// as numbers.
TEST(CameraRender, OpenCvCameraMatchesLookAtToThePixel) {
  constexpr int kW = 160, kH = 120;
  const Scene scene = scene_of(teapot_on_floor());
  struct Pose {
    glm::vec3 eye, target;
    std::optional<OpencvPose> typed;
  };
  OpencvPose from_z;  // at (0, 1.5, 6) looking down -Z: R = diag(1, -1, -1), t = -R eye
  from_z.r = glm::mat3(1, 0, 0, 0, -1, 0, 0, 0, -1);
  from_z.t = glm::vec3(0.0f, 1.5f, 6.0f);
  OpencvPose from_x;  // at (6, 1.5, 0) looking down -X: rows (0, 0, -1), (0, -1, 0), (-1, 0, 0)
  from_x.r = glm::mat3(0, 0, -1, 0, -1, 0, -1, 0, 0);
  from_x.t = glm::vec3(0.0f, 1.5f, 6.0f);
  const Pose poses[] = {{{3.1f, 2.7f, 4.3f}, {0.0f, 1.2f, 0.0f}, std::nullopt},
                        {{0.0f, 1.5f, 6.0f}, {0.0f, 1.5f, 0.0f}, from_z},
                        {{6.0f, 1.5f, 0.0f}, {0.0f, 1.5f, 0.0f}, from_x}};
  for (const Pose& p : poses) {
    Camera look;
    look.position = p.eye;
    look.focal_point = p.target;
    look.view_angle_deg = 90.0f;  // fy = 60 exactly
    look.near = 0.5f;
    look.far = 30.0f;
    // The look-at camera's own OpenCV pose agrees with the hand-built one.
    const OpencvPose derived = opencv_pose(look);
    const OpencvPose hand = hand_pose(p.eye, p.target, glm::dvec3(0, 1, 0));
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(derived.r[c][r], hand.r[c][r], 1e-6);
      EXPECT_NEAR(derived.t[c], hand.t[c], 1e-5);
    }
    Camera cv;
    cv.intrinsics = glm::vec4(60.0f, 60.0f, 79.5f, 59.5f);
    set_opencv_pose(cv, p.typed ? *p.typed : derived);
    cv.near = look.near;
    cv.far = look.far;
    ASSERT_STREQ(camera_problem(cv), "");
    EXPECT_NEAR(glm::length(cv.position - p.eye), 0.0f, 1e-5f);
    const glm::vec3 fwd = glm::normalize(p.target - p.eye);
    EXPECT_NEAR(glm::length(cv.focal_point - (p.eye + fwd)), 0.0f, 1e-5f);
    const glm::mat4 look_view = view_matrix(look);
    const glm::vec3 true_up(look_view[0][1], look_view[1][1], look_view[2][1]);
    EXPECT_NEAR(glm::length(cv.view_up - true_up), 0.0f, 1e-5f);
    EXPECT_EQ(view_matrix(cv), view_matrix(look));
    for (DepthMode mode : kModes) {
      EXPECT_EQ(clip_matrix(cv, kW, kH, mode), clip_matrix(look, kW, kH, mode));
      expect_same_pixels(render(scene, look, kW, kH, mode), render(scene, cv, kW, kH, mode),
                         std::string(name_of(mode)) + (p.typed ? " typed pose" : " general pose"));
    }
  }
}

// The general case (fx != fy, principal point off centre, rotated pose):
// tiny triangles, each around a camera-space point that OpenCV's formula puts
// at the centre of pixel (u, v), come out at exactly that pixel, with the
// barycentrics of the centre within the triangle and the depth Z. The
// corners sit on the 1/256-pixel snapping lattice, so any projection error
// beyond float rounding would move them and show in the barycentrics.
TEST(CameraRender, TinyTrianglesLandAtTheOpenCvPixel) {
  constexpr int kW = 128, kH = 96;
  Camera camera;
  camera.intrinsics = glm::vec4(90.0f, 70.0f, 41.3f, 60.7f);
  OpencvPose pose;
  pose.r = rotation(glm::dvec3(-0.5, 1.0, 0.2), 25.0);
  pose.t = glm::vec3(-0.2f, 0.5f, 3.0f);
  set_opencv_pose(camera, pose);
  camera.near = 0.5f;
  camera.far = 100.0f;
  const glm::dvec4 k(*camera.intrinsics);
  // Corner offsets from the point, in pixels (multiples of 1/8), and the
  // barycentrics of the point itself.
  const glm::dvec2 off[3] = {{-0.25, -0.25}, {0.375, -0.125}, {0.0, 0.375}};
  const double det = (off[1].x - off[0].x) * (off[2].y - off[0].y) - (off[2].x - off[0].x) * (off[1].y - off[0].y);
  const double b1 = ((0.0 - off[0].x) * (off[2].y - off[0].y) - (off[2].x - off[0].x) * (0.0 - off[0].y)) / det;
  const double b2 = ((off[1].x - off[0].x) * (0.0 - off[0].y) - (0.0 - off[0].x) * (off[1].y - off[0].y)) / det;

  struct Target {
    int u, v;
    double z;
  };
  std::vector<Target> targets;
  Mesh mesh;
  for (int u = 2; u < kW - 2; u += 9) {
    for (int v = 2; v < kH - 2; v += 7) {
      const double z = 1.0 + 0.37 * double((u * 7 + v * 3) % 23);
      targets.push_back({u, v, z});
      for (const glm::dvec2& o : off) {
        const glm::dvec3 xc((u + o.x - k.z) * z / k.x, (v + o.y - k.w) * z / k.y, z);
        mesh.positions.push_back(glm::vec3(world_from_cam(pose, xc)));
        mesh.indices.push_back(uint32_t(mesh.indices.size()));
      }
    }
  }
  const Scene scene = scene_of(std::move(mesh));
  for (DepthMode mode : kModes) {
    for (Rasterizer rasterizer : {Rasterizer::kEdge, Rasterizer::kScanline}) {
      const Framebuffer fb = render(scene, camera, kW, kH, mode, rasterizer);
      size_t covered = 0;
      for (uint32_t id : fb.id) covered += id != kNoTriangle;
      EXPECT_EQ(covered, targets.size()) << "each tiny triangle covers exactly one pixel centre";
      for (size_t i = 0; i < targets.size(); ++i) {
        const Target& t = targets[i];
        const size_t p = size_t(t.v) * kW + size_t(t.u);
        ASSERT_EQ(fb.id[p], uint32_t(i)) << "u " << t.u << " v " << t.v << " " << name_of(mode);
        EXPECT_NEAR(fb.bary[2 * p], b1, 1e-3) << t.u << "," << t.v;
        EXPECT_NEAR(fb.bary[2 * p + 1], b2, 1e-3) << t.u << "," << t.v;
        EXPECT_NEAR(fb.depth[p], t.z, 2e-6 * t.z) << t.u << "," << t.v;
      }
    }
  }
}

// ---- orthographic --------------------------------------------------------------

// A camera turned away from the axes, and a triangle whose corners sit on the
// snapping lattice at chosen eye depths: every covered pixel's depth AOV is
// -z_eye of the triangle's plane at that pixel centre (1e-5), in both depth
// modes; the z-buffer holds the linear window depth of each mode.
TEST(CameraOrtho, DepthAovIsEyeDepth) {
  constexpr int kW = 96, kH = 64;
  Camera camera;
  camera.projection = Projection::kOrthographic;
  camera.ortho_height = 3.0f;
  camera.position = glm::vec3(0.0f, 0.0f, 8.0f);
  camera.near = 1.0f;
  camera.far = 20.0f;
  camera = camera_elevation(camera_azimuth(camera, 30.0f), 20.0f);
  ASSERT_STREQ(camera_problem(camera), "");
  const glm::dmat4 view(view_matrix(camera));
  const glm::dmat4 world_from_eye = glm::inverse(view);
  const double units_per_px = 3.0 / kH;
  // Eye-space point at window (x_w, y_w) and eye depth d.
  auto eye_at = [&](double xw, double yw, double d) {
    return glm::dvec3((xw - 0.5 * kW) * units_per_px, (0.5 * kH - yw) * units_per_px, -d);
  };
  const glm::dvec3 corners[3] = {eye_at(5.25, 3.5, 6.0), eye_at(90.125, 10.0, 9.5), eye_at(30.5, 61.75, 12.25)};
  Mesh mesh;
  for (const glm::dvec3& c : corners) mesh.positions.push_back(glm::vec3(world_from_eye * glm::dvec4(c, 1.0)));
  mesh.indices = {0, 1, 2};
  const Scene scene = scene_of(mesh);
  // The plane z_e = a x_e + b y_e + c through the corners.
  const glm::dmat3 m(corners[0].x, corners[1].x, corners[2].x, corners[0].y, corners[1].y, corners[2].y, 1, 1, 1);
  const glm::dvec3 abc = glm::inverse(m) * glm::dvec3(corners[0].z, corners[1].z, corners[2].z);
  for (DepthMode mode : kModes) {
    const Framebuffer fb = render(scene, camera, kW, kH, mode);
    size_t covered = 0;
    double worst = 0.0;
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const size_t p = size_t(y) * kW + size_t(x);
        if (fb.id[p] == kNoTriangle) continue;
        ++covered;
        const glm::dvec3 e = eye_at(x + 0.5, y + 0.5, 0.0);
        const double d = -(abc.x * e.x + abc.y * e.y + abc.z);
        worst = std::max(worst, std::fabs(fb.depth[p] - d));
        const double n = camera.near, f = camera.far;
        const double window = mode == DepthMode::kReversed ? (f - d) / (f - n) : (d - n) / (f - n);
        EXPECT_NEAR(fb.zbuffer[p], window, 1e-6) << x << "," << y;
      }
    }
    EXPECT_GT(covered, size_t(kW * kH / 4)) << name_of(mode);
    EXPECT_LT(worst, 1e-5) << name_of(mode);
  }
}

// Reversed and standard orthographic depth pick the same surface at every
// pixel of a teapot on a floor seen from an angle.
TEST(CameraOrtho, ReversedAndStandardGiveTheSameIds) {
  constexpr int kW = 160, kH = 120;
  const Scene scene = scene_of(teapot_on_floor());
  Camera camera;
  camera.projection = Projection::kOrthographic;
  camera.ortho_height = 5.0f;
  camera.position = glm::vec3(0.0f, 1.5f, 10.0f);
  camera.focal_point = glm::vec3(0.0f, 1.5f, 0.0f);
  camera.near = 2.0f;
  camera.far = 20.0f;
  camera = camera_elevation(camera_azimuth(camera, -40.0f), 35.0f);
  const Framebuffer rev = render(scene, camera, kW, kH, DepthMode::kReversed);
  const Framebuffer std_ = render(scene, camera, kW, kH, DepthMode::kStandard);
  size_t differ = 0;
  for (size_t i = 0; i < rev.id.size(); ++i) differ += rev.id[i] != std_.id[i];
  EXPECT_EQ(differ, 0u);
  const glm::mat4 a = projection_matrix(camera, kW, kH, DepthMode::kReversed);
  const glm::mat4 b = projection_matrix(camera, kW, kH, DepthMode::kStandard);
  for (int col = 0; col < 4; ++col) {
    for (int row : {0, 1, 3}) EXPECT_EQ(a[col][row], b[col][row]);
  }
  EXPECT_EQ(a[3][3], 1.0f);  // w = 1
  EXPECT_EQ(a[2][3], 0.0f);
}

// ---- azimuth and elevation (VTK's sense) -----------------------------------------

void expect_near(const glm::vec3& got, const glm::vec3& want, const char* what) {
  EXPECT_NEAR(glm::length(got - want), 0.0f, 1e-5f) << what << ": (" << got.x << ", " << got.y << ", " << got.z << ")";
}

// vtkCamera::Azimuth turns the position about the view up through the focal
// point, right-handed (RotateWXYZ): +90 takes a camera on +Z to +X, which is
// counter-clockwise seen from above. vtkCamera::Elevation turns about minus
// the view matrix's first row, so +90 takes it to +Y, up becoming -Z.
TEST(CameraOrbit, AzimuthAndElevationFollowVtk) {
  Camera camera;  // at (0, 0, 5) looking at the origin, up +Y
  const Camera az = camera_azimuth(camera, 90.0f);
  expect_near(az.position, glm::vec3(5, 0, 0), "azimuth 90 position");
  expect_near(az.focal_point, glm::vec3(0), "azimuth 90 focal point");
  expect_near(az.view_up, glm::vec3(0, 1, 0), "azimuth 90 up");
  expect_near(camera_azimuth(camera, -90.0f).position, glm::vec3(-5, 0, 0), "azimuth -90");
  const Camera el = camera_elevation(camera, 90.0f);
  expect_near(el.position, glm::vec3(0, 5, 0), "elevation 90 position");
  expect_near(el.view_up, glm::vec3(0, 0, -1), "elevation 90 up");
  expect_near(camera_elevation(camera, 30.0f).position,
              glm::vec3(0, 5 * std::sin(glm::radians(30.0f)), 5 * std::cos(glm::radians(30.0f))), "elevation 30");
  // Azimuth, then elevation (f3d's order): at (5, 0, 0) the right axis is -Z,
  // so elevation 90 goes up to +Y with up along -X.
  const Camera both = camera_elevation(camera_azimuth(camera, 90.0f), 90.0f);
  expect_near(both.position, glm::vec3(0, 5, 0), "azimuth 90 + elevation 90");
  expect_near(both.view_up, glm::vec3(-1, 0, 0), "azimuth 90 + elevation 90 up");
  // About the focal point, not the origin; and about the camera's true up,
  // the view up made orthogonal to the view direction (f3d's setters do that
  // before any azimuth): for a camera looking down at 45 degrees with up +Y,
  // the axis is (0, 1, -1) / sqrt(2), and 90 degrees takes it to the horizon.
  Camera off = camera;
  off.position = glm::vec3(1, 2, 8);
  off.focal_point = glm::vec3(1, 2, 3);
  expect_near(camera_azimuth(off, 90.0f).position, glm::vec3(6, 2, 3), "azimuth about the focal point");
  Camera high = camera;
  high.position = glm::vec3(0, 5, 5);
  const Camera high_az = camera_azimuth(high, 90.0f);
  expect_near(high_az.position, glm::vec3(5 * std::sqrt(2.0f), 0, 0), "azimuth about a slanted view");
  expect_near(high_az.view_up, glm::normalize(glm::vec3(0, 1, -1)), "slanted view up");
}

// A camera given by its view matrix (OpenCV extrinsics) turns the same way
// as the look-at camera with the same pose.
TEST(CameraOrbit, ExplicitViewTurnsLikeLookAt) {
  Camera look;
  look.position = glm::vec3(2, 3, 6);
  look.focal_point = look.position + glm::normalize(glm::vec3(-2, -2, -6));
  Camera cv;
  set_opencv_pose(cv, opencv_pose(look));
  for (auto [az, el] : {std::pair{90.0f, 0.0f}, std::pair{-35.0f, 20.0f}, std::pair{170.0f, -60.0f}}) {
    const Camera a = camera_elevation(camera_azimuth(look, az), el);
    const Camera b = camera_elevation(camera_azimuth(cv, az), el);
    ASSERT_TRUE(b.view.has_value());
    ASSERT_STREQ(camera_problem(b), "");
    const glm::mat4 va = view_matrix(a), vb = view_matrix(b);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(va[c][r], vb[c][r], 1e-5) << az << " " << el;
    }
    expect_near(b.position, a.position, "eye");
  }
}

// ---- camera_problem ------------------------------------------------------------

TEST(CameraProblem, RefusesWhatCannotBeUsed) {
  EXPECT_STREQ(camera_problem(Camera{}), "");
  auto problem = [](auto change) {
    Camera c;
    change(c);
    return std::string(camera_problem(c));
  };
  EXPECT_NE(problem([](Camera& c) { c.intrinsics = glm::vec4(0, 100, 10, 10); }), "");
  EXPECT_NE(problem([](Camera& c) { c.intrinsics = glm::vec4(100, -1, 10, 10); }), "");
  EXPECT_NE(problem([](Camera& c) { c.intrinsics = glm::vec4(100, 100, NAN, 10); }), "");
  EXPECT_EQ(problem([](Camera& c) { c.intrinsics = glm::vec4(100, 50, -30, 900); }), "");
  EXPECT_NE(problem([](Camera& c) {
              c.projection = Projection::kOrthographic;
              c.ortho_height = 0;
            }),
            "");
  EXPECT_NE(problem([](Camera& c) {
              c.projection = Projection::kOrthographic;
              c.far = INFINITY;
            }),
            "");
  EXPECT_NE(problem([](Camera& c) {
              c.projection = Projection::kOrthographic;
              c.intrinsics = glm::vec4(100, 100, 10, 10);
            }),
            "");
  EXPECT_EQ(problem([](Camera& c) { c.projection = Projection::kOrthographic; }), "");
  EXPECT_EQ(problem([](Camera& c) {
              c.projection = Projection::kOrthographic;
              c.near = 0.0f;
            }),
            "");
  EXPECT_NE(problem([](Camera& c) { c.near = 0.0f; }), "");
  EXPECT_EQ(problem([](Camera& c) { c.far = INFINITY; }), "");
  // A view matrix must be rigid and agree with the eye.
  EXPECT_NE(problem([](Camera& c) { c.view = glm::scale(glm::mat4(1.0f), glm::vec3(2.0f)); }), "");
  EXPECT_NE(problem([](Camera& c) { c.view = glm::scale(glm::mat4(1.0f), glm::vec3(1, 1, -1)); }), "");
  EXPECT_NE(problem([](Camera& c) { c.view = glm::mat4(1.0f); }), "") << "eye is (0, 0, 5), not the origin";
  EXPECT_EQ(problem([](Camera& c) { c.view = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -5)); }), "");
}

// ---- the camera sidecar ----------------------------------------------------------

// The text of `key`'s value in a flat JSON object (an array, a number, a
// string or null).
std::string json_value(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return "";
  size_t i = json.find_first_not_of(' ', at + key.size() + 3);
  if (json[i] == '[') {
    int depth = 0;
    size_t j = i;
    for (; j < json.size(); ++j) {
      depth += json[j] == '[' ? 1 : json[j] == ']' ? -1 : 0;
      if (depth == 0) break;
    }
    return json.substr(i, j + 1 - i);
  }
  const size_t end = json.find_first_of(",\n}", json[i] == '"' ? json.find('"', i + 1) : i);
  return json.substr(i, end - i);
}

// Every number of a (nested) array value, in order.
std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  std::string v = json_value(json, key);
  for (char& c : v) {
    if (c == '[' || c == ']' || c == ',') c = ' ';
  }
  std::istringstream ss(v);
  std::vector<double> out;
  for (double x; ss >> x;) out.push_back(x);
  return out;
}

struct Sidecar {
  int width = 0, height = 0;
  bool ortho = false;
  std::vector<double> k, r, t, view, proj;  // row-major
};

Sidecar parse_sidecar(const std::string& json) {
  Sidecar s;
  s.width = std::atoi(json_value(json, "width").c_str());
  s.height = std::atoi(json_value(json, "height").c_str());
  s.ortho = json_value(json, "projection") == "\"orthographic\"";
  s.k = json_numbers(json, "K");
  s.r = json_numbers(json, "R");
  s.t = json_numbers(json, "t");
  s.view = json_numbers(json, "view_matrix");
  s.proj = json_numbers(json, "projection_matrix");
  return s;
}

// docs/cameras.md's two recipes. OpenCV (perspective): X_cam = depth *
// ((u - cx) / fx, (v - cy) / fy, 1), world = R^T (X_cam - t).
glm::dvec3 unproject_opencv(const Sidecar& s, int u, int v, double depth) {
  const glm::dvec3 xc((u - s.k[2]) / s.k[0] * depth, (v - s.k[5]) / s.k[4] * depth, depth);
  glm::dvec3 w(0.0);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) w[i] += s.r[size_t(3 * j + i)] * (xc[j] - s.t[size_t(j)]);
  }
  return w;
}

// Any camera, from the OpenGL matrices: z_eye = -depth, x_ndc and y_ndc of the
// pixel centre, rows 0 and 1 of the projection solved for x_eye and y_eye,
// then the inverse view.
glm::dvec3 unproject_gl(const Sidecar& s, int i, int j, double depth) {
  const auto& p = s.proj;  // row-major
  const double ze = -depth;
  const double w = p[14] * ze + p[15];  // w_clip: -z_eye or 1 (row 3 has no x, y terms)
  const double x_ndc = 2.0 * (i + 0.5) / s.width - 1.0;
  const double y_ndc = 1.0 - 2.0 * (j + 0.5) / s.height;
  const double xe = (x_ndc * w - p[2] * ze - p[3]) / p[0];
  const double ye = (y_ndc * w - p[6] * ze - p[7]) / p[5];
  glm::dmat4 view;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) view[c][r] = s.view[size_t(4 * r + c)];
  }
  return glm::dvec3(glm::inverse(view) * glm::dvec4(xe, ye, ze, 1.0));
}

// Where the ray through pixel centre (i, j) meets the plane of `tri`.
glm::dvec3 ray_hit(const Camera& camera, int width, int height, int i, int j, const glm::dvec3 tri[3]) {
  const glm::dmat4 world_from_eye = glm::inverse(glm::dmat4(view_matrix(camera)));
  glm::dvec3 origin, dir;
  if (camera.projection == Projection::kOrthographic) {
    const double px = double(camera.ortho_height) / height;
    origin = glm::dvec3(world_from_eye * glm::dvec4((i + 0.5 - 0.5 * width) * px, (0.5 * height - j - 0.5) * px, 0, 1));
    dir = glm::dvec3(world_from_eye * glm::dvec4(0, 0, -1, 0));
  } else {
    const glm::dvec4 k = pinhole_intrinsics(camera, width, height);
    origin = glm::dvec3(world_from_eye * glm::dvec4(0, 0, 0, 1));
    dir = glm::dvec3(world_from_eye * glm::dvec4((i - k.z) / k.x, -(j - k.w) / k.y, -1, 0));
  }
  const glm::dvec3 n = glm::cross(tri[1] - tri[0], tri[2] - tri[0]);
  return origin + dir * (glm::dot(tri[0] - origin, n) / glm::dot(dir, n));
}

// Two large triangles in front of the camera, corners on the snapping
// lattice (window positions in 1/8 pixels) at the given eye depths.
Mesh lattice_mesh(const Camera& camera, int width, int height) {
  const glm::dmat4 world_from_eye = glm::inverse(glm::dmat4(view_matrix(camera)));
  auto at = [&](double xw, double yw, double d) {
    glm::dvec3 e;
    if (camera.projection == Projection::kOrthographic) {
      const double px = double(camera.ortho_height) / height;
      e = glm::dvec3((xw - 0.5 * width) * px, (0.5 * height - yw) * px, -d);
    } else {
      const glm::dvec4 k = pinhole_intrinsics(camera, width, height);
      e = glm::dvec3((xw - 0.5 - k.z) / k.x * d, -(yw - 0.5 - k.w) / k.y * d, -d);
    }
    return glm::vec3(world_from_eye * glm::dvec4(e, 1.0));
  };
  Mesh mesh;
  mesh.positions = {at(-3.0, -2.5, 4.0), at(width + 4.125, -1.0, 6.5), at(width + 2.5, height + 3.75, 9.0),
                    at(-2.0, height + 2.0, 5.5)};
  mesh.indices = {0, 2, 1, 0, 3, 2};
  return mesh;
}

// Unprojects every 5th covered pixel of the depth AOV with the sidecar's
// numbers (both recipes where they apply) and checks the world points lie
// where the pixel's ray meets the surface, within 1e-4.
void check_unprojection(const Camera& camera, const Mesh& mesh, const Framebuffer& fb, const Sidecar& s) {
  size_t checked = 0;
  double worst_cv = 0.0, worst_gl = 0.0;
  for (int j = 0; j < fb.height; j += 5) {
    for (int i = 0; i < fb.width; i += 5) {
      const size_t p = size_t(j) * size_t(fb.width) + size_t(i);
      const uint32_t id = fb.id[p];
      if (id == kNoTriangle) continue;
      glm::dvec3 tri[3];
      for (int c = 0; c < 3; ++c) tri[c] = glm::dvec3(mesh.positions[mesh.indices[3 * id + uint32_t(c)]]);
      const glm::dvec3 want = ray_hit(camera, fb.width, fb.height, i, j, tri);
      worst_gl = std::max(worst_gl, glm::length(unproject_gl(s, i, j, fb.depth[p]) - want));
      if (!s.ortho) worst_cv = std::max(worst_cv, glm::length(unproject_opencv(s, i, j, fb.depth[p]) - want));
      ++checked;
    }
  }
  EXPECT_GT(checked, 100u);
  EXPECT_LT(worst_gl, 1e-4);
  EXPECT_LT(worst_cv, 1e-4);
}

// camera_json gives back the camera's numbers, and they unproject the depth
// AOV to the world point seen at each pixel: an OpenCV camera (fx != fy,
// principal point off centre, infinite far), a look-at camera (K from the
// field of view) and an orthographic one.
TEST(CameraSidecar, RoundTripsAndUnprojectsDepth) {
  constexpr int kW = 120, kH = 90;
  Camera cv;
  cv.intrinsics = glm::vec4(100.0f, 80.0f, 50.25f, 52.5f);
  OpencvPose pose;
  pose.r = rotation(glm::dvec3(0.2, 1.0, -0.3), 40.0);
  pose.t = glm::vec3(0.3f, -0.2f, 2.0f);
  set_opencv_pose(cv, pose);
  cv.near = 0.25f;
  cv.far = INFINITY;
  Camera look;
  look.position = glm::vec3(1, 2, 3);
  look.focal_point = glm::vec3(0.5f, 0.0f, -1.0f);
  look.view_angle_deg = 50.0f;
  Camera ortho = look;
  ortho.projection = Projection::kOrthographic;
  ortho.ortho_height = 2.5f;
  ortho.near = 1.0f;
  ortho.far = 30.0f;

  for (const Camera* camera : {&cv, &look, &ortho}) {
    for (DepthMode mode : kModes) {
      const std::string json = camera_json(*camera, kW, kH, mode);
      SCOPED_TRACE(json);
      const Sidecar s = parse_sidecar(json);
      EXPECT_EQ(s.width, kW);
      EXPECT_EQ(s.height, kH);
      EXPECT_EQ(json_value(json, "depth_mode"), std::string("\"") + name_of(mode) + "\"");
      if (std::isinf(camera->far)) {
        EXPECT_EQ(json_value(json, "far"), "null");
      } else {
        EXPECT_EQ(float(std::strtod(json_value(json, "far").c_str(), nullptr)), camera->far);
      }
      EXPECT_EQ(float(std::strtod(json_value(json, "near").c_str(), nullptr)), camera->near);
      ASSERT_EQ(s.view.size(), 16u);
      ASSERT_EQ(s.proj.size(), 16u);
      ASSERT_EQ(s.r.size(), 9u);
      ASSERT_EQ(s.t.size(), 3u);
      const glm::mat4 v = view_matrix(*camera), p = projection_matrix(*camera, kW, kH, mode);
      const OpencvPose op = opencv_pose(*camera);
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) {
          EXPECT_EQ(float(s.view[size_t(4 * r + c)]), v[c][r]);
          EXPECT_EQ(float(s.proj[size_t(4 * r + c)]), p[c][r]);
        }
      }
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) EXPECT_EQ(float(s.r[size_t(3 * r + c)]), op.r[c][r]);
        EXPECT_EQ(float(s.t[size_t(r)]), op.t[r]);
      }
      if (camera->projection == Projection::kOrthographic) {
        EXPECT_TRUE(s.ortho);
        EXPECT_EQ(json_value(json, "K"), "null");
        EXPECT_EQ(float(std::strtod(json_value(json, "ortho_height").c_str(), nullptr)), camera->ortho_height);
      } else {
        ASSERT_EQ(s.k.size(), 9u);
        const glm::dvec4 k = pinhole_intrinsics(*camera, kW, kH);
        EXPECT_NEAR(s.k[0], k.x, 1e-5 * k.x);
        EXPECT_NEAR(s.k[4], k.y, 1e-5 * k.y);
        EXPECT_NEAR(s.k[2], k.z, 1e-5);
        EXPECT_NEAR(s.k[5], k.w, 1e-5);
        EXPECT_EQ(s.k[8], 1.0);
        if (!camera->intrinsics) {
          // Look-at: fy = (H/2) / tan(fovy/2), fx = fy, centred.
          EXPECT_NEAR(s.k[4], 0.5 * kH / std::tan(glm::radians(50.0) / 2), 1e-6);
          EXPECT_EQ(s.k[0], s.k[4]);
          EXPECT_EQ(s.k[2], 0.5 * kW - 0.5);
          EXPECT_EQ(s.k[5], 0.5 * kH - 0.5);
        }
      }
      const Mesh mesh = lattice_mesh(*camera, kW, kH);
      const Framebuffer fb = render(scene_of(mesh), *camera, kW, kH, mode);
      check_unprojection(*camera, mesh, fb, s);
    }
  }
}

// ---- the command line -------------------------------------------------------------

using test::RunResult;

class CameraCli : public ::testing::Test {
 protected:

  catmull::test::RunResult run(const std::string& args) {
    return catmull::test::run_shell(std::string(CATMULL_CLI_PATH) + " " + args);
  }
  std::string path(const std::string& name) const { return scratch_.file(name); }
  std::string read(const std::string& name) const {
    std::ifstream f(path(name), std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }
  catmull::test::ScratchDir scratch_{"catmull_camera"};
};

std::string ply_of(const Mesh& mesh) {
  std::string s = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(mesh.positions.size()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(mesh.triangle_count()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  char buf[96];
  for (const glm::vec3& p : mesh.positions) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", double(p.x), double(p.y), double(p.z));
    s += buf;
  }
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    s += "3 " + std::to_string(mesh.indices[3 * t]) + " " + std::to_string(mesh.indices[3 * t + 1]) + " " +
         std::to_string(mesh.indices[3 * t + 2]) + "\n";
  }
  return s;
}

// --camera-intrinsics and --camera-extrinsics render the camera that the
// library builds from the same numbers, and --camera-out writes its sidecar,
// which unprojects the CLI's depth AOV.
TEST_F(CameraCli, OpenCvFlagsAndSidecar) {
  constexpr int kW = 120, kH = 90;
  Camera camera;
  camera.intrinsics = glm::vec4(100.0f, 80.0f, 50.25f, 52.5f);
  OpencvPose pose;
  pose.r = glm::mat3(0.8f, 0.0f, 0.6f, 0.0f, 1.0f, 0.0f, -0.6f, 0.0f, 0.8f);  // columns; exact rotation
  pose.t = glm::vec3(0.25f, -0.5f, 2.0f);
  set_opencv_pose(camera, pose);
  camera.near = 0.5f;
  camera.far = INFINITY;
  const Mesh mesh = lattice_mesh(camera, kW, kH);
  std::ofstream(path("m.ply")) << ply_of(mesh);
  std::string ext;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) ext += std::to_string(pose.r[c][r]) + ",";
    ext += std::to_string(pose.t[r]) + (r < 2 ? "," : "");
  }
  const RunResult r = run("render " + path("m.ply") + " --resolution 120,90 --camera-intrinsics 100,80,50.25,52.5" +
                          " --camera-extrinsics " + ext + " --near 0.5 --far inf --output " + path("o.png") +
                          " --aov depth=" + path("d.npy") + " --aov id=" + path("i.npy") + " --camera-out " +
                          path("cam.json"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string json = read("cam.json");
  EXPECT_EQ(json, camera_json(camera, kW, kH, DepthMode::kReversed));
  EXPECT_EQ(json_value(json, "far"), "null");
  EXPECT_EQ(json_numbers(json, "K"), (std::vector<double>{100, 0, 50.25, 0, 80, 52.5, 0, 0, 1}));
  test::NpyArray depth, ids;
  ASSERT_TRUE(test::read_npy(path("d.npy"), depth));
  ASSERT_TRUE(test::read_npy(path("i.npy"), ids));
  Framebuffer fb;
  fb.width = kW;
  fb.height = kH;
  fb.depth.assign(depth.f32(), depth.f32() + kW * kH);
  fb.id.assign(ids.u32(), ids.u32() + kW * kH);
  check_unprojection(camera, mesh, fb, parse_sidecar(json));
  // Auto-framed, orthographic, turned: the sidecar says so.
  const RunResult o = run("render --resolution 64,48 --projection ortho --camera-azimuth-angle 30"
                          " --camera-elevation-angle 10 --output " + path("o2.png") + " --camera-out " + path("c2.json"));
  ASSERT_EQ(o.exit_code, 0) << o.out;
  const std::string j2 = read("c2.json");
  EXPECT_EQ(json_value(j2, "projection"), "\"orthographic\"");
  EXPECT_EQ(json_value(j2, "K"), "null");
  EXPECT_GT(std::strtod(json_value(j2, "ortho_height").c_str(), nullptr), 0.0);
}

TEST_F(CameraCli, BadCameraFlagsAreUsageErrors) {
  const std::string out = " --output " + path("o.png");
  for (const char* args : {"--camera-intrinsics 0,100,10,10", "--camera-intrinsics 100,-5,10,10",
                           "--camera-intrinsics 100,100,10", "--camera-intrinsics 1,2,3,4,5",
                           "--camera-extrinsics 1,0,0,0,0,1,0,0,0,0,1", "--camera-extrinsics 2,0,0,0,0,1,0,0,0,0,1,5",
                           "--projection ortho --ortho-height 0", "--projection ortho --ortho-height -2",
                           "--ortho-height 3", "--projection fisheye",
                           "--projection ortho --camera-intrinsics 100,100,10,10",
                           "--camera-extrinsics 1,0,0,0,0,1,0,0,0,0,1,5 --camera-position 0,0,5",
                           "--camera-intrinsics 100,100,10,10 --camera-view-angle 40", "--camera-index -1"}) {
    const RunResult r = run(std::string("render ") + args + out);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << args << ": " << r.out;
    EXPECT_FALSE(fs::exists(path("o.png"))) << args;
  }
}

TEST_F(CameraCli, CameraIndexOutOfRangeNamesTheCount) {
  const RunResult r = run("render --camera-index 3 --output " + path("o.png"));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("has 0 cameras"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(path("o.png")));
}

TEST_F(CameraCli, UnwritableSidecarIsAnInputError) {
  const RunResult r = run("render --resolution 32,24 --output " + path("o.png") + " --camera-out " +
                          path("no/such/dir/cam.json"));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("cam.json"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace catmull
