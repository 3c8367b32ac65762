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
    // Near and far enclosing the bounds as seen from the given position.
    if (!bounds.empty) {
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

  auto chosen = choose_camera(cmd, scene);
  if (!chosen) return fail(1, chosen.error().message);
  const catmull::Camera& camera = chosen.value();
  if (cmd.ortho_height && camera.projection != catmull::Projection::kOrthographic)
    return fail(2, "--ortho-height needs an orthographic camera (--projection ortho)");
  if (auto v = catmull::validate(cmd.options, camera); !v)
    return fail(user_camera(cmd) ? 2 : 1, "camera: " + v.error().message);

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
  if (!cmd.camera_out.empty()) {
    const std::string json = catmull::camera_json(camera, fb.width, fb.height, cmd.options.depth_mode);
    const std::vector<uint8_t> bytes(json.begin(), json.end());
    if (auto w = catmull::write_file_atomic(cmd.camera_out, bytes); !w) return fail(1, w.error().message);
  }
  return 0;
}
