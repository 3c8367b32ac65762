// An EGL surfaceless OpenGL 3.3 core context on Mesa (llvmpipe), and the GL
// helpers that the peer tests and the peer benchmark share. Every function
// runs on the thread whose context is current.
#pragma once

#include <string>
#include <string_view>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include "catmull/result.h"
#include "catmull/texture.h"

namespace catmull::gl {

// The EGL display and context; released in reverse order of creation.
class EglContext {
 public:
  EglContext() = default;
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
  ~EglContext();

  // Surfaceless display, desktop GL API, a 3.3 core context, made current.
  Result<void> create();
  Result<void> make_current() const;
  bool valid() const { return context != EGL_NO_CONTEXT; }

  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

// "WHAT failed (EGL error 0x....)".
std::string egl_error_text(const char* what);
// Drains glGetError; an Error names the step and the first code seen.
Result<void> gl_check(const char* what);
// Whether the space-separated extension `list` holds `name`.
bool has_extension(const char* list, std::string_view name);
Result<GLuint> compile_shader(GLenum type, const char* source);
// Compiles and links a vertex + fragment program.
Result<GLuint> link_program(const char* vertex_source, const char* fragment_source);

// catmull's sampler terms as GL's.
GLint gl_wrap(Wrap w);
GLint gl_min_filter(TextureFilter f);
GLint gl_mag_filter(TextureFilter f);

// A width x height render target texture (nearest filtering, one level),
// and a float depth renderbuffer: the FBO attachments both sides read back.
GLuint make_target_texture(int width, int height, GLenum internal_format, GLenum format, GLenum type);
GLuint make_depth_renderbuffer(int width, int height);

// The fixed state that makes GL follow conventions.md (standard depth):
// CW front faces (y negated in the shader), no culling, LESS with writes,
// no blending or dithering, sRGB encoding on write.
void apply_conventions_state();

}  // namespace catmull::gl
