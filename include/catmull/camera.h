// catmull/camera.h: the camera, in OpenGL's terms (conventions.md, "Space and
// camera"): right-handed world, +Y up, the camera looks down its own -Z.
// docs/cameras.md has every convention here with worked examples: look-at,
// OpenCV intrinsics and extrinsics, orthographic, azimuth/elevation, the
// camera sidecar.
#pragma once

#include <limits>
#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "catmull/options.h"

namespace catmull {

struct Bounds;  // catmull/scene.h

enum class Projection { kPerspective, kOrthographic };

struct Camera {
  glm::vec3 position{0.0f, 0.0f, 5.0f};
  glm::vec3 focal_point{0.0f};
  glm::vec3 view_up{0.0f, 1.0f, 0.0f};
  float view_angle_deg = 30.0f;  // vertical field of view (gluPerspective fovy)
  float near = 0.1f;             // > 0 (orthographic: >= 0)
  float far = 1000.0f;           // > near, or +infinity (perspective only)
  Projection projection = Projection::kPerspective;
  float ortho_height = 2.0f;     // kOrthographic: height of the view volume, world units
  // Pinhole intrinsics in pixels, OpenCV's convention (pixel centres at
  // integers): fx, fy, cx, cy. When set they replace view_angle_deg and the
  // centred principal point (see docs/cameras.md). Perspective only.
  std::optional<glm::vec4> intrinsics;
  // World-to-camera matrix in OpenGL axes (x right, y up, looking down -z),
  // a rigid transform. When set it replaces position/focal_point/view_up for
  // the view matrix; `position` must still hold the eye (the headlight uses
  // it) and `focal_point` a point ahead of it (camera_azimuth and
  // camera_elevation turn about it).
  std::optional<glm::mat4> view;
};

// gluLookAt(position, focal_point, view_up), or `view` when set.
glm::mat4 view_matrix(const Camera& camera);

// The pinhole intrinsics (fx, fy, cx, cy) of a perspective camera for a
// width x height image, in OpenCV's convention (pixels; the centre of pixel
// (u, v) is at (u, v)): the camera's `intrinsics` when set, else those of its
// vertical field of view with a centred principal point:
// fy = (H / 2) / tan(fovy / 2), fx = fy, cx = W / 2 - 0.5, cy = H / 2 - 0.5.
glm::dvec4 pinhole_intrinsics(const Camera& camera, int width, int height);

// The projection of a depth mode for a width x height image, with
// w_clip = -z_eye (perspective) or 1 (orthographic).
// Perspective: x and y put a camera-space point (X, Y, Z) = (x_e, -y_e, -z_e)
// (OpenCV axes) at window x_w = fx X / Z + cx + 0.5, y_w = fy Y / Z + cy + 0.5
// (pinhole_intrinsics; gluPerspective's matrix for a look-at camera). z:
//   kStandard: gluPerspective (clip z in [-w, w]).
//   kReversed: clip z in [0, w], so that window depth is
//     d = n (f - z) / (z (f - n)) for eye distance z, near -> 1, far -> 0
//     (d = n / z when far is infinite).
// Orthographic (ortho_height tall, ortho_height * W / H wide, centred):
//   kStandard: glOrtho's z (near -> 0, far -> 1); kReversed: linear,
//   d = (f - z) / (f - n), near -> 1, far -> 0.
// Rows 0, 1 and 3 are the same in both depth modes.
glm::mat4 projection_matrix(const Camera& camera, int width, int height, DepthMode mode);

// projection * view: world to clip coordinates.
glm::mat4 clip_matrix(const Camera& camera, int width, int height, DepthMode mode);

// m * (p, 1), every product and sum in a fixed order (no contraction): the
// vertex stage's transform, exposed so that tests can feed a reference
// renderer exactly the clip coordinates catmull sees.
inline glm::vec4 transform_to_clip(const glm::mat4& m, const glm::vec3& p) {
  glm::vec4 r;
  for (int i = 0; i < 4; ++i) {
    r[i] = m[0][i] * p.x + m[1][i] * p.y + m[2][i] * p.z + m[3][i];
  }
  return r;
}

// OpenCV extrinsics: the world-to-camera rotation R and translation t
// (X_cam = R X_world + t; camera x right, y down, z forward). glm is column
// major: r[column][row] = R(row, column), so that r * X is R X.
struct OpencvPose {
  glm::mat3 r{1.0f};
  glm::vec3 t{0.0f};
};

// Gives `camera` the pose (R, t): view = diag(1, -1, -1, 1) [R | t],
// position = -R^T t (the eye), focal_point = eye + forward (one unit along
// the camera's +z), view_up = the camera's -y in world space.
void set_opencv_pose(Camera& camera, const OpencvPose& pose);

// The OpenCV pose of any camera: R = diag(1, -1, -1) view[0:3, 0:3],
// t = diag(1, -1, -1) view[0:3, 3].
OpencvPose opencv_pose(const Camera& camera);

// f3d's (VTK's) camera azimuth: turns the camera position by `degrees` about
// the view-up axis through the focal point, positive counter-clockwise seen
// from the tip of the up axis (from above), so 90 degrees takes a camera on
// +Z looking at the origin to +X. The axis is the camera's true up (row 1 of
// the view matrix: view_up made orthogonal to the view direction), as in f3d,
// whose camera setters orthogonalize the view up before any azimuth.
Camera camera_azimuth(const Camera& camera, float degrees);

// f3d's (VTK's) camera elevation: turns the camera rigidly (position and
// view up) by `degrees` about the axis -right = cross(up, direction) through
// the focal point (VTK's cross product of the negated direction of projection
// and the view up), so positive angles move the camera up and look down on
// the scene; the view up is then made orthogonal to the view direction.
Camera camera_elevation(const Camera& camera, float degrees);

// A camera that frames `bounds` for an image of aspect width/height: looks
// down -Z from +Z (f3d's default view), +Y up, with near and far enclosing
// the bounds.
Camera frame_bounds(const Bounds& bounds, float aspect, float view_angle_deg = 30.0f);

// Error text for a camera that cannot be used (zero field of view, near <= 0
// (orthographic: < 0), far <= near, position == focal point, up parallel to
// the view direction, non-finite values, intrinsics with fx or fy <= 0 or on
// an orthographic camera, ortho_height <= 0, an orthographic camera with an
// infinite far plane, a view matrix that is not a rigid transform or whose
// eye is not `position`), or empty when it is fine.
const char* camera_problem(const Camera& camera);

// The camera sidecar (docs/cameras.md, "The camera sidecar"): a JSON object
// with the image size, projection kind, depth mode, near and far (null when
// infinite), OpenCV K (3x3; null for orthographic cameras) and R (3x3), t
// (3), the eye, and the OpenGL view and projection matrices (4x4), every
// matrix row-major as nested arrays. Enough to unproject the depth AOV.
std::string camera_json(const Camera& camera, int width, int height, DepthMode mode);

}  // namespace catmull
