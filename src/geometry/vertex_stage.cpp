#include "geometry/vertex_stage.h"

#include "catmull/camera.h"

namespace catmull::detail {

void transform_positions(const Mesh& mesh, const glm::mat4& clip_from_world, bool ndc,
                         std::vector<glm::vec4>& out) {
  out.resize(mesh.positions.size());
  if (ndc) {
    for (size_t i = 0; i < mesh.positions.size(); ++i) out[i] = glm::vec4(mesh.positions[i], 1.0f);
    return;
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    out[i] = transform_to_clip(clip_from_world, mesh.positions[i]);
  }
}

}  // namespace catmull::detail
