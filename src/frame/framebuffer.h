// Sizing and clearing the targets (internal).
#pragma once

#include <glm/glm.hpp>

#include "catmull/framebuffer.h"

namespace catmull::detail {

// Resizes fb to width x height with the AOV buffers of `aovs` (others are
// released), and clears everything: colour to `background` (linear RGBA,
// sRGB-encoded, alpha straight), z-buffer to `depth_clear`, AOVs to their
// empty values. Capacity is kept, so a warm call allocates nothing.
void prepare_framebuffer(Framebuffer& fb, int width, int height, uint32_t aovs,
                         const glm::vec4& background, float depth_clear);

}  // namespace catmull::detail
