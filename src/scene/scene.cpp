#include "catmull/scene.h"

#include <cmath>

namespace catmull {

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const Mesh& m : meshes) n += m.triangle_count();
  return n;
}

Bounds Scene::bounds() const {
  Bounds b;
  for (const Mesh& m : meshes) {
    for (uint32_t i : m.indices) {
      if (i >= m.positions.size()) continue;
      const glm::vec3& p = m.positions[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      if (b.empty) {
        b.min = b.max = p;
        b.empty = false;
      } else {
        b.min = glm::min(b.min, p);
        b.max = glm::max(b.max, p);
      }
    }
  }
  return b;
}

}  // namespace catmull
