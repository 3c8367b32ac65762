// The scanline and edge-function rasterizers cover exactly the same samples
// and evaluate the same planes there (conventions.md, "Interpolation
// arithmetic"), so every target must be bit-identical between them, at
// every thread count and in both depth modes: random soups of every kind,
// seen through soup_camera(), compared byte for byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

using test::SoupKind;

struct SoupCase {
  const char* name;
  SoupKind kind;
  int count;
  uint32_t seed;
};

// Counts chosen for time: large, near-plane and off-screen triangles cover
// much of the image each, the others a few pixels. Total: 102 200.
constexpr SoupCase kCases[] = {
    {"Tiny", SoupKind::kTiny, 40000, 101},
    {"Small", SoupKind::kSmall, 25000, 102},
    {"Large", SoupKind::kLarge, 200, 103},
    {"Sliver", SoupKind::kSliver, 15000, 104},
    {"Offscreen", SoupKind::kOffscreen, 8000, 105},
    {"NearPlane", SoupKind::kNearPlane, 2000, 106},
    {"Mixed", SoupKind::kMixed, 12000, 107},
};

constexpr int kWidth = 800;   // 29 bands of 16 rows: every thread count
constexpr int kHeight = 450;  // below gets several bands each

template <class T>
bool same_bytes(const TargetVector<T>& a, const TargetVector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

template <class T>
size_t differing(const TargetVector<T>& a, const TargetVector<T>& b) {
  if (a.size() != b.size()) return std::max(a.size(), b.size());
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += std::memcmp(&a[i], &b[i], sizeof(T)) != 0;
  return n;
}

// Every target of `got` equals `want` byte for byte.
void expect_identical(const Framebuffer& want, const Framebuffer& got, const std::string& what) {
  ASSERT_EQ(want.width, got.width) << what;
  ASSERT_EQ(want.height, got.height) << what;
  EXPECT_TRUE(same_bytes(want.id, got.id)) << what << ": id, " << differing(want.id, got.id) << " differ";
  EXPECT_TRUE(same_bytes(want.depth, got.depth)) << what << ": depth, " << differing(want.depth, got.depth)
                                                << " differ";
  EXPECT_TRUE(same_bytes(want.zbuffer, got.zbuffer))
      << what << ": zbuffer, " << differing(want.zbuffer, got.zbuffer) << " differ";
  EXPECT_TRUE(same_bytes(want.overdraw, got.overdraw))
      << what << ": overdraw, " << differing(want.overdraw, got.overdraw) << " differ";
  EXPECT_TRUE(same_bytes(want.bary, got.bary)) << what << ": bary, " << differing(want.bary, got.bary)
                                              << " differ";
  EXPECT_TRUE(same_bytes(want.normal, got.normal))
      << what << ": normal, " << differing(want.normal, got.normal) << " differ";
  EXPECT_TRUE(same_bytes(want.color, got.color)) << what << ": color, " << differing(want.color, got.color)
                                                << " bytes differ";
}

class ScanlineVsEdge : public ::testing::TestWithParam<SoupCase> {};

// For each depth mode: the edge path on one thread is the reference; the
// scanline path on 1 and 3 threads and the edge path on 2 threads must
// reproduce it exactly (so neither path depends on the thread count).
TEST_P(ScanlineVsEdge, IdenticalTargets) {
  const SoupCase& c = GetParam();
  Scene scene;
  scene.meshes.push_back(test::make_soup(c.kind, c.count, c.seed));
  ASSERT_EQ(scene.triangle_count(), size_t(c.count));
  const Camera camera = test::soup_camera();

  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    const std::string mode_name = mode == DepthMode::kReversed ? "reversed" : "standard";
    RenderOptions options;
    options.width = kWidth;
    options.height = kHeight;
    options.depth_mode = mode;
    options.shading = Shading::kBlinn;
    options.rasterizer = Rasterizer::kEdge;
    options.threads = 1;
    const Framebuffer reference = test::render_all_aovs(scene, camera, options);

    // Not vacuous: the soup draws something.
    size_t covered = 0;
    for (uint32_t id : reference.id) covered += id != kNoTriangle;
    EXPECT_GT(covered, size_t(100)) << mode_name;

    struct Variant {
      Rasterizer rasterizer;
      int threads;
    };
    for (const Variant v : {Variant{Rasterizer::kScanline, 1}, Variant{Rasterizer::kScanline, 3},
                            Variant{Rasterizer::kEdge, 2}}) {
      options.rasterizer = v.rasterizer;
      options.threads = v.threads;
      const Framebuffer got = test::render_all_aovs(scene, camera, options);
      expect_identical(reference, got,
                       mode_name + (v.rasterizer == Rasterizer::kEdge ? " edge" : " scanline") + " threads " +
                           std::to_string(v.threads));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Soups, ScanlineVsEdge, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<SoupCase>& param_info) { return std::string(param_info.param.name); });

// The soups really total at least 100 000 triangles.
TEST(ScanlineVsEdgeCases, EnoughTriangles) {
  int total = 0;
  for (const SoupCase& c : kCases) total += c.count;
  EXPECT_GE(total, 100000);
}

// Perspective and affine interpolation and the other shading modes go
// through the same planes on both paths: the mixed soup under each.
TEST(ScanlineVsEdgeModes, ShadingAndInterpolation) {
  Scene scene;
  scene.meshes.push_back(test::make_soup(SoupKind::kMixed, 3000, 108));
  const Camera camera = test::soup_camera();
  for (Shading shading : {Shading::kUnlit, Shading::kFlat, Shading::kGouraud, Shading::kPhong,
                          Shading::kNormal, Shading::kDepth}) {
    for (Interpolation interp : {Interpolation::kPerspective, Interpolation::kAffine}) {
      RenderOptions options;
      options.width = kWidth / 2;
      options.height = kHeight / 2;
      options.shading = shading;
      options.interpolation = interp;
      options.threads = 1;
      options.rasterizer = Rasterizer::kEdge;
      const Framebuffer edge = test::render_all_aovs(scene, camera, options);
      options.rasterizer = Rasterizer::kScanline;
      options.threads = 3;
      const Framebuffer scan = test::render_all_aovs(scene, camera, options);
      expect_identical(edge, scan, "shading " + std::to_string(int(shading)) + " interpolation " +
                                       std::to_string(int(interp)));
    }
  }
}

// Random soups hardly ever put a sample exactly on an edge. Here every
// vertex lies on the half-pixel lattice of a 64 x 64 image (x_ndc = x_w / 32
// - 1, exact), so edges pass through sample rows, columns and diagonals
// everywhere, and the two paths' tie handling is compared on thousands of
// ties; z is random, so the depth test picks winners among overlaps.
TEST(ScanlineVsEdgeTies, HalfPixelLatticeTriangles) {
  constexpr int kSide = 64;
  std::mt19937 rng(109);
  Mesh mesh;
  for (int t = 0; t < 4000; ++t) {
    const float cx = float(rng() % 129) * 0.5f, cy = float(rng() % 129) * 0.5f;
    const float z = float(rng() % 1000) / 1000.0f - 0.5f;
    for (int k = 0; k < 3; ++k) {
      const float xw = cx + float(int(rng() % 41) - 20) * 0.5f;
      const float yw = cy + float(int(rng() % 41) - 20) * 0.5f;
      mesh.indices.push_back(uint32_t(mesh.positions.size()));
      mesh.positions.emplace_back(xw / 32.0f - 1.0f, 1.0f - yw / 32.0f, z + 0.01f * float(k));
    }
  }
  Scene scene;
  scene.meshes.push_back(mesh);
  for (DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
    RenderOptions options;
    options.width = kSide;
    options.height = kSide;
    options.ndc = true;
    options.depth_mode = mode;
    options.rasterizer = Rasterizer::kEdge;
    options.threads = 1;
    const Framebuffer edge = test::render_all_aovs(scene, Camera{}, options);
    options.rasterizer = Rasterizer::kScanline;
    options.threads = 2;
    const Framebuffer scan = test::render_all_aovs(scene, Camera{}, options);
    expect_identical(edge, scan, mode == DepthMode::kReversed ? "reversed" : "standard");
    uint64_t fragments = 0;
    for (uint32_t o : edge.overdraw) fragments += o;
    EXPECT_GT(fragments, uint64_t(100000));
  }
}

}  // namespace
}  // namespace catmull
