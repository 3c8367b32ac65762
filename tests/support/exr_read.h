// Minimal OpenEXR reader for tests, through tinyexr's full API (it keeps
// UINT channels as they are, which LoadEXR does not). Header-only: a test
// that includes it links tinyexr::tinyexr.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <tinyexr.h>

namespace catmull::test {

struct ExrImage {
  int width = 0, height = 0;
  std::vector<std::string> names;             // channel names, in file order
  std::vector<int> pixel_types;               // TINYEXR_PIXELTYPE_*, per channel
  std::vector<std::vector<uint32_t>> planes;  // per channel, the 32-bit words of each pixel
};

// Returns false, with the reason in `error`, if `path` is missing or not a
// scanline EXR whose channels are all 32-bit (FLOAT or UINT).
inline bool read_exr(const std::string& path, ExrImage& out, std::string& error) {
  std::ifstream f(path, std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (bytes.empty()) {
    error = path + ": missing or empty";
    return false;
  }
  EXRVersion version;
  if (ParseEXRVersionFromMemory(&version, bytes.data(), bytes.size()) != TINYEXR_SUCCESS) {
    error = path + ": not an EXR file";
    return false;
  }
  EXRHeader header;
  InitEXRHeader(&header);
  const char* err = nullptr;
  if (ParseEXRHeaderFromMemory(&header, &version, bytes.data(), bytes.size(), &err) != TINYEXR_SUCCESS) {
    error = path + ": bad header: " + (err ? err : "?");
    if (err) FreeEXRErrorMessage(err);
    return false;
  }
  EXRImage image;
  InitEXRImage(&image);
  if (LoadEXRImageFromMemory(&image, &header, bytes.data(), bytes.size(), &err) != TINYEXR_SUCCESS) {
    error = path + ": bad image: " + (err ? err : "?");
    if (err) FreeEXRErrorMessage(err);
    FreeEXRHeader(&header);
    return false;
  }
  bool ok = image.images != nullptr;
  out = ExrImage{};
  out.width = image.width;
  out.height = image.height;
  const size_t pixels = size_t(image.width) * size_t(image.height);
  for (int c = 0; ok && c < header.num_channels; ++c) {
    out.names.push_back(header.channels[c].name);
    out.pixel_types.push_back(header.pixel_types[c]);
    if (header.pixel_types[c] == TINYEXR_PIXELTYPE_HALF) ok = false;
    std::vector<uint32_t> plane(pixels);
    if (ok) std::memcpy(plane.data(), image.images[c], pixels * sizeof(uint32_t));
    out.planes.push_back(std::move(plane));
  }
  if (!ok) error = path + ": not a scanline image of 32-bit channels";
  FreeEXRImage(&image);
  FreeEXRHeader(&header);
  return ok;
}

// The channel named `name` of an image, or null.
inline const std::vector<uint32_t>* exr_channel(const ExrImage& image, const std::string& name) {
  for (size_t c = 0; c < image.names.size(); ++c) {
    if (image.names[c] == name) return &image.planes[c];
  }
  return nullptr;
}

}  // namespace catmull::test
