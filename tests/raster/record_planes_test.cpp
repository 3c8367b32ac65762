// record_planes (the front end's bin-record fields of kept triangles, in
// SIMD) against setup_geometry and setup_planes, the scalar setup it stands
// for, on every SIMD target: the clockwise vertex order and the planes of
// depth and 1/w, bit for bit, for random snapped triangles (fixed seed;
// small and huge, both windings, shared corners), and the triangles left
// to the scalar front end (a corner's outcode not 0, or not asked for).
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "setup/setup_batch.h"

namespace catmull::detail {
namespace {

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(RecordPlanes, EqualsSetupGeometryAndPlanesOnEveryTarget) {
  std::mt19937 rng(20261218);
  constexpr size_t kVertices = 400;
  std::vector<uint8_t> outcode(kVertices);
  std::vector<int32_t> xs(kVertices), ys(kVertices);
  std::vector<float> rs(kVertices), zs(kVertices);
  std::uniform_real_distribution<float> r_dist(0.01f, 20.0f), z_dist(0.0f, 1.0f);
  for (size_t v = 0; v < kVertices; ++v) {
    // Near neighbours and far ones (up to 2^24 / 256 pixels apart).
    const int32_t range = v % 5 == 0 ? (1 << 24) : (1 << 13);
    xs[v] = int32_t(rng() % uint32_t(2 * range)) - range + 500000;
    ys[v] = int32_t(rng() % uint32_t(2 * range)) - range + 300000;
    rs[v] = r_dist(rng);
    zs[v] = z_dist(rng);
    outcode[v] = v % 17 == 3 ? uint8_t(1) : uint8_t(0);
  }
  const VertexSlots vs{outcode.data(), xs.data(), ys.data(), rs.data(), zs.data()};
  SetupParams params;
  params.width = 1 << 16;
  params.height = 1 << 16;
  params.varying_mask = 0;

  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    std::mt19937 cases(7);
    for (int group = 0; group < 300; ++group) {
      const size_t n = 1 + cases() % 64;
      std::vector<uint32_t> indices(3 * n);
      for (uint32_t& i : indices) i = cases() % kVertices;
      if (group % 4 == 0) indices[1] = indices[0];  // a shared corner: degenerate, never asked
      const uint64_t vertex_base = 0;
      // Asked: random triangles of the group that setup keeps.
      uint64_t which = 0;
      for (size_t t = 0; t < n; ++t) {
        SnappedVertex s[3];
        for (int k = 0; k < 3; ++k) s[k] = vs.snapped(indices[3 * t + k]);
        for (SnappedVertex& c : s) c.valid = true;
        TriangleGeometry geo;
        bool swapped = false;
        if (setup_geometry(s, params, geo, swapped, true) != SetupResult::kKept) continue;
        if (cases() % 4 != 0) which |= uint64_t{1} << t;
      }
      std::vector<RecordPlanes> out(n);
      const uint64_t made = record_planes(indices.data(), n, vertex_base, vs, which, out.data());
      for (size_t t = 0; t < n; ++t) {
        const uint32_t* idx = &indices[3 * t];
        const bool inside = (outcode[idx[0]] | outcode[idx[1]] | outcode[idx[2]]) == 0;
        const bool asked = (which >> t) & 1;
        ASSERT_EQ(bool((made >> t) & 1), asked && inside) << target << " group " << group << " triangle " << t;
        if (!asked || !inside) continue;
        SnappedVertex s[3];
        for (int k = 0; k < 3; ++k) s[k] = vs.snapped(idx[k]);
        TriangleGeometry geo;
        bool swapped = false;
        ASSERT_EQ(setup_geometry(s, params, geo, swapped, true), SetupResult::kKept);
        SetupTriangle st(geo);
        const ClipVertex* none[3] = {nullptr, nullptr, nullptr};
        setup_planes(s, none, swapped, params, st);
        const RecordPlanes& got = out[t];
        for (int k = 0; k < 3; ++k) {
          ASSERT_EQ(got.x[k], st.x[k]) << target << " group " << group << " triangle " << t;
          ASSERT_EQ(got.y[k], st.y[k]) << target << " group " << group << " triangle " << t;
        }
        const float want[6] = {st.depth.v0, st.depth.dvdx, st.depth.dvdy, st.inv_w.v0, st.inv_w.dvdx, st.inv_w.dvdy};
        const float have[6] = {got.depth.v0, got.depth.dvdx, got.depth.dvdy,
                               got.inv_w.v0, got.inv_w.dvdx, got.inv_w.dvdy};
        for (int i = 0; i < 6; ++i)
          ASSERT_TRUE(same_bits(have[i], want[i]))
              << target << " group " << group << " triangle " << t << " field " << i << ": " << have[i] << " vs "
              << want[i];
      }
    }
  }
  ASSERT_TRUE(set_simd_target(""));
}

}  // namespace
}  // namespace catmull::detail
