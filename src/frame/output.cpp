// PNG and .npy writers. Every file is written to a temporary beside the
// destination, then renamed over it: no half file on any error.
#include "catmull/output.h"

#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include <unistd.h>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#include <stb_image_write.h>

namespace catmull {

static_assert(std::endian::native == std::endian::little, ".npy output writes host-order little-endian data");

Result<void> write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes) {
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return make_error(path + ": cannot write: " + std::strerror(errno));
  const bool wrote = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int saved_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    std::remove(tmp.c_str());
    return make_error(path + ": write failed: " + std::strerror(wrote ? errno : saved_errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    return make_error(path + ": cannot rename into place: " + std::strerror(e));
  }
  return {};
}

Result<void> write_png(const std::string& path, int width, int height, const uint8_t* rgba) {
  if (width <= 0 || height <= 0 || !rgba) return make_error(path + ": empty image");
  std::vector<uint8_t> bytes;
  auto sink = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<uint8_t>*>(context);
    const auto* p = static_cast<const uint8_t*>(data);
    out->insert(out->end(), p, p + size);
  };
  if (!stbi_write_png_to_func(sink, &bytes, width, height, 4, rgba, width * 4))
    return make_error(path + ": PNG encoding failed");
  return write_file_atomic(path, bytes);
}

Result<void> write_png(const std::string& path, const Framebuffer& fb) {
  return write_png(path, fb.width, fb.height, fb.color.data());
}

namespace {

Result<void> write_npy_raw(const std::string& path, int width, int height, int channels,
                           const char* dtype, const void* data, size_t elem_size) {
  if (width <= 0 || height <= 0 || channels <= 0 || !data)
    return make_error(path + ": empty array");
  // Format 1.0: magic, version, uint16 header length, then a Python dict
  // literal padded with spaces and ending in '\n' so that the data starts on
  // a multiple of 64 bytes.
  std::string shape = std::to_string(height) + ", " + std::to_string(width);
  if (channels > 1) shape += ", " + std::to_string(channels);
  std::string header = "{'descr': '" + std::string(dtype) + "', 'fortran_order': False, 'shape': (" +
                       shape + "), }";
  const size_t prefix = 10;
  const size_t total = ((prefix + header.size() + 1 + 63) / 64) * 64;
  header.append(total - prefix - header.size() - 1, ' ');
  header.push_back('\n');
  const size_t payload = size_t(width) * size_t(height) * size_t(channels) * elem_size;
  // Assembled with memcpy into a sized buffer (GCC 12 warns falsely on
  // vector::insert of a small array here).
  std::vector<uint8_t> bytes(total + payload);
  const uint8_t magic[8] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  std::memcpy(bytes.data(), magic, 8);
  bytes[8] = uint8_t(header.size() & 0xff);
  bytes[9] = uint8_t(header.size() >> 8);
  std::memcpy(bytes.data() + prefix, header.data(), header.size());
  std::memcpy(bytes.data() + total, data, payload);  // this host is little-endian
  return write_file_atomic(path, bytes);
}

}  // namespace

Result<void> write_npy(const std::string& path, int width, int height, int channels,
                       const float* data) {
  return write_npy_raw(path, width, height, channels, "<f4", data, sizeof(float));
}

Result<void> write_npy(const std::string& path, int width, int height, int channels,
                       const uint32_t* data) {
  return write_npy_raw(path, width, height, channels, "<u4", data, sizeof(uint32_t));
}

}  // namespace catmull
