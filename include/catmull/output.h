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

// OpenEXR (single part, scanlines, ZIP compression: lossless) of 1 to 4
// channels, interleaved in `data` as for write_npy, row 0 the top row. Float
// data is stored as FLOAT (32-bit), uint32 data as UINT, bit for bit.
// Channel names: 1 channel "Y"; 2 "R", "G"; 3 "R", "G", "B"; 4 "R", "G",
// "B", "A" (stored in alphabetical order, as OpenEXR requires), so that
// viewers show depth as grey and normals as colour.
Result<void> write_exr(const std::string& path, int width, int height, int channels,
                       const float* data);
Result<void> write_exr(const std::string& path, int width, int height, int channels,
                       const uint32_t* data);

// Writes `bytes` to `path` atomically (temporary file, then rename).
Result<void> write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes);

}  // namespace catmull
