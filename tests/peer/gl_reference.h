// The llvmpipe reference peer: OpenGL 3.3 core through EGL surfaceless
// (Mesa), rendering triangle lists given as clip coordinates into an FBO
// that holds the same AOVs as catmull's Framebuffer (triangle id, eye
// depth, optionally sRGB colour). How it is set up so that llvmpipe follows
// conventions.md exactly is in /work/shared/llvmpipe-notes.md:
//   - the vertex shader negates clip y and the front face is GL_CW, so that
//     framebuffer row 0 is image row 0 (no flip on readback) and llvmpipe's
//     top-left rule, applied in memory coordinates, is conventions.md's;
//   - ids are first_id + gl_PrimitiveID into R32UI, eye depth is
//     1 / gl_FragCoord.w into R32F (not rebuilt from the depth buffer,
//     which loses precision near d = 1);
//   - standard depth only (GL clip z in [-w, w], DEPTH_COMPONENT32F cleared
//     to 1, test LESS); glClipControl is left at its default.
// Hazard: llvmpipe clips triangles that cross the viewport in x/y for real
// (catmull uses a guard band), so ids near the image border may differ for
// such triangles; on-screen geometry compares exactly.
//
// Multisampled colour: render_multisampled(); what llvmpipe's resolve does
// (it depends on GL_FRAMEBUFFER_SRGB during the blit) is at GlResolve.
//
// Textured batches (GlBatch::texture, the render() overload that takes
// GlTextures) use a second program, made on first use: the fragment colour
// is GlBatch::color * texture(uv) in linear light, written through
// GL_FRAMEBUFFER_SRGB into the sRGB colour target, as catmull's unlit
// shading with a base colour texture. What llvmpipe's sampler does and does
// not share with catmull's (its LOD approximation, mip generation) is
// measured in tests/peer/model_peer_test.cpp.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/result.h"
#include "catmull/texture.h"

namespace catmull::gl {
class EglContext;  // tools/gl_peer/gl_context.h
}  // namespace catmull::gl

namespace catmull::peer {

// One draw call: a triangle list, three clip-space vertices per triangle
// (what catmull::transform_to_clip gives for the standard projection, or
// (x, y, z, 1) for --ndc positions). Triangle k gets id first_id + k.
struct GlBatch {
  std::vector<glm::vec4> clip;
  uint32_t first_id = 0;
  glm::vec4 color{0.75f, 0.75f, 0.75f, 1.0f};  // linear RGBA, written when colour is asked for
  // Textured batch when texture >= 0: an index into the textures given to
  // render(), sampled at `uv` (one per clip vertex, glTF convention: (0, 0)
  // is the top-left corner of texel (0, 0)) with the filter and wrap modes
  // of `sampler` (max_anisotropy must be 1); colour = color * texel.
  int texture = -1;
  std::vector<glm::vec2> uv;
  SamplerState sampler;
};

// A texture for textured batches, as 8-bit RGBA the way it was stored.
struct GlTexture {
  int width = 0;
  int height = 0;
  // kSrgb: GL_SRGB8_ALPHA8, RGB decoded from sRGB to linear per texel before
  // filtering (as catmull decodes on load; alpha is linear); kLinear: GL_RGBA8.
  ColorSpace space = ColorSpace::kSrgb;
  // levels[0]: width * height texels, 4 bytes each, rows top to bottom (row
  // 0 is uploaded first, so uv v = 0 is its top edge). With level 0 alone,
  // glGenerateMipmap builds the chain. Hazard: Mesa 22.3 filters sRGB in
  // linear light and stores each level as 8-bit sRGB, and for odd sides
  // takes one bilinear tap at each destination texel's centre, not
  // catmull's 3-tap area box (model_peer_test.cpp has the measurement).
  // Otherwise the given levels, of the OpenGL sizes (max(1, floor(size /
  // 2)) per level), are used as they are and GL_TEXTURE_MAX_LEVEL is the
  // last one.
  std::vector<std::vector<uint8_t>> levels;
};

struct GlImage {
  int width = 0;
  int height = 0;
  // Row 0 is the top image row; index of pixel (x, y) is y * width + x.
  // id and depth are empty after render_multisampled().
  std::vector<uint32_t> id;    // 0xFFFFFFFF where nothing was drawn
  std::vector<float> depth;    // eye depth 1 / gl_FragCoord.w (= w_clip), 0 where empty
  std::vector<uint8_t> color;  // RGBA8, sRGB-encoded (4 per pixel); empty unless asked for
  // render_multisampled() only: samples per pixel, and when asked for each
  // sample's colour as stored, RGBA8 sRGB-encoded, sample s of pixel p at
  // (p * samples + s) * 4 (sample s is at sample_pattern(samples)'s
  // position s: catmull/sample_pattern.h).
  int samples = 1;
  std::vector<uint8_t> sample_color;
};

// How render_multisampled() resolves, as measured on Mesa 22.3.6 llvmpipe
// (msaa_peer_test.cpp, ResolveOfLlvmpipe): glBlitFramebuffer from a
// multisample GL_SRGB8_ALPHA8 target (texture or renderbuffer alike) to a
// single-sample one averages in linear light when GL_FRAMEBUFFER_SRGB is
// enabled during the blit, and averages the stored encoded bytes when it is
// disabled. A pixel with k of 4 samples white (255) on black (0) resolves to
//   kEncoded: 64, 128, 191 for k = 1, 2, 3 (round(255 k / 4); within 0.5 of
//             the encoded average on every pixel measured);
//   kLinear:  137, 187, 225 (within 0.52 of encode(mean of decoded samples);
//             catmull's own resolve, conventions.md, gives 137, 188, 225:
//             llvmpipe's sRGB encoder rounds 187.52 down).
// The drawing itself is the same in both (GL_FRAMEBUFFER_SRGB on).
enum class GlResolve {
  kEncoded,  // the average of the sRGB-encoded bytes (GL_FRAMEBUFFER_SRGB off for the blit)
  kLinear,   // decode, average in linear light, encode (GL_FRAMEBUFFER_SRGB on for the blit)
};

class GlReference {
 public:
  // The process-wide reference context, created on first use (EGL display
  // and context are created once and kept until exit). An Error names what
  // failed (no surfaceless platform, no 3.3 core context, ...) so that a
  // test can GTEST_SKIP with it.
  static Result<GlReference*> shared();
  // shared(), and an Error unless the renderer is llvmpipe: only llvmpipe
  // follows conventions.md (llvmpipe-notes.md; softpipe, for one, does not).
  // The peer tests skip with its message.
  static Result<GlReference*> shared_llvmpipe();

  ~GlReference();
  GlReference(const GlReference&) = delete;
  GlReference& operator=(const GlReference&) = delete;

  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& renderer() const { return renderer_; }

  // Clears (ids 0xFFFFFFFF, eye depth 0, window depth 1, colour to the
  // linear `background`), draws the batches in order with depth test LESS
  // and no culling, and reads the targets back. The viewport is the whole
  // width x height image.
  Result<GlImage> render(int width, int height, const std::vector<GlBatch>& batches,
                         bool with_color = false,
                         glm::vec4 background = glm::vec4(0.05f, 0.05f, 0.05f, 1.0f));

  // The same, with textured batches allowed: `textures` are uploaded for
  // this call (texture objects are deleted before it returns), and a
  // batch's GlBatch::texture indexes them. An Error for a texture index out
  // of range, a uv count that is not the clip count, a texture whose level
  // sizes or byte counts are wrong, or anisotropy asked for.
  Result<GlImage> render(int width, int height, const std::vector<GlBatch>& batches,
                         const std::vector<GlTexture>& textures, bool with_color = false,
                         glm::vec4 background = glm::vec4(0.05f, 0.05f, 0.05f, 1.0f));

  // Multisampled colour (conventions.md, "MSAA"): `samples` per pixel into a
  // GL_SRGB8_ALPHA8 multisample colour target with a multisample
  // DEPTH_COMPONENT32F, GL_MULTISAMPLE on, GL_FRAMEBUFFER_SRGB on (linear
  // shader output encoded per sample on write), then resolved by
  // glBlitFramebuffer into a single-sample GL_SRGB8_ALPHA8 target, which is
  // GlImage::color; `resolve` says how (GlResolve). Colour only: ids and eye
  // depth are integer and float targets that a resolve cannot average
  // meaningfully, so GlImage::id and depth stay empty (render() gives them
  // from a single-sample pass, as catmull's AOVs are). Untextured batches
  // only (an Error otherwise); same clear, depth test and culling as
  // render().
  //
  // llvmpipe 22.3 has 1 and 4 samples only, and silently gives 4 for a
  // request of 2 (llvmpipe-notes.md): an Error unless the targets got
  // exactly `samples`. Its 4x positions, with the y negation above, are
  // catmull's sample_pattern(4) in order, (6,2) (14,6) (2,10) (10,14) in
  // 1/16 px: every sample of msaa_peer_test.cpp's scenes (~16,000 triangles,
  // ~570,000 samples, edge ties on the 1/8 px lattice included) equals an exact
  // integer rasterization by conventions.md's rules.
  //
  // with_sample_color: also read every sample back (GlImage::sample_color)
  // by texelFetch from the multisample texture in a full-screen pass, one
  // pass per sample index, written through GL_FRAMEBUFFER_SRGB again (the
  // fetch decodes to linear, the write re-encodes: 0 and 255 come back as
  // stored; other bytes within one code).
  Result<GlImage> render_multisampled(int width, int height, int samples,
                                      const std::vector<GlBatch>& batches, GlResolve resolve,
                                      glm::vec4 background = glm::vec4(0.05f, 0.05f, 0.05f, 1.0f),
                                      bool with_sample_color = false);

 private:

  GlReference() = default;
  Result<void> init();
  Result<void> resize_targets(int width, int height);
  Result<void> init_textured();
  void release_targets();
  // The multisample targets, their resolve target and the per-sample fetch
  // program, kept apart from the single-sample FBO above.
  Result<void> resize_multisample_targets(int width, int height, int samples);
  Result<void> init_sample_fetch();
  void release_multisample_targets();
  // Every batch into the bound framebuffer (vertex upload, textures, one
  // draw call per batch); batches checked by the caller.
  Result<void> draw_batches(const std::vector<GlBatch>& batches,
                            const std::vector<GlTexture>& textures, bool any_textured);

  std::unique_ptr<gl::EglContext> egl_;
  std::string renderer_;
  unsigned program_ = 0;
  int first_id_location_ = -1;
  int color_location_ = -1;
  unsigned vao_ = 0;
  unsigned vbo_ = 0;
  // Textured batches: their own program and vertex array (clip from vbo_,
  // uv from uv_vbo_), made on the first render that has one.
  unsigned textured_program_ = 0;
  int textured_color_location_ = -1;
  int textured_first_id_location_ = -1;
  unsigned textured_vao_ = 0;
  unsigned uv_vbo_ = 0;
  // The FBO and its attachments, sized to the last render.
  unsigned fbo_ = 0;
  unsigned id_tex_ = 0;
  unsigned depth_tex_ = 0;
  unsigned color_tex_ = 0;
  unsigned zbuffer_rb_ = 0;
  int width_ = 0;
  int height_ = 0;
  // render_multisampled(): the multisample FBO (colour texture at
  // GL_COLOR_ATTACHMENT2, where the programs write colour, and a depth
  // renderbuffer), the single-sample FBO it is resolved into, and the
  // full-screen program that fetches one sample index.
  unsigned ms_fbo_ = 0;
  unsigned ms_color_tex_ = 0;
  unsigned ms_zbuffer_rb_ = 0;
  unsigned resolve_fbo_ = 0;
  unsigned resolve_rb_ = 0;
  int ms_width_ = 0;
  int ms_height_ = 0;
  int ms_samples_ = 0;
  unsigned fetch_program_ = 0;
  int fetch_sample_location_ = -1;
  unsigned fetch_vao_ = 0;
};

}  // namespace catmull::peer
