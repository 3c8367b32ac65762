// --shading none (visibility-buffer mode): the same depth, ids, barycentrics
// and overdraw as a shaded render, on both rasterizers, and a colour target
// that holds nothing but the background.
#include <gtest/gtest.h>

#include <cstring>

#include "catmull/catmull.h"

namespace catmull {
namespace {

TEST(VisibilityOnly, SameAovsAsShadedAndBackgroundColour) {
  const Scene scene = make_builtin_scene();
  for (Rasterizer raster : {Rasterizer::kEdge, Rasterizer::kScanline}) {
    RenderOptions o;
    o.width = 320;
    o.height = 180;
    o.rasterizer = raster;
    o.aovs = kAovDepth | kAovId | kAovBary | kAovOverdraw;
    o.background = glm::vec4(0.0f, 1.0f, 0.0f, 1.0f);
    Renderer r;
    Framebuffer shaded, none;
    ASSERT_TRUE(r.render(scene, *scene.camera, o, shaded).ok());
    o.shading = Shading::kNone;
    ASSERT_TRUE(r.render(scene, *scene.camera, o, none).ok());
    EXPECT_EQ(shaded.zbuffer, none.zbuffer);
    EXPECT_EQ(shaded.depth, none.depth);
    EXPECT_EQ(shaded.id, none.id);
    EXPECT_EQ(shaded.bary, none.bary);
    EXPECT_EQ(shaded.overdraw, none.overdraw);
    size_t covered = 0, not_background = 0;
    for (size_t i = 0; i < none.pixel_count(); ++i) {
      covered += none.id[i] != kNoTriangle;
      const uint8_t* c = &none.color[4 * i];
      not_background += !(c[0] == 0 && c[1] == 255 && c[2] == 0 && c[3] == 255);
    }
    EXPECT_GT(covered, none.pixel_count() / 2);
    EXPECT_EQ(not_background, 0u);
  }
}

}  // namespace
}  // namespace catmull
