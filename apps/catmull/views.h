// Many views of one scene: the --views file (one camera per line, a JSON
// object) and the numbered output patterns of --views / --turntable.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/camera.h"
#include "catmull/result.h"

namespace catmull::cli {

// One line of a views file. Each field is the flag of the same meaning
// (--camera-position, ...), for this view only; a field left out keeps the
// command line's value (or the auto-framed camera's).
struct ViewSpec {
  size_t line = 0;                                  // 1-based line in the file
  std::optional<glm::vec3> position, focal_point, view_up;
  std::optional<float> view_angle;                  // degrees, in (0, 180)
  std::optional<glm::vec4> intrinsics;              // fx, fy, cx, cy: pixels, fx, fy > 0
  std::optional<OpencvPose> extrinsics;             // world-to-camera [R|t], OpenCV axes
  std::optional<float> azimuth, elevation;          // degrees, f3d's sense
  std::optional<float> near, far;                   // scene units, > 0
};

// The keys a view line may hold, for messages.
inline constexpr const char* kViewKeys =
    "position, focal_point, view_up, view_angle, intrinsics, extrinsics, azimuth, elevation, near, far";

// OpenCV [R|t] from 12 numbers, row-major (r00, r01, r02, t0, r10, ...).
OpencvPose pose_from_row_major(const std::array<float, 12>& v);

// Parses one line: a JSON object whose values are numbers or arrays of
// numbers, e.g. {"position":[0,1,5],"focal_point":[0,0,0],"view_angle":30}.
// Unknown and repeated keys are errors (a typo would otherwise render the
// wrong view silently); so are extrinsics with position, focal_point or
// view_up, and intrinsics with view_angle. Any input is safe: no recursion,
// every read bounds-checked. The error has no file or line (the caller's).
Result<ViewSpec> parse_view_line(std::string_view text);

// Reads a views file: one view per line; blank lines and lines starting with
// '#' (after spaces) are skipped; CRLF and a UTF-8 BOM are accepted. Errors
// read "FILE:LINE: ..."; a file without any view is an error.
Result<std::vector<ViewSpec>> read_views_file(const std::string& path);

// A numbered file name, "out_%04d.png": exactly one conversion, 'd' with an
// optional '0' flag and a width of at most 2 digits; "%%" is a literal '%'.
// Anything else (%s, %n, %x, a second conversion, a '%' at the end) is
// refused, so the pattern is never handed to printf whole.
struct FramePattern {
  std::string prefix;  // the text before the conversion, "%%" already undone
  std::string spec;    // the conversion alone, e.g. "%04d"
  std::string suffix;  // the text after it, "%%" already undone
};
Result<FramePattern> parse_frame_pattern(const std::string& text);

// The pattern with `index` (>= 0) in place of its conversion.
std::string format_frame(const FramePattern& pattern, int index);

}  // namespace catmull::cli
