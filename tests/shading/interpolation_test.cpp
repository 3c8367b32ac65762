// Perspective-correct interpolation against the analytic answer: a ground
// plane (y = 0) whose uv is its world (x, z), seen at a grazing angle. For
// every covered pixel the ray through the pixel centre, built from the
// camera basis as gluLookAt / gluPerspective define it, hits the plane at a
// point whose (x, z) is the exact uv and whose distance along the view axis
// is the exact eye depth. catmull has no uv output, so uv is rebuilt from
// the barycentric AOV (b1, b2) and the id AOV with the triangle's vertex uvs.
//
// Tolerances, and why they are honest:
// - The quad is two triangles reaching from 1.4 to 12 units away, so affine
//   (screen-linear) interpolation is wrong by whole units there, while the
//   perspective mode is exact up to float32 rounding.
// - Snapping to 1/256 pixel is part of the contract and moves a vertex by
//   up to 1/512 pixel, which at 15 units and this slant would shift uv by
//   ~2e-4 and depth by ~3e-5 relative. To measure interpolation and not
//   snapping, the quad's corners are placed (by casting rays back through
//   chosen integer window positions) so that they project onto the snapping
//   lattice to within 1e-3 pixel, which the test checks; what remains of
//   vertex error is float32 rounding of the corners and the matrices, about
//   1e-4 pixel.
// - uv: 1e-4 * max(1, |uv|) per component. That is 1e-4 of a unit texture
//   (a 10 000-texel texture would still be sampled at the right texel), and
//   scales with |uv| because uv = world position here, whose own float32
//   rounding is relative. Expected error: ~1e-6 relative from the plane
//   evaluation (barycentrics b / w evaluated in float32 and divided by
//   1 / w) plus the ~1e-4 pixel corner error times the uv gradient (at most
//   ~0.1 uv per pixel): ~1e-5, ten times below the tolerance.
// - Depth: 1e-5 relative. Eye depth is 1 / (1/w plane); expected error
//   ~1e-6 from float32, plus the corner error ~1e-4 px times
//   |d(1/w)/dpx| * w, about 1e-6.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/catmull.h"

namespace catmull {
namespace {

constexpr int kWidth = 960;
constexpr int kHeight = 540;
constexpr double kAspect = double(kWidth) / double(kHeight);

Camera grazing_camera() {
  Camera camera;
  camera.position = glm::vec3(0.0f, 1.0f, 2.0f);
  camera.focal_point = glm::vec3(0.0f, 0.0f, -6.0f);  // 7.1 degrees down
  camera.view_up = glm::vec3(0.0f, 1.0f, 0.0f);
  camera.view_angle_deg = 40.0f;
  camera.near = 0.1f;
  camera.far = 100.0f;
  return camera;
}

// The camera basis of gluLookAt, in double.
struct Basis {
  glm::dvec3 eye, forward, side, up;
  double tan_half;  // tan(fovy / 2)
};

Basis basis_of(const Camera& c) {
  Basis b;
  b.eye = glm::dvec3(c.position);
  b.forward = glm::normalize(glm::dvec3(c.focal_point) - b.eye);
  b.side = glm::normalize(glm::cross(b.forward, glm::dvec3(c.view_up)));
  b.up = glm::cross(b.side, b.forward);
  b.tan_half = std::tan(double(c.view_angle_deg) * 3.14159265358979323846 / 360.0);
  return b;
}

// Where the ray through window point (x_w, y_w) (y down, row 0 at the top)
// meets the plane y = 0, and its eye depth (distance along `forward`).
struct Hit {
  glm::dvec3 point;
  double eye_depth;
};

Hit cast(const Basis& b, double x_w, double y_w) {
  const double x_ndc = 2.0 * x_w / kWidth - 1.0;
  const double y_ndc = 1.0 - 2.0 * y_w / kHeight;
  const glm::dvec3 dir = b.forward + (x_ndc * b.tan_half * kAspect) * b.side + (y_ndc * b.tan_half) * b.up;
  const double t = -b.eye.y / dir.y;  // dir . forward == 1: t is the eye depth
  return {b.eye + t * dir, t};
}

// The ground quad: corners under integer window positions (two far ones
// on screen 60 pixels below the horizon, two near ones below the bottom
// edge), uv = (x, z). Triangles (0, 1, 2) and (0, 2, 3).
Mesh ground_quad(const Basis& b) {
  const double corners[4][2] = {{-150.0, 700.0}, {1110.0, 700.0}, {860.0, 240.0}, {100.0, 240.0}};
  Mesh mesh;
  for (const auto& w : corners) {
    const Hit h = cast(b, w[0], w[1]);
    const glm::vec3 p(float(h.point.x), 0.0f, float(h.point.z));
    mesh.positions.push_back(p);
    mesh.uvs.emplace_back(p.x, p.z);
  }
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return mesh;
}

Framebuffer render(const Mesh& mesh, Interpolation interpolation) {
  Scene scene;
  scene.meshes.push_back(mesh);
  RenderOptions options;
  options.width = kWidth;
  options.height = kHeight;
  options.interpolation = interpolation;
  options.shading = Shading::kUnlit;
  options.aovs = kAovId | kAovBary | kAovDepth;
  Framebuffer fb;
  Renderer renderer;
  const Result<RenderStats> result = renderer.render(scene, grazing_camera(), options, fb);
  EXPECT_TRUE(result.ok());
  return fb;
}

// uv rebuilt from the bary AOV: uv0 + b1 (uv1 - uv0) + b2 (uv2 - uv0).
glm::dvec2 uv_at(const Mesh& mesh, const Framebuffer& fb, size_t p) {
  const uint32_t t = fb.id[p];
  const glm::dvec2 uv0(mesh.uvs[mesh.indices[3 * t]]);
  const glm::dvec2 uv1(mesh.uvs[mesh.indices[3 * t + 1]]);
  const glm::dvec2 uv2(mesh.uvs[mesh.indices[3 * t + 2]]);
  const double b1 = fb.bary[2 * p], b2 = fb.bary[2 * p + 1];
  return uv0 + b1 * (uv1 - uv0) + b2 * (uv2 - uv0);
}

double uv_tolerance(const glm::dvec2& uv) { return 1e-4 * std::max({1.0, std::fabs(uv.x), std::fabs(uv.y)}); }

// Largest uv error over covered pixels, in units of the tolerance.
struct UvReport {
  double worst_ratio = 0.0;
  size_t covered = 0;
};

UvReport uv_errors(const Mesh& mesh, const Framebuffer& fb, const Basis& b) {
  UvReport r;
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      const size_t p = size_t(j) * kWidth + size_t(i);
      if (fb.id[p] == kNoTriangle) continue;
      ++r.covered;
      const Hit h = cast(b, i + 0.5, j + 0.5);
      const glm::dvec2 exact(h.point.x, h.point.z);
      const glm::dvec2 got = uv_at(mesh, fb, p);
      const double err = std::max(std::fabs(got.x - exact.x), std::fabs(got.y - exact.y));
      r.worst_ratio = std::max(r.worst_ratio, err / uv_tolerance(exact));
    }
  }
  return r;
}

// The corners do land on the snapping lattice (to 1e-3 pixel), computed the
// way catmull's setup does it (conventions.md, "Window and pixels"), so
// snapping moves no vertex by more than that: the premise of the
// tolerances above.
TEST(Interpolation, CornersOnSnappingLattice) {
  const Camera camera = grazing_camera();
  const Mesh mesh = ground_quad(basis_of(camera));
  const glm::mat4 m = clip_matrix(camera, kWidth, kHeight, DepthMode::kReversed);
  for (const glm::vec3& p : mesh.positions) {
    const glm::vec4 c = transform_to_clip(m, p);
    const float r = 1.0f / c.w;
    const float x_ndc = c.x * r, y_ndc = c.y * r;
    const float xw = std::fma(x_ndc, kWidth * 0.5f, kWidth * 0.5f);
    const float yw = std::fma(-y_ndc, kHeight * 0.5f, kHeight * 0.5f);
    EXPECT_NEAR(xw, std::round(xw), 1e-3) << p.x << " " << p.z;
    EXPECT_NEAR(yw, std::round(yw), 1e-3) << p.x << " " << p.z;
    EXPECT_GT(c.w, 1.0f);  // all in front of the eye: no clipping
  }
}

// Perspective mode: uv within tolerance on every covered pixel.
TEST(Interpolation, PerspectiveUvMatchesRayPlaneIntersection) {
  const Camera camera = grazing_camera();
  const Basis b = basis_of(camera);
  const Mesh mesh = ground_quad(b);
  const Framebuffer fb = render(mesh, Interpolation::kPerspective);
  const UvReport r = uv_errors(mesh, fb, b);
  EXPECT_GT(r.covered, size_t(kWidth) * kHeight / 4);  // the quad fills a good part of the image
  EXPECT_LE(r.worst_ratio, 1.0) << "worst uv error, in tolerances";
}

// Affine mode shows the warp: somewhere the error exceeds 100 tolerances.
TEST(Interpolation, AffineUvVisiblyWrong) {
  const Camera camera = grazing_camera();
  const Basis b = basis_of(camera);
  const Mesh mesh = ground_quad(b);
  const Framebuffer fb = render(mesh, Interpolation::kAffine);
  const UvReport r = uv_errors(mesh, fb, b);
  EXPECT_GT(r.covered, size_t(kWidth) * kHeight / 4);
  EXPECT_GT(r.worst_ratio, 100.0) << "worst uv error, in tolerances";
}

// Depth AOV: the eye depth of the ray-plane intersection, within 1e-5
// relative, on every covered pixel; 0 elsewhere.
TEST(Interpolation, DepthMatchesAnalyticEyeDepth) {
  const Camera camera = grazing_camera();
  const Basis b = basis_of(camera);
  const Framebuffer fb = render(ground_quad(b), Interpolation::kPerspective);
  double worst = 0.0;
  float deepest = 0.0f;
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      const size_t p = size_t(j) * kWidth + size_t(i);
      if (fb.id[p] == kNoTriangle) {
        EXPECT_EQ(fb.depth[p], 0.0f);
        continue;
      }
      const double exact = cast(b, i + 0.5, j + 0.5).eye_depth;
      worst = std::max(worst, std::fabs(fb.depth[p] - exact) / exact);
      deepest = std::max(deepest, fb.depth[p]);
    }
  }
  EXPECT_LE(worst, 1e-5) << "worst relative depth error";
  EXPECT_GT(deepest, 10.0f);  // the far end really is far
}

// Barycentrics sum to 1. The AOV holds only (b1, b2), so b0 is measured,
// not implied: the same triangles with their corners rotated (v1, v2, v0)
// cover the same samples and report (b2, b0) there.
//
// Tolerance 2e-6 (about 34 times 2^-24, the float32 spacing just below 1).
// Each b_k is a float32 plane b_k / w, evaluated as v0 + a + b from vertex
// 0, times w = 1 / (1/w plane). At the far end of the quad (12 units) 1/w
// is an eighth of its value at the near vertex 0, so the plane terms cancel
// and each evaluation carries several ulps of relative error; four such
// evaluations enter the sum. Measured here: at most 1.03e-6, and above
// 1e-6 on only 7 pixels, all on the farthest rows. A screen-space (not
// perspective-correct) b, or one divided by the wrong 1/w, is off by 1e-2
// or more.
constexpr double kBarySumTolerance = 2e-6;

TEST(Interpolation, BarycentricsSumToOne) {
  const Camera camera = grazing_camera();
  const Mesh mesh = ground_quad(basis_of(camera));
  Mesh rotated = mesh;
  for (size_t t = 0; t < rotated.indices.size(); t += 3) {
    std::rotate(rotated.indices.begin() + long(t), rotated.indices.begin() + long(t) + 1,
                rotated.indices.begin() + long(t) + 3);
  }
  const Framebuffer a = render(mesh, Interpolation::kPerspective);
  const Framebuffer r = render(rotated, Interpolation::kPerspective);
  ASSERT_EQ(a.id, r.id);
  double worst_sum = 0.0, worst_b2 = 0.0;
  size_t covered = 0;
  for (size_t p = 0; p < a.pixel_count(); ++p) {
    if (a.id[p] == kNoTriangle) continue;
    ++covered;
    const double b1 = a.bary[2 * p], b2 = a.bary[2 * p + 1];
    const double b0 = r.bary[2 * p + 1];
    EXPECT_GE(b1, -kBarySumTolerance);
    EXPECT_GE(b2, -kBarySumTolerance);
    EXPECT_GE(b0, -kBarySumTolerance);
    worst_sum = std::max(worst_sum, std::fabs(b0 + b1 + b2 - 1.0));
    worst_b2 = std::max(worst_b2, std::fabs(double(r.bary[2 * p]) - b2));
    if (HasFailure()) break;
  }
  EXPECT_GT(covered, size_t(0));
  EXPECT_LE(worst_sum, kBarySumTolerance);
  EXPECT_LE(worst_b2, kBarySumTolerance);  // the rotated render's b1 is this one's b2
}

}  // namespace
}  // namespace catmull
