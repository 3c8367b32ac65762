#include "peer/gl_reference.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "gl_peer/gl_context.h"

namespace catmull::peer {

namespace {

using gl::gl_check;
using gl::link_program;
using gl::gl_wrap;
using gl::gl_min_filter;
using gl::gl_mag_filter;

// Clip y is negated here (and the front face set to GL_CW to match) so that
// framebuffer row 0 is image row 0: llvmpipe's top-left rule then is
// conventions.md's (llvmpipe-notes.md, "Making llvmpipe follow ...").
// Negation is exact, so the vertex llvmpipe snaps is the one catmull snaps.
constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec4 a_clip;
void main() { gl_Position = vec4(a_clip.x, -a_clip.y, a_clip.z, a_clip.w); }
)";

// gl_FragCoord.w is the interpolated 1 / w_clip, so its reciprocal is the
// eye depth along the view axis (w_clip = -z_eye), in scene units.
constexpr const char* kFragmentShader = R"(#version 330 core
uniform uint u_first_id;
uniform vec4 u_color;
layout(location = 0) out uint o_id;
layout(location = 1) out float o_eye_depth;
layout(location = 2) out vec4 o_color;
void main() {
  o_id = u_first_id + uint(gl_PrimitiveID);
  o_eye_depth = 1.0 / gl_FragCoord.w;
  o_color = u_color;
}
)";

// Textured batches: the same vertex transform, plus uv passed through
// (perspective-correct, at the pixel centre), and the fragment colour
// u_color * texel in linear light; GL_FRAMEBUFFER_SRGB encodes it on write.
// texture() takes its derivatives per 2x2 quad, as catmull does.
constexpr const char* kTexturedVertexShader = R"(#version 330 core
layout(location = 0) in vec4 a_clip;
layout(location = 1) in vec2 a_uv;
out vec2 v_uv;
void main() {
  gl_Position = vec4(a_clip.x, -a_clip.y, a_clip.z, a_clip.w);
  v_uv = a_uv;
}
)";

constexpr const char* kTexturedFragmentShader = R"(#version 330 core
uniform uint u_first_id;
uniform vec4 u_color;
uniform sampler2D u_texture;
in vec2 v_uv;
layout(location = 0) out uint o_id;
layout(location = 1) out float o_eye_depth;
layout(location = 2) out vec4 o_color;
void main() {
  o_id = u_first_id + uint(gl_PrimitiveID);
  o_eye_depth = 1.0 / gl_FragCoord.w;
  o_color = u_color * texture(u_texture, v_uv);
}
)";

// One sample index of the multisample colour texture, over the whole
// target: a full-screen triangle from gl_VertexID (no vertex attributes),
// each fragment fetching its own texel (gl_FragCoord is the pixel centre,
// so its integer part is the texel; no flip, rows stay as drawn).
constexpr const char* kSampleFetchVertexShader = R"(#version 330 core
void main() {
  const vec2 corner[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
  gl_Position = vec4(corner[gl_VertexID], 0.0, 1.0);
}
)";

constexpr const char* kSampleFetchFragmentShader = R"(#version 330 core
uniform sampler2DMS u_samples;
uniform int u_sample;
out vec4 o_color;
void main() { o_color = texelFetch(u_samples, ivec2(gl_FragCoord.xy), u_sample); }
)";

constexpr uint32_t kClearId = 0xFFFFFFFFu;



// The texture objects of one render(), deleted however it returns.
struct TextureObjects {
  std::vector<GLuint> names;
  TextureObjects() = default;
  TextureObjects(const TextureObjects&) = delete;
  TextureObjects& operator=(const TextureObjects&) = delete;
  ~TextureObjects() {
    if (!names.empty()) glDeleteTextures(GLsizei(names.size()), names.data());
  }
};

// An Error for a GlTexture whose levels do not have the OpenGL sizes or the
// byte counts they should.
Result<void> check_texture(const GlTexture& t, size_t index) {
  const std::string name = "GL reference: texture " + std::to_string(index);
  if (t.width < 1 || t.height < 1 || t.levels.empty())
    return make_error(name + ": needs a positive size and level 0");
  int w = t.width, h = t.height;
  for (size_t l = 0; l < t.levels.size(); ++l) {
    if (t.levels[l].size() != size_t(w) * size_t(h) * 4)
      return make_error(name + ": level " + std::to_string(l) + " has " +
                        std::to_string(t.levels[l].size()) + " bytes, not " + std::to_string(w) +
                        "x" + std::to_string(h) + "x4");
    if (w == 1 && h == 1 && l + 1 < t.levels.size())
      return make_error(name + ": more levels than the chain down to 1x1");
    w = std::max(1, w / 2);
    h = std::max(1, h / 2);
  }
  return {};
}

}  // namespace


Result<GlReference*> GlReference::shared() {
  // Created once; a failure is remembered so that every test skips with the
  // same message instead of retrying.
  static std::unique_ptr<GlReference> instance;
  static std::optional<Error> failure;
  if (instance) return instance.get();
  if (failure) return *failure;
  std::unique_ptr<GlReference> created(new GlReference());
  if (Result<void> r = created->init(); !r) {
    failure = r.error();
    return *failure;
  }
  instance = std::move(created);
  return instance.get();
}

Result<GlReference*> GlReference::shared_llvmpipe() {
  Result<GlReference*> r = shared();
  if (!r) return make_error("no llvmpipe reference: " + r.error().message);
  if (r.value()->renderer().find("llvmpipe") == std::string::npos)
    return make_error("GL renderer is '" + r.value()->renderer() +
                      "', not llvmpipe: only llvmpipe follows conventions.md (llvmpipe-notes.md)");
  return r;
}

GlReference::~GlReference() {
  if (egl_ && egl_->context != EGL_NO_CONTEXT && egl_->make_current()) {
    release_targets();
    if (vbo_ != 0) glDeleteBuffers(1, &vbo_);
    if (vao_ != 0) glDeleteVertexArrays(1, &vao_);
    if (program_ != 0) glDeleteProgram(program_);
    if (uv_vbo_ != 0) glDeleteBuffers(1, &uv_vbo_);
    if (textured_vao_ != 0) glDeleteVertexArrays(1, &textured_vao_);
    if (textured_program_ != 0) glDeleteProgram(textured_program_);
    release_multisample_targets();
    if (fetch_vao_ != 0) glDeleteVertexArrays(1, &fetch_vao_);
    if (fetch_program_ != 0) glDeleteProgram(fetch_program_);
  }
}

Result<void> GlReference::init() {
  egl_ = std::make_unique<gl::EglContext>();
  if (Result<void> r = egl_->create(); !r) return r;
  if (const GLubyte* name = glGetString(GL_RENDERER)) renderer_ = reinterpret_cast<const char*>(name);

  Result<GLuint> program = link_program(kVertexShader, kFragmentShader);
  if (!program) return program.error();
  program_ = program.value();
  first_id_location_ = glGetUniformLocation(program_, "u_first_id");
  color_location_ = glGetUniformLocation(program_, "u_color");

  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(glm::vec4), nullptr);

  gl::apply_conventions_state();
  return gl_check("initial state");
}

Result<void> GlReference::init_textured() {
  if (textured_program_ != 0) return {};
  Result<GLuint> program = link_program(kTexturedVertexShader, kTexturedFragmentShader);
  if (!program) return program.error();
  textured_program_ = program.value();
  textured_first_id_location_ = glGetUniformLocation(textured_program_, "u_first_id");
  textured_color_location_ = glGetUniformLocation(textured_program_, "u_color");
  glUseProgram(textured_program_);
  glUniform1i(glGetUniformLocation(textured_program_, "u_texture"), 0);  // texture unit 0
  glUseProgram(0);

  glGenVertexArrays(1, &textured_vao_);
  glGenBuffers(1, &uv_vbo_);
  glBindVertexArray(textured_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(glm::vec4), nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, uv_vbo_);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(glm::vec2), nullptr);
  glBindVertexArray(0);
  return gl_check("setting up the textured program");
}

Result<void> GlReference::init_sample_fetch() {
  if (fetch_program_ != 0) return {};
  Result<GLuint> program = link_program(kSampleFetchVertexShader, kSampleFetchFragmentShader);
  if (!program) return program.error();
  fetch_program_ = program.value();
  fetch_sample_location_ = glGetUniformLocation(fetch_program_, "u_sample");
  glUseProgram(fetch_program_);
  glUniform1i(glGetUniformLocation(fetch_program_, "u_samples"), 0);  // texture unit 0
  glUseProgram(0);
  // Core profile draws need a vertex array bound, even with no attributes.
  glGenVertexArrays(1, &fetch_vao_);
  return gl_check("setting up the sample fetch program");
}

void GlReference::release_multisample_targets() {
  if (ms_fbo_ != 0) glDeleteFramebuffers(1, &ms_fbo_);
  if (resolve_fbo_ != 0) glDeleteFramebuffers(1, &resolve_fbo_);
  if (ms_color_tex_ != 0) glDeleteTextures(1, &ms_color_tex_);
  const GLuint renderbuffers[] = {ms_zbuffer_rb_, resolve_rb_};
  for (GLuint r : renderbuffers) {
    if (r != 0) glDeleteRenderbuffers(1, &r);
  }
  ms_fbo_ = resolve_fbo_ = ms_color_tex_ = ms_zbuffer_rb_ = resolve_rb_ = 0;
  ms_width_ = ms_height_ = ms_samples_ = 0;
}

Result<void> GlReference::resize_multisample_targets(int width, int height, int samples) {
  if (ms_fbo_ != 0 && width == ms_width_ && height == ms_height_ && samples == ms_samples_)
    return {};
  release_multisample_targets();
  GLint max_size = 0, max_samples = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (width < 1 || height < 1 || width > max_size || height > max_size)
    return make_error("GL reference: image size " + std::to_string(width) + "x" +
                      std::to_string(height) + " outside 1.." + std::to_string(max_size));
  if (samples < 1 || samples > max_samples)
    return make_error("GL reference: " + std::to_string(samples) +
                      " samples asked for, GL_MAX_SAMPLES is " + std::to_string(max_samples));

  // The colour target is a multisample texture, not a renderbuffer, so that
  // with_sample_color can texelFetch each sample; fixed sample locations,
  // the same in every pixel, as catmull's.
  glGenTextures(1, &ms_color_tex_);
  glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, ms_color_tex_);
  glTexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, samples, GL_SRGB8_ALPHA8, width, height,
                          GL_TRUE);
  GLint got = 0;
  glGetTexLevelParameteriv(GL_TEXTURE_2D_MULTISAMPLE, 0, GL_TEXTURE_SAMPLES, &got);
  glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, 0);
  glGenRenderbuffers(1, &ms_zbuffer_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, ms_zbuffer_rb_);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT32F, width, height);
  GLint got_depth = 0;
  glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_SAMPLES, &got_depth);
  glGenRenderbuffers(1, &resolve_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, resolve_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_SRGB8_ALPHA8, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  if (Result<void> r = gl_check("creating the multisample targets"); !r) {
    release_multisample_targets();
    return r;
  }
  // A request the driver rounds up (2 -> 4 on llvmpipe) would compare a
  // different sample count without a word: refuse it.
  if (got != samples || got_depth != samples) {
    release_multisample_targets();
    return make_error("GL reference: asked for " + std::to_string(samples) + " samples, got " +
                      std::to_string(got) + " (colour) and " + std::to_string(got_depth) +
                      " (depth)");
  }

  auto check_complete = [&](const char* which) -> Result<void> {
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status == GL_FRAMEBUFFER_COMPLETE) return {};
    char code[32];
    std::snprintf(code, sizeof code, "0x%04x", unsigned(status));
    return make_error(std::string("GL reference: ") + which + " framebuffer incomplete: status " +
                      code);
  };
  glGenFramebuffers(1, &ms_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, ms_fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D_MULTISAMPLE,
                         ms_color_tex_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, ms_zbuffer_rb_);
  if (Result<void> r = check_complete("multisample"); !r) {
    release_multisample_targets();
    return r;
  }
  glGenFramebuffers(1, &resolve_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_rb_);
  if (Result<void> r = check_complete("resolve"); !r) {
    release_multisample_targets();
    return r;
  }
  ms_width_ = width;
  ms_height_ = height;
  ms_samples_ = samples;
  return gl_check("creating the multisample framebuffers");
}

void GlReference::release_targets() {
  if (fbo_ != 0) glDeleteFramebuffers(1, &fbo_);
  const GLuint textures[] = {id_tex_, depth_tex_, color_tex_};
  for (GLuint t : textures) {
    if (t != 0) glDeleteTextures(1, &t);
  }
  if (zbuffer_rb_ != 0) glDeleteRenderbuffers(1, &zbuffer_rb_);
  fbo_ = id_tex_ = depth_tex_ = color_tex_ = zbuffer_rb_ = 0;
  width_ = height_ = 0;
}

Result<void> GlReference::resize_targets(int width, int height) {
  if (fbo_ != 0 && width == width_ && height == height_) return {};
  release_targets();
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width < 1 || height < 1 || width > max_size || height > max_size)
    return make_error("GL reference: image size " + std::to_string(width) + "x" +
                      std::to_string(height) + " outside 1.." + std::to_string(max_size));

  id_tex_ = gl::make_target_texture(width, height, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT);
  depth_tex_ = gl::make_target_texture(width, height, GL_R32F, GL_RED, GL_FLOAT);
  color_tex_ = gl::make_target_texture(width, height, GL_SRGB8_ALPHA8, GL_RGBA, GL_UNSIGNED_BYTE);
  zbuffer_rb_ = gl::make_depth_renderbuffer(width, height);

  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, id_tex_, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, depth_tex_, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, color_tex_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, zbuffer_rb_);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    char code[32];
    std::snprintf(code, sizeof code, "0x%04x", unsigned(status));
    release_targets();
    return make_error(std::string("GL reference: framebuffer incomplete: status ") + code);
  }
  width_ = width;
  height_ = height;
  return gl_check("creating the framebuffer");
}

Result<GlImage> GlReference::render(int width, int height, const std::vector<GlBatch>& batches,
                                    bool with_color, glm::vec4 background) {
  return render(width, height, batches, std::vector<GlTexture>{}, with_color, background);
}

Result<GlImage> GlReference::render(int width, int height, const std::vector<GlBatch>& batches,
                                    const std::vector<GlTexture>& textures, bool with_color,
                                    glm::vec4 background) {
  bool any_textured = false;
  for (size_t i = 0; i < batches.size(); ++i) {
    const GlBatch& b = batches[i];
    if (b.texture < 0) continue;
    const std::string name = "GL reference: batch " + std::to_string(i);
    if (size_t(b.texture) >= textures.size())
      return make_error(name + ": texture " + std::to_string(b.texture) + " of " +
                        std::to_string(textures.size()));
    if (b.uv.size() != b.clip.size())
      return make_error(name + ": " + std::to_string(b.uv.size()) + " uvs for " +
                        std::to_string(b.clip.size()) + " vertices");
    if (b.sampler.max_anisotropy > 1)
      return make_error(name + ": anisotropic filtering is not supported");
    any_textured = true;
  }
  for (size_t t = 0; t < textures.size(); ++t) {
    if (Result<void> r = check_texture(textures[t], t); !r) return r.error();
  }

  if (Result<void> r = egl_->make_current(); !r) return r.error();
  if (Result<void> r = resize_targets(width, height); !r) return r.error();
  if (any_textured) {
    if (Result<void> r = init_textured(); !r) return r.error();
  }
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1,
                                 with_color ? GLenum(GL_COLOR_ATTACHMENT2) : GLenum(GL_NONE)};
  glDrawBuffers(3, draw_buffers);
  glViewport(0, 0, width, height);

  const GLuint clear_id[4] = {kClearId, 0, 0, 0};
  const GLfloat clear_eye_depth[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLfloat clear_color[4] = {background.r, background.g, background.b, background.a};
  const GLfloat clear_window_depth = 1.0f;  // standard depth: far
  glClearBufferuiv(GL_COLOR, 0, clear_id);
  glClearBufferfv(GL_COLOR, 1, clear_eye_depth);
  if (with_color) glClearBufferfv(GL_COLOR, 2, clear_color);
  glClearBufferfv(GL_DEPTH, 0, &clear_window_depth);
  if (Result<void> r = gl_check("clearing"); !r) return r.error();

  if (Result<void> r = draw_batches(batches, textures, any_textured); !r) return r.error();

  // Framebuffer row 0 is image row 0 (y negated in the vertex shader): read
  // back as is, no flip.
  GlImage image;
  image.width = width;
  image.height = height;
  const size_t pixels = size_t(width) * size_t(height);
  image.id.resize(pixels);
  image.depth.resize(pixels);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, width, height, GL_RED_INTEGER, GL_UNSIGNED_INT, image.id.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, width, height, GL_RED, GL_FLOAT, image.depth.data());
  if (with_color) {
    image.color.resize(pixels * 4);
    glReadBuffer(GL_COLOR_ATTACHMENT2);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, image.color.data());
  }
  if (Result<void> r = gl_check("reading back"); !r) return r.error();
  return image;
}

Result<void> GlReference::draw_batches(const std::vector<GlBatch>& batches,
                                       const std::vector<GlTexture>& textures, bool any_textured) {
  // Every batch in one buffer, one draw call per batch (gl_PrimitiveID
  // restarts at 0 in each).
  size_t total = 0;
  for (const GlBatch& b : batches) total += b.clip.size() / 3 * 3;
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(total * sizeof(glm::vec4)), nullptr, GL_STREAM_DRAW);
  size_t offset = 0;
  for (const GlBatch& b : batches) {
    const size_t n = b.clip.size() / 3 * 3;
    if (n == 0) continue;
    glBufferSubData(GL_ARRAY_BUFFER, GLintptr(offset * sizeof(glm::vec4)),
                    GLsizeiptr(n * sizeof(glm::vec4)), b.clip.data());
    offset += n;
  }
  // uvs at the same vertex offsets (the ranges of untextured batches are
  // left undefined: their program does not read them).
  if (any_textured) {
    glBindBuffer(GL_ARRAY_BUFFER, uv_vbo_);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(total * sizeof(glm::vec2)), nullptr, GL_STREAM_DRAW);
    offset = 0;
    for (const GlBatch& b : batches) {
      const size_t n = b.clip.size() / 3 * 3;
      if (n == 0) continue;
      if (b.texture >= 0) {
        glBufferSubData(GL_ARRAY_BUFFER, GLintptr(offset * sizeof(glm::vec2)),
                        GLsizeiptr(n * sizeof(glm::vec2)), b.uv.data());
      }
      offset += n;
    }
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  }

  // Textures, level 0 first row first (so v = 0 is the top edge of the
  // image, as in catmull), rows tightly packed.
  TextureObjects texture_objects;
  if (any_textured && !textures.empty()) {
    texture_objects.names.resize(textures.size());
    glGenTextures(GLsizei(textures.size()), texture_objects.names.data());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glActiveTexture(GL_TEXTURE0);
    for (size_t t = 0; t < textures.size(); ++t) {
      const GlTexture& tex = textures[t];
      const GLint internal_format = tex.space == ColorSpace::kSrgb ? GL_SRGB8_ALPHA8 : GL_RGBA8;
      glBindTexture(GL_TEXTURE_2D, texture_objects.names[t]);
      int w = tex.width, h = tex.height;
      for (size_t l = 0; l < tex.levels.size(); ++l) {
        glTexImage2D(GL_TEXTURE_2D, GLint(l), internal_format, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                     tex.levels[l].data());
        w = std::max(1, w / 2);
        h = std::max(1, h / 2);
      }
      if (tex.levels.size() == 1) {
        glGenerateMipmap(GL_TEXTURE_2D);
      } else {
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, GLint(tex.levels.size() - 1));
      }
    }
    if (Result<void> r = gl_check("uploading textures"); !r) return r;
  }

  offset = 0;
  for (const GlBatch& b : batches) {
    const size_t n = b.clip.size() / 3 * 3;
    if (n == 0) continue;
    if (b.texture >= 0) {
      glUseProgram(textured_program_);
      glBindVertexArray(textured_vao_);
      glUniform1ui(textured_first_id_location_, b.first_id);
      glUniform4f(textured_color_location_, b.color.r, b.color.g, b.color.b, b.color.a);
      // The sampler state lives in the texture object; set per draw, since
      // batches may share a texture with different samplers.
      glBindTexture(GL_TEXTURE_2D, texture_objects.names[size_t(b.texture)]);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, gl_min_filter(b.sampler.filter));
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, gl_mag_filter(b.sampler.filter));
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, gl_wrap(b.sampler.wrap_u));
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, gl_wrap(b.sampler.wrap_v));
    } else {
      glUseProgram(program_);
      glBindVertexArray(vao_);
      glUniform1ui(first_id_location_, b.first_id);
      glUniform4f(color_location_, b.color.r, b.color.g, b.color.b, b.color.a);
    }
    glDrawArrays(GL_TRIANGLES, GLint(offset), GLsizei(n));
    offset += n;
  }
  glBindVertexArray(vao_);
  glBindTexture(GL_TEXTURE_2D, 0);
  return gl_check("drawing");
}

Result<GlImage> GlReference::render_multisampled(int width, int height, int samples,
                                                 const std::vector<GlBatch>& batches,
                                                 GlResolve resolve, glm::vec4 background,
                                                 bool with_sample_color) {
  for (size_t i = 0; i < batches.size(); ++i) {
    if (batches[i].texture >= 0)
      return make_error("GL reference: batch " + std::to_string(i) +
                        ": textured batches are not supported multisampled");
  }
  if (Result<void> r = egl_->make_current(); !r) return r.error();
  if (Result<void> r = resize_multisample_targets(width, height, samples); !r) return r.error();
  if (with_sample_color) {
    if (Result<void> r = init_sample_fetch(); !r) return r.error();
  }

  // The programs write colour at location 2: the other two outputs (id,
  // eye depth) go to no buffer here.
  glBindFramebuffer(GL_FRAMEBUFFER, ms_fbo_);
  const GLenum draw_buffers[] = {GL_NONE, GL_NONE, GL_COLOR_ATTACHMENT2};
  glDrawBuffers(3, draw_buffers);
  glViewport(0, 0, width, height);
  // On by default in GL; said here, since without it a multisample target
  // is rasterized as single-sample (every sample gets the centre's coverage).
  glEnable(GL_MULTISAMPLE);
  const GLfloat clear_color[4] = {background.r, background.g, background.b, background.a};
  const GLfloat clear_window_depth = 1.0f;  // standard depth: far
  glClearBufferfv(GL_COLOR, 2, clear_color);
  glClearBufferfv(GL_DEPTH, 0, &clear_window_depth);
  if (Result<void> r = gl_check("clearing the multisample targets"); !r) return r.error();
  if (Result<void> r = draw_batches(batches, {}, false); !r) return r.error();

  // The resolve. GL_NEAREST: same size, no filtering, only the sample
  // average (what that average is, see the header).
  glBindFramebuffer(GL_READ_FRAMEBUFFER, ms_fbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT2);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
  const GLenum resolve_buffer = GL_COLOR_ATTACHMENT0;
  glDrawBuffers(1, &resolve_buffer);
  // GL_FRAMEBUFFER_SRGB during the blit picks the resolve (measured, see
  // GlResolve); back on for what follows.
  if (resolve == GlResolve::kEncoded) glDisable(GL_FRAMEBUFFER_SRGB);
  glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glEnable(GL_FRAMEBUFFER_SRGB);
  if (Result<void> r = gl_check("resolving"); !r) return r.error();

  GlImage image;
  image.width = width;
  image.height = height;
  image.samples = samples;
  const size_t pixels = size_t(width) * size_t(height);
  image.color.resize(pixels * 4);
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, image.color.data());
  if (Result<void> r = gl_check("reading back the resolve"); !r) return r.error();

  if (with_sample_color) {
    // One full-screen pass per sample index into the (already read) resolve
    // target; no depth buffer there, and no depth test wanted.
    image.sample_color.resize(pixels * size_t(samples) * 4);
    std::vector<uint8_t> one(pixels * 4);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(fetch_program_);
    glBindVertexArray(fetch_vao_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, ms_color_tex_);
    for (int s = 0; s < samples; ++s) {
      glUniform1i(fetch_sample_location_, s);
      glDrawArrays(GL_TRIANGLES, 0, 3);
      glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, one.data());
      for (size_t p = 0; p < pixels; ++p) {
        uint8_t* out = &image.sample_color[(p * size_t(samples) + size_t(s)) * 4];
        std::copy(one.begin() + std::ptrdiff_t(p * 4), one.begin() + std::ptrdiff_t(p * 4 + 4),
                  out);
      }
    }
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, 0);
    glBindVertexArray(vao_);
    glEnable(GL_DEPTH_TEST);
    if (Result<void> r = gl_check("reading back the samples"); !r) return r.error();
  }
  return image;
}

}  // namespace catmull::peer
