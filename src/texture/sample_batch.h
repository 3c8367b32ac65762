// SIMD texture sampling of many points at once (Google Highway, runtime
// dispatch, catmull/simd.h picks the target): bit-identical to
// Texture::sample, lane by lane, on every SIMD target (nearest, bilinear,
// trilinear and its anisotropic probes; every wrap mode; NaN and infinite
// coordinates and derivatives included).
#pragma once

#include "catmull/texture.h"

namespace catmull::detail {

// Samples `texture` with `sampler` at n points: uv (u[i], v[i]) with the
// derivatives (dudx[i], dvdx[i]) and (dudy[i], dvdy[i]); writes linear RGBA
// to r/g/b/a[i]: exactly what Texture::sample(uv, duv_dx, duv_dy, sampler)
// returns. `a` may be null: alpha is then neither computed nor written (the
// batch shaders never read it). The derivative arrays are not read for
// kNearest and kBilinear (they may then be null). No alignment needed; n
// may be anything (<= 0: nothing). Outputs must not overlap the inputs.
// Thread-safe, allocates nothing.
void sample_batch(const Texture& texture, const SamplerState& sampler, int n, const float* u,
                  const float* v, const float* dudx, const float* dvdx, const float* dudy,
                  const float* dvdy, float* r, float* g, float* b, float* a);

}  // namespace catmull::detail
