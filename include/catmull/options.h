// catmull/options.h: runtime pipeline state. Every option is data, never a
// macro; the defaults are the ones conventions.md names.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/blend.h"
#include "catmull/texture.h"

namespace catmull {

// Two rasterizers behind one interface; they cover exactly the same samples.
enum class Rasterizer {
  kEdge,      // bounding box + integer edge functions (the GPU way)
  kScanline,  // sort by y, split at the middle vertex, walk both edges, fill spans
};

// Which implementation renders. Both produce the same buffers, bit for bit
// (tests/equivalence); the reference path stays as the plain, scalar
// statement of the pipeline.
enum class RenderPath {
  kFast,       // tiled (128x128 bins), hierarchical, SIMD, threaded over tiles
  kReference,  // scalar, one sample at a time, rows dealt to threads in bands
};

enum class DepthMode {
  kReversed,  // clip z in [0, w], near -> 1, far -> 0, default test GREATER
  kStandard,  // gluPerspective, near -> 0, far -> 1, default test LESS
};

// Compares stored values literally: kLess passes when new < stored.
enum class DepthFunc { kNever, kLess, kLEqual, kEqual, kGreater, kGEqual, kAlways };

enum class Interpolation {
  kPerspective,  // attr/w and 1/w interpolated in screen space, divided per sample
  kAffine,       // screen-linear: shows the texture warping of early software renderers
};

enum class Shading {
  kUnlit,    // base colour, no lighting
  kFlat,     // headlight Blinn-Phong once per triangle, face normal, at the centroid
  kGouraud,  // headlight Blinn-Phong per vertex, colour interpolated
  kPhong,    // per-sample Phong reflection (R.V, exponent 8) with the headlight
  kBlinn,    // conventions.md's headlight Blinn-Phong, per sample
  kNormal,   // world normal as colour, n * 0.5 + 0.5 (not sRGB-encoded)
  kDepth,    // inverse eye depth as grey over the covered range: near white, far black
  kPbr,      // glTF metallic-roughness BRDF under RenderOptions::lights plus ambient
  kNone,     // visibility only: depth and AOVs, no colour shading (colour keeps the background)
};

// A directional light for kPbr. Camera-relative, as a viewer's light kit:
// `direction` points towards the light in camera space (x right, y up, z
// towards the viewer), so (0, 0, 1) is a headlight.
struct Light {
  glm::vec3 direction{0.0f, 0.0f, 1.0f};
  glm::vec3 color{1.0f};  // linear
  float intensity = 1.0f;
};

// The default light set: a headlight and a key light from the upper left.
inline std::vector<Light> default_lights() {
  return {Light{{0.0f, 0.0f, 1.0f}, {1.0f, 1.0f, 1.0f}, 2.0f},
          Light{{-0.5f, 0.7f, 0.5f}, {1.0f, 0.97f, 0.92f}, 1.5f}};
}

enum class CullMode { kNone, kBack, kFront };

// How BLEND materials (and every mesh under RenderOptions::blend) are
// composited. Opaque and MASK surfaces are drawn first in every mode except
// kUnsorted.
enum class Transparency {
  kOit,       // per-pixel fragment lists sorted by depth (an A-buffer): independent of triangle order
  kSorted,    // meshes sorted back to front by the distance of their bounds' centre, then blended in order
  kUnsorted,  // blended in submission order, interleaved with opaque draws (what a naive renderer shows)
};


// Arbitrary output variables (conventions.md, "Outputs"). A bit set means
// the Framebuffer holds that buffer after a render.
enum Aov : uint32_t {
  kAovNone = 0,
  kAovDepth = 1u << 0,     // float32 eye depth, 0 where empty
  kAovId = 1u << 1,        // uint32 triangle id, 0xFFFFFFFF where empty
  kAovBary = 1u << 2,      // float32 x2 (b1, b2), 0 where empty
  kAovNormal = 1u << 3,    // float32 x3 world normal, 0 where empty
  kAovOverdraw = 1u << 4,  // uint32 triangles covering the sample, any depth
  kAovAll = 0x1f,
};

struct RenderOptions {
  int width = 1280;
  int height = 720;
  Rasterizer rasterizer = Rasterizer::kEdge;
  // kFast needs the edge rasterizer; kScanline always runs on the reference path.
  RenderPath path = RenderPath::kFast;
  DepthMode depth_mode = DepthMode::kReversed;
  std::optional<DepthFunc> depth_func;  // unset: kGreater (reversed) or kLess (standard)
  bool depth_write = true;
  Interpolation interpolation = Interpolation::kPerspective;
  Shading shading = Shading::kBlinn;
  CullMode cull = CullMode::kNone;
  // glTF semantics: meshes whose material is PBR and not double-sided get
  // back-face culling when `cull` is kNone (the CLI turns this off when
  // --cull is given).
  bool cull_single_sided = true;
  bool clip_far = true;             // false: no far plane (as with far = infinity)
  glm::vec4 background{0.05f, 0.05f, 0.05f, 1.0f};  // linear RGBA
  // Positions are clip coordinates with w = 1: no camera, z is OpenGL NDC.
  // depth_mode applies as it does with a camera: kReversed (the default)
  // makes the z-buffer store (1 - z_ndc) / 2 and test GREATER, kStandard
  // (z_ndc + 1) / 2 and LESS; the depth AOV holds (z_ndc + 1) / 2 in both.
  bool ndc = false;
  // 0: all cores. The image never depends on it. The Renderer keeps
  // threads - 1 workers; after each of a frame's parallel steps they spin
  // for up to 0.5 ms before they sleep (a sleeping thread is slow to wake),
  // so a frame costs that much more CPU time, not wall time.
  int threads = 0;
  std::vector<Light> lights = default_lights();  // kPbr only
  // Overrides every material sampler's filter when set (--filter).
  std::optional<TextureFilter> texture_filter;
  int anisotropy = 1;  // > 1: anisotropic filtering up to this many probes (--aniso)
  uint32_t aovs = kAovNone;
  // RenderStats::fragments on the fast path: also count the samples of the
  // triangles that hierarchical Z hides in a whole tile, or in a few blocks
  // at once, before their blocks are visited (hiz_tiles_rejected counts
  // those parts), and in single blocks (hiz_blocks_rejected). Counting them
  // walks each one's rows and takes each hidden block's coverage, about 10%
  // of a frame with heavy overdraw, so it is off by default, as a GPU
  // counts nothing without a statistics query: then `fragments` leaves
  // those samples out.
  // The reference and scanline paths (no hierarchical Z) count every
  // covered sample either way; the image never depends on it. The CLI's
  // --stats turns it on.
  bool count_hidden_fragments = false;

  // Anti-aliasing (conventions.md, "MSAA"): samples per pixel, 1, 2, 4, 8 or
  // 16, at the standard Direct3D / Vulkan positions. msaa: coverage and depth
  // per sample, the shader run once per pixel per triangle (at the centre,
  // or the centroid of the covered samples when the centre is outside).
  // ssaa: the shader run at every sample (the quality reference). At most
  // one of the two above 1. The resolve is a box filter in linear light;
  // the AOVs come from a single-sample pass at pixel centres.
  int msaa = 1;
  int ssaa = 1;
  int samples() const { return msaa > ssaa ? msaa : ssaa; }

  // Transparency: BLEND materials use their blend equation (kAlpha unless
  // the material says otherwise); `blend`, when set, makes every mesh
  // transparent with that equation (catmull/blend.h) (--blend). Transparent surfaces test
  // depth against the opaque ones but never write it, and stay out of the
  // AOVs (which hold the nearest opaque or masked surface; overdraw counts
  // them).
  Transparency transparency = Transparency::kOit;
  std::optional<BlendMode> blend;
  // kOit: memory for the fragment lists. A frame that needs more falls back
  // to kSorted for its transparent surfaces (RenderStats::oit_overflow).
  size_t oit_budget_bytes = size_t(256) << 20;

  DepthFunc effective_depth_func() const {
    if (depth_func) return *depth_func;
    return depth_mode == DepthMode::kReversed ? DepthFunc::kGreater : DepthFunc::kLess;
  }
};

}  // namespace catmull
