// The glTF 2.0 metallic-roughness BRDF (the specification's Appendix B
// reference implementation) under directional lights plus a constant
// ambient term.
#pragma once

#include <optional>

#include <glm/glm.hpp>

namespace catmull::detail {

struct PbrSurface {
  glm::vec3 base_color{1.0f};  // linear
  float metallic = 1.0f;
  float roughness = 1.0f;      // perceptual; alpha = roughness^2
  float occlusion = 1.0f;      // scales the ambient term only
  glm::vec3 emissive{0.0f};
  // Specular reflectance at normal incidence for a dielectric; unset: 0.04
  // (glTF). Classic materials give their Ks here.
  std::optional<glm::vec3> dielectric_f0;
};

struct PbrLight {
  glm::vec3 to_light{0.0f, 0.0f, 1.0f};  // unit, world space, towards the light
  glm::vec3 radiance{1.0f};              // colour * intensity
};

// Ambient factor applied as ambient * base_color * occlusion.
inline constexpr float kPbrAmbient = 0.1f;

// Outgoing linear radiance towards `v` (unit, towards the eye) of a surface
// with unit normal `n` (already facing the viewer).
glm::vec3 shade_pbr(const PbrSurface& s, const glm::vec3& n, const glm::vec3& v,
                    const PbrLight* lights, int light_count);

}  // namespace catmull::detail
