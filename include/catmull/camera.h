// catmull/camera.h: the camera, in OpenGL's terms (conventions.md, "Space and
// camera"): right-handed world, +Y up, the camera looks down its own -Z.
#pragma once

#include <limits>

#include <glm/glm.hpp>

#include "catmull/options.h"

namespace catmull {

struct Bounds;  // catmull/scene.h

struct Camera {
  glm::vec3 position{0.0f, 0.0f, 5.0f};
  glm::vec3 focal_point{0.0f};
  glm::vec3 view_up{0.0f, 1.0f, 0.0f};
  float view_angle_deg = 30.0f;  // vertical field of view (gluPerspective fovy)
  float near = 0.1f;             // > 0
  float far = 1000.0f;           // > near, or +infinity
};

// gluLookAt(position, focal_point, view_up).
glm::mat4 view_matrix(const Camera& camera);

// The projection of a depth mode. kStandard: gluPerspective (clip z in
// [-w, w]). kReversed: its own matrix with clip z in [0, w], so that window
// depth is d = n (f - z) / (z (f - n)) for eye distance z, near -> 1, far -> 0
// (d = n / z when far is infinite). Rows 0, 1 and 3 are the same in both.
glm::mat4 projection_matrix(const Camera& camera, float aspect, DepthMode mode);

// projection * view: world to clip coordinates.
glm::mat4 clip_matrix(const Camera& camera, float aspect, DepthMode mode);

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

// A camera that frames `bounds` for an image of aspect width/height: looks
// down -Z from +Z (f3d's default view), +Y up, with near and far enclosing
// the bounds.
Camera frame_bounds(const Bounds& bounds, float aspect, float view_angle_deg = 30.0f);

// Error text for a camera that cannot be used (zero field of view, near <= 0,
// far <= near, position == focal point, up parallel to the view direction,
// non-finite values), or empty when it is fine.
const char* camera_problem(const Camera& camera);

}  // namespace catmull
