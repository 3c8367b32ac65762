// The model importer (catmull/io/model.h), on top of assimp.
//
// One import, in order:
//  1. assimp reads the file with no post-processing, under a process-wide
//     lock, while a log stream collects what it warns about (that is where
//     assimp says what it dropped).
//  2. Sanitise, on assimp's own scene, before any post-processing step sees
//     it: faces with out-of-range indices or non-finite positions are
//     removed and counted, point and line primitives removed and counted,
//     zero or non-finite normals repaired. Post-processing steps index
//     without checks (and sort positions), so they must never see either.
//  3. Post-processing: triangulate, join identical vertices, tangents when a
//     material has a normal map. No aiProcess_PreTransformVertices (step 5
//     flattens, keeping the instance order triangle ids need), and no
//     aiProcess_FlipUVs: it runs before the tangent step, which would then
//     compute bitangents pointing down the image while glTF's TANGENT (as
//     assimp reads it) points up. The same flip, v' = 1 - v, is applied in
//     step 5 instead, after tangents were computed in assimp's v-up space.
//  4. Materials and textures (each image decoded once, one Texture per
//     image and colour space).
//  5. Flatten the node hierarchy (explicit stack, each node once, depth
//     limited) into world-space meshes; cameras from their nodes.
// glTF 2.0 files are also read as JSON here, for the two things assimp
// 5.2 hides: whether a camera has a zfar (assimp substitutes 100), and how
// many triangles a primitive had before assimp dropped the ones with
// out-of-range indices (it only logs that it did).
#include <assimp/DefaultIOSystem.h>
#include <assimp/GltfMaterial.h>
#include <assimp/commonMetaData.h>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <assimp/LogStream.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "catmull/io/model.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include "catmull/camera.h"
#include "catmull/texture.h"

namespace catmull::io {
namespace {

namespace fs = std::filesystem;

// Deeper node hierarchies are cut there (with a warning): no real model
// nests a thousand levels, and the explicit stack keeps deeper ones from
// exhausting anything but this limit.
constexpr int kMaxNodeDepth = 1024;
// Largest JSON text read from a glTF file (the .gltf or the .glb's JSON
// chunk), in bytes.
constexpr uint64_t kMaxGltfJsonBytes = 256ull << 20;
// Largest PLY header read to find the colour properties' type, in bytes.
constexpr size_t kMaxPlyHeaderBytes = 64 << 10;
// A normal with squared length below this is treated as zero.
constexpr float kMinNormalLength2 = 1e-20f;
// glTF sampler filters (OpenGL enums).
constexpr int kGlNearest = 9728;
constexpr int kGlLinear = 9729;
constexpr int kGlNearestMipmapNearest = 9984;
constexpr int kGlLinearMipmapNearest = 9985;
constexpr int kGlNearestMipmapLinear = 9986;
constexpr int kGlLinearMipmapLinear = 9987;

// ---- small helpers --------------------------------------------------------------

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return s;
}

std::string extension_of(const std::string& path) {
  return lower(fs::path(path).extension().string());
}

bool finite(const aiVector3D& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// IEC 61966-2-1 decoding of one channel in [0, 1], in double, rounded once.
float srgb_to_linear(float encoded) {
  const double c = std::clamp(static_cast<double>(encoded), 0.0, 1.0);
  return static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

// Newell's normal of a polygon (twice its area, counter-clockwise front);
// for a triangle, the cross product of its edges.
aiVector3D newell_normal(const aiMesh& mesh, const aiFace& face) {
  aiVector3D n(0.0f, 0.0f, 0.0f);
  for (unsigned k = 0; k < face.mNumIndices; ++k) {
    const aiVector3D& a = mesh.mVertices[face.mIndices[k]];
    const aiVector3D& b = mesh.mVertices[face.mIndices[(k + 1) % face.mNumIndices]];
    n.x += (a.y - b.y) * (a.z + b.z);
    n.y += (a.z - b.z) * (a.x + b.x);
    n.z += (a.x - b.x) * (a.y + b.y);
  }
  return n;
}

// ---- warnings ---------------------------------------------------------------------

// Collects warning lines in first-seen order, merging repeats.
class Warnings {
 public:
  explicit Warnings(std::string file) : file_(std::move(file)) {}
  void add(const std::string& message) {
    auto [it, inserted] = index_.try_emplace(message, lines_.size());
    if (inserted) {
      lines_.push_back({message, 1});
    } else {
      ++lines_[it->second].count;
    }
  }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    out.reserve(lines_.size());
    for (const Line& line : lines_) {
      out.push_back(file_ + ": " + line.text +
                    (line.count > 1 ? " (" + std::to_string(line.count) + " times)" : ""));
    }
    return out;
  }

 private:
  struct Line {
    std::string text;
    int count = 0;
  };
  std::string file_;
  std::vector<Line> lines_;
  std::unordered_map<std::string, size_t> index_;
};

// ---- assimp's log, captured during one import -------------------------------------

// Every import holds this lock: assimp's DefaultLogger is process-wide.
std::mutex& import_mutex() {
  static std::mutex m;
  return m;
}

class CaptureStream : public Assimp::LogStream {
 public:
  explicit CaptureStream(std::vector<std::string>* out) : out_(out) {}
  // Lines look like "Warn,  T0: text\n" (severity, thread): keep the text.
  void write(const char* message) override {
    std::string_view s(message);
    const size_t colon = s.find(": ");
    if (colon != std::string_view::npos && (s.starts_with("Warn,") || s.starts_with("Error,") ||
                                            s.starts_with("Info,") || s.starts_with("Debug,"))) {
      s.remove_prefix(colon + 2);
    }
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.remove_suffix(1);
    out_->emplace_back(s);
  }

 private:
  std::vector<std::string>* out_;
};

// Attaches a CaptureStream for warnings and errors to assimp's logger (made
// for the occasion when the program has none) and detaches it on scope exit.
class LogCapture {
 public:
  explicit LogCapture(std::vector<std::string>* out) : stream_(out) {
    if (Assimp::DefaultLogger::isNullLogger()) {
      Assimp::DefaultLogger::create("", Assimp::Logger::NORMAL, 0);
      created_ = true;
    }
    Assimp::DefaultLogger::get()->attachStream(&stream_, kSeverity);
  }
  ~LogCapture() {
    Assimp::DefaultLogger::get()->detachStream(&stream_, kSeverity);
    if (created_) Assimp::DefaultLogger::kill();
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;

 private:
  static constexpr unsigned kSeverity = Assimp::Logger::Warn | Assimp::Logger::Err;
  CaptureStream stream_;
  bool created_ = false;
};

// assimp messages that say nothing about the model (its own bookkeeping).
bool is_noise(const std::string& message) {
  return message.starts_with("ScenePreprocessor:") ||
         message == "OBJ: No object detected to attach a new mesh instance.";
}

constexpr std::string_view kAssimpDroppedFaces =
    "Some faces had out-of-range indices. Those faces were dropped.";
constexpr std::string_view kObjMissingMaterial = "OBJ: failed to locate material ";

// Files are opened as named, else with '\' read as '/' (paths written on
// Windows, as in MTL libraries and OBJ mtllib lines).
class SlashTolerantIOSystem : public Assimp::DefaultIOSystem {
 public:
  bool Exists(const char* file) const override {
    return DefaultIOSystem::Exists(file) ||
           (has_backslash(file) && DefaultIOSystem::Exists(fixed(file).c_str()));
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    Assimp::IOStream* stream = DefaultIOSystem::Open(file, mode);
    if (stream == nullptr && has_backslash(file))
      stream = DefaultIOSystem::Open(fixed(file).c_str(), mode);
    return stream;
  }

 private:
  static bool has_backslash(const char* file) {
    return file != nullptr && std::strchr(file, '\\') != nullptr;
  }
  static std::string fixed(const char* file) {
    std::string s(file);
    std::replace(s.begin(), s.end(), '\\', '/');
    return s;
  }
};

// ---- a small JSON reader (glTF 2.0: cameras and primitive sizes) ------------------

struct JsonValue {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };
  Kind kind = Kind::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string text;
  std::vector<JsonValue> items;   // array elements, or object member values
  std::vector<std::string> keys;  // object member names, parallel to items

  const JsonValue* get(std::string_view key) const {
    if (kind != Kind::kObject) return nullptr;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) return &items[i];
    }
    return nullptr;
  }
  const JsonValue* at(size_t i) const {
    return kind == Kind::kArray && i < items.size() ? &items[i] : nullptr;
  }
  std::optional<double> number_at(std::string_view key) const {
    const JsonValue* v = get(key);
    if (v == nullptr || v->kind != Kind::kNumber) return std::nullopt;
    return v->number;
  }
  std::string string_at(std::string_view key) const {
    const JsonValue* v = get(key);
    return v != nullptr && v->kind == Kind::kString ? v->text : std::string();
  }
};

// RFC 8259, depth-limited; strings keep \uXXXX escapes of the basic plane as
// UTF-8 (glTF's keys are ASCII; only a few values are ever looked at).
class JsonParser {
 public:
  explicit JsonParser(std::string_view text) : s_(text) {
    if (s_.starts_with("\xEF\xBB\xBF")) s_.remove_prefix(3);
  }
  bool parse(JsonValue& out) {
    if (!value(out, 0)) return false;
    skip_space();
    return pos_ == s_.size();
  }

 private:
  static constexpr int kMaxDepth = 256;

  void skip_space() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r'))
      ++pos_;
  }
  bool eat(char c) {
    skip_space();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool word(std::string_view w) {
    if (s_.substr(pos_, w.size()) != w) return false;
    pos_ += w.size();
    return true;
  }
  bool value(JsonValue& out, int depth) {
    if (depth > kMaxDepth) return false;
    skip_space();
    if (pos_ >= s_.size()) return false;
    const char c = s_[pos_];
    if (c == '{') {
      ++pos_;
      out.kind = JsonValue::Kind::kObject;
      if (eat('}')) return true;
      do {
        skip_space();
        std::string key;
        if (!string(key) || !eat(':')) return false;
        out.keys.push_back(std::move(key));
        out.items.emplace_back();
        if (!value(out.items.back(), depth + 1)) return false;
      } while (eat(','));
      return eat('}');
    }
    if (c == '[') {
      ++pos_;
      out.kind = JsonValue::Kind::kArray;
      if (eat(']')) return true;
      do {
        out.items.emplace_back();
        if (!value(out.items.back(), depth + 1)) return false;
      } while (eat(','));
      return eat(']');
    }
    if (c == '"') {
      out.kind = JsonValue::Kind::kString;
      return string(out.text);
    }
    if (word("true")) {
      out.kind = JsonValue::Kind::kBool;
      out.boolean = true;
      return true;
    }
    if (word("false")) {
      out.kind = JsonValue::Kind::kBool;
      return true;
    }
    if (word("null")) return true;
    out.kind = JsonValue::Kind::kNumber;
    const char* begin = s_.data() + pos_;
    const char* end = s_.data() + s_.size();
    if (*begin == '+') return false;
    const auto [ptr, ec] = std::from_chars(begin, end, out.number);
    if (ec != std::errc() && ec != std::errc::result_out_of_range) return false;
    if (ptr == begin) return false;
    pos_ += static_cast<size_t>(ptr - begin);
    return true;
  }
  bool string(std::string& out) {
    if (pos_ >= s_.size() || s_[pos_] != '"') return false;
    ++pos_;
    while (pos_ < s_.size()) {
      const char c = s_[pos_++];
      if (c == '"') return true;
      if (c != '\\') {
        out.push_back(c);
        continue;
      }
      if (pos_ >= s_.size()) return false;
      const char e = s_[pos_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          out.push_back(e);
          break;
        case 'b':
          out.push_back('\b');
          break;
        case 'f':
          out.push_back('\f');
          break;
        case 'n':
          out.push_back('\n');
          break;
        case 'r':
          out.push_back('\r');
          break;
        case 't':
          out.push_back('\t');
          break;
        case 'u': {
          if (pos_ + 4 > s_.size()) return false;
          unsigned code = 0;
          const auto [ptr, ec] = std::from_chars(s_.data() + pos_, s_.data() + pos_ + 4, code, 16);
          if (ec != std::errc() || ptr != s_.data() + pos_ + 4) return false;
          pos_ += 4;
          if (code < 0x80) {
            out.push_back(static_cast<char>(code));
          } else if (code < 0x800) {
            out.push_back(static_cast<char>(0xC0 | (code >> 6)));
            out.push_back(static_cast<char>(0x80 | (code & 0x3F)));
          } else {
            out.push_back(static_cast<char>(0xE0 | (code >> 12)));
            out.push_back(static_cast<char>(0x80 | ((code >> 6) & 0x3F)));
            out.push_back(static_cast<char>(0x80 | (code & 0x3F)));
          }
          break;
        }
        default:
          return false;
      }
    }
    return false;
  }

  std::string_view s_;
  size_t pos_ = 0;
};

uint32_t read_le32(const unsigned char* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

// The JSON of a .gltf, or the JSON chunk of a .glb; nullopt when unreadable.
std::optional<JsonValue> read_gltf_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::array<unsigned char, 20> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  const auto got = static_cast<size_t>(in.gcount());
  std::string text;
  if (got == head.size() && std::memcmp(head.data(), "glTF", 4) == 0) {
    const uint32_t chunk_length = read_le32(head.data() + 12);
    if (std::memcmp(head.data() + 16, "JSON", 4) != 0 || chunk_length > kMaxGltfJsonBytes)
      return std::nullopt;
    text.resize(chunk_length);
    in.read(text.data(), static_cast<std::streamsize>(chunk_length));
    if (static_cast<uint32_t>(in.gcount()) != chunk_length) return std::nullopt;
  } else {
    std::error_code ec;
    const uintmax_t size = fs::file_size(path, ec);
    if (ec || size > kMaxGltfJsonBytes) return std::nullopt;
    text.assign(reinterpret_cast<const char*>(head.data()), got);
    text.resize(static_cast<size_t>(size));
    in.read(text.data() + got, static_cast<std::streamsize>(size - got));
    if (static_cast<uintmax_t>(in.gcount()) != size - got) return std::nullopt;
  }
  JsonValue root;
  if (!JsonParser(text).parse(root) || root.kind != JsonValue::Kind::kObject) return std::nullopt;
  return root;
}

struct GltfCamera {
  bool perspective = true;
  std::optional<double> yfov;  // radians (perspective)
  std::optional<double> ymag;  // half the view volume's height (orthographic)
  std::optional<double> znear;
  std::optional<double> zfar;  // absent: infinite (perspective)
};

struct GltfInfo {
  std::vector<GltfCamera> cameras;  // as cameras[]
  // Triangles each primitive declares, in (mesh, primitive) order: assimp's
  // aiMesh order. nullopt for point and line modes.
  std::vector<std::optional<uint64_t>> primitive_triangles;
};

GltfInfo gltf_info(const JsonValue& root) {
  GltfInfo info;
  if (const JsonValue* cameras = root.get("cameras");
      cameras && cameras->kind == JsonValue::Kind::kArray) {
    for (const JsonValue& c : cameras->items) {
      GltfCamera cam;
      cam.perspective = c.string_at("type") != "orthographic";
      if (const JsonValue* p = c.get(cam.perspective ? "perspective" : "orthographic")) {
        cam.yfov = p->number_at("yfov");
        cam.ymag = p->number_at("ymag");
        cam.znear = p->number_at("znear");
        cam.zfar = p->number_at("zfar");
      }
      info.cameras.push_back(cam);
    }
  }
  const JsonValue* accessors = root.get("accessors");
  auto accessor_count = [&](const JsonValue* index) -> std::optional<uint64_t> {
    if (index == nullptr || index->kind != JsonValue::Kind::kNumber || accessors == nullptr)
      return std::nullopt;
    const JsonValue* a = accessors->at(static_cast<size_t>(index->number));
    if (a == nullptr) return std::nullopt;
    const std::optional<double> count = a->number_at("count");
    if (!count || *count < 0) return std::nullopt;
    return static_cast<uint64_t>(*count);
  };
  if (const JsonValue* meshes = root.get("meshes");
      meshes && meshes->kind == JsonValue::Kind::kArray) {
    for (const JsonValue& m : meshes->items) {
      const JsonValue* primitives = m.get("primitives");
      if (primitives == nullptr || primitives->kind != JsonValue::Kind::kArray) continue;
      for (const JsonValue& p : primitives->items) {
        const int mode = static_cast<int>(p.number_at("mode").value_or(4));
        std::optional<uint64_t> count = accessor_count(p.get("indices"));
        if (!p.get("indices")) {
          const JsonValue* attributes = p.get("attributes");
          count = accessor_count(attributes ? attributes->get("POSITION") : nullptr);
        }
        std::optional<uint64_t> triangles;
        if (count && mode == 4) triangles = *count / 3;
        if (count && (mode == 5 || mode == 6)) triangles = *count >= 3 ? *count - 2 : 0;
        info.primitive_triangles.push_back(triangles);
      }
    }
  }
  return info;
}

// ---- PLY: integer (sRGB-encoded) or float (linear) colours ------------------------

// True when the vertex element's red property is an integer type. assimp
// hands every colour over as a float in [0, 1], whatever the file stored.
bool ply_colors_are_integer(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string header(kMaxPlyHeaderBytes, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header.size()));
  header.resize(static_cast<size_t>(in.gcount()));
  static const std::set<std::string> kRed = {"red", "r", "diffuse_red"};
  static const std::set<std::string> kIntegerTypes = {"char",  "uchar",  "short", "ushort",
                                                      "int",   "uint",   "int8",  "uint8",
                                                      "int16", "uint16", "int32", "uint32"};
  bool in_vertex = false;
  size_t pos = 0;
  while (pos < header.size()) {
    size_t end = header.find('\n', pos);
    if (end == std::string::npos) end = header.size();
    std::string line = header.substr(pos, end - pos);
    pos = end + 1;
    std::vector<std::string> tokens;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      if (j > i) tokens.push_back(lower(line.substr(i, j - i)));
      i = j;
    }
    if (tokens.empty()) continue;
    if (tokens[0] == "end_header") break;
    if (tokens[0] == "element") in_vertex = tokens.size() > 1 && tokens[1] == "vertex";
    if (in_vertex && tokens[0] == "property" && tokens.size() == 3 && kRed.count(tokens[2])) {
      return kIntegerTypes.count(tokens[1]) > 0;
    }
  }
  return false;
}

// ---- reading material properties without trusting their stored size ---------------

const aiMaterialProperty* find_property(const aiMaterial& m, const char* key, unsigned type,
                                        unsigned index) {
  const aiMaterialProperty* prop = nullptr;
  if (aiGetMaterialProperty(&m, key, type, index, &prop) != AI_SUCCESS) return nullptr;
  return prop;
}

// An integer stored as int32, as a 1..4 byte buffer (glTF's booleans) or as
// a float. (aiGetMaterialInteger reads 4 bytes from a 1-byte buffer.)
std::optional<int> get_int(const aiMaterial& m, const char* key, unsigned type, unsigned index) {
  const aiMaterialProperty* p = find_property(m, key, type, index);
  if (p == nullptr || p->mData == nullptr || p->mDataLength == 0) return std::nullopt;
  if (p->mType == aiPTI_Float && p->mDataLength >= sizeof(float)) {
    float f = 0.0f;
    std::memcpy(&f, p->mData, sizeof f);
    return static_cast<int>(f);
  }
  if (p->mType == aiPTI_Integer || p->mType == aiPTI_Buffer) {
    const unsigned n = std::min(p->mDataLength, 4u);
    uint32_t v = 0;
    for (unsigned i = 0; i < n; ++i)
      v |= uint32_t(static_cast<unsigned char>(p->mData[i])) << (8 * i);
    return static_cast<int>(v);
  }
  return std::nullopt;
}

std::optional<float> get_float(const aiMaterial& m, const char* key, unsigned type,
                               unsigned index) {
  ai_real v = 0;
  if (find_property(m, key, type, index) == nullptr || m.Get(key, type, index, v) != AI_SUCCESS)
    return std::nullopt;
  return static_cast<float>(v);
}

// RGB or RGBA (alpha 1 when stored as RGB).
std::optional<glm::vec4> get_color(const aiMaterial& m, const char* key, unsigned type,
                                   unsigned index) {
  aiColor4D c;
  if (find_property(m, key, type, index) == nullptr || m.Get(key, type, index, c) != AI_SUCCESS)
    return std::nullopt;
  return glm::vec4(c.r, c.g, c.b, c.a);
}

std::optional<std::string> get_string(const aiMaterial& m, const char* key, unsigned type,
                                      unsigned index) {
  aiString s;
  if (m.Get(key, type, index, s) != AI_SUCCESS) return std::nullopt;
  return std::string(s.C_Str());
}

// ---- textures ----------------------------------------------------------------------

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, rows top to bottom
  std::string problem;        // why there is no image, when rgba is empty
};

Image decode_compressed(const unsigned char* bytes, size_t size) {
  Image img;
  if (size > static_cast<size_t>(std::numeric_limits<int>::max())) {
    img.problem = "image data too large";
    return img;
  }
  int channels = 0;
  stbi_uc* data =
      stbi_load_from_memory(bytes, static_cast<int>(size), &img.width, &img.height, &channels, 4);
  if (data == nullptr) {
    img.problem = std::string("cannot decode: ") + stbi_failure_reason();
    return img;
  }
  img.rgba.assign(data, data + size_t(img.width) * size_t(img.height) * 4);
  stbi_image_free(data);
  return img;
}

Image decode_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Image{0, 0, {}, "cannot open"};
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (bytes.empty()) return Image{0, 0, {}, "empty file"};
  return decode_compressed(bytes.data(), bytes.size());
}

Image decode_embedded(const aiTexture& t) {
  if (t.pcData == nullptr) return Image{0, 0, {}, "no data"};
  if (t.mHeight == 0)
    return decode_compressed(reinterpret_cast<const unsigned char*>(t.pcData), t.mWidth);
  Image img;
  if (t.mWidth > static_cast<unsigned>(kMaxTextureSide) ||
      t.mHeight > static_cast<unsigned>(kMaxTextureSide)) {
    img.problem = "too large";
    return img;
  }
  img.width = static_cast<int>(t.mWidth);
  img.height = static_cast<int>(t.mHeight);
  const size_t n = size_t(t.mWidth) * size_t(t.mHeight);
  img.rgba.resize(n * 4);
  for (size_t i = 0; i < n; ++i) {  // aiTexel is stored b, g, r, a
    img.rgba[i * 4 + 0] = t.pcData[i].r;
    img.rgba[i * 4 + 1] = t.pcData[i].g;
    img.rgba[i * 4 + 2] = t.pcData[i].b;
    img.rgba[i * 4 + 3] = t.pcData[i].a;
  }
  return img;
}

std::string percent_decoded(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    unsigned v = 0;
    if (s[i] == '%' && i + 2 < s.size() &&
        std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16).ptr == s.data() + i + 3) {
      out.push_back(static_cast<char>(v));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

// Decodes each image once and makes one Texture per (image, colour space).
class TextureTable {
 public:
  TextureTable(const aiScene& scene, fs::path folder, Scene& out, Warnings& warnings)
      : scene_(scene), folder_(std::move(folder)), out_(out), warnings_(warnings) {}

  // Index into Scene::textures, or -1 (with a warning) when the image is
  // missing or cannot be decoded.
  int get(const std::string& reference, ColorSpace space, const std::string& material) {
    const std::string key = resolve(reference);
    if (key.empty()) {
      warnings_.add("texture '" + reference + "' of material '" + material +
                    "' not found; the material colour is used");
      return -1;
    }
    const auto found = textures_.find({key, space});
    if (found != textures_.end()) return found->second;
    auto image_it = images_.find(key);
    if (image_it == images_.end()) image_it = images_.emplace(key, load(key)).first;
    const Image& img = image_it->second;
    int index = -1;
    std::string problem = img.problem;
    if (problem.empty() && (img.width > kMaxTextureSide || img.height > kMaxTextureSide)) {
      problem = std::to_string(img.width) + "x" + std::to_string(img.height) + " is larger than " +
                std::to_string(kMaxTextureSide) + " texels a side";
    }
    if (problem.empty()) {
      std::shared_ptr<const Texture> t =
          make_texture(img.width, img.height, img.rgba.data(), space);
      if (t) {
        index = static_cast<int>(out_.textures.size());
        out_.textures.push_back(std::move(t));
      } else {
        problem = "not a valid texture";
      }
    }
    if (index < 0) {
      warnings_.add("texture '" + reference + "' of material '" + material + "': " + problem +
                    "; the material colour is used");
    }
    textures_[{key, space}] = index;
    return index;
  }

 private:
  // "*N" for embedded textures, else the path of an existing file; empty
  // when neither.
  std::string resolve(const std::string& reference) {
    if (reference.empty()) return {};
    const auto [embedded, index] = scene_.GetEmbeddedTextureAndIndex(reference.c_str());
    if (embedded != nullptr) return "*" + std::to_string(index);
    std::vector<std::string> candidates = {reference};
    std::string slashed = reference;
    std::replace(slashed.begin(), slashed.end(), '\\', '/');
    if (slashed != reference) candidates.push_back(slashed);
    const std::string decoded = percent_decoded(slashed);
    if (decoded != slashed) candidates.push_back(decoded);
    for (const std::string& c : candidates) {
      const fs::path p = fs::path(c).is_absolute() ? fs::path(c) : folder_ / c;
      std::error_code ec;
      if (fs::is_regular_file(p, ec)) return p.lexically_normal().string();
    }
    return {};
  }
  Image load(const std::string& key) {
    if (key[0] == '*') {
      const int index = std::stoi(key.substr(1));
      return decode_embedded(*scene_.mTextures[index]);
    }
    return decode_file(key);
  }

  const aiScene& scene_;
  fs::path folder_;
  Scene& out_;
  Warnings& warnings_;
  std::map<std::string, Image> images_;
  std::map<std::pair<std::string, ColorSpace>, int> textures_;
};

// ---- materials -----------------------------------------------------------------------

struct MaterialContext {
  bool gltf2 = false;
  // Names of materials assimp made up (OBJ usemtl without a definition).
  std::set<std::string> invented;
  bool ignore_file_materials = false;  // PLY: no materials in the format
};

Wrap to_wrap(int mode) {
  switch (mode) {
    case aiTextureMapMode_Clamp:
    case aiTextureMapMode_Decal:
      return Wrap::kClampToEdge;
    case aiTextureMapMode_Mirror:
      return Wrap::kMirroredRepeat;
    default:
      return Wrap::kRepeat;
  }
}

// glTF's minFilter picks mipmapping; without one, a NEAREST magFilter asks
// for unfiltered texels; else the default (trilinear).
TextureFilter to_filter(std::optional<int> min_filter, std::optional<int> mag_filter,
                        TextureFilter fallback) {
  if (min_filter) {
    switch (*min_filter) {
      case kGlNearest:
      case kGlNearestMipmapNearest:
        return TextureFilter::kNearest;
      case kGlLinear:
      case kGlLinearMipmapNearest:
        return TextureFilter::kBilinear;
      case kGlNearestMipmapLinear:
      case kGlLinearMipmapLinear:
        return TextureFilter::kTrilinear;
      default:
        break;
    }
  }
  if (mag_filter && *mag_filter == kGlNearest) return TextureFilter::kNearest;
  if (mag_filter && *mag_filter == kGlLinear && min_filter) return TextureFilter::kBilinear;
  return fallback;
}

TextureRef texture_ref(const aiMaterial& m, aiTextureType type, ColorSpace space,
                       const std::string& name, TextureTable& table, Warnings& warnings) {
  TextureRef ref;
  aiString path;
  if (m.GetTextureCount(type) == 0 || m.Get(AI_MATKEY_TEXTURE(type, 0), path) != AI_SUCCESS)
    return ref;
  ref.texture = table.get(path.C_Str(), space, name);
  if (!ref.valid()) return ref;
  ref.texcoord = get_int(m, AI_MATKEY_UVWSRC(type, 0)).value_or(0);
  if (ref.texcoord != 0) {
    warnings.add("material '" + name + "' samples uv set " + std::to_string(ref.texcoord) +
                 "; only set 0 is imported");
  }
  ref.sampler.wrap_u =
      to_wrap(get_int(m, AI_MATKEY_MAPPINGMODE_U(type, 0)).value_or(aiTextureMapMode_Wrap));
  ref.sampler.wrap_v =
      to_wrap(get_int(m, AI_MATKEY_MAPPINGMODE_V(type, 0)).value_or(aiTextureMapMode_Wrap));
  ref.sampler.filter =
      to_filter(get_int(m, AI_MATKEY_GLTF_MAPPINGFILTER_MIN(type, 0)),
                get_int(m, AI_MATKEY_GLTF_MAPPINGFILTER_MAG(type, 0)), ref.sampler.filter);
  if (find_property(m, _AI_MATKEY_UVTRANSFORM_BASE, type, 0) != nullptr) {
    warnings.add("material '" + name +
                 "': texture transform (KHR_texture_transform or similar) ignored");
  }
  return ref;
}

Material convert_material(const aiMaterial& m, const MaterialContext& ctx, TextureTable& table,
                          Warnings& warnings) {
  Material mat;
  mat.name = get_string(m, AI_MATKEY_NAME).value_or("");
  if (ctx.ignore_file_materials || mat.name == AI_DEFAULT_MATERIAL_NAME ||
      ctx.invented.count(mat.name)) {
    return mat;  // made up by assimp: keep the renderer's default colour
  }
  const std::string label = mat.name.empty() ? "(unnamed)" : mat.name;
  mat.pbr = find_property(m, AI_MATKEY_METALLIC_FACTOR) != nullptr ||
            find_property(m, AI_MATKEY_ROUGHNESS_FACTOR) != nullptr;
  const float opacity = get_float(m, AI_MATKEY_OPACITY).value_or(1.0f);
  if (mat.pbr) {
    mat.base_color = get_color(m, AI_MATKEY_BASE_COLOR);
    if (!mat.base_color) mat.base_color = get_color(m, AI_MATKEY_COLOR_DIFFUSE);
    if (!mat.base_color) mat.base_color = glm::vec4(1.0f);  // glTF's default factor
    mat.metallic = get_float(m, AI_MATKEY_METALLIC_FACTOR).value_or(1.0f);
    mat.roughness = get_float(m, AI_MATKEY_ROUGHNESS_FACTOR).value_or(1.0f);
  } else {
    mat.base_color = get_color(m, AI_MATKEY_COLOR_DIFFUSE);
    if (mat.base_color) mat.base_color->a *= opacity;
    if (const auto ks = get_color(m, AI_MATKEY_COLOR_SPECULAR)) mat.specular = glm::vec3(*ks);
    mat.shininess = get_float(m, AI_MATKEY_SHININESS).value_or(0.0f);
  }
  if (const auto ke = get_color(m, AI_MATKEY_COLOR_EMISSIVE)) mat.emissive = glm::vec3(*ke);

  // Base colour: glTF stores it as both BASE_COLOR and DIFFUSE.
  const aiTextureType base_type = m.GetTextureCount(aiTextureType_BASE_COLOR) > 0
                                      ? aiTextureType_BASE_COLOR
                                      : aiTextureType_DIFFUSE;
  mat.base_color_texture = texture_ref(m, base_type, ColorSpace::kSrgb, label, table, warnings);
  if (mat.base_color_texture.valid() && !mat.base_color)
    mat.base_color = glm::vec4(1.0f, 1.0f, 1.0f, opacity);
  mat.emissive_texture =
      texture_ref(m, aiTextureType_EMISSIVE, ColorSpace::kSrgb, label, table, warnings);
  if (mat.emissive_texture.valid() && !get_color(m, AI_MATKEY_COLOR_EMISSIVE))
    mat.emissive = glm::vec3(1.0f);
  mat.normal_texture =
      texture_ref(m, aiTextureType_NORMALS, ColorSpace::kLinear, label, table, warnings);
  if (mat.normal_texture.valid()) {
    mat.normal_texture.scale =
        get_float(m, AI_MATKEY_GLTF_TEXTURE_SCALE(aiTextureType_NORMALS, 0)).value_or(1.0f);
  }
  if (ctx.gltf2) {
    // assimp 5.2's glTF 2 slots: metallicRoughness as UNKNOWN, occlusion as LIGHTMAP.
    mat.metallic_roughness_texture =
        texture_ref(m, aiTextureType_UNKNOWN, ColorSpace::kLinear, label, table, warnings);
    mat.occlusion_texture =
        texture_ref(m, aiTextureType_LIGHTMAP, ColorSpace::kLinear, label, table, warnings);
    if (mat.occlusion_texture.valid()) {
      mat.occlusion_texture.scale =
          get_float(m, AI_MATKEY_GLTF_TEXTURE_STRENGTH(aiTextureType_LIGHTMAP, 0)).value_or(1.0f);
    }
    const std::string mode = get_string(m, AI_MATKEY_GLTF_ALPHAMODE).value_or("OPAQUE");
    mat.alpha_mode = mode == "MASK"    ? AlphaMode::kMask
                     : mode == "BLEND" ? AlphaMode::kBlend
                                       : AlphaMode::kOpaque;
    mat.alpha_cutoff = get_float(m, AI_MATKEY_GLTF_ALPHACUTOFF).value_or(0.5f);
  } else {
    mat.occlusion_texture = texture_ref(m, aiTextureType_AMBIENT_OCCLUSION, ColorSpace::kLinear,
                                        label, table, warnings);
    if (mat.base_color && mat.base_color->a < 1.0f) mat.alpha_mode = AlphaMode::kBlend;
  }
  mat.double_sided = get_int(m, AI_MATKEY_TWOSIDED).value_or(0) != 0;
  return mat;
}

// Each material converted once, when a mesh instance first uses it (so that
// unused materials load no textures and warn about none).
class MaterialTable {
 public:
  MaterialTable(const aiScene& scene, const MaterialContext& ctx, TextureTable& textures,
                Warnings& warnings)
      : scene_(scene),
        ctx_(ctx),
        textures_(textures),
        warnings_(warnings),
        converted_(scene.mNumMaterials) {}
  const Material& get(unsigned index) {
    static const Material kNone;
    if (index >= scene_.mNumMaterials || scene_.mMaterials[index] == nullptr) return kNone;
    if (!converted_[index])
      converted_[index] = convert_material(*scene_.mMaterials[index], ctx_, textures_, warnings_);
    return *converted_[index];
  }

 private:
  const aiScene& scene_;
  const MaterialContext& ctx_;
  TextureTable& textures_;
  Warnings& warnings_;
  std::vector<std::optional<Material>> converted_;
};

// ---- step 2: sanitise assimp's scene before post-processing ---------------------

// What was taken out of one aiMesh (counted once per instance later).
struct MeshStats {
  uint64_t dropped_triangles = 0;  // bad indices or non-finite positions
  uint64_t points = 0;
  uint64_t lines = 0;
};

// Removes faces that post-processing must not see; returns per-mesh counts.
// Repairs zero and non-finite normals (counted into *repaired_normals).
std::vector<MeshStats> sanitize(aiScene& scene, uint64_t* repaired_normals) {
  std::vector<MeshStats> stats(scene.mNumMeshes);
  for (unsigned mi = 0; mi < scene.mNumMeshes; ++mi) {
    aiMesh* mesh = scene.mMeshes[mi];
    if (mesh == nullptr) continue;
    MeshStats& st = stats[mi];
    const unsigned nv = mesh->mVertices != nullptr ? mesh->mNumVertices : 0;
    std::vector<char> bad_vertex(nv, 0);
    for (unsigned v = 0; v < nv; ++v) bad_vertex[v] = !finite(mesh->mVertices[v]);
    unsigned kept = 0;
    unsigned types = 0;
    for (unsigned f = 0; f < (mesh->mFaces != nullptr ? mesh->mNumFaces : 0); ++f) {
      aiFace& face = mesh->mFaces[f];
      bool ok = face.mIndices != nullptr || face.mNumIndices == 0;
      for (unsigned k = 0; ok && k < face.mNumIndices; ++k) {
        ok = face.mIndices[k] < nv && !bad_vertex[face.mIndices[k]];
      }
      if (face.mNumIndices == 1) {
        ++st.points;
      } else if (face.mNumIndices == 2) {
        ++st.lines;
      } else if (face.mNumIndices >= 3 && !ok) {
        st.dropped_triangles += face.mNumIndices - 2;
      }
      if (face.mNumIndices < 3 || !ok) continue;
      types |= face.mNumIndices == 3 ? aiPrimitiveType_TRIANGLE : aiPrimitiveType_POLYGON;
      if (kept != f) {
        std::swap(mesh->mFaces[kept].mNumIndices, face.mNumIndices);
        std::swap(mesh->mFaces[kept].mIndices, face.mIndices);
      }
      ++kept;
    }
    // A point cloud: vertices and no faces at all (assimp's PLY reader).
    if (mesh->mFaces == nullptr || mesh->mNumFaces == 0) {
      if (mesh->mPrimitiveTypes & aiPrimitiveType_POINT) st.points += nv;
    }
    mesh->mNumFaces = kept;
    mesh->mPrimitiveTypes = types;
    // Unreferenced now; finite values keep the spatial sort well-defined.
    for (unsigned v = 0; v < nv; ++v) {
      if (bad_vertex[v]) mesh->mVertices[v] = aiVector3D(0.0f, 0.0f, 0.0f);
    }
    if (mesh->mNormals == nullptr) continue;
    // Only the normals of vertices that kept faces use.
    std::vector<char> used(nv, 0);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      for (unsigned k = 0; k < mesh->mFaces[f].mNumIndices; ++k)
        used[mesh->mFaces[f].mIndices[k]] = 1;
    }
    std::vector<unsigned> bad_normals;
    for (unsigned v = 0; v < nv; ++v) {
      const aiVector3D& n = mesh->mNormals[v];
      if (used[v] && (!finite(n) || n.SquareLength() < kMinNormalLength2)) bad_normals.push_back(v);
    }
    if (bad_normals.empty()) continue;
    // Area-weighted sum of the faces around each bad vertex.
    std::unordered_map<unsigned, aiVector3D> sums;
    for (unsigned v : bad_normals) sums[v] = aiVector3D(0.0f, 0.0f, 0.0f);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      aiVector3D n;
      bool computed = false;
      for (unsigned k = 0; k < face.mNumIndices; ++k) {
        const auto it = sums.find(face.mIndices[k]);
        if (it == sums.end()) continue;
        if (!computed) {
          n = newell_normal(*mesh, face);
          computed = true;
        }
        it->second += n;
      }
    }
    for (auto& [v, sum] : sums) {
      const float len2 = sum.SquareLength();
      mesh->mNormals[v] = finite(sum) && len2 >= kMinNormalLength2 ? sum / std::sqrt(len2)
                                                                   : aiVector3D(0.0f, 0.0f, 1.0f);
    }
    *repaired_normals += bad_normals.size();
  }
  return stats;
}

// ---- step 5: flattening ------------------------------------------------------------

glm::dmat4 to_glm(const aiMatrix4x4& m) {
  // aiMatrix4x4 is row-major (a4 = translation x); glm is column-major.
  return glm::dmat4(m.a1, m.b1, m.c1, m.d1, m.a2, m.b2, m.c2, m.d2, m.a3, m.b3, m.c3, m.d3, m.a4,
                    m.b4, m.c4, m.d4);
}

struct Transform {
  glm::dmat4 matrix{1.0};
  glm::dmat3 linear{1.0};
  // The cofactor matrix times sign(det): the inverse transpose up to a
  // positive scale, and defined for singular transforms too.
  glm::dmat3 normal{1.0};
  bool mirrors = false;  // det < 0: winding flips
  explicit Transform(const glm::dmat4& m) : matrix(m), linear(m) {
    const double det = glm::determinant(linear);
    mirrors = det < 0.0;
    const double s = mirrors ? -1.0 : 1.0;
    normal = glm::dmat3(glm::cross(linear[1], linear[2]) * s, glm::cross(linear[2], linear[0]) * s,
                        glm::cross(linear[0], linear[1]) * s);
  }
};

glm::vec3 to_unit(const glm::dvec3& v, const glm::vec3& fallback) {
  const double len = glm::length(v);
  if (!(len > 0.0) || !std::isfinite(len)) return fallback;
  const glm::vec3 u(v / len);
  return finite(u) ? u : fallback;
}

struct FlattenContext {
  bool srgb_colors = false;  // vertex colours are sRGB-encoded (OBJ, integer PLY)
  MaterialTable* materials = nullptr;
  const std::vector<MeshStats>* stats = nullptr;
  uint64_t dropped_triangles = 0;
  uint64_t points = 0;
  uint64_t lines = 0;
};

void append_instance(const aiMesh& src, const Transform& t, FlattenContext& ctx, Scene& out) {
  Mesh mesh;
  mesh.name = src.mName.C_Str();
  mesh.material = ctx.materials->get(src.mMaterialIndex);
  const unsigned nv = src.mVertices != nullptr ? src.mNumVertices : 0;
  mesh.positions.resize(nv);
  std::vector<char> bad(nv, 0);
  for (unsigned v = 0; v < nv; ++v) {
    const aiVector3D& p = src.mVertices[v];
    mesh.positions[v] = glm::vec3(t.matrix * glm::dvec4(p.x, p.y, p.z, 1.0));
    bad[v] = !finite(mesh.positions[v]);
  }
  const bool has_normals = src.mNormals != nullptr;
  if (has_normals) {
    mesh.normals.resize(nv);
    for (unsigned v = 0; v < nv; ++v) {
      const aiVector3D& n = src.mNormals[v];
      mesh.normals[v] = to_unit(t.normal * glm::dvec3(n.x, n.y, n.z), glm::vec3(0.0f, 0.0f, 1.0f));
    }
  }
  if (has_normals && src.mTangents != nullptr && src.mBitangents != nullptr &&
      src.mTextureCoords[0] != nullptr) {
    mesh.tangents.resize(nv);
    for (unsigned v = 0; v < nv; ++v) {
      const aiVector3D& ta = src.mTangents[v];
      const aiVector3D& bi = src.mBitangents[v];
      const glm::vec3 tw =
          to_unit(t.linear * glm::dvec3(ta.x, ta.y, ta.z), glm::vec3(1.0f, 0.0f, 0.0f));
      const glm::dvec3 bw = t.linear * glm::dvec3(bi.x, bi.y, bi.z);
      // glTF: bitangent = cross(normal, tangent) * w, pointing up the image.
      const double handed = glm::dot(glm::cross(glm::dvec3(mesh.normals[v]), glm::dvec3(tw)), bw);
      mesh.tangents[v] = glm::vec4(tw, handed < 0.0 ? -1.0f : 1.0f);
    }
  }
  if (src.mColors[0] != nullptr) {
    mesh.colors.resize(nv);
    for (unsigned v = 0; v < nv; ++v) {
      const aiColor4D& c = src.mColors[0][v];
      mesh.colors[v] = ctx.srgb_colors ? glm::vec4(srgb_to_linear(c.r), srgb_to_linear(c.g),
                                                   srgb_to_linear(c.b), c.a)
                                       : glm::vec4(c.r, c.g, c.b, c.a);
    }
  }
  if (src.mTextureCoords[0] != nullptr) {
    mesh.uvs.resize(nv);
    for (unsigned v = 0; v < nv; ++v) {  // assimp's v points up; ours down (glTF)
      mesh.uvs[v] = glm::vec2(src.mTextureCoords[0][v].x, 1.0f - src.mTextureCoords[0][v].y);
    }
  }
  for (unsigned f = 0; f < src.mNumFaces; ++f) {
    const aiFace& face = src.mFaces[f];
    if (face.mNumIndices < 3) continue;  // none left after sanitize
    // Triangulated already; a polygon left by assimp is fanned.
    for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {
      const uint32_t a = face.mIndices[0];
      const uint32_t b = face.mIndices[k];
      const uint32_t c = face.mIndices[k + 1];
      if (a >= nv || b >= nv || c >= nv || bad[a] || bad[b] || bad[c]) {
        ++ctx.dropped_triangles;
        continue;
      }
      mesh.indices.insert(mesh.indices.end(), {a, t.mirrors ? c : b, t.mirrors ? b : c});
    }
  }
  if (mesh.indices.empty()) return;
  out.meshes.push_back(std::move(mesh));
}

struct NodeItem {
  const aiNode* node;
  glm::dmat4 parent;
  int depth;
};

// Pre-order walk; appends every mesh instance. Records the global transform
// of the first node of each name in `cameras_wanted`.
void flatten(const aiScene& scene, FlattenContext& ctx, Warnings& warnings, Scene& out,
             const std::set<std::string>& cameras_wanted,
             std::map<std::string, glm::dmat4>& camera_nodes) {
  std::vector<NodeItem> stack;
  std::unordered_set<const aiNode*> visited;
  stack.push_back({scene.mRootNode, glm::dmat4(1.0), 0});
  while (!stack.empty()) {
    const NodeItem item = stack.back();
    stack.pop_back();
    const aiNode* node = item.node;
    if (node == nullptr) continue;
    const std::string name = node->mName.C_Str();
    if (!visited.insert(node).second) {
      warnings.add("node '" + name +
                   "' appears more than once in the hierarchy (a cycle); repeat skipped");
      continue;
    }
    if (item.depth > kMaxNodeDepth) {
      warnings.add("node hierarchy deeper than " + std::to_string(kMaxNodeDepth) +
                   " levels; deeper nodes skipped");
      continue;
    }
    const glm::dmat4 global = item.parent * to_glm(node->mTransformation);
    if (cameras_wanted.count(name) && !camera_nodes.count(name)) camera_nodes[name] = global;
    if (node->mNumMeshes > 0 && node->mMeshes != nullptr) {
      const Transform t(global);
      for (unsigned i = 0; i < node->mNumMeshes; ++i) {
        const unsigned m = node->mMeshes[i];
        if (m >= scene.mNumMeshes || scene.mMeshes[m] == nullptr) {
          warnings.add("node '" + name + "' references mesh " + std::to_string(m) +
                       ", which does not exist; skipped");
          continue;
        }
        const MeshStats& st = (*ctx.stats)[m];
        ctx.dropped_triangles += st.dropped_triangles;
        ctx.points += st.points;
        ctx.lines += st.lines;
        append_instance(*scene.mMeshes[m], t, ctx, out);
      }
    }
    if (node->mChildren == nullptr) continue;
    for (unsigned c = node->mNumChildren; c-- > 0;)
      stack.push_back({node->mChildren[c], global, item.depth + 1});
  }
}

std::string source_format(const aiScene& scene) {
  aiString format;
  if (scene.mMetaData != nullptr && scene.mMetaData->Get(AI_METADATA_SOURCE_FORMAT, format))
    return format.C_Str();
  return {};
}

// A camera placed by its node's global transform `g`. glTF cameras sit at
// the node's origin looking down -Z with +Y up (assimp also copies the
// node's translation into mPosition: not used); other formats' cameras are
// relative to their node. `info`: what the glTF JSON says, when read.
std::optional<Camera> convert_camera(const aiCamera& cam, bool gltf, const GltfCamera* info,
                                     const glm::dmat4& g, Warnings& warnings) {
  const std::string name = cam.mName.C_Str();
  Camera c;
  const bool ortho = info != nullptr ? !info->perspective
                                     : cam.mHorizontalFOV == 0.0f || cam.mOrthographicWidth > 0.0f;
  const glm::dvec3 local_pos =
      gltf ? glm::dvec3(0.0) : glm::dvec3(cam.mPosition.x, cam.mPosition.y, cam.mPosition.z);
  const glm::dvec3 local_dir =
      gltf ? glm::dvec3(0.0, 0.0, -1.0) : glm::dvec3(cam.mLookAt.x, cam.mLookAt.y, cam.mLookAt.z);
  const glm::dvec3 local_up =
      gltf ? glm::dvec3(0.0, 1.0, 0.0) : glm::dvec3(cam.mUp.x, cam.mUp.y, cam.mUp.z);
  c.position = glm::vec3(g * glm::dvec4(local_pos, 1.0));
  c.focal_point = c.position + to_unit(glm::dmat3(g) * local_dir, glm::vec3(0.0f));
  c.view_up = to_unit(glm::dmat3(g) * local_up, glm::vec3(0.0f));
  c.near = info != nullptr && info->znear ? static_cast<float>(*info->znear) : cam.mClipPlaneNear;
  c.far = cam.mClipPlaneFar;
  if (info != nullptr)
    c.far = info->zfar ? static_cast<float>(*info->zfar) : std::numeric_limits<float>::infinity();
  if (ortho) {
    // glTF's ymag is half the height; assimp keeps xmag and xmag / ymag.
    c.projection = Projection::kOrthographic;
    double half_height =
        cam.mAspect > 0.0f ? cam.mOrthographicWidth / cam.mAspect : cam.mOrthographicWidth;
    if (info != nullptr && info->ymag) half_height = *info->ymag;
    c.ortho_height = static_cast<float>(2.0 * half_height);
  } else {
    // assimp keeps the horizontal angle: 2 atan(tan(yfov / 2) * aspect).
    double yfov = cam.mHorizontalFOV;
    if (cam.mAspect > 0.0f)
      yfov = 2.0 * std::atan(std::tan(cam.mHorizontalFOV * 0.5) / cam.mAspect);
    if (info != nullptr && info->yfov) yfov = *info->yfov;
    c.view_angle_deg = static_cast<float>(yfov * 180.0 / 3.14159265358979323846);
  }
  if (const char* problem = camera_problem(c); problem != nullptr && *problem != '\0') {
    warnings.add("camera '" + name + "' skipped: " + problem);
    return std::nullopt;
  }
  return c;
}

// ---- the import ------------------------------------------------------------------------

Result<ImportResult> import(const std::string& path, const ImportOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return make_error(path + ": no such file");
  if (!fs::is_regular_file(path, ec)) return make_error(path + ": not a regular file");

  ImportResult result;
  Warnings warnings(path);
  std::vector<std::string> log;

  // assimp logs to its process-wide logger while reading and
  // post-processing; what follows touches only this importer's scene.
  std::unique_lock<std::mutex> lock(import_mutex());
  Assimp::Importer importer;
  importer.SetIOHandler(new SlashTolerantIOSystem);  // the importer owns it
  importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  const aiScene* read = nullptr;
  {
    LogCapture capture(&log);
    read = importer.ReadFile(path, 0);
  }
  if (read == nullptr) return make_error(path + ": " + importer.GetErrorString());
  // The importer owns the scene; steps 2 and 3 edit it in place.
  aiScene& scene = *const_cast<aiScene*>(read);

  const std::string ext = extension_of(path);
  const std::string format = source_format(scene);
  const bool gltf2 = format.find("glTF2") != std::string::npos;
  const bool gltf1 = !gltf2 && format.find("glTF") != std::string::npos;
  const bool ply = ext == ".ply";

  MaterialContext mctx;
  mctx.gltf2 = gltf2;
  mctx.ignore_file_materials = ply;
  bool assimp_dropped_faces = false;
  for (const std::string& line : log) {
    if (is_noise(line)) continue;
    if (line == kAssimpDroppedFaces) {
      assimp_dropped_faces = true;
      continue;
    }
    if (line.starts_with(kObjMissingMaterial)) {
      std::string name = line.substr(kObjMissingMaterial.size());
      if (const size_t comma = name.rfind(", creating new material"); comma != std::string::npos)
        name.resize(comma);
      mctx.invented.insert(name);
    }
    warnings.add("assimp: " + line);
  }

  std::optional<GltfInfo> gltf;
  if (gltf2) {
    if (std::optional<JsonValue> json = read_gltf_json(path)) gltf = gltf_info(*json);
  }

  // Step 2. Faces assimp dropped (glTF 2): the difference to what the
  // primitive declared, taken before sanitize changes mNumFaces.
  std::vector<uint64_t> assimp_dropped(scene.mNumMeshes, 0);
  bool dropped_count_known = !assimp_dropped_faces;
  if (assimp_dropped_faces && gltf && gltf->primitive_triangles.size() == scene.mNumMeshes) {
    for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
      const std::optional<uint64_t> declared = gltf->primitive_triangles[m];
      if (declared && scene.mMeshes[m] != nullptr && *declared > scene.mMeshes[m]->mNumFaces) {
        assimp_dropped[m] = *declared - scene.mMeshes[m]->mNumFaces;
        dropped_count_known = true;
      }
    }
  }
  uint64_t repaired_normals = 0;
  std::vector<MeshStats> stats = sanitize(scene, &repaired_normals);
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) stats[m].dropped_triangles += assimp_dropped[m];
  if (!dropped_count_known) {
    warnings.add("assimp dropped triangles with out-of-range indices (it does not say how many)");
  }
  // STL readers are expected to compute facet normals written as zero.
  if (repaired_normals > 0 && ext != ".stl") {
    warnings.add("replaced " + std::to_string(repaired_normals) +
                 " zero or non-finite vertex normals by the geometric normal of their faces");
  }

  // Step 3.
  bool normal_maps = false;
  for (unsigned i = 0; i < scene.mNumMaterials; ++i) {
    if (scene.mMaterials[i] != nullptr &&
        scene.mMaterials[i]->GetTextureCount(aiTextureType_NORMALS) > 0) {
      normal_maps = true;
    }
  }
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices;
  if (normal_maps) flags |= aiProcess_CalcTangentSpace;
  if (importer.ApplyPostProcessing(flags) == nullptr) {
    return make_error(path + ": " + importer.GetErrorString());
  }
  const aiScene& processed = *importer.GetScene();
  lock.unlock();

  // Steps 4 and 5 (materials converted as instances first use them).
  TextureTable textures(processed, fs::path(path).parent_path(), result.scene, warnings);
  MaterialTable materials(processed, mctx, textures, warnings);
  if (processed.mRootNode == nullptr)
    return make_error(path + ": no node hierarchy; no triangles to render");
  FlattenContext fctx;
  fctx.srgb_colors = ext == ".obj" || (ply && ply_colors_are_integer(path));
  fctx.materials = &materials;
  fctx.stats = &stats;
  std::set<std::string> camera_names;
  for (unsigned i = 0; i < processed.mNumCameras; ++i) {
    if (processed.mCameras[i] != nullptr) camera_names.insert(processed.mCameras[i]->mName.C_Str());
  }
  std::map<std::string, glm::dmat4> camera_nodes;
  flatten(processed, fctx, warnings, result.scene, camera_names, camera_nodes);

  if (fctx.dropped_triangles > 0) {
    warnings.add("dropped " + std::to_string(fctx.dropped_triangles) +
                 " triangles with NaN/Inf positions or out-of-range indices");
  }
  if (fctx.points > 0 || fctx.lines > 0) {
    warnings.add("skipped " + std::to_string(fctx.points) + " point and " +
                 std::to_string(fctx.lines) + " line primitives (only triangles are rendered)");
  }

  for (unsigned i = 0; i < processed.mNumCameras; ++i) {
    const aiCamera* cam = processed.mCameras[i];
    if (cam == nullptr) continue;
    const std::string name = cam->mName.C_Str();
    const auto node = camera_nodes.find(name);
    if (node == camera_nodes.end()) continue;  // not placed in the scene
    if (std::optional<Camera> c = convert_camera(
            *cam, gltf1 || gltf2, gltf && i < gltf->cameras.size() ? &gltf->cameras[i] : nullptr,
            node->second, warnings)) {
      result.scene.cameras.push_back(*c);
    }
  }

  result.warnings = warnings.lines();
  if (result.scene.triangle_count() == 0) {
    std::string why;
    if (fctx.dropped_triangles > 0) {
      why = "all " + std::to_string(fctx.dropped_triangles) +
            " triangles had NaN/Inf positions or out-of-range indices";
    } else if (fctx.points > 0 || fctx.lines > 0) {
      why = "only " + std::to_string(fctx.points) + " point and " + std::to_string(fctx.lines) +
            " line primitives";
    } else if (!result.warnings.empty()) {
      why = result.warnings.front().substr(path.size() + 2);
    }
    return make_error(path + ": no triangles to render" + (why.empty() ? "" : " (" + why + ")"));
  }
  if (options.strict && !result.warnings.empty()) {
    std::string message = result.warnings.front();
    if (result.warnings.size() > 1)
      message += " (and " + std::to_string(result.warnings.size() - 1) + " more warnings)";
    return make_error(message + " [strict]");
  }
  return result;
}

}  // namespace

Result<ImportResult> load_model(const std::string& path, const ImportOptions& options) {
  try {
    return import(path, options);
  } catch (const std::bad_alloc&) {
    return make_error(path + ": out of memory while importing");
  } catch (const std::exception& e) {
    return make_error(path + ": " + e.what());
  }
}

}  // namespace catmull::io
