// SIMD shading of many fragments of one triangle at once (Google Highway,
// runtime dispatch): interpolation of the varyings the mode needs, the
// built-in shaders and the 8-bit encode. Bit-identical to the scalar path
// (Plane::at, perspective divide, shade_fragment) on every SIMD target.
#pragma once

#include <cstddef>
#include <cstdint>

#include "catmull/options.h"
#include "setup/triangle_setup.h"
#include "shading/shading.h"

namespace catmull::detail {

struct ShadeBatch {
  const SetupTriangle* tri = nullptr;
  // kUnlit, kGouraud, kFlat, kBlinn, kPhong or kNormal (can_shade_batch).
  Shading mode = Shading::kUnlit;
  bool perspective = true;  // varyings are attr/w planes: multiply by 1 / (1/w)
  const Lighting* lighting = nullptr;
  // Optional per-fragment base-colour multipliers (shade_batch only; what a
  // material's base-colour texture sampled at each fragment): when tex_r is
  // non-null, fragment i's base colour is the colour varyings times
  // (tex_r[i], tex_g[i], tex_b[i], tex_a[i]), component by component (glm's
  // vec4 *=), before the mode's shading. Indexed like dx/dy (compacted);
  // tex_g and tex_b must then be non-null too. tex_a may be null: no mode's
  // colour depends on the base alpha (the 8-bit alpha is always 255), so the
  // kernels never read it. Modes that ignore the base colour (kFlat,
  // kNormal) ignore the multipliers too, as shade_fragment does.
  const float* tex_r = nullptr;
  const float* tex_g = nullptr;
  const float* tex_b = nullptr;
  const float* tex_a = nullptr;
  // Optional, with tex_r and perspective: each fragment's 1 / (1/w), which
  // the texture's inputs already took (block_texture_points' TexturePoints::w,
  // the same operations on the same offsets as the kernels' own), so that
  // the kernels need not divide again. Null: they divide.
  const float* tex_w = nullptr;
  // Whether the batch is one colour, and which (constant_colour), worked
  // out at the first block or list shaded with this ShadeBatch and kept
  // for the others: a caller that changes tri, mode or the texture
  // multipliers' presence resets constant_state to 0.
  mutable int constant_state = 0;  // 0: not known yet, 1: one colour, 2: varies
  mutable uint32_t constant_px = 0;
};

// True for the modes shade_batch implements. Textured or PBR materials go
// through the scalar per-fragment path.
inline bool can_shade_batch(Shading mode) {
  return mode == Shading::kUnlit || mode == Shading::kGouraud || mode == Shading::kFlat ||
         mode == Shading::kBlinn || mode == Shading::kPhong || mode == Shading::kNormal;
}

// Shades n fragments of b.tri whose sample offsets from snapped vertex 0 are
// (dx[i], dy[i]) (exact, as offset_x/offset_y give them), writing each
// colour as RGBA8 packed little-endian (r in the low byte, the byte order of
// Framebuffer::color) to rgba[i]. The result for every fragment is exactly
// what the scalar path computes: base = the colour varyings, then (with
// tex_r) base *= (tex_r[i], tex_g[i], tex_b[i], tex_a[i]), then
// shade_fragment(mode, var, base, tri->back_facing, tri->flat_color, ...).
// dx, dy, the tex arrays and rgba need no alignment; n may be anything >= 0.
void shade_batch(const ShadeBatch& b, const float* dx, const float* dy, int n, uint32_t* rgba);

// Several triangles' fragments on one list (shade_owners): the values of
// each triangle that the headlight Blinn-Phong kernel reads, as columns,
// so that a vector of fragments of up to Lanes consecutive triangles reads
// each lane's by a lane permutation. (A detailed model's deferred owners
// have 17 fragments each on average: one shade_batch call an owner left
// half of the lanes empty, besides the call's own cost.)
struct OwnerTable {
  static constexpr int kCapacity = 32;  // triangles
  static constexpr int kPad = 16;       // columns past the last, read by a vector's load, never used
  // Rows: 1/w's plane (v0, dvdx, dvdy), the position's three planes, the
  // normal's, the colour's r g b (9 each); a constant normal's and
  // colour's planes are (value, 0, 0).
  static constexpr int kRows = 3 + 9 + 9 + 9;
  alignas(64) float v[kRows][kCapacity + kPad] = {};
  // Bit 0: constant_normal; bit 1: constant_color; bit 2: back_facing.
  alignas(64) int32_t flags[kCapacity + kPad] = {};
  int count = 0;
};

// Whether shade_owners computes b's mode as shade_batch does: kBlinn with
// perspective interpolation and an eye at a finite point (the others go
// triangle by triangle through shade_batch).
bool shade_owners_serves(const ShadeBatch& b);

// Appends triangle t's values to the table (count < kCapacity); returns its
// index.
int add_owner(OwnerTable& table, const SetupTriangle& t);

// shade_batch for fragments of the table's triangles: fragment i is of
// triangle owner[i] and gets the colour shade_batch(b with tri = that
// triangle) gives it. owner[] must not decrease and may step by at most 1
// from one fragment to the next (every triangle between two on the list
// has fragments on it). b.tri is not read; b's texture multipliers and w
// (tex_r, tex_g, tex_b, tex_w), when set, are the list's, one a fragment,
// as shade_batch reads them; b must be one shade_owners_serves. The arrays
// need no alignment but must be readable 16 entries past n (targets
// without masked loads read whole vectors).
void shade_owners(const ShadeBatch& b, const OwnerTable& table, const int32_t* owner, const float* dx,
                  const float* dy, int n, uint32_t* rgba);

// Shades the pixels of `mask` (bit p: block pixel (p % 8, p / 8), the
// numbering of raster/block_kernels.h) of an 8x8 block whose pixel (0, 0)
// has sample offsets fx / 256, fy / 256 from snapped vertex 0 (fx =
// sample_fixed(x0) - tri->x[0], fy likewise), and stores each as RGBA8 at
// color + row * stride_bytes + 4 * column. Pixels not in `mask` are not
// written (not even with their old value). The colours are exactly those
// shade_batch gives for dx = float(fx + 256 * column) * (1.0f / 256), dy =
// float(fy + 256 * row) * (1.0f / 256), i.e. offset_x/offset_y of the
// pixel (exact: |fx| + 256 * 7 < 2^24). No compaction: the offsets come
// from lane iotas, and full rows are stored with whole-vector stores.
// The tex multipliers of b are not used (b.tex_r must be null).
// color needs no alignment; rows must not overlap (stride_bytes >= 32).
void shade_block(const ShadeBatch& b, int32_t fx, int32_t fy, uint64_t mask, uint8_t* color,
                 size_t stride_bytes);

// How the kernels read the sRGB encode's table (the colours are the same
// either way): by a gather a vector (1), or by one load and a lane
// permutation where a vector's entries are close and a gather elsewhere
// (0), or whichever suits the CPU (-1, the default: gathers where
// fast_gathers() says they are cheap). For tests, which run both; set it
// between renders, not during one.
void set_srgb_gathers_for_test(int mode);

}  // namespace catmull::detail
