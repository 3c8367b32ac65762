// The pipeline: scene -> vertex stage -> clip -> setup -> raster -> depth ->
// shade -> targets. The front end (vertex stage, clipping, setup) is shared;
// then either the reference path (scalar and plain, one fragment at a time,
// below) or the fast path (pipeline/tiled_path.cpp) rasterizes. The two are
// tested bit for bit against each other.
#include "catmull/renderer.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "catmull/limits.h"
#include "depth/depth_test.h"
#include "frame/framebuffer.h"
#include "geometry/clip.h"
#include "geometry/vertex_stage.h"
#include "pipeline/fragment.h"
#include "pipeline/front_end.h"
#include "pipeline/msaa.h"
#include "pipeline/tiled_path.h"
#include "pipeline/transparency.h"
#include "raster/edge_raster.h"
#include "raster/scanline_raster.h"
#include "setup/triangle_setup.h"
#include "shading/material.h"
#include "shading/shading.h"
#include "simd/largest.h"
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
  if (!valid_sample_count(o.msaa))
    return make_error("msaa must be 1, 2, 4, 8 or 16 samples, got " + std::to_string(o.msaa));
  if (!valid_sample_count(o.ssaa))
    return make_error("ssaa must be 1, 2, 4, 8 or 16 samples, got " + std::to_string(o.ssaa));
  if (o.msaa > 1 && o.ssaa > 1)
    return make_error("msaa and ssaa cannot both be above 1 (got msaa " + std::to_string(o.msaa) + ", ssaa " +
                      std::to_string(o.ssaa) + ")");
  if (o.samples() > 1 && int64_t(o.width) * o.height * o.samples() > kMaxImageSamples)
    return make_error(std::to_string(o.width) + "x" + std::to_string(o.height) + " at " +
                      std::to_string(o.samples()) + " samples per pixel is too many samples (at most " +
                      std::to_string(kMaxImageSamples) + ", 8 bytes each)");
  if (!o.ndc) {
    const char* problem = camera_problem(camera);
    if (*problem) return make_error(problem);
  }
  return {};
}

namespace {

// validate(scene), the index ranges checked on `threads` threads of `pool`
// when it is given (Renderer::render: the indices are read from memory
// every frame, faster on every core; a model of many small meshes is one
// range split between the threads).
Result<void> validate_scene(const Scene& scene, detail::ThreadPool* pool, int threads) {
  // The first mesh with an index out of range (meshes.size(): none), from
  // the largest index of each mesh's part of [begin, end) of all indices
  // (largest_u32, in SIMD: this runs every frame).
  auto first_bad_mesh = [&](size_t begin, size_t end) {
    size_t first = 0;  // mesh m's first index, counted over all meshes
    for (size_t m = 0; m < scene.meshes.size() && first < end; ++m) {
      const std::vector<uint32_t>& indices = scene.meshes[m].indices;
      const size_t lo = std::max(begin, first), hi = std::min(end, first + indices.size());
      if (lo < hi && detail::largest_u32(indices.data() + (lo - first), hi - lo) >= scene.meshes[m].positions.size())
        return m;
      first += indices.size();
    }
    return scene.meshes.size();
  };
  size_t total = 0;
  for (const Mesh& mesh : scene.meshes) total += mesh.indices.size();
  size_t bad = scene.meshes.size();
  if (pool && threads > 1 && total >= (size_t(1) << 16)) {
    struct alignas(64) Part {
      size_t bad = 0;
    };
    constexpr int kParts = 64;
    Part part[kParts];
    const int parts = std::min(threads, kParts);
    pool->run(parts, [&](int k) {
      part[k].bad = first_bad_mesh(total * size_t(k) / size_t(parts), total * size_t(k + 1) / size_t(parts));
    });
    for (int k = 0; k < parts; ++k) bad = std::min(bad, part[k].bad);
  } else {
    bad = first_bad_mesh(0, total);
  }

  // Mesh by mesh, in order: the first problem is the one reported.
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    // Built only for a message: validation allocates nothing for a good scene.
    auto name = [&] { return "mesh " + std::to_string(m) + (mesh.name.empty() ? "" : " (" + mesh.name + ")"); };
    const size_t n = mesh.positions.size();
    if (mesh.indices.size() % 3 != 0)
      return make_error(name() + ": index count " + std::to_string(mesh.indices.size()) +
                        " is not a multiple of 3");
    if (!mesh.normals.empty() && mesh.normals.size() != n)
      return make_error(name() + ": " + std::to_string(mesh.normals.size()) + " normals for " +
                        std::to_string(n) + " positions");
    if (!mesh.colors.empty() && mesh.colors.size() != n)
      return make_error(name() + ": " + std::to_string(mesh.colors.size()) + " colours for " +
                        std::to_string(n) + " positions");
    if (!mesh.uvs.empty() && mesh.uvs.size() != n)
      return make_error(name() + ": " + std::to_string(mesh.uvs.size()) + " uvs for " +
                        std::to_string(n) + " positions");
    if (!mesh.tangents.empty() && mesh.tangents.size() != n)
      return make_error(name() + ": " + std::to_string(mesh.tangents.size()) + " tangents for " +
                        std::to_string(n) + " positions");
    const Material& mat = mesh.material;
    for (const TextureRef* ref : {&mat.base_color_texture, &mat.metallic_roughness_texture,
                                  &mat.normal_texture, &mat.occlusion_texture, &mat.emissive_texture}) {
      if (ref->valid() && (size_t(ref->texture) >= scene.textures.size() || !scene.textures[size_t(ref->texture)]))
        return make_error(name() + ": material texture " + std::to_string(ref->texture) +
                          " does not exist (" + std::to_string(scene.textures.size()) + " textures)");
    }
    // The first index out of range, only for the message.
    if (m == bad) {
      for (size_t i = 0; i < mesh.indices.size(); ++i) {
        if (mesh.indices[i] >= n)
          return make_error(name() + ": index " + std::to_string(mesh.indices[i]) + " of triangle " +
                            std::to_string(i / 3) + " is out of range (" + std::to_string(n) +
                            " vertices)");
      }
    }
  }
  return {};
}

}  // namespace

Result<void> validate(const Scene& scene) { return validate_scene(scene, nullptr, 1); }

namespace {

// Rows are dealt to threads in bands of this many, round robin, so that
// each thread gets a share of every part of the image. Every pixel belongs
// to exactly one thread, which sees the triangles in submission order: the
// image cannot depend on the thread count.
constexpr int kBandRows = 16;

}  // namespace

struct Renderer::Impl {
  FrontEnd front_end;
  TiledPath tiled;
  TransparentPass transparent;
  std::vector<ThreadCounters> counters;
  std::vector<ThreadCounters> aov_counters;      // the single-sample AOV pass under MSAA (not reported)
  std::vector<std::vector<uint16_t>> masks;      // reference MSAA: per thread, a band's coverage masks
  std::vector<MaterialBinding> materials;  // one per mesh, reused
  RenderOptions aov_options;               // the AOV pass's options under MSAA
  ThreadPool pool;
};

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {}
Renderer::~Renderer() = default;

namespace {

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
  Impl& im = *impl_;
  int threads = options.threads > 0 ? options.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, threads);
  im.pool.ensure(threads);
  if (auto v = validate_scene(scene, &im.pool, threads); !v) return v.error();

  RenderStats stats;
  const bool reversed_proj = !options.ndc && options.depth_mode == DepthMode::kReversed;
  const bool ndc_reversed = options.ndc && options.depth_mode == DepthMode::kReversed;
  const bool reversed_depth = reversed_proj || ndc_reversed;

  uint32_t aovs = options.aovs;
  // The depth view needs eye depth and coverage.
  if (options.shading == Shading::kDepth) aovs |= kAovDepth | kAovId;
  const int samples = options.samples();
  const bool fast = options.path == RenderPath::kFast && options.rasterizer != Rasterizer::kScanline;
  // The fast path clears each tile on the thread that renders it.
  prepare_framebuffer(fb, options.width, options.height, aovs, options.background,
                      depth_clear_value(reversed_depth), !fast, samples);

  // ---- frame constants: transforms, clip planes, lighting, materials --------
  const glm::mat4 clip_from_world =
      options.ndc ? glm::mat4(1.0f) : clip_matrix(camera, options.width, options.height, options.depth_mode);
  const bool far_plane = options.clip_far && (options.ndc || std::isfinite(camera.far));
  const ClipPlanes planes = make_clip_planes(options.width, options.height, reversed_proj, far_plane);

  FrameContext fc;
  fc.fb = &fb;
  fc.options = &options;
  fc.clear_color = clear_color_rgba8(options.background);
  fc.clear_depth = depth_clear_value(reversed_depth);
  fc.depth_func = options.effective_depth_func();
  fc.ndc_reversed = ndc_reversed;
  fc.ortho = !options.ndc && camera.projection == Projection::kOrthographic;
  set_sample_pattern(fc, samples, options.ssaa > 1);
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

  FrontEndFrame fe;
  fe.scene = &scene;
  fe.options = &options;
  fe.fc = &fc;
  fe.clip_from_world = clip_from_world;
  fe.eye_from_world = eye_from_world;
  fe.planes = planes;
  fe.params.width = options.width;
  fe.params.height = options.height;
  fe.params.reversed_z = reversed_proj;
  fe.params.ndc_reversed = ndc_reversed;
  fe.params.interpolation = options.interpolation;
  fe.params.cull = options.cull;
  fe.params.varying_mask = fc.varying_mask;
  fe.simd = fast;
  // Visibility rendering whose AOVs come from the bin records alone (depth
  // and id; eye depth as 1 / (1/w) needs a perspective camera): the fast
  // path keeps no SetupTriangle of an opaque mesh (TiledPath::raster_tile's
  // record-only cases).
  fe.records_only = fast && samples == 1 && options.shading == Shading::kNone && !(aovs & (kAovBary | kAovNormal)) &&
                    (!(aovs & kAovDepth) || (!options.ndc && !fc.ortho));
  // Setup on demand for the other single-sample fast-path frames
  // (FrontEndFrame::on_demand).
  fe.on_demand = fast && samples == 1 && !fe.records_only;
  for (int s = 0; s < fc.samples; ++s) {
    fe.params.sample_lo = std::min({fe.params.sample_lo, fc.sample_x[s], fc.sample_y[s]});
    fe.params.sample_hi = std::max({fe.params.sample_hi, fc.sample_x[s], fc.sample_y[s]});
  }
  // Chunks of ~4k triangles on average, at least one and at most 8 per
  // thread, shrinking towards the end (FrontEnd::run): small enough that
  // the last chunk taken leaves little idle time, few enough that each
  // tile's walk over the chunks is cheap (32 chunks made the 1M soup 2%
  // slower).
  uint64_t total = 0;
  for (const Mesh& mesh : scene.meshes) total += mesh.triangle_count();
  const int chunk_count = int(std::clamp<uint64_t>((total + 4095) / 4096, uint64_t(threads), uint64_t(threads) * 8));
  // The fast path bins each chunk on the thread that set it up.
  ChunkHook bin_hook;
  if (fast) {
    im.tiled.begin_bins(options.width, options.height, fe.params.sample_lo, fe.params.sample_hi);
    bin_hook.fn = [](void* tiled, FrontEndChunk& chunk, ChunkRecords& records) {
      static_cast<TiledPath*>(tiled)->bin_chunk(chunk, records);
    };
    bin_hook.context = &im.tiled;
  }
  im.front_end.run(fe, threads, chunk_count, im.pool, bin_hook);
  stats = im.front_end.stats();
  std::vector<FrontEndChunk>& chunks = im.front_end.chunks();

  // Under MSAA the AOVs come from a single-sample pass at pixel centres
  // (conventions.md) with the colour shader off: this context.
  RenderOptions& aov_options = im.aov_options;  // assigned into kept capacity: no allocation
  aov_options = options;
  aov_options.shading = Shading::kNone;
  FrameContext aov_fc = fc;
  aov_fc.options = &aov_options;
  set_sample_pattern(aov_fc, 1, false);

  const bool scanline = options.rasterizer == Rasterizer::kScanline;
  if (fast) {
    // ---- fast path: bins, tiles dealt to threads -----------------------------
    const int tiles = ((options.width + kTileSize - 1) / kTileSize) * ((options.height + kTileSize - 1) / kTileSize);
    const int raster_threads = std::max(1, std::min(threads, tiles));
    im.counters.assign(size_t(raster_threads), ThreadCounters{});
    im.tiled.finish_bins(chunks);
    if (samples == 1) {
      im.tiled.raster(fc, im.front_end, chunks, raster_threads, im.pool, im.counters);
    } else {
      // As on the reference path: the AOVs from a single-sample pass at the
      // pixel centres with the colour shader off (when an AOV is asked),
      // then the MSAA colour pass, whose counters are the reported ones.
      const bool aov_pass = aovs != kAovNone;
      if (aov_pass) {
        im.aov_counters.assign(size_t(raster_threads), ThreadCounters{});
        im.tiled.raster(aov_fc, im.front_end, chunks, raster_threads, im.pool, im.aov_counters);
      }
      // The resolve runs after the transparent pass, below.
      im.tiled.raster_msaa(fc, chunks, raster_threads, im.pool, im.counters, !aov_pass);
    }
  } else {
    // ---- reference path: rows dealt to threads in bands ----------------------
    const int bands = (options.height + kBandRows - 1) / kBandRows;
    const int raster_threads = std::max(1, std::min(threads, bands));
    // Calls fn(t, row_begin, row_end) for every triangle and band of thread
    // k, triangles in submission order.
    auto for_each_band = [&](int k, auto&& fn) {
      for (const FrontEndChunk& chunk : chunks) {
        for (const SetupTriangle& t : chunk.triangles) {
          const int first_band = t.min_y / kBandRows;
          const int last_band = t.max_y / kBandRows;
          // This thread's first band at or after first_band.
          int b = first_band + ((k - first_band % raster_threads) + raster_threads) % raster_threads;
          for (; b <= last_band; b += raster_threads) fn(t, b * kBandRows, b * kBandRows + kBandRows);
        }
      }
    };
    auto raster = [&](const SetupTriangle& t, int row_begin, int row_end, auto&& visit, int sx, int sy) {
      if (scanline) {
        raster_scanline(t, row_begin, row_end, visit, sx, sy);
      } else {
        raster_edge(t, row_begin, row_end, visit, sx, sy);
      }
    };
    // Single-sample: the colour and every AOV. Under MSAA: the AOVs only.
    const bool single_pass = samples == 1 || aovs != kAovNone;
    const FrameContext& single_fc = samples == 1 ? fc : aov_fc;
    std::vector<ThreadCounters>& single_counters = samples == 1 ? im.counters : im.aov_counters;
    im.counters.assign(size_t(raster_threads), ThreadCounters{});
    im.aov_counters.assign(size_t(raster_threads), ThreadCounters{});
    if (single_pass) {
      im.pool.run(raster_threads, [&](int k) {
        ThreadCounters& counters = single_counters[size_t(k)];
        for_each_band(k, [&](const SetupTriangle& t, int row_begin, int row_end) {
          auto visit = [&](int x, int y) { process_fragment(single_fc, t, x, y, counters); };
          raster(t, row_begin, row_end, visit, kSubpixelHalf, kSubpixelHalf);
        });
      });
    }
    if (samples > 1) {
      // Each sample position rasterized on its own, its bit or-ed into the
      // band's coverage masks; then every covered pixel, left to right and
      // top to bottom, gets process_pixel_msaa (and its mask back to 0).
      if (im.masks.size() < size_t(raster_threads)) im.masks.resize(size_t(raster_threads));
      const size_t band_pixels = size_t(kBandRows) * size_t(options.width);
      im.pool.run(raster_threads, [&](int k) {
        ThreadCounters& counters = im.counters[size_t(k)];
        std::vector<uint16_t>& mask = im.masks[size_t(k)];
        if (mask.size() != band_pixels) mask.assign(band_pixels, 0);
        for_each_band(k, [&](const SetupTriangle& t, int row_begin, int row_end) {
          for_each_covered_pixel(fc, t, row_begin, row_end, mask.data(), raster,
                                 [&](int x, int y, uint32_t cover) { process_pixel_msaa(fc, t, x, y, cover, counters); });
        });
      });
    }
  }
  uint64_t invocations = 0;
  for (const ThreadCounters& c : im.counters) {
    stats.fragments += c.fragments;
    stats.fragments_shaded += c.shaded;
    invocations += c.invocations;
    stats.hiz_tiles_rejected += c.hiz_tiles;
    stats.hiz_blocks_rejected += c.hiz_blocks;
    stats.setups_on_demand += c.setups;
    stats.shading_skipped += c.deferred_skipped;
  }
  // At 1x every shaded sample is one shader run, but those deferred shading
  // skipped; under MSAA they are counted.
  if (options.shading != Shading::kNone)
    stats.shader_invocations = samples > 1 ? invocations : stats.fragments_shaded - stats.shading_skipped;

  // ---- transparent surfaces, over the opaque colour and depth -----------------
  if (TransparentPass::needed(chunks)) {
    TransparentFrame tf;
    tf.scene = &scene;
    tf.fc = &fc;
    tf.eye_from_world = eye_from_world;
    tf.ndc = options.ndc;
    tf.reversed_depth = reversed_depth;
    tf.scanline = scanline;
    im.transparent.run(tf, chunks, threads, im.pool, stats);
  }
  if (samples > 1) {
    const int bands = (options.height + kBandRows - 1) / kBandRows;
    const int resolve_threads = std::max(1, std::min(threads, bands));
    // The normal and depth views hold bytes that are not sRGB-encoded.
    const bool srgb = options.shading != Shading::kNormal && options.shading != Shading::kDepth;
    im.pool.run(resolve_threads, [&](int k) {
      for (int b = k; b < bands; b += resolve_threads)
        resolve_rows(fb, b * kBandRows, std::min(options.height, b * kBandRows + kBandRows), srgb);
    });
  }
  if (options.shading == Shading::kDepth) write_depth_view(fb);
  return stats;
}

}  // namespace catmull
