// The top-left fill rule, pixel by pixel: small triangles on 8x8 images whose
// edges run exactly through pixel centres (horizontal, vertical and diagonal;
// top, bottom, left and right edges), rendered with both windings and both
// rasterizers, against an independent implementation of the rule as
// conventions.md words it: "A sample exactly on an edge is inside only if
// that edge is a top edge (horizontal, the other vertex below it) or a left
// edge." Every coordinate here is a multiple of 1/2 pixel, so the check's
// double arithmetic is exact and the renderer's 1/256 snapping moves nothing.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "catmull/catmull.h"

namespace catmull {
namespace {

constexpr int kSize = 8;  // image side: x_ndc = 2 x_w / 8 - 1 is exact in float

struct P {
  double x, y;  // window coordinates, pixels, y down
};
using Tri = std::array<P, 3>;

// Which side of the line through a and b the point p is on: > 0, < 0, or 0
// exactly on it (exact for half-pixel coordinates).
double side(const P& a, const P& b, const P& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// The edge a-b of a triangle whose third vertex is c, classified from the
// rule's words alone (no winding involved): a top edge is horizontal with
// the third vertex below it (larger y, y down); a left edge is a
// non-horizontal edge with the triangle's interior to its right, i.e. the
// third vertex lies right of the edge's line at the third vertex's height.
bool is_top_or_left(const P& a, const P& b, const P& c) {
  if (a.y == b.y) return c.y > a.y;
  const double x_on_edge = a.x + (c.y - a.y) * (b.x - a.x) / (b.y - a.y);
  return c.x > x_on_edge;
}

// Whether sample s is inside triangle t under the top-left rule: on the
// interior side of every edge, or exactly on an edge that is top or left.
bool covers(const Tri& t, const P& s) {
  for (int k = 0; k < 3; ++k) {
    const P& a = t[k];
    const P& b = t[(k + 1) % 3];
    const P& c = t[(k + 2) % 3];
    const double sp = side(a, b, s);
    const double sc = side(a, b, c);
    if (sp == 0.0) {
      if (!is_top_or_left(a, b, c)) return false;
    } else if ((sp > 0.0) != (sc > 0.0)) {
      return false;
    }
  }
  return true;
}

std::vector<bool> expected_coverage(const Tri& t) {
  std::vector<bool> out(kSize * kSize);
  for (int j = 0; j < kSize; ++j)
    for (int i = 0; i < kSize; ++i) out[size_t(j * kSize + i)] = covers(t, {i + 0.5, j + 0.5});
  return out;
}

// The id AOV of triangle t alone (vertices in the given order) as coverage.
std::vector<bool> rendered_coverage(const Tri& t, Rasterizer rasterizer) {
  Mesh mesh;
  for (const P& p : t) {
    // x_ndc = 2 x_w / W - 1, y_ndc = 1 - 2 y_w / H: exact in float here.
    mesh.positions.emplace_back(float(2.0 * p.x / kSize - 1.0), float(1.0 - 2.0 * p.y / kSize), 0.0f);
  }
  mesh.indices = {0, 1, 2};
  Scene scene;
  scene.meshes.push_back(mesh);
  RenderOptions options;
  options.width = kSize;
  options.height = kSize;
  options.ndc = true;
  options.rasterizer = rasterizer;
  options.aovs = kAovId;
  options.shading = Shading::kUnlit;
  Framebuffer fb;
  Renderer renderer;
  const Result<RenderStats> result = renderer.render(scene, Camera{}, options, fb);
  EXPECT_TRUE(result.ok());
  std::vector<bool> out(kSize * kSize);
  if (!result) return out;
  for (size_t p = 0; p < out.size(); ++p) {
    EXPECT_TRUE(fb.id[p] == 0 || fb.id[p] == kNoTriangle) << fb.id[p];
    out[p] = fb.id[p] == 0;
  }
  return out;
}

std::string picture(const std::vector<bool>& want, const std::vector<bool>& got) {
  std::ostringstream s;
  s << "\n  ('#' both, '.' neither, '+' rendered only, '-' expected only)\n";
  for (int j = 0; j < kSize; ++j) {
    s << "  ";
    for (int i = 0; i < kSize; ++i) {
      const size_t p = size_t(j * kSize + i);
      s << (want[p] ? (got[p] ? '#' : '-') : (got[p] ? '+' : '.'));
    }
    s << "\n";
  }
  return s.str();
}

std::string describe(const Tri& t) {
  std::ostringstream s;
  s << "(" << t[0].x << "," << t[0].y << ") (" << t[1].x << "," << t[1].y << ") (" << t[2].x << ","
    << t[2].y << ")";
  return s.str();
}

// Renders t in both windings on both rasterizers; each must match the rule.
// Returns the expected coverage for further checks.
std::vector<bool> expect_rule(const Tri& t) {
  const std::vector<bool> want = expected_coverage(t);
  const Tri reversed{t[0], t[2], t[1]};
  for (const Tri& order : {t, reversed}) {
    for (Rasterizer r : {Rasterizer::kEdge, Rasterizer::kScanline}) {
      const std::vector<bool> got = rendered_coverage(order, r);
      EXPECT_EQ(got, want) << describe(order) << (r == Rasterizer::kEdge ? " edge" : " scanline")
                           << picture(want, got);
    }
  }
  return want;
}

bool at(const std::vector<bool>& cov, int i, int j) { return cov[size_t(j * kSize + i)]; }

// ---- the checker against the rule's plain cases ------------------------------

// The independent checker agrees with the rule on obvious cases, so the
// comparisons below compare against the rule and not against a copy of
// the renderer: a horizontal top edge is in, a bottom edge out, a vertical
// left edge in, a right edge out.
TEST(FillRuleChecker, PlainCases) {
  const Tri t{{{1.5, 1.5}, {5.5, 1.5}, {1.5, 5.5}}};  // top edge y = 1.5, left edge x = 1.5
  EXPECT_TRUE(covers(t, {1.5, 1.5}));
  EXPECT_TRUE(covers(t, {3.5, 1.5}));
  EXPECT_TRUE(covers(t, {1.5, 3.5}));
  EXPECT_FALSE(covers(t, {3.5, 3.5}));  // on the hypotenuse: a right edge
  EXPECT_FALSE(covers(t, {5.5, 1.5}));  // vertex shared by top and right edges
  const Tri b{{{6.5, 6.5}, {2.5, 6.5}, {6.5, 2.5}}};  // bottom edge y = 6.5, right x = 6.5
  EXPECT_FALSE(covers(b, {4.5, 6.5}));
  EXPECT_FALSE(covers(b, {6.5, 4.5}));
  EXPECT_TRUE(covers(b, {4.5, 4.5}));  // on the hypotenuse: a left edge
}

// ---- hand-made triangles ------------------------------------------------------

// Top edge and left edge through rows/columns of centres: both included;
// the diagonal (a right edge) through centres excluded.
TEST(FillRule, TopLeftRightTriangle) {
  const std::vector<bool> c = expect_rule({{{0.5, 1.5}, {6.5, 1.5}, {0.5, 7.5}}});
  EXPECT_TRUE(at(c, 0, 1));   // top-left vertex
  EXPECT_TRUE(at(c, 3, 1));   // on the top edge
  EXPECT_TRUE(at(c, 0, 4));   // on the left edge
  EXPECT_FALSE(at(c, 3, 4));  // on the diagonal right edge
  EXPECT_TRUE(at(c, 2, 4));
}

// Bottom edge and right edge through centres: both excluded; the diagonal
// is a left edge and included.
TEST(FillRule, BottomRightRightTriangle) {
  const std::vector<bool> c = expect_rule({{{7.5, 6.5}, {1.5, 6.5}, {7.5, 0.5}}});
  EXPECT_FALSE(at(c, 4, 6));  // on the bottom edge
  EXPECT_FALSE(at(c, 7, 3));  // on the right edge
  EXPECT_TRUE(at(c, 4, 3));   // on the diagonal left edge
}

// Apex up, horizontal bottom edge through centres: excluded.
TEST(FillRule, ApexUpBottomEdge) {
  const std::vector<bool> c = expect_rule({{{3.5, 0.5}, {7.5, 6.5}, {0.5, 6.5}}});
  EXPECT_FALSE(at(c, 3, 6));
  EXPECT_TRUE(at(c, 3, 5));
}

// Apex down, horizontal top edge through centres: included.
TEST(FillRule, ApexDownTopEdge) {
  const std::vector<bool> c = expect_rule({{{0.5, 1.5}, {7.5, 1.5}, {4.0, 7.5}}});
  EXPECT_TRUE(at(c, 1, 1));
  EXPECT_TRUE(at(c, 6, 1));
}

// A vertical left edge and a vertical right edge on other triangles, and
// slopes of 2 and 1/2 through centres.
TEST(FillRule, VerticalEdgesAndSteepSlopes) {
  expect_rule({{{1.5, 0.5}, {5.5, 4.5}, {1.5, 7.5}}});   // left x = 1.5
  expect_rule({{{6.5, 0.5}, {6.5, 7.5}, {1.5, 3.5}}});   // right x = 6.5
  expect_rule({{{0.5, 0.5}, {3.5, 6.5}, {7.5, 2.5}}});   // slope 2 and others
  expect_rule({{{0.5, 6.5}, {6.5, 3.5}, {7.5, 7.5}}});   // slope -1/2
}

// Vertices on pixel corners: only the diagonals can pass through centres.
TEST(FillRule, CornerVertices) {
  expect_rule({{{0.0, 0.0}, {8.0, 8.0}, {0.0, 8.0}}});
  expect_rule({{{0.0, 0.0}, {8.0, 0.0}, {8.0, 8.0}}});
  expect_rule({{{1.0, 0.0}, {7.0, 6.0}, {1.0, 6.0}}});
}

// One-pixel triangles whose vertex sits on the sample.
TEST(FillRule, SampleOnVertex) {
  const std::vector<bool> in = expect_rule({{{2.5, 2.5}, {3.5, 2.5}, {2.5, 3.5}}});
  EXPECT_TRUE(at(in, 2, 2));  // the vertex joins a top and a left edge
  const std::vector<bool> out = expect_rule({{{2.5, 2.5}, {1.5, 2.5}, {2.5, 1.5}}});
  EXPECT_FALSE(at(out, 2, 2));  // joins a bottom and a right edge
}

// Two triangles sharing a diagonal through centres: every sample of the
// square goes to exactly one of them, the one the rule names.
TEST(FillRule, SharedDiagonal) {
  const Tri upper{{{0.5, 0.5}, {7.5, 0.5}, {7.5, 7.5}}};
  const Tri lower{{{0.5, 0.5}, {7.5, 7.5}, {0.5, 7.5}}};
  const std::vector<bool> a = expect_rule(upper);
  const std::vector<bool> b = expect_rule(lower);
  for (int j = 0; j < kSize; ++j) {
    for (int i = 0; i < kSize; ++i) {
      EXPECT_FALSE(at(a, i, j) && at(b, i, j)) << i << "," << j;
    }
  }
  // The upper triangle lies right of the diagonal: it is the upper's left
  // edge and the lower's right edge.
  EXPECT_TRUE(at(a, 3, 3));
  EXPECT_FALSE(at(b, 3, 3));
}

// 600 random triangles with vertices on the half-pixel lattice of the
// image (edges through centres in every direction), fixed seed.
TEST(FillRule, RandomHalfPixelTriangles) {
  std::mt19937 rng(1234);
  auto coordinate = [&] { return double(rng() % 17) * 0.5; };  // 0, 0.5, .. 8
  int tested = 0, with_ties = 0;
  while (tested < 600) {
    Tri t;
    for (P& p : t) p = {coordinate(), coordinate()};
    if (side(t[0], t[1], t[2]) == 0.0) continue;  // degenerate
    ++tested;
    bool tie = false;
    for (int j = 0; j < kSize; ++j)
      for (int i = 0; i < kSize; ++i)
        for (int k = 0; k < 3; ++k) tie |= side(t[k], t[(k + 1) % 3], {i + 0.5, j + 0.5}) == 0.0;
    with_ties += tie;
    expect_rule(t);
    if (HasFailure()) break;
  }
  EXPECT_GT(with_ties, 300);  // the set really exercises ties
}

}  // namespace
}  // namespace catmull
