// Multisampling (conventions.md, "MSAA"): what happens to one pixel that a
// triangle covers at some of its samples. Coverage and depth are tested per
// sample; the shader runs once per pixel per triangle (MSAA), at the pixel
// centre when the triangle covers it and at the centroid of the covered
// samples otherwise, so that no attribute is extrapolated; or once per
// sample that passed (SSAA). The samples live in Framebuffer::sample_color
// and sample_zbuffer; resolve_rows averages them in linear light.
//
// Both paths call process_pixel_msaa with the same coverage mask: the
// reference path builds it by running its rasterizer once per sample
// position, the fast path from its block edge functions. Same function,
// same arithmetic, same buffers.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "pipeline/fragment.h"
#include "raster/edge_function.h"

namespace catmull::detail {

// Sample s of pixel (x, y), as an offset from snapped vertex 0 in pixels
// (exact: a multiple of 1/256).
inline float sample_offset_x(const FrameContext& fc, const SetupTriangle& t, int x, int s) {
  return float(int64_t(x) * kSubpixelScale + fc.sample_x[s] - t.x[0]) * (1.0f / kSubpixelScale);
}
inline float sample_offset_y(const FrameContext& fc, const SetupTriangle& t, int y, int s) {
  return float(int64_t(y) * kSubpixelScale + fc.sample_y[s] - t.y[0]) * (1.0f / kSubpixelScale);
}

// True when the triangle covers point (px, py) (1/256 pixel) under the
// top-left rule.
inline bool covers_point(const SetupTriangle& t, int64_t px, int64_t py) {
  for (int k = 0; k < 3; ++k) {
    const Edge e = triangle_edge(t, k);
    if (e.eval(px, py) + (e.top_left() ? 0 : -1) < 0) return false;
  }
  return true;
}

// The samples of pixel (x, y) that the triangle covers, bit s for sample s:
// the definition that every MSAA rasterizer reproduces.
inline uint32_t pixel_coverage(const FrameContext& fc, const SetupTriangle& t, int x, int y) {
  uint32_t m = 0;
  for (int s = 0; s < fc.samples; ++s) {
    if (covers_point(t, int64_t(x) * kSubpixelScale + fc.sample_x[s], int64_t(y) * kSubpixelScale + fc.sample_y[s]))
      m |= 1u << s;
  }
  return m;
}

// Where the shader runs for coverage `cover` of pixel (x, y): the pixel
// centre when the triangle covers it, else the centroid of the covered
// samples (inside the triangle, which is convex), as offsets from vertex 0.
inline void msaa_shading_point(const FrameContext& fc, const SetupTriangle& t, int x, int y, uint32_t cover,
                               float& dx, float& dy) {
  if (covers_point(t, sample_fixed(x), sample_fixed(y))) {
    dx = offset_x(t, x);
    dy = offset_y(t, y);
    return;
  }
  int64_t sx = 0, sy = 0, k = 0;
  for (uint32_t m = cover; m; m &= m - 1, ++k) {
    const int s = __builtin_ctz(m);
    sx += int64_t(x) * kSubpixelScale + fc.sample_x[s] - t.x[0];
    sy += int64_t(y) * kSubpixelScale + fc.sample_y[s] - t.y[0];
  }
  dx = float(double(sx) / double(k * kSubpixelScale));
  dy = float(double(sy) / double(k * kSubpixelScale));
}

// Alpha to coverage for a MASK material under MSAA: the alpha test's edge
// is sharpened to about one pixel (alpha - cutoff over its change per
// pixel, from the alpha at the pixel centres right of and below the
// shading point), then the first round(a * samples) samples are kept.
inline uint32_t alpha_to_coverage(const FrameContext& fc, const SetupTriangle& t, int x, int y, float dx,
                                  float dy, float alpha) {
  const MaterialBinding& mat = fc.materials[t.mesh];
  auto alpha_at = [&](int px, int py) {
    float var[kNumVaryings];
    const float ox = dx + float(px - x), oy = dy + float(py - y);
    interpolate_varyings(fc, t, ox, oy, var);
    UvFrame uv;
    return base_color_at(fc, t, px, py, var, uv).a;
  };
  const float ax = alpha_at(x + 1, y), ay = alpha_at(x, y + 1);
  const float width = std::fabs(ax - alpha) + std::fabs(ay - alpha);
  float a = (alpha - mat.material->alpha_cutoff) / std::max(width, 1.0f / 256.0f) + 0.5f;
  a = a > 0.0f ? (a < 1.0f ? a : 1.0f) : 0.0f;  // NaN -> 0
  const int keep = int(a * float(fc.samples) + 0.5f);
  return keep >= 32 ? ~0u : (1u << keep) - 1u;
}

// The per-sample depth test of pixel (x, y) against its stored depths zs:
// the samples of `cover` that pass, each one's depth in z[s].
inline uint32_t msaa_depth_test(const FrameContext& fc, const SetupTriangle& t, int x, int y, uint32_t cover,
                                const float* zs, float z[kMaxSamples]) {
  uint32_t pass = 0;
  for (uint32_t m = cover; m; m &= m - 1) {
    const int s = __builtin_ctz(m);
    z[s] = sample_depth(t, sample_offset_x(fc, t, x, s), sample_offset_y(fc, t, y, s));
    if (depth_passes(fc.depth_func, z[s], zs[s])) pass |= 1u << s;
  }
  return pass;
}

// One pixel of one triangle under MSAA or SSAA: `cover` holds the samples
// the triangle covers (non-zero). Depth test per sample against
// sample_zbuffer, shading, z and colour writes per sample that passed.
inline void process_pixel_msaa(const FrameContext& fc, const SetupTriangle& t, int x, int y, uint32_t cover,
                               ThreadCounters& counters) {
  Framebuffer& fb = *fc.fb;
  const int n = fc.samples;
  const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
  float* zs = fb.sample_zbuffer.data() + p * size_t(n);
  uint8_t* cs = fb.sample_color.data() + 4 * p * size_t(n);
  counters.fragments += uint64_t(__builtin_popcount(cover));
  float z[kMaxSamples];
  uint32_t pass = msaa_depth_test(fc, t, x, y, cover, zs, z);
  if (pass == 0) return;
  const MaterialBinding& mat = fc.materials[t.mesh];
  const bool shade = fc.options->shading != Shading::kNone;
  const bool write = fc.options->depth_write;
  float var[kNumVaryings];
  UvFrame uv;
  if (fc.sample_shading) {
    // SSAA: every passing sample is its own fragment, as at 1x.
    for (uint32_t m = pass; m; m &= m - 1) {
      const int s = __builtin_ctz(m);
      interpolate_varyings(fc, t, sample_offset_x(fc, t, x, s), sample_offset_y(fc, t, y, s), var);
      const glm::vec4 base = base_color_at(fc, t, x, y, var, uv);
      if (mat.alpha_mask && !(base.a >= mat.material->alpha_cutoff)) continue;
      if (write && !mat.transparent) zs[s] = z[s];
      ++counters.shaded;
      if (!shade) continue;
      ++counters.invocations;
      if (mat.transparent) {
        uint8_t rgba[4];
        shade_color(fc, t, var, base, uv, rgba);
        float src[3];
        blend_source(rgba, src);
        blend_rgba8(cs + 4 * s, src, base.a, mat.blend);
      } else {
        shade_color(fc, t, var, base, uv, cs + 4 * s);
      }
    }
    return;
  }
  float dx, dy;
  msaa_shading_point(fc, t, x, y, cover, dx, dy);
  interpolate_varyings(fc, t, dx, dy, var);
  const glm::vec4 base = base_color_at(fc, t, x, y, var, uv);
  if (mat.alpha_mask) {
    pass &= alpha_to_coverage(fc, t, x, y, dx, dy, base.a);
    if (pass == 0) return;
  }
  uint8_t rgba[4] = {0, 0, 0, 0};
  if (shade) {
    ++counters.invocations;
    shade_color(fc, t, var, base, uv, rgba);
  }
  counters.shaded += uint64_t(__builtin_popcount(pass));
  if (mat.transparent) {
    // Blended into every sample that passed; no depth write.
    if (!shade) return;
    float src[3];
    blend_source(rgba, src);
    for (uint32_t m = pass; m; m &= m - 1) blend_rgba8(cs + 4 * __builtin_ctz(m), src, base.a, mat.blend);
    return;
  }
  for (uint32_t m = pass; m; m &= m - 1) {
    const int s = __builtin_ctz(m);
    if (write) zs[s] = z[s];
    if (shade) std::memcpy(cs + 4 * s, rgba, 4);
  }
}

// The reference path's MSAA coverage of one triangle over band rows
// [row_begin, row_end): each sample position rasterized on its own by
// raster(t, row_begin, row_end, visit, sx, sy) (raster_edge or
// raster_scanline), its bit or-ed into `mask` (one uint16_t per pixel of
// the band, all zero on entry and on return); then fn(x, y, cover) for
// every covered pixel, left to right, top to bottom.
template <class Raster, class Fn>
void for_each_covered_pixel(const FrameContext& fc, const SetupTriangle& t, int row_begin, int row_end,
                            uint16_t* mask, Raster&& raster, Fn&& fn) {
  const size_t w = size_t(fc.fb->width);
  for (int s = 0; s < fc.samples; ++s) {
    const uint16_t bit = uint16_t(1u << s);
    auto visit = [&](int x, int y) { mask[size_t(y - row_begin) * w + size_t(x)] |= bit; };
    raster(t, row_begin, row_end, visit, fc.sample_x[s], fc.sample_y[s]);
  }
  const int y0 = std::max(row_begin, t.min_y), y1 = std::min(row_end, t.max_y + 1);
  for (int y = y0; y < y1; ++y) {
    uint16_t* row = mask + size_t(y - row_begin) * w;
    for (int x = t.min_x; x <= t.max_x; ++x) {
      if (row[x] == 0) continue;
      const uint32_t cover = row[x];
      row[x] = 0;
      fn(x, y, cover);
    }
  }
}

// The box-filter resolve of rows [row_begin, row_end) into Framebuffer::color.
// With `srgb` (every shading mode but the normal and depth views, whose
// bytes are not sRGB-encoded), each sample's colour is decoded to linear
// light, weighted by its alpha (premultiplied: a transparent background
// pulls no colour into an edge), averaged and encoded again; alpha is the
// mean alpha. Without it the bytes are averaged as they are. A pixel whose
// samples are all equal keeps their value exactly.
void resolve_rows(Framebuffer& fb, int row_begin, int row_end, bool srgb);

// Sets fc's sample fields for `samples` per pixel (1: the centre).
void set_sample_pattern(FrameContext& fc, int samples, bool sample_shading);

}  // namespace catmull::detail
