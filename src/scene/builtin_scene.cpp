// The built-in scene: what catmull renders with no model file. Each object is
// there to exercise one part of the contract (conventions.md): a floor that
// recedes to the horizon (perspective-correct interpolation, aliasing), a
// curved shaded surface, interpenetrating solids (the depth test) and a
// coplanar pair (polygon offset). World units, +Y up, the floor at y = 0.
#include "catmull/builtin_scene.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>
#include <vector>

#include "catmull/texture.h"

namespace catmull {
namespace {

// Floor: kFloorChecks x kFloorChecks quads of kCheckSize units, centred on
// the origin: 400 x 400 units, 80 000 triangles. Its colour is a mipmapped
// checkerboard texture, one period per 2 x 2 quads, so that trilinear
// filtering and perspective-correct interpolation show at the horizon.
constexpr int kFloorChecks = 200;
constexpr float kCheckSize = 2.0f;
constexpr int kCheckTexels = 32;        // texels per check; the texture is 2 x 2 checks
constexpr uint8_t kCheckLightSrgb = 231;  // linear 0.8, sRGB-encoded
constexpr uint8_t kCheckDarkSrgb = 89;    // linear 0.1

constexpr int kTeapotSegments = 12;
constexpr glm::vec4 kTeapotColor{0.8f, 0.22f, 0.06f, 1.0f};  // warm red-orange

constexpr glm::vec4 kBoxAColor{0.1f, 0.35f, 0.8f, 1.0f};  // blue
constexpr glm::vec4 kBoxBColor{0.2f, 0.7f, 0.25f, 1.0f};  // green

constexpr glm::vec4 kCoplanarBackColor{0.9f, 0.75f, 0.1f, 1.0f};   // yellow
constexpr glm::vec4 kCoplanarFrontColor{0.55f, 0.2f, 0.8f, 1.0f};  // purple
constexpr float kCoplanarZ = -1.0f;  // the plane both quads lie in, facing +z

// Appends the quad a b c d (counter-clockwise seen from the side `normal`
// points to) as the triangles a b c and a c d, with its own four vertices.
void add_quad(Mesh& mesh, const std::array<glm::vec3, 4>& corners, const glm::vec3& normal,
              const glm::vec4* color) {
  const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
  for (const glm::vec3& corner : corners) {
    mesh.positions.push_back(corner);
    mesh.normals.push_back(normal);
    if (color) mesh.colors.push_back(*color);
  }
  mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

std::shared_ptr<const Texture> make_checker_texture() {
  constexpr int side = 2 * kCheckTexels;
  std::vector<uint8_t> rgba(size_t(side) * side * 4);
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const bool light = (x / kCheckTexels + y / kCheckTexels) % 2 == 0;
      uint8_t* t = &rgba[(size_t(y) * side + size_t(x)) * 4];
      t[0] = t[1] = t[2] = light ? kCheckLightSrgb : kCheckDarkSrgb;
      t[3] = 255;
    }
  }
  return make_texture(side, side, rgba.data(), ColorSpace::kSrgb);
}

// `texture`: the checkerboard's index in Scene::textures.
Mesh make_floor(int texture) {
  Mesh mesh;
  mesh.name = "floor";
  mesh.material.base_color = glm::vec4(1.0f);
  mesh.material.base_color_texture.texture = texture;  // repeat, trilinear
  const size_t checks = static_cast<size_t>(kFloorChecks) * kFloorChecks;
  mesh.positions.reserve(checks * 4);
  mesh.normals.reserve(checks * 4);
  mesh.uvs.reserve(checks * 4);
  mesh.indices.reserve(checks * 6);
  const float origin = -0.5f * kFloorChecks * kCheckSize;
  const glm::vec3 up(0.0f, 1.0f, 0.0f);
  for (int row = 0; row < kFloorChecks; ++row) {
    const float z0 = origin + static_cast<float>(row) * kCheckSize;
    const float z1 = z0 + kCheckSize;
    for (int column = 0; column < kFloorChecks; ++column) {
      const float x0 = origin + static_cast<float>(column) * kCheckSize;
      const float x1 = x0 + kCheckSize;
      // Seen from above (+y), x0z0 -> x0z1 -> x1z1 -> x1z0 is counter-clockwise.
      const std::array<glm::vec3, 4> corners = {glm::vec3(x0, 0.0f, z0), glm::vec3(x0, 0.0f, z1),
                                                glm::vec3(x1, 0.0f, z1), glm::vec3(x1, 0.0f, z0)};
      add_quad(mesh, corners, up, nullptr);
      // One texture period per 2 x 2 quads: uv = world xz / (2 check sizes).
      for (const glm::vec3& c : corners) mesh.uvs.push_back(glm::vec2(c.x, c.z) / (2.0f * kCheckSize));
    }
  }
  return mesh;
}

// A box centred on `center` with `half` extents along its own axes, turned by
// `yaw` radians about +y: 6 faces of 2 triangles, each face with its
// own vertices and normal, counter-clockwise from outside.
void add_box(Mesh& mesh, const glm::vec3& center, const glm::vec3& half, float yaw,
             const glm::vec4& color) {
  const float c = std::cos(yaw);
  const float s = std::sin(yaw);
  // Rotation about +y: x' = c x + s z, z' = -s x + c z.
  auto turn = [&](const glm::vec3& v) {
    return glm::vec3(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
  };
  for (int axis = 0; axis < 3; ++axis) {
    for (float sign : {1.0f, -1.0f}) {
      glm::vec3 n(0.0f);
      n[axis] = sign;
      // u x v = n: the cyclic successors of the axis, swapped on the - side.
      glm::vec3 u(0.0f);
      glm::vec3 v(0.0f);
      u[(axis + 1) % 3] = 1.0f;
      v[(axis + 2) % 3] = 1.0f;
      if (sign < 0.0f) std::swap(u, v);
      const glm::vec3 face = n * half;
      const glm::vec3 du = u * half;
      const glm::vec3 dv = v * half;
      add_quad(mesh,
               {center + turn(face - du - dv), center + turn(face + du - dv),
                center + turn(face + du + dv), center + turn(face - du + dv)},
               turn(n), &color);
    }
  }
}

Mesh make_boxes() {
  Mesh mesh;
  mesh.name = "boxes";
  // A 1.5-unit cube on the floor, and a taller box turned 45 degrees whose
  // vertical edges poke out through the cube's front and right faces.
  add_box(mesh, glm::vec3(4.4f, 0.75f, 0.0f), glm::vec3(0.75f), 0.0f, kBoxAColor);
  add_box(mesh, glm::vec3(5.05f, 1.0f, 0.15f), glm::vec3(0.6f, 1.0f, 0.6f),
          std::numbers::pi_v<float> / 4.0f, kBoxBColor);
  return mesh;
}

// A vertical quad in the plane z = kCoplanarZ, facing +z (the camera).
Mesh make_upright_quad(const char* name, float x0, float x1, float y0, float y1,
                       const glm::vec4& color) {
  Mesh mesh;
  mesh.name = name;
  mesh.material.base_color = color;
  const float z = kCoplanarZ;
  add_quad(mesh,
           {glm::vec3(x0, y0, z), glm::vec3(x1, y0, z), glm::vec3(x1, y1, z), glm::vec3(x0, y1, z)},
           glm::vec3(0.0f, 0.0f, 1.0f), nullptr);
  return mesh;
}

}  // namespace

Scene make_builtin_scene() {
  Scene scene;
  scene.textures.push_back(make_checker_texture());
  scene.meshes.push_back(make_floor(0));

  Mesh teapot = make_teapot(kTeapotSegments);
  teapot.material.base_color = kTeapotColor;
  scene.meshes.push_back(std::move(teapot));

  scene.meshes.push_back(make_boxes());

  scene.meshes.push_back(
      make_upright_quad("coplanar_back", -6.2f, -4.0f, 0.0f, 2.0f, kCoplanarBackColor));
  Mesh front = make_upright_quad("coplanar_front", -5.4f, -3.6f, 0.7f, 2.6f, kCoplanarFrontColor);
  // Pulls towards the eye (negative), so it wins where the two overlap.
  front.polygon_offset = PolygonOffset{-1.0f, -1.0f};
  scene.meshes.push_back(std::move(front));

  Camera camera;
  camera.position = glm::vec3(0.0f, 3.5f, 11.0f);
  camera.focal_point = glm::vec3(0.0f, 1.2f, 0.0f);
  camera.view_up = glm::vec3(0.0f, 1.0f, 0.0f);
  camera.view_angle_deg = 40.0f;
  camera.near = 0.05f;
  camera.far = 1000.0f;
  scene.camera = camera;
  return scene;
}

}  // namespace catmull
