// The z-buffer test. Stored values are compared literally: kLess passes when
// new < stored, whatever the depth mode (conventions.md, "Space and camera").
#pragma once

#include "catmull/options.h"

namespace catmull::detail {

inline bool depth_passes(DepthFunc func, float z, float stored) {
  switch (func) {
    case DepthFunc::kNever: return false;
    case DepthFunc::kLess: return z < stored;
    case DepthFunc::kLEqual: return z <= stored;
    case DepthFunc::kEqual: return z == stored;
    case DepthFunc::kGreater: return z > stored;
    case DepthFunc::kGEqual: return z >= stored;
    case DepthFunc::kAlways: return true;
  }
  return false;
}

// Depth clear value: the far plane of the mode (1 standard, 0 reversed).
inline float depth_clear_value(bool reversed) { return reversed ? 0.0f : 1.0f; }

}  // namespace catmull::detail
