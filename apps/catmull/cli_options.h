// Parsing of the `catmull` command line (CLI11), apart from what it does.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/options.h"

namespace catmull::cli {

struct AovRequest {
  Aov aov;
  std::string path;
};

struct RenderCommand {
  std::string model;                      // empty: the built-in scene
  std::string output = "render.png";
  RenderOptions options;
  std::optional<glm::vec3> camera_position, camera_focal_point, camera_view_up;
  std::optional<float> camera_view_angle, near, far;
  std::vector<AovRequest> aovs;
  int frames = 0;                         // > 0: time this many frames
};

// Parses argv. Returns 0 to go on, or the exit code to stop with (0 after
// --help, 2 after a usage error, whose message is printed to stderr as
// "catmull: error: ...").
int parse_command_line(int argc, char** argv, RenderCommand& out);

}  // namespace catmull::cli
