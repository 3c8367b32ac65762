// Parsing of the `catmull` command line (CLI11), apart from what it does.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/camera.h"
#include "catmull/options.h"

namespace catmull::cli {

struct AovRequest {
  Aov aov;
  std::string path;
};

struct RenderCommand {
  // `catmull info`: print the SIMD targets this CPU supports, best first,
  // one per line, and stop (nothing else in the command is used).
  bool info = false;
  std::string model;                      // empty: the built-in scene
  std::string output = "render.png";
  RenderOptions options;
  std::optional<glm::vec3> camera_position, camera_focal_point, camera_view_up;
  std::optional<float> camera_view_angle, near, far;
  std::optional<glm::vec4> camera_intrinsics;     // fx, fy, cx, cy: pixels, OpenCV (fx, fy > 0)
  std::optional<OpencvPose> camera_extrinsics;    // world-to-camera R, t in OpenCV axes
  std::optional<Projection> projection;
  std::optional<float> ortho_height;              // world units, full height (> 0)
  std::optional<float> camera_azimuth, camera_elevation;  // degrees, f3d's (VTK's) sense
  std::optional<int> camera_index;                // into Scene::cameras (>= 0)
  std::string camera_out;                         // camera sidecar JSON, empty: none
  std::vector<AovRequest> aovs;
  int frames = 0;                         // > 0: time this many frames
  bool shading_given = false;             // --shading was on the command line
  bool strict = false;                    // --strict: import warnings are errors
  // --simd: one of catmull::simd_targets(), as that list spells it (the flag
  // is matched without regard to case), or "best" (the default).
  std::string simd = "best";
  bool stats = false;                     // --stats: print the render's counters, path and SIMD target
  // Many views (then output, every AOV path and camera_out are FramePattern
  // patterns, views.h): a views file, or a turntable of this many views.
  std::string views_file;                 // --views, empty: none
  int turntable = 0;                      // --turntable N, 0: none
  bool multi_view() const { return !views_file.empty() || turntable > 0; }
};

// Parses argv. Returns 0 to go on, or the exit code to stop with (0 after
// --help, 2 after a usage error, whose message is printed to stderr as
// "catmull: error: ...").
int parse_command_line(int argc, char** argv, RenderCommand& out);

}  // namespace catmull::cli
