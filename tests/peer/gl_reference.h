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
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/result.h"

namespace catmull::peer {

// One draw call: a triangle list, three clip-space vertices per triangle
// (what catmull::transform_to_clip gives for the standard projection, or
// (x, y, z, 1) for --ndc positions). Triangle k gets id first_id + k.
struct GlBatch {
  std::vector<glm::vec4> clip;
  uint32_t first_id = 0;
  glm::vec4 color{0.75f, 0.75f, 0.75f, 1.0f};  // linear RGBA, written when colour is asked for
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

 private:
  struct Egl;

  GlReference() = default;
  Result<void> init();
  Result<void> resize_targets(int width, int height);
  void release_targets();

  std::unique_ptr<Egl> egl_;
  std::string renderer_;
  unsigned program_ = 0;
  int first_id_location_ = -1;
  int color_location_ = -1;
  unsigned vao_ = 0;
  unsigned vbo_ = 0;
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
