// "No allocation per frame once warm": the second render of the same scene
// at the same size allocates nothing, on either path and any thread count.
// This executable counts every operator new.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include "catmull/builtin_scene.h"
#include "catmull/renderer.h"
#include "support/test_scenes.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements below pair malloc with free; GCC 12 with the sanitizers
// inlines them into a test body and then reports a new/free mismatch.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The aligned forms (the render targets' CacheLineAllocator uses them).
void* operator new(std::size_t n, std::align_val_t a) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = nullptr;
  if (posix_memalign(&p, std::max(sizeof(void*), std::size_t(a)), n ? n : 1) == 0) return p;
  throw std::bad_alloc();
}
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace catmull {
namespace {

long allocations_of_second_frame(const Scene& scene, const Camera& camera, RenderOptions o) {
  Renderer renderer;
  Framebuffer fb;
  EXPECT_TRUE(renderer.render(scene, camera, o, fb).ok());
  const long before = g_allocations.load();
  EXPECT_TRUE(renderer.render(scene, camera, o, fb).ok());
  return g_allocations.load() - before;
}

TEST(Allocation, SecondFrameAllocatesNothing) {
  const Scene scene = make_builtin_scene();
  for (RenderPath path : {RenderPath::kFast, RenderPath::kReference}) {
    for (int threads : {1, 2, 3}) {
      for (Shading shading : {Shading::kBlinn, Shading::kNone, Shading::kPbr}) {
        RenderOptions o;
        o.width = 320;
        o.height = 181;
        o.path = path;
        o.threads = threads;
        o.shading = shading;
        o.aovs = kAovAll;
        EXPECT_EQ(allocations_of_second_frame(scene, *scene.camera, o), 0)
            << "path " << int(path) << " threads " << threads << " shading " << int(shading);
      }
    }
  }
}

TEST(Allocation, SecondMultisampledFrameAllocatesNothing) {
  const Scene scene = make_builtin_scene();
  for (RenderPath path : {RenderPath::kFast, RenderPath::kReference}) {
    for (int threads : {1, 3}) {
      for (uint32_t aovs : {kAovAll, kAovNone}) {
        for (bool ssaa : {false, true}) {
          RenderOptions o;
          o.width = 200;
          o.height = 113;
          o.path = path;
          o.threads = threads;
          o.aovs = aovs;
          (ssaa ? o.ssaa : o.msaa) = 4;
          EXPECT_EQ(allocations_of_second_frame(scene, *scene.camera, o), 0)
              << "path " << int(path) << " threads " << threads << " aovs " << aovs << (ssaa ? " ssaa" : " msaa");
        }
      }
    }
  }
}

TEST(Allocation, CounterSeesAllocations) {
  // The test above could pass with a counter that never counts.
  const long before = g_allocations.load();
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);
  // ...or one that misses the aligned allocations of the render targets.
  const long aligned_before = g_allocations.load();
  TargetVector<float> target(100);
  EXPECT_EQ(g_allocations.load() - aligned_before, 1);
}

// Transparent surfaces: the A-buffer's lists, the sorted order and the
// band scratch are kept too.
TEST(Allocation, SecondTransparentFrameAllocatesNothing) {
  const Scene scene = make_builtin_scene();
  for (RenderPath path : {RenderPath::kFast, RenderPath::kReference}) {
    for (Transparency mode : {Transparency::kOit, Transparency::kSorted}) {
      for (int msaa : {1, 4}) {
        RenderOptions o;
        o.width = 200;
        o.height = 113;
        o.path = path;
        o.threads = 2;
        o.msaa = msaa;
        o.transparency = mode;
        o.blend = BlendMode::kAlpha;
        EXPECT_EQ(allocations_of_second_frame(scene, *scene.camera, o), 0)
            << "path " << int(path) << " mode " << int(mode) << " msaa " << msaa;
      }
    }
  }
}

}  // namespace
}  // namespace catmull
