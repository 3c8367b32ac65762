// SIMD shading of many fragments of one triangle at once (Google Highway,
// runtime dispatch): interpolation of the varyings the mode needs, the
// built-in shaders and the 8-bit encode. Bit-identical to the scalar path
// (Plane::at, perspective divide, shade_fragment) on every SIMD target.
#pragma once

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
// what the scalar path computes: base = the colour varyings, then
// shade_fragment(mode, var, base, tri->back_facing, tri->flat_color, ...).
// dx, dy and rgba need no alignment; n may be anything >= 0.
void shade_batch(const ShadeBatch& b, const float* dx, const float* dy, int n, uint32_t* rgba);

}  // namespace catmull::detail
