#include "shading/material.h"

#include <algorithm>
#include <cmath>

#include "geometry/vertex_stage.h"

namespace catmull::detail {

namespace {

BoundTexture bind(const TextureRef& ref, const Scene& scene, const RenderOptions& options) {
  BoundTexture b;
  if (!ref.valid() || size_t(ref.texture) >= scene.textures.size()) return b;
  b.texture = scene.textures[size_t(ref.texture)].get();
  b.sampler = ref.sampler;
  if (options.texture_filter) b.sampler.filter = *options.texture_filter;
  if (options.anisotropy > 1) b.sampler.max_anisotropy = options.anisotropy;
  b.scale = ref.scale;
  return b;
}

}  // namespace

MaterialBinding bind_material(const Mesh& mesh, const Scene& scene, const RenderOptions& options) {
  MaterialBinding m;
  const Material& mat = mesh.material;
  m.material = &mat;
  m.base_color = bind(mat.base_color_texture, scene, options);
  m.metallic_roughness = bind(mat.metallic_roughness_texture, scene, options);
  m.normal = bind(mat.normal_texture, scene, options);
  m.occlusion = bind(mat.occlusion_texture, scene, options);
  m.emissive = bind(mat.emissive_texture, scene, options);
  m.has_tangents = !mesh.tangents.empty();
  // --blend makes every mesh transparent (with its equation); otherwise
  // glTF alphaMode BLEND does, with the material's.
  m.transparent = options.blend.has_value() || mat.alpha_mode == AlphaMode::kBlend;
  m.blend = options.blend.value_or(mat.blend);
  m.alpha_mask = !m.transparent && mat.alpha_mode == AlphaMode::kMask;
  m.needs_uv_derivatives = m.base_color || m.metallic_roughness || m.normal || m.occlusion || m.emissive;
  return m;
}

glm::vec3 shade_material_pbr(const MaterialBinding& m, const float* var, const glm::vec4& base,
                             const UvFrame& uv, bool back_facing, const Lighting& lighting) {
  const Material& mat = *m.material;
  PbrSurface s;
  s.base_color = glm::vec3(base);
  if (mat.pbr) {
    s.metallic = mat.metallic;
    s.roughness = mat.roughness;
  } else {
    // Classic materials: a dielectric whose roughness follows the Phong
    // exponent (Ns), roughness = sqrt(2 / (Ns + 2)) (no Ns: matte), and
    // whose specular reflectance is Ks (none: glTF's 0.04).
    s.metallic = 0.0f;
    s.roughness = mat.shininess > 0.0f ? std::sqrt(2.0f / (mat.shininess + 2.0f)) : 1.0f;
    // Ks is the specular colour: the reflectance at normal incidence.
    if (mat.specular != glm::vec3(0.0f)) s.dielectric_f0 = glm::clamp(mat.specular, 0.0f, 1.0f);
  }
  if (m.metallic_roughness) {
    const glm::vec4 t = m.metallic_roughness.sample(uv.uv, uv.dx, uv.dy);
    s.roughness *= t.g;
    s.metallic *= t.b;
  }
  if (m.occlusion) {
    const float o = m.occlusion.sample(uv.uv, uv.dx, uv.dy).r;
    s.occlusion = 1.0f + m.occlusion.scale * (o - 1.0f);
  }
  s.emissive = mat.emissive;
  if (m.emissive) s.emissive *= glm::vec3(m.emissive.sample(uv.uv, uv.dx, uv.dy));

  glm::vec3 n = safe_normalize(glm::vec3(var[kVarNormal], var[kVarNormal + 1], var[kVarNormal + 2]));
  if (m.normal && m.has_tangents) {
    // Tangent-space normal map: n' = normalize(T x + B y + N z), with the
    // map's xy scaled by normalTexture.scale (glTF).
    glm::vec3 t(var[kVarTangent], var[kVarTangent + 1], var[kVarTangent + 2]);
    t = safe_normalize(t - n * glm::dot(n, t));
    const float sign = var[kVarTangent + 3] < 0.0f ? -1.0f : 1.0f;
    const glm::vec3 b = glm::cross(n, t) * sign;
    const glm::vec3 tex = glm::vec3(m.normal.sample(uv.uv, uv.dx, uv.dy)) * 2.0f - 1.0f;
    const glm::vec3 mapped = t * (tex.x * m.normal.scale) + b * (tex.y * m.normal.scale) + n * tex.z;
    const glm::vec3 nn = safe_normalize(mapped);
    if (glm::dot(nn, nn) > 0.0f) n = nn;
  }
  if (back_facing) n = -n;
  const glm::vec3 p(var[kVarPosition], var[kVarPosition + 1], var[kVarPosition + 2]);
  return shade_pbr(s, n, lighting.view_dir(p), lighting.lights, lighting.light_count);
}

}  // namespace catmull::detail
