// OpenEXR writer (tinyexr, Debian's shared libtinyexr). The image is encoded
// to memory and written with write_file_atomic: no half file on any error.
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <tinyexr.h>

#include "catmull/output.h"

namespace catmull {

namespace {

// The channel names of an image with `channels` channels, in the order they
// are stored in the file: alphabetical (OpenEXR readers lay out a scanline
// by the sorted channel list), which is the interleaved order reversed for
// every channel count here ("Y"; "G", "R"; "B", "G", "R"; "A", "B", "G", "R").
const char* stored_channel_name(int channels, int stored_index) {
  static const char* const kNames[4][4] = {
      {"Y"}, {"G", "R"}, {"B", "G", "R"}, {"A", "B", "G", "R"}};
  return kNames[channels - 1][stored_index];
}

template <class T>
Result<void> write_exr_planar(const std::string& path, int width, int height, int channels,
                              const T* data, int pixel_type) {
  if (width <= 0 || height <= 0 || !data) return make_error(path + ": empty image");
  if (channels < 1 || channels > 4)
    return make_error(path + ": EXR output takes 1 to 4 channels, not " + std::to_string(channels));
  const size_t pixels = size_t(width) * size_t(height);
  const size_t n = size_t(channels);

  // tinyexr takes one plane per channel, in the stored (alphabetical) order:
  // stored channel k is interleaved channel channels - 1 - k.
  std::vector<std::vector<T>> planes(n, std::vector<T>(pixels));
  std::vector<unsigned char*> plane_ptrs(n);
  std::vector<EXRChannelInfo> infos(n);
  std::vector<int> pixel_types(n, pixel_type);
  for (size_t k = 0; k < n; ++k) {
    const size_t source = n - 1 - k;
    for (size_t i = 0; i < pixels; ++i) planes[k][i] = data[i * n + source];
    plane_ptrs[k] = reinterpret_cast<unsigned char*>(planes[k].data());
    std::memset(&infos[k], 0, sizeof(EXRChannelInfo));
    std::strncpy(infos[k].name, stored_channel_name(channels, int(k)), sizeof(infos[k].name) - 1);
    infos[k].pixel_type = pixel_type;
  }

  // Every array here is ours: the header and image are never passed to
  // FreeEXRHeader / FreeEXRImage, which would free() them.
  EXRHeader header;
  InitEXRHeader(&header);
  header.num_channels = channels;
  header.channels = infos.data();
  header.pixel_types = pixel_types.data();            // the type of the planes we pass
  header.requested_pixel_types = pixel_types.data();  // the type stored: the same, no conversion
  header.compression_type = TINYEXR_COMPRESSIONTYPE_ZIP;

  EXRImage image;
  InitEXRImage(&image);
  image.images = plane_ptrs.data();
  image.width = width;
  image.height = height;
  image.num_channels = channels;

  unsigned char* memory = nullptr;
  const char* err = nullptr;
  const size_t size = SaveEXRImageToMemory(&image, &header, &memory, &err);
  if (size == 0 || !memory) {
    std::string why = err ? err : "unknown error";
    if (err) FreeEXRErrorMessage(err);
    std::free(memory);
    return make_error(path + ": EXR encoding failed: " + why);
  }
  const std::vector<uint8_t> bytes(memory, memory + size);
  std::free(memory);  // tinyexr allocates the encoded file with malloc
  return write_file_atomic(path, bytes);
}

}  // namespace

Result<void> write_exr(const std::string& path, int width, int height, int channels,
                       const float* data) {
  return write_exr_planar(path, width, height, channels, data, TINYEXR_PIXELTYPE_FLOAT);
}

Result<void> write_exr(const std::string& path, int width, int height, int channels,
                       const uint32_t* data) {
  return write_exr_planar(path, width, height, channels, data, TINYEXR_PIXELTYPE_UINT);
}

}  // namespace catmull
