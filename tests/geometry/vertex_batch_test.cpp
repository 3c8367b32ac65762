// The fast path's SIMD vertex stage (vertex_stage_simd) against the scalar
// one (transform_to_clip, clip_outcode, snap_vertex per vertex), bit for bit,
// on every SIMD target this machine runs: random positions in and around
// the view (fixed seed), vertices behind the eye and on w = 0, huge and
// tiny values, NaN and infinities, ties of the 1/256 snapping, every depth
// mode, an odd image size, and lengths that leave partial vectors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/simd.h"
#include "geometry/vertex_batch.h"

namespace catmull::detail {
namespace {

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

std::vector<glm::vec3> test_positions() {
  std::mt19937 rng(20261218);
  std::uniform_real_distribution<float> near(-3.0f, 3.0f);
  std::uniform_real_distribution<float> wide(-1e4f, 1e4f);
  std::vector<glm::vec3> p;
  for (int i = 0; i < 4000; ++i) p.emplace_back(near(rng), near(rng), near(rng) - 4.0f);
  for (int i = 0; i < 1000; ++i) p.emplace_back(wide(rng), wide(rng), wide(rng));
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const float big = std::numeric_limits<float>::max(), tiny = std::numeric_limits<float>::denorm_min();
  for (const float v : {0.0f, -0.0f, inf, -inf, nan, big, -big, tiny, -tiny, 1e30f, -1e30f, 1e-30f})
    for (int k = 0; k < 3; ++k) {
      glm::vec3 q(0.25f, -0.5f, -3.0f);
      q[k] = v;
      p.push_back(q);
    }
  // On the eye plane and behind it.
  for (int i = -20; i <= 20; ++i) p.emplace_back(0.1f * float(i), 0.05f * float(i), 0.0f), p.emplace_back(0.3f, 0.2f, 0.01f * float(i));
  // Window positions on 1/512-pixel steps: every other one a tie of the snapping.
  for (int i = 0; i < 600; ++i) p.emplace_back(-1.0f + float(i) / 300.0f, 1.0f - float(i) / 512.0f, -2.0f);
  return p;
}

struct Result {
  std::vector<glm::vec4> clip;
  std::vector<uint8_t> outcode;
  std::vector<SnappedVertex> snapped;  // where outcode == 0
};

Result run(bool simd, const std::vector<glm::vec3>& p, size_t n, const glm::mat4& m, const ClipPlanes& planes,
           const SetupParams& params) {
  Result r;
  r.clip.resize(n);
  r.outcode.resize(n);
  std::vector<int32_t> x(n), y(n);
  std::vector<float> rw(n), depth(n);
  const VertexSlots out{r.outcode.data(), x.data(), y.data(), rw.data(), depth.data()};
  (simd ? vertex_stage_simd : vertex_stage_scalar)(p.data(), n, m, planes, params, r.clip.data(), out);
  for (size_t i = 0; i < n; ++i) r.snapped.push_back(r.outcode[i] == 0 ? out.snapped(i) : SnappedVertex{});
  return r;
}

// The setup parameters of a width x height image (standard or reversed depth).
SetupParams params_of(int width, int height, bool reversed = false) {
  SetupParams params;
  params.width = width;
  params.height = height;
  params.reversed_z = reversed;
  return params;
}

// Whether the SIMD stage gives p the outcodes `want` on every target (the
// first that differs, in the message); leaves the best target selected.
testing::AssertionResult same_outcodes_on_every_target(const Result& want, const std::vector<glm::vec3>& p,
                                                       const glm::mat4& m, const ClipPlanes& planes,
                                                       const SetupParams& params) {
  testing::AssertionResult result = testing::AssertionSuccess();
  for (const std::string& target : simd_targets()) {
    if (!set_simd_target(target)) return testing::AssertionFailure() << "target " << target << " refused";
    const Result got = run(true, p, p.size(), m, planes, params);
    for (size_t i = 0; i < p.size() && result; ++i)
      if (want.outcode[i] != got.outcode[i])
        result = testing::AssertionFailure() << target << " vertex " << i << ": outcode " << int(got.outcode[i])
                                             << ", scalar " << int(want.outcode[i]);
    if (!result) break;
  }
  set_simd_target("");
  return result;
}

TEST(VertexStageSimd, EqualsScalarOnEveryTarget) {
  const std::vector<glm::vec3> p = test_positions();
  int inside = 0, outside = 0, nonfinite = 0;
  for (const auto& [width, height] : {std::pair{1920, 1080}, std::pair{333, 257}}) {
    for (const DepthMode mode : {DepthMode::kReversed, DepthMode::kStandard}) {
      Camera cam;
      cam.position = glm::vec3(0.3f, 0.2f, 1.0f);
      cam.focal_point = glm::vec3(0.0f, 0.0f, -4.0f);
      const bool reversed = mode == DepthMode::kReversed;
      const glm::mat4 m = clip_matrix(cam, width, height, mode);
      for (const bool far : {false, true}) {
        const ClipPlanes planes = make_clip_planes(width, height, reversed, far);
        for (const bool ndc_reversed : {false, true}) {
          if (reversed && ndc_reversed) continue;
          SetupParams params = params_of(width, height, reversed);
          params.ndc_reversed = ndc_reversed;
          for (const size_t n : {p.size(), size_t(1), size_t(7), size_t(13)}) {
            const Result want = run(false, p, n, m, planes, params);
            for (const std::string& target : simd_targets()) {
              ASSERT_TRUE(set_simd_target(target));
              const Result got = run(true, p, n, m, planes, params);
              for (size_t i = 0; i < n; ++i) {
                SCOPED_TRACE(target + " vertex " + std::to_string(i));
                for (int k = 0; k < 4; ++k) ASSERT_TRUE(same_bits(want.clip[i][k], got.clip[i][k]));
                ASSERT_EQ(want.outcode[i], got.outcode[i]);
                if (want.outcode[i] != 0) continue;
                const SnappedVertex& a = want.snapped[i];
                const SnappedVertex& b = got.snapped[i];
                ASSERT_EQ(a.x, b.x);
                ASSERT_EQ(a.y, b.y);
                ASSERT_TRUE(same_bits(a.r, b.r));
                ASSERT_TRUE(same_bits(a.depth, b.depth));
              }
            }
            ASSERT_TRUE(set_simd_target(""));
            if (n != p.size()) continue;
            for (size_t i = 0; i < n; ++i) {
              if (want.outcode[i] == kOutcodeNonFinite) ++nonfinite;
              else if (want.outcode[i] != 0) ++outside;
              else ++inside;
            }
          }
        }
      }
    }
  }
  // The inputs reach every outcome.
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
  EXPECT_GT(nonfinite, 10);
}

// The SIMD stage's quick test (every vertex of a vector inside every plane,
// in float) must never pass a vector holding one vertex just outside a
// plane: runs of inside vertices with one vertex a float step beyond each
// plane in turn (guard band, near, far; w = 1, where near and far are exact
// in float, and w = 3.7, where the guard band's k w is not a float), at
// every position of a vector.
TEST(VertexStageSimd, QuickInsideTestNeverHidesAnOutsidePoint) {
  const int width = 640, height = 480;
  for (const bool reversed : {false, true}) {
    const ClipPlanes planes = make_clip_planes(width, height, reversed, true);
    const float kx = planes.plane[2].w, ky = planes.plane[4].w;
    const SetupParams params = params_of(width, height, reversed);
    for (const float w : {1.0f, 3.7f}) {
      glm::mat4 m(1.0f);
      m[3][3] = w;  // clip = (x, y, z, w)
      // Just beyond k w (exactly, in double).
      auto beyond = [](float k, float ww) {
        float v = float(double(k) * double(ww));
        while (double(v) <= double(k) * double(ww)) v = std::nextafter(v, 2.0f * v);
        return v;
      };
      const float near_z = reversed ? std::nextafter(w, 2.0f * w) : std::nextafter(-w, -2.0f * w);
      const float far_z = reversed ? -std::numeric_limits<float>::denorm_min() : std::nextafter(w, 2.0f * w);
      const glm::vec3 outside[] = {{beyond(kx, w), 0.0f, 0.5f * w}, {-beyond(kx, w), 0.0f, 0.5f * w},
                                   {0.0f, beyond(ky, w), 0.5f * w}, {0.0f, -beyond(ky, w), 0.5f * w},
                                   {0.0f, 0.0f, near_z},           {0.0f, 0.0f, far_z}};
      for (const glm::vec3& o : outside) {
        for (int at = 0; at < 32; ++at) {
          std::vector<glm::vec3> p(32, glm::vec3(0.1f, -0.2f, 0.5f * w));
          p[size_t(at)] = o;
          const Result want = run(false, p, p.size(), m, planes, params);
          ASSERT_NE(want.outcode[size_t(at)], 0) << "not outside: " << o.x << " " << o.y << " " << o.z;
          ASSERT_TRUE(same_outcodes_on_every_target(want, p, m, planes, params)) << "w " << w << " at " << at;
        }
      }
    }
  }
}

// The float outcodes of vectors with a vertex outside (each plane's bit
// where every lane is decided from bounds on t w): vertices within a few
// ulps of each guard-band plane, in front of the eye and behind it (w < 0),
// each in a vector of vertices far outside, get the scalar stage's bits.
TEST(VertexStageSimd, QuickOutsideTestKeepsEveryBit) {
  const int width = 640, height = 480;
  for (const bool reversed : {false, true}) {
    const ClipPlanes planes = make_clip_planes(width, height, reversed, true);
    const float kx = planes.plane[2].w, ky = planes.plane[4].w;
    const SetupParams params = params_of(width, height, reversed);
    int outside = 0, inside = 0;
    for (const float w : {1.0f, 3.7f, -1.0f, -3.7f}) {
      glm::mat4 m(1.0f);
      m[3][3] = w;  // clip = (x, y, z, w)
      std::vector<glm::vec3> probes;
      for (const float k : {kx, ky}) {
        float v = float(double(k) * double(std::fabs(w)));
        for (int i = 0; i < 3; ++i) v = std::nextafter(v, 0.0f);
        for (int i = 0; i < 7; ++i, v = std::nextafter(v, 2.0f * v)) {
          for (const float s : {1.0f, -1.0f}) {
            const float c = s * v;
            probes.push_back(k == kx ? glm::vec3(c, 0.0f, 0.5f * w) : glm::vec3(0.0f, c, 0.5f * w));
          }
        }
      }
      for (const glm::vec3& probe : probes) {
        for (const int at : {0, 5, 17}) {
          std::vector<glm::vec3> p(32, glm::vec3(1e3f, -1e3f, 0.5f * w));
          p[size_t(at)] = probe;
          const Result want = run(false, p, p.size(), m, planes, params);
          (want.outcode[size_t(at)] ? outside : inside) += 1;
          ASSERT_TRUE(same_outcodes_on_every_target(want, p, m, planes, params)) << "w " << w << " at " << at;
        }
      }
    }
    EXPECT_GT(outside, 0);
    EXPECT_GT(inside, 0);
  }
}

// A vertex inside every plane that does not snap: clip (0, 0, 0, 0), which
// is on every plane (no distance below 0) and divides 0 by 0. Only a
// degenerate matrix gets there; both stages mark it kOutcodeUnsnapped.
TEST(VertexStageSimd, UnsnappedVerticesAreMarked) {
  const int width = 64, height = 48;
  const ClipPlanes planes = make_clip_planes(width, height, false, true);
  const SetupParams params = params_of(width, height);
  const std::vector<glm::vec3> p(11, glm::vec3(0.5f, -0.25f, 2.0f));
  const glm::mat4 zero(0.0f);
  const Result want = run(false, p, p.size(), zero, planes, params);
  for (size_t i = 0; i < p.size(); ++i) ASSERT_EQ(want.outcode[i], kOutcodeUnsnapped);
  for (const std::string& target : simd_targets()) {
    ASSERT_TRUE(set_simd_target(target));
    const Result got = run(true, p, p.size(), zero, planes, params);
    for (size_t i = 0; i < p.size(); ++i) ASSERT_EQ(got.outcode[i], kOutcodeUnsnapped) << target << " vertex " << i;
  }
  ASSERT_TRUE(set_simd_target(""));
}

// Clip coordinates exactly on the planes (an identity matrix: clip = (p, 1)),
// where the outcode's `< 0` and the range test of the snapping decide ties.
TEST(VertexStageSimd, EqualsScalarOnThePlanes) {
  const int width = 640, height = 480;
  for (const bool reversed : {false, true}) {
    const ClipPlanes planes = make_clip_planes(width, height, reversed, true);
    std::vector<glm::vec3> p;
    const float kx = planes.plane[2].w, ky = planes.plane[4].w;  // near, far, then x, -x, y, -y
    for (const float x : {-kx, -1.0f, 0.0f, 1.0f, kx, std::nextafter(kx, 2.0f * kx), -std::nextafter(kx, 2.0f * kx)})
      for (const float y : {-ky, 0.0f, ky, std::nextafter(ky, 0.0f)})
        for (const float z : {-1.0f, 0.0f, 1.0f, std::nextafter(1.0f, 2.0f), -std::nextafter(1.0f, 2.0f)})
          p.emplace_back(x, y, z);
    const SetupParams params = params_of(width, height, reversed);
    const Result want = run(false, p, p.size(), glm::mat4(1.0f), planes, params);
    int on_plane_outside = 0;
    for (size_t i = 0; i < p.size(); ++i) on_plane_outside += want.outcode[i] != 0;
    EXPECT_GT(on_plane_outside, 10);
    for (const std::string& target : simd_targets()) {
      ASSERT_TRUE(set_simd_target(target));
      const Result got = run(true, p, p.size(), glm::mat4(1.0f), planes, params);
      for (size_t i = 0; i < p.size(); ++i) {
        SCOPED_TRACE(target + " vertex " + std::to_string(i));
        ASSERT_EQ(want.outcode[i], got.outcode[i]);
        if (want.outcode[i] != 0) continue;
        ASSERT_EQ(want.snapped[i].x, got.snapped[i].x);
        ASSERT_EQ(want.snapped[i].y, got.snapped[i].y);
        ASSERT_TRUE(same_bits(want.snapped[i].depth, got.snapped[i].depth));
      }
    }
    ASSERT_TRUE(set_simd_target(""));
  }
}

}  // namespace
}  // namespace catmull::detail
