// catmull/output.h: writing targets to files. Every writer writes to a
// temporary file beside the destination and renames it into place, so a
// failed write never leaves a half file behind.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "catmull/framebuffer.h"
#include "catmull/result.h"

namespace catmull {

// 8-bit RGBA PNG of the colour target (row 0 first).
Result<void> write_png(const std::string& path, const Framebuffer& fb);
Result<void> write_png(const std::string& path, int width, int height, const uint8_t* rgba);

// NumPy .npy (format 1.0, little-endian, C order) of shape (height, width)
// when channels == 1, else (height, width, channels).
Result<void> write_npy(const std::string& path, int width, int height, int channels,
                       const float* data);
Result<void> write_npy(const std::string& path, int width, int height, int channels,
                       const uint32_t* data);

// Writes `bytes` to `path` atomically (temporary file, then rename).
Result<void> write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes);

}  // namespace catmull
