// What happens to one covered sample after coverage: depth test, alpha
// cutoff, z write, AOVs, shading. Shared by both paths: the reference path
// calls process_fragment for every covered sample; the fast path runs the
// depth test in SIMD and calls fragment_after_depth (or the batch shader)
// for the samples that pass. Same functions, same arithmetic, same buffers.
#pragma once

#include <algorithm>
#include <cstdint>

#include "catmull/framebuffer.h"
#include "catmull/options.h"
#include "catmull/sample_pattern.h"
#include "depth/depth_test.h"
#include "raster/edge_function.h"
#include "setup/triangle_setup.h"
#include "shading/blend.h"
#include "shading/material.h"
#include "shading/shading.h"

namespace catmull::detail {

// Per-thread counters, on separate cache lines (aligned, not only sized, so
// that a vector of them never shares one); summed after a frame.
struct alignas(64) ThreadCounters {
  uint64_t fragments = 0;
  uint64_t shaded = 0;
  uint64_t invocations = 0;  // shader runs (counted only where they differ from `shaded`: MSAA)
  uint64_t hiz_tiles = 0;    // RenderStats::hiz_tiles_rejected, hiz_blocks_rejected, setups_on_demand
  uint64_t hiz_blocks = 0;
  uint64_t setups = 0;
  uint64_t deferred_skipped = 0;  // RenderStats::shading_skipped
  char pad[8];
};
static_assert(sizeof(ThreadCounters) == 64);

// Per-frame state shared (read-only) by the raster threads.
struct FrameContext {
  Framebuffer* fb = nullptr;
  const RenderOptions* options = nullptr;
  const MaterialBinding* materials = nullptr;  // one per mesh
  DepthFunc depth_func = DepthFunc::kLess;
  Lighting lighting;
  bool ndc_reversed = false;
  bool ortho = false;        // orthographic camera: w = 1, eye depth comes from kVarEyeDepth
  bool perspective = true;   // perspective-correct interpolation
  uint32_t varying_mask = 0; // bit k: varying k is needed this frame
  uint32_t clear_color = 0;  // RGBA8 packed (the fast path clears per tile)
  float clear_depth = 0.0f;
  // MSAA / SSAA (pipeline/msaa.h): samples per pixel, whether every sample
  // is shaded, and sample s's position in 1/256 pixel from the pixel's
  // top-left corner. samples == 1: the centre, and none of this is used.
  int samples = 1;
  bool sample_shading = false;
  int sample_x[kMaxSamples] = {};
  int sample_y[kMaxSamples] = {};
  // Texture derivatives are multiplied by this: 1, or 1 / sqrt(samples)
  // under SSAA, whose samples are as far apart as the pixels of an image
  // sqrt(samples) times larger on each side (so it filters like one).
  float derivative_scale = 1.0f;
};

// Sample offsets from snapped vertex 0, in pixels; exact (limits.h). T: a
// SetupTriangle, or the fast path's bin record of it (the same x, y).
template <class T>
inline float offset_x(const T& t, int x) {
  return float(sample_fixed(x) - t.x[0]) * (1.0f / kSubpixelScale);
}
template <class T>
inline float offset_y(const T& t, int y) {
  return float(sample_fixed(y) - t.y[0]) * (1.0f / kSubpixelScale);
}

// Window depth of the sample: the plane plus polygon offset, clamped.
inline float sample_depth(const SetupTriangle& t, float dx, float dy) {
  const float z = t.depth.at(dx, dy) + t.depth_offset;
  return std::clamp(z, 0.0f, 1.0f);
}

// Texture coordinates at pixel (x, y)'s centre, covered or not (the helper
// pixels of a 2x2 quad).
inline glm::vec2 uv_at(const FrameContext& fc, const SetupTriangle& t, int x, int y) {
  const float dx = offset_x(t, x), dy = offset_y(t, y);
  glm::vec2 uv(t.var[kVarUv].at(dx, dy), t.var[kVarUv + 1].at(dx, dy));
  if (fc.perspective) uv *= 1.0f / t.inv_w.at(dx, dy);
  return uv;
}

// uv and its per-pixel change from the fragment's 2x2 quad: the differences
// between the quad's top-left pixel and its right and lower neighbours, the
// same for the four pixels of the quad, whichever of them are covered.
inline UvFrame uv_frame(const FrameContext& fc, const SetupTriangle& t, int x, int y, glm::vec2 uv) {
  const int qx = x & ~1, qy = y & ~1;
  const glm::vec2 origin = uv_at(fc, t, qx, qy);
  UvFrame f;
  f.uv = uv;
  f.dx = uv_at(fc, t, qx + 1, qy) - origin;
  f.dy = uv_at(fc, t, qx, qy + 1) - origin;
  return f;
}

// uv_frame as the shaders use it: scaled by fc.derivative_scale (SSAA).
inline UvFrame shading_uv_frame(const FrameContext& fc, const SetupTriangle& t, int x, int y, glm::vec2 uv) {
  UvFrame f = uv_frame(fc, t, x, y, uv);
  if (fc.derivative_scale != 1.0f) {
    f.dx *= fc.derivative_scale;
    f.dy *= fc.derivative_scale;
  }
  return f;
}

// The varyings of the frame's mask at offset (dx, dy) from vertex 0
// (perspective-divided unless affine); returns w = 1 / (1/w).
inline float interpolate_varyings(const FrameContext& fc, const SetupTriangle& t, float dx, float dy,
                                  float var[kNumVaryings]) {
  const float inv_w = t.inv_w.at(dx, dy);
  const float w = 1.0f / inv_w;
  for (int k = 0; k < kNumVaryings; ++k) {
    if (!(fc.varying_mask & (1u << k))) {
      var[k] = 0.0f;
      continue;
    }
    const float q = t.var[k].at(dx, dy);
    var[k] = fc.perspective ? q * w : q;
  }
  if (t.constant_color && (fc.varying_mask & (1u << kVarColor))) {
    for (int k = kVarColor; k < kVarColor + 4; ++k) var[k] = t.var[k].v0;
  }
  if (t.constant_normal && (fc.varying_mask & (1u << kVarNormal))) {
    for (int k = kVarNormal; k < kVarNormal + 3; ++k) var[k] = t.var[k].v0;
  }
  return w;
}

// The base colour at a shading point of pixel (x, y): vertex or material
// colour times the base-colour texture (when shading or an alpha cutoff
// needs it), and the uv frame the texture was sampled with.
inline glm::vec4 base_color_at(const FrameContext& fc, const SetupTriangle& t, int x, int y,
                               const float var[kNumVaryings], UvFrame& uv) {
  const MaterialBinding& mat = fc.materials[t.mesh];
  glm::vec4 base(var[kVarColor], var[kVarColor + 1], var[kVarColor + 2], var[kVarColor + 3]);
  const bool shade = fc.options->shading != Shading::kNone;
  if (mat.needs_uv_derivatives && (shade || mat.alpha_mask)) {
    uv = shading_uv_frame(fc, t, x, y, glm::vec2(var[kVarUv], var[kVarUv + 1]));
    if (mat.base_color) base *= mat.base_color.sample(uv.uv, uv.dx, uv.dy);
  }
  return base;
}

// The colour of a shading point, RGBA8 sRGB-encoded into out[4] (the
// frame's shading mode; not kNone).
inline void shade_color(const FrameContext& fc, const SetupTriangle& t, const float var[kNumVaryings],
                        const glm::vec4& base, const UvFrame& uv, uint8_t out[4]) {
  if (fc.options->shading == Shading::kPbr) {
    const glm::vec3 c = shade_material_pbr(fc.materials[t.mesh], var, base, uv, t.back_facing, fc.lighting);
    out[0] = encode_srgb8(c.r);
    out[1] = encode_srgb8(c.g);
    out[2] = encode_srgb8(c.b);
    out[3] = 255;
  } else {
    shade_fragment(fc.options->shading, var, base, t.back_facing, t.flat_color, fc.lighting, out);
  }
}

// Where a sample's depth and id AOVs go: the pixel's slots of fb.depth and
// fb.id, or of a tile's copies of them; null where the AOV is not asked for.
struct AovSlots {
  float* depth = nullptr;
  uint32_t* id = nullptr;
};

// Everything after a passed depth test: interpolation, alpha cutoff, the z
// write into *zslot, AOVs and shading of the sample at pixel (x, y) with
// window depth z, its RGBA8 colour in `color` (the pixel's slot of
// fb.color, or of a tile's copy of it), its depth and id in `aov` (bary and
// normal straight into fb).
inline void fragment_after_depth(const FrameContext& fc, const SetupTriangle& t, int x, int y, float z,
                                 float* zslot, uint8_t* color, const AovSlots& aov, ThreadCounters& counters) {
  Framebuffer& fb = *fc.fb;
  const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
  const float dx = offset_x(t, x);
  const float dy = offset_y(t, y);
  float var[kNumVaryings];
  const float w = interpolate_varyings(fc, t, dx, dy, var);

  const MaterialBinding& mat = fc.materials[t.mesh];
  UvFrame uv;
  const glm::vec4 base = base_color_at(fc, t, x, y, var, uv);
  if (mat.transparent) {
    // Transparency::kUnsorted: blended where it is drawn; a transparent
    // surface writes no depth and no AOV.
    ++counters.shaded;
    if (fc.options->shading == Shading::kNone) return;
    uint8_t rgba[4];
    shade_color(fc, t, var, base, uv, rgba);
    float src[3];
    blend_source(rgba, src);
    blend_rgba8(color, src, base.a, mat.blend);
    return;
  }
  // Alpha cutoff before anything is written: a discarded fragment leaves the
  // z-buffer as it was.
  if (mat.alpha_mask && !(base.a >= mat.material->alpha_cutoff)) return;
  if (fc.options->depth_write) *zslot = z;
  ++counters.shaded;

  if (aov.depth) {
    // Eye depth along the view axis is w_clip for a perspective camera; an
    // orthographic one interpolates -z_eye; with --ndc, the window depth
    // (z_ndc + 1) / 2 of the OpenGL convention.
    if (fc.options->ndc) {
      const float z_plane = t.depth.at(dx, dy);
      *aov.depth = fc.ndc_reversed ? 1.0f - z_plane : z_plane;
    } else {
      *aov.depth = fc.ortho ? var[kVarEyeDepth] : w;
    }
  }
  if (aov.id) *aov.id = t.id;
  if (!fb.bary.empty()) {
    fb.bary[2 * p] = var[kVarB1];
    fb.bary[2 * p + 1] = var[kVarB2];
  }
  if (!fb.normal.empty()) {
    const glm::vec3 n = safe_normalize(glm::vec3(var[kVarNormal], var[kVarNormal + 1], var[kVarNormal + 2]));
    fb.normal[3 * p] = n.x;
    fb.normal[3 * p + 1] = n.y;
    fb.normal[3 * p + 2] = n.z;
  }
  if (fc.options->shading == Shading::kNone) return;  // visibility only: the colour target keeps the background
  shade_color(fc, t, var, base, uv, color);
}

// The AOVs of a sample that passed, for the fast path's batch shading (the
// colour comes from shade_batch): the same values fragment_after_depth writes,
// the depth into *depth_slot (null: none asked for). (The id is written by
// the caller.)
inline void fragment_aovs(const FrameContext& fc, const SetupTriangle& t, int x, int y, float* depth_slot) {
  Framebuffer& fb = *fc.fb;
  const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
  if (fb.depth.empty() && fb.bary.empty() && fb.normal.empty()) return;
  const float dx = offset_x(t, x);
  const float dy = offset_y(t, y);
  const float w = 1.0f / t.inv_w.at(dx, dy);
  auto var = [&](int k) {
    const float q = t.var[k].at(dx, dy);
    return fc.perspective ? q * w : q;
  };
  if (depth_slot) {
    if (fc.options->ndc) {
      const float z_plane = t.depth.at(dx, dy);
      *depth_slot = fc.ndc_reversed ? 1.0f - z_plane : z_plane;
    } else {
      *depth_slot = fc.ortho ? var(kVarEyeDepth) : w;
    }
  }
  if (!fb.bary.empty()) {
    fb.bary[2 * p] = var(kVarB1);
    fb.bary[2 * p + 1] = var(kVarB2);
  }
  if (!fb.normal.empty()) {
    const glm::vec3 n = t.constant_normal
                            ? safe_normalize(glm::vec3(t.var[kVarNormal].v0, t.var[kVarNormal + 1].v0,
                                                       t.var[kVarNormal + 2].v0))
                            : safe_normalize(glm::vec3(var(kVarNormal), var(kVarNormal + 1), var(kVarNormal + 2)));
    fb.normal[3 * p] = n.x;
    fb.normal[3 * p + 1] = n.y;
    fb.normal[3 * p + 2] = n.z;
  }
}

// The reference path's whole fragment: overdraw, depth test against the
// framebuffer's z-buffer, then fragment_after_depth.
inline void process_fragment(const FrameContext& fc, const SetupTriangle& t, int x, int y,
                             ThreadCounters& counters) {
  Framebuffer& fb = *fc.fb;
  const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
  ++counters.fragments;
  if (!fb.overdraw.empty()) ++fb.overdraw[p];
  const float z = sample_depth(t, offset_x(t, x), offset_y(t, y));
  if (!depth_passes(fc.depth_func, z, fb.zbuffer[p])) return;
  const AovSlots aov{fb.depth.empty() ? nullptr : &fb.depth[p], fb.id.empty() ? nullptr : &fb.id[p]};
  fragment_after_depth(fc, t, x, y, z, &fb.zbuffer[p], fb.color.data() + 4 * p, aov, counters);
}

}  // namespace catmull::detail
