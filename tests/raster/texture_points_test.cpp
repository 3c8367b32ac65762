// block_texture_points (a textured block's sampler inputs, compacted)
// against the scalar arithmetic it stands for, on every SIMD target: uv at
// each pixel centre by Plane::at and q * (1 / (1/w)) (perspective) or q
// (affine), the 2x2 quad's differences from its top-left pixel, the offsets
// of offset_x / offset_y, for random planes, block offsets and pass masks
// (fixed seed; empty, full, single-pixel, one-row and random masks).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "raster/block_kernels.h"

namespace catmull::detail {
namespace {

float plane_at(const float p[3], float dx, float dy) {
  const float a = p[1] * dx;
  const float b = p[2] * dy;
  return (p[0] + a) + b;
}

struct Expected {
  int count = 0;
  TexturePoints pt;
};

Expected scalar(const float up[3], const float vp[3], const float wp[3], int32_t fx, int32_t fy, bool perspective,
                uint64_t pass) {
  float u[kBlockPixels], v[kBlockPixels], dx[kBlockPixels], dy[kBlockPixels], w[kBlockPixels] = {};
  for (int p = 0; p < kBlockPixels; ++p) {
    dx[p] = float(fx + 256 * (p % kBlockSize)) * (1.0f / 256.0f);
    dy[p] = float(fy + 256 * (p / kBlockSize)) * (1.0f / 256.0f);
    u[p] = plane_at(up, dx[p], dy[p]);
    v[p] = plane_at(vp, dx[p], dy[p]);
    if (perspective) {
      w[p] = 1.0f / plane_at(wp, dx[p], dy[p]);
      u[p] *= w[p];
      v[p] *= w[p];
    }
  }
  Expected e;
  for (uint64_t m = pass; m; m &= m - 1, ++e.count) {
    const int p = std::countr_zero(m);
    const int q = p & ~(kBlockSize + 1);
    const int i = e.count;
    e.pt.dx[i] = dx[p];
    e.pt.dy[i] = dy[p];
    e.pt.u[i] = u[p];
    e.pt.v[i] = v[p];
    e.pt.dudx[i] = u[q + 1] - u[q];
    e.pt.dvdx[i] = v[q + 1] - v[q];
    e.pt.dudy[i] = u[q + kBlockSize] - u[q];
    e.pt.dvdy[i] = v[q + kBlockSize] - v[q];
    e.pt.w[i] = w[p];
  }
  return e;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(BlockTexturePoints, EqualsTheScalarArithmeticOnEveryTarget) {
  std::mt19937 rng(20261218);
  std::uniform_real_distribution<float> coef(-4.0f, 4.0f), slope(-0.5f, 0.5f), inv_w(0.05f, 2.0f);
  struct Case {
    float up[3], vp[3], wp[3];
    int32_t fx, fy;
    bool perspective;
    uint64_t pass;
  };
  std::vector<Case> cases;
  for (int i = 0; i < 2000; ++i) {
    Case c;
    for (int k = 0; k < 3; ++k) {
      c.up[k] = k == 0 ? coef(rng) : slope(rng);
      c.vp[k] = k == 0 ? coef(rng) : slope(rng);
    }
    c.wp[0] = inv_w(rng);
    c.wp[1] = slope(rng) * 0.01f;
    c.wp[2] = slope(rng) * 0.01f;
    c.fx = int32_t(rng() % 20000) - 10000;
    c.fy = int32_t(rng() % 20000) - 10000;
    c.perspective = i % 3 != 0;
    const uint64_t r = (uint64_t(rng()) << 32) | rng();
    switch (i % 6) {
      case 0: c.pass = ~uint64_t{0}; break;
      case 1: c.pass = uint64_t{1} << (rng() % 64); break;
      case 2: c.pass = uint64_t{0xFF} << (8 * (rng() % 8)); break;
      case 3: c.pass = r & (r >> 7); break;  // sparse
      default: c.pass = r; break;
    }
    cases.push_back(c);
  }
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    for (size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      const Expected want = scalar(c.up, c.vp, c.wp, c.fx, c.fy, c.perspective, c.pass);
      // At the start of the arrays, and appended to a list (entry `at` on:
      // the entries before it keep their values).
      const int at = int(i % 3) * 61;  // 0, 61, 122: up to kCapacity - 64
      static TexturePoints got;
      const float* g[9] = {got.dx, got.dy, got.u, got.v, got.dudx, got.dvdx, got.dudy, got.dvdy, got.w};
      for (int a = 0; a < 9; ++a) std::fill_n(const_cast<float*>(g[a]), at, -7.0f);
      const int n = block_texture_points(c.up, c.vp, c.wp, c.fx, c.fy, c.perspective, c.pass, got, at);
      ASSERT_EQ(n, want.count) << target << " case " << i;
      const float* w[9] = {want.pt.dx,   want.pt.dy,   want.pt.u,    want.pt.v,   want.pt.dudx,
                           want.pt.dvdx, want.pt.dudy, want.pt.dvdy, want.pt.w};
      // (w, the last, only with perspective: else not written.)
      for (int a = 0; a < (c.perspective ? 9 : 8); ++a) {
        for (int k = 0; k < at; ++k) ASSERT_EQ(g[a][k], -7.0f) << target << " case " << i << " before " << at;
        for (int k = 0; k < n; ++k)
          ASSERT_TRUE(same_bits(g[a][at + k], w[a][k]))
              << target << " case " << i << " entry " << k << " at " << at << " array " << a << ": "
              << g[a][at + k] << " vs " << w[a][k];
      }
    }
    TexturePoints unused;
    EXPECT_EQ(block_texture_points(cases[0].up, cases[0].vp, cases[0].wp, 0, 0, true, 0, unused), 0) << target;
  }
  ASSERT_TRUE(set_simd_target(""));
}

}  // namespace
}  // namespace catmull::detail
