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
  std::vector<uint32_t> id;    // 0xFFFFFFFF where nothing was drawn
  std::vector<float> depth;    // eye depth 1 / gl_FragCoord.w (= w_clip), 0 where empty
  std::vector<uint8_t> color;  // RGBA8, sRGB-encoded (4 per pixel); empty unless asked for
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

 private:

  GlReference() = default;
  Result<void> init();
  Result<void> resize_targets(int width, int height);
  Result<void> init_textured();
  void release_targets();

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
};

}  // namespace catmull::peer
