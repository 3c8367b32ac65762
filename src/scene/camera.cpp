// Camera matrices (conventions.md, "Space and camera"; docs/cameras.md).
#include "catmull/camera.h"

#include <charconv>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "catmull/scene.h"

namespace catmull {

namespace {

// OpenCV camera axes (x right, y down, z forward) from OpenGL eye axes
// (x right, y up, z backward) and back: diag(1, -1, -1), its own inverse.
constexpr float kCvFromGl[3] = {1.0f, -1.0f, -1.0f};

bool finite3(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Row `i` of the upper 3x3 of a view matrix, as a world-space direction:
// 0 the camera's right, 1 its up, 2 its backward axis.
glm::dvec3 view_row(const glm::mat4& view, int i) {
  return glm::dvec3(view[0][i], view[1][i], view[2][i]);
}

// Turns `camera` rigidly by the rotation of `degrees` (right-handed) about
// `axis` through `pivot`, then makes its view up orthogonal to the view
// direction, as f3d does after every VTK camera motion.
Camera turn_about(const Camera& camera, const glm::dvec3& pivot, const glm::dvec3& axis, double degrees) {
  if (degrees == 0.0 || !(glm::length(axis) > 0.0)) return camera;
  const glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), glm::radians(degrees), glm::normalize(axis));
  const glm::dmat4 to_pivot = glm::translate(glm::dmat4(1.0), pivot);
  const glm::dmat4 from_pivot = glm::translate(glm::dmat4(1.0), -pivot);
  const glm::dmat4 m = to_pivot * rot * from_pivot;
  const glm::dmat4 m_inverse = to_pivot * glm::transpose(rot) * from_pivot;
  Camera out = camera;
  out.position = glm::vec3(m * glm::dvec4(glm::dvec3(camera.position), 1.0));
  out.focal_point = glm::vec3(m * glm::dvec4(glm::dvec3(camera.focal_point), 1.0));
  out.view_up = glm::vec3(rot * glm::dvec4(glm::dvec3(camera.view_up), 0.0));
  if (camera.view) {
    // World-to-camera of the moved camera: the old one after undoing m.
    glm::mat4 view = glm::mat4(glm::dmat4(*camera.view) * m_inverse);
    view[0][3] = view[1][3] = view[2][3] = 0.0f;
    view[3][3] = 1.0f;
    out.view = view;
    out.view_up = glm::vec3(view_row(view, 1));
  } else {
    out.view_up = glm::vec3(view_row(view_matrix(out), 1));
  }
  return out;
}

// Shortest text that reads back as the same value; null when not finite;
// -0 as 0.
void append_number(std::string& s, double v) {
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  if (v == 0.0) v = 0.0;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

void append_number(std::string& s, float v) {
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  if (v == 0.0f) v = 0.0f;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

// A row-major matrix of `rows` x `cols` numbers from at(row, col).
template <class At>
void append_matrix(std::string& s, int rows, int cols, At at) {
  s += '[';
  for (int i = 0; i < rows; ++i) {
    s += i ? ", [" : "[";
    for (int j = 0; j < cols; ++j) {
      if (j) s += ", ";
      append_number(s, at(i, j));
    }
    s += ']';
  }
  s += ']';
}

}  // namespace

glm::mat4 view_matrix(const Camera& camera) {
  if (camera.view) return *camera.view;
  return glm::lookAt(camera.position, camera.focal_point, camera.view_up);
}

glm::dvec4 pinhole_intrinsics(const Camera& camera, int width, int height) {
  if (camera.intrinsics) return glm::dvec4(*camera.intrinsics);
  const double fy = 0.5 * height / std::tan(glm::radians(double(camera.view_angle_deg)) * 0.5);
  return glm::dvec4(fy, fy, 0.5 * width - 0.5, 0.5 * height - 0.5);
}

glm::mat4 projection_matrix(const Camera& camera, int width, int height, DepthMode mode) {
  const double n = camera.near;
  const double f = camera.far;
  const double w = width, h = height;
  glm::mat4 m(0.0f);  // column-major: m[column][row]

  if (camera.projection == Projection::kOrthographic) {
    // x_ndc = x_e / (ortho_height * W / H / 2), y_ndc = y_e / (ortho_height / 2), w = 1.
    m[0][0] = float(2.0 * h / (double(camera.ortho_height) * w));
    m[1][1] = float(2.0 / double(camera.ortho_height));
    m[3][3] = 1.0f;
    if (mode == DepthMode::kStandard) {
      // glOrtho: z_clip = -2 / (f - n) z_e - (f + n) / (f - n).
      m[2][2] = float(-2.0 / (f - n));
      m[3][2] = float(-(f + n) / (f - n));
    } else {
      // Linear, near -> 1, far -> 0: z_clip = (f + z_e) / (f - n).
      m[2][2] = float(1.0 / (f - n));
      m[3][2] = float(f / (f - n));
    }
    return m;
  }

  if (camera.intrinsics) {
    // x_w = (x_c / w_c + 1) W / 2 with w_c = Z = -z_e must equal
    // fx X / Z + cx + 0.5 with X = x_e: x_c = 2 fx / W x_e + (1 - 2 (cx + 0.5) / W) z_e;
    // likewise y_w = (1 - y_c / w_c) H / 2 = fy Y / Z + cy + 0.5 with Y = -y_e.
    const glm::dvec4 k = pinhole_intrinsics(camera, width, height);
    m[0][0] = float(2.0 * k.x / w);
    m[2][0] = float(1.0 - 2.0 * (k.z + 0.5) / w);
    m[1][1] = float(2.0 * k.y / h);
    m[2][1] = float(2.0 * (k.w + 0.5) / h - 1.0);
  } else {
    // gluPerspective: the same with fy = fx = (H / 2) / tan(fovy / 2) and the
    // principal point at the image centre (m[2][0] = m[2][1] = 0).
    const double t = 1.0 / std::tan(glm::radians(double(camera.view_angle_deg)) * 0.5);
    m[0][0] = float(t * h / w);
    m[1][1] = float(t);
  }
  m[2][3] = -1.0f;  // w_clip = -z_eye
  const bool infinite = std::isinf(f);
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

glm::mat4 clip_matrix(const Camera& camera, int width, int height, DepthMode mode) {
  return projection_matrix(camera, width, height, mode) * view_matrix(camera);
}

void set_opencv_pose(Camera& camera, const OpencvPose& pose) {
  glm::mat4 view(1.0f);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) view[col][row] = kCvFromGl[row] * pose.r[col][row];
    view[3][row] = kCvFromGl[row] * pose.t[row];
  }
  camera.view = view;
  // The eye: R X + t = 0, X = -R^T t. Forward is the camera's +z, up its -y.
  const glm::dmat3 r(pose.r);
  const glm::dmat3 rt = glm::transpose(r);
  const glm::dvec3 eye = -(rt * glm::dvec3(pose.t));
  camera.position = glm::vec3(eye);
  camera.focal_point = glm::vec3(eye + rt * glm::dvec3(0.0, 0.0, 1.0));
  camera.view_up = glm::vec3(rt * glm::dvec3(0.0, -1.0, 0.0));
}

OpencvPose opencv_pose(const Camera& camera) {
  const glm::mat4 view = view_matrix(camera);
  OpencvPose pose;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) pose.r[col][row] = kCvFromGl[row] * view[col][row];
    pose.t[row] = kCvFromGl[row] * view[3][row];
  }
  return pose;
}

Camera camera_azimuth(const Camera& camera, float degrees) {
  // VTK's Azimuth turns about ViewUp, which f3d keeps orthogonal to the view
  // direction (every camera setter orthogonalizes it): the view's up row.
  const glm::dvec3 up = view_row(view_matrix(camera), 1);
  return turn_about(camera, glm::dvec3(camera.focal_point), up, degrees);
}

Camera camera_elevation(const Camera& camera, float degrees) {
  // VTK's Elevation: the axis is minus the first row of the view matrix.
  const glm::dvec3 right = view_row(view_matrix(camera), 0);
  return turn_about(camera, glm::dvec3(camera.focal_point), -right, degrees);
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
  if (!finite3(camera.position) || !finite3(camera.focal_point) || !finite3(camera.view_up))
    return "camera position, focal point and view up must be finite";
  const bool ortho = camera.projection == Projection::kOrthographic;
  // An orthographic near plane may be at the eye (glTF allows znear = 0 there).
  if (!(ortho ? camera.near >= 0.0f : camera.near > 0.0f) || !std::isfinite(camera.near))
    return ortho ? "near plane must be >= 0" : "near plane must be > 0";
  if (!(camera.far > camera.near)) return "far plane must be greater than near";
  if (ortho) {
    if (!(camera.ortho_height > 0.0f) || !std::isfinite(camera.ortho_height))
      return "orthographic height must be > 0";
    if (!std::isfinite(camera.far)) return "an orthographic camera needs a finite far plane";
    if (camera.intrinsics) return "pinhole intrinsics apply to perspective cameras only";
  } else if (camera.intrinsics) {
    const glm::vec4& k = *camera.intrinsics;
    if (!(k.x > 0.0f) || !(k.y > 0.0f) || !std::isfinite(k.x) || !std::isfinite(k.y))
      return "intrinsics fx and fy must be > 0";
    if (!std::isfinite(k.z) || !std::isfinite(k.w)) return "intrinsics cx and cy must be finite";
  } else if (!(camera.view_angle_deg > 0.0f && camera.view_angle_deg < 180.0f)) {
    return "view angle must be in (0, 180) degrees";
  }
  if (camera.view) {
    const glm::mat4& v = *camera.view;
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(v[c][0]) || !std::isfinite(v[c][1]) || !std::isfinite(v[c][2]) ||
          !std::isfinite(v[c][3]))
        return "camera view matrix must be finite";
    }
    // Rigid: orthonormal rotation (determinant +1), bottom row (0, 0, 0, 1).
    const glm::dmat3 r(v);
    const glm::dmat3 e = r * glm::transpose(r) - glm::dmat3(1.0);
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) {
      for (int i = 0; i < 3; ++i) worst = std::max(worst, std::fabs(e[c][i]));
    }
    if (worst > 1e-4 || glm::determinant(r) < 0.0 || v[0][3] != 0.0f || v[1][3] != 0.0f ||
        v[2][3] != 0.0f || v[3][3] != 1.0f)
      return "camera view matrix must be a rotation and a translation (rotation orthonormal, "
             "determinant +1)";
    const glm::dvec3 t(v[3][0], v[3][1], v[3][2]);
    const glm::dvec3 eye = -(glm::transpose(r) * t);
    if (glm::length(eye - glm::dvec3(camera.position)) > 1e-3 * (1.0 + glm::length(t)))
      return "camera position must be the eye of its view matrix";
    return "";
  }
  const glm::vec3 dir = camera.focal_point - camera.position;
  if (glm::length(dir) == 0.0f) return "camera position equals the focal point";
  if (glm::length(glm::cross(dir, camera.view_up)) <= 1e-6f * glm::length(dir) * glm::length(camera.view_up))
    return "view up is parallel to the view direction (or zero)";
  return "";
}

std::string camera_json(const Camera& camera, int width, int height, DepthMode mode) {
  const bool ortho = camera.projection == Projection::kOrthographic;
  const glm::mat4 view = view_matrix(camera);
  const glm::mat4 proj = projection_matrix(camera, width, height, mode);
  const OpencvPose pose = opencv_pose(camera);
  const glm::dvec3 eye = -(glm::transpose(glm::dmat3(pose.r)) * glm::dvec3(pose.t));
  std::string s = "{\n";
  s += "  \"format\": \"catmull-camera\",\n  \"version\": 1,\n";
  s += "  \"width\": " + std::to_string(width) + ",\n";
  s += "  \"height\": " + std::to_string(height) + ",\n";
  s += std::string("  \"projection\": \"") + (ortho ? "orthographic" : "perspective") + "\",\n";
  s += std::string("  \"depth_mode\": \"") + (mode == DepthMode::kReversed ? "reversed" : "standard") + "\",\n";
  s += "  \"near\": ";
  append_number(s, camera.near);
  s += ",\n  \"far\": ";
  append_number(s, camera.far);  // null: infinite
  s += ",\n  \"K\": ";
  if (ortho) {
    s += "null";
  } else if (camera.intrinsics) {
    const glm::vec4 k = *camera.intrinsics;
    const float km[3][3] = {{k.x, 0.0f, k.z}, {0.0f, k.y, k.w}, {0.0f, 0.0f, 1.0f}};
    append_matrix(s, 3, 3, [&](int i, int j) { return km[i][j]; });
  } else {
    const glm::dvec4 k = pinhole_intrinsics(camera, width, height);
    const double km[3][3] = {{k.x, 0.0, k.z}, {0.0, k.y, k.w}, {0.0, 0.0, 1.0}};
    append_matrix(s, 3, 3, [&](int i, int j) { return km[i][j]; });
  }
  s += ",\n  \"R\": ";
  append_matrix(s, 3, 3, [&](int i, int j) { return pose.r[j][i]; });
  s += ",\n  \"t\": [";
  for (int i = 0; i < 3; ++i) {
    if (i) s += ", ";
    append_number(s, pose.t[i]);
  }
  s += "],\n  \"eye\": [";
  for (int i = 0; i < 3; ++i) {
    if (i) s += ", ";
    append_number(s, float(eye[i]));
  }
  s += "],\n  \"ortho_height\": ";
  if (ortho) {
    append_number(s, camera.ortho_height);
  } else {
    s += "null";
  }
  s += ",\n  \"ortho_width\": ";
  if (ortho) {
    append_number(s, double(camera.ortho_height) * width / height);
  } else {
    s += "null";
  }
  s += ",\n  \"view_matrix\": ";
  append_matrix(s, 4, 4, [&](int i, int j) { return view[j][i]; });
  s += ",\n  \"projection_matrix\": ";
  append_matrix(s, 4, 4, [&](int i, int j) { return proj[j][i]; });
  s += ",\n  \"depth_aov\": \"eye depth -z_eye along the view axis, scene units, 0 where empty\"";
  s += ",\n  \"pixel_centers\": \"pixel (i, j) is OpenCV (u, v) = (i, j) and catmull window (i + 0.5, j + 0.5)\"";
  s += "\n}\n";
  return s;
}

}  // namespace catmull
