// Minimal .npy reader for tests (format 1.0, '<f4' and '<u4', C order).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace catmull::test {

struct NpyArray {
  std::string dtype;            // "<f4" or "<u4"
  std::vector<size_t> shape;
  std::vector<uint8_t> bytes;   // raw little-endian data
  const float* f32() const { return reinterpret_cast<const float*>(bytes.data()); }
  const uint32_t* u32() const { return reinterpret_cast<const uint32_t*>(bytes.data()); }
};

// Returns false (and leaves `out` unspecified) if the file is missing or not
// a valid .npy of a supported dtype.
bool read_npy(const std::string& path, NpyArray& out);

}  // namespace catmull::test
