// catmull: the command-line renderer. A plain user of the public API.
//   catmull render [MODEL] [--output FILE.png] [...]   (catmull render --help)
// Exit codes: 0 done, 1 bad input (a model, a camera that cannot be used,
// an output that cannot be written), 2 bad usage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "catmull/catmull.h"
#include "catmull/io/ply.h"
#include "cli_options.h"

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

catmull::Result<catmull::Scene> load_scene(const std::string& model) {
  if (model.empty()) return catmull::make_builtin_scene();
  if (ends_with(model, ".ply")) {
    auto mesh = catmull::io::read_ply(model);
    if (!mesh) return mesh.error();
    catmull::Scene scene;
    scene.meshes.push_back(std::move(mesh).value());
    return scene;
  }
  return catmull::make_error(model + ": unsupported model format (supported: .ply)");
}

catmull::Camera choose_camera(const catmull::cli::RenderCommand& cmd, const catmull::Scene& scene) {
  const float aspect = float(cmd.options.width) / float(cmd.options.height);
  const bool any_pose = cmd.camera_position || cmd.camera_focal_point || cmd.camera_view_up;
  catmull::Camera camera;
  if (scene.camera && !any_pose) {
    camera = *scene.camera;
  } else {
    camera = catmull::frame_bounds(scene.bounds(), aspect, cmd.camera_view_angle.value_or(30.0f));
  }
  if (cmd.camera_position) camera.position = *cmd.camera_position;
  if (cmd.camera_focal_point) camera.focal_point = *cmd.camera_focal_point;
  if (cmd.camera_view_up) camera.view_up = *cmd.camera_view_up;
  if (cmd.camera_view_angle) camera.view_angle_deg = *cmd.camera_view_angle;
  if (any_pose && !cmd.near && !cmd.far) {
    // Near and far enclosing the bounds as seen from the given position.
    const catmull::Bounds b = scene.bounds();
    if (!b.empty) {
      const glm::vec3 dir = glm::normalize(camera.focal_point - camera.position);
      const float d = glm::dot(b.center() - camera.position, dir);
      const float r = std::max(b.radius(), 1e-6f);
      camera.far = std::max(d + 2.0f * r, 1e-3f);
      camera.near = std::max(d - r, camera.far * 1e-5f);
    }
  }
  if (cmd.near) camera.near = *cmd.near;
  if (cmd.far) camera.far = *cmd.far;
  return camera;
}

}  // namespace

int main(int argc, char** argv) {
  catmull::cli::RenderCommand cmd;
  if (const int rc = catmull::cli::parse_command_line(argc, argv, cmd); rc != 0) return rc < 0 ? 0 : rc;

  // Refuse what cannot be rendered before loading or allocating anything.
  catmull::Camera probe;
  if (auto v = catmull::validate(cmd.options, probe); !v) return fail(2, v.error().message);
  if (cmd.camera_view_angle && !(*cmd.camera_view_angle > 0.0f && *cmd.camera_view_angle < 180.0f))
    return fail(2, "--camera-view-angle must be in (0, 180) degrees");
  if (cmd.near && !(*cmd.near > 0.0f)) return fail(2, "--near must be > 0");
  if (cmd.far && !(*cmd.far > 0.0f)) return fail(2, "--far must be > 0");

  auto loaded = load_scene(cmd.model);
  if (!loaded) return fail(1, loaded.error().message);
  const catmull::Scene& scene = loaded.value();
  if (auto v = catmull::validate(scene); !v) return fail(1, cmd.model + ": " + v.error().message);

  const catmull::Camera camera = choose_camera(cmd, scene);
  if (auto v = catmull::validate(cmd.options, camera); !v)
    return fail(cmd.camera_position || cmd.near || cmd.far ? 2 : 1, "camera: " + v.error().message);

  catmull::Renderer renderer;
  catmull::Framebuffer fb;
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
  if (s.triangles_nonfinite > 0) {
    std::fprintf(stderr, "catmull: warning: dropped %llu triangles with NaN or infinite positions\n",
                 (unsigned long long)s.triangles_nonfinite);
  }

  if (auto w = catmull::write_png(cmd.output, fb); !w) return fail(1, w.error().message);
  for (const auto& a : cmd.aovs) {
    catmull::Result<void> w;
    const int W = fb.width, H = fb.height;
    switch (a.aov) {
      case catmull::kAovDepth: w = catmull::write_npy(a.path, W, H, 1, fb.depth.data()); break;
      case catmull::kAovId: w = catmull::write_npy(a.path, W, H, 1, fb.id.data()); break;
      case catmull::kAovBary: w = catmull::write_npy(a.path, W, H, 2, fb.bary.data()); break;
      case catmull::kAovNormal: w = catmull::write_npy(a.path, W, H, 3, fb.normal.data()); break;
      case catmull::kAovOverdraw: w = catmull::write_npy(a.path, W, H, 1, fb.overdraw.data()); break;
      default: break;
    }
    if (!w) return fail(1, w.error().message);
  }
  return 0;
}
