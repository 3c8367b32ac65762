// The pipeline: scene -> vertex stage -> clip -> setup -> raster -> depth ->
// shade -> targets. This is the reference path: scalar and plain, one
// fragment at a time; faster paths are tested bit for bit against it.
#include "catmull/renderer.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "catmull/limits.h"
#include "depth/depth_test.h"
#include "frame/framebuffer.h"
#include "geometry/clip.h"
#include "geometry/vertex_stage.h"
#include "raster/edge_raster.h"
#include "raster/scanline_raster.h"
#include "setup/triangle_setup.h"
#include "shading/material.h"
#include "shading/shading.h"
#include "threading/pool.h"

namespace catmull {

using namespace detail;

Result<void> validate(const RenderOptions& o, const Camera& camera) {
  if (o.width <= 0 || o.height <= 0)
    return make_error("resolution must be positive, got " + std::to_string(o.width) + "x" +
                      std::to_string(o.height));
  if (o.width > kMaxImageSide || o.height > kMaxImageSide)
    return make_error("resolution " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                      " is too large (at most " + std::to_string(kMaxImageSide) + " per side)");
  if (o.threads < 0 || o.threads > 1024)
    return make_error("threads must be in 0..1024 (0: all cores), got " + std::to_string(o.threads));
  if (!o.ndc) {
    const char* problem = camera_problem(camera);
    if (*problem) return make_error(problem);
  }
  return {};
}

Result<void> validate(const Scene& scene) {
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    const std::string name = "mesh " + std::to_string(m) + (mesh.name.empty() ? "" : " (" + mesh.name + ")");
    const size_t n = mesh.positions.size();
    if (mesh.indices.size() % 3 != 0)
      return make_error(name + ": index count " + std::to_string(mesh.indices.size()) +
                        " is not a multiple of 3");
    if (!mesh.normals.empty() && mesh.normals.size() != n)
      return make_error(name + ": " + std::to_string(mesh.normals.size()) + " normals for " +
                        std::to_string(n) + " positions");
    if (!mesh.colors.empty() && mesh.colors.size() != n)
      return make_error(name + ": " + std::to_string(mesh.colors.size()) + " colours for " +
                        std::to_string(n) + " positions");
    if (!mesh.uvs.empty() && mesh.uvs.size() != n)
      return make_error(name + ": " + std::to_string(mesh.uvs.size()) + " uvs for " +
                        std::to_string(n) + " positions");
    if (!mesh.tangents.empty() && mesh.tangents.size() != n)
      return make_error(name + ": " + std::to_string(mesh.tangents.size()) + " tangents for " +
                        std::to_string(n) + " positions");
    const Material& mat = mesh.material;
    for (const TextureRef* ref : {&mat.base_color_texture, &mat.metallic_roughness_texture,
                                  &mat.normal_texture, &mat.occlusion_texture, &mat.emissive_texture}) {
      if (ref->valid() && (size_t(ref->texture) >= scene.textures.size() || !scene.textures[size_t(ref->texture)]))
        return make_error(name + ": material texture " + std::to_string(ref->texture) +
                          " does not exist (" + std::to_string(scene.textures.size()) + " textures)");
    }
    for (size_t i = 0; i < mesh.indices.size(); ++i) {
      if (mesh.indices[i] >= n)
        return make_error(name + ": index " + std::to_string(mesh.indices[i]) + " of triangle " +
                          std::to_string(i / 3) + " is out of range (" + std::to_string(n) +
                          " vertices)");
    }
  }
  return {};
}

namespace {

// Rows are dealt to threads in bands of this many, round robin, so that
// each thread gets a share of every part of the image. Every pixel belongs
// to exactly one thread, which sees the triangles in submission order: the
// image cannot depend on the thread count.
constexpr int kBandRows = 16;

struct ThreadCounters {
  uint64_t fragments = 0;
  uint64_t shaded = 0;
  char pad[48];  // keep threads' counters on separate cache lines
};

}  // namespace

struct Renderer::Impl {
  std::vector<glm::vec4> clip_positions;    // one per mesh vertex, reused
  std::vector<SetupTriangle> triangles;     // the frame's set-up triangles, reused
  std::vector<ThreadCounters> counters;
  std::vector<MaterialBinding> materials;  // one per mesh, reused
  ThreadPool pool;
};

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {}
Renderer::~Renderer() = default;

namespace {

// Per-frame state shared (read-only) by the raster threads.
struct FrameContext {
  Framebuffer* fb;
  const RenderOptions* options;
  const MaterialBinding* materials;  // one per mesh
  DepthFunc depth_func;
  Lighting lighting;
  bool ndc_reversed;
  bool ortho;  // orthographic camera: w = 1, eye depth comes from kVarEyeDepth
  bool perspective;        // perspective-correct interpolation
  uint32_t varying_mask;   // bit k: varying k is needed this frame
};

// Sample offsets from snapped vertex 0, in pixels; exact (limits.h).
inline float offset_x(const SetupTriangle& t, int x) {
  return float(sample_fixed(x) - t.x[0]) * (1.0f / kSubpixelScale);
}
inline float offset_y(const SetupTriangle& t, int y) {
  return float(sample_fixed(y) - t.y[0]) * (1.0f / kSubpixelScale);
}

// Texture coordinates at pixel (x, y)'s centre, covered or not (the helper
// pixels of a 2x2 quad).
inline glm::vec2 uv_at(const FrameContext& fc, const SetupTriangle& t, int x, int y) {
  const float dx = offset_x(t, x), dy = offset_y(t, y);
  glm::vec2 uv(t.var[kVarUv].at(dx, dy), t.var[kVarUv + 1].at(dx, dy));
  if (fc.perspective) uv *= 1.0f / t.inv_w.at(dx, dy);
  return uv;
}

// uv and its per-pixel change from the fragment's 2x2 quad: the differences
// between the quad's top-left pixel and its right and lower neighbours, the
// same for the four pixels of the quad, whichever of them are covered.
inline UvFrame uv_frame(const FrameContext& fc, const SetupTriangle& t, int x, int y, glm::vec2 uv) {
  const int qx = x & ~1, qy = y & ~1;
  const glm::vec2 origin = uv_at(fc, t, qx, qy);
  UvFrame f;
  f.uv = uv;
  f.dx = uv_at(fc, t, qx + 1, qy) - origin;
  f.dy = uv_at(fc, t, qx, qy + 1) - origin;
  return f;
}

// Depth test, then (early-Z) interpolation and shading of one covered
// sample; writes the targets. Called on the thread that owns row y.
inline void process_fragment(const FrameContext& fc, const SetupTriangle& t, int x, int y,
                             ThreadCounters& counters) {
  Framebuffer& fb = *fc.fb;
  const size_t p = size_t(y) * size_t(fb.width) + size_t(x);
  ++counters.fragments;
  if (!fb.overdraw.empty()) ++fb.overdraw[p];

  const float dx = offset_x(t, x);
  const float dy = offset_y(t, y);
  const float z_plane = t.depth.at(dx, dy);
  float z = z_plane + t.depth_offset;
  z = std::clamp(z, 0.0f, 1.0f);
  if (!depth_passes(fc.depth_func, z, fb.zbuffer[p])) return;

  const float inv_w = t.inv_w.at(dx, dy);
  const float w = 1.0f / inv_w;
  float var[kNumVaryings];
  for (int k = 0; k < kNumVaryings; ++k) {
    if (!(fc.varying_mask & (1u << k))) {
      var[k] = 0.0f;
      continue;
    }
    const float q = t.var[k].at(dx, dy);
    var[k] = fc.perspective ? q * w : q;
  }

  const MaterialBinding& mat = fc.materials[t.mesh];
  glm::vec4 base(var[kVarColor], var[kVarColor + 1], var[kVarColor + 2], var[kVarColor + 3]);
  UvFrame uv;
  const bool shade = fc.options->shading != Shading::kNone;
  if (mat.needs_uv_derivatives && (shade || mat.alpha_mask)) {
    uv = uv_frame(fc, t, x, y, glm::vec2(var[kVarUv], var[kVarUv + 1]));
    if (mat.base_color) base *= mat.base_color.sample(uv.uv, uv.dx, uv.dy);
  }
  // Alpha cutoff before anything is written: a discarded fragment leaves the
  // z-buffer as it was.
  if (mat.alpha_mask && !(base.a >= mat.material->alpha_cutoff)) return;
  if (fc.options->depth_write) fb.zbuffer[p] = z;
  ++counters.shaded;

  if (!fb.depth.empty()) {
    // Eye depth along the view axis is w_clip for a perspective camera; an
    // orthographic one interpolates -z_eye; with --ndc, the window depth
    // (z_ndc + 1) / 2 of the OpenGL convention.
    if (fc.options->ndc) {
      fb.depth[p] = fc.ndc_reversed ? 1.0f - z_plane : z_plane;
    } else {
      fb.depth[p] = fc.ortho ? var[kVarEyeDepth] : w;
    }
  }
  if (!fb.id.empty()) fb.id[p] = t.id;
  if (!fb.bary.empty()) {
    fb.bary[2 * p] = var[kVarB1];
    fb.bary[2 * p + 1] = var[kVarB2];
  }
  if (!fb.normal.empty()) {
    const glm::vec3 n = safe_normalize(glm::vec3(var[kVarNormal], var[kVarNormal + 1], var[kVarNormal + 2]));
    fb.normal[3 * p] = n.x;
    fb.normal[3 * p + 1] = n.y;
    fb.normal[3 * p + 2] = n.z;
  }
  if (!shade) return;  // visibility only: the colour target keeps the background
  uint8_t* out = fb.color.data() + 4 * p;
  if (fc.options->shading == Shading::kPbr) {
    const glm::vec3 c = shade_material_pbr(mat, var, base, uv, t.back_facing, fc.lighting);
    out[0] = encode_srgb8(c.r);
    out[1] = encode_srgb8(c.g);
    out[2] = encode_srgb8(c.b);
    out[3] = 255;
  } else {
    shade_fragment(fc.options->shading, var, base, t.back_facing, t.flat_color, fc.lighting, out);
  }
}

// The varyings a frame needs: every slot is set up per triangle anyway, but
// only these are evaluated per fragment.
uint32_t needed_varyings(const RenderOptions& o, bool ortho, bool any_textures, bool any_normal_maps,
                         bool any_alpha_mask) {
  uint32_t m = 0;
  auto add = [&](int first, int count) {
    for (int k = first; k < first + count; ++k) m |= 1u << k;
  };
  // Visibility only needs colour (and uv) for alpha-mask cutouts.
  const bool colour = o.shading != Shading::kNone || any_alpha_mask;
  if (colour) add(kVarColor, 4);
  if (o.aovs & kAovBary) add(kVarB1, 2);
  if ((o.aovs & kAovNormal) || o.shading == Shading::kPhong || o.shading == Shading::kBlinn ||
      o.shading == Shading::kNormal || o.shading == Shading::kPbr)
    add(kVarNormal, 3);
  if (o.shading == Shading::kPhong || o.shading == Shading::kBlinn || o.shading == Shading::kPbr)
    add(kVarPosition, 3);
  if (ortho) add(kVarEyeDepth, 1);
  if (any_textures && colour) add(kVarUv, 2);
  if (any_normal_maps && o.shading == Shading::kPbr) add(kVarTangent, 4);
  return m;
}

// Base colour of a corner: vertex colour, else material, else 0.75 grey.
glm::vec4 corner_base(const Mesh& mesh, uint32_t i) {
  if (!mesh.colors.empty()) return mesh.colors[i];
  if (mesh.material.base_color) return *mesh.material.base_color;
  return glm::vec4(0.75f, 0.75f, 0.75f, 1.0f);
}

void write_depth_view(Framebuffer& fb) {
  // Shading::kDepth: grey from inverse eye depth over the covered range,
  // near white, far black. Inverse depth (what a perspective z-buffer holds)
  // keeps near objects readable in front of a floor that reaches the horizon.
  float lo = INFINITY, hi = 0.0f;  // of 1 / depth
  for (size_t i = 0; i < fb.pixel_count(); ++i) {
    if (fb.id[i] == kNoTriangle || !(fb.depth[i] > 0.0f)) continue;
    lo = std::min(lo, 1.0f / fb.depth[i]);
    hi = std::max(hi, 1.0f / fb.depth[i]);
  }
  const float range = hi > lo ? hi - lo : 1.0f;
  for (size_t i = 0; i < fb.pixel_count(); ++i) {
    if (fb.id[i] == kNoTriangle) continue;
    const float inv = fb.depth[i] > 0.0f ? 1.0f / fb.depth[i] : lo;
    const uint8_t g = encode_unorm8((inv - lo) / range);
    uint8_t* c = fb.color.data() + 4 * i;
    c[0] = c[1] = c[2] = g;
    c[3] = 255;
  }
}

}  // namespace

Result<RenderStats> Renderer::render(const Scene& scene, const Camera& camera,
                                     const RenderOptions& options, Framebuffer& fb) {
  if (auto v = validate(options, camera); !v) return v.error();
  if (auto v = validate(scene); !v) return v.error();

  Impl& im = *impl_;
  RenderStats stats;
  const bool reversed_proj = !options.ndc && options.depth_mode == DepthMode::kReversed;
  const bool ndc_reversed = options.ndc && options.depth_mode == DepthMode::kReversed;
  const bool reversed_depth = reversed_proj || ndc_reversed;

  uint32_t aovs = options.aovs;
  // The depth view needs eye depth and coverage.
  if (options.shading == Shading::kDepth) aovs |= kAovDepth | kAovId;
  prepare_framebuffer(fb, options.width, options.height, aovs, options.background,
                      depth_clear_value(reversed_depth));

  // ---- vertex stage, clipping and setup (one thread) -----------------------
  const glm::mat4 clip_from_world =
      options.ndc ? glm::mat4(1.0f) : clip_matrix(camera, options.width, options.height, options.depth_mode);
  const bool far_plane = options.clip_far && (options.ndc || std::isfinite(camera.far));
  const ClipPlanes planes = make_clip_planes(options.width, options.height, reversed_proj, far_plane);

  FrameContext fc;
  fc.fb = &fb;
  fc.options = &options;
  fc.depth_func = options.effective_depth_func();
  fc.ndc_reversed = ndc_reversed;
  fc.ortho = !options.ndc && camera.projection == Projection::kOrthographic;
  const glm::mat4 eye_from_world = options.ndc ? glm::mat4(1.0f) : view_matrix(camera);
  if (options.ndc) {
    fc.lighting.light_dir = glm::vec3(0.0f, 0.0f, -1.0f);  // NDC: the viewer looks down +z
    fc.lighting.eye_at_infinity = true;
  } else {
    // L = normalize(eye - target): the camera's +z axis in world space, read
    // off the view matrix so that an explicit view (OpenCV extrinsics, glTF
    // nodes) gets the same headlight as a look-at camera.
    fc.lighting.light_dir = safe_normalize(
        glm::vec3(eye_from_world[0][2], eye_from_world[1][2], eye_from_world[2][2]));
    fc.lighting.eye = camera.position;
    // Orthographic: every view ray is parallel, V is the headlight direction.
    fc.lighting.eye_at_infinity = fc.ortho;
  }
  // Camera-relative lights to world space: camera axes are the rows of the
  // view matrix's rotation (with --ndc, camera z towards the viewer is -z).
  fc.lighting.light_count = 0;
  for (const Light& light : options.lights) {
    if (fc.lighting.light_count == Lighting::kMaxLights) break;
    const glm::vec3 d = light.direction;
    glm::vec3 world = options.ndc ? glm::vec3(d.x, d.y, -d.z)
                                  : glm::transpose(glm::mat3(eye_from_world)) * d;
    world = safe_normalize(world);
    if (glm::dot(world, world) == 0.0f) continue;
    fc.lighting.lights[fc.lighting.light_count++] = PbrLight{world, light.color * light.intensity};
  }
  im.materials.clear();
  bool any_textures = false, any_normal_maps = false, any_alpha_mask = false;
  for (const Mesh& mesh : scene.meshes) {
    im.materials.push_back(bind_material(mesh, scene, options));
    const MaterialBinding& b = im.materials.back();
    any_textures |= b.needs_uv_derivatives;
    any_normal_maps |= b.normal && b.has_tangents;
    any_alpha_mask |= b.alpha_mask;
  }
  fc.materials = im.materials.data();
  fc.perspective = options.interpolation == Interpolation::kPerspective;
  fc.varying_mask =
      needed_varyings(options, fc.ortho, any_textures, any_normal_maps, any_alpha_mask);

  im.triangles.clear();
  uint32_t id_base = 0;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    transform_positions(mesh, clip_from_world, options.ndc, im.clip_positions);
    SetupParams sp;
    sp.width = options.width;
    sp.height = options.height;
    sp.reversed_z = reversed_proj;
    sp.ndc_reversed = ndc_reversed;
    sp.interpolation = options.interpolation;
    sp.cull = options.cull;
    if (options.cull_single_sided && options.cull == CullMode::kNone && mesh.material.pbr &&
        !mesh.material.double_sided)
      sp.cull = CullMode::kBack;
    sp.offset = mesh.polygon_offset;
    const bool has_normals = !mesh.normals.empty();

    const size_t tri_count = mesh.triangle_count();
    stats.triangles_in += tri_count;
    for (size_t t = 0; t < tri_count; ++t) {
      const uint32_t id = id_base + uint32_t(t);
      const uint32_t* idx = &mesh.indices[3 * t];
      const glm::vec3* p[3] = {&mesh.positions[idx[0]], &mesh.positions[idx[1]], &mesh.positions[idx[2]]};
      if (!is_finite(*p[0]) || !is_finite(*p[1]) || !is_finite(*p[2]) ||
          !is_finite(im.clip_positions[idx[0]]) || !is_finite(im.clip_positions[idx[1]]) ||
          !is_finite(im.clip_positions[idx[2]])) {
        ++stats.triangles_nonfinite;
        continue;
      }
      // Face normal (counter-clockwise front), for meshes without normals
      // and for flat shading. With --ndc the space is NDC, where z points
      // away from the viewer, so the same winding gives the opposite sign.
      glm::vec3 face_n = safe_normalize(glm::cross(*p[1] - *p[0], *p[2] - *p[0]));
      if (options.ndc) face_n = -face_n;

      ClipVertex cv[3];
      for (int k = 0; k < 3; ++k) {
        ClipVertex& c = cv[k];
        c.clip = im.clip_positions[idx[k]];
        c.var[kVarB1] = k == 1 ? 1.0f : 0.0f;
        c.var[kVarB2] = k == 2 ? 1.0f : 0.0f;
        const glm::vec3 n = has_normals ? mesh.normals[idx[k]] : face_n;
        const glm::vec4 base = corner_base(mesh, idx[k]);
        glm::vec4 color = base;
        if (options.shading == Shading::kGouraud) {
          const glm::vec3 nn = safe_normalize(n);
          const glm::vec3 v = fc.lighting.view_dir(*p[k]);
          // Per-vertex lighting cannot know the screen winding yet: face the
          // normal towards the viewer as a back face's flip would.
          const glm::vec3 nf = glm::dot(face_n, v) < 0.0f ? -nn : nn;
          color = glm::vec4(blinn_phong(glm::vec3(base), nf, fc.lighting.light_dir, v), base.a);
        }
        for (int i = 0; i < 3; ++i) c.var[kVarNormal + i] = n[i];
        for (int i = 0; i < 3; ++i) c.var[kVarPosition + i] = (*p[k])[i];
        for (int i = 0; i < 4; ++i) c.var[kVarColor + i] = color[i];
        const glm::vec2 uv = mesh.uvs.empty() ? glm::vec2(0.0f) : mesh.uvs[idx[k]];
        c.var[kVarUv] = uv.x;
        c.var[kVarUv + 1] = uv.y;
        c.var[kVarEyeDepth] = -transform_to_clip(eye_from_world, *p[k]).z;
        const glm::vec4 tangent = mesh.tangents.empty() ? glm::vec4(0.0f) : mesh.tangents[idx[k]];
        for (int i = 0; i < 4; ++i) c.var[kVarTangent + i] = tangent[i];
      }
      glm::vec4 flat_color(0.0f);
      if (options.shading == Shading::kFlat) {
        const glm::vec3 centroid = (*p[0] + *p[1] + *p[2]) / 3.0f;
        const glm::vec4 base = (corner_base(mesh, idx[0]) + corner_base(mesh, idx[1]) +
                                corner_base(mesh, idx[2])) / 3.0f;
        const glm::vec3 v = fc.lighting.view_dir(centroid);
        const glm::vec3 n = glm::dot(face_n, v) < 0.0f ? -face_n : face_n;
        flat_color = glm::vec4(blinn_phong(glm::vec3(base), n, fc.lighting.light_dir, v), base.a);
      }

      ClipVertex poly[kMaxClipVertices];
      int count = 3;
      const ClipResult cr = clip_triangle(cv, planes, poly, count);
      if (cr == ClipResult::kOutside) {
        ++stats.triangles_clipped;
        continue;
      }
      if (cr == ClipResult::kClipped) ++stats.triangles_clipped;
      const ClipVertex* verts = cr == ClipResult::kInside ? cv : poly;
      for (int k = 1; k + 1 < count; ++k) {
        SetupTriangle st;
        const SetupResult sr = setup_triangle(verts[0], verts[k], verts[k + 1], sp, st);
        if (sr == SetupResult::kCulled) {
          ++stats.triangles_culled;
          continue;
        }
        if (sr == SetupResult::kDegenerate) {
          ++stats.triangles_degenerate;
          continue;
        }
        if (sr == SetupResult::kEmpty) continue;
        st.id = id;
        st.mesh = uint32_t(m);
        st.flat_color = flat_color;
        im.triangles.push_back(st);
      }
    }
    id_base += uint32_t(tri_count);
  }
  stats.triangles_rasterized = im.triangles.size();

  // ---- raster, depth, shade: rows dealt to threads in bands ----------------
  int threads = options.threads > 0 ? options.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  const int bands = (options.height + kBandRows - 1) / kBandRows;
  threads = std::max(1, std::min(threads, bands));
  im.counters.assign(size_t(threads), ThreadCounters{});
  const bool scanline = options.rasterizer == Rasterizer::kScanline;
  im.pool.run(threads, [&](int k) {
    ThreadCounters& counters = im.counters[size_t(k)];
    for (const SetupTriangle& t : im.triangles) {
      const int first_band = t.min_y / kBandRows;
      const int last_band = t.max_y / kBandRows;
      // This thread's first band at or after first_band.
      int b = first_band + ((k - first_band % threads) + threads) % threads;
      for (; b <= last_band; b += threads) {
        const int row_begin = b * kBandRows;
        const int row_end = row_begin + kBandRows;
        auto visit = [&](int x, int y) { process_fragment(fc, t, x, y, counters); };
        if (scanline) {
          raster_scanline(t, row_begin, row_end, visit);
        } else {
          raster_edge(t, row_begin, row_end, visit);
        }
      }
    }
  });
  for (const ThreadCounters& c : im.counters) {
    stats.fragments += c.fragments;
    stats.fragments_shaded += c.shaded;
  }
  if (options.shading == Shading::kDepth) write_depth_view(fb);
  return stats;
}

}  // namespace catmull
