#include "scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "catmull/io/model.h"

namespace catmull::bench {

namespace {

constexpr float kAspect = float(kBenchWidth) / float(kBenchHeight);
constexpr float kSoupFovDeg = 45.0f;
constexpr float kCameraDistance = 5.0f;

// splitmix64: the same numbers on every standard library (the <random>
// distributions are implementation-defined).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform(float lo, float hi) {  // [lo, hi)
    return lo + (hi - lo) * float(double(next() >> 40) / double(1ull << 24));
  }

 private:
  uint64_t state_;
};

// At (0, 0, 5) looking at the origin, 45 degrees vertical, near 0.1, far 100.
Camera soup_camera() {
  Camera c;
  c.position = glm::vec3(0.0f, 0.0f, kCameraDistance);
  c.focal_point = glm::vec3(0.0f);
  c.view_angle_deg = kSoupFovDeg;
  c.near = 0.1f;
  c.far = 100.0f;
  return c;
}

// Half height of the view at eye distance d.
float half_height_at(float d) { return d * std::tan(glm::radians(kSoupFovDeg) * 0.5f); }

// World units per pixel at eye distance d.
float pixel_at(float d) { return 2.0f * half_height_at(d) / float(kBenchHeight); }

void add_triangle(Mesh& mesh, const glm::vec3 p[3], const glm::vec4& color) {
  const glm::vec3 cross = glm::cross(p[1] - p[0], p[2] - p[0]);
  const float len = glm::length(cross);
  const glm::vec3 n = len > 0.0f ? cross / len : glm::vec3(0.0f, 0.0f, 1.0f);
  for (int k = 0; k < 3; ++k) {
    mesh.indices.push_back(uint32_t(mesh.positions.size()));
    mesh.positions.push_back(p[k]);
    mesh.normals.push_back(n);
    mesh.colors.push_back(color);
  }
}

// `count` independent triangles, centres spread over the view (95% of it)
// at depths z in [-1, 1], vertices within [min_px, max_px] pixels of the
// centre (measured at the centre's depth), random colours and windings.
Scene make_soup(int count, float min_px, float max_px, uint64_t seed) {
  Rng rng(seed);
  Mesh mesh;
  mesh.name = "soup";
  mesh.positions.reserve(size_t(count) * 3);
  mesh.normals.reserve(size_t(count) * 3);
  mesh.colors.reserve(size_t(count) * 3);
  mesh.indices.reserve(size_t(count) * 3);
  for (int t = 0; t < count; ++t) {
    const float z = rng.uniform(-1.0f, 1.0f);
    const float d = kCameraDistance - z;
    const float hh = half_height_at(d) * 0.95f;
    const glm::vec3 c(rng.uniform(-hh * kAspect, hh * kAspect), rng.uniform(-hh, hh), z);
    const float r = rng.uniform(min_px, max_px) * pixel_at(d);
    glm::vec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const float a = rng.uniform(0.0f, 6.2831853f);
      p[k] = c + glm::vec3(r * std::cos(a), r * std::sin(a), rng.uniform(-0.2f, 0.2f) * r);
    }
    const glm::vec4 color(rng.uniform(0.2f, 1.0f), rng.uniform(0.2f, 1.0f), rng.uniform(0.2f, 1.0f), 1.0f);
    add_triangle(mesh, p, color);
  }
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

// A watertight indexed grid of cells_x x cells_y quads in the plane z = 0,
// 5% past every image edge, normal +z, colours a smooth gradient.
// Appends to `mesh` a grid of cells_x x cells_y cells facing the camera at
// eye distance d, 5% past every image edge.
void add_grid(Mesh& mesh, int cells_x, int cells_y, float d) {
  const float hh = half_height_at(d) * 1.05f;
  const float hw = hh * kAspect;
  const float z = kCameraDistance - d;
  const uint32_t first = uint32_t(mesh.positions.size());
  for (int j = 0; j <= cells_y; ++j) {
    for (int i = 0; i <= cells_x; ++i) {
      const float u = float(i) / float(cells_x), v = float(j) / float(cells_y);
      mesh.positions.emplace_back(-hw + 2.0f * hw * u, hh - 2.0f * hh * v, z);
      mesh.normals.emplace_back(0.0f, 0.0f, 1.0f);
      mesh.colors.emplace_back(0.2f + 0.8f * u, 0.2f + 0.8f * v, 0.6f, 1.0f);
    }
  }
  const uint32_t row = uint32_t(cells_x + 1);
  for (int j = 0; j < cells_y; ++j) {
    for (int i = 0; i < cells_x; ++i) {
      const uint32_t a = first + uint32_t(j) * row + uint32_t(i), b = a + 1, c = a + row, e = c + 1;
      // Counter-clockwise seen from +z (rows run downwards in y).
      mesh.indices.insert(mesh.indices.end(), {a, c, b, b, c, e});
    }
  }
}

Scene make_grid(int cells_x, int cells_y) {
  Mesh mesh;
  mesh.name = "grid";
  const size_t vertices = size_t(cells_x + 1) * size_t(cells_y + 1);
  mesh.positions.reserve(vertices);
  mesh.normals.reserve(vertices);
  mesh.colors.reserve(vertices);
  mesh.indices.reserve(size_t(cells_x) * size_t(cells_y) * 6);
  add_grid(mesh, cells_x, cells_y, kCameraDistance);
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

// `count` screen-filling quads facing the camera, the nearest first (eye
// distance 1, then every 0.1 further), so that all but the first fail the
// depth test.
Scene make_layers(int count) {
  Rng rng(50);
  Mesh mesh;
  mesh.name = "layers";
  for (int l = 0; l < count; ++l) {
    const float d = 1.0f + 0.1f * float(l);
    const float hh = half_height_at(d) * 1.05f, hw = hh * kAspect, z = kCameraDistance - d;
    const glm::vec4 color(rng.uniform(0.2f, 1.0f), rng.uniform(0.2f, 1.0f), rng.uniform(0.2f, 1.0f), 1.0f);
    const glm::vec3 q0(-hw, -hh, z), q1(hw, -hh, z), q2(hw, hh, z), q3(-hw, hh, z);
    const glm::vec3 t0[3] = {q0, q1, q2}, t1[3] = {q0, q2, q3};
    add_triangle(mesh, t0, color);
    add_triangle(mesh, t1, color);
  }
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

// A watertight UV sphere: `stacks` bands from pole to pole, `slices` around,
// one vertex at each pole, the seam shared (the last slice wraps to the
// first column). Counter-clockwise seen from outside.
Scene make_sphere(int stacks, int slices, float radius) {
  Mesh mesh;
  mesh.name = "sphere";
  const size_t vertices = 2 + size_t(stacks - 1) * size_t(slices);
  mesh.positions.reserve(vertices);
  mesh.normals.reserve(vertices);
  mesh.colors.reserve(vertices);
  mesh.indices.reserve(size_t(slices) * size_t(stacks - 1) * 6);
  auto add_vertex = [&](const glm::vec3& n) {
    mesh.positions.push_back(radius * n);
    mesh.normals.push_back(n);
    mesh.colors.emplace_back(0.2f + 0.4f * (n.x + 1.0f), 0.2f + 0.4f * (n.y + 1.0f), 0.6f, 1.0f);
  };
  add_vertex(glm::vec3(0.0f, 1.0f, 0.0f));  // 0: north pole
  for (int j = 1; j < stacks; ++j) {
    const float theta = 3.14159265f * float(j) / float(stacks);
    for (int i = 0; i < slices; ++i) {
      const float phi = 6.2831853f * float(i) / float(slices);
      add_vertex(glm::vec3(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi)));
    }
  }
  add_vertex(glm::vec3(0.0f, -1.0f, 0.0f));  // last: south pole
  const uint32_t south = uint32_t(vertices - 1);
  auto ring = [&](int j, int i) { return 1u + uint32_t(j - 1) * uint32_t(slices) + uint32_t(i % slices); };
  for (int i = 0; i < slices; ++i) mesh.indices.insert(mesh.indices.end(), {0u, ring(1, i), ring(1, i + 1)});
  for (int j = 1; j + 1 < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      const uint32_t a = ring(j, i), b = ring(j, i + 1), c = ring(j + 1, i), d = ring(j + 1, i + 1);
      mesh.indices.insert(mesh.indices.end(), {a, c, b, b, c, d});
    }
  }
  for (int i = 0; i < slices; ++i)
    mesh.indices.insert(mesh.indices.end(), {ring(stacks - 1, i), south, ring(stacks - 1, i + 1)});
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return scene;
}

BenchScene finish(std::string name, Scene scene, Camera camera) {
  BenchScene b;
  b.name = std::move(name);
  b.triangles = scene.triangle_count();
  b.scene = std::move(scene);
  b.camera = camera;
  return b;
}

}  // namespace

const std::vector<std::string>& scene_names() {
  static const std::vector<std::string> kNames = {"builtin",       "soup_tiny_1m", "soup_small_100k",
                                                  "soup_large_1k", "grid",         "layers_50",
                                                  "engine"};
  return kNames;
}

Result<BenchScene> make_scene(const std::string& name, const std::string& model_path) {
  if (name == "builtin") {
    Scene scene = make_builtin_scene();
    const Camera camera = scene.camera.value_or(Camera{});
    return finish(name, std::move(scene), camera);
  }
  if (name == "soup_tiny_1m") return finish(name, make_soup(1'000'000, 0.2f, 0.7f, 1), soup_camera());
  if (name == "soup_small_100k") return finish(name, make_soup(100'000, 2.0f, 20.0f, 2), soup_camera());
  if (name == "soup_large_1k") return finish(name, make_soup(1'000, 100.0f, 700.0f, 3), soup_camera());
  // 192 x 108 cells: 10 x 10 pixel quads, 41,472 triangles.
  if (name == "grid") return finish(name, make_grid(192, 108), soup_camera());
  if (name == "layers_50") return finish(name, make_layers(50), soup_camera());
  if (name == "engine") {
    Result<io::ImportResult> loaded = io::load_model(model_path);
    if (!loaded) return make_error("scene engine skipped: " + loaded.error().message);
    Scene scene = std::move(loaded.value().scene);
    const Camera camera = frame_bounds(scene.bounds(), kAspect);
    return finish(name, std::move(scene), camera);
  }
  return make_error("unknown scene '" + name + "'");
}

BenchScene make_scale_grid(size_t triangles) {
  // cells_x / cells_y = 16 / 9 and 2 cells_x cells_y = triangles, rounded.
  const double cells = std::max(double(triangles) / 2.0, 1.0);
  const int cells_y = std::max(1, int(std::lround(std::sqrt(cells * 9.0 / 16.0))));
  const int cells_x = std::max(1, int(std::lround(cells / double(cells_y))));
  return finish("grid", make_grid(cells_x, cells_y), soup_camera());
}

BenchScene make_scale_layers(size_t triangles) {
  // 480 x 270 cells of 4 x 4 pixels a layer (259,200 triangles), layers
  // front to back from eye distance 2 in steps of 0.05.
  constexpr int kCellsX = 480, kCellsY = 270;
  constexpr size_t kPerLayer = size_t(2) * kCellsX * kCellsY;
  const int layers = std::max(1, int(std::lround(double(triangles) / double(kPerLayer))));
  Mesh mesh;
  mesh.name = "layers";
  const size_t vertices = size_t(layers) * (kCellsX + 1) * (kCellsY + 1);
  mesh.positions.reserve(vertices);
  mesh.normals.reserve(vertices);
  mesh.colors.reserve(vertices);
  mesh.indices.reserve(size_t(layers) * kPerLayer * 3);
  for (int l = 0; l < layers; ++l) add_grid(mesh, kCellsX, kCellsY, 2.0f + 0.05f * float(l));
  Scene scene;
  scene.meshes.push_back(std::move(mesh));
  return finish("layers", std::move(scene), soup_camera());
}

BenchScene make_scale_sphere(size_t triangles) {
  // 2 slices (stacks - 1) triangles with slices = 2 stacks.
  const int stacks = std::max(3, int(std::lround(0.5 + std::sqrt(0.25 + double(triangles) / 4.0))));
  return finish("sphere", make_sphere(stacks, 2 * stacks, 1.8f), soup_camera());
}

}  // namespace catmull::bench
