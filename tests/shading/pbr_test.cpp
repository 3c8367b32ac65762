// The glTF reference BRDF against hand-computed values, and classic (MTL)
// materials' Ks as the specular reflectance.
#include <gtest/gtest.h>

#include <cmath>

#include "shading/pbr.h"

namespace catmull::detail {
namespace {

constexpr float kPi = 3.14159265358979f;

// Light, view and normal all along +z, one white light of radiance 1: then
// V.H = 1 (F = F0) and, with roughness 1 (alpha = 1), D = 1 / pi and the
// visibility term 1 / ((1 + 1)(1 + 1)) = 1/4.
float shade_head_on(float metallic, std::optional<glm::vec3> f0 = std::nullopt) {
  PbrSurface s;
  s.base_color = glm::vec3(1.0f);
  s.metallic = metallic;
  s.roughness = 1.0f;
  s.dielectric_f0 = f0;
  const PbrLight light{glm::vec3(0, 0, 1), glm::vec3(1.0f)};
  return shade_pbr(s, glm::vec3(0, 0, 1), glm::vec3(0, 0, 1), &light, 1).r;
}

TEST(Pbr, DielectricHeadOn) {
  // ambient 0.1 + diffuse (1 - 0.04) / pi + specular 0.04 / pi / 4.
  EXPECT_NEAR(shade_head_on(0.0f), 0.1f + 0.96f / kPi + 0.01f / kPi, 1e-6f);
}

TEST(Pbr, MetalHeadOn) {
  // No diffuse; F0 = base colour = 1: specular 1 / pi / 4.
  EXPECT_NEAR(shade_head_on(1.0f), 0.1f + 0.25f / kPi, 1e-6f);
}

TEST(Pbr, ClassicSpecularColourIsTheReflectance) {
  // Ks = 0.5: F = 0.5, diffuse (1 - 0.5) / pi, specular 0.5 / pi / 4.
  EXPECT_NEAR(shade_head_on(0.0f, glm::vec3(0.5f)), 0.1f + 0.5f / kPi + 0.125f / kPi, 1e-6f);
}

TEST(Pbr, NoLightFromBehind) {
  PbrSurface s;
  const PbrLight light{glm::vec3(0, 0, -1), glm::vec3(1.0f)};
  const glm::vec3 c = shade_pbr(s, glm::vec3(0, 0, 1), glm::vec3(0, 0, 1), &light, 1);
  EXPECT_NEAR(c.r, kPbrAmbient * s.base_color.r, 1e-7f);
}

}  // namespace
}  // namespace catmull::detail
