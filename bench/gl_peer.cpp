#include "gl_peer.h"

#include <algorithm>
#include <cstdio>
#include <string_view>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

namespace catmull::bench {

namespace {

// World position, normal and base colour per vertex; the clip transform is
// done here, per vertex, as catmull's vertex stage does it per frame.
constexpr const char* kBlinnVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
uniform mat4 u_clip_from_world;
out vec3 v_position;
out vec3 v_normal;
out vec3 v_color;
void main() {
  vec4 c = u_clip_from_world * vec4(a_position, 1.0);
  gl_Position = vec4(c.x, -c.y, c.z, c.w);
  v_position = a_position;
  v_normal = a_normal;
  v_color = a_color.rgb;
}
)";

// conventions.md's headlight Blinn-Phong; the zero-length guards are
// catmull's safe_normalize and Lighting::view_dir. GL_FRAMEBUFFER_SRGB
// encodes the clamped linear colour.
constexpr const char* kBlinnFragmentShader = R"(#version 330 core
uniform vec3 u_eye;
uniform vec3 u_light_dir;
in vec3 v_position;
in vec3 v_normal;
in vec3 v_color;
layout(location = 0) out vec4 o_color;
void main() {
  float nl = length(v_normal);
  vec3 n = nl > 0.0 ? v_normal / nl : vec3(0.0);
  if (!gl_FrontFacing) n = -n;
  vec3 v = u_eye - v_position;
  float vl = length(v);
  v = vl > 0.0 ? v / vl : u_light_dir;
  float ndotl = dot(n, u_light_dir);
  vec3 c = v_color * (0.1 + max(ndotl, 0.0));
  if (ndotl > 0.0) {
    vec3 h = u_light_dir + v;
    float hl = length(h);
    h = hl > 0.0 ? h / hl : vec3(0.0);
    c += vec3(0.3 * pow(max(dot(n, h), 0.0), 32.0));
  }
  o_color = vec4(clamp(c, 0.0, 1.0), 1.0);
}
)";

constexpr const char* kUnlitVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 2) in vec4 a_color;
uniform mat4 u_clip_from_world;
out vec3 v_color;
void main() {
  vec4 c = u_clip_from_world * vec4(a_position, 1.0);
  gl_Position = vec4(c.x, -c.y, c.z, c.w);
  v_color = a_color.rgb;
}
)";

constexpr const char* kUnlitFragmentShader = R"(#version 330 core
in vec3 v_color;
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(clamp(v_color, 0.0, 1.0), 1.0); }
)";

struct Vertex {
  glm::vec3 position;
  glm::vec3 normal;
  glm::vec4 color;
};

std::string egl_error_text(const char* what) {
  char code[32];
  std::snprintf(code, sizeof code, "0x%04x", unsigned(eglGetError()));
  return std::string("GL peer: ") + what + " failed (EGL error " + code + ")";
}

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
    return make_error(std::string("GL peer: shader does not compile: ") + log.c_str());
  }
  return shader;
}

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
    glDeleteProgram(program);
    return make_error("GL peer: program does not link");
  }
  return program;
}

glm::vec4 base_color(const Mesh& mesh, uint32_t i) {
  if (!mesh.colors.empty()) return mesh.colors[i];
  if (mesh.material.base_color) return *mesh.material.base_color;
  return glm::vec4(0.75f, 0.75f, 0.75f, 1.0f);
}

}  // namespace

struct GlPeer::Egl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;

  Egl() = default;
  Egl(const Egl&) = delete;
  Egl& operator=(const Egl&) = delete;
  ~Egl() {
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    eglTerminate(display);
  }

  Result<void> create() {
    if (!has_extension(eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS), "EGL_MESA_platform_surfaceless"))
      return make_error("GL peer: EGL has no EGL_MESA_platform_surfaceless (is Mesa's libEGL installed?)");
    display = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) return make_error(egl_error_text("eglGetPlatformDisplay"));
    EGLint major = 0, minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
      Error e = make_error(egl_error_text("eglInitialize"));
      display = EGL_NO_DISPLAY;
      return e;
    }
    const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
    if (!has_extension(extensions, "EGL_KHR_surfaceless_context"))
      return make_error("GL peer: EGL display has no EGL_KHR_surfaceless_context");
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) return make_error(egl_error_text("eglBindAPI"));
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!has_extension(extensions, "EGL_KHR_no_config_context")) {
      const EGLint wanted[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint count = 0;
      if (eglChooseConfig(display, wanted, &config, 1, &count) != EGL_TRUE || count < 1)
        return make_error("GL peer: no EGL config with EGL_OPENGL_BIT");
    }
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                 EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                 EGL_NONE};
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
    if (context == EGL_NO_CONTEXT) return make_error(egl_error_text("eglCreateContext(3.3 core)"));
    if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE)
      return make_error(egl_error_text("eglMakeCurrent"));
    return {};
  }
};

Result<std::unique_ptr<GlPeer>> GlPeer::create() {
  std::unique_ptr<GlPeer> peer(new GlPeer());
  if (Result<void> r = peer->init(); !r) return r.error();
  return peer;
}

GlPeer::~GlPeer() {
  if (!egl_ || egl_->context == EGL_NO_CONTEXT) return;
  release_scene();
  release_targets();
  if (vao_ != 0) glDeleteVertexArrays(1, &vao_);
  if (blinn_program_ != 0) glDeleteProgram(blinn_program_);
  if (unlit_program_ != 0) glDeleteProgram(unlit_program_);
}

Result<void> GlPeer::init() {
  egl_ = std::make_unique<Egl>();
  if (Result<void> r = egl_->create(); !r) return r;
  if (const GLubyte* name = glGetString(GL_RENDERER)) renderer_ = reinterpret_cast<const char*>(name);
  Result<GLuint> blinn = link_program(kBlinnVertexShader, kBlinnFragmentShader);
  if (!blinn) return blinn.error();
  blinn_program_ = blinn.value();
  blinn_clip_location_ = glGetUniformLocation(blinn_program_, "u_clip_from_world");
  blinn_eye_location_ = glGetUniformLocation(blinn_program_, "u_eye");
  blinn_light_location_ = glGetUniformLocation(blinn_program_, "u_light_dir");
  Result<GLuint> unlit = link_program(kUnlitVertexShader, kUnlitFragmentShader);
  if (!unlit) return unlit.error();
  unlit_program_ = unlit.value();
  unlit_clip_location_ = glGetUniformLocation(unlit_program_, "u_clip_from_world");
  glGenVertexArrays(1, &vao_);

  glFrontFace(GL_CW);  // y is negated in the vertex shader
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_DITHER);
  glEnable(GL_FRAMEBUFFER_SRGB);
  return gl_check("initial state");
}

void GlPeer::release_scene() {
  if (vbo_ != 0) glDeleteBuffers(1, &vbo_);
  if (ibo_ != 0) glDeleteBuffers(1, &ibo_);
  vbo_ = ibo_ = 0;
  ranges_.clear();
}

void GlPeer::release_targets() {
  if (fbo_ != 0) glDeleteFramebuffers(1, &fbo_);
  if (color_tex_ != 0) glDeleteTextures(1, &color_tex_);
  if (depth_rb_ != 0) glDeleteRenderbuffers(1, &depth_rb_);
  fbo_ = color_tex_ = depth_rb_ = 0;
  width_ = height_ = 0;
}

Result<void> GlPeer::upload(const Scene& scene, const Camera& camera, int width, int height) {
  release_scene();
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;
  for (const Mesh& mesh : scene.meshes) {
    DrawRange range;
    range.first_index = indices.size();
    range.offset = mesh.polygon_offset;
    const uint32_t base = uint32_t(vertices.size());
    if (!mesh.normals.empty()) {
      for (uint32_t i = 0; i < mesh.positions.size(); ++i)
        vertices.push_back(Vertex{mesh.positions[i], mesh.normals[i], base_color(mesh, i)});
      for (uint32_t idx : mesh.indices) indices.push_back(base + idx);
    } else {
      // Face normals (counter-clockwise front), as catmull uses for meshes
      // without normals: one vertex per corner.
      for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        const uint32_t* idx = &mesh.indices[3 * t];
        const glm::vec3 cross = glm::cross(mesh.positions[idx[1]] - mesh.positions[idx[0]],
                                           mesh.positions[idx[2]] - mesh.positions[idx[0]]);
        const float len = glm::length(cross);
        const glm::vec3 n = len > 0.0f ? cross / len : glm::vec3(0.0f);
        for (int k = 0; k < 3; ++k) {
          indices.push_back(uint32_t(vertices.size()));
          vertices.push_back(Vertex{mesh.positions[idx[k]], n, base_color(mesh, idx[k])});
        }
      }
    }
    range.index_count = indices.size() - range.first_index;
    ranges_.push_back(range);
  }

  glBindVertexArray(vao_);
  glGenBuffers(1, &vbo_);
  glGenBuffers(1, &ibo_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(uint32_t)), indices.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, position)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, normal)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, color)));
  if (Result<void> r = gl_check("uploading the scene"); !r) return r;

  // The same clip transform and headlight catmull uses (standard depth).
  clip_from_world_ = clip_matrix(camera, width, height, DepthMode::kStandard);
  const glm::mat4 view = view_matrix(camera);
  const glm::vec3 l(view[0][2], view[1][2], view[2][2]);
  light_dir_ = glm::length(l) > 0.0f ? glm::normalize(l) : glm::vec3(0.0f, 0.0f, 1.0f);
  eye_ = camera.position;

  if (fbo_ != 0 && width == width_ && height == height_) return {};
  release_targets();
  glGenTextures(1, &color_tex_);
  glBindTexture(GL_TEXTURE_2D, color_tex_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_SRGB8_ALPHA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
  glGenRenderbuffers(1, &depth_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_tex_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    release_targets();
    return make_error("GL peer: framebuffer incomplete");
  }
  width_ = width;
  height_ = height;
  glViewport(0, 0, width, height);
  return gl_check("creating the framebuffer");
}

Result<void> GlPeer::draw(Shading shading, glm::vec4 background) {
  if (fbo_ == 0) return make_error("GL peer: draw before upload");
  const bool blinn = shading == Shading::kBlinn;
  if (!blinn && shading != Shading::kUnlit) return make_error("GL peer: only blinn and unlit shading");
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  const GLfloat clear_color[4] = {background.r, background.g, background.b, background.a};
  const GLfloat clear_depth = 1.0f;
  glClearBufferfv(GL_COLOR, 0, clear_color);
  glClearBufferfv(GL_DEPTH, 0, &clear_depth);
  glBindVertexArray(vao_);
  if (blinn) {
    glUseProgram(blinn_program_);
    glUniformMatrix4fv(blinn_clip_location_, 1, GL_FALSE, &clip_from_world_[0][0]);
    glUniform3f(blinn_eye_location_, eye_.x, eye_.y, eye_.z);
    glUniform3f(blinn_light_location_, light_dir_.x, light_dir_.y, light_dir_.z);
  } else {
    glUseProgram(unlit_program_);
    glUniformMatrix4fv(unlit_clip_location_, 1, GL_FALSE, &clip_from_world_[0][0]);
  }
  for (const DrawRange& range : ranges_) {
    if (range.index_count == 0) continue;
    const bool offset = range.offset.factor != 0.0f || range.offset.units != 0.0f;
    if (offset) {
      glEnable(GL_POLYGON_OFFSET_FILL);
      glPolygonOffset(range.offset.factor, range.offset.units);
    }
    glDrawElements(GL_TRIANGLES, GLsizei(range.index_count), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(range.first_index * sizeof(uint32_t)));
    if (offset) glDisable(GL_POLYGON_OFFSET_FILL);
  }
  glFinish();
  return gl_check("drawing");
}

Result<std::vector<uint8_t>> GlPeer::read_color() {
  if (fbo_ == 0) return make_error("GL peer: read before upload");
  std::vector<uint8_t> rgba(size_t(width_) * size_t(height_) * 4);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  if (Result<void> r = gl_check("reading back"); !r) return r.error();
  return rgba;
}

}  // namespace catmull::bench
