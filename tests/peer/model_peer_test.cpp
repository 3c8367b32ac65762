// catmull against Mesa's llvmpipe (tests/peer/gl_reference.h) on real
// models, materials and cameras: the llvmpipe part of the issue "Real
// models, materials and cameras".
//
// Both renderers get bit-identical clip coordinates (catmull's own
// transform_to_clip of the standard projection), so they snap every vertex
// to the same 1/256 px (conventions.md, "Window and pixels";
// /work/shared/llvmpipe-notes.md).
//
// 1. Depth and coverage (DepthAndCoverage*): several models from
//    /usr/share/assimp/models (glTF binary, a glTF sample model, OBJ, STL),
//    each seen by a framing camera, azimuth/elevation variants of it, one
//    from close up (the model reaches past the image border) and an
//    OpenCV-intrinsics camera, at 640x480 and 1280x720. catmull's depth AOV
//    (standard depth, so that its depth-test decisions are those of GL's
//    LESS) against llvmpipe's eye depth 1 / gl_FragCoord.w:
//      - relative difference within kDepthTolerance on at least
//        kMinDepthWithin of the pixels covered in both;
//      - coverage (drawn or not) differs on at most kMaxCoverageDiffer of
//        all pixels.
//    Why not every pixel: llvmpipe sets its 1/w plane up in float32 from
//    the unsnapped window positions (llvmpipe_test.cpp has the analysis),
//    and llvmpipe clips triangles that cross the image border for real.
//    One line per case:
//      peer-model: case=MODEL/WxH/CAM pixels=N covered=C coverage_differ=K
//        depth_within_1e-4=P% max_rel_depth=E ...diagnostics
//    covered counts pixels covered in both renderers (the depth figure's
//    denominator). Diagnostics: covered_catmull, covered_llvmpipe;
//    same_id, of the covered ones, those with the same triangle (the rest
//    are depth-test decisions between near-coincident surfaces);
//    depth_over_same_id, of those, beyond the tolerance; clipped, catmull's
//    RenderStats::triangles_clipped (near plane or guard band).
//
// 2. Textured unlit against GL_LINEAR_MIPMAP_LINEAR (Textured*): catmull
//    with Shading::kUnlit and texture_filter kTrilinear; llvmpipe with the
//    same clip coordinates and uvs, colour = base colour factor * texture(uv)
//    in linear light, written to an SRGB8_ALPHA8 target with
//    GL_FRAMEBUFFER_SRGB (encoded on write, as catmull encodes). Textures are
//    uploaded as GL_SRGB8_ALPHA8 from the 8-bit sRGB codes catmull decoded
//    (re-encoded from Texture::texel(0, x, y), checked to be the exact
//    inverse), level 0 only: glGenerateMipmap builds the chain (Mesa filters
//    sRGB in linear light, stores 8-bit sRGB per level). The wrap modes are
//    the material sampler's. PSNR (RGB, 8-bit) over the pixels covered in
//    both must reach kMinPsnrDb. One line per case:
//      peer-texture: case=NAME/WxH psnr_db=X covered=C ...diagnostics
//    Diagnostics separate the parts:
//      - psnr_linear_db: GL_LINEAR against catmull's kBilinear (level 0
//        only, no LOD). The filter itself where the texture is magnified or
//        mildly minified (box: ~68 dB, max 1 code); under strong
//        minification level 0 aliases and any difference in the
//        interpolated uv (llvmpipe sets its planes up from unsnapped
//        positions) becomes a large colour difference (plane: ~35 dB).
//      - psnr_catmull_mips_db: catmull's own mip levels uploaded (rounded
//        to 8-bit sRGB) instead of glGenerateMipmap's: LOD selection and
//        the trilinear blend without mip generation. Also asserted at
//        kMinPsnrDb.
//    Measured with Mesa 22.3.6: most of the difference is mip generation.
//    For even sides Mesa's glGenerateMipmap is the 2x2 box in linear light
//    (as catmull's); for odd sides it is one bilinear tap at the centre of
//    each destination texel (a 1-row 0,255,0,255,0 RGBA8 texture gives
//    191, 191 at level 1; catmull's exact 3-tap area weights 0.4, 0.4, 0.2
//    give 102, 102). GL allows that (4.5, 8.14.4: "No particular filter
//    algorithm is required, though a box filter is recommended"). The box
//    texture (211 x 211) and the spider's jpgs (249 x 250, 250 x 250, ...)
//    have odd levels; the plane's 256 x 256 has none. LOD: llvmpipe's
//    defaults match catmull's formula (GALLIVM_PERF's rho_approx and
//    brilinear are opt-in in 22.3; with either, the plane drops to ~35.5
//    dB at 1280x720, so the plane does test mip selection).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/io/model.h"
#include "peer/gl_reference.h"

namespace catmull {
namespace {

using peer::GlBatch;
using peer::GlImage;
using peer::GlReference;
using peer::GlTexture;

constexpr const char* kModelDir = "/usr/share/assimp/models/";

// The figures.
constexpr double kDepthTolerance = 1e-4;      // relative, eye depth
constexpr double kMinDepthWithin = 0.995;     // of the pixels covered in both
constexpr double kMaxCoverageDiffer = 0.001;  // of all pixels
constexpr double kMinPsnrDb = 35.0;           // RGB, 8-bit, pixels covered in both

struct Resolution {
  int width;
  int height;
};
constexpr Resolution kResolutions[] = {{640, 480}, {1280, 720}};

std::string size_name(const Resolution& r) {
  return std::to_string(r.width) + "x" + std::to_string(r.height);
}

struct NamedCamera {
  std::string name;
  Camera camera;
};

// ---- cameras -------------------------------------------------------------------

// An OpenCV camera for a width x height image: non-square pixels and an
// off-centre principal point (pixels, OpenCV's convention: pixel centres at
// integers), posed by [R | t] looking at the centre of `bounds` from
// direction `from`, far enough that the bounding sphere fits with 5% to
// spare. The sphere's centre is on the optical axis, so it projects to a
// disc around (cx, cy) of radius f tan(asin(radius / distance)) per axis.
Camera opencv_camera(const Bounds& bounds, int width, int height, glm::vec3 from) {
  const float fx = 0.95f * float(height), fy = 0.9f * float(height);
  const float cx = 0.54f * float(width) - 0.5f, cy = 0.47f * float(height) - 0.5f;
  // Room from the principal point to the nearest image edge, pixels.
  const float room_x = std::min(cx + 0.5f, float(width) - (cx + 0.5f));
  const float room_y = std::min(cy + 0.5f, float(height) - (cy + 0.5f));
  const float half = std::min(std::atan(room_x / fx), std::atan(room_y / fy));
  const float radius = std::max(bounds.radius(), 1e-6f);
  const float distance = 1.05f * radius / std::sin(half);

  const glm::vec3 center = bounds.center();
  const glm::vec3 eye = center + glm::normalize(from) * distance;
  // OpenCV camera axes in world space: x right, y down, z forward.
  const glm::vec3 forward = glm::normalize(center - eye);
  const glm::vec3 right = glm::normalize(glm::cross(forward, glm::vec3(0.0f, 1.0f, 0.0f)));
  const glm::vec3 down = glm::cross(forward, right);
  OpencvPose pose;
  for (int j = 0; j < 3; ++j) {
    pose.r[j][0] = right[j];  // r[column][row] = R(row, column)
    pose.r[j][1] = down[j];
    pose.r[j][2] = forward[j];
  }
  pose.t = -(pose.r * eye);

  Camera c;
  c.intrinsics = glm::vec4(fx, fy, cx, cy);
  set_opencv_pose(c, pose);
  c.near = (distance - radius) * 0.5f;
  c.far = distance + 2.0f * radius;
  return c;
}

// A camera moved towards its focal point to `fraction` of its distance, so
// that the model reaches past the image border (llvmpipe clips it there for
// real, catmull does not: the coverage tolerance is for this), with the
// near plane pulled in to keep the whole model in front of it.
Camera closer(const Camera& c, float fraction, float radius) {
  Camera out = c;
  out.position = c.focal_point + (c.position - c.focal_point) * fraction;
  const float distance = glm::length(out.position - c.focal_point);
  out.near = std::min(c.near, 0.5f * (distance - radius));
  return out;
}

// frame_bounds, two azimuth/elevation variants of it (they turn about the
// focal point, the bounds' centre, so near and far still enclose the
// bounding sphere), one from close up, and an OpenCV camera.
std::vector<NamedCamera> model_cameras(const Bounds& bounds, const Resolution& r) {
  const Camera frame = frame_bounds(bounds, float(r.width) / float(r.height));
  const Camera turned = camera_elevation(camera_azimuth(frame, -130.0f), 35.0f);
  return {
      {"frame", frame},
      {"az60", camera_azimuth(frame, 60.0f)},
      {"az-130_el35", turned},
      {"close_az-130_el35", closer(turned, 0.6f, bounds.radius())},
      {"opencv", opencv_camera(bounds, r.width, r.height, glm::vec3(0.8f, 0.5f, 1.0f))},
  };
}

// ---- scenes ----------------------------------------------------------------------

// Loads a model under kModelDir; fails the test (fatally) when it cannot.
void load(const std::string& relative, Scene* scene) {
  Result<io::ImportResult> r = io::load_model(std::string(kModelDir) + relative);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (const std::string& w : r.value().warnings)
    std::printf("peer-model: import warning: %s\n", w.c_str());
  *scene = std::move(r.value().scene);
  ASSERT_GT(scene->triangle_count(), 0u) << relative;
}

// Random numbers straight from std::mt19937 (its sequence is fixed by the
// standard; the std distributions are not).
uint32_t next_bits(std::mt19937& gen, int bits) { return gen() >> (32 - bits); }

// A ground plane seen at a grazing angle, tiled with a high-frequency
// 256 x 256 sRGB texture (2-texel checks of two saturated colours, plus
// per-texel noise), so that the mip level chosen changes the colour a lot.
// y = 0, x in [-4, 4], z from 2 to -60, one texture repeat per world unit
// (u = x + 4, v = 2 - z), 8 x 31 cells; `wrap` on both axes. The camera is
// grazing_camera().
Scene make_grazing_plane(Wrap wrap) {
  constexpr int kSide = 256;
  std::mt19937 gen(20240611u);
  std::vector<uint8_t> rgba(size_t(kSide) * kSide * 4);
  for (int y = 0; y < kSide; ++y) {
    for (int x = 0; x < kSide; ++x) {
      const bool odd = (((x >> 1) ^ (y >> 1)) & 1) != 0;
      const int base[3] = {odd ? 230 : 30, odd ? 60 : 200, odd ? 40 : 220};
      uint8_t* p = &rgba[(size_t(y) * kSide + size_t(x)) * 4];
      for (int k = 0; k < 3; ++k)
        p[k] = uint8_t(std::clamp(base[k] + int(next_bits(gen, 6)) - 32, 0, 255));
      p[3] = 255;
    }
  }
  Scene scene;
  scene.textures.push_back(make_texture(kSide, kSide, rgba.data(), ColorSpace::kSrgb));

  constexpr int kCellsX = 8, kCellsZ = 31;
  constexpr float kX0 = -4.0f, kX1 = 4.0f, kZ0 = 2.0f, kZ1 = -60.0f;
  Mesh plane;
  plane.name = "grazing_plane";
  for (int j = 0; j <= kCellsZ; ++j) {
    for (int i = 0; i <= kCellsX; ++i) {
      const float x = kX0 + (kX1 - kX0) * float(i) / kCellsX;
      const float z = kZ0 + (kZ1 - kZ0) * float(j) / kCellsZ;
      plane.positions.emplace_back(x, 0.0f, z);
      plane.uvs.emplace_back(x - kX0, kZ0 - z);
    }
  }
  const uint32_t row = kCellsX + 1;
  for (uint32_t j = 0; j < kCellsZ; ++j) {
    for (uint32_t i = 0; i < kCellsX; ++i) {
      // Counter-clockwise seen from above (+y): z decreases with j.
      const uint32_t a = j * row + i, b = a + 1, c = a + row, d = c + 1;
      plane.indices.insert(plane.indices.end(), {a, b, d, a, d, c});
    }
  }
  plane.material.name = "checks";
  plane.material.base_color = glm::vec4(0.9f, 0.85f, 1.0f, 1.0f);
  plane.material.base_color_texture.texture = 0;
  plane.material.base_color_texture.sampler.wrap_u = wrap;
  plane.material.base_color_texture.sampler.wrap_v = wrap;
  scene.meshes.push_back(std::move(plane));
  return scene;
}

// 0.6 above the plane, looking 3 degrees down towards the far end: the
// plane fills the lower half of the image up to near the horizon and
// crosses the left, right and bottom image edges.
Camera grazing_camera() {
  Camera c;
  c.position = glm::vec3(0.0f, 0.6f, 3.0f);
  c.focal_point = glm::vec3(0.0f, 0.0f, -8.0f);
  c.view_angle_deg = 45.0f;
  c.near = 0.05f;
  c.far = 200.0f;
  return c;
}

// ---- GL input --------------------------------------------------------------------

// One batch per mesh, ids continuing across meshes as catmull numbers them,
// clip coordinates of every triangle corner in index order. With
// `textured`, a mesh whose material has a base colour texture gets it (its
// index in scene.textures, its uvs (zeros where the mesh has none: catmull
// samples uv (0, 0) then), its sampler with the filter replaced by
// `filter`), and color is the material's base colour (0.75 grey unset), the
// factor catmull's unlit shading multiplies the texel by.
std::vector<GlBatch> make_batches(const Scene& scene, const glm::mat4& clip_from_world,
                                  bool textured, TextureFilter filter) {
  std::vector<GlBatch> batches;
  uint32_t first_id = 0;
  for (const Mesh& mesh : scene.meshes) {
    GlBatch b;
    b.first_id = first_id;
    b.clip.reserve(mesh.indices.size());
    for (uint32_t i : mesh.indices)
      b.clip.push_back(transform_to_clip(clip_from_world, mesh.positions[i]));
    b.color = mesh.material.base_color.value_or(glm::vec4(0.75f, 0.75f, 0.75f, 1.0f));
    const TextureRef& ref = mesh.material.base_color_texture;
    if (textured && ref.valid()) {
      b.texture = ref.texture;
      b.sampler = ref.sampler;
      b.sampler.filter = filter;
      b.sampler.max_anisotropy = 1;
      b.uv.reserve(mesh.indices.size());
      for (uint32_t i : mesh.indices)
        b.uv.push_back(mesh.uvs.empty() ? glm::vec2(0.0f) : mesh.uvs[i]);
    }
    first_id += uint32_t(mesh.triangle_count());
    batches.push_back(std::move(b));
  }
  return batches;
}

// The 8-bit code catmull decoded to `linear` (texture.cpp: the IEC 61966-2-1
// curve in double, rounded once to float), and that decoder itself.
uint8_t encode_srgb_code(float linear) {
  const double l = std::clamp(double(linear), 0.0, 1.0);
  const double e = l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
  return uint8_t(std::lround(e * 255.0));
}
float decode_srgb_code(uint8_t code) {
  const double e = double(code) / 255.0;
  return float(e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
}
uint8_t encode_unorm_code(float v) {
  return uint8_t(std::lround(std::clamp(double(v), 0.0, 1.0) * 255.0));
}

// `texture` as 8-bit RGBA: level 0 only, or every level of catmull's chain
// (rounded to 8 bits; only level 0 is exact). *not_exact counts level-0
// channels whose code does not decode back to the texel bit for bit (0 for
// any texture made from 8-bit data).
GlTexture gl_texture(const Texture& texture, bool all_levels, size_t* not_exact) {
  GlTexture g;
  g.width = texture.width(0);
  g.height = texture.height(0);
  g.space = texture.color_space();
  const bool srgb = g.space == ColorSpace::kSrgb;
  const int levels = all_levels ? texture.levels() : 1;
  for (int l = 0; l < levels; ++l) {
    const int w = texture.width(l), h = texture.height(l);
    std::vector<uint8_t> bytes(size_t(w) * size_t(h) * 4);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const glm::vec4 v = texture.texel(l, x, y);
        uint8_t* p = &bytes[(size_t(y) * size_t(w) + size_t(x)) * 4];
        for (int k = 0; k < 4; ++k) {
          const bool curve = srgb && k < 3;  // alpha is always linear
          p[k] = curve ? encode_srgb_code(v[k]) : encode_unorm_code(v[k]);
          if (l > 0) continue;
          const float back = curve ? decode_srgb_code(p[k]) : float(p[k]) / 255.0f;
          if (back != v[k]) ++*not_exact;
        }
      }
    }
    g.levels.push_back(std::move(bytes));
  }
  return g;
}

// ---- comparison ------------------------------------------------------------------

struct DepthComparison {
  size_t pixels = 0;
  size_t covered_both = 0;
  size_t covered_catmull = 0;
  size_t covered_gl = 0;
  size_t coverage_differ = 0;
  size_t depth_within = 0;  // of covered_both: relative difference <= kDepthTolerance
  size_t same_id = 0;       // of covered_both
  size_t within_same_id = 0;
  double max_rel_depth = 0.0;
};

DepthComparison compare_depth(const Framebuffer& fb, const GlImage& gl) {
  DepthComparison c;
  c.pixels = fb.pixel_count();
  for (size_t p = 0; p < c.pixels; ++p) {
    const bool a = fb.id[p] != kNoTriangle, b = gl.id[p] != kNoTriangle;
    c.covered_catmull += a ? 1 : 0;
    c.covered_gl += b ? 1 : 0;
    if (a != b) ++c.coverage_differ;
    if (!(a && b)) continue;
    ++c.covered_both;
    const double dc = fb.depth[p], dg = gl.depth[p];
    const double rel = std::fabs(dc - dg) / dg;
    c.max_rel_depth = std::max(c.max_rel_depth, rel);
    const bool within = rel <= kDepthTolerance;
    c.depth_within += within ? 1 : 0;
    if (fb.id[p] == gl.id[p]) {
      ++c.same_id;
      c.within_same_id += within ? 1 : 0;
    }
  }
  return c;
}

struct ColorComparison {
  size_t covered = 0;  // in both
  double psnr_db = 0.0;
  int max_diff = 0;
  size_t over_8 = 0;  // pixels with a channel more than 8 codes apart
};

// PSNR of RGB over the pixels covered in both: 10 log10(255^2 / MSE),
// infinite when equal.
ColorComparison compare_color(const Framebuffer& fb, const GlImage& gl) {
  ColorComparison c;
  double sum2 = 0.0;
  for (size_t p = 0; p < fb.pixel_count(); ++p) {
    if (fb.id[p] == kNoTriangle || gl.id[p] == kNoTriangle) continue;
    ++c.covered;
    int worst = 0;
    for (int k = 0; k < 3; ++k) {
      const int d = int(fb.color[4 * p + size_t(k)]) - int(gl.color[4 * p + size_t(k)]);
      sum2 += double(d) * d;
      worst = std::max(worst, std::abs(d));
    }
    c.max_diff = std::max(c.max_diff, worst);
    c.over_8 += worst > 8 ? 1 : 0;
  }
  const double mse = c.covered > 0 ? sum2 / (3.0 * double(c.covered)) : 0.0;
  c.psnr_db =
      mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity();
  return c;
}

// ---- the fixture -----------------------------------------------------------------

class ModelPeerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<GlReference*> r = GlReference::shared_llvmpipe();
    if (!r) GTEST_SKIP() << r.error().message;
    gl_ = r.value();
    static bool printed = false;
    if (!printed) {
      std::printf("peer-model: reference renderer: %s\n", gl_->renderer().c_str());
      printed = true;
    }
  }

  // Depth and coverage of one model, every camera, both resolutions.
  void run_depth_model(const std::string& model, const std::string& path) {
    Scene scene;
    load(path, &scene);
    if (HasFatalFailure()) return;
    std::printf("peer-model: %s: %zu triangles, %zu meshes\n", model.c_str(),
                scene.triangle_count(), scene.meshes.size());
    for (const Resolution& r : kResolutions) {
      for (const NamedCamera& cam : model_cameras(scene.bounds(), r)) {
        run_depth_case(model + "/" + size_name(r) + "/" + cam.name, scene, cam.camera, r);
        if (HasFatalFailure()) return;
      }
    }
  }

  void run_depth_case(const std::string& name, const Scene& scene, const Camera& camera,
                      const Resolution& r) {
    const glm::mat4 clip = clip_matrix(camera, r.width, r.height, DepthMode::kStandard);
    Result<GlImage> gl =
        gl_->render(r.width, r.height, make_batches(scene, clip, false, TextureFilter::kTrilinear));
    ASSERT_TRUE(gl.ok()) << name << ": " << gl.error().message;

    RenderOptions options;
    options.width = r.width;
    options.height = r.height;
    options.depth_mode = DepthMode::kStandard;  // GL's LESS test on the same window depths
    options.shading = Shading::kUnlit;
    options.aovs = kAovDepth | kAovId;
    options.cull_single_sided = false;  // GL draws every face: compare the same triangles
    Framebuffer fb;
    Result<RenderStats> stats = renderer_.render(scene, camera, options, fb);
    ASSERT_TRUE(stats.ok()) << name << ": " << stats.error().message;

    const DepthComparison c = compare_depth(fb, gl.value());
    const double within =
        c.covered_both > 0 ? double(c.depth_within) / double(c.covered_both) : 0.0;
    std::printf(
        "peer-model: case=%s pixels=%zu covered=%zu coverage_differ=%zu depth_within_1e-4=%.3f%% "
        "max_rel_depth=%.3g covered_catmull=%zu covered_llvmpipe=%zu same_id=%zu "
        "depth_over_same_id=%zu clipped=%llu\n",
        name.c_str(), c.pixels, c.covered_both, c.coverage_differ, 100.0 * within, c.max_rel_depth,
        c.covered_catmull, c.covered_gl, c.same_id, c.same_id - c.within_same_id,
        static_cast<unsigned long long>(stats.value().triangles_clipped));
    EXPECT_GT(c.covered_both, 1000u) << name << ": the case draws almost nothing";
    EXPECT_GE(within, kMinDepthWithin)
        << name << ": eye depth within " << kDepthTolerance << " relative on " << c.depth_within
        << " of " << c.covered_both << " pixels";
    EXPECT_LE(double(c.coverage_differ), kMaxCoverageDiffer * double(c.pixels))
        << name << ": coverage differs on " << c.coverage_differ << " pixels";
  }

  // Unlit textured colour of one scene and camera at both resolutions.
  void run_texture_case(const std::string& scene_name, const Scene& scene,
                        const Camera& fixed_camera, bool reframe) {
    for (const Mesh& mesh : scene.meshes) {
      ASSERT_TRUE(mesh.colors.empty())
          << scene_name << ": vertex colours are not drawn by the reference";
      ASSERT_NE(mesh.material.alpha_mode, AlphaMode::kMask)
          << scene_name << ": alpha mask not drawn by the reference";
    }
    size_t not_exact = 0;
    std::vector<GlTexture> level0, catmull_levels;
    for (const std::shared_ptr<const Texture>& t : scene.textures) {
      level0.push_back(gl_texture(*t, false, &not_exact));
      catmull_levels.push_back(gl_texture(*t, true, &not_exact));
    }
    EXPECT_EQ(not_exact, 0u) << scene_name << ": texel values that are not 8-bit codes decoded";

    for (const Resolution& r : kResolutions) {
      // Model cameras are aspect-dependent: reframed per resolution.
      const Camera camera = reframe ? textured_model_camera(scene, r) : fixed_camera;
      const glm::mat4 clip = clip_matrix(camera, r.width, r.height, DepthMode::kStandard);
      const std::string name = scene_name + "/" + size_name(r);

      auto gl_render = [&](TextureFilter filter, const std::vector<GlTexture>& textures) {
        return gl_->render(r.width, r.height, make_batches(scene, clip, true, filter), textures,
                           true);
      };
      auto catmull_render = [&](TextureFilter filter, Framebuffer& fb) {
        RenderOptions options;
        options.width = r.width;
        options.height = r.height;
        options.depth_mode = DepthMode::kStandard;
        options.shading = Shading::kUnlit;
        options.texture_filter = filter;
        options.aovs = kAovId;
        options.cull_single_sided = false;
        return renderer_.render(scene, camera, options, fb);
      };

      Framebuffer trilinear, bilinear;
      Result<RenderStats> s1 = catmull_render(TextureFilter::kTrilinear, trilinear);
      ASSERT_TRUE(s1.ok()) << name << ": " << s1.error().message;
      Result<RenderStats> s2 = catmull_render(TextureFilter::kBilinear, bilinear);
      ASSERT_TRUE(s2.ok()) << name << ": " << s2.error().message;
      Result<GlImage> gl_trilinear = gl_render(TextureFilter::kTrilinear, level0);
      ASSERT_TRUE(gl_trilinear.ok()) << name << ": " << gl_trilinear.error().message;
      Result<GlImage> gl_bilinear = gl_render(TextureFilter::kBilinear, level0);
      ASSERT_TRUE(gl_bilinear.ok()) << name << ": " << gl_bilinear.error().message;
      Result<GlImage> gl_catmull_mips = gl_render(TextureFilter::kTrilinear, catmull_levels);
      ASSERT_TRUE(gl_catmull_mips.ok()) << name << ": " << gl_catmull_mips.error().message;

      const ColorComparison c = compare_color(trilinear, gl_trilinear.value());
      const ColorComparison lin = compare_color(bilinear, gl_bilinear.value());
      const ColorComparison mips = compare_color(trilinear, gl_catmull_mips.value());
      std::printf(
          "peer-texture: case=%s psnr_db=%.2f covered=%zu max_diff=%d over_8=%zu "
          "psnr_linear_db=%.2f linear_max_diff=%d psnr_catmull_mips_db=%.2f "
          "catmull_mips_max_diff=%d catmull_mips_over_8=%zu\n",
          name.c_str(), c.psnr_db, c.covered, c.max_diff, c.over_8, lin.psnr_db, lin.max_diff,
          mips.psnr_db, mips.max_diff, mips.over_8);
      EXPECT_GT(c.covered, 1000u) << name << ": the case draws almost nothing";
      EXPECT_GE(c.psnr_db, kMinPsnrDb) << name << ": catmull trilinear vs GL_LINEAR_MIPMAP_LINEAR";
      EXPECT_GE(mips.psnr_db, kMinPsnrDb)
          << name << ": catmull trilinear vs GL_LINEAR_MIPMAP_LINEAR on "
          << "catmull's own mip levels";
    }
  }

  // A framing camera turned to show three sides of a model.
  static Camera textured_model_camera(const Scene& scene, const Resolution& r) {
    const Camera frame = frame_bounds(scene.bounds(), float(r.width) / float(r.height));
    return camera_elevation(camera_azimuth(frame, 35.0f), 25.0f);
  }

  GlReference* gl_ = nullptr;
  Renderer renderer_;
};

// ---- part 1: depth and coverage ----------------------------------------------------

// 121,496 triangles, many of them sub-pixel at these sizes.
TEST_F(ModelPeerTest, DepthAndCoverageEngine) {
  run_depth_model("engine", "glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
}

TEST_F(ModelPeerTest, DepthAndCoverageMorphCube) {
  run_depth_model("morph_cube",
                  "glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf");
}

TEST_F(ModelPeerTest, DepthAndCoverageSpiderObj) {
  run_depth_model("spider_obj", "OBJ/spider.obj");
}

TEST_F(ModelPeerTest, DepthAndCoverageWusonStl) { run_depth_model("wuson_stl", "STL/Wuson.stl"); }

// ---- part 2: textured unlit against GL_LINEAR_MIPMAP_LINEAR -----------------------

TEST_F(ModelPeerTest, TexturedBox) {
  Scene scene;
  load("glTF2/BoxTextured-glTF/BoxTextured.gltf", &scene);
  if (HasFatalFailure()) return;
  ASSERT_FALSE(scene.textures.empty());
  run_texture_case("box_textured", scene, Camera{}, true);
}

TEST_F(ModelPeerTest, TexturedSpiderObj) {
  Scene scene;
  load("OBJ/spider.obj", &scene);
  if (HasFatalFailure()) return;
  ASSERT_FALSE(scene.textures.empty());
  run_texture_case("spider_textured", scene, Camera{}, true);
}

TEST_F(ModelPeerTest, TexturedGrazingPlaneRepeat) {
  run_texture_case("plane_repeat", make_grazing_plane(Wrap::kRepeat), grazing_camera(), false);
}

TEST_F(ModelPeerTest, TexturedGrazingPlaneMirroredRepeat) {
  run_texture_case("plane_mirrored", make_grazing_plane(Wrap::kMirroredRepeat), grazing_camera(),
                   false);
}

}  // namespace
}  // namespace catmull
