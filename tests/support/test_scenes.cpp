// Scene generators shared by the test programs. Every random number comes
// from std::mt19937 (whose output sequence the standard fixes) through the
// conversions below, never from std::uniform_*_distribution (whose results
// differ between standard libraries), and never two draws as arguments of
// one call (whose order is unspecified), so a seed gives the same scene
// everywhere.
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <utility>

namespace catmull::test {

namespace {

class Rng {
 public:
  explicit Rng(uint32_t seed) : gen_(seed) {}
  // Uniform in [0, 1), 24 random bits: exact in float.
  float unit() { return float(gen_() >> 8) * 0x1p-24f; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * unit(); }
  bool coin() { return (gen_() >> 31) != 0; }
  // Uniform in [0, n).
  uint32_t below(uint32_t n) { return uint32_t((uint64_t(gen_()) * n) >> 32); }
  glm::vec3 in_cube() { return {uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)}; }

 private:
  std::mt19937 gen_;
};

// soup_camera(): eye at z = 5 looking down -z, 45 degrees vertical field.
constexpr float kSoupEyeZ = 5.0f;
constexpr float kSoupFovDeg = 45.0f;
// The soups are placed for a 16:9 image of about 720 rows; other sizes see
// the same triangles, a little larger or smaller on screen.
constexpr float kSoupAspect = 16.0f / 9.0f;
constexpr float kSoupRows = 720.0f;

const float kTanHalfFov = std::tan(kSoupFovDeg * 0.5f * std::numbers::pi_v<float> / 180.0f);

// Half the visible height, in world units, at eye distance d.
float half_height_at(float d) { return d * kTanHalfFov; }
// One pixel, in world units, at eye distance d.
float pixel_at(float d) { return 2.0f * half_height_at(d) / kSoupRows; }

// A point at eye distance d whose screen position is (sx, sy) in units of
// the half screen (|s| <= 1 on screen).
glm::vec3 at_screen(float d, float sx, float sy) {
  const float h = half_height_at(d);
  return {sx * h * kSoupAspect, sy * h, kSoupEyeZ - d};
}

struct Tri {
  glm::vec3 p[3];
};

// Three corners around `centre`, each within `size` of it along each axis.
Tri blob(Rng& rng, const glm::vec3& centre, float size) {
  return {{centre + size * rng.in_cube(), centre + size * rng.in_cube(),
           centre + size * rng.in_cube()}};
}

Tri tiny_triangle(Rng& rng) {
  const float d = rng.uniform(2.0f, 30.0f);
  const float sx = rng.uniform(-1, 1);
  const float sy = rng.uniform(-1, 1);
  const glm::vec3 c = at_screen(d, sx, sy);
  return blob(rng, c, rng.uniform(0.1f, 1.0f) * pixel_at(d));
}

Tri small_triangle(Rng& rng) {
  const float d = rng.uniform(2.0f, 30.0f);
  const float sx = rng.uniform(-1, 1);
  const float sy = rng.uniform(-1, 1);
  const glm::vec3 c = at_screen(d, sx, sy);
  return blob(rng, c, rng.uniform(1.0f, 10.0f) * pixel_at(d));
}

Tri large_triangle(Rng& rng) {
  const float d = rng.uniform(3.0f, 40.0f);
  const float sx = rng.uniform(-1, 1);
  const float sy = rng.uniform(-1, 1);
  const glm::vec3 c = at_screen(d, sx, sy);
  return blob(rng, c, rng.uniform(0.5f, 4.0f) * 2.0f * half_height_at(d));
}

// Long (a fifth of the screen to 1.5 screens) and 0.001 to 0.5 pixel thick.
Tri sliver_triangle(Rng& rng) {
  const float d = rng.uniform(2.0f, 30.0f);
  const float sx = rng.uniform(-1, 1);
  const float sy = rng.uniform(-1, 1);
  const glm::vec3 c = at_screen(d, sx, sy);
  const float angle = rng.uniform(0.0f, 2.0f * std::numbers::pi_v<float>);
  const glm::vec3 along(std::cos(angle), std::sin(angle), rng.uniform(-0.3f, 0.3f));
  const glm::vec3 across(-std::sin(angle), std::cos(angle), 0.0f);
  const float length = rng.uniform(0.2f, 1.5f) * 2.0f * half_height_at(d);
  const float width = std::exp2(rng.uniform(-10.0f, -1.0f)) * pixel_at(d);
  const float t = rng.uniform(-0.5f, 0.5f);
  return {{c - 0.5f * length * along, c + 0.5f * length * along,
           c + t * length * along + width * across}};
}

// Centres up to 120 half-screens away (the guard band is about 45 of them
// at 720 rows), sizes up to 20 screens: partly visible, wholly outside, or
// reaching past the guard band.
Tri offscreen_triangle(Rng& rng) {
  const float d = rng.uniform(2.0f, 40.0f);
  const float reach = std::exp2(rng.uniform(0.0f, 7.0f));  // 1 .. 128
  const float sign = rng.coin() ? 1.0f : -1.0f;
  const float sx = sign * rng.uniform(0.8f, 1.0f) * reach;
  const float sy = rng.uniform(-1.0f, 1.0f) * reach;
  const glm::vec3 c = rng.coin() ? at_screen(d, sx, sy) : at_screen(d, sy, sx);
  const float size = std::exp2(rng.uniform(-6.0f, 4.3f)) * 2.0f * half_height_at(d);
  return blob(rng, c, size);
}

// Centres from 2 units behind the eye to 3 in front (near is 0.1), sizes
// 0.3 to 5 units: crossing the near plane, or wholly behind the eye.
Tri near_plane_triangle(Rng& rng) {
  const float d = rng.uniform(-2.0f, 3.0f);
  const float x = rng.uniform(-1.5f, 1.5f);
  const float y = rng.uniform(-1.0f, 1.0f);
  const glm::vec3 c(x, y, kSoupEyeZ - d);
  return blob(rng, c, rng.uniform(0.3f, 5.0f));
}

Tri triangle_of(SoupKind kind, Rng& rng) {
  switch (kind) {
    case SoupKind::kTiny: return tiny_triangle(rng);
    case SoupKind::kSmall: return small_triangle(rng);
    case SoupKind::kLarge: return large_triangle(rng);
    case SoupKind::kSliver: return sliver_triangle(rng);
    case SoupKind::kOffscreen: return offscreen_triangle(rng);
    case SoupKind::kNearPlane: return near_plane_triangle(rng);
    case SoupKind::kMixed: break;
  }
  // Mixed: mostly cheap kinds, a few large ones (each covers the screen).
  const uint32_t pick = rng.below(100);
  if (pick < 30) return tiny_triangle(rng);
  if (pick < 55) return small_triangle(rng);
  if (pick < 75) return sliver_triangle(rng);
  if (pick < 90) return offscreen_triangle(rng);
  if (pick < 98) return near_plane_triangle(rng);
  return large_triangle(rng);
}

}  // namespace

Mesh make_jittered_grid(int cells_x, int cells_y, uint32_t seed, float jitter) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "jittered_grid";
  constexpr float kSpan = 1.2f;
  const float cell_w = 2.0f * kSpan / float(cells_x);
  const float cell_h = 2.0f * kSpan / float(cells_y);
  mesh.positions.reserve(size_t(cells_x + 1) * size_t(cells_y + 1));
  for (int j = 0; j <= cells_y; ++j) {
    for (int i = 0; i <= cells_x; ++i) {
      float x = -kSpan + float(i) * cell_w;
      float y = -kSpan + float(j) * cell_h;
      if (i == cells_x) x = kSpan;
      if (j == cells_y) y = kSpan;
      if (i > 0 && i < cells_x) x += rng.uniform(-jitter, jitter) * cell_w;
      if (j > 0 && j < cells_y) y += rng.uniform(-jitter, jitter) * cell_h;
      // Smooth, inside (-1, 1): |z| <= 0.8.
      const float z = 0.5f * std::sin(1.7f * x + 0.4f) * std::cos(1.3f * y) + 0.3f * std::sin(2.1f * y);
      mesh.positions.emplace_back(x, y, z);
    }
  }
  mesh.indices.reserve(size_t(cells_x) * size_t(cells_y) * 6);
  // Doubled signed area of (a, b, c) in cell units. A jitter near half a
  // cell can make one diagonal of a quad fold a triangle over (or leave a
  // needle that snapping to 1/256 pixel could turn over): the jittered
  // quad itself is always simple (its edges stay in disjoint bands), so at
  // least one diagonal gives two well-shaped triangles.
  const double cell_area = double(cell_w) * double(cell_h);
  auto area = [&](uint32_t a, uint32_t b, uint32_t c) {
    const glm::dvec2 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
    return ((pb.x - pa.x) * (pc.y - pa.y) - (pc.x - pa.x) * (pb.y - pa.y)) / cell_area;
  };
  constexpr double kMinArea = 0.02;  // doubled, in cells: not a needle
  const uint32_t row = uint32_t(cells_x + 1);
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (rng.coin()) std::swap(b, c);  // random winding
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  };
  for (int j = 0; j < cells_y; ++j) {
    for (int i = 0; i < cells_x; ++i) {
      const uint32_t v00 = uint32_t(j) * row + uint32_t(i);
      const uint32_t v10 = v00 + 1, v01 = v00 + row, v11 = v01 + 1;
      // Quality of each split: its smaller triangle (counter-clockwise).
      const double q_main = std::min(area(v00, v10, v11), area(v00, v11, v01));
      const double q_anti = std::min(area(v00, v10, v01), area(v10, v11, v01));
      bool main_diagonal = rng.coin();  // random where both are good
      if (q_main < kMinArea || q_anti < kMinArea) main_diagonal = q_main > q_anti;
      if (main_diagonal) {  // diagonal v00 - v11
        add(v00, v10, v11);
        add(v00, v11, v01);
      } else {  // diagonal v10 - v01
        add(v00, v10, v01);
        add(v10, v11, v01);
      }
    }
  }
  return mesh;
}

Mesh make_soup(SoupKind kind, int count, uint32_t seed) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "soup";
  mesh.positions.reserve(size_t(count) * 3);
  mesh.colors.reserve(size_t(count) * 3);
  mesh.uvs.reserve(size_t(count) * 3);
  mesh.indices.reserve(size_t(count) * 3);
  for (int t = 0; t < count; ++t) {
    const Tri tri = triangle_of(kind, rng);
    for (const glm::vec3& p : tri.p) {
      mesh.indices.push_back(uint32_t(mesh.positions.size()));
      mesh.positions.push_back(p);
      // Braced lists evaluate left to right: the same values on every compiler.
      mesh.colors.push_back(glm::vec4{rng.unit(), rng.unit(), rng.unit(), 1.0f});
      mesh.uvs.push_back(glm::vec2{rng.unit(), rng.unit()});
    }
  }
  return mesh;
}

Camera soup_camera() {
  Camera camera;
  camera.position = glm::vec3(0.0f, 0.0f, kSoupEyeZ);
  camera.focal_point = glm::vec3(0.0f);
  camera.view_up = glm::vec3(0.0f, 1.0f, 0.0f);
  camera.view_angle_deg = kSoupFovDeg;
  camera.near = 0.1f;
  camera.far = 100.0f;
  return camera;
}

Framebuffer render_all_aovs(const Scene& scene, const Camera& camera, RenderOptions options) {
  options.aovs = kAovAll;
  Framebuffer fb;
  Renderer renderer;
  const Result<RenderStats> result = renderer.render(scene, camera, options, fb);
  if (!result) ADD_FAILURE() << "render failed: " << result.error().message;
  return fb;
}

}  // namespace catmull::test
