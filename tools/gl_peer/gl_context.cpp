// Shared by the llvmpipe peer tests (tests/peer) and the peer benchmark
// (bench): an EGL surfaceless OpenGL 3.3 core context on Mesa, and the small
// GL helpers both need. Never linked into the catmull libraries.
#include "gl_peer/gl_context.h"

#include <algorithm>
#include <cstdio>
#include <string>

namespace catmull::gl {

std::string egl_error_text(const char* what) {
  char code[32];
  std::snprintf(code, sizeof code, "0x%04x", unsigned(eglGetError()));
  return std::string(what) + " failed (EGL error " + code + ")";
}

// Drains glGetError; an Error names the step and the first code seen.
Result<void> gl_check(const char* what) {
  const GLenum first = glGetError();
  if (first == GL_NO_ERROR) return {};
  while (glGetError() != GL_NO_ERROR) {
  }
  char code[32];
  std::snprintf(code, sizeof code, "0x%04x", unsigned(first));
  return make_error(std::string("GL peer: ") + what + ": GL error " + code);
}

bool has_extension(const char* list, std::string_view name) {
  if (list == nullptr) return false;
  std::string_view rest(list);
  while (!rest.empty()) {
    const size_t end = rest.find(' ');
    if (rest.substr(0, end) == name) return true;
    if (end == std::string_view::npos) break;
    rest.remove_prefix(end + 1);
  }
  return false;
}

Result<GLuint> compile_shader(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(size_t(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, GLsizei(log.size()), nullptr, log.data());
    glDeleteShader(shader);
    return make_error(std::string("GL peer: ") +
                      (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                      " shader does not compile: " + log.c_str());
  }
  return shader;
}

// Compiles and links a vertex + fragment program.
Result<GLuint> link_program(const char* vertex_source, const char* fragment_source) {
  Result<GLuint> vs = compile_shader(GL_VERTEX_SHADER, vertex_source);
  if (!vs) return vs.error();
  Result<GLuint> fs = compile_shader(GL_FRAGMENT_SHADER, fragment_source);
  if (!fs) {
    glDeleteShader(vs.value());
    return fs.error();
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs.value());
  glAttachShader(program, fs.value());
  glLinkProgram(program);
  glDeleteShader(vs.value());
  glDeleteShader(fs.value());
  GLint linked = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  if (linked != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(size_t(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program, GLsizei(log.size()), nullptr, log.data());
    glDeleteProgram(program);
    return make_error(std::string("GL peer: program does not link: ") + log.c_str());
  }
  return program;
}

GLint gl_wrap(Wrap w) {
  switch (w) {
    case Wrap::kRepeat:
      return GL_REPEAT;
    case Wrap::kClampToEdge:
      return GL_CLAMP_TO_EDGE;
    case Wrap::kMirroredRepeat:
      return GL_MIRRORED_REPEAT;
  }
  return GL_REPEAT;
}

// catmull's filters as GL's: kTrilinear is GL_LINEAR_MIPMAP_LINEAR (GL_LINEAR
// when magnified), kBilinear GL_LINEAR, kNearest GL_NEAREST (texture.h).
GLint gl_min_filter(TextureFilter f) {
  switch (f) {
    case TextureFilter::kNearest:
      return GL_NEAREST;
    case TextureFilter::kBilinear:
      return GL_LINEAR;
    case TextureFilter::kTrilinear:
      return GL_LINEAR_MIPMAP_LINEAR;
  }
  return GL_LINEAR;
}

GLint gl_mag_filter(TextureFilter f) {
  return f == TextureFilter::kNearest ? GL_NEAREST : GL_LINEAR;
}

GLuint make_target_texture(int width, int height, GLenum internal_format, GLenum format, GLenum type) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glTexImage2D(GL_TEXTURE_2D, 0, GLint(internal_format), width, height, 0, format, type, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
  return t;
}

GLuint make_depth_renderbuffer(int width, int height) {
  GLuint rb = 0;
  glGenRenderbuffers(1, &rb);
  glBindRenderbuffer(GL_RENDERBUFFER, rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  return rb;
}

void apply_conventions_state() {
  glFrontFace(GL_CW);  // clip y is negated in the vertex shader (llvmpipe-notes.md)
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_DITHER);
  glEnable(GL_FRAMEBUFFER_SRGB);  // linear shader output encoded to sRGB on write
}

EglContext::~EglContext() {
  if (display == EGL_NO_DISPLAY) return;
  eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
  eglTerminate(display);
}

Result<void> EglContext::create() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client, "EGL_MESA_platform_surfaceless"))
    return make_error("GL peer: EGL has no EGL_MESA_platform_surfaceless (is Mesa's libEGL installed?)");
  display = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY)
    return make_error("GL peer: " + egl_error_text("eglGetPlatformDisplay(SURFACELESS_MESA)"));
  EGLint major = 0, minor = 0;
  if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
    std::string text = egl_error_text("eglInitialize");
    display = EGL_NO_DISPLAY;
    return make_error("GL peer: " + text);
  }
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!has_extension(extensions, "EGL_KHR_surfaceless_context"))
    return make_error("GL peer: EGL display has no EGL_KHR_surfaceless_context");
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE)
    return make_error("GL peer: " + egl_error_text("eglBindAPI(EGL_OPENGL_API)"));

  // No surface is ever made, so any config with desktop GL will do; with
  // EGL_KHR_no_config_context none is needed.
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!has_extension(extensions, "EGL_KHR_no_config_context")) {
    const EGLint wanted[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLint count = 0;
    if (eglChooseConfig(display, wanted, &config, 1, &count) != EGL_TRUE || count < 1)
      return make_error("GL peer: no EGL config with EGL_OPENGL_BIT");
  }
  const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3,
                               EGL_CONTEXT_MINOR_VERSION, 3,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  context = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
  if (context == EGL_NO_CONTEXT)
    return make_error("GL peer: " + egl_error_text("eglCreateContext(OpenGL 3.3 core)"));
  return make_current();
}

Result<void> EglContext::make_current() const {
  if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE)
    return make_error("GL peer: " + egl_error_text("eglMakeCurrent(surfaceless)"));
  return {};
}

}  // namespace catmull::gl
