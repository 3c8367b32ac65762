// The fast path's SIMD eye-depth AOV (perspective camera, depth and ids
// only: the visibility outputs of `--shading none`) against the reference
// path, on every SIMD target and 1-3 threads, bit for bit.
#include <gtest/gtest.h>

#include <cstring>

#include "catmull/builtin_scene.h"
#include "catmull/renderer.h"
#include "catmull/simd.h"

namespace catmull {
namespace {

struct TargetGuard {
  ~TargetGuard() { set_simd_target(""); }
};

template <class T>
bool same(const TargetVector<T>& a, const TargetVector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(VisibilityAov, EyeDepthAndIdsMatchTheReference) {
  TargetGuard guard;
  const Scene scene = make_builtin_scene();
  for (Shading shading : {Shading::kNone, Shading::kBlinn}) {
    RenderOptions o;
    o.width = 333;
    o.height = 211;
    o.shading = shading;
    o.aovs = kAovDepth | kAovId;
    o.path = RenderPath::kReference;
    o.threads = 1;
    Renderer renderer;
    Framebuffer want;
    ASSERT_TRUE(renderer.render(scene, *scene.camera, o, want).ok());
    size_t covered = 0;
    for (uint32_t id : want.id) covered += id != kNoTriangle;
    ASSERT_GT(covered, want.id.size() / 2);  // the comparison below compares something
    for (const std::string& target : simd_targets()) {
      ASSERT_TRUE(set_simd_target(target));
      for (int threads : {1, 2, 3}) {
        o.path = RenderPath::kFast;
        o.threads = threads;
        Framebuffer got;
        ASSERT_TRUE(renderer.render(scene, *scene.camera, o, got).ok());
        EXPECT_TRUE(same(want.depth, got.depth)) << target << " threads " << threads << " depth";
        EXPECT_TRUE(same(want.id, got.id)) << target << " threads " << threads << " id";
        EXPECT_TRUE(same(want.zbuffer, got.zbuffer)) << target << " threads " << threads << " z";
        EXPECT_TRUE(same(want.color, got.color)) << target << " threads " << threads << " colour";
      }
    }
  }
}

}  // namespace
}  // namespace catmull
