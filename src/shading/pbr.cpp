#include "shading/pbr.h"

#include <algorithm>
#include <cmath>

namespace catmull::detail {

namespace {

constexpr float kPi = 3.14159265358979f;

// Fresnel-Schlick: F = F0 + (1 - F0) (1 - |V.H|)^5.
glm::vec3 fresnel(const glm::vec3& f0, float vdoth) {
  const float k = 1.0f - std::fabs(vdoth);
  const float k2 = k * k;
  return f0 + (glm::vec3(1.0f) - f0) * (k2 * k2 * k);
}

// Trowbridge-Reitz / GGX distribution, alpha = roughness^2.
float distribution(float alpha, float ndoth) {
  const float a2 = alpha * alpha;
  const float d = ndoth * ndoth * (a2 - 1.0f) + 1.0f;
  return a2 * (ndoth > 0.0f ? 1.0f : 0.0f) / (kPi * d * d);
}

// Height-correlated Smith visibility V = G / (4 |N.L| |N.V|), as the glTF
// specification writes it.
float visibility(float alpha, float ndotl, float ndotv) {
  const float a2 = alpha * alpha;
  const float l = std::fabs(ndotl), v = std::fabs(ndotv);
  const float gl = l + std::sqrt(a2 + (1.0f - a2) * l * l);
  const float gv = v + std::sqrt(a2 + (1.0f - a2) * v * v);
  return 1.0f / (gl * gv);
}

}  // namespace

glm::vec3 shade_pbr(const PbrSurface& s, const glm::vec3& n, const glm::vec3& v,
                    const PbrLight* lights, int light_count) {
  const float metallic = std::clamp(s.metallic, 0.0f, 1.0f);
  const float roughness = std::clamp(s.roughness, 0.0f, 1.0f);
  const float alpha = std::max(roughness * roughness, 1e-4f);  // no singular D at roughness 0
  const glm::vec3 c_diff = s.base_color * (1.0f - metallic);
  const glm::vec3 f0 = glm::mix(s.dielectric_f0.value_or(glm::vec3(0.04f)), s.base_color, metallic);
  const float ndotv = glm::dot(n, v);

  glm::vec3 c = kPbrAmbient * s.base_color * s.occlusion + s.emissive;
  for (int i = 0; i < light_count; ++i) {
    const glm::vec3& l = lights[i].to_light;
    const float ndotl = glm::dot(n, l);
    if (ndotl <= 0.0f) continue;
    glm::vec3 h = l + v;
    const float hl = glm::length(h);
    h = hl > 0.0f ? h / hl : n;
    const glm::vec3 f = fresnel(f0, glm::dot(v, h));
    const glm::vec3 diffuse = (glm::vec3(1.0f) - f) * (c_diff / kPi);
    const glm::vec3 specular = f * (distribution(alpha, glm::dot(n, h)) * visibility(alpha, ndotl, ndotv));
    c += (diffuse + specular) * lights[i].radiance * ndotl;
  }
  return c;
}

}  // namespace catmull::detail
