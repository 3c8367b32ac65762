// catmull/scene.h: what the renderer draws. Meshes are triangle lists in
// world space (node transforms already applied); the triangle id of a
// triangle is its index in the flattened scene: meshes in order, then
// triangles in index order (conventions.md, "triangle id").
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/blend.h"
#include "catmull/camera.h"
#include "catmull/texture.h"

namespace catmull {

// glPolygonOffset(factor, units): offset = factor * DZ + units * r
// (conventions.md, "Polygon offset"). Positive values push the surface away
// from the eye, in both depth modes.
struct PolygonOffset {
  float factor = 0.0f;
  float units = 0.0f;
};

// A texture used by a material slot: which scene texture, which uv set, how
// it is sampled. texture < 0: none.
struct TextureRef {
  int texture = -1;        // index into Scene::textures
  int texcoord = 0;        // uv set (only set 0 is carried so far)
  SamplerState sampler;
  float scale = 1.0f;      // normalTexture.scale / occlusionTexture.strength
  bool valid() const { return texture >= 0; }
};

enum class AlphaMode { kOpaque, kMask, kBlend };

struct Material {
  std::string name;
  // Linear RGBA. Used where the mesh has no vertex colours; unset means
  // 0.75 grey (conventions.md, "headlight Blinn-Phong"). glTF's
  // baseColorFactor, MTL's Kd.
  std::optional<glm::vec4> base_color;
  TextureRef base_color_texture;       // sRGB colour texture, multiplies base_color
  // glTF metallic-roughness: set when the material came from glTF (or
  // another PBR source). Otherwise the classic diffuse/specular terms below.
  bool pbr = false;
  float metallic = 1.0f;
  float roughness = 1.0f;
  TextureRef metallic_roughness_texture;  // linear: G roughness, B metallic
  TextureRef normal_texture;              // linear, tangent space
  TextureRef occlusion_texture;           // linear, R
  glm::vec3 emissive{0.0f};
  TextureRef emissive_texture;            // sRGB
  AlphaMode alpha_mode = AlphaMode::kOpaque;
  float alpha_cutoff = 0.5f;
  BlendMode blend = BlendMode::kAlpha;  // the equation of kBlend
  bool double_sided = false;
  // Classic (OBJ/MTL): Ks and Ns.
  glm::vec3 specular{0.0f};
  float shininess = 0.0f;

  bool has_textures() const {
    return base_color_texture.valid() || metallic_roughness_texture.valid() ||
           normal_texture.valid() || occlusion_texture.valid() || emissive_texture.valid();
  }
};

struct Mesh {
  std::string name;
  std::vector<glm::vec3> positions;  // world space
  std::vector<glm::vec3> normals;    // empty, or one per position (world space)
  std::vector<glm::vec4> colors;     // empty, or one per position; linear RGBA
  std::vector<glm::vec2> uvs;        // empty, or one per position; (0, 0) = top-left texel (glTF)
  std::vector<glm::vec4> tangents;   // empty, or one per position: xyz, w = bitangent sign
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
  std::vector<std::shared_ptr<const Texture>> textures;  // shared, immutable, mipmapped once
  // Cameras the file defines (glTF), in file order.
  std::vector<Camera> cameras;
  // A camera that comes with the scene (the built-in scene has one); the CLI
  // uses it when no --camera-* flag is given, else it frames the bounds.
  std::optional<Camera> camera;

  size_t triangle_count() const;
  // Bounds of the finite positions that triangles reference.
  Bounds bounds() const;
};

}  // namespace catmull
