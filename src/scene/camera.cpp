// Camera matrices (conventions.md, "Space and camera").
#include "catmull/camera.h"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "catmull/scene.h"

namespace catmull {

glm::mat4 view_matrix(const Camera& camera) {
  return glm::lookAt(camera.position, camera.focal_point, camera.view_up);
}

glm::mat4 projection_matrix(const Camera& camera, float aspect, DepthMode mode) {
  const double n = camera.near;
  const double f = camera.far;
  const double t = 1.0 / std::tan(glm::radians(double(camera.view_angle_deg)) * 0.5);
  const bool infinite = std::isinf(f);
  glm::mat4 m(0.0f);  // column-major: m[column][row]
  m[0][0] = float(t / aspect);
  m[1][1] = float(t);
  m[2][3] = -1.0f;  // w_clip = -z_eye
  if (mode == DepthMode::kStandard) {
    // gluPerspective: z_clip = (f + n) / (n - f) z + 2 f n / (n - f)
    m[2][2] = infinite ? -1.0f : float((f + n) / (n - f));
    m[3][2] = infinite ? float(-2.0 * n) : float(2.0 * f * n / (n - f));
  } else {
    // Reversed: z_clip = n / (f - n) z + n f / (f - n), so with z = -z_eye,
    // z_clip / w_clip = n (f - z) / (z (f - n)); infinite far: z_clip = n.
    m[2][2] = infinite ? 0.0f : float(n / (f - n));
    m[3][2] = infinite ? float(n) : float(n * f / (f - n));
  }
  return m;
}

glm::mat4 clip_matrix(const Camera& camera, float aspect, DepthMode mode) {
  return projection_matrix(camera, aspect, mode) * view_matrix(camera);
}

Camera frame_bounds(const Bounds& bounds, float aspect, float view_angle_deg) {
  Camera camera;
  camera.view_angle_deg = view_angle_deg;
  if (bounds.empty) return camera;
  const glm::vec3 center = bounds.center();
  const float radius = std::max(bounds.radius(), 1e-6f);
  // Distance at which the bounding sphere fits both the vertical and the
  // horizontal field of view.
  const float half_v = glm::radians(view_angle_deg) * 0.5f;
  const float half_h = std::atan(std::tan(half_v) * aspect);
  const float half = std::min(half_v, half_h);
  const float distance = radius / std::sin(half);
  camera.focal_point = center;
  camera.position = center + glm::vec3(0.0f, 0.0f, distance);
  camera.view_up = glm::vec3(0.0f, 1.0f, 0.0f);
  camera.near = std::max((distance - radius) * 0.5f, distance * 1e-4f);
  camera.far = distance + radius * 2.0f;
  return camera;
}

const char* camera_problem(const Camera& camera) {
  auto finite3 = [](const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  if (!finite3(camera.position) || !finite3(camera.focal_point) || !finite3(camera.view_up))
    return "camera position, focal point and view up must be finite";
  if (!(camera.view_angle_deg > 0.0f && camera.view_angle_deg < 180.0f))
    return "view angle must be in (0, 180) degrees";
  if (!(camera.near > 0.0f) || !std::isfinite(camera.near)) return "near plane must be > 0";
  if (!(camera.far > camera.near)) return "far plane must be greater than near";
  const glm::vec3 dir = camera.focal_point - camera.position;
  if (glm::length(dir) == 0.0f) return "camera position equals the focal point";
  if (glm::length(glm::cross(dir, camera.view_up)) <= 1e-6f * glm::length(dir) * glm::length(camera.view_up))
    return "view up is parallel to the view direction (or zero)";
  return "";
}

}  // namespace catmull
