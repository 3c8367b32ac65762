#include "gl_peer.h"

#include <algorithm>
#include <cstdio>
#include <string_view>
#include <vector>

#include "gl_peer/gl_context.h"

namespace catmull::bench {

namespace {

using gl::gl_check;
using gl::link_program;
using gl::gl_wrap;

// World position, normal and base colour per vertex; the clip transform is
// done here, per vertex, as catmull's vertex stage does it per frame.
constexpr const char* kBlinnVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec2 a_uv;
uniform mat4 u_clip_from_world;
out vec3 v_position;
out vec3 v_normal;
out vec3 v_color;
out vec2 v_uv;
void main() {
  vec4 c = u_clip_from_world * vec4(a_position, 1.0);
  gl_Position = vec4(c.x, -c.y, c.z, c.w);
  v_position = a_position;
  v_normal = a_normal;
  v_color = a_color.rgb;
  v_uv = a_uv;
}
)";

// conventions.md's headlight Blinn-Phong; the zero-length guards are
// catmull's safe_normalize and Lighting::view_dir. GL_FRAMEBUFFER_SRGB
// encodes the clamped linear colour.
constexpr const char* kBlinnFragmentShader = R"(#version 330 core
uniform vec3 u_eye;
uniform vec3 u_light_dir;
uniform bool u_textured;
uniform sampler2D u_texture;
in vec3 v_position;
in vec3 v_normal;
in vec3 v_color;
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main() {
  vec3 base = u_textured ? v_color * texture(u_texture, v_uv).rgb : v_color;
  float nl = length(v_normal);
  vec3 n = nl > 0.0 ? v_normal / nl : vec3(0.0);
  if (!gl_FrontFacing) n = -n;
  vec3 v = u_eye - v_position;
  float vl = length(v);
  v = vl > 0.0 ? v / vl : u_light_dir;
  float ndotl = dot(n, u_light_dir);
  vec3 c = base * (0.1 + max(ndotl, 0.0));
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
layout(location = 3) in vec2 a_uv;
uniform mat4 u_clip_from_world;
out vec3 v_color;
out vec2 v_uv;
void main() {
  vec4 c = u_clip_from_world * vec4(a_position, 1.0);
  gl_Position = vec4(c.x, -c.y, c.z, c.w);
  v_color = a_color.rgb;
  v_uv = a_uv;
}
)";

constexpr const char* kUnlitFragmentShader = R"(#version 330 core
uniform bool u_textured;
uniform sampler2D u_texture;
in vec3 v_color;
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
void main() {
  vec3 base = u_textured ? v_color * texture(u_texture, v_uv).rgb : v_color;
  o_color = vec4(clamp(base, 0.0, 1.0), 1.0);
}
)";

// Visibility only (kNone): the triangle id, gl_PrimitiveID (restarting at 0
// in every draw) plus the mesh's first id, and the eye depth along the view
// axis: gl_FragCoord.w is the interpolated 1 / w_clip and w_clip = -z_eye
// (llvmpipe-notes.md, "Depth from the reference").
constexpr const char* kVisibilityVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_clip_from_world;
void main() {
  vec4 c = u_clip_from_world * vec4(a_position, 1.0);
  gl_Position = vec4(c.x, -c.y, c.z, c.w);
}
)";

constexpr const char* kVisibilityFragmentShader = R"(#version 330 core
uniform uint u_first_id;
layout(location = 0) out uint o_id;
layout(location = 1) out float o_eye_depth;
void main() {
  o_id = uint(gl_PrimitiveID) + u_first_id;
  o_eye_depth = 1.0 / gl_FragCoord.w;
}
)";

struct Vertex {
  glm::vec3 position;
  glm::vec3 normal;
  glm::vec4 color;
  glm::vec2 uv;
};


// The base colour texture of a mesh, or nullptr. A mesh without uvs samples
// it at uv (0, 0), in catmull and here.
const Texture* base_texture(const Mesh& mesh, const Scene& scene) {
  const TextureRef& ref = mesh.material.base_color_texture;
  if (!ref.valid() || size_t(ref.texture) >= scene.textures.size()) return nullptr;
  return scene.textures[size_t(ref.texture)].get();
}


glm::vec2 uv_of(const Mesh& mesh, uint32_t i) { return mesh.uvs.empty() ? glm::vec2(0.0f) : mesh.uvs[i]; }

glm::vec4 base_color(const Mesh& mesh, uint32_t i) {
  if (!mesh.colors.empty()) return mesh.colors[i];
  if (mesh.material.base_color) return *mesh.material.base_color;
  return glm::vec4(0.75f, 0.75f, 0.75f, 1.0f);
}

}  // namespace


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
  if (visibility_program_ != 0) glDeleteProgram(visibility_program_);
}

Result<void> GlPeer::init() {
  egl_ = std::make_unique<gl::EglContext>();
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
  blinn_textured_location_ = glGetUniformLocation(blinn_program_, "u_textured");
  unlit_textured_location_ = glGetUniformLocation(unlit_program_, "u_textured");
  for (GLuint program : {blinn_program_, unlit_program_}) {
    glUseProgram(program);
    glUniform1i(glGetUniformLocation(program, "u_texture"), 0);  // texture unit 0
  }
  Result<GLuint> visibility = link_program(kVisibilityVertexShader, kVisibilityFragmentShader);
  if (!visibility) return visibility.error();
  visibility_program_ = visibility.value();
  visibility_clip_location_ = glGetUniformLocation(visibility_program_, "u_clip_from_world");
  visibility_first_id_location_ = glGetUniformLocation(visibility_program_, "u_first_id");
  glUseProgram(0);
  glGenVertexArrays(1, &vao_);

  gl::apply_conventions_state();
  return gl_check("initial state");
}

void GlPeer::release_scene() {
  if (vbo_ != 0) glDeleteBuffers(1, &vbo_);
  if (ibo_ != 0) glDeleteBuffers(1, &ibo_);
  vbo_ = ibo_ = 0;
  if (!textures_.empty()) glDeleteTextures(GLsizei(textures_.size()), textures_.data());
  textures_.clear();
  ranges_.clear();
}

void GlPeer::release_targets() {
  if (fbo_ != 0) glDeleteFramebuffers(1, &fbo_);
  if (color_tex_ != 0) glDeleteTextures(1, &color_tex_);
  if (depth_rb_ != 0) glDeleteRenderbuffers(1, &depth_rb_);
  if (visibility_fbo_ != 0) glDeleteFramebuffers(1, &visibility_fbo_);
  if (id_tex_ != 0) glDeleteTextures(1, &id_tex_);
  if (eye_depth_tex_ != 0) glDeleteTextures(1, &eye_depth_tex_);
  fbo_ = color_tex_ = depth_rb_ = visibility_fbo_ = id_tex_ = eye_depth_tex_ = 0;
  width_ = height_ = 0;
}

Result<void> GlPeer::upload(const Scene& scene, const Camera& camera, int width, int height) {
  release_scene();
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;
  uint32_t first_id = 0;  // catmull's ids: triangles in mesh order, then index order
  for (const Mesh& mesh : scene.meshes) {
    DrawRange range;
    range.first_index = indices.size();
    range.offset = mesh.polygon_offset;
    range.first_id = first_id;
    first_id += uint32_t(mesh.triangle_count());
    const uint32_t base = uint32_t(vertices.size());
    if (!mesh.normals.empty()) {
      for (uint32_t i = 0; i < mesh.positions.size(); ++i)
        vertices.push_back(Vertex{mesh.positions[i], mesh.normals[i], base_color(mesh, i), uv_of(mesh, i)});
      // Whole triangles only, as catmull (triangle_count() = indices / 3).
      for (size_t k = 0; k < 3 * mesh.triangle_count(); ++k) indices.push_back(base + mesh.indices[k]);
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
          vertices.push_back(Vertex{mesh.positions[idx[k]], n, base_color(mesh, idx[k]), uv_of(mesh, idx[k])});
        }
      }
    }
    range.index_count = indices.size() - range.first_index;
    if (const Texture* t = base_texture(mesh, scene)) {
      // catmull's own mip chain, linear float, so that both sample the same
      // texels (filtering and LOD selection are each renderer's own).
      GLuint name = 0;
      glGenTextures(1, &name);
      glBindTexture(GL_TEXTURE_2D, name);
      std::vector<glm::vec4> texels;
      for (int level = 0; level < t->levels(); ++level) {
        const int w = t->width(level), h = t->height(level);
        texels.resize(size_t(w) * size_t(h));
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) texels[size_t(y) * size_t(w) + size_t(x)] = t->texel(level, x, y);
        }
        glTexImage2D(GL_TEXTURE_2D, level, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, texels.data());
      }
      const SamplerState& sampler = mesh.material.base_color_texture.sampler;
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, t->levels() - 1);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, gl_wrap(sampler.wrap_u));
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, gl_wrap(sampler.wrap_v));
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                      sampler.filter == TextureFilter::kNearest    ? GL_NEAREST
                      : sampler.filter == TextureFilter::kBilinear ? GL_LINEAR
                                                                   : GL_LINEAR_MIPMAP_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER,
                      sampler.filter == TextureFilter::kNearest ? GL_NEAREST : GL_LINEAR);
      glBindTexture(GL_TEXTURE_2D, 0);
      range.texture = name;
      textures_.push_back(name);
    }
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
  glEnableVertexAttribArray(3);
  glVertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, uv)));
  if (Result<void> r = gl_check("uploading the scene"); !r) return r;

  // The same clip transform and headlight catmull uses (standard depth).
  clip_from_world_ = clip_matrix(camera, width, height, DepthMode::kStandard);
  const glm::mat4 view = view_matrix(camera);
  const glm::vec3 l(view[0][2], view[1][2], view[2][2]);
  light_dir_ = glm::length(l) > 0.0f ? glm::normalize(l) : glm::vec3(0.0f, 0.0f, 1.0f);
  eye_ = camera.position;

  if (fbo_ != 0 && width == width_ && height == height_) return {};
  release_targets();
  color_tex_ = gl::make_target_texture(width, height, GL_SRGB8_ALPHA8, GL_RGBA, GL_UNSIGNED_BYTE);
  id_tex_ = gl::make_target_texture(width, height, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT);
  eye_depth_tex_ = gl::make_target_texture(width, height, GL_R32F, GL_RED, GL_FLOAT);
  depth_rb_ = gl::make_depth_renderbuffer(width, height);
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_tex_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    release_targets();
    return make_error("GL peer: framebuffer incomplete");
  }
  // kNone: ids and eye depth, the same depth buffer (the draw buffers are
  // framebuffer state, set once here).
  glGenFramebuffers(1, &visibility_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, id_tex_, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, eye_depth_tex_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  const GLenum visibility_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, visibility_buffers);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    release_targets();
    return make_error("GL peer: visibility framebuffer incomplete");
  }
  width_ = width;
  height_ = height;
  glViewport(0, 0, width, height);
  return gl_check("creating the framebuffer");
}

Result<void> GlPeer::draw_visibility() {
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_fbo_);
  const GLuint clear_id[4] = {kClearId, 0, 0, 0};
  const GLfloat clear_eye_depth[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLfloat clear_depth = 1.0f;
  glClearBufferuiv(GL_COLOR, 0, clear_id);
  glClearBufferfv(GL_COLOR, 1, clear_eye_depth);
  glClearBufferfv(GL_DEPTH, 0, &clear_depth);
  glBindVertexArray(vao_);
  glUseProgram(visibility_program_);
  glUniformMatrix4fv(visibility_clip_location_, 1, GL_FALSE, &clip_from_world_[0][0]);
  for (const DrawRange& range : ranges_) {
    if (range.index_count == 0) continue;
    glUniform1ui(visibility_first_id_location_, range.first_id);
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
  return gl_check("drawing ids");
}

Result<void> GlPeer::draw(Shading shading, glm::vec4 background) {
  if (fbo_ == 0) return make_error("GL peer: draw before upload");
  if (shading == Shading::kNone) return draw_visibility();
  const bool blinn = shading == Shading::kBlinn;
  if (!blinn && shading != Shading::kUnlit) return make_error("GL peer: only blinn, unlit and none shading");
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
  const GLint textured_location = blinn ? blinn_textured_location_ : unlit_textured_location_;
  glActiveTexture(GL_TEXTURE0);
  for (const DrawRange& range : ranges_) {
    if (range.index_count == 0) continue;
    glUniform1i(textured_location, range.texture != 0 ? 1 : 0);
    glBindTexture(GL_TEXTURE_2D, range.texture);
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

Result<std::vector<uint32_t>> GlPeer::read_ids() {
  if (visibility_fbo_ == 0) return make_error("GL peer: read before upload");
  std::vector<uint32_t> ids(size_t(width_) * size_t(height_));
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_fbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width_, height_, GL_RED_INTEGER, GL_UNSIGNED_INT, ids.data());
  if (Result<void> r = gl_check("reading ids back"); !r) return r.error();
  return ids;
}

Result<std::vector<float>> GlPeer::read_eye_depth() {
  if (visibility_fbo_ == 0) return make_error("GL peer: read before upload");
  std::vector<float> depth(size_t(width_) * size_t(height_));
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_fbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width_, height_, GL_RED, GL_FLOAT, depth.data());
  if (Result<void> r = gl_check("reading eye depth back"); !r) return r.error();
  return depth;
}

}  // namespace catmull::bench
