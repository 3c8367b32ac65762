// Tests of catmull::io::read_ply: small PLY files written into a fresh
// temporary directory, read back, and checked field by field; every error
// case; and a fuzz-style sweep over truncated and corrupted files (run under
// AddressSanitizer by `make test-asan`).
#include "catmull/io/ply.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace catmull::io {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// Little- or big-endian bytes of a binary PLY body.
class Bytes {
 public:
  explicit Bytes(bool big_endian = false) : big_endian_(big_endian) {}

  template <class T>
  Bytes& put(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    for (size_t i = 0; i < sizeof(T); ++i) {
      data_ += raw[big_endian_ ? sizeof(T) - 1 - i : i];
    }
    return *this;
  }
  Bytes& xyz(float x, float y, float z) { return put(x).put(y).put(z); }
  // A face as a uchar count and int indices.
  Bytes& face(std::initializer_list<int32_t> indices) {
    put(static_cast<uint8_t>(indices.size()));
    for (int32_t index : indices) put(index);
    return *this;
  }
  const std::string& str() const { return data_; }

 private:
  bool big_endian_;
  std::string data_;
};

// `text` with the first (or last) occurrence of `from` replaced by `to`;
// `from` must occur.
std::string replaced(std::string text, const std::string& from, const std::string& to,
                     bool last = false) {
  size_t at = last ? text.rfind(from) : text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at == std::string::npos) return text;
  return text.substr(0, at) + to + text.substr(at + from.size());
}

class PlyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    static int counter = 0;
    dir_ = fs::temp_directory_path() / ("catmull_ply_test_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(counter++) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Writes `contents` to dir/name and returns the path.
  std::string write(const std::string& name, const std::string& contents) {
    fs::path path = dir_ / name;
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    EXPECT_TRUE(file.good());
    return path.string();
  }

  Mesh read_ok(const std::string& name, const std::string& contents) {
    Result<Mesh> result = read_ply(write(name, contents));
    EXPECT_TRUE(result.ok()) << result.error().message;
    if (!result.ok()) return Mesh{};
    return std::move(result).value();
  }

  // Reads a file that must fail; checks that the message names the file
  // (starts with its path) and contains `keyword`.
  void expect_error(const std::string& name, const std::string& contents,
                    const std::string& keyword) {
    std::string path = write(name, contents);
    Result<Mesh> result = read_ply(path);
    ASSERT_FALSE(result.ok()) << "expected an error containing '" << keyword << "'";
    EXPECT_THAT(result.error().message, StartsWith(path));
    EXPECT_THAT(result.error().message, HasSubstr(name));
    EXPECT_THAT(result.error().message, HasSubstr(keyword));
    EXPECT_EQ(result.error().message.find('\n'), std::string::npos);
  }

  fs::path dir_;
};

const std::string kAsciiTriangle =
    "ply\n"
    "format ascii 1.0\n"
    "comment made by hand\n"
    "obj_info nothing\n"
    "element vertex 3\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "element face 1\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 0\n"
    "1 0 0\n"
    "0 1 0.5\n"
    "3 0 1 2\n";

std::string binary_header(const std::string& format, int vertices, int faces,
                          const std::string& vertex_properties =
                              "property float x\n"
                              "property float y\n"
                              "property float z\n") {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) + "\n" +
         vertex_properties + "element face " + std::to_string(faces) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string binary_triangle(bool big_endian) {
  Bytes body(big_endian);
  body.xyz(0, 0, 0).xyz(1, 0, 0).xyz(0, 1, 0.5f).face({0, 1, 2});
  return binary_header(big_endian ? "binary_big_endian" : "binary_little_endian", 3, 1) +
         body.str();
}

void expect_triangle(const Mesh& mesh) {
  ASSERT_EQ(mesh.positions.size(), 3u);
  EXPECT_EQ(mesh.positions[0], glm::vec3(0, 0, 0));
  EXPECT_EQ(mesh.positions[1], glm::vec3(1, 0, 0));
  EXPECT_EQ(mesh.positions[2], glm::vec3(0, 1, 0.5f));
  EXPECT_THAT(mesh.indices, ElementsAre(0u, 1u, 2u));
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.colors.empty());
  EXPECT_TRUE(mesh.uvs.empty());
}

// ---- valid files ---------------------------------------------------------------

TEST_F(PlyTest, AsciiTriangle) {
  Mesh mesh = read_ok("tri.ply", kAsciiTriangle);
  expect_triangle(mesh);
  EXPECT_EQ(mesh.name, "tri");
  EXPECT_EQ(mesh.triangle_count(), 1u);
}

TEST_F(PlyTest, AsciiWithCrlfAndExtraWhitespace) {
  std::string text =
      "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\n"
      "property float y\r\nproperty  float   z\r\nelement face 1\r\n"
      "property list uchar int vertex_indices\r\nend_header\r\n"
      "0 0 0\r\n  1\t0 0\r\n+0 1 0.5e0\r\n3 0 1 2\r\n\r\n";
  expect_triangle(read_ok("crlf.ply", text));
}

TEST_F(PlyTest, BinaryLittleEndianTriangle) {
  Mesh mesh = read_ok("bin.ply", binary_triangle(false));
  expect_triangle(mesh);
  EXPECT_EQ(mesh.name, "bin");
}

TEST_F(PlyTest, BinaryBigEndianTriangle) {
  expect_triangle(read_ok("big.ply", binary_triangle(true)));
}

TEST_F(PlyTest, QuadAndPentagonAreFannedFromFirstVertex) {
  std::string header =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  std::string text = header + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 2 0\n1 2 0\n" +
                     "4 0 1 2 3\n"
                     "5 5 4 3 2 1\n";
  Mesh mesh = read_ok("polys.ply", text);
  EXPECT_THAT(mesh.indices, ElementsAre(0u, 1u, 2u, 0u, 2u, 3u,                // quad
                                        5u, 4u, 3u, 5u, 3u, 2u, 5u, 2u, 1u));  // pentagon
}

TEST_F(PlyTest, BinaryQuadAndPentagonAreFanned) {
  Bytes body;
  for (int i = 0; i < 6; ++i) body.xyz(static_cast<float>(i), 0, 0);
  body.face({0, 1, 2, 3}).face({5, 4, 3, 2, 1});
  Mesh mesh = read_ok("polys.ply", binary_header("binary_little_endian", 6, 2) + body.str());
  EXPECT_THAT(mesh.indices,
              ElementsAre(0u, 1u, 2u, 0u, 2u, 3u, 5u, 4u, 3u, 5u, 3u, 2u, 5u, 2u, 1u));
}

TEST_F(PlyTest, FacesWithFewerThanThreeVerticesAreSkipped) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n"
      "0\n1 2\n2 0 1\n3 2 1 0\n";
  Mesh mesh = read_ok("small.ply", text);
  EXPECT_THAT(mesh.indices, ElementsAre(2u, 1u, 0u));
}

TEST_F(PlyTest, VertexIndexNameIsAccepted) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uint8 uint32 vertex_index\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0.5\n3 0 1 2\n";
  expect_triangle(read_ok("vi.ply", text));
}

TEST_F(PlyTest, NoFaceElementGivesPointsOnly) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3\n4 5 6\n";
  Mesh mesh = read_ok("points.ply", text);
  EXPECT_EQ(mesh.positions.size(), 2u);
  EXPECT_TRUE(mesh.indices.empty());
}

TEST_F(PlyTest, NormalsAreRead) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0 0 0 1\n1 0 0 0 1 0\n0 1 0 1 0 0\n3 0 1 2\n";
  Mesh mesh = read_ok("normals.ply", text);
  ASSERT_EQ(mesh.normals.size(), 3u);
  EXPECT_EQ(mesh.normals[0], glm::vec3(0, 0, 1));
  EXPECT_EQ(mesh.normals[1], glm::vec3(0, 1, 0));
  EXPECT_EQ(mesh.normals[2], glm::vec3(1, 0, 0));
  EXPECT_TRUE(mesh.colors.empty());
}

TEST_F(PlyTest, BinaryNormalsAreRead) {
  Bytes body;
  body.xyz(0, 0, 0).xyz(0, 0, -1).xyz(1, 0, 0).xyz(0.6f, 0.8f, 0).xyz(0, 1, 0).xyz(0, 0, 1);
  body.face({0, 1, 2});
  std::string header = binary_header("binary_little_endian", 3, 1,
                                     "property float x\nproperty float y\nproperty float z\n"
                                     "property float nx\nproperty float ny\nproperty float nz\n");
  Mesh mesh = read_ok("bn.ply", header + body.str());
  ASSERT_EQ(mesh.normals.size(), 3u);
  EXPECT_EQ(mesh.normals[0], glm::vec3(0, 0, -1));
  EXPECT_EQ(mesh.normals[1], glm::vec3(0.6f, 0.8f, 0));
  EXPECT_EQ(mesh.normals[2], glm::vec3(0, 0, 1));
}

TEST_F(PlyTest, UcharColoursAreSrgbDecodedToLinear) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property uchar alpha\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0 255 0 128 128\n1 0 0 0 255 10 255\n0 1 0 128 128 128 0\n3 0 1 2\n";
  Mesh mesh = read_ok("colours.ply", text);
  ASSERT_EQ(mesh.colors.size(), 3u);
  EXPECT_FLOAT_EQ(mesh.colors[0].r, 1.0f);
  EXPECT_FLOAT_EQ(mesh.colors[0].g, 0.0f);
  EXPECT_NEAR(mesh.colors[0].b, 0.2158f, 1e-4f);
  EXPECT_NEAR(mesh.colors[0].a, 128.0f / 255.0f, 1e-6f);          // alpha stays linear
  EXPECT_NEAR(mesh.colors[1].b, 10.0f / 255.0f / 12.92f, 1e-6f);  // linear segment
  EXPECT_FLOAT_EQ(mesh.colors[1].a, 1.0f);
  EXPECT_FLOAT_EQ(mesh.colors[2].a, 0.0f);
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.uvs.empty());
}

TEST_F(PlyTest, BinaryUcharColoursWithoutAlphaAreOpaque) {
  std::string header = binary_header("binary_little_endian", 3, 1,
                                     "property float x\nproperty float y\nproperty float z\n"
                                     "property uchar red\nproperty uchar green\n"
                                     "property uchar blue\n");
  Bytes body;
  body.xyz(0, 0, 0).put<uint8_t>(255).put<uint8_t>(0).put<uint8_t>(128);
  body.xyz(1, 0, 0).put<uint8_t>(0).put<uint8_t>(255).put<uint8_t>(0);
  body.xyz(0, 1, 0).put<uint8_t>(128).put<uint8_t>(128).put<uint8_t>(255);
  body.face({0, 1, 2});
  Mesh mesh = read_ok("bc.ply", header + body.str());
  ASSERT_EQ(mesh.colors.size(), 3u);
  EXPECT_FLOAT_EQ(mesh.colors[0].r, 1.0f);
  EXPECT_FLOAT_EQ(mesh.colors[0].g, 0.0f);
  EXPECT_NEAR(mesh.colors[0].b, 0.2158f, 1e-4f);
  EXPECT_FLOAT_EQ(mesh.colors[0].a, 1.0f);
  EXPECT_NEAR(mesh.colors[2].r, 0.2158f, 1e-4f);
  EXPECT_FLOAT_EQ(mesh.colors[2].b, 1.0f);
}

TEST_F(PlyTest, FloatColoursAreLinear) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float red\nproperty float green\nproperty float blue\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0 0.5 0.25 1\n1 0 0 0 1 0\n0 1 0 0.2158 0.2158 0.2158\n3 0 1 2\n";
  Mesh mesh = read_ok("fcol.ply", text);
  ASSERT_EQ(mesh.colors.size(), 3u);
  EXPECT_EQ(mesh.colors[0], glm::vec4(0.5f, 0.25f, 1.0f, 1.0f));
  EXPECT_EQ(mesh.colors[1], glm::vec4(0.0f, 1.0f, 0.0f, 1.0f));
  EXPECT_FLOAT_EQ(mesh.colors[2].r, 0.2158f);
}

TEST_F(PlyTest, UvsFromEveryNamingScheme) {
  for (const auto& [u, v] : std::vector<std::pair<std::string, std::string>>{
           {"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}}) {
    SCOPED_TRACE(u + "/" + v);
    std::string text =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nproperty float " +
        u + "\nproperty float " + v +
        "\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0 0 0\n1 0 0 1 0\n0 1 0 0.25 0.75\n3 0 1 2\n";
    Mesh mesh = read_ok("uv.ply", text);
    ASSERT_EQ(mesh.uvs.size(), 3u);
    EXPECT_EQ(mesh.uvs[0], glm::vec2(0, 0));
    EXPECT_EQ(mesh.uvs[1], glm::vec2(1, 0));
    EXPECT_EQ(mesh.uvs[2], glm::vec2(0.25f, 0.75f));
    EXPECT_TRUE(mesh.colors.empty());
    EXPECT_TRUE(mesh.normals.empty());
  }
}

TEST_F(PlyTest, AsciiExtraPropertiesAndElementsAreSkipped) {
  std::string text =
      "ply\nformat ascii 1.0\n"
      "element material 2\nproperty uchar ambient_red\nproperty list uchar float params\n"
      "element vertex 3\nproperty float confidence\nproperty float x\n"
      "property list uchar int vertex_extra\nproperty float y\nproperty float z\n"
      "property float intensity\n"
      "element face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
      "property list uchar float texcoord\nproperty int material_index\n"
      "element edge 2\nproperty int vertex1\nproperty int vertex2\n"
      "element range_grid 2\nproperty list uchar int vertex_indices\n"
      "end_header\n"
      "1 3 0.1 0.2 0.3\n2 0\n"
      "9 0 0 0 0 7\n9 1 1 5 0 0 7\n9 0 2 1 2 1 0.5 7\n"
      "4 3 0 1 2 6 0 0 1 0 0 1 1\n"
      "0 1\n1 2\n"
      "1 0\n0\n";
  Mesh mesh = read_ok("extra.ply", text);
  expect_triangle(mesh);
}

TEST_F(PlyTest, BinaryExtraPropertiesAndElementsAreSkipped) {
  std::string header =
      "ply\nformat binary_little_endian 1.0\n"
      "element material 2\nproperty uchar ambient_red\nproperty list uchar float params\n"
      "element vertex 3\nproperty double confidence\nproperty float x\n"
      "property list ushort int vertex_extra\nproperty float y\nproperty float z\n"
      "property short intensity\n"
      "element face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
      "property list uchar float texcoord\nproperty int material_index\n"
      "element edge 2\nproperty int vertex1\nproperty int vertex2\n"
      "end_header\n";
  Bytes body;
  body.put<uint8_t>(1).put<uint8_t>(3).put(0.1f).put(0.2f).put(0.3f);  // material 0
  body.put<uint8_t>(2).put<uint8_t>(0);                                // material 1
  const float positions[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5f}};
  for (int i = 0; i < 3; ++i) {
    body.put(9.0).put(positions[i][0]).put<uint16_t>(static_cast<uint16_t>(i));
    for (int k = 0; k < i; ++k) body.put<int32_t>(k);
    body.put(positions[i][1]).put(positions[i][2]).put<int16_t>(-7);
  }
  body.put<uint8_t>(4).face({0, 1, 2}).put<uint8_t>(2).put(0.5f).put(0.5f).put<int32_t>(3);
  body.put<int32_t>(0).put<int32_t>(1).put<int32_t>(1).put<int32_t>(2);
  Mesh mesh = read_ok("extra.ply", header + body.str());
  expect_triangle(mesh);
}

TEST_F(PlyTest, EveryScalarTypeName) {
  // Positions and indices through every type, in both spellings.
  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property double x\nproperty float32 y\nproperty short z\n"
      "property char a\nproperty uchar b\nproperty ushort c\nproperty int d\nproperty uint e\n"
      "property int8 f\nproperty uint8 g\nproperty int16 h\nproperty uint16 i\n"
      "property int32 j\nproperty uint32 k\nproperty float64 l\nproperty float m\n"
      "element face 3\nproperty list ushort uint vertex_indices\n"
      "property list int8 short other\nend_header\n";
  Bytes body;
  for (int v = 0; v < 3; ++v) {
    body.put(static_cast<double>(v)).put(static_cast<float>(-v)).put(static_cast<int16_t>(-2 * v));
    body.put<int8_t>(-1).put<uint8_t>(2).put<uint16_t>(3).put<int32_t>(-4).put<uint32_t>(5);
    body.put<int8_t>(-1).put<uint8_t>(2).put<int16_t>(3).put<uint16_t>(4);
    body.put<int32_t>(-5).put<uint32_t>(6).put(7.0).put(8.0f);
  }
  for (int f = 0; f < 3; ++f) {
    body.put<uint16_t>(3).put<uint32_t>(0).put<uint32_t>(1).put<uint32_t>(2);
    body.put<int8_t>(1).put<int16_t>(-1);
  }
  Mesh mesh = read_ok("types.ply", header + body.str());
  ASSERT_EQ(mesh.positions.size(), 3u);
  EXPECT_EQ(mesh.positions[2], glm::vec3(2, -2, -4));
  EXPECT_EQ(mesh.indices.size(), 9u);
}

TEST_F(PlyTest, ListTypesOfFaces) {
  // Signed and unsigned count and index types.
  for (const char* types : {"uchar int", "char uint", "ushort short", "uint ushort", "int uchar",
                            "uint8 int32", "int16 uint16", "uint32 int8"}) {
    SCOPED_TRACE(types);
    std::string text =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list " +
        std::string(types) + " vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0.5\n3 0 1 2\n";
    expect_triangle(read_ok("lt.ply", text));
  }
}

TEST_F(PlyTest, NanAndInfPositionsAreReadThrough) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "nan 0 0\n1 inf -inf\n0 1e400 -1e-400\n3 0 1 2\n";
  Mesh mesh = read_ok("nan.ply", text);
  ASSERT_EQ(mesh.positions.size(), 3u);
  EXPECT_TRUE(std::isnan(mesh.positions[0].x));
  EXPECT_TRUE(std::isinf(mesh.positions[1].y) && mesh.positions[1].y > 0);
  EXPECT_TRUE(std::isinf(mesh.positions[1].z) && mesh.positions[1].z < 0);
  EXPECT_TRUE(std::isinf(mesh.positions[2].y) && mesh.positions[2].y > 0);
  EXPECT_EQ(mesh.positions[2].z, 0.0f);
  EXPECT_THAT(mesh.indices, ElementsAre(0u, 1u, 2u));

  Bytes body;
  body.xyz(std::nanf(""), 0, 0).xyz(1, INFINITY, -INFINITY).xyz(0, 1, 0).face({0, 1, 2});
  Mesh binary = read_ok("nanb.ply", binary_header("binary_little_endian", 3, 1) + body.str());
  ASSERT_EQ(binary.positions.size(), 3u);
  EXPECT_TRUE(std::isnan(binary.positions[0].x));
  EXPECT_TRUE(std::isinf(binary.positions[1].y));
}

TEST_F(PlyTest, DoublePositionsPastFloatRangeBecomeInfinite) {
  Bytes body;
  body.put(1e300).put(-1e300).put(0.5);
  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\n"
      "property double y\nproperty double z\nend_header\n";
  Mesh mesh = read_ok("huge.ply", header + body.str());
  ASSERT_EQ(mesh.positions.size(), 1u);
  EXPECT_TRUE(std::isinf(mesh.positions[0].x) && mesh.positions[0].x > 0);
  EXPECT_TRUE(std::isinf(mesh.positions[0].y) && mesh.positions[0].y < 0);
  EXPECT_EQ(mesh.positions[0].z, 0.5f);
}

// ---- errors --------------------------------------------------------------------

TEST_F(PlyTest, MissingFile) {
  std::string path = (dir_ / "missing.ply").string();
  Result<Mesh> result = read_ply(path);
  ASSERT_FALSE(result.ok());
  EXPECT_THAT(result.error().message, StartsWith(path));
  EXPECT_THAT(result.error().message, HasSubstr("no such file"));
}

TEST_F(PlyTest, DirectoryIsNotAFile) {
  fs::create_directories(dir_ / "dir.ply");
  std::string path = (dir_ / "dir.ply").string();
  Result<Mesh> result = read_ply(path);
  ASSERT_FALSE(result.ok());
  EXPECT_THAT(result.error().message, StartsWith(path));
  EXPECT_THAT(result.error().message, HasSubstr("directory"));
}

TEST_F(PlyTest, EmptyFile) { expect_error("empty.ply", "", "empty"); }

TEST_F(PlyTest, NotAPlyFile) {
  expect_error("obj.ply", "v 0 0 0\nv 1 0 0\n", "not a PLY file");
  expect_error("plyx.ply", "plyx\nformat ascii 1.0\nend_header\n", "not a PLY file");
  expect_error("pl.ply", "pl", "not a PLY file");
}

TEST_F(PlyTest, UnknownFormat) {
  expect_error("fmt.ply", replaced(kAsciiTriangle, "ascii", "binary_middle_endian"),
               "unknown format");
  expect_error("ver.ply", replaced(kAsciiTriangle, "1.0", "2.0"), "version");
  expect_error("nofmt.ply", "ply\nelement vertex 0\nproperty float x\nend_header\n", "format");
}

TEST_F(PlyTest, HeaderWithoutEndHeader) {
  std::string text = kAsciiTriangle.substr(0, kAsciiTriangle.find("end_header"));
  expect_error("noend.ply", text, "end_header");
  expect_error("only.ply", "ply\n", "end_header");
}

TEST_F(PlyTest, BadHeaderLines) {
  expect_error("prop.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n",
               "property before any element");
  expect_error("type.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
               "unknown property type");
  expect_error("listtype.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list float int vertex_indices\n"
               "end_header\n",
               "list count type");
  expect_error("count.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "count");
  expect_error("count2.ply",
               "ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nend_header\n",
               "count");
  expect_error("keyword.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n",
               "unknown header line");
}

TEST_F(PlyTest, NoVertexElement) {
  expect_error("novert.ply",
               "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\n"
               "end_header\n",
               "no vertex element");
}

TEST_F(PlyTest, NoXyz) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float w\nend_header\n0 0 0\n";
  expect_error("noz.ply", text, "no z property");
}

TEST_F(PlyTest, FaceWithoutIndexList) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int corners\nend_header\n"
      "0 0 0\n3 0 0 0\n";
  expect_error("nolist.ply", text, "vertex_indices");
}

TEST_F(PlyTest, TruncatedAsciiVertexData) {
  std::string text = kAsciiTriangle.substr(0, kAsciiTriangle.find("0 1 0.5"));
  expect_error("trunc.ply", text, "truncated vertex data (read 2 of 3 vertices)");
}

TEST_F(PlyTest, TruncatedAsciiFaceData) {
  std::string text = kAsciiTriangle.substr(0, kAsciiTriangle.size() - 3);
  expect_error("trunc.ply", text, "truncated face data (read 0 of 1 faces)");
}

TEST_F(PlyTest, TruncatedBinaryVertexData) {
  std::string file = binary_triangle(false);
  size_t data_start = file.find("end_header\n") + 11;
  expect_error("truncb.ply", file.substr(0, data_start + 30), "truncated");
  expect_error("truncb.ply", file.substr(0, data_start + 30), "count");
}

TEST_F(PlyTest, TruncatedBinaryFaceData) {
  std::string file = binary_triangle(false);
  expect_error("truncf.ply", file.substr(0, file.size() - 1),
               "truncated face data (read 0 of 1 faces)");
  Bytes body;
  body.xyz(0, 0, 0).xyz(1, 0, 0).xyz(0, 1, 0).face({0, 1, 2}).face({2, 1, 0});
  std::string two = binary_header("binary_little_endian", 3, 2) + body.str();
  expect_error("truncf2.ply", two.substr(0, two.size() - 5),
               "truncated face data (read 1 of 2 faces)");
}

TEST_F(PlyTest, AsciiGarbage) {
  expect_error("garbage.ply", replaced(kAsciiTriangle, "1 0 0", "abc 0 0"),
               "bad number 'abc' in vertex data (vertex 1)");
  expect_error("garbage2.ply", replaced(kAsciiTriangle, "3 0 1 2", "3 0 1 2x", true),
               "bad number '2x' in face data (face 0)");
  expect_error("garbage3.ply", replaced(kAsciiTriangle, "0 1 0.5", "\x01\xff 1 0.5"), "bad number");
  expect_error("garbage4.ply", replaced(kAsciiTriangle, "3 0 1 2", "2.5 0 1 2", true),
               "bad list count");
}

TEST_F(PlyTest, IndexOutOfRange) {
  expect_error("range.ply", replaced(kAsciiTriangle, "3 0 1 2", "3 0 1 3", true),
               "face 0 has vertex index 3 out of range (3 vertices)");

  Bytes body;
  body.xyz(0, 0, 0).xyz(1, 0, 0).xyz(0, 1, 0).face({0, 1, 2}).face({0, 1, 1000000});
  expect_error("rangeb.ply", binary_header("binary_little_endian", 3, 2) + body.str(),
               "face 1 has vertex index 1000000 out of range");
}

TEST_F(PlyTest, NegativeIndex) {
  expect_error("neg.ply", replaced(kAsciiTriangle, "3 0 1 2", "3 0 -1 2", true),
               "face 0 has a negative vertex index (-1)");

  Bytes body;
  body.xyz(0, 0, 0).xyz(1, 0, 0).xyz(0, 1, 0).face({0, 1, 2}).face({2, -5, 0});
  expect_error("negb.ply", binary_header("binary_little_endian", 3, 2) + body.str(),
               "face 1 has a negative vertex index (-5)");
}

TEST_F(PlyTest, NegativeListCountInBinary) {
  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list char int vertex_indices\nend_header\n";
  Bytes body;
  body.xyz(0, 0, 0).xyz(1, 0, 0).xyz(0, 1, 0).put<int8_t>(-3).put<int32_t>(0);
  expect_error("negcount.ply", header + body.str(), "face 0 has a bad list count (-3)");
}

TEST_F(PlyTest, AbsurdCountsAreRefusedBeforeAllocating) {
  // Binary: 4e9 vertices of 12 bytes in a 40-byte body.
  Bytes body;
  body.xyz(0, 0, 0).xyz(1, 0, 0).xyz(0, 1, 0).face({0, 1, 2});
  std::string header =
      replaced(binary_header("binary_little_endian", 0, 1), "vertex 0", "vertex 4000000000");
  expect_error("hugev.ply", header + body.str(), "vertex count 4000000000");
  // Binary: more faces than bytes.
  expect_error("hugef.ply", binary_header("binary_little_endian", 3, 2000000000) + body.str(),
               "face count");
  // Binary: a skipped element with an absurd count.
  expect_error("hugee.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
               "property float y\nproperty float z\nelement edge 18446744073709551615\n"
               "property int a\nend_header\n" +
                   std::string(16, '\0'),
               "edge count");
  // Binary: a list count past the end of the file.
  Bytes list;
  list.xyz(0, 0, 0).put<uint8_t>(255).put<int32_t>(0);
  expect_error("hugel.ply", binary_header("binary_little_endian", 1, 1) + list.str(),
               "truncated face data");
  // More vertices than 32-bit indices address.
  expect_error("hugei.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\n"
               "property float x\nproperty float y\nproperty float z\nend_header\n",
               "32-bit");
  // ASCII: reservations are capped; the data runs out.
  expect_error("hugea.ply", replaced(kAsciiTriangle, "vertex 3", "vertex 4000000000"),
               "truncated vertex data");
  expect_error("hugeaf.ply", replaced(kAsciiTriangle, "face 1", "face 3000000000"),
               "truncated face data (read 1 of 3000000000 faces)");
  expect_error("hugeal.ply", replaced(kAsciiTriangle, "3 0 1 2", "4000000000 0 1 2", true),
               "truncated face data");
}

// ---- robustness ------------------------------------------------------------------

// A result is acceptable if it is an error naming the file, or a mesh whose
// attribute arrays match its positions and whose indices are all in range.
void expect_sane(const Result<Mesh>& result, const std::string& path) {
  if (!result.ok()) {
    EXPECT_THAT(result.error().message, StartsWith(path));
    return;
  }
  const Mesh& mesh = result.value();
  EXPECT_EQ(mesh.indices.size() % 3, 0u);
  for (uint32_t index : mesh.indices) ASSERT_LT(index, mesh.positions.size());
  EXPECT_TRUE(mesh.normals.empty() || mesh.normals.size() == mesh.positions.size());
  EXPECT_TRUE(mesh.colors.empty() || mesh.colors.size() == mesh.positions.size());
  EXPECT_TRUE(mesh.uvs.empty() || mesh.uvs.size() == mesh.positions.size());
}

std::string fuzz_binary_seed() {
  std::string header =
      "ply\nformat binary_little_endian 1.0\n"
      "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float u\nproperty float v\n"
      "element face 3\nproperty list uchar int vertex_indices\n"
      "element edge 2\nproperty list ushort uint ends\nproperty short crease\nend_header\n";
  Bytes body;
  for (int i = 0; i < 5; ++i) {
    body.xyz(static_cast<float>(i), 1, 2).xyz(0, 0, 1);
    body.put<uint8_t>(static_cast<uint8_t>(40 * i)).put<uint8_t>(7).put<uint8_t>(200);
    body.put(0.25f * static_cast<float>(i)).put(0.5f);
  }
  body.face({0, 1, 2}).face({1, 2, 3, 4}).face({4, 3, 2, 1, 0});
  body.put<uint16_t>(2).put<uint32_t>(0).put<uint32_t>(1).put<int16_t>(3);
  body.put<uint16_t>(2).put<uint32_t>(3).put<uint32_t>(4).put<int16_t>(-3);
  return header + body.str();
}

std::string fuzz_ascii_seed() {
  return "ply\nformat ascii 1.0\n"
         "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
         "property float s\nproperty float t\n"
         "element face 3\nproperty list uchar int vertex_indices\n"
         "element edge 2\nproperty list ushort uint ends\nproperty short crease\nend_header\n"
         "0 1 2 0 7 200 255 0 0.5\n"
         "1 1 2 40 7 200 128 0.25 0.5\n"
         "2 1 2 80 7 200 0 0.5 0.5\n"
         "3 1 2 120 7 200 255 0.75 0.5\n"
         "4 1 2 160 7 200 255 1 0.5\n"
         "3 0 1 2\n4 1 2 3 4\n5 4 3 2 1 0\n"
         "2 0 1 3\n2 3 4 -3\n";
}

TEST_F(PlyTest, FuzzSeedsAreValid) {
  Mesh binary = read_ok("seed.ply", fuzz_binary_seed());
  EXPECT_EQ(binary.positions.size(), 5u);
  EXPECT_EQ(binary.indices.size(), 3u * (1 + 2 + 3));
  EXPECT_EQ(binary.normals.size(), 5u);
  EXPECT_EQ(binary.colors.size(), 5u);
  EXPECT_EQ(binary.uvs.size(), 5u);
  Mesh ascii = read_ok("seed.ply", fuzz_ascii_seed());
  EXPECT_EQ(ascii.positions.size(), 5u);
  EXPECT_EQ(ascii.indices, binary.indices);
  EXPECT_EQ(ascii.colors.size(), 5u);
  EXPECT_EQ(ascii.uvs.size(), 5u);
}

TEST_F(PlyTest, FuzzTruncationAtEveryLength) {
  for (const std::string& seed : {fuzz_binary_seed(), fuzz_ascii_seed()}) {
    bool binary = seed.find("binary") != std::string::npos;
    for (size_t length = 0; length < seed.size(); ++length) {
      SCOPED_TRACE((binary ? "binary, length " : "ascii, length ") + std::to_string(length));
      std::string path = write("cut.ply", seed.substr(0, length));
      Result<Mesh> result = read_ply(path);
      expect_sane(result, path);
      // Every byte of a binary file matters: a cut one always fails.
      if (binary) {
        EXPECT_FALSE(result.ok());
      }
    }
  }
}

TEST_F(PlyTest, FuzzRandomByteFlips) {
  std::mt19937 rng(20240611);
  for (const std::string& seed : {fuzz_binary_seed(), fuzz_ascii_seed()}) {
    std::uniform_int_distribution<size_t> position(0, seed.size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> flips(1, 4);
    // Half the variants corrupt anywhere, half only the data section.
    size_t data_start = seed.find("end_header\n") + 11;
    std::uniform_int_distribution<size_t> data_position(data_start, seed.size() - 1);
    for (int variant = 0; variant < 300; ++variant) {
      std::string corrupt = seed;
      int n = flips(rng);
      for (int k = 0; k < n; ++k) {
        size_t at = variant % 2 == 0 ? position(rng) : data_position(rng);
        corrupt[at] = static_cast<char>(byte(rng));
      }
      SCOPED_TRACE("variant " + std::to_string(variant));
      std::string path = write("flip.ply", corrupt);
      expect_sane(read_ply(path), path);
    }
  }
}

}  // namespace
}  // namespace catmull::io
