// The render targets' storage: every buffer of a Framebuffer starts on a
// cache line, whatever the size and AOV set, across frames, resizes and
// MSAA (the fast path streams its tiles out in whole lines: see
// CacheLineAllocator in catmull/framebuffer.h).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "catmull/builtin_scene.h"
#include "catmull/renderer.h"

namespace catmull {
namespace {

template <class T>
bool on_a_line(const TargetVector<T>& v) {
  return v.empty() || reinterpret_cast<uintptr_t>(v.data()) % 64 == 0;
}

std::string misaligned(const Framebuffer& fb) {
  std::string out;
  auto check = [&](const char* name, bool ok) {
    if (!ok) out += std::string(name) + " ";
  };
  check("color", on_a_line(fb.color));
  check("zbuffer", on_a_line(fb.zbuffer));
  check("depth", on_a_line(fb.depth));
  check("id", on_a_line(fb.id));
  check("bary", on_a_line(fb.bary));
  check("normal", on_a_line(fb.normal));
  check("overdraw", on_a_line(fb.overdraw));
  check("sample_color", on_a_line(fb.sample_color));
  check("sample_zbuffer", on_a_line(fb.sample_zbuffer));
  return out;
}

TEST(Framebuffer, EveryTargetStartsOnACacheLine) {
  const Scene scene = make_builtin_scene();
  Renderer renderer;
  Framebuffer fb;
  int checked = 0;
  // Odd sizes and sizes malloc would give 16 bytes off a line, every AOV,
  // then MSAA and back, on the one framebuffer.
  for (int width : {1, 37, 640, 1921}) {
    for (int msaa : {1, 4}) {
      RenderOptions o;
      o.width = width;
      o.height = 31;
      o.aovs = kAovAll;
      o.msaa = msaa;
      o.threads = 2;
      ASSERT_TRUE(renderer.render(scene, *scene.camera, o, fb).ok());
      EXPECT_EQ(misaligned(fb), "") << "width " << width << " msaa " << msaa;
      EXPECT_FALSE(fb.color.empty());
      if (msaa > 1) {
        EXPECT_FALSE(fb.sample_zbuffer.empty());
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);
}

// A TargetVector is a std::vector in use: it compares, copies and converts
// into a plain vector by its iterators.
TEST(Framebuffer, TargetVectorBehavesAsAVector) {
  TargetVector<float> a(1000, 0.5f);
  TargetVector<float> b = a;
  EXPECT_EQ(a, b);
  b[999] = 1.0f;
  EXPECT_NE(a, b);
  const std::vector<float> plain(b.begin(), b.end());
  EXPECT_EQ(plain.size(), 1000u);
  EXPECT_EQ(plain[999], 1.0f);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(b.data()) % CacheLineAllocator<float>::kAlignment, 0u);
}

// From detail::kHugeFrom bytes on, a target's storage starts on a 2 MiB
// boundary (where the kernel can back it with huge pages); below, on a
// cache line. Each size class grows into the other and back, so that a
// mismatched allocate / deallocate pair shows under the sanitizers.
TEST(Framebuffer, LargeTargetsStartOnA2MiBBoundary) {
  const size_t large = detail::kHugeFrom / sizeof(float) + 1;  // just over
  TargetVector<float> v(large, 1.0f);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % detail::kHugePage, 0u);
  EXPECT_EQ(v[large - 1], 1.0f);
  TargetVector<uint32_t> image(1920 * 1080, 7u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(image.data()) % detail::kHugePage, 0u);
  TargetVector<float>(16, 0.0f).swap(v);  // back to a small one
  EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % CacheLineAllocator<float>::kAlignment, 0u);
  v.resize(large + 5, 2.0f);  // and large again
  EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % detail::kHugePage, 0u);
  EXPECT_EQ(v[large + 4], 2.0f);
  // The raw pair directly, at the threshold and one byte under it.
  for (size_t bytes : {detail::kHugeFrom - 1, detail::kHugeFrom, 3 * detail::kHugePage + 1}) {
    void* p = detail::allocate_lines(bytes);
    ASSERT_NE(p, nullptr);
    const size_t want = bytes < detail::kHugeFrom ? CacheLineAllocator<char>::kAlignment : detail::kHugePage;
    EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % want, 0u) << bytes;
    static_cast<unsigned char*>(p)[bytes - 1] = 1;  // the whole size is usable
    detail::deallocate_lines(p, bytes);
  }
}

}  // namespace
}  // namespace catmull
