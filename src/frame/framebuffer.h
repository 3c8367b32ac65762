// Sizing and clearing the targets (internal).
#pragma once

#include <glm/glm.hpp>

#include "catmull/framebuffer.h"

namespace catmull::detail {

// Resizes fb to width x height with the AOV buffers of `aovs` (others are
// released), and clears everything: colour to `background` (linear RGBA,
// sRGB-encoded, alpha straight), z-buffer to `depth_clear`, AOVs to their
// empty values. Capacity is kept, so a warm call allocates nothing.
// With `clear` false the buffers are only sized: the caller clears them
// (the fast path clears tile by tile, on the tile's thread).
// `samples` > 1 sizes (and clears) the per-sample targets too; 1 releases them.
void prepare_framebuffer(Framebuffer& fb, int width, int height, uint32_t aovs,
                         const glm::vec4& background, float depth_clear, bool clear = true,
                         int samples = 1);

// The colour clear value of `background`: RGBA8 packed little-endian.
uint32_t clear_color_rgba8(const glm::vec4& background);

}  // namespace catmull::detail
