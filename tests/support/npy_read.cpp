// Reads what catmull's write_npy writes: "\x93NUMPY", version 1.0 (2.0 is
// accepted too: only the header length field is wider), a Python dict
// header with 'descr', 'fortran_order' and 'shape', then the raw data.
#include "support/npy_read.h"

#include <cstring>
#include <fstream>
#include <iterator>

namespace catmull::test {

namespace {

// The text after `'key':` in the header dict, with leading spaces skipped,
// or npos when the key is missing.
size_t value_of(const std::string& header, const std::string& key) {
  const size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) return k;
  size_t colon = header.find(':', k);
  if (colon == std::string::npos) return colon;
  ++colon;
  while (colon < header.size() && header[colon] == ' ') ++colon;
  return colon;
}

bool parse_shape(const std::string& header, std::vector<size_t>& shape) {
  size_t p = value_of(header, "shape");
  if (p == std::string::npos || p >= header.size() || header[p] != '(') return false;
  ++p;
  shape.clear();
  for (;;) {
    while (p < header.size() && (header[p] == ' ' || header[p] == ',')) ++p;
    if (p >= header.size()) return false;
    if (header[p] == ')') return true;
    if (header[p] < '0' || header[p] > '9') return false;
    size_t n = 0;
    while (p < header.size() && header[p] >= '0' && header[p] <= '9') {
      n = n * 10 + size_t(header[p] - '0');
      ++p;
    }
    shape.push_back(n);
  }
}

}  // namespace

bool read_npy(const std::string& path, NpyArray& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  const std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr char kMagic[] = "\x93NUMPY";
  constexpr size_t kMagicSize = sizeof(kMagic) - 1;
  if (file.size() < kMagicSize + 4 || std::memcmp(file.data(), kMagic, kMagicSize) != 0) return false;
  const uint8_t major = file[kMagicSize];
  size_t header_len = 0;
  size_t header_start = 0;
  if (major == 1) {
    header_len = size_t(file[8]) | size_t(file[9]) << 8;
    header_start = 10;
  } else if (major == 2 && file.size() >= 12) {
    header_len = size_t(file[8]) | size_t(file[9]) << 8 | size_t(file[10]) << 16 | size_t(file[11]) << 24;
    header_start = 12;
  } else {
    return false;
  }
  if (file.size() < header_start + header_len) return false;
  const std::string header(file.begin() + long(header_start), file.begin() + long(header_start + header_len));

  const size_t d = value_of(header, "descr");
  if (d == std::string::npos) return false;
  if (header.compare(d, 5, "'<f4'") == 0) {
    out.dtype = "<f4";
  } else if (header.compare(d, 5, "'<u4'") == 0) {
    out.dtype = "<u4";
  } else {
    return false;
  }
  const size_t f = value_of(header, "fortran_order");
  if (f == std::string::npos || header.compare(f, 5, "False") != 0) return false;
  if (!parse_shape(header, out.shape)) return false;

  size_t count = 1;
  for (size_t n : out.shape) count *= n;
  const size_t data_start = header_start + header_len;
  if (file.size() - data_start != count * 4) return false;
  out.bytes.assign(file.begin() + long(data_start), file.end());
  return true;
}

}  // namespace catmull::test
