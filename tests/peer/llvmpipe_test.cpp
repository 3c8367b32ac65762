// catmull against Mesa's llvmpipe (tests/peer/gl_reference.h): triangle ids
// per pixel, eye depth where both drew the same triangle, unlit colour.
// Both renderers get bit-identical clip coordinates (catmull's own
// transform_to_clip of the standard projection), so on geometry inside the
// viewport they snap every vertex to the same 1/256 px and must resolve
// every edge tie the same way (conventions.md, "Window and pixels";
// /work/shared/llvmpipe-notes.md).
//
// Every case prints one line, easy to grep (the first five fields are the
// headline figures, diagnostics follow):
//   peer: case=NAME pixels=N same_id=M differ=K max_rel_depth=E ...
// NAME is scene/WIDTHxHEIGHT/rasterizer/depth-mode. differ counts pixels
// whose ids differ (one side empty counts too); each one is classified by
// an exact integer re-implementation of the fill rule as a coverage
// difference or a depth-test decision (both triangles cover the sample).
//
// Eye depth: llvmpipe does not follow conventions.md's interpolation
// contract, so a blanket 1e-4 agreement cannot hold. It sets up its
// attribute planes (1/w included) in float32 from the unsnapped window
// positions and evaluates them from the framebuffer origin (Mesa's
// lp_state_setup.c, see its FIXME on accuracy); catmull sets them up from
// the snapped vertices, in double, relative to vertex 0. Measured here, the
// llvmpipe value matches the exact unsnapped plane (within its float32
// error, which reaches ~5e-3 on slivers) and catmull's the exact snapped
// plane (within ~1e-7 on all but steep, large triangles); the raw
// difference exceeds 1e-4 on a few pixels of every perspective case, up to
// ~1e-2 relative. What is asserted, on same-id pixels:
//   1. catmull against the exact value of its own contract (the snapped 1/w
//      plane, in double) on every pixel, within the rounding bound of a
//      float32 plane evaluation (kPlaneUlps);
//   2. catmull against llvmpipe within kMaxRelDepth on every pixel where
//      the comparison is meaningful: the exact snapped and unsnapped planes
//      agree and llvmpipe's estimated float32 error is small (both within
//      kSetupAgreement) -- depth_compared counts them;
//   3. everywhere, catmull against llvmpipe within kMaxRelDepth plus what
//      the difference of the two exact planes, llvmpipe's estimated error
//      and catmull's bound account for (depth_unexplained, must be 0).
// max_rel_depth in the summary is the raw catmull-vs-llvmpipe maximum over
// all same-id pixels, and depth_over how many of them exceed kMaxRelDepth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "catmull/catmull.h"
#include "peer/gl_reference.h"
#include "support/test_scenes.h"

namespace catmull {
namespace {

using peer::GlBatch;
using peer::GlImage;
using peer::GlReference;

// On-screen geometry: at least this share of the pixels carries the same
// id in both renderers, and no pixel differs in coverage (only depth-test
// decisions between two covering triangles may differ).
constexpr double kMinSameIdOnScreen = 0.9999;
// Geometry crossing the image border: llvmpipe clips it to the viewport for
// real and re-snaps the clipped vertices, which moves those edges by under
// 1/256 px (llvmpipe-notes.md, "Triangles that cross the image border": 13
// of 921,600 pixels on a grid spanning past the screen). catmull never
// clips inside its guard band, so a few ids near the border may differ.
// Loose on purpose.
constexpr double kMaxDifferCrossingBorder = 0.001;
// Relative eye-depth agreement with llvmpipe (the brief's figure).
constexpr double kMaxRelDepth = 1e-4;
// Pixels where the exact snapped-vertex and unsnapped-vertex 1/w planes
// agree to this, relative, and where llvmpipe's estimated float32 error is
// below it too, are compared with llvmpipe at kMaxRelDepth.
constexpr double kSetupAgreement = 1e-5;
// catmull's eye depth against its exact contract value: a float32 plane
// evaluation (v0 + dvdx dx) + dvdy dy with dvdx, dvdy rounded once has
// error at most ~4 roundings of the largest partial sum, plus the
// reciprocal's rounding: 4 * 2^-24 * (|v0| + |dvdx dx| + |dvdy dy|) / |v|
// + 2^-23, relative.
constexpr double kPlaneUlps = 4.0;
// Unlit colour: the same linear base colour encoded to sRGB8 by each; the
// two encoders may round differently right at a code boundary.
constexpr int kMaxColorDiff = 1;

struct Resolution {
  int width;
  int height;
};
// Two common sizes and an odd one (odd W/2 and H/2: the viewport offset is
// not an integer).
constexpr Resolution kResolutions[] = {{640, 480}, {1280, 720}, {333, 199}};

const char* name_of(Rasterizer r) { return r == Rasterizer::kEdge ? "edge" : "scanline"; }
const char* name_of(DepthMode m) { return m == DepthMode::kStandard ? "standard" : "reversed"; }

float aspect_of(int width, int height) { return float(width) / float(height); }

// Random numbers straight from std::mt19937 (its sequence is fixed by the
// standard; std::uniform_*_distribution is not), as tests/support does.
class Bits {
 public:
  explicit Bits(uint32_t seed) : gen_(seed) {}
  float uniform(float lo, float hi) { return lo + (hi - lo) * (float(gen_() >> 8) * 0x1p-24f); }
  bool coin() { return (gen_() >> 31) != 0; }

 private:
  std::mt19937 gen_;
};

// ---- what catmull's setup does, re-done exactly in the test ------------------

// One clip-space vertex through conventions.md's "Window and pixels": r = 1/w,
// NDC in float32, viewport by fma in float32, snap to 1/256 px (ties to even).
struct WindowVertex {
  float xw, yw;    // unsnapped window position, pixels, y down
  int64_t sx, sy;  // snapped, 1/256 px
  float r;         // 1 / w_clip
  float z_ndc;
};

WindowVertex to_window(const glm::vec4& c, int width, int height) {
  WindowVertex v;
  v.r = 1.0f / c.w;
  const float x_ndc = c.x * v.r, y_ndc = c.y * v.r;
  v.z_ndc = c.z * v.r;
  const float hw = float(width) * 0.5f, hh = float(height) * 0.5f;
  v.xw = std::fma(x_ndc, hw, hw);
  v.yw = std::fma(-y_ndc, hh, hh);
  v.sx = int64_t(std::nearbyint(v.xw * float(kSubpixelScale)));
  v.sy = int64_t(std::nearbyint(v.yw * float(kSubpixelScale)));
  return v;
}

// A plane a(x, y) = a0 + dadx (x - ox) + dady (y - oy), in double.
struct ExactPlane {
  double a0, dadx, dady, ox, oy;
  double at(double x, double y) const { return a0 + dadx * (x - ox) + dady * (y - oy); }
  // |a0| + |dadx (x - ox)| + |dady (y - oy)|: what a float32 evaluation's
  // rounding error scales with.
  double magnitude(double x, double y) const {
    return std::fabs(a0) + std::fabs(dadx * (x - ox)) + std::fabs(dady * (y - oy));
  }
};

// The diagnostic oracle of one triangle, exact integers and double.
struct OracleTriangle {
  WindowVertex v[3];

  // Whether the centre of pixel (px, py) is covered, by conventions.md's
  // rule on the snapped vertices: exact edge functions, top-left rule.
  bool covers(int px, int py) const { return edge_test(px, py) > 0; }

  // Whether the centre of pixel (px, py) lies exactly on an edge (E == 0).
  bool on_edge(int px, int py) const { return edge_test(px, py) == 2; }

  // 0: outside; 1: strictly inside; 2: on an edge and inside by the top-left rule.
  int edge_test(int px, int py) const {
    int64_t x[3], y[3];
    for (int i = 0; i < 3; ++i) x[i] = v[i].sx, y[i] = v[i].sy;
    const int64_t area2 = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    if (area2 == 0) return 0;
    if (area2 < 0) std::swap(x[1], x[2]), std::swap(y[1], y[2]);  // clockwise on screen
    const int64_t sx = int64_t(px) * kSubpixelScale + kSubpixelHalf;
    const int64_t sy = int64_t(py) * kSubpixelScale + kSubpixelHalf;
    int result = 1;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      const int64_t dx = x[j] - x[i], dy = y[j] - y[i];
      const int64_t e = dx * (sy - y[i]) - dy * (sx - x[i]);
      const bool top_left = dy < 0 || (dy == 0 && dx > 0);
      if (e < 0 || (e == 0 && !top_left)) return 0;
      if (e == 0) result = 2;
    }
    return result;
  }

  // The plane through a[i] at the vertices: the snapped ones, relative to
  // vertex 0 (catmull), or the unsnapped float window positions (what
  // llvmpipe's setup uses).
  ExactPlane plane(const double a[3], bool snapped) const {
    double x[3], y[3];
    for (int i = 0; i < 3; ++i) {
      x[i] = snapped ? double(v[i].sx) / kSubpixelScale : double(v[i].xw);
      y[i] = snapped ? double(v[i].sy) / kSubpixelScale : double(v[i].yw);
    }
    const double dx1 = x[1] - x[0], dy1 = y[1] - y[0], dx2 = x[2] - x[0], dy2 = y[2] - y[0];
    const double det = dx1 * dy2 - dx2 * dy1;
    const double d1 = a[1] - a[0], d2 = a[2] - a[0];
    return {a[0], (d1 * dy2 - d2 * dy1) / det, (d2 * dx1 - d1 * dx2) / det, x[0], y[0]};
  }

  ExactPlane inv_w(bool snapped) const {
    const double r[3] = {v[0].r, v[1].r, v[2].r};
    return plane(r, snapped);
  }

  // An estimate of llvmpipe's relative error in 1/w at the centre of pixel
  // (px, py) (lp_state_setup.c): its plane comes from float32 differences
  // of the unsnapped positions (error growing with the condition number k
  // of the 2x2 setup, large for slivers) and is evaluated from the
  // framebuffer origin (error growing with |dadx x| + |dady y|). Checked
  // against llvmpipe's measured deviation from the exact unsnapped plane:
  // it bounds it on every pixel of these cases (at most 0.77 of it).
  double llvmpipe_error(int px, int py) const {
    const ExactPlane p = inv_w(false);
    const double dx01 = double(v[0].xw) - v[1].xw, dy01 = double(v[0].yw) - v[1].yw;
    const double dx20 = double(v[2].xw) - v[0].xw, dy20 = double(v[2].yw) - v[0].yw;
    double m = 0.0;
    for (const WindowVertex& w : v) m = std::max({m, std::fabs(double(w.xw)), std::fabs(double(w.yw))});
    const double k = (std::fabs(dx01 * dy20) + std::fabs(dx20 * dy01) +
                      m * (std::fabs(dx01) + std::fabs(dy01) + std::fabs(dx20) + std::fabs(dy20))) /
                     std::fabs(dx01 * dy20 - dx20 * dy01);
    const double x = px + 0.5, y = py + 0.5;
    const double a0_origin = p.at(0.0, 0.0);
    const double from_setup = k * (std::fabs(p.dadx * (x - p.ox)) + std::fabs(p.dady * (y - p.oy)));
    const double from_origin = std::fabs(a0_origin) + std::fabs(p.dadx * x) + std::fabs(p.dady * y);
    return 0x1p-22 * (from_setup + from_origin) / std::fabs(p.at(x, y));
  }

  // Standard window depth (z_ndc + 1) / 2 at the centre of pixel (px, py).
  double window_depth(int px, int py) const {
    const double d[3] = {v[0].z_ndc * 0.5 + 0.5, v[1].z_ndc * 0.5 + 0.5, v[2].z_ndc * 0.5 + 0.5};
    return plane(d, true).at(px + 0.5, py + 0.5);
  }
};

// ---- comparison ------------------------------------------------------------------

struct Comparison {
  size_t pixels = 0;
  size_t same_id = 0;          // equal ids, both empty included
  size_t differ = 0;
  size_t differ_coverage = 0;  // of those: not both triangles cover the sample
  size_t differ_depth = 0;     // both cover it: a depth-test decision
  int max_border_distance = 0; // of the coverage differences, px to the nearest image edge (0: none)
  size_t covered = 0;          // pixels where llvmpipe drew something
  size_t edge_ties = 0;        // same id, sample exactly on an edge of that triangle
  // Eye depth over pixels with the same non-empty id:
  double max_rel_depth = 0.0;      // catmull vs llvmpipe, all of them
  size_t depth_over = 0;           // beyond kMaxRelDepth, all of them
  size_t depth_compared = 0;       // where the comparison is meaningful (kSetupAgreement)
  double max_rel_compared = 0.0;   // catmull vs llvmpipe on those
  size_t compared_over = 0;        // of those, beyond kMaxRelDepth
  size_t depth_unexplained = 0;    // beyond kMaxRelDepth plus what the setups account for
  double max_err_exact = 0.0;      // catmull vs its exact contract value
  size_t exact_over = 0;           // beyond the float32 evaluation bound
  int max_color_diff = 0;
};

Comparison compare(const Framebuffer& fb, const GlImage& gl, const std::vector<OracleTriangle>& tris,
                   bool eye_depth, std::string* examples) {
  Comparison c;
  c.pixels = fb.pixel_count();
  int shown = 0;
  for (size_t p = 0; p < c.pixels; ++p) {
    const int px = int(p % size_t(fb.width)), py = int(p / size_t(fb.width));
    const uint32_t a = fb.id[p], b = gl.id[p];
    if (b != kNoTriangle) ++c.covered;
    if (a != b) {
      ++c.differ;
      const bool cover_a = a != kNoTriangle && tris[a].covers(px, py);
      const bool cover_b = b != kNoTriangle && tris[b].covers(px, py);
      char line[256];
      if (cover_a && cover_b) {
        ++c.differ_depth;
        const double za = tris[a].window_depth(px, py), zb = tris[b].window_depth(px, py);
        std::snprintf(line, sizeof line,
                      "  (x=%d, y=%d) catmull=%u llvmpipe=%u: both cover it; depth decision, standard window "
                      "depths %.9g vs %.9g\n",
                      px, py, a, b, za, zb);
      } else {
        ++c.differ_coverage;
        const int border = std::min({px, py, fb.width - 1 - px, fb.height - 1 - py});
        c.max_border_distance = std::max(c.max_border_distance, border);
        std::snprintf(line, sizeof line,
                      "  (x=%d, y=%d) catmull=%u llvmpipe=%u: coverage (by the rule catmull's %s, llvmpipe's "
                      "%s), %d px from the border\n",
                      px, py, a, b, cover_a ? "covers" : "does not cover",
                      cover_b ? "covers" : "does not cover", border);
      }
      if (shown++ < 6) *examples += line;
      continue;
    }
    ++c.same_id;
    if (a == kNoTriangle) continue;
    if (tris[a].on_edge(px, py)) ++c.edge_ties;
    for (int k = 0; k < 4; ++k) {
      c.max_color_diff = std::max(c.max_color_diff, std::abs(int(fb.color[4 * p + k]) - int(gl.color[4 * p + k])));
    }
    if (!eye_depth) continue;
    const double x = px + 0.5, y = py + 0.5;
    const double dc = fb.depth[p], dg = gl.depth[p];
    const double rel = std::fabs(dc - dg) / dg;
    c.max_rel_depth = std::max(c.max_rel_depth, rel);
    if (!(rel <= kMaxRelDepth)) ++c.depth_over;

    const ExactPlane snapped = tris[a].inv_w(true);
    const double exact = 1.0 / snapped.at(x, y);
    const double err = std::fabs(dc - exact) / exact;
    const double bound = kPlaneUlps * 0x1p-24 * snapped.magnitude(x, y) * exact + 0x1p-23;
    c.max_err_exact = std::max(c.max_err_exact, err);
    if (!(err <= bound)) ++c.exact_over;

    const double unsnapped = 1.0 / tris[a].inv_w(false).at(x, y);
    // What the two setups account for at this pixel: the difference of their
    // exact planes, llvmpipe's float32 error, catmull's float32 error.
    const double setup_diff = std::fabs(exact - unsnapped) / unsnapped;
    const double llvmpipe_err = tris[a].llvmpipe_error(px, py);
    if (!(rel <= kMaxRelDepth + setup_diff + llvmpipe_err + bound)) ++c.depth_unexplained;
    if (setup_diff <= kSetupAgreement && llvmpipe_err <= kSetupAgreement) {
      ++c.depth_compared;
      c.max_rel_compared = std::max(c.max_rel_compared, rel);
      if (!(rel <= kMaxRelDepth)) ++c.compared_over;
    }
  }
  return c;
}

// Clip coordinates of every triangle corner in index order: transform_to_clip
// of the standard projection, or (p, 1) for ndc meshes.
std::vector<glm::vec4> corner_clip(const Mesh& mesh, const glm::mat4& clip_from_world, bool ndc) {
  std::vector<glm::vec4> out;
  out.reserve(mesh.indices.size());
  for (uint32_t i : mesh.indices) {
    const glm::vec3& p = mesh.positions[i];
    out.push_back(ndc ? glm::vec4(p, 1.0f) : transform_to_clip(clip_from_world, p));
  }
  return out;
}

// Strictly inside the view volume (|x|, |y|, |z| < w): llvmpipe clips nothing.
bool inside_view_volume(const glm::vec4& c) {
  return c.w > 0.0f && std::fabs(c.x) < c.w && std::fabs(c.y) < c.w && std::fabs(c.z) < c.w;
}

// The triangles of `mesh` whose three corners are inside the view volume of
// `camera` at this image size, as a new mesh (positions, indices and material
// only; ids renumbered in order).
Mesh on_screen_part(const Mesh& mesh, const Camera& camera, int width, int height) {
  const glm::mat4 m = clip_matrix(camera, width, height, DepthMode::kStandard);
  Mesh out;
  out.name = mesh.name + "_on_screen";
  out.material = mesh.material;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t* idx = &mesh.indices[3 * t];
    bool inside = true;
    for (int k = 0; k < 3; ++k) inside = inside && inside_view_volume(transform_to_clip(m, mesh.positions[idx[k]]));
    if (!inside) continue;
    for (int k = 0; k < 3; ++k) {
      out.indices.push_back(uint32_t(out.positions.size()));
      out.positions.push_back(mesh.positions[idx[k]]);
    }
  }
  return out;
}

// ---- local scenes (the soups and the border grid come from tests/support) ------

// Splits each quad of a (cells_x + 1) x (cells_y + 1) vertex grid along a
// random diagonal (winding does not matter here: culling is off).
void add_grid_triangles(Mesh& mesh, int cells_x, int cells_y, Bits& bits, bool random_winding) {
  const uint32_t row = uint32_t(cells_x + 1);
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (random_winding && bits.coin()) std::swap(b, c);
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  };
  for (int j = 0; j < cells_y; ++j) {
    for (int i = 0; i < cells_x; ++i) {
      const uint32_t v00 = uint32_t(j) * row + uint32_t(i), v10 = v00 + 1;
      const uint32_t v01 = v00 + row, v11 = v01 + 1;
      if (bits.coin()) {
        add(v00, v10, v11);
        add(v00, v11, v01);
      } else {
        add(v00, v10, v01);
        add(v10, v11, v01);
      }
    }
  }
}

// A wavy height field over [-2, 2]^2 in x-z (y up), interior vertices
// jittered by up to 0.2 of a cell (quads stay convex, no fold-overs).
Mesh make_terrain(int cells, uint32_t seed) {
  Bits bits(seed);
  Mesh mesh;
  mesh.name = "terrain";
  mesh.material.base_color = glm::vec4(0.3f, 0.6f, 0.2f, 1.0f);
  const float cell = 4.0f / float(cells);
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      const bool interior = i > 0 && i < cells && j > 0 && j < cells;
      const float x = -2.0f + cell * (float(i) + (interior ? bits.uniform(-0.2f, 0.2f) : 0.0f));
      const float z = -2.0f + cell * (float(j) + (interior ? bits.uniform(-0.2f, 0.2f) : 0.0f));
      const float y = 0.35f * std::sin(1.7f * x + 0.3f) * std::cos(2.3f * z) + 0.1f * std::sin(5.0f * x + 4.0f * z);
      mesh.positions.emplace_back(x, y, z);
    }
  }
  add_grid_triangles(mesh, cells, cells, bits, false);
  return mesh;
}

// A UV sphere, counter-clockwise seen from outside.
Mesh make_sphere(glm::vec3 center, float radius, int slices, int stacks) {
  Mesh mesh;
  mesh.name = "sphere";
  mesh.material.base_color = glm::vec4(0.8f, 0.2f, 0.1f, 1.0f);
  constexpr float kPi = std::numbers::pi_v<float>;
  for (int j = 0; j <= stacks; ++j) {
    const float phi = kPi * float(j) / float(stacks);
    for (int i = 0; i <= slices; ++i) {
      const float theta = 2.0f * kPi * float(i) / float(slices);
      mesh.positions.push_back(center + radius * glm::vec3(std::sin(phi) * std::cos(theta), std::cos(phi),
                                                           -std::sin(phi) * std::sin(theta)));
    }
  }
  const uint32_t row = uint32_t(slices + 1);
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      const uint32_t a = uint32_t(j) * row + uint32_t(i), b = a + row;
      if (j > 0) mesh.indices.insert(mesh.indices.end(), {a, b, a + 1});
      if (j < stacks - 1) mesh.indices.insert(mesh.indices.end(), {a + 1, b, b + 1});
    }
  }
  return mesh;
}

// Clip coordinates with w = 1 (render with options.ndc): a regular grid of
// cells_x x cells_y cells inside [-0.95, 0.95]^2 whose vertices sit on
// pixel centres of a width x height image, random diagonals and winding.
// Every grid line is then an exact edge tie at each sample it passes
// through (vertical, horizontal and diagonal ties), all decided by the
// top-left rule. z in (-1, 1) varies smoothly.
Mesh make_tie_grid(int cells_x, int cells_y, int width, int height, uint32_t seed) {
  Bits bits(seed);
  Mesh mesh;
  mesh.name = "tie_grid";
  constexpr double kExtent = 0.95;
  for (int j = 0; j <= cells_y; ++j) {
    for (int i = 0; i <= cells_x; ++i) {
      const double x_ndc = -kExtent + 2.0 * kExtent * i / cells_x;
      const double y_ndc = -kExtent + 2.0 * kExtent * j / cells_y;
      // Nearest pixel centre, back to NDC in double with one rounding; the
      // float32 viewport transform lands within far less than 1/512 px of
      // it, so it snaps exactly there.
      const double xw = std::floor((x_ndc + 1.0) * 0.5 * width) + 0.5;
      const double yw = std::floor((1.0 - y_ndc) * 0.5 * height) + 0.5;
      const float x = float(2.0 * xw / width - 1.0);
      const float y = float(1.0 - 2.0 * yw / height);
      mesh.positions.emplace_back(x, y, 0.6f * std::sin(2.0f * x + 0.5f) * std::cos(1.5f * y));
    }
  }
  add_grid_triangles(mesh, cells_x, cells_y, bits, true);
  return mesh;
}

// Looks at the centre of `bounds` from direction `from`, far enough that
// its bounding sphere fits both fields of view with 5% to spare, so every
// vertex is on screen.
Camera orbit_camera(const Bounds& bounds, float aspect, glm::vec3 from, float view_angle_deg = 40.0f) {
  Camera c;
  c.view_angle_deg = view_angle_deg;
  const float radius = bounds.radius();
  const float half_v = glm::radians(view_angle_deg) * 0.5f;
  const float half = std::min(half_v, std::atan(std::tan(half_v) * aspect));
  const float distance = 1.05f * radius / std::sin(half);
  c.focal_point = bounds.center();
  c.position = c.focal_point + glm::normalize(from) * distance;
  c.near = (distance - radius) * 0.5f;
  c.far = distance + 2.0f * radius;
  return c;
}

// ---- the fixture -----------------------------------------------------------------

class LlvmpipeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<GlReference*> r = GlReference::shared_llvmpipe();
    if (!r) GTEST_SKIP() << r.error().message;
    gl_ = r.value();
    static bool printed = false;
    if (!printed) {
      std::printf("peer: reference renderer: %s\n", gl_->renderer().c_str());
      printed = true;
    }
  }

  // Renders `scene` with llvmpipe once and with catmull in both rasterizers
  // and both depth modes, prints one summary line each and checks them.
  // `on_screen`: every vertex must be inside the view volume (checked), ids
  // must match on kMinSameIdOnScreen of the pixels with no coverage
  // difference; otherwise differing ids stay under kMaxDifferCrossingBorder.
  void run_case(const std::string& scene_name, const Scene& scene, const Camera& camera, int width, int height,
                bool ndc, bool on_screen) {
    const glm::mat4 standard = clip_matrix(camera, width, height, DepthMode::kStandard);
    if (!ndc) {
      // catmull's reversed projection differs from the standard one only in
      // its z row, so its x, y, w (all that snapping and 1/w see) are the
      // ones GL gets here, bit for bit.
      const glm::mat4 reversed = clip_matrix(camera, width, height, DepthMode::kReversed);
      for (int col = 0; col < 4; ++col) {
        for (int row : {0, 1, 3}) {
          ASSERT_EQ(standard[col][row], reversed[col][row]) << "clip matrix row " << row << " column " << col;
        }
      }
    }

    std::vector<GlBatch> batches;
    std::vector<OracleTriangle> tris;  // indexed by triangle id
    uint32_t first_id = 0;
    size_t outside = 0;
    for (const Mesh& mesh : scene.meshes) {
      GlBatch b;
      b.clip = corner_clip(mesh, standard, ndc);
      b.first_id = first_id;
      b.color = mesh.material.base_color.value_or(glm::vec4(0.75f, 0.75f, 0.75f, 1.0f));
      for (size_t i = 0; i + 2 < b.clip.size(); i += 3) {
        OracleTriangle t;
        for (int k = 0; k < 3; ++k) {
          const glm::vec4& c = b.clip[i + size_t(k)];
          outside += inside_view_volume(c) ? 0 : 1;
          t.v[k] = to_window(c, width, height);
        }
        tris.push_back(t);
      }
      first_id += uint32_t(mesh.triangle_count());
      batches.push_back(std::move(b));
    }
    if (on_screen) {
      ASSERT_EQ(outside, 0u) << scene_name << ": an on-screen case has vertices outside the view volume";
    }

    Result<GlImage> gl = gl_->render(width, height, batches, /*with_color=*/true);
    ASSERT_TRUE(gl.ok()) << gl.error().message;

    for (Rasterizer rasterizer : {Rasterizer::kEdge, Rasterizer::kScanline}) {
      for (DepthMode mode : {DepthMode::kStandard, DepthMode::kReversed}) {
        RenderOptions options;
        options.width = width;
        options.height = height;
        options.rasterizer = rasterizer;
        options.depth_mode = mode;
        options.shading = Shading::kUnlit;
        options.ndc = ndc;
        options.aovs = kAovId | kAovDepth | kAovOverdraw;
        Framebuffer fb;
        Result<RenderStats> stats = renderer_.render(scene, camera, options, fb);
        ASSERT_TRUE(stats.ok()) << stats.error().message;

        const std::string name = scene_name + "/" + std::to_string(width) + "x" + std::to_string(height) + "/" +
                                 name_of(rasterizer) + "/" + name_of(mode);
        std::string examples;
        // With ndc, catmull's depth AOV holds window depth, not eye depth.
        const Comparison c = compare(fb, gl.value(), tris, !ndc, &examples);
        char max_rel[32] = "n/a", max_rel_compared[32] = "n/a", max_err[32] = "n/a";
        if (!ndc) {
          std::snprintf(max_rel, sizeof max_rel, "%.3g", c.max_rel_depth);
          std::snprintf(max_rel_compared, sizeof max_rel_compared, "%.3g", c.max_rel_compared);
          std::snprintf(max_err, sizeof max_err, "%.3g", c.max_err_exact);
        }
        std::printf("peer: case=%s pixels=%zu same_id=%zu differ=%zu max_rel_depth=%s covered=%zu edge_ties=%zu "
                    "differ_coverage=%zu differ_depth=%zu depth_over=%zu depth_compared=%zu "
                    "max_rel_depth_compared=%s depth_unexplained=%zu max_err_exact=%s max_color_diff=%d "
                    "coverage_border_px=%d\n",
                    name.c_str(), c.pixels, c.same_id, c.differ, max_rel, c.covered, c.edge_ties,
                    c.differ_coverage, c.differ_depth, c.depth_over, c.depth_compared, max_rel_compared,
                    c.depth_unexplained, max_err, c.max_color_diff, c.max_border_distance);
        if (c.differ > 0) std::printf("%s", examples.c_str());
        // Property names must be XML names for --gtest_output=xml: no '/'.
        std::string property = name + ".differ";
        std::replace(property.begin(), property.end(), '/', '.');
        RecordProperty(property, std::to_string(c.differ));

        EXPECT_GT(c.covered, 100u) << name << ": the case draws almost nothing";
        if (on_screen) {
          EXPECT_GE(double(c.same_id), kMinSameIdOnScreen * double(c.pixels)) << name << ": " << c.differ
                                                                              << " pixels differ";
          EXPECT_EQ(c.differ_coverage, 0u) << name << ": coverage differs on on-screen geometry";
        } else {
          EXPECT_LT(double(c.differ), kMaxDifferCrossingBorder * double(c.pixels)) << name;
        }
        EXPECT_EQ(c.exact_over, 0u) << name << ": eye depth off its exact contract value beyond float32 "
                                    << "rounding (max relative error " << c.max_err_exact << ")";
        EXPECT_EQ(c.compared_over, 0u) << name << ": eye depth beyond " << kMaxRelDepth
                                       << " relative of llvmpipe where the comparison is meaningful (max "
                                       << c.max_rel_compared << ")";
        EXPECT_EQ(c.depth_unexplained, 0u) << name << ": eye depth differs from llvmpipe by more than "
                                           << kMaxRelDepth << " beyond what the two setups account for";
        EXPECT_LE(c.max_color_diff, kMaxColorDiff) << name;
        if (ndc && !on_screen) {
          // The border grid is watertight: one triangle on every sample.
          const size_t not_one = size_t(std::count_if(fb.overdraw.begin(), fb.overdraw.end(),
                                                      [](uint32_t n) { return n != 1; }));
          EXPECT_EQ(not_one, 0u) << name << ": the grid is not watertight in catmull";
        }
      }
    }
  }

  // The shared soups (tests/support), cut down per resolution to the
  // triangles entirely inside the view volume, without vertex colours (the
  // reference draws one colour per batch).
  void run_soup(const char* name, test::SoupKind kind, int count, uint32_t seed) {
    const Mesh soup = test::make_soup(kind, count, seed);
    const Camera camera = test::soup_camera();
    for (const Resolution& r : kResolutions) {
      Scene scene;
      scene.meshes.push_back(on_screen_part(soup, camera, r.width, r.height));
      std::printf("peer: %s at %dx%d: %zu of %d triangles wholly on screen\n", name, r.width, r.height,
                  scene.meshes[0].triangle_count(), count);
      run_case(name, scene, camera, r.width, r.height, false, true);
      if (HasFatalFailure()) return;
    }
  }

  GlReference* gl_ = nullptr;
  Renderer renderer_;
};

TEST_F(LlvmpipeTest, TinySoup) { run_soup("soup_tiny", test::SoupKind::kTiny, 100000, 11); }

TEST_F(LlvmpipeTest, SmallSoup) { run_soup("soup_small", test::SoupKind::kSmall, 4000, 12); }

// Large soup triangles reach up to several screens; few lie wholly inside.
TEST_F(LlvmpipeTest, LargeSoup) { run_soup("soup_large", test::SoupKind::kLarge, 4000, 13); }

TEST_F(LlvmpipeTest, SliverSoup) { run_soup("soup_sliver", test::SoupKind::kSliver, 6000, 14); }

// Two meshes (ids continue across them) that intersect: a jittered height
// field and a sphere sunk into it, seen obliquely in perspective.
TEST_F(LlvmpipeTest, TerrainAndSphere) {
  Scene scene;
  scene.meshes.push_back(make_terrain(96, 21));
  scene.meshes.push_back(make_sphere(glm::vec3(0.3f, 0.15f, 0.2f), 0.6f, 64, 32));
  for (const Resolution& r : kResolutions) {
    const Camera camera = orbit_camera(scene.bounds(), aspect_of(r.width, r.height), glm::vec3(0.3f, 0.8f, 1.0f));
    run_case("terrain_sphere", scene, camera, r.width, r.height, false, true);
  }
}

TEST_F(LlvmpipeTest, Teapot) {
  Scene scene;
  scene.meshes.push_back(make_teapot(12));
  scene.meshes.back().material.base_color = glm::vec4(0.9f, 0.6f, 0.2f, 1.0f);
  for (const Resolution& r : kResolutions) {
    const Camera camera = orbit_camera(scene.bounds(), aspect_of(r.width, r.height), glm::vec3(1.0f, 0.7f, 1.6f));
    run_case("teapot", scene, camera, r.width, r.height, false, true);
  }
}

// Every vertex on a pixel centre, inside the image: each vertical,
// horizontal and diagonal edge tie must go to the same triangle in both.
TEST_F(LlvmpipeTest, TieGridOnScreen) {
  for (const Resolution& r : kResolutions) {
    Scene scene;
    scene.meshes.push_back(make_tie_grid(r.width / 8, r.height / 8, r.width, r.height, 31));
    run_case("tie_grid", scene, Camera{}, r.width, r.height, true, true);
  }
}

// tests/support's watertight jittered grid spanning [-1.2, 1.2]^2 in NDC,
// past every image edge. llvmpipe clips the border triangles to the
// viewport for real (llvmpipe-notes.md, "Triangles that cross the image
// border"), so a few ids near the border may differ: a loose bound, and
// the exact count is reported.
TEST_F(LlvmpipeTest, GridCrossingBorder) {
  Scene scene;
  scene.meshes.push_back(test::make_jittered_grid(64, 48, 41));
  for (const Resolution& r : kResolutions) {
    run_case("border_grid", scene, Camera{}, r.width, r.height, true, false);
  }
}

}  // namespace
}  // namespace catmull
