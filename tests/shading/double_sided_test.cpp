// glTF doubleSided: a single-sided PBR material is culled from behind (the
// glTF specification requires back-face culling when doubleSided is false),
// a double-sided one is drawn from both sides with its normal flipped towards
// the viewer, and an explicit cull rule (cull_single_sided off) draws it too.
#include <gtest/gtest.h>

#include "catmull/catmull.h"

namespace catmull {
namespace {

// A unit quad in z = 0, counter-clockwise seen from +z.
Scene quad_scene(bool pbr, bool double_sided) {
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.normals.assign(4, glm::vec3(0, 0, 1));
  m.indices = {0, 1, 2, 0, 2, 3};
  m.material.pbr = pbr;
  m.material.double_sided = double_sided;
  m.material.base_color = glm::vec4(0.8f, 0.8f, 0.8f, 1.0f);
  m.material.metallic = 0.0f;
  Scene s;
  s.meshes.push_back(m);
  return s;
}

size_t covered(const Scene& scene, float eye_z, bool cull_single_sided, uint8_t* centre_red = nullptr) {
  Camera c;
  c.position = glm::vec3(0, 0, eye_z);
  c.focal_point = glm::vec3(0.0f);
  RenderOptions o;
  o.width = o.height = 32;
  o.shading = Shading::kPbr;
  o.aovs = kAovId;
  o.cull_single_sided = cull_single_sided;
  Renderer r;
  Framebuffer fb;
  EXPECT_TRUE(r.render(scene, c, o, fb).ok());
  if (centre_red) *centre_red = fb.color[(16 * 32 + 16) * 4];
  size_t n = 0;
  for (uint32_t id : fb.id) n += id != kNoTriangle;
  return n;
}

TEST(DoubleSided, SingleSidedPbrIsCulledFromBehind) {
  const Scene s = quad_scene(true, false);
  EXPECT_GT(covered(s, 4.0f, true), 100u);
  EXPECT_EQ(covered(s, -4.0f, true), 0u);
}

TEST(DoubleSided, DoubleSidedIsLitFromBothSides) {
  const Scene s = quad_scene(true, true);
  uint8_t front = 0, back = 0;
  EXPECT_GT(covered(s, 4.0f, true, &front), 100u);
  EXPECT_GT(covered(s, -4.0f, true, &back), 100u);
  // The flipped normal faces the headlight: lit the same, not the ambient-only dark.
  EXPECT_EQ(front, back);
  EXPECT_GT(back, 100);
}

TEST(DoubleSided, ClassicMaterialsAndExplicitRuleAreNotCulled) {
  EXPECT_GT(covered(quad_scene(false, false), -4.0f, true), 100u);  // not glTF: no culling
  EXPECT_GT(covered(quad_scene(true, false), -4.0f, false), 100u);  // the caller's rule
}

}  // namespace
}  // namespace catmull
