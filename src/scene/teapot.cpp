// The Utah teapot: Martin Newell's 1975 bicubic Bezier patch model (public
// domain), as distributed in the widely copied "teaset" data set: 306 control
// points and 32 patches of 16 indices (rim, body, handle, spout, lid, and the
// bottom that Newell's original lacked). The data is z-up with the spout
// towards +x; make_teapot() turns it into catmull's +Y-up world.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
#include <vector>

#include "catmull/builtin_scene.h"

namespace catmull {
namespace {

// Control points, z-up, in the data set's units (the pot is 3.15 tall).
constexpr double kTeapotVertices[][3] = {
    // 0: rim
    {1.4, 0.0, 2.4},
    {1.4, -0.784, 2.4},
    {0.784, -1.4, 2.4},
    {0.0, -1.4, 2.4},
    {1.3375, 0.0, 2.53125},
    {1.3375, -0.749, 2.53125},
    {0.749, -1.3375, 2.53125},
    {0.0, -1.3375, 2.53125},
    {1.4375, 0.0, 2.53125},
    {1.4375, -0.805, 2.53125},
    {0.805, -1.4375, 2.53125},
    {0.0, -1.4375, 2.53125},
    {1.5, 0.0, 2.4},
    {1.5, -0.84, 2.4},
    {0.84, -1.5, 2.4},
    {0.0, -1.5, 2.4},
    // 16
    {-0.784, -1.4, 2.4},
    {-1.4, -0.784, 2.4},
    {-1.4, 0.0, 2.4},
    {-0.749, -1.3375, 2.53125},
    {-1.3375, -0.749, 2.53125},
    {-1.3375, 0.0, 2.53125},
    {-0.805, -1.4375, 2.53125},
    {-1.4375, -0.805, 2.53125},
    {-1.4375, 0.0, 2.53125},
    {-0.84, -1.5, 2.4},
    {-1.5, -0.84, 2.4},
    {-1.5, 0.0, 2.4},
    // 28
    {-1.4, 0.784, 2.4},
    {-0.784, 1.4, 2.4},
    {0.0, 1.4, 2.4},
    {-1.3375, 0.749, 2.53125},
    {-0.749, 1.3375, 2.53125},
    {0.0, 1.3375, 2.53125},
    {-1.4375, 0.805, 2.53125},
    {-0.805, 1.4375, 2.53125},
    {0.0, 1.4375, 2.53125},
    {-1.5, 0.84, 2.4},
    {-0.84, 1.5, 2.4},
    {0.0, 1.5, 2.4},
    // 40
    {0.784, 1.4, 2.4},
    {1.4, 0.784, 2.4},
    {0.749, 1.3375, 2.53125},
    {1.3375, 0.749, 2.53125},
    {0.805, 1.4375, 2.53125},
    {1.4375, 0.805, 2.53125},
    {0.84, 1.5, 2.4},
    {1.5, 0.84, 2.4},
    // 48: body
    {1.75, 0.0, 1.875},
    {1.75, -0.98, 1.875},
    {0.98, -1.75, 1.875},
    {0.0, -1.75, 1.875},
    {2.0, 0.0, 1.35},
    {2.0, -1.12, 1.35},
    {1.12, -2.0, 1.35},
    {0.0, -2.0, 1.35},
    {2.0, 0.0, 0.9},
    {2.0, -1.12, 0.9},
    {1.12, -2.0, 0.9},
    {0.0, -2.0, 0.9},
    // 60
    {-0.98, -1.75, 1.875},
    {-1.75, -0.98, 1.875},
    {-1.75, 0.0, 1.875},
    {-1.12, -2.0, 1.35},
    {-2.0, -1.12, 1.35},
    {-2.0, 0.0, 1.35},
    {-1.12, -2.0, 0.9},
    {-2.0, -1.12, 0.9},
    {-2.0, 0.0, 0.9},
    // 69
    {-1.75, 0.98, 1.875},
    {-0.98, 1.75, 1.875},
    {0.0, 1.75, 1.875},
    {-2.0, 1.12, 1.35},
    {-1.12, 2.0, 1.35},
    {0.0, 2.0, 1.35},
    {-2.0, 1.12, 0.9},
    {-1.12, 2.0, 0.9},
    {0.0, 2.0, 0.9},
    // 78
    {0.98, 1.75, 1.875},
    {1.75, 0.98, 1.875},
    {1.12, 2.0, 1.35},
    {2.0, 1.12, 1.35},
    {1.12, 2.0, 0.9},
    {2.0, 1.12, 0.9},
    // 84
    {2.0, 0.0, 0.45},
    {2.0, -1.12, 0.45},
    {1.12, -2.0, 0.45},
    {0.0, -2.0, 0.45},
    {1.5, 0.0, 0.225},
    {1.5, -0.84, 0.225},
    {0.84, -1.5, 0.225},
    {0.0, -1.5, 0.225},
    {1.5, 0.0, 0.15},
    {1.5, -0.84, 0.15},
    {0.84, -1.5, 0.15},
    {0.0, -1.5, 0.15},
    // 96
    {-1.12, -2.0, 0.45},
    {-2.0, -1.12, 0.45},
    {-2.0, 0.0, 0.45},
    {-0.84, -1.5, 0.225},
    {-1.5, -0.84, 0.225},
    {-1.5, 0.0, 0.225},
    {-0.84, -1.5, 0.15},
    {-1.5, -0.84, 0.15},
    {-1.5, 0.0, 0.15},
    // 105
    {-2.0, 1.12, 0.45},
    {-1.12, 2.0, 0.45},
    {0.0, 2.0, 0.45},
    {-1.5, 0.84, 0.225},
    {-0.84, 1.5, 0.225},
    {0.0, 1.5, 0.225},
    {-1.5, 0.84, 0.15},
    {-0.84, 1.5, 0.15},
    {0.0, 1.5, 0.15},
    // 114
    {1.12, 2.0, 0.45},
    {2.0, 1.12, 0.45},
    {0.84, 1.5, 0.225},
    {1.5, 0.84, 0.225},
    {0.84, 1.5, 0.15},
    {1.5, 0.84, 0.15},
    // 120: handle
    {-1.6, 0.0, 2.025},
    {-1.6, -0.3, 2.025},
    {-1.5, -0.3, 2.25},
    {-1.5, 0.0, 2.25},
    {-2.3, 0.0, 2.025},
    {-2.3, -0.3, 2.025},
    {-2.5, -0.3, 2.25},
    {-2.5, 0.0, 2.25},
    {-2.7, 0.0, 2.025},
    {-2.7, -0.3, 2.025},
    {-3.0, -0.3, 2.25},
    {-3.0, 0.0, 2.25},
    {-2.7, 0.0, 1.8},
    {-2.7, -0.3, 1.8},
    {-3.0, -0.3, 1.8},
    {-3.0, 0.0, 1.8},
    // 136
    {-1.5, 0.3, 2.25},
    {-1.6, 0.3, 2.025},
    {-2.5, 0.3, 2.25},
    {-2.3, 0.3, 2.025},
    {-3.0, 0.3, 2.25},
    {-2.7, 0.3, 2.025},
    {-3.0, 0.3, 1.8},
    {-2.7, 0.3, 1.8},
    // 144
    {-2.7, 0.0, 1.575},
    {-2.7, -0.3, 1.575},
    {-3.0, -0.3, 1.35},
    {-3.0, 0.0, 1.35},
    {-2.5, 0.0, 1.125},
    {-2.5, -0.3, 1.125},
    {-2.65, -0.3, 0.9375},
    {-2.65, 0.0, 0.9375},
    {-2.0, -0.3, 0.9},
    {-1.9, -0.3, 0.6},
    {-1.9, 0.0, 0.6},
    // 155
    {-3.0, 0.3, 1.35},
    {-2.7, 0.3, 1.575},
    {-2.65, 0.3, 0.9375},
    {-2.5, 0.3, 1.125},
    {-1.9, 0.3, 0.6},
    {-2.0, 0.3, 0.9},
    // 161: spout
    {1.7, 0.0, 1.425},
    {1.7, -0.66, 1.425},
    {1.7, -0.66, 0.6},
    {1.7, 0.0, 0.6},
    {2.6, 0.0, 1.425},
    {2.6, -0.66, 1.425},
    {3.1, -0.66, 0.825},
    {3.1, 0.0, 0.825},
    {2.3, 0.0, 2.1},
    {2.3, -0.25, 2.1},
    {2.4, -0.25, 2.025},
    {2.4, 0.0, 2.025},
    {2.7, 0.0, 2.4},
    {2.7, -0.25, 2.4},
    {3.3, -0.25, 2.4},
    {3.3, 0.0, 2.4},
    // 177
    {1.7, 0.66, 0.6},
    {1.7, 0.66, 1.425},
    {3.1, 0.66, 0.825},
    {2.6, 0.66, 1.425},
    {2.4, 0.25, 2.025},
    {2.3, 0.25, 2.1},
    {3.3, 0.25, 2.4},
    {2.7, 0.25, 2.4},
    // 185
    {2.8, 0.0, 2.475},
    {2.8, -0.25, 2.475},
    {3.525, -0.25, 2.49375},
    {3.525, 0.0, 2.49375},
    {2.9, 0.0, 2.475},
    {2.9, -0.15, 2.475},
    {3.45, -0.15, 2.5125},
    {3.45, 0.0, 2.5125},
    {2.8, 0.0, 2.4},
    {2.8, -0.15, 2.4},
    {3.2, -0.15, 2.4},
    {3.2, 0.0, 2.4},
    // 197
    {3.525, 0.25, 2.49375},
    {2.8, 0.25, 2.475},
    {3.45, 0.15, 2.5125},
    {2.9, 0.15, 2.475},
    {3.2, 0.15, 2.4},
    {2.8, 0.15, 2.4},
    // 203: lid (204 and 205 are in the data set but no patch uses them)
    {0.0, 0.0, 3.15},
    {0.0, -0.002, 3.15},
    {0.002, 0.0, 3.15},
    {0.8, 0.0, 3.15},
    {0.8, -0.45, 3.15},
    {0.45, -0.8, 3.15},
    {0.0, -0.8, 3.15},
    {0.0, 0.0, 2.85},
    {0.2, 0.0, 2.7},
    {0.2, -0.112, 2.7},
    {0.112, -0.2, 2.7},
    {0.0, -0.2, 2.7},
    // 215
    {-0.002, 0.0, 3.15},
    {-0.45, -0.8, 3.15},
    {-0.8, -0.45, 3.15},
    {-0.8, 0.0, 3.15},
    {-0.112, -0.2, 2.7},
    {-0.2, -0.112, 2.7},
    {-0.2, 0.0, 2.7},
    // 222
    {0.0, 0.002, 3.15},
    {-0.8, 0.45, 3.15},
    {-0.45, 0.8, 3.15},
    {0.0, 0.8, 3.15},
    {-0.2, 0.112, 2.7},
    {-0.112, 0.2, 2.7},
    {0.0, 0.2, 2.7},
    // 229
    {0.45, 0.8, 3.15},
    {0.8, 0.45, 3.15},
    {0.112, 0.2, 2.7},
    {0.2, 0.112, 2.7},
    // 233
    {0.4, 0.0, 2.55},
    {0.4, -0.224, 2.55},
    {0.224, -0.4, 2.55},
    {0.0, -0.4, 2.55},
    {1.3, 0.0, 2.55},
    {1.3, -0.728, 2.55},
    {0.728, -1.3, 2.55},
    {0.0, -1.3, 2.55},
    {1.3, 0.0, 2.4},
    {1.3, -0.728, 2.4},
    {0.728, -1.3, 2.4},
    {0.0, -1.3, 2.4},
    // 245
    {-0.224, -0.4, 2.55},
    {-0.4, -0.224, 2.55},
    {-0.4, 0.0, 2.55},
    {-0.728, -1.3, 2.55},
    {-1.3, -0.728, 2.55},
    {-1.3, 0.0, 2.55},
    {-0.728, -1.3, 2.4},
    {-1.3, -0.728, 2.4},
    {-1.3, 0.0, 2.4},
    // 254
    {-0.4, 0.224, 2.55},
    {-0.224, 0.4, 2.55},
    {0.0, 0.4, 2.55},
    {-1.3, 0.728, 2.55},
    {-0.728, 1.3, 2.55},
    {0.0, 1.3, 2.55},
    {-1.3, 0.728, 2.4},
    {-0.728, 1.3, 2.4},
    {0.0, 1.3, 2.4},
    // 263
    {0.224, 0.4, 2.55},
    {0.4, 0.224, 2.55},
    {0.728, 1.3, 2.55},
    {1.3, 0.728, 2.55},
    {0.728, 1.3, 2.4},
    {1.3, 0.728, 2.4},
    // 269: bottom
    {0.0, 0.0, 0.0},
    {1.5, 0.0, 0.15},
    {1.5, 0.84, 0.15},
    {0.84, 1.5, 0.15},
    {0.0, 1.5, 0.15},
    {1.5, 0.0, 0.075},
    {1.5, 0.84, 0.075},
    {0.84, 1.5, 0.075},
    {0.0, 1.5, 0.075},
    {1.425, 0.0, 0.0},
    {1.425, 0.798, 0.0},
    {0.798, 1.425, 0.0},
    {0.0, 1.425, 0.0},
    // 282
    {-0.84, 1.5, 0.15},
    {-1.5, 0.84, 0.15},
    {-1.5, 0.0, 0.15},
    {-0.84, 1.5, 0.075},
    {-1.5, 0.84, 0.075},
    {-1.5, 0.0, 0.075},
    {-0.798, 1.425, 0.0},
    {-1.425, 0.798, 0.0},
    {-1.425, 0.0, 0.0},
    // 291
    {-1.5, -0.84, 0.15},
    {-0.84, -1.5, 0.15},
    {0.0, -1.5, 0.15},
    {-1.5, -0.84, 0.075},
    {-0.84, -1.5, 0.075},
    {0.0, -1.5, 0.075},
    {-1.425, -0.798, 0.0},
    {-0.798, -1.425, 0.0},
    {0.0, -1.425, 0.0},
    // 300
    {0.84, -1.5, 0.15},
    {1.5, -0.84, 0.15},
    {0.84, -1.5, 0.075},
    {1.5, -0.84, 0.075},
    {0.798, -1.425, 0.0},
    {1.425, -0.798, 0.0},
};
constexpr size_t kTeapotVertexCount = std::size(kTeapotVertices);
static_assert(kTeapotVertexCount == 306);

// Patches: 16 zero-based indices into kTeapotVertices, row-major: entry
// r * 4 + c is control point P[r][c]. Rows run from the top of a surface of
// revolution downwards (from the body along the handle and spout), columns
// run around it, so that (d/dcolumn) x (d/drow) points out of the pot.
constexpr uint16_t kTeapotPatches[][16] = {
    // rim
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15},
    {3, 16, 17, 18, 7, 19, 20, 21, 11, 22, 23, 24, 15, 25, 26, 27},
    {18, 28, 29, 30, 21, 31, 32, 33, 24, 34, 35, 36, 27, 37, 38, 39},
    {30, 40, 41, 0, 33, 42, 43, 4, 36, 44, 45, 8, 39, 46, 47, 12},
    // body
    {12, 13, 14, 15, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59},
    {15, 25, 26, 27, 51, 60, 61, 62, 55, 63, 64, 65, 59, 66, 67, 68},
    {27, 37, 38, 39, 62, 69, 70, 71, 65, 72, 73, 74, 68, 75, 76, 77},
    {39, 46, 47, 12, 71, 78, 79, 48, 74, 80, 81, 52, 77, 82, 83, 56},
    {56, 57, 58, 59, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95},
    {59, 66, 67, 68, 87, 96, 97, 98, 91, 99, 100, 101, 95, 102, 103, 104},
    {68, 75, 76, 77, 98, 105, 106, 107, 101, 108, 109, 110, 104, 111, 112, 113},
    {77, 82, 83, 56, 107, 114, 115, 84, 110, 116, 117, 88, 113, 118, 119, 92},
    // handle
    {120, 121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135},
    {123, 136, 137, 120, 127, 138, 139, 124, 131, 140, 141, 128, 135, 142, 143, 132},
    {132, 133, 134, 135, 144, 145, 146, 147, 148, 149, 150, 151, 68, 152, 153, 154},
    {135, 142, 143, 132, 147, 155, 156, 144, 151, 157, 158, 148, 154, 159, 160, 68},
    // spout
    {161, 162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 172, 173, 174, 175, 176},
    {164, 177, 178, 161, 168, 179, 180, 165, 172, 181, 182, 169, 176, 183, 184, 173},
    {173, 174, 175, 176, 185, 186, 187, 188, 189, 190, 191, 192, 193, 194, 195, 196},
    {176, 183, 184, 173, 188, 197, 198, 185, 192, 199, 200, 189, 196, 201, 202, 193},
    // lid: the first row of the top four collapses to the knob's pole
    {203, 203, 203, 203, 206, 207, 208, 209, 210, 210, 210, 210, 211, 212, 213, 214},
    {203, 203, 203, 203, 209, 216, 217, 218, 210, 210, 210, 210, 214, 219, 220, 221},
    {203, 203, 203, 203, 218, 223, 224, 225, 210, 210, 210, 210, 221, 226, 227, 228},
    {203, 203, 203, 203, 225, 229, 230, 206, 210, 210, 210, 210, 228, 231, 232, 211},
    {211, 212, 213, 214, 233, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244},
    {214, 219, 220, 221, 236, 245, 246, 247, 240, 248, 249, 250, 244, 251, 252, 253},
    {221, 226, 227, 228, 247, 254, 255, 256, 250, 257, 258, 259, 253, 260, 261, 262},
    {228, 231, 232, 211, 256, 263, 264, 233, 259, 265, 266, 237, 262, 267, 268, 241},
    // bottom: the first row collapses to the pole at the centre of the base
    {269, 269, 269, 269, 278, 279, 280, 281, 274, 275, 276, 277, 270, 271, 272, 273},
    {269, 269, 269, 269, 281, 288, 289, 290, 277, 285, 286, 287, 273, 282, 283, 284},
    {269, 269, 269, 269, 290, 297, 298, 299, 287, 294, 295, 296, 284, 291, 292, 293},
    {269, 269, 269, 269, 299, 304, 305, 278, 296, 302, 303, 274, 293, 300, 301, 270},
};
constexpr size_t kTeapotPatchCount = std::size(kTeapotPatches);
static_assert(kTeapotPatchCount == 32);

constexpr bool patch_indices_in_range() {
  for (const auto& patch : kTeapotPatches) {
    for (uint16_t index : patch) {
      if (index >= kTeapotVertexCount) return false;
    }
  }
  return true;
}
static_assert(patch_indices_in_range());

constexpr int kMinSegments = 1;
constexpr int kMaxSegments = 64;
constexpr double kTeapotHeight = 3.0;  // world units, base on y = 0

// Cubic Bernstein basis B_k(t) and its derivative dB_k/dt, k = 0..3.
struct Basis {
  std::array<double, 4> value;
  std::array<double, 4> slope;
};

Basis bernstein(double t) {
  const double s = 1.0 - t;
  return {{s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t},
          {-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t}};
}

struct PatchSample {
  glm::dvec3 position;
  glm::dvec3 d_row;     // dP/d(row parameter)
  glm::dvec3 d_column;  // dP/d(column parameter)
};

using ControlNet = std::array<std::array<glm::dvec3, 4>, 4>;  // [row][column], z-up

ControlNet control_net(size_t patch) {
  ControlNet net;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      const double* p = kTeapotVertices[kTeapotPatches[patch][r * 4 + c]];
      net[r][c] = glm::dvec3(p[0], p[1], p[2]);
    }
  }
  return net;
}

// `row_t` and `column_t` in [0, 1].
PatchSample evaluate(const ControlNet& net, double row_t, double column_t) {
  const Basis br = bernstein(row_t);
  const Basis bc = bernstein(column_t);
  PatchSample sample{glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      sample.position += net[r][c] * (br.value[r] * bc.value[c]);
      sample.d_row += net[r][c] * (br.slope[r] * bc.value[c]);
      sample.d_column += net[r][c] * (br.value[r] * bc.slope[c]);
    }
  }
  return sample;
}

// Edges of the unit parameter square along which the net collapses to a
// single control point (the poles at the top of the lid and the centre of the
// base): bit 0 row_t = 0, bit 1 row_t = 1, bit 2 column_t = 0, bit 3
// column_t = 1.
unsigned collapsed_edges(size_t patch) {
  const uint16_t* p = kTeapotPatches[patch];
  auto same = [&](int a, int b, int c, int d) {
    return p[a] == p[b] && p[a] == p[c] && p[a] == p[d];
  };
  unsigned edges = 0;
  if (same(0, 1, 2, 3)) edges |= 1u;
  if (same(12, 13, 14, 15)) edges |= 2u;
  if (same(0, 4, 8, 12)) edges |= 4u;
  if (same(3, 7, 11, 15)) edges |= 8u;
  return edges;
}

// Outward unit normal (z-up) at (row_t, column_t). Where the patch is
// degenerate (a pole: a row of the net collapsed to one point, so one
// derivative vanishes) it takes the normal of a nearby parameter inside the
// patch, which tends to the pole's tangent-plane normal.
glm::dvec3 outward_normal(const ControlNet& net, double row_t, double column_t) {
  double nudge = 0.0;
  for (int attempt = 0; attempt < 6; ++attempt) {
    const double r = row_t < 0.5 ? row_t + nudge : row_t - nudge;
    const double c = column_t < 0.5 ? column_t + nudge : column_t - nudge;
    const PatchSample s = evaluate(net, r, c);
    const glm::dvec3 n = glm::cross(s.d_column, s.d_row);
    const double length = glm::length(n);
    const double scale = glm::length(s.d_column) * glm::length(s.d_row);
    if (length > 1e-9 * scale && length > 1e-12) return n / length;
    nudge = nudge == 0.0 ? 1e-4 : nudge * 10.0;
  }
  // Unreachable with the teapot data (every patch is regular inside).
  return glm::dvec3(0.0, 0.0, 1.0);
}

// z-up data to y-up world: (x, y, z) -> (x, z, -y), a proper rotation.
glm::dvec3 to_y_up(const glm::dvec3& v) { return {v.x, v.z, -v.y}; }

}  // namespace

Mesh make_teapot(int segments) {
  const int n = std::clamp(segments, kMinSegments, kMaxSegments);
  const size_t grid = static_cast<size_t>(n) + 1;  // samples per patch side

  Mesh mesh;
  mesh.name = "teapot";
  mesh.positions.reserve(kTeapotPatchCount * grid * grid);
  mesh.normals.reserve(kTeapotPatchCount * grid * grid);
  mesh.indices.reserve(kTeapotPatchCount * static_cast<size_t>(n) * n * 6);

  std::vector<glm::dvec3> positions;  // y-up, data units, before fitting
  positions.reserve(kTeapotPatchCount * grid * grid);

  for (size_t patch = 0; patch < kTeapotPatchCount; ++patch) {
    const ControlNet net = control_net(patch);
    const unsigned collapsed = collapsed_edges(patch);
    // The collapsed edges that sample (i, j) lies on.
    auto edges_at = [&](int i, int j) {
      unsigned on = 0;
      if (i == 0) on |= 1u;
      if (i == n) on |= 2u;
      if (j == 0) on |= 4u;
      if (j == n) on |= 8u;
      return on & collapsed;
    };
    const uint32_t base = static_cast<uint32_t>(positions.size());
    for (int i = 0; i <= n; ++i) {
      const double row_t = static_cast<double>(i) / n;
      for (int j = 0; j <= n; ++j) {
        const double column_t = static_cast<double>(j) / n;
        glm::dvec3 position = evaluate(net, row_t, column_t).position;
        // On a pole, the control point itself: every sample there is then
        // bit-identical (the basis sum is not exactly 1 in floating point).
        const unsigned on = edges_at(i, j);
        if (on & (1u | 4u)) position = net[0][0];
        if (on & 2u) position = net[3][0];
        if (on & 8u) position = net[0][3];
        positions.push_back(to_y_up(position));
        mesh.normals.push_back(glm::vec3(to_y_up(outward_normal(net, row_t, column_t))));
      }
    }
    // Sample (i, j) is vertex base + i * grid + j. The triangles
    // (i,j) (i,j+1) (i+1,j) and (i,j+1) (i+1,j+1) (i+1,j) wind along
    // (d/dcolumn) x (d/drow), the outward normal: counter-clockwise from
    // outside. Triangles with no area are left out: those with two corners
    // on the same pole, and (only at the coarsest tessellations, where the
    // spout's lip is one straight line) those with collinear corners.
    auto vertex = [&](int i, int j) {
      return base + static_cast<uint32_t>(static_cast<size_t>(i) * grid + static_cast<size_t>(j));
    };
    auto add_triangle = [&](int ia, int ja, int ib, int jb, int ic, int jc) {
      const unsigned a_on = edges_at(ia, ja);
      const unsigned b_on = edges_at(ib, jb);
      const unsigned c_on = edges_at(ic, jc);
      if ((a_on & b_on) || (b_on & c_on) || (c_on & a_on)) return;
      const uint32_t a = vertex(ia, ja);
      const uint32_t b = vertex(ib, jb);
      const uint32_t c = vertex(ic, jc);
      const glm::dvec3 area = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
      if (area == glm::dvec3(0.0)) return;
      mesh.indices.insert(mesh.indices.end(), {a, b, c});
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        add_triangle(i, j, i, j + 1, i + 1, j);
        add_triangle(i, j + 1, i + 1, j + 1, i + 1, j);
      }
    }
  }

  // Fit: base on y = 0, height kTeapotHeight, bounds centred on x = z = 0.
  glm::dvec3 lo(std::numeric_limits<double>::infinity());
  glm::dvec3 hi(-std::numeric_limits<double>::infinity());
  for (const glm::dvec3& p : positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const double scale = kTeapotHeight / (hi.y - lo.y);
  const glm::dvec3 anchor(0.5 * (lo.x + hi.x), lo.y, 0.5 * (lo.z + hi.z));
  for (const glm::dvec3& p : positions) {
    mesh.positions.push_back(glm::vec3((p - anchor) * scale));
  }
  return mesh;
}

}  // namespace catmull
