// Vertex stage: world positions to clip space, and the per-corner varyings
// that the later stages interpolate.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "catmull/scene.h"

namespace catmull::detail {

// Varying slots, in floats. Every path interpolates all of them the same way.
enum VaryingSlot : int {
  kVarB1 = 0,        // barycentric b1 of the original (unclipped) triangle
  kVarB2 = 1,        // barycentric b2
  kVarNormal = 2,    // world normal, 3 floats
  kVarPosition = 5,  // world position, 3 floats
  kVarColor = 8,     // linear RGBA, 4 floats (Gouraud: the lit colour)
  kVarUv = 12,       // 2 floats
  kVarEyeDepth = 14, // -z_eye: the depth AOV of orthographic cameras (w = 1 there)
  kVarTangent = 15,  // world tangent xyz and bitangent sign w, 4 floats (normal maps)
  kNumVaryings = 19,
};

struct ClipVertex {
  glm::vec4 clip;  // homogeneous clip coordinates
  float var[kNumVaryings];
};

// Transforms every position of `mesh` to clip space into `out` (resized;
// its capacity is kept across frames). With `ndc`, positions are clip
// coordinates already (w = 1).
void transform_positions(const Mesh& mesh, const glm::mat4& clip_from_world, bool ndc,
                         std::vector<glm::vec4>& out);

inline bool is_finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline bool is_finite(const glm::vec4& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

}  // namespace catmull::detail
