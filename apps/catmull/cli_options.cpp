#include "cli_options.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <CLI/CLI.hpp>

#include "catmull/simd.h"
#include "views.h"

namespace catmull::cli {

namespace {

// "X,Y,Z" (or with `min`..`max` components) into floats; throws
// CLI::ValidationError with the flag's name on anything else.
std::vector<float> parse_list(const std::string& flag, const std::string& text, size_t min_n,
                              size_t max_n) {
  std::vector<float> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      const float f = std::stof(item, &used);
      if (used != item.size() || !std::isfinite(f)) throw std::invalid_argument(item);
      v.push_back(f);
    } catch (const std::exception&) {
      throw CLI::ValidationError(flag, "'" + text + "' is not a list of finite numbers");
    }
  }
  if (v.size() < min_n || v.size() > max_n)
    throw CLI::ValidationError(flag, "'" + text + "' needs " + std::to_string(min_n) +
                                         (min_n == max_n ? "" : " to " + std::to_string(max_n)) +
                                         " comma-separated numbers");
  return v;
}

glm::vec3 parse_vec3(const std::string& flag, const std::string& text) {
  const auto v = parse_list(flag, text, 3, 3);
  return glm::vec3(v[0], v[1], v[2]);
}

// `path` ends in `ext` (".npy"), in any case.
bool has_extension(const std::string& path, const std::string& ext) {
  if (path.size() < ext.size()) return false;
  for (size_t i = 0; i < ext.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(path[path.size() - ext.size() + i])) != ext[i]) return false;
  }
  return true;
}

// `name` (any case) as catmull::simd_targets() spells it, or "best"; throws
// CLI::ValidationError naming the valid targets for anything else.
std::string canonical_simd_target(const std::string& name) {
  auto lower = [](std::string t) {
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return t;
  };
  const std::string wanted = lower(name);
  if (wanted == "best") return "best";
  const std::vector<std::string> targets = simd_targets();
  std::string valid;
  for (const std::string& t : targets) {
    if (lower(t) == wanted) return t;
    valid += t + ", ";
  }
  throw CLI::ValidationError("--simd", "unknown SIMD target '" + name + "' (valid: " + valid + "best)");
}

template <class E>
CLI::Option* add_enum(CLI::App& app, const std::string& name, E& target,
                      const std::map<std::string, E>& names, const std::string& help) {
  return app.add_option(name, target, help)->transform(CLI::CheckedTransformer(names, CLI::ignore_case));
}

}  // namespace

int parse_command_line(int argc, char** argv, RenderCommand& out) {
  CLI::App app{"catmull: a CPU triangle rasterizer that renders 3D models to images", "catmull"};
  app.require_subcommand(1);
  CLI::App* render = app.add_subcommand("render", "render a model (or the built-in scene) to PNG");
  CLI::App* info = app.add_subcommand(
      "info", "print the SIMD targets this CPU supports, best first, one per line (the names --simd takes)");
  RenderOptions& o = out.options;

  std::string resolution, position, focal, up, background, near_text, far_text;
  std::string intrinsics, extrinsics;
  Projection projection = Projection::kPerspective;
  std::vector<std::string> aov_specs;
  std::optional<DepthFunc> depth_func;
  bool no_depth_write = false;
  render->add_option("model", out.model, "model file (.ply); none: the built-in scene");
  CLI::Option* output_opt = render->add_option(
      "-o,--output", out.output,
      "output PNG (default render.png; with --views or --turntable a pattern, default render_%04d.png)");
  render->add_option("--resolution", resolution, "W,H in pixels (default 1280,720)");
  CLI::Option* position_opt = render->add_option("--camera-position", position, "X,Y,Z");
  CLI::Option* focal_opt = render->add_option("--camera-focal-point", focal, "X,Y,Z");
  CLI::Option* up_opt = render->add_option("--camera-view-up", up, "X,Y,Z");
  CLI::Option* angle_opt =
      render->add_option("--camera-view-angle", out.camera_view_angle, "vertical field of view, degrees");
  render->add_option("--camera-intrinsics", intrinsics,
                     "fx,fy,cx,cy: OpenCV pinhole intrinsics in pixels (pixel centres at integers)")
      ->excludes(angle_opt);
  CLI::Option* extrinsics_opt =
      render->add_option("--camera-extrinsics", extrinsics,
                         "r00,r01,r02,t0,r10,r11,r12,t1,r20,r21,r22,t2: world-to-camera [R|t], "
                         "row-major, OpenCV axes (x right, y down, z forward)")
          ->excludes(position_opt)
          ->excludes(focal_opt)
          ->excludes(up_opt);
  CLI::Option* projection_opt = add_enum(*render, "--projection", projection,
           {{"perspective", Projection::kPerspective}, {"ortho", Projection::kOrthographic},
            {"orthographic", Projection::kOrthographic}},
           "perspective (default) or ortho");
  render->add_option("--ortho-height", out.ortho_height,
                     "orthographic view height in world units (default: the perspective view's at the focal point)");
  render->add_option("--camera-azimuth-angle", out.camera_azimuth,
                     "degrees about the view up through the focal point, after framing (f3d)");
  render->add_option("--camera-elevation-angle", out.camera_elevation,
                     "degrees about the camera's right axis through the focal point, after the azimuth (f3d)");
  render->add_option("--camera-index", out.camera_index, "use the model's N-th camera (glTF)")
      ->check(CLI::NonNegativeNumber)
      ->excludes(position_opt)
      ->excludes(focal_opt)
      ->excludes(up_opt)
      ->excludes(extrinsics_opt);
  render->add_option("--camera-out", out.camera_out, "write the camera used as JSON (docs/cameras.md)");
  render->add_option("--near", near_text, "near plane distance (> 0)");
  render->add_option("--far", far_text, "far plane distance, or inf");
  render->add_flag("--ndc", o.ndc, "positions are clip coordinates with w = 1 (no camera)");
  add_enum(*render, "--raster", o.rasterizer,
           {{"edge", Rasterizer::kEdge}, {"scanline", Rasterizer::kScanline}},
           "edge (default) or scanline");
  add_enum(*render, "--path", o.path,
           {{"fast", RenderPath::kFast}, {"reference", RenderPath::kReference}},
           "fast (default: tiled, SIMD, threaded; needs --raster edge) or reference (scalar); the "
           "image is the same");
  render->add_option("--simd", out.simd,
                     "SIMD target of the fast path's kernels: best (default) or one of 'catmull info' "
                     "(e.g. AVX2, SSE4, SCALAR); the image is the same");
  render->add_flag("--stats", out.stats,
                   "print the render's counters, the path and the SIMD target used (one line per view); "
                   "counting every covered sample costs a little time");
  add_enum(*render, "--depth", o.depth_mode,
           {{"reversed", DepthMode::kReversed}, {"standard", DepthMode::kStandard}},
           "reversed (default) or standard");
  render->add_option("--depth-func", depth_func, "never|less|lequal|equal|greater|gequal|always")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, DepthFunc>{{"never", DepthFunc::kNever}, {"less", DepthFunc::kLess},
                                           {"lequal", DepthFunc::kLEqual}, {"equal", DepthFunc::kEqual},
                                           {"greater", DepthFunc::kGreater}, {"gequal", DepthFunc::kGEqual},
                                           {"always", DepthFunc::kAlways}},
          CLI::ignore_case));
  render->add_flag("--no-depth-write", no_depth_write, "test depth but do not write it");
  add_enum(*render, "--interp", o.interpolation,
           {{"perspective", Interpolation::kPerspective}, {"affine", Interpolation::kAffine}},
           "perspective (default) or affine");
  auto* shading_option = add_enum(*render, "--shading", o.shading,
           {{"unlit", Shading::kUnlit}, {"flat", Shading::kFlat}, {"gouraud", Shading::kGouraud},
            {"phong", Shading::kPhong}, {"blinn", Shading::kBlinn}, {"normal", Shading::kNormal},
            {"depth", Shading::kDepth}, {"pbr", Shading::kPbr},
            {"none", Shading::kNone}},
           "unlit|flat|gouraud|phong|blinn|normal|depth|pbr|none (default: pbr for models "
           "with materials, else blinn; none: depth and AOVs only, no colour)");
  std::vector<std::string> light_specs;
  bool no_background = false;
  std::optional<TextureFilter> filter;
  render->add_option("--light", light_specs,
                     "X,Y,Z[,R,G,B[,I]]: a directional light for pbr, towards the light in camera "
                     "space (x right, y up, z to the viewer); repeatable; default a headlight and a "
                     "key light");
  render->add_option("--filter", filter, "texture filter for every material: nearest|bilinear|trilinear")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, TextureFilter>{{"nearest", TextureFilter::kNearest},
                                               {"bilinear", TextureFilter::kBilinear},
                                               {"trilinear", TextureFilter::kTrilinear}},
          CLI::ignore_case));
  render->add_option("--aniso", o.anisotropy, "anisotropic filtering, up to N probes (1..16)")
      ->check(CLI::Range(1, 16));
  render->add_flag("--no-background", no_background,
                   "transparent background: alpha exactly 0 where nothing was drawn");
  render->add_flag("--strict", out.strict, "treat every import warning as an error");
  auto* cull_option = add_enum(*render, "--cull", o.cull,
           {{"none", CullMode::kNone}, {"back", CullMode::kBack}, {"front", CullMode::kFront}},
           "none (default; single-sided glTF materials still cull back faces), back or front; given, it applies to every mesh");
  render->add_option("--background", background, "R,G,B[,A], linear 0..1 (default 0.05,0.05,0.05,1)");
  render->add_option("--msaa", o.msaa,
                     "multisample anti-aliasing: 1, 2, 4, 8 or 16 samples per pixel (coverage and "
                     "depth per sample, shading once per pixel per triangle)")
      ->check(CLI::IsMember({1, 2, 4, 8, 16}));
  render->add_option("--ssaa", o.ssaa,
                     "supersampling: 1, 2, 4, 8 or 16 samples per pixel, every sample shaded (the "
                     "quality reference)")
      ->check(CLI::IsMember({1, 2, 4, 8, 16}));
  add_enum(*render, "--transparency", o.transparency,
           {{"oit", Transparency::kOit}, {"sorted", Transparency::kSorted}, {"unsorted", Transparency::kUnsorted}},
           "how BLEND materials composite: oit (default: per-pixel fragment lists sorted by depth), "
           "sorted (meshes back to front) or unsorted (submission order)");
  std::optional<BlendMode> blend;
  render->add_option("--blend", blend,
                     "make every mesh transparent with this blend equation: alpha|additive|premultiplied")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, BlendMode>{{"alpha", BlendMode::kAlpha},
                                           {"additive", BlendMode::kAdditive},
                                           {"premultiplied", BlendMode::kPremultiplied}},
          CLI::ignore_case));
  render->add_option("--threads", o.threads, "worker threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  render->add_option("--aov", aov_specs,
                     "NAME=FILE.npy or NAME=FILE.exr, NAME one of depth|id|bary|normal|overdraw");
  CLI::Option* frames_opt =
      render->add_option("--frames", out.frames, "render N timed frames after a warm-up, print timings")
          ->check(CLI::Range(1, 100000));
  CLI::Option* views_opt =
      render->add_option("--views", out.views_file,
                         "render one view per line of FILE (JSON objects: docs in README); outputs are "
                         "patterns such as out_%04d.png")
          ->excludes(frames_opt);
  render->add_option("--turntable", out.turntable,
                     "render N views turning about the view up, azimuth 360*i/N degrees; outputs are "
                     "patterns such as out_%04d.png")
      ->check(CLI::Range(1, 100000))
      ->excludes(frames_opt)
      ->excludes(views_opt);

  try {
    app.parse(argc, argv);
    if (app.got_subcommand(info)) {
      out.info = true;
      return 0;
    }
    out.simd = canonical_simd_target(out.simd);
    // The printed counters are exact: every covered sample, hidden or not.
    o.count_hidden_fragments = out.stats;
    if (!resolution.empty()) {
      const auto v = parse_list("--resolution", resolution, 2, 2);
      if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
        throw CLI::ValidationError("--resolution", "'" + resolution + "' must be whole pixels");
      if (v[0] < 1 || v[1] < 1)
        throw CLI::ValidationError("--resolution", "'" + resolution + "' must be positive");
      if (v[0] > 1e9f || v[1] > 1e9f)
        throw CLI::ValidationError("--resolution", "'" + resolution + "' is too large");
      o.width = int(v[0]);
      o.height = int(v[1]);
    }
    if (!position.empty()) out.camera_position = parse_vec3("--camera-position", position);
    if (!focal.empty()) out.camera_focal_point = parse_vec3("--camera-focal-point", focal);
    if (!up.empty()) out.camera_view_up = parse_vec3("--camera-view-up", up);
    if (projection_opt->count() > 0) out.projection = projection;
    if (!intrinsics.empty()) {
      const auto v = parse_list("--camera-intrinsics", intrinsics, 4, 4);
      if (!(v[0] > 0.0f) || !(v[1] > 0.0f))
        throw CLI::ValidationError("--camera-intrinsics", "'" + intrinsics + "': fx and fy must be > 0");
      out.camera_intrinsics = glm::vec4(v[0], v[1], v[2], v[3]);
    }
    if (!extrinsics.empty()) {
      const auto v = parse_list("--camera-extrinsics", extrinsics, 12, 12);
      std::array<float, 12> m;
      std::copy(v.begin(), v.end(), m.begin());
      out.camera_extrinsics = pose_from_row_major(m);
    }
    if (out.projection == Projection::kOrthographic && out.camera_intrinsics)
      throw CLI::ValidationError("--camera-intrinsics", "pinhole intrinsics need a perspective projection");
    if (out.ortho_height && !(*out.ortho_height > 0.0f && std::isfinite(*out.ortho_height)))
      throw CLI::ValidationError("--ortho-height", "must be > 0");
    if (out.ortho_height && out.projection == Projection::kPerspective)
      throw CLI::ValidationError("--ortho-height", "needs --projection ortho");
    for (const auto& [flag, angle] : {std::pair{"--camera-azimuth-angle", out.camera_azimuth},
                                      std::pair{"--camera-elevation-angle", out.camera_elevation}}) {
      if (angle && !std::isfinite(*angle)) throw CLI::ValidationError(flag, "must be finite");
    }
    if (!near_text.empty()) out.near = parse_list("--near", near_text, 1, 1)[0];
    if (!far_text.empty()) {
      if (far_text == "inf" || far_text == "infinity") {
        out.far = INFINITY;
      } else {
        out.far = parse_list("--far", far_text, 1, 1)[0];
      }
    }
    if (!background.empty()) {
      const auto v = parse_list("--background", background, 3, 4);
      o.background = glm::vec4(v[0], v[1], v[2], v.size() > 3 ? v[3] : 1.0f);
    }
    if (no_background) {
      if (!background.empty())
        throw CLI::ValidationError("--no-background", "cannot be combined with --background");
      o.background = glm::vec4(0.0f);
    }
    if (!light_specs.empty()) {
      o.lights.clear();
      for (const std::string& spec : light_specs) {
        const auto v = parse_list("--light", spec, 3, 7);
        if (v.size() != 3 && v.size() != 6 && v.size() != 7)
          throw CLI::ValidationError("--light", "'" + spec + "' needs X,Y,Z[,R,G,B[,I]]");
        Light light;
        light.direction = glm::vec3(v[0], v[1], v[2]);
        if (glm::length(light.direction) == 0.0f)
          throw CLI::ValidationError("--light", "'" + spec + "' has a zero direction");
        if (v.size() >= 6) light.color = glm::vec3(v[3], v[4], v[5]);
        if (v.size() == 7) light.intensity = v[6];
        o.lights.push_back(light);
      }
      if (o.lights.size() > 8) throw CLI::ValidationError("--light", "at most 8 lights");
    }
    if (filter) o.texture_filter = filter;
    if (blend) o.blend = blend;
    if (o.msaa > 1 && o.ssaa > 1)
      throw CLI::ValidationError("--ssaa", "--msaa and --ssaa cannot both be above 1");
    out.shading_given = shading_option->count() > 0;
    // An explicit --cull is the whole rule, also for single-sided glTF materials.
    if (cull_option->count() > 0) o.cull_single_sided = false;
    if (depth_func) o.depth_func = depth_func;
    o.depth_write = !no_depth_write;
    const std::map<std::string, Aov> aov_names = {{"depth", kAovDepth}, {"id", kAovId},
                                                  {"bary", kAovBary}, {"normal", kAovNormal},
                                                  {"overdraw", kAovOverdraw}};
    for (const std::string& spec : aov_specs) {
      const size_t eq = spec.find('=');
      if (eq == std::string::npos || eq + 1 == spec.size())
        throw CLI::ValidationError("--aov", "'" + spec + "' must be NAME=FILE.npy or NAME=FILE.exr");
      const auto it = aov_names.find(spec.substr(0, eq));
      if (it == aov_names.end())
        throw CLI::ValidationError("--aov", "unknown AOV '" + spec.substr(0, eq) +
                                                "' (depth, id, bary, normal, overdraw)");
      const std::string path = spec.substr(eq + 1);
      if (!has_extension(path, ".npy") && !has_extension(path, ".exr"))
        throw CLI::ValidationError("--aov", "'" + path + "': AOV files end in .npy or .exr");
      out.aovs.push_back({it->second, path});
      o.aovs |= it->second;
    }
    if (out.multi_view()) {
      const char* flag = out.turntable > 0 ? "--turntable" : "--views";
      if (o.ndc) throw CLI::ValidationError(flag, "needs a camera (not --ndc)");
      if (output_opt->count() == 0) out.output = "render_%04d.png";
      auto check = [&](const std::string& option, const std::string& pattern) {
        if (auto p = parse_frame_pattern(pattern); !p)
          throw CLI::ValidationError(option, p.error().message + " (with " + flag + ")");
      };
      check("--output", out.output);
      for (const AovRequest& a : out.aovs) check("--aov", a.path);
      if (!out.camera_out.empty()) check("--camera-out", out.camera_out);
    }
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return -1;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return -1;
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::fprintf(stderr, "catmull: error: %s\n", msg.c_str());
    std::fprintf(stderr, "run 'catmull render --help' for the options\n");
    return 2;
  }
  return 0;
}

}  // namespace catmull::cli
