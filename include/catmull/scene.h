// catmull/scene.h: what the renderer draws. Meshes are triangle lists in
// world space (node transforms already applied); the triangle id of a
// triangle is its index in the flattened scene: meshes in order, then
// triangles in index order (conventions.md, "triangle id").
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/camera.h"

namespace catmull {

// glPolygonOffset(factor, units): offset = factor * DZ + units * r
// (conventions.md, "Polygon offset"). Positive values push the surface away
// from the eye, in both depth modes.
struct PolygonOffset {
  float factor = 0.0f;
  float units = 0.0f;
};

struct Material {
  // Linear RGBA. Used where the mesh has no vertex colours; unset means
  // 0.75 grey (conventions.md, "headlight Blinn-Phong").
  std::optional<glm::vec4> base_color;
};

struct Mesh {
  std::string name;
  std::vector<glm::vec3> positions;  // world space
  std::vector<glm::vec3> normals;    // empty, or one per position (world space)
  std::vector<glm::vec4> colors;     // empty, or one per position; linear RGBA
  std::vector<glm::vec2> uvs;        // empty, or one per position
  std::vector<uint32_t> indices;     // three per triangle, counter-clockwise front
  Material material;
  PolygonOffset polygon_offset;

  size_t triangle_count() const { return indices.size() / 3; }
};

struct Bounds {
  glm::vec3 min{0.0f};
  glm::vec3 max{0.0f};
  bool empty = true;
  glm::vec3 center() const { return (min + max) * 0.5f; }
  float radius() const { return glm::length(max - min) * 0.5f; }
};

struct Scene {
  std::vector<Mesh> meshes;
  // A camera that comes with the scene (the built-in scene has one); the CLI
  // uses it when no --camera-* flag is given, else it frames the bounds.
  std::optional<Camera> camera;

  size_t triangle_count() const;
  // Bounds of the finite positions that triangles reference.
  Bounds bounds() const;
};

}  // namespace catmull
