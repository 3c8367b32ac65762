// catmull: the command-line renderer. A plain user of the public API.
//   catmull render [MODEL] [--output FILE.png] [...]   (catmull render --help)
//   catmull render [MODEL] --views FILE | --turntable N --output out_%04d.png
//   catmull info    (the SIMD targets --simd takes, best first, one per line)
// Exit codes: 0 done, 1 bad input (a model, a camera that cannot be used,
// an output that cannot be written), 2 bad usage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <unistd.h>

#include "catmull/catmull.h"
#include "catmull/io/model.h"
#include "catmull/io/ply.h"
#include "catmull/simd.h"
#include "cli_options.h"
#include "views.h"

namespace {

int fail(int code, const std::string& message) {
  std::fprintf(stderr, "catmull: error: %s\n", message.c_str());
  return code;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  std::string tail = s.substr(s.size() - suffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(), [](unsigned char c) { return std::tolower(c); });
  return tail == suffix;
}

// The built-in scene, a .ply through catmull's own reader, anything else
// through the importer. Import warnings are printed here, one line each.
catmull::Result<catmull::Scene> load_scene(const std::string& model, bool strict) {
  if (model.empty()) return catmull::make_builtin_scene();
  if (ends_with(model, ".ply")) {
    auto mesh = catmull::io::read_ply(model);
    if (!mesh) return mesh.error();
    catmull::Scene scene;
    scene.meshes.push_back(std::move(mesh).value());
    return scene;
  }
  catmull::io::ImportOptions options;
  options.strict = strict;
  auto imported = catmull::io::load_model(model, options);
  if (!imported) return imported.error();
  for (const std::string& w : imported.value().warnings)
    std::fprintf(stderr, "catmull: warning: %s\n", w.c_str());
  return std::move(imported.value().scene);
}

// "Models that carry materials" get PBR by default: a glTF material, a
// texture, or a colour from a material file.
bool has_materials(const catmull::Scene& scene) {
  for (const catmull::Mesh& m : scene.meshes) {
    if (m.material.pbr || m.material.has_textures() || m.material.base_color) return true;
  }
  return false;
}

// Any flag that shapes the camera (a camera the user got wrong is a usage
// error; one that came with the model is bad input).
bool user_camera(const catmull::cli::RenderCommand& cmd) {
  return cmd.camera_position || cmd.camera_focal_point || cmd.camera_view_up || cmd.camera_view_angle ||
         cmd.near || cmd.far || cmd.camera_intrinsics || cmd.camera_extrinsics || cmd.projection ||
         cmd.ortho_height || cmd.camera_azimuth || cmd.camera_elevation;
}

// The camera of the command: a model's camera (--camera-index), else the
// scene's own camera when no pose is given, else auto-framing; then the
// pose, lens and projection flags; then azimuth and elevation (f3d's order);
// then near and far.
catmull::Result<catmull::Camera> choose_camera(const catmull::cli::RenderCommand& cmd,
                                               const catmull::Scene& scene) {
  const int width = cmd.options.width, height = cmd.options.height;
  const float aspect = float(width) / float(height);
  const bool any_pose =
      cmd.camera_position || cmd.camera_focal_point || cmd.camera_view_up || cmd.camera_extrinsics;
  const catmull::Bounds bounds = scene.bounds();
  catmull::Camera camera;
  if (cmd.camera_index) {
    const size_t n = scene.cameras.size();
    if (size_t(*cmd.camera_index) >= n)
      return catmull::make_error("--camera-index " + std::to_string(*cmd.camera_index) +
                                 " is out of range: the scene has " + std::to_string(n) +
                                 (n == 1 ? " camera" : " cameras"));
    camera = scene.cameras[size_t(*cmd.camera_index)];
  } else if (scene.camera && !any_pose) {
    camera = *scene.camera;
  } else if (cmd.camera_intrinsics) {
    // Frame with the narrowest half-angle from the principal point to an
    // image edge, so that the bounding sphere fits whatever the lens.
    const glm::vec4 k = *cmd.camera_intrinsics;
    const float half = std::min({std::atan((k.z + 0.5f) / k.x), std::atan((float(width) - k.z - 0.5f) / k.x),
                                 std::atan((k.w + 0.5f) / k.y), std::atan((float(height) - k.w - 0.5f) / k.y)});
    const float angle = half > 0.0f ? glm::degrees(2.0f * half) : 30.0f;
    camera = catmull::frame_bounds(bounds, 1.0f, angle);
  } else {
    camera = catmull::frame_bounds(bounds, aspect, cmd.camera_view_angle.value_or(30.0f));
  }
  const bool was_ortho = camera.projection == catmull::Projection::kOrthographic;
  if (cmd.camera_extrinsics) catmull::set_opencv_pose(camera, *cmd.camera_extrinsics);
  if (cmd.camera_position) camera.position = *cmd.camera_position;
  if (cmd.camera_focal_point) camera.focal_point = *cmd.camera_focal_point;
  if (cmd.camera_view_up) camera.view_up = *cmd.camera_view_up;
  if (cmd.camera_view_angle) camera.view_angle_deg = *cmd.camera_view_angle;
  if (cmd.camera_intrinsics) camera.intrinsics = *cmd.camera_intrinsics;
  if (cmd.projection) camera.projection = *cmd.projection;
  if (camera.projection == catmull::Projection::kOrthographic) {
    if (cmd.ortho_height) {
      camera.ortho_height = *cmd.ortho_height;
    } else if (!was_ortho) {
      // The perspective view's height at the focal point (for OpenCV
      // extrinsics, whose focal point is one unit ahead: at the bounds'
      // centre), so that switching projection keeps the framing.
      const glm::vec3 ahead = camera.focal_point - camera.position;
      float d = glm::length(ahead);
      if (cmd.camera_extrinsics && !bounds.empty)
        d = std::max(glm::dot(bounds.center() - camera.position, ahead / d), 1e-6f);
      camera.ortho_height = 2.0f * d * std::tan(glm::radians(camera.view_angle_deg) * 0.5f);
    }
  }
  if (cmd.camera_azimuth) camera = catmull::camera_azimuth(camera, *cmd.camera_azimuth);
  if (cmd.camera_elevation) camera = catmull::camera_elevation(camera, *cmd.camera_elevation);
  if (any_pose && !cmd.near && !cmd.far) {
    // Near and far enclosing the bounds as seen from the given position
    // (none when it is the focal point: validate says so, not a NaN near).
    if (!bounds.empty && camera.position != camera.focal_point) {
      const glm::vec3 dir = glm::normalize(camera.focal_point - camera.position);
      const float d = glm::dot(bounds.center() - camera.position, dir);
      const float r = std::max(bounds.radius(), 1e-6f);
      camera.far = std::max(d + 2.0f * r, 1e-3f);
      camera.near = std::max(d - r, camera.far * 1e-5f);
    }
  }
  if (cmd.near) camera.near = *cmd.near;
  if (cmd.far) camera.far = *cmd.far;
  return camera;
}

// The command for one line of a views file: the line's fields replace the
// flags of the same meaning, and the ones they cannot go with (a pose
// replaces the other kind of pose, intrinsics replace the view angle).
catmull::cli::RenderCommand apply_view(const catmull::cli::RenderCommand& base,
                                       const catmull::cli::ViewSpec& view) {
  catmull::cli::RenderCommand c = base;
  if (view.extrinsics) {
    c.camera_extrinsics = view.extrinsics;
    c.camera_position.reset();
    c.camera_focal_point.reset();
    c.camera_view_up.reset();
  }
  if (view.position || view.focal_point || view.view_up) c.camera_extrinsics.reset();
  if (view.position) c.camera_position = view.position;
  if (view.focal_point) c.camera_focal_point = view.focal_point;
  if (view.view_up) c.camera_view_up = view.view_up;
  if (view.view_angle) {
    c.camera_view_angle = view.view_angle;
    c.camera_intrinsics.reset();
  }
  if (view.intrinsics) {
    c.camera_intrinsics = view.intrinsics;
    c.camera_view_angle.reset();
  }
  if (view.azimuth) c.camera_azimuth = view.azimuth;
  if (view.elevation) c.camera_elevation = view.elevation;
  if (view.near) c.near = view.near;
  if (view.far) c.far = view.far;
  return c;
}

// An AOV array as .exr or .npy, by the path's extension (cli_options allows
// only those two).
template <class T>
catmull::Result<void> write_array(const std::string& path, int width, int height, int channels,
                                  const T* data) {
  if (ends_with(path, ".exr")) return catmull::write_exr(path, width, height, channels, data);
  return catmull::write_npy(path, width, height, channels, data);
}

// Every output of one view: the colour PNG, the AOVs, the camera sidecar.
// `name` turns an output path of the command into this view's file name.
template <class Name>
catmull::Result<void> write_outputs(const catmull::cli::RenderCommand& cmd, const catmull::Framebuffer& fb,
                                    const catmull::Camera& camera, const Name& name) {
  if (auto w = catmull::write_png(name(cmd.output), fb); !w) return w;
  const int W = fb.width, H = fb.height;
  for (const auto& a : cmd.aovs) {
    catmull::Result<void> w;
    const std::string path = name(a.path);
    switch (a.aov) {
      case catmull::kAovDepth: w = write_array(path, W, H, 1, fb.depth.data()); break;
      case catmull::kAovId: w = write_array(path, W, H, 1, fb.id.data()); break;
      case catmull::kAovBary: w = write_array(path, W, H, 2, fb.bary.data()); break;
      case catmull::kAovNormal: w = write_array(path, W, H, 3, fb.normal.data()); break;
      case catmull::kAovOverdraw: w = write_array(path, W, H, 1, fb.overdraw.data()); break;
      default: break;
    }
    if (!w) return w;
  }
  if (!cmd.camera_out.empty()) {
    const std::string json = catmull::camera_json(camera, W, H, cmd.options.depth_mode);
    const std::vector<uint8_t> bytes(json.begin(), json.end());
    if (auto w = catmull::write_file_atomic(name(cmd.camera_out), bytes); !w) return w;
  }
  return {};
}

// The path that renders: kFast needs the edge rasterizer (options.h).
const char* path_name(const catmull::RenderOptions& o) {
  return o.path == catmull::RenderPath::kFast && o.rasterizer == catmull::Rasterizer::kEdge ? "fast"
                                                                                            : "reference";
}

// --stats: "catmull: stats path=P simd=T triangles_in=... fragments_shaded=N samples=S
// shader_invocations=I oit_fragments=F oit_overflow=0|1 hiz_tiles_rejected=H
// hiz_blocks_rejected=B setups_on_demand=D shading_skipped=K", after `prefix` ("" or "view=I ").
void print_stats(const std::string& prefix, const catmull::RenderOptions& o, const catmull::RenderStats& s) {
  std::printf(
      "catmull: stats %spath=%s simd=%s triangles_in=%llu triangles_nonfinite=%llu "
      "triangles_clipped=%llu triangles_culled=%llu triangles_degenerate=%llu triangles_empty=%llu "
      "triangles_rasterized=%llu fragments=%llu fragments_shaded=%llu samples=%d "
      "shader_invocations=%llu oit_fragments=%llu oit_overflow=%d hiz_tiles_rejected=%llu "
      "hiz_blocks_rejected=%llu setups_on_demand=%llu shading_skipped=%llu\n",
      prefix.c_str(), path_name(o), catmull::simd_target().c_str(), (unsigned long long)s.triangles_in,
      (unsigned long long)s.triangles_nonfinite, (unsigned long long)s.triangles_clipped,
      (unsigned long long)s.triangles_culled, (unsigned long long)s.triangles_degenerate,
      (unsigned long long)s.triangles_empty, (unsigned long long)s.triangles_rasterized, (unsigned long long)s.fragments,
      (unsigned long long)s.fragments_shaded, o.samples(), (unsigned long long)s.shader_invocations,
      (unsigned long long)s.oit_fragments, s.oit_overflow ? 1 : 0, (unsigned long long)s.hiz_tiles_rejected,
      (unsigned long long)s.hiz_blocks_rejected, (unsigned long long)s.setups_on_demand,
      (unsigned long long)s.shading_skipped);
}

// "[########............] 12/40 views" on stderr, redrawn in place with
// '\r', only when stderr is a terminal (never into a log or a pipe).
class Progress {
 public:
  explicit Progress(int total) : total_(total), enabled_(::isatty(STDERR_FILENO) == 1) {}
  ~Progress() { end_line(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(int done) {
    if (!enabled_) return;
    constexpr int kWidth = 20;  // characters between the brackets
    const int filled = int(int64_t(done) * kWidth / total_);
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = '\0';
    std::fprintf(stderr, "\r[%s] %d/%d views", bar, done, total_);
    std::fflush(stderr);
    drawn_ = true;
  }

  // Ends the bar's line, so that what is printed next starts on its own.
  void end_line() {
    if (!drawn_) return;
    std::fputc('\n', stderr);
    drawn_ = false;
  }

 private:
  int total_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  catmull::cli::RenderCommand cmd;
  if (const int rc = catmull::cli::parse_command_line(argc, argv, cmd); rc != 0) return rc < 0 ? 0 : rc;
  if (cmd.info) {
    for (const std::string& t : catmull::simd_targets()) std::printf("%s\n", t.c_str());
    return 0;
  }
  // parse_command_line checked the name against simd_targets().
  if (!catmull::set_simd_target(cmd.simd)) return fail(2, "--simd: cannot use the SIMD target '" + cmd.simd + "'");

  // Refuse what cannot be rendered before loading or allocating anything.
  catmull::Camera probe;
  if (auto v = catmull::validate(cmd.options, probe); !v) return fail(2, v.error().message);
  if (cmd.camera_view_angle && !(*cmd.camera_view_angle > 0.0f && *cmd.camera_view_angle < 180.0f))
    return fail(2, "--camera-view-angle must be in (0, 180) degrees");
  if (cmd.near && !(*cmd.near > 0.0f)) return fail(2, "--near must be > 0");
  if (cmd.far && !(*cmd.far > 0.0f)) return fail(2, "--far must be > 0");

  std::vector<catmull::cli::ViewSpec> view_specs;
  if (!cmd.views_file.empty()) {
    auto read = catmull::cli::read_views_file(cmd.views_file);
    if (!read) return fail(1, read.error().message);
    view_specs = std::move(read).value();
  }

  auto loaded = load_scene(cmd.model, cmd.strict);
  if (!loaded) return fail(1, loaded.error().message);
  const catmull::Scene& scene = loaded.value();
  if (auto v = catmull::validate(scene); !v) return fail(1, cmd.model + ": " + v.error().message);
  if (!cmd.shading_given && !cmd.model.empty() && has_materials(scene))
    cmd.options.shading = catmull::Shading::kPbr;

  // Every camera first, so that a bad view stops the command before any
  // file is written. One view without --views or --turntable.
  std::vector<catmull::Camera> cameras;
  const int view_count = !view_specs.empty() ? int(view_specs.size()) : std::max(cmd.turntable, 1);
  cameras.reserve(size_t(view_count));
  for (int i = 0; i < view_count; ++i) {
    catmull::cli::RenderCommand view_cmd;
    std::string where;  // the views file line, for messages
    int code = user_camera(cmd) ? 2 : 1;
    if (!view_specs.empty()) {
      const catmull::cli::ViewSpec& spec = view_specs[size_t(i)];
      view_cmd = apply_view(cmd, spec);
      where = cmd.views_file + ":" + std::to_string(spec.line) + ": ";
      code = 1;  // the views file is input
    } else {
      view_cmd = cmd;
      // View i turns by 360 i / N degrees on top of any --camera-azimuth-angle,
      // before the elevation (f3d's order), so that the turntable keeps the
      // view up as its axis; view 0 is the plain camera, exactly.
      if (i > 0) view_cmd.camera_azimuth = cmd.camera_azimuth.value_or(0.0f) + float(360.0 * i / cmd.turntable);
    }
    auto chosen = choose_camera(view_cmd, scene);
    if (!chosen) return fail(1, where + chosen.error().message);
    const catmull::Camera& camera = chosen.value();
    if (cmd.ortho_height && camera.projection != catmull::Projection::kOrthographic)
      return fail(2, "--ortho-height needs an orthographic camera (--projection ortho)");
    if (auto v = catmull::validate(cmd.options, camera); !v)
      return fail(code, where + "camera: " + v.error().message);
    cameras.push_back(camera);
  }

  // One Renderer and one Framebuffer for every view: scratch memory, worker
  // threads and targets are allocated once.
  catmull::Renderer renderer;
  catmull::Framebuffer fb;

  if (!cmd.multi_view()) {
    const catmull::Camera& camera = cameras[0];
    auto stats = renderer.render(scene, camera, cmd.options, fb);
    if (!stats) return fail(1, stats.error().message);

    if (cmd.frames > 0) {
      std::vector<double> ms;
      ms.reserve(size_t(cmd.frames));
      for (int i = 0; i < cmd.frames; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        stats = renderer.render(scene, camera, cmd.options, fb);
        const auto t1 = std::chrono::steady_clock::now();
        if (!stats) return fail(1, stats.error().message);
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      }
      std::vector<double> sorted = ms;
      std::sort(sorted.begin(), sorted.end());
      const size_t n = sorted.size();
      const double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
      std::printf("catmull: tris=%llu frames=%d median_ms=%.3f min_ms=%.3f\n",
                  (unsigned long long)scene.triangle_count(), cmd.frames, median, sorted[0]);
    }

    const catmull::RenderStats& s = stats.value();
    if (cmd.stats) print_stats("", cmd.options, s);
    if (s.triangles_nonfinite > 0) {
      std::fprintf(stderr, "catmull: warning: dropped %llu triangles with NaN or infinite positions\n",
                   (unsigned long long)s.triangles_nonfinite);
    }
    auto same = [](const std::string& path) { return path; };
    if (auto w = write_outputs(cmd, fb, camera, same); !w) return fail(1, w.error().message);
    return 0;
  }

  // Many views: outputs are patterns (checked by parse_command_line).
  struct Pattern {
    std::string path;
    catmull::cli::FramePattern pattern;
  };
  std::vector<Pattern> patterns;
  auto add_pattern = [&](const std::string& path) {
    if (path.empty()) return;
    if (auto p = catmull::cli::parse_frame_pattern(path)) patterns.push_back({path, p.value()});
  };
  add_pattern(cmd.output);
  for (const auto& a : cmd.aovs) add_pattern(a.path);
  add_pattern(cmd.camera_out);

  Progress progress(view_count);
  bool warned = false;
  for (int i = 0; i < view_count; ++i) {
    auto stats = renderer.render(scene, cameras[size_t(i)], cmd.options, fb);
    if (!stats) {
      progress.end_line();
      return fail(1, stats.error().message);
    }
    // Mostly the same triangles in every view (NaN in the model): warn once,
    // at the first view that drops any.
    if (!warned && stats.value().triangles_nonfinite > 0) {
      progress.end_line();
      std::fprintf(stderr, "catmull: warning: dropped %llu triangles with NaN or infinite positions\n",
                   (unsigned long long)stats.value().triangles_nonfinite);
      warned = true;
    }
    if (cmd.stats) {
      progress.end_line();
      print_stats("view=" + std::to_string(i) + " ", cmd.options, stats.value());
    }
    auto numbered = [&](const std::string& path) {
      for (const Pattern& p : patterns) {
        if (p.path == path) return catmull::cli::format_frame(p.pattern, i);
      }
      return path;
    };
    if (auto w = write_outputs(cmd, fb, cameras[size_t(i)], numbered); !w) {
      progress.end_line();
      return fail(1, w.error().message);
    }
    progress.update(i + 1);
  }
  return 0;
}
