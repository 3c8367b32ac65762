// The PLY reader (catmull/io/ply.h). The whole file is read into memory, the
// header is parsed into a list of elements, then the data section is walked
// once, element by element, by one of two readers (ASCII tokens or binary
// scalars of either byte order) behind the same interface. Every read is
// bounds-checked; every count taken from the file is checked against the
// bytes that are left before anything is reserved for it.
#include "catmull/io/ply.h"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace catmull::io {
namespace {

enum class Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

enum class ScalarType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// Size of one binary value, in bytes.
size_t scalar_size(ScalarType type) {
  switch (type) {
    case ScalarType::kInt8:
    case ScalarType::kUint8:
      return 1;
    case ScalarType::kInt16:
    case ScalarType::kUint16:
      return 2;
    case ScalarType::kInt32:
    case ScalarType::kUint32:
    case ScalarType::kFloat32:
      return 4;
    case ScalarType::kFloat64:
      return 8;
  }
  return 1;
}

bool is_integer(ScalarType type) {
  return type != ScalarType::kFloat32 && type != ScalarType::kFloat64;
}

bool parse_scalar_type(std::string_view name, ScalarType& type) {
  struct Entry {
    std::string_view name;
    ScalarType type;
  };
  static constexpr std::array<Entry, 16> kTypes = {{
      {"char", ScalarType::kInt8},
      {"int8", ScalarType::kInt8},
      {"uchar", ScalarType::kUint8},
      {"uint8", ScalarType::kUint8},
      {"short", ScalarType::kInt16},
      {"int16", ScalarType::kInt16},
      {"ushort", ScalarType::kUint16},
      {"uint16", ScalarType::kUint16},
      {"int", ScalarType::kInt32},
      {"int32", ScalarType::kInt32},
      {"uint", ScalarType::kUint32},
      {"uint32", ScalarType::kUint32},
      {"float", ScalarType::kFloat32},
      {"float32", ScalarType::kFloat32},
      {"double", ScalarType::kFloat64},
      {"float64", ScalarType::kFloat64},
  }};
  for (const Entry& entry : kTypes) {
    if (entry.name == name) {
      type = entry.type;
      return true;
    }
  }
  return false;
}

// What a vertex property feeds in the mesh.
enum Slot : int {
  kSlotX,
  kSlotY,
  kSlotZ,
  kSlotNx,
  kSlotNy,
  kSlotNz,
  kSlotRed,
  kSlotGreen,
  kSlotBlue,
  kSlotAlpha,
  kSlotU,
  kSlotV,
  kSlotCount,
  kSlotNone = kSlotCount,
};

Slot vertex_slot(std::string_view name) {
  struct Entry {
    std::string_view name;
    Slot slot;
  };
  static constexpr std::array<Entry, 22> kNames = {{
      {"x", kSlotX},
      {"y", kSlotY},
      {"z", kSlotZ},
      {"nx", kSlotNx},
      {"ny", kSlotNy},
      {"nz", kSlotNz},
      {"red", kSlotRed},
      {"green", kSlotGreen},
      {"blue", kSlotBlue},
      {"alpha", kSlotAlpha},
      {"diffuse_red", kSlotRed},
      {"diffuse_green", kSlotGreen},
      {"diffuse_blue", kSlotBlue},
      {"diffuse_alpha", kSlotAlpha},
      {"u", kSlotU},
      {"v", kSlotV},
      {"s", kSlotU},
      {"t", kSlotV},
      {"texture_u", kSlotU},
      {"texture_v", kSlotV},
      {"texture_s", kSlotU},
      {"texture_t", kSlotV},
  }};
  for (const Entry& entry : kNames) {
    if (entry.name == name) return entry.slot;
  }
  return kSlotNone;
}

struct Property {
  std::string name;
  ScalarType type = ScalarType::kFloat32;  // of the value, or of each list item
  bool is_list = false;
  ScalarType count_type = ScalarType::kUint8;  // lists only; always an integer type
};

struct Element {
  std::string name;
  uint64_t count = 0;  // records, as declared in the header
  std::vector<Property> properties;
};

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  size_t data_offset = 0;  // first byte after the end_header line
};

// Largest integer below which every integer is exact in a double; list
// counts and indices at or past it are refused before any cast.
constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53

// A file token as it may appear in a one-line message: at most 24 bytes,
// anything unprintable replaced by '?'.
std::string printable(std::string_view token) {
  constexpr size_t kMaxShown = 24;
  std::string out;
  for (char c : token.substr(0, kMaxShown)) {
    out += (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  if (token.size() > kMaxShown) out += "...";
  return out;
}

// Integers (the usual case: indices, counts) in full, anything else in the
// shortest form that round-trips.
std::string format_number(double value) {
  constexpr double kIntegerLimit = 1e18;  // within int64
  if (value == std::floor(value) && std::fabs(value) < kIntegerLimit) {
    return std::to_string(static_cast<int64_t>(value));
  }
  std::array<char, 32> buffer{};
  auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (ec != std::errc()) return "?";
  return std::string(buffer.data(), end);
}

std::string plural(const std::string& name) {
  if (name == "vertex") return "vertices";
  return name + "s";
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// Parses the header. On success fills `header` and returns an empty string;
// else returns the problem (without the path).
std::string parse_header(std::string_view data, Header& header) {
  size_t pos = 0;
  // Returns the next line without its terminator, advancing `pos` past it;
  // false at the end of the data.
  auto next_line = [&](std::string_view& line) {
    if (pos >= data.size()) return false;
    size_t eol = data.find('\n', pos);
    if (eol == std::string_view::npos) eol = data.size();
    line = data.substr(pos, eol - pos);
    pos = eol < data.size() ? eol + 1 : eol;
    return true;
  };

  std::string_view line;
  if (data.substr(0, 3) != "ply" || !next_line(line)) return "not a PLY file (no 'ply' magic)";
  {
    std::vector<std::string_view> words = split_words(line);
    if (words.size() != 1 || words[0] != "ply") return "not a PLY file (no 'ply' magic)";
  }

  bool have_format = false;
  while (next_line(line)) {
    std::vector<std::string_view> words = split_words(line);
    if (words.empty()) continue;
    std::string_view keyword = words[0];
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      if (!have_format) return "header has no format line";
      header.data_offset = pos;
      return {};
    }
    if (keyword == "format") {
      if (words.size() != 3) return "bad format line '" + printable(line) + "'";
      if (have_format) return "header has two format lines";
      if (words[1] == "ascii") {
        header.format = Format::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = Format::kBinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.format = Format::kBinaryBigEndian;
      } else {
        return "unknown format '" + printable(words[1]) + "'";
      }
      if (words[2] != "1.0" && words[2] != "1") {
        return "unsupported PLY version '" + printable(words[2]) + "' (only 1.0)";
      }
      have_format = true;
    } else if (keyword == "element") {
      if (words.size() != 3) return "bad element line '" + printable(line) + "'";
      Element element;
      element.name = std::string(words[1]);
      std::string_view count = words[2];
      auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(), element.count);
      if (ec != std::errc() || end != count.data() + count.size()) {
        return "bad count '" + printable(count) + "' for element '" + printable(words[1]) + "'";
      }
      for (const Element& other : header.elements) {
        if (other.name == element.name && (element.name == "vertex" || element.name == "face")) {
          return "header has two '" + element.name + "' elements";
        }
      }
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) return "property before any element";
      Property property;
      if (words.size() == 3) {
        if (!parse_scalar_type(words[1], property.type)) {
          return "unknown property type '" + printable(words[1]) + "'";
        }
        property.name = std::string(words[2]);
      } else if (words.size() == 5 && words[1] == "list") {
        if (!parse_scalar_type(words[2], property.count_type) || !is_integer(property.count_type)) {
          return "bad list count type '" + printable(words[2]) + "'";
        }
        if (!parse_scalar_type(words[3], property.type)) {
          return "unknown property type '" + printable(words[3]) + "'";
        }
        property.is_list = true;
        property.name = std::string(words[4]);
      } else {
        return "bad property line '" + printable(line) + "'";
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      return "unknown header line '" + printable(line) + "'";
    }
  }
  return "header has no end_header line";
}

// kBad: a token that is not a number (ASCII); kBadCount: a list count that
// is negative, fractional or absurd.
enum class ReadStatus { kOk, kEnd, kBad, kBadCount };

// Binary values of either byte order; reads never pass `end`.
class BinaryReader {
 public:
  BinaryReader(const unsigned char* begin, const unsigned char* end, bool big_endian)
      : pos_(begin), end_(end), swap_(big_endian != (std::endian::native == std::endian::big)) {}

  ReadStatus read(ScalarType type, double& value) {
    size_t size = scalar_size(type);
    if (static_cast<size_t>(end_ - pos_) < size) return ReadStatus::kEnd;
    std::array<unsigned char, 8> bytes{};
    std::memcpy(bytes.data(), pos_, size);
    pos_ += size;
    if (swap_) std::reverse(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size));
    value = decode(type, bytes.data());
    return ReadStatus::kOk;
  }

  // Skips `n` values of `type`.
  ReadStatus skip(ScalarType type, uint64_t n) {
    size_t size = scalar_size(type);
    uint64_t left = static_cast<uint64_t>(end_ - pos_);
    if (n > left / size) return ReadStatus::kEnd;
    pos_ += n * size;
    return ReadStatus::kOk;
  }

  // Upper bound on the records of an element that the remaining bytes can
  // hold, given that each takes at least `min_bytes` (scalars plus list
  // counts) and `min_values` values.
  uint64_t max_records(uint64_t min_bytes, uint64_t /*min_values*/) const {
    uint64_t left = static_cast<uint64_t>(end_ - pos_);
    return min_bytes == 0 ? std::numeric_limits<uint64_t>::max() : left / min_bytes;
  }

  // Binary sizes are exact: a record count the file cannot hold is refused
  // before anything is read.
  static constexpr bool kRefuseOversizedCounts = true;

  std::string_view last_token() const { return {}; }

 private:
  static double decode(ScalarType type, const unsigned char* bytes) {
    switch (type) {
      case ScalarType::kInt8:
        return load<int8_t>(bytes);
      case ScalarType::kUint8:
        return load<uint8_t>(bytes);
      case ScalarType::kInt16:
        return load<int16_t>(bytes);
      case ScalarType::kUint16:
        return load<uint16_t>(bytes);
      case ScalarType::kInt32:
        return load<int32_t>(bytes);
      case ScalarType::kUint32:
        return load<uint32_t>(bytes);
      case ScalarType::kFloat32:
        return load<float>(bytes);
      case ScalarType::kFloat64:
        return load<double>(bytes);
    }
    return 0.0;
  }

  template <class T>
  static double load(const unsigned char* bytes) {
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return static_cast<double>(value);
  }

  const unsigned char* pos_;
  const unsigned char* end_;
  bool swap_;  // file byte order differs from the host's
};

// Whitespace-separated ASCII numbers; record boundaries (lines) are not
// significant. Accepts an optional sign and "nan" / "inf" / "infinity".
class AsciiReader {
 public:
  AsciiReader(const char* begin, const char* end) : pos_(begin), end_(end) {}

  ReadStatus read(ScalarType /*type*/, double& value) {
    while (pos_ < end_ && is_space(*pos_)) ++pos_;
    if (pos_ == end_) return ReadStatus::kEnd;
    const char* start = pos_;
    while (pos_ < end_ && !is_space(*pos_)) ++pos_;
    token_ = std::string_view(start, static_cast<size_t>(pos_ - start));
    // from_chars takes a leading '-' but not '+'.
    const char* first = start;
    if (*first == '+' && pos_ - first > 1 && first[1] != '-') ++first;
    auto [end, ec] = std::from_chars(first, pos_, value);
    if (end != pos_ || (ec != std::errc() && ec != std::errc::result_out_of_range)) {
      return ReadStatus::kBad;
    }
    if (ec == std::errc::result_out_of_range) value = out_of_range_value(token_);
    return ReadStatus::kOk;
  }

  ReadStatus skip(ScalarType type, uint64_t n) {
    double ignored = 0.0;
    for (uint64_t i = 0; i < n; ++i) {
      ReadStatus status = read(type, ignored);
      if (status != ReadStatus::kOk) return status;
    }
    return ReadStatus::kOk;
  }

  // Each value takes at least one character and a separator (the last one
  // may end the file).
  uint64_t max_records(uint64_t /*min_bytes*/, uint64_t min_values) const {
    uint64_t left = static_cast<uint64_t>(end_ - pos_);
    return min_values == 0 ? std::numeric_limits<uint64_t>::max() : (left + 1) / (2 * min_values);
  }

  // An ASCII count past what the file holds is reported when the data runs
  // out (reservations are capped by max_records).
  static constexpr bool kRefuseOversizedCounts = false;

  std::string_view last_token() const { return token_; }

 private:
  // from_chars leaves the value unset when it overflows or underflows a
  // double: gives +-inf or +-0 by the decimal exponent of the leading digit.
  static double out_of_range_value(std::string_view text) {
    bool negative = !text.empty() && text[0] == '-';
    if (!text.empty() && (text[0] == '-' || text[0] == '+')) text.remove_prefix(1);
    int64_t lead = 0;  // decimal exponent of the leading nonzero digit, plus one
    bool seen_digit = false;
    bool after_point = false;
    size_t i = 0;
    for (; i < text.size() && text[i] != 'e' && text[i] != 'E'; ++i) {
      char c = text[i];
      if (c == '.') {
        after_point = true;
      } else if (!seen_digit && c == '0') {
        if (after_point) --lead;
      } else if (!seen_digit) {
        seen_digit = true;
        if (!after_point) ++lead;
      } else if (!after_point) {
        lead = std::min<int64_t>(lead + 1, kExponentCap);
      }
    }
    int64_t exponent = 0;
    if (i + 1 < text.size()) {
      size_t j = i + 1;
      bool negative_exponent = text[j] == '-';
      if (text[j] == '-' || text[j] == '+') ++j;
      for (; j < text.size(); ++j) {
        exponent = std::min<int64_t>(exponent * 10 + (text[j] - '0'), kExponentCap);
      }
      if (negative_exponent) exponent = -exponent;
    }
    double magnitude = lead + exponent > 0 ? std::numeric_limits<double>::infinity() : 0.0;
    return negative ? -magnitude : magnitude;
  }

  // Caps on decimal exponents while classifying: far past double's range.
  static constexpr int64_t kExponentCap = int64_t{1} << 40;

  const char* pos_;
  const char* end_;
  std::string_view token_;  // the last token read, for messages
};

// sRGB-encoded 8-bit value to linear [0, 1] (IEC 61966-2-1 curve).
float srgb8_to_linear(double encoded) {
  static const std::array<float, 256> kTable = [] {
    std::array<float, 256> table{};
    for (int i = 0; i < 256; ++i) {
      double c = i / 255.0;
      table[static_cast<size_t>(i)] =
          static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return table;
  }();
  if (!(encoded > 0.0)) return 0.0f;  // also NaN
  if (encoded >= 255.0) return 1.0f;
  return kTable[static_cast<size_t>(std::lround(encoded))];
}

// Double to float without undefined behaviour: finite values past the float
// range become infinities, as an IEEE conversion would give.
float to_float(double value) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (value > kMax) return std::numeric_limits<float>::infinity();
  if (value < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(value);
}

// A colour channel: integer types are 8-bit (sRGB-encoded, alpha linear),
// float types linear as they are.
float color_channel(double value, bool integer, bool is_alpha) {
  if (!integer) return to_float(value);
  if (is_alpha) return static_cast<float>(std::clamp(value, 0.0, 255.0) / 255.0);
  return srgb8_to_linear(value);
}

// Walks the data section, filling the mesh.
template <class Reader>
class DataParser {
 public:
  DataParser(Reader reader, const Header& header, const std::string& path, Mesh& mesh)
      : reader_(std::move(reader)), header_(header), path_(path), mesh_(mesh) {}

  Result<void> parse() {
    for (const Element& element : header_.elements) {
      if (element.name == "vertex") {
        vertex_count_ = element.count;
      }
    }
    for (const Element& element : header_.elements) {
      Result<void> done = element.name == "vertex" ? read_vertices(element)
                          : element.name == "face" ? read_faces(element)
                                                   : skip_element(element);
      if (!done) return done;
    }
    return {};
  }

 private:
  Error fail(const std::string& what) const { return make_error(path_ + ": " + what); }

  Error truncated(const Element& element, uint64_t read) const {
    return fail("truncated " + element.name + " data (read " + std::to_string(read) + " of " +
                std::to_string(element.count) + " " + plural(element.name) + ")");
  }

  // The error for a read that did not give kOk, in record `index`.
  Error read_error(ReadStatus status, const Element& element, uint64_t index) const {
    if (status == ReadStatus::kEnd) return truncated(element, index);
    if (status == ReadStatus::kBadCount) {
      return fail(element.name + " " + std::to_string(index) + " has a bad list count (" +
                  format_number(bad_count_) + ")");
    }
    return fail("bad number '" + printable(reader_.last_token()) + "' in " + element.name +
                " data (" + element.name + " " + std::to_string(index) + ")");
  }

  // Checks the declared count against what the rest of the file can hold;
  // returns the number of records it is safe to reserve for.
  Result<uint64_t> check_count(const Element& element) const {
    uint64_t min_bytes = 0;
    uint64_t min_values = 0;
    min_record_size(element, min_bytes, min_values);
    uint64_t max_records = reader_.max_records(min_bytes, min_values);
    if (Reader::kRefuseOversizedCounts && element.count > max_records) {
      return fail(element.name + " count " + std::to_string(element.count) +
                  " is more than the rest of the file can hold (at most " +
                  std::to_string(max_records) + " " + plural(element.name) + " of at least " +
                  std::to_string(min_bytes) + " bytes): truncated or corrupt file");
    }
    return std::min(element.count, max_records);
  }

  // The least a record of `element` takes: its scalars and list counts, with
  // every list empty.
  static void min_record_size(const Element& element, uint64_t& bytes, uint64_t& values) {
    for (const Property& property : element.properties) {
      bytes += scalar_size(property.is_list ? property.count_type : property.type);
      ++values;
    }
  }

  // Reads a list count as a non-negative integer.
  ReadStatus read_list_count(const Property& property, uint64_t& count) {
    double value = 0.0;
    ReadStatus status = reader_.read(property.count_type, value);
    if (status != ReadStatus::kOk) return status;
    if (!(value >= 0.0 && value < kMaxExactInteger) || value != std::floor(value)) {
      bad_count_ = value;
      return ReadStatus::kBadCount;
    }
    count = static_cast<uint64_t>(value);
    return ReadStatus::kOk;
  }

  Result<void> skip_element(const Element& element) {
    Result<uint64_t> checked = check_count(element);
    if (!checked.ok()) return checked.error();
    bool fixed_size = std::none_of(element.properties.begin(), element.properties.end(),
                                   [](const Property& p) { return p.is_list; });
    if (element.properties.empty()) return {};
    if (fixed_size && Reader::kRefuseOversizedCounts) {
      // Already checked to fit: skip all records at once.
      for (const Property& property : element.properties) {
        if (reader_.skip(property.type, element.count) != ReadStatus::kOk) {
          return truncated(element, 0);
        }
      }
      return {};
    }
    for (uint64_t i = 0; i < element.count; ++i) {
      for (const Property& property : element.properties) {
        uint64_t n = 1;
        if (property.is_list) {
          ReadStatus status = read_list_count(property, n);
          if (status != ReadStatus::kOk) return read_error(status, element, i);
        }
        ReadStatus status = reader_.skip(property.type, n);
        if (status != ReadStatus::kOk) return read_error(status, element, i);
      }
    }
    return {};
  }

  Result<void> read_vertices(const Element& element) {
    std::vector<Slot> slots(element.properties.size(), kSlotNone);
    std::array<bool, kSlotCount> present{};
    std::array<bool, kSlotCount> integer{};
    for (size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (property.is_list) continue;
      Slot slot = vertex_slot(property.name);
      if (slot == kSlotNone || present[slot]) continue;  // unknown, or a repeat: skipped
      slots[p] = slot;
      present[slot] = true;
      integer[slot] = is_integer(property.type);
    }
    bool has_normals = present[kSlotNx] && present[kSlotNy] && present[kSlotNz];
    bool has_colors = present[kSlotRed] && present[kSlotGreen] && present[kSlotBlue];
    bool has_uvs = present[kSlotU] && present[kSlotV];

    Result<uint64_t> checked = check_count(element);
    if (!checked.ok()) return checked.error();
    size_t reserve = static_cast<size_t>(checked.value());
    mesh_.positions.reserve(reserve);
    if (has_normals) mesh_.normals.reserve(reserve);
    if (has_colors) mesh_.colors.reserve(reserve);
    if (has_uvs) mesh_.uvs.reserve(reserve);

    std::array<double, kSlotCount> values{};
    for (uint64_t i = 0; i < element.count; ++i) {
      values.fill(0.0);
      for (size_t p = 0; p < element.properties.size(); ++p) {
        const Property& property = element.properties[p];
        ReadStatus status = ReadStatus::kOk;
        if (property.is_list) {
          uint64_t n = 0;
          status = read_list_count(property, n);
          if (status == ReadStatus::kOk) status = reader_.skip(property.type, n);
        } else {
          double value = 0.0;
          status = reader_.read(property.type, value);
          if (slots[p] != kSlotNone) values[slots[p]] = value;
        }
        if (status != ReadStatus::kOk) return read_error(status, element, i);
      }
      mesh_.positions.emplace_back(to_float(values[kSlotX]), to_float(values[kSlotY]),
                                   to_float(values[kSlotZ]));
      if (has_normals) {
        mesh_.normals.emplace_back(to_float(values[kSlotNx]), to_float(values[kSlotNy]),
                                   to_float(values[kSlotNz]));
      }
      if (has_colors) {
        float alpha = present[kSlotAlpha]
                          ? color_channel(values[kSlotAlpha], integer[kSlotAlpha], true)
                          : 1.0f;
        mesh_.colors.emplace_back(color_channel(values[kSlotRed], integer[kSlotRed], false),
                                  color_channel(values[kSlotGreen], integer[kSlotGreen], false),
                                  color_channel(values[kSlotBlue], integer[kSlotBlue], false),
                                  alpha);
      }
      if (has_uvs) mesh_.uvs.emplace_back(to_float(values[kSlotU]), to_float(values[kSlotV]));
    }
    return {};
  }

  Result<void> read_faces(const Element& element) {
    size_t list_index = element.properties.size();
    for (size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (property.name == "vertex_indices" || property.name == "vertex_index") {
        if (!property.is_list) return fail("face property '" + property.name + "' is not a list");
        list_index = p;
        break;
      }
    }
    if (list_index == element.properties.size()) {
      return fail("face element has no vertex_indices list");
    }

    Result<uint64_t> checked = check_count(element);
    if (!checked.ok()) return checked.error();
    // Room for one triangle per face that the rest of the file could hold
    // (the common case); larger polygons grow the vector.
    uint64_t triangle_bytes = 0;
    uint64_t triangle_values = 0;
    min_record_size(element, triangle_bytes, triangle_values);
    triangle_bytes += 3 * scalar_size(element.properties[list_index].type);
    triangle_values += 3;
    uint64_t triangles =
        std::min(checked.value(), reader_.max_records(triangle_bytes, triangle_values));
    mesh_.indices.reserve(static_cast<size_t>(triangles) * 3);

    for (uint64_t i = 0; i < element.count; ++i) {
      for (size_t p = 0; p < element.properties.size(); ++p) {
        const Property& property = element.properties[p];
        uint64_t n = 1;
        if (property.is_list) {
          ReadStatus status = read_list_count(property, n);
          if (status != ReadStatus::kOk) return read_error(status, element, i);
        }
        if (p != list_index) {
          ReadStatus status = reader_.skip(property.type, n);
          if (status != ReadStatus::kOk) return read_error(status, element, i);
          continue;
        }
        Result<void> polygon = read_polygon(element, property, i, n);
        if (!polygon.ok()) return polygon;
      }
    }
    return {};
  }

  // Reads the n indices of face `face` and appends its fan (0, k, k + 1);
  // faces with fewer than three vertices add nothing.
  Result<void> read_polygon(const Element& element, const Property& property, uint64_t face,
                            uint64_t n) {
    if (Reader::kRefuseOversizedCounts && n > reader_.max_records(scalar_size(property.type), 1)) {
      return truncated(element, face);
    }
    uint32_t first = 0;
    uint32_t previous = 0;
    for (uint64_t k = 0; k < n; ++k) {
      double value = 0.0;
      ReadStatus status = reader_.read(property.type, value);
      if (status != ReadStatus::kOk) return read_error(status, element, face);
      if (std::isnan(value) || value != std::floor(value)) {
        return fail("face " + std::to_string(face) + " has a non-integer vertex index (" +
                    format_number(value) + ")");
      }
      if (value < 0.0) {
        return fail("face " + std::to_string(face) + " has a negative vertex index (" +
                    format_number(value) + ")");
      }
      if (value >= static_cast<double>(vertex_count_)) {
        return fail("face " + std::to_string(face) + " has vertex index " + format_number(value) +
                    " out of range (" + std::to_string(vertex_count_) + " vertices)");
      }
      uint32_t index = static_cast<uint32_t>(value);  // < vertex_count_ <= 2^32 - 1
      if (k == 0) {
        first = index;
      } else if (k >= 2) {
        mesh_.indices.push_back(first);
        mesh_.indices.push_back(previous);
        mesh_.indices.push_back(index);
      }
      previous = index;
    }
    return {};
  }

  Reader reader_;
  const Header& header_;
  const std::string& path_;
  Mesh& mesh_;
  uint64_t vertex_count_ = 0;  // declared in the header; indices must be below it
  double bad_count_ = 0.0;     // the last list count refused, for messages
};

// Reads the whole file into `data`; false, with the problem in `error`, on failure.
bool read_file(const std::string& path, std::string& data, std::string& error) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    error = "is a directory, not a PLY file";
    return false;
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    error = std::filesystem::exists(path, ec) ? "cannot open file (unreadable)"
                                              : "cannot open file (no such file)";
    return false;
  }
  file.seekg(0, std::ios::end);
  std::streamoff size = file.tellg();
  if (size < 0) {
    error = "cannot read file";
    return false;
  }
  file.seekg(0, std::ios::beg);
  data.resize(static_cast<size_t>(size));
  file.read(data.data(), size);
  if (file.gcount() != size) {
    error = "cannot read file (read error)";
    return false;
  }
  return true;
}

Result<Mesh> read_ply_unguarded(const std::string& path) {
  std::string data;
  std::string problem;
  if (!read_file(path, data, problem)) return make_error(path + ": " + problem);
  if (data.empty()) return make_error(path + ": empty file");

  Header header;
  problem = parse_header(data, header);
  if (!problem.empty()) return make_error(path + ": " + problem);

  const Element* vertex = nullptr;
  for (const Element& element : header.elements) {
    if (element.name == "vertex") vertex = &element;
  }
  if (vertex == nullptr) return make_error(path + ": no vertex element");
  for (std::string_view axis : {"x", "y", "z"}) {
    if (std::none_of(vertex->properties.begin(), vertex->properties.end(),
                     [&](const Property& p) { return !p.is_list && p.name == axis; })) {
      return make_error(path + ": vertex element has no " + std::string(axis) +
                        " property (x, y, z are required)");
    }
  }
  if (vertex->count > std::numeric_limits<uint32_t>::max()) {
    return make_error(path + ": vertex count " + std::to_string(vertex->count) +
                      " is more than 32-bit indices can address");
  }

  Mesh mesh;
  mesh.name = std::filesystem::path(path).stem().string();
  Result<void> parsed;
  if (header.format == Format::kAscii) {
    AsciiReader reader(data.data() + header.data_offset, data.data() + data.size());
    parsed = DataParser<AsciiReader>(reader, header, path, mesh).parse();
  } else {
    const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
    BinaryReader reader(bytes + header.data_offset, bytes + data.size(),
                        header.format == Format::kBinaryBigEndian);
    parsed = DataParser<BinaryReader>(reader, header, path, mesh).parse();
  }
  if (!parsed.ok()) return parsed.error();
  return mesh;
}

}  // namespace

Result<Mesh> read_ply(const std::string& path) {
  // Every allocation is bounded by the file's size, but a file larger than
  // memory (or its mesh) must still give an error, not an exception.
  try {
    return read_ply_unguarded(path);
  } catch (const std::bad_alloc&) {
    return make_error(path + ": out of memory while reading the file");
  } catch (const std::length_error&) {
    return make_error(path + ": file too large to read");
  }
}

}  // namespace catmull::io
