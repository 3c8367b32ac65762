// Materials at shading time: a mesh's material with its textures resolved
// and its samplers final (set up once per mesh per frame), and the per-
// fragment evaluation of glTF metallic-roughness on top of shade_pbr.
#pragma once

#include <glm/glm.hpp>

#include "catmull/options.h"
#include "catmull/scene.h"
#include "catmull/texture.h"
#include "shading/pbr.h"
#include "shading/shading.h"

namespace catmull::detail {

struct BoundTexture {
  const Texture* texture = nullptr;
  SamplerState sampler;
  float scale = 1.0f;
  explicit operator bool() const { return texture != nullptr; }
  glm::vec4 sample(glm::vec2 uv, glm::vec2 dx, glm::vec2 dy) const {
    return texture->sample(uv, dx, dy, sampler);
  }
};

struct MaterialBinding {
  const Material* material = nullptr;
  BoundTexture base_color, metallic_roughness, normal, occlusion, emissive;
  bool has_tangents = false;
  bool alpha_mask = false;     // AlphaMode::kMask: discard below alpha_cutoff
  bool transparent = false;    // blended (AlphaMode::kBlend or RenderOptions::blend): no depth write, no AOVs
  BlendMode blend = BlendMode::kAlpha;
  bool needs_uv_derivatives = false;
};

// Resolves `mesh`'s material against scene.textures (validated already),
// with options.texture_filter / anisotropy applied to every sampler.
MaterialBinding bind_material(const Mesh& mesh, const Scene& scene, const RenderOptions& options);

// Texture coordinates and their change per pixel in x and y, from the 2x2
// quad the fragment belongs to.
struct UvFrame {
  glm::vec2 uv{0.0f};
  glm::vec2 dx{0.0f};
  glm::vec2 dy{0.0f};
};

// The glTF material at one fragment: metallic-roughness, normal map,
// occlusion, emissive. `var` holds the interpolated varyings, `base` the
// base colour with its texture already applied.
glm::vec3 shade_material_pbr(const MaterialBinding& m, const float* var, const glm::vec4& base,
                             const UvFrame& uv, bool back_facing, const Lighting& lighting);

}  // namespace catmull::detail
