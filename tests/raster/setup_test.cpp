// Unit tests of triangle setup (detail::setup_triangle: snapping to 1/256
// pixel with ties to even, orientation, culling, degenerate and empty
// triangles, bounding box, plane equations, polygon offset) and of the
// worker pool (every index run exactly once per call).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "setup/triangle_setup.h"
#include "threading/pool.h"

namespace catmull::detail {
namespace {

constexpr int kSide = 256;  // x_w = fma(x_ndc, 128, 128): exact for the values below

// A vertex at NDC (x, y, z), w = 1, with b1 / b2 barycentric varyings.
ClipVertex vertex(float x, float y, float z = 0.0f, int corner = 0) {
  ClipVertex v{};
  v.clip = glm::vec4(x, y, z, 1.0f);
  v.var[kVarB1] = corner == 1 ? 1.0f : 0.0f;
  v.var[kVarB2] = corner == 2 ? 1.0f : 0.0f;
  return v;
}

// NDC of window x (y) on the 256 x 256 image; exact for the values used.
float ndc_x(double xw) { return float((xw - 128.0) / 128.0); }
float ndc_y(double yw) { return float((128.0 - yw) / 128.0); }

SetupParams params() {
  SetupParams p;
  p.width = kSide;
  p.height = kSide;
  return p;
}

// ---- snapping ------------------------------------------------------------------

// Snapped coordinates (1/256 pixel) of a vertex at window (xw, yw), taken
// as vertex 0 of a triangle that covers the middle of the image.
std::pair<int32_t, int32_t> snapped(double xw, double yw) {
  const ClipVertex a = vertex(ndc_x(xw), ndc_y(yw));
  const ClipVertex b = vertex(0.9f, -0.9f), c = vertex(0.9f, 0.9f);
  SetupTriangle t;
  EXPECT_EQ(setup_triangle(a, b, c, params(), t), SetupResult::kKept);
  return {t.x[0], t.y[0]};
}

// Window 10 + 1/512 is exactly 2560.5 / 256: a tie, which goes to the even
// 2560 (round half up would give 2561); 10 + 3/512 = 2561.5 / 256 goes to
// 2562 (truncation would give 2561). The same in y, and below zero.
TEST(SetupSnap, TiesGoToEven) {
  EXPECT_EQ(snapped(10.0 + 1.0 / 512, 20.0), std::make_pair(2560, 5120));
  EXPECT_EQ(snapped(10.0 + 3.0 / 512, 20.0), std::make_pair(2562, 5120));
  EXPECT_EQ(snapped(30.0, 20.0 + 1.0 / 512), std::make_pair(7680, 5120));
  EXPECT_EQ(snapped(30.0, 20.0 + 3.0 / 512), std::make_pair(7680, 5122));
  EXPECT_EQ(snapped(-3.0 + 1.0 / 512, -5.0 + 3.0 / 512), std::make_pair(-768, -1278));  // -767.5, -1278.5
}

// Off a tie, to nearest.
TEST(SetupSnap, RoundsToNearest) {
  EXPECT_EQ(snapped(10.0 + 1.0 / 1024, 20.0 + 3.0 / 1024), std::make_pair(2560, 5121));
  EXPECT_EQ(snapped(100.0 - 1.0 / 1024, 50.25), std::make_pair(25600, 12864));
}

// ---- orientation, culling ----------------------------------------------------------

// Counter-clockwise in NDC (y up) is a front face. Setup orders the
// vertices clockwise on screen (y down), keeping vertex 0 first, so the
// doubled area is positive; it keeps the varyings with their vertices.
TEST(SetupOrientation, CounterClockwiseIsFrontAndReordered) {
  const ClipVertex a = vertex(-0.5f, -0.5f, 0.0f, 0);  // window (64, 192)
  const ClipVertex b = vertex(0.5f, -0.5f, 0.0f, 1);   // window (192, 192)
  const ClipVertex c = vertex(0.0f, 0.5f, 0.0f, 2);    // window (128, 64)
  SetupTriangle t;
  ASSERT_EQ(setup_triangle(a, b, c, params(), t), SetupResult::kKept);
  EXPECT_FALSE(t.back_facing);
  EXPECT_EQ(t.area2, int64_t(1) << 30);
  EXPECT_EQ(t.x[0], 64 * 256);
  EXPECT_EQ(t.y[0], 192 * 256);
  EXPECT_EQ(t.x[1], 128 * 256);  // c moved up to second place
  EXPECT_EQ(t.y[1], 64 * 256);
  EXPECT_EQ(t.x[2], 192 * 256);
  EXPECT_EQ(t.y[2], 192 * 256);
  // The b1 plane is 1 at b (now vertex 2: dx = 128, dy = 0) and 0 at a, c.
  EXPECT_EQ(t.var[kVarB1].at(128.0f, 0.0f), 1.0f);
  EXPECT_EQ(t.var[kVarB1].at(0.0f, 0.0f), 0.0f);
  EXPECT_EQ(t.var[kVarB1].at(64.0f, -128.0f), 0.0f);
}

TEST(SetupOrientation, ClockwiseIsBack) {
  const ClipVertex a = vertex(-0.5f, -0.5f), b = vertex(0.5f, -0.5f), c = vertex(0.0f, 0.5f);
  SetupTriangle t;
  ASSERT_EQ(setup_triangle(a, c, b, params(), t), SetupResult::kKept);
  EXPECT_TRUE(t.back_facing);
  EXPECT_GT(t.area2, 0);
  EXPECT_EQ(t.x[1], 128 * 256);  // already clockwise on screen: order kept
  EXPECT_EQ(t.x[2], 192 * 256);
}

TEST(SetupCull, BackAndFront) {
  const ClipVertex a = vertex(-0.5f, -0.5f), b = vertex(0.5f, -0.5f), c = vertex(0.0f, 0.5f);
  SetupParams p = params();
  SetupTriangle t;
  p.cull = CullMode::kBack;
  EXPECT_EQ(setup_triangle(a, b, c, p, t), SetupResult::kKept);
  EXPECT_EQ(setup_triangle(a, c, b, p, t), SetupResult::kCulled);
  p.cull = CullMode::kFront;
  EXPECT_EQ(setup_triangle(a, b, c, p, t), SetupResult::kCulled);
  EXPECT_EQ(setup_triangle(a, c, b, p, t), SetupResult::kKept);
  p.cull = CullMode::kNone;
  EXPECT_EQ(setup_triangle(a, b, c, p, t), SetupResult::kKept);
  EXPECT_EQ(setup_triangle(a, c, b, p, t), SetupResult::kKept);
}

// ---- degenerate and empty -------------------------------------------------------------

TEST(SetupDegenerate, ZeroAreaAfterSnapping) {
  SetupTriangle t;
  // Collinear.
  EXPECT_EQ(setup_triangle(vertex(-0.5f, -0.5f), vertex(0.0f, 0.0f), vertex(0.5f, 0.5f), params(), t),
            SetupResult::kDegenerate);
  // Two vertices 1e-4 pixel apart snap to one point.
  const float x = ndc_x(100.0), x_near = ndc_x(100.0001);
  ASSERT_NE(x, x_near);
  EXPECT_EQ(setup_triangle(vertex(x, 0.5f), vertex(x_near, 0.5f), vertex(0.0f, -0.5f), params(), t),
            SetupResult::kDegenerate);
  // Non-zero area in float, collinear after snapping: the middle vertex is
  // 1/1024 pixel off the line.
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.0), ndc_y(10.0)), vertex(ndc_x(20.0), ndc_y(10.0 + 1.0 / 1024)),
                           vertex(ndc_x(30.0), ndc_y(10.0)), params(), t),
            SetupResult::kDegenerate);
}

TEST(SetupEmpty, CoversNoSample) {
  SetupTriangle t;
  // Inside pixel (10, 10), away from its centre (10.5, 10.5).
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.6), ndc_y(10.1)), vertex(ndc_x(10.9), ndc_y(10.1)),
                           vertex(ndc_x(10.9), ndc_y(10.4)), params(), t),
            SetupResult::kEmpty);
  // Wholly right of the image.
  EXPECT_EQ(setup_triangle(vertex(1.1f, 0.0f), vertex(1.5f, 0.0f), vertex(1.3f, 0.5f), params(), t),
            SetupResult::kEmpty);
  // Its box holds sample (10.5, 10.5): not empty.
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.1), ndc_y(10.1)), vertex(ndc_x(10.9), ndc_y(10.1)),
                           vertex(ndc_x(10.9), ndc_y(10.9)), params(), t),
            SetupResult::kKept);
}

// A box of at most 2x2 pixel centres is decided by the rasterizers' edge
// test: empty when the triangle misses every centre in it, kept when it
// covers one, the top-left rule deciding a centre on an edge.
TEST(SetupEmpty, TinyTrianglesDecidedByTheirCentres) {
  SetupTriangle t;
  // Box over centre (10.5, 10.5), the triangle beside it (below-left of the diagonal).
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.1), ndc_y(10.2)), vertex(ndc_x(10.4), ndc_y(10.9)),
                           vertex(ndc_x(10.1), ndc_y(10.9)), params(), t),
            SetupResult::kEmpty);
  // Box over four centres, a sliver passing between them.
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.4), ndc_y(10.45)), vertex(ndc_x(11.6), ndc_y(11.55)),
                           vertex(ndc_x(11.6), ndc_y(11.56)), params(), t),
            SetupResult::kEmpty);
  // The same box, the triangle through centre (10.5, 10.5).
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.4), ndc_y(10.4)), vertex(ndc_x(11.6), ndc_y(10.6)),
                           vertex(ndc_x(10.4), ndc_y(11.6)), params(), t),
            SetupResult::kKept);
  // Centre (10.5, 10.5) exactly on an edge: a left edge (going up on
  // screen) keeps it, a right edge (going down) does not. Both windings,
  // as setup reorders the vertices.
  for (const bool flip : {false, true}) {
    const ClipVertex a = vertex(ndc_x(10.5), ndc_y(10.2)), b = vertex(ndc_x(10.5), ndc_y(10.8));
    const ClipVertex left = vertex(ndc_x(10.9), ndc_y(10.5)), right = vertex(ndc_x(10.1), ndc_y(10.5));
    EXPECT_EQ(flip ? setup_triangle(a, left, b, params(), t) : setup_triangle(a, b, left, params(), t),
              SetupResult::kKept);
    EXPECT_EQ(flip ? setup_triangle(a, right, b, params(), t) : setup_triangle(a, b, right, params(), t),
              SetupResult::kEmpty);
  }
  // Under MSAA (samples off the centre) the box alone decides.
  SetupParams msaa = params();
  msaa.sample_lo = 64;
  msaa.sample_hi = 192;
  EXPECT_EQ(setup_triangle(vertex(ndc_x(10.1), ndc_y(10.2)), vertex(ndc_x(10.4), ndc_y(10.9)),
                           vertex(ndc_x(10.1), ndc_y(10.9)), msaa, t),
            SetupResult::kKept);
}

// ---- bounding box, planes, offset -----------------------------------------------------

TEST(SetupBounds, SamplesInsideTheSnappedBox) {
  SetupTriangle t;
  ASSERT_EQ(setup_triangle(vertex(-0.5f, -0.5f), vertex(0.5f, -0.5f), vertex(0.0f, 0.5f), params(), t),
            SetupResult::kKept);
  // Window x, y in [64, 192]: sample centres 64.5 .. 191.5.
  EXPECT_EQ(t.min_x, 64);
  EXPECT_EQ(t.max_x, 191);
  EXPECT_EQ(t.min_y, 64);
  EXPECT_EQ(t.max_y, 191);
  // Clamped to the image.
  ASSERT_EQ(setup_triangle(vertex(-3.0f, -3.0f), vertex(3.0f, -3.0f), vertex(0.0f, 3.0f), params(), t),
            SetupResult::kKept);
  EXPECT_EQ(t.min_x, 0);
  EXPECT_EQ(t.max_x, kSide - 1);
  EXPECT_EQ(t.min_y, 0);
  EXPECT_EQ(t.max_y, kSide - 1);
}

// Depth plane from window depths 0.5, 0.75, 0.25 at window (64, 192),
// (192, 192), (128, 64): d = 0.5 + dx / 512 + 3 dy / 1024, exactly.
// Reversed (--ndc) stores (1 - z) / 2; 1/w is the constant 1.
TEST(SetupPlanes, DepthAndInverseW) {
  const ClipVertex a = vertex(-0.5f, -0.5f, 0.0f), b = vertex(0.5f, -0.5f, 0.5f), c = vertex(0.0f, 0.5f, -0.5f);
  SetupTriangle t;
  ASSERT_EQ(setup_triangle(a, b, c, params(), t), SetupResult::kKept);
  EXPECT_EQ(t.depth.v0, 0.5f);
  EXPECT_EQ(t.depth.dvdx, 1.0f / 512);
  EXPECT_EQ(t.depth.dvdy, 3.0f / 1024);
  EXPECT_EQ(t.depth_offset, 0.0f);
  EXPECT_EQ(t.inv_w.v0, 1.0f);
  EXPECT_EQ(t.inv_w.dvdx, 0.0f);
  EXPECT_EQ(t.inv_w.dvdy, 0.0f);

  SetupParams rev = params();
  rev.ndc_reversed = true;
  ASSERT_EQ(setup_triangle(a, b, c, rev, t), SetupResult::kKept);
  EXPECT_EQ(t.depth.v0, 0.5f);
  EXPECT_EQ(t.depth.dvdx, -1.0f / 512);
  EXPECT_EQ(t.depth.dvdy, -3.0f / 1024);
}

// Polygon offset through setup: factor 2, units 0 gives 2 * DZ with DZ =
// max(1/512, 3/1024); negated when depth is reversed.
TEST(SetupPlanes, PolygonOffsetFromSlope) {
  const ClipVertex a = vertex(-0.5f, -0.5f, 0.0f), b = vertex(0.5f, -0.5f, 0.5f), c = vertex(0.0f, 0.5f, -0.5f);
  SetupParams p = params();
  p.offset = {2.0f, 0.0f};
  SetupTriangle t;
  ASSERT_EQ(setup_triangle(a, b, c, p, t), SetupResult::kKept);
  EXPECT_EQ(t.depth_offset, 6.0f / 1024);
  p.ndc_reversed = true;
  ASSERT_EQ(setup_triangle(a, b, c, p, t), SetupResult::kKept);
  EXPECT_EQ(t.depth_offset, -6.0f / 1024);
}

// ---- the thread pool --------------------------------------------------------------------

// run(n, fn) calls fn(k) exactly once for every k in [0, n), fn(0) on the
// calling thread, and returns only when all are done; over many calls
// with growing and shrinking n (workers left over from a larger call must
// not run).
TEST(ThreadPool, RunsEveryIndexOnce) {
  ThreadPool pool;
  const std::thread::id caller = std::this_thread::get_id();
  for (int round = 0; round < 200; ++round) {
    const int n = 1 + (round * 7) % 9;
    std::vector<std::atomic<int>> hits(16);
    std::atomic<bool> zero_on_caller{false};
    pool.run(n, [&](int k) {
      if (k == 0) zero_on_caller = std::this_thread::get_id() == caller;
      ASSERT_GE(k, 0);
      ASSERT_LT(k, 16);
      hits[size_t(k)].fetch_add(1);
    });
    for (int k = 0; k < 16; ++k) ASSERT_EQ(hits[size_t(k)].load(), k < n ? 1 : 0) << "n " << n << " k " << k;
    ASSERT_TRUE(zero_on_caller.load());
  }
}

TEST(ThreadPool, ZeroJobsCallsNothing) {
  ThreadPool pool;
  std::atomic<int> calls{0};
  pool.run(0, [&](int) { ++calls; });
  pool.run(3, [&](int) { ++calls; });
  pool.run(0, [&](int) { ++calls; });
  EXPECT_EQ(calls.load(), 3);
}

// The jobs of one call really run at the same time: each waits until all
// have started (this would hang if the pool ran them one after another).
TEST(ThreadPool, JobsRunConcurrently) {
  ThreadPool pool;
  constexpr int kJobs = 4;
  std::atomic<int> started{0};
  pool.run(kJobs, [&](int) {
    started.fetch_add(1);
    while (started.load() < kJobs) std::this_thread::yield();
  });
  EXPECT_EQ(started.load(), kJobs);
}

}  // namespace
}  // namespace catmull::detail
