// The OpenGL peer of the benchmark: OpenGL 3.3 core on Mesa's llvmpipe
// through EGL surfaceless, drawing a catmull Scene into an FBO (SRGB8_ALPHA8
// colour with GL_FRAMEBUFFER_SRGB, DEPTH_COMPONENT32F, depth test LESS, no
// culling), set up as /work/shared/llvmpipe-notes.md says: clip y negated in
// the vertex shader and the front face GL_CW, so that image row 0 is
// framebuffer row 0 and front faces are conventions.md's.
//
// Shading (conventions.md): kBlinn is the headlight Blinn-Phong, per
// fragment, c = base * (0.1 + max(N.L, 0)) + 0.3 * max(N.H, 0)^32 (specular
// only where N.L > 0), L = normalize(eye - target), V = normalize(eye - P),
// N interpolated, normalised and flipped on back faces; kUnlit is the base
// colour. Base colour: vertex colour, else the material's, else 0.75 grey,
// times the material's base colour texture where it has one (catmull's mip
// chain uploaded as RGBA32F, sampled with the material's wrap and filter);
// meshes without normals get face normals (their vertices are expanded).
// kNone is visibility only, catmull's Shading::kNone with kAovDepth | kAovId:
// a second FBO (the same DEPTH_COMPONENT32F renderbuffer) with an R32UI
// colour target of triangle ids (uint(gl_PrimitiveID) + the mesh's first
// id, catmull's flattened-scene numbering; cleared to kNoTriangle) and an
// R32F target of eye depth (1 / gl_FragCoord.w, cleared to 0), both written
// through glDrawBuffers; no colour.
//
// LP_NUM_THREADS is read by llvmpipe when the context is created: set it
// before GlPeer::create().
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "catmull/catmull.h"

namespace catmull::gl {
class EglContext;  // tools/gl_peer/gl_context.h
}  // namespace catmull::gl

namespace catmull::bench {

class GlPeer {
 public:
  // Creates the EGL display and context and the two programs, and makes the
  // context current on the calling thread. An Error names what failed.
  static Result<std::unique_ptr<GlPeer>> create();
  // What the kNone id target is cleared to (read_ids() where empty).
  static constexpr uint32_t kClearId = kNoTriangle;
  ~GlPeer();
  GlPeer(const GlPeer&) = delete;
  GlPeer& operator=(const GlPeer&) = delete;

  const std::string& renderer() const { return renderer_; }

  // Uploads `scene` once (vertex and index buffers, replacing the previous
  // scene's) and sizes the FBO. Not timed by the benchmark.
  Result<void> upload(const Scene& scene, const Camera& camera, int width, int height);

  // One frame of the uploaded scene: clear (colour to linear `background`,
  // depth to 1; for kNone the ids to kNoTriangle and eye depth to 0, not
  // the colour), one draw per mesh (with its polygon offset), glFinish.
  // This is what the benchmark times; nothing is read back. Shadings:
  // kBlinn, kUnlit and kNone.
  Result<void> draw(Shading shading, glm::vec4 background = glm::vec4(0.05f, 0.05f, 0.05f, 1.0f));

  // The colour target as RGBA8 sRGB, row 0 the top image row (for checks;
  // never timed).
  Result<std::vector<uint8_t>> read_color();
  // The kNone targets, row 0 the top image row (for checks; never timed):
  // triangle ids (kClearId where empty) and eye depth (0 where empty).
  Result<std::vector<uint32_t>> read_ids();
  Result<std::vector<float>> read_eye_depth();

 private:
  struct DrawRange {
    size_t first_index = 0;
    size_t index_count = 0;
    PolygonOffset offset;
    unsigned texture = 0;  // base colour texture, 0: none
    uint32_t first_id = 0;  // catmull's id of the mesh's first triangle
  };

  GlPeer() = default;
  Result<void> init();
  void release_scene();
  void release_targets();
  Result<void> draw_visibility();  // draw(kNone)

  std::unique_ptr<gl::EglContext> egl_;
  std::string renderer_;
  unsigned blinn_program_ = 0;
  unsigned unlit_program_ = 0;
  int blinn_clip_location_ = -1;
  int blinn_eye_location_ = -1;
  int blinn_light_location_ = -1;
  int unlit_clip_location_ = -1;
  int blinn_textured_location_ = -1;
  int unlit_textured_location_ = -1;
  unsigned visibility_program_ = 0;  // kNone
  int visibility_clip_location_ = -1;
  int visibility_first_id_location_ = -1;
  unsigned vao_ = 0;
  unsigned vbo_ = 0;
  unsigned ibo_ = 0;
  unsigned fbo_ = 0;
  unsigned color_tex_ = 0;
  unsigned depth_rb_ = 0;
  unsigned visibility_fbo_ = 0;  // id_tex_ + eye_depth_tex_ + depth_rb_
  unsigned id_tex_ = 0;          // R32UI
  unsigned eye_depth_tex_ = 0;   // R32F
  int width_ = 0;
  int height_ = 0;
  std::vector<DrawRange> ranges_;
  std::vector<unsigned> textures_;
  glm::mat4 clip_from_world_{1.0f};
  glm::vec3 eye_{0.0f};
  glm::vec3 light_dir_{0.0f, 0.0f, 1.0f};
};

}  // namespace catmull::bench
