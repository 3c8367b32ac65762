// Tests of catmull::io::load_model:
// (a) every glTF 2, glTF 1, OBJ, PLY and STL file of assimp's test models
//     (Debian's assimp-testmodels, /usr/share/assimp/models) that assimp
//     itself can read loads, or fails with a clear error, and renders;
// (b) the broken glTF files of the issue each meet the import policy;
// (c) specific checks on known models, and on small files written here
//     whose raw values are known exactly (uv, transforms, materials,
//     samplers, cameras, NaN positions, colours, missing textures).
// The whole program takes about 3 s, 7 s under the sanitizers (assimp itself
// is not instrumented), so the walk covers every file in both builds.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <assimp/Importer.hpp>

#include "catmull/io/model.h"

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "catmull/framebuffer.h"
#include "catmull/renderer.h"
#include "catmull/texture.h"

namespace catmull::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const fs::path kModels = "/usr/share/assimp/models";
constexpr int kWidth = 64;
constexpr int kHeight = 48;

std::string model(const std::string& relative) { return (kModels / relative).string(); }

bool have_models() { return fs::is_directory(kModels / "glTF2"); }

#define REQUIRE_MODELS() \
  if (!have_models()) GTEST_SKIP() << "assimp-testmodels is not installed (" << kModels << ")"

// Renders `scene` at 64 x 48, framed by its bounds; returns the error text,
// empty on success.
std::string render_problem(const Scene& scene) {
  if (Result<void> v = validate(scene); !v) return "validate: " + v.error().message;
  RenderOptions options;
  options.width = kWidth;
  options.height = kHeight;
  options.threads = 1;
  options.aovs = kAovId;
  const Camera camera = frame_bounds(scene.bounds(), float(kWidth) / float(kHeight));
  Renderer renderer;
  Framebuffer fb;
  Result<RenderStats> r = renderer.render(scene, camera, options, fb);
  if (!r) return "render: " + r.error().message;
  if (fb.color.size() != size_t(kWidth) * kHeight * 4) return "render: no image";
  if (r.value().triangles_in != scene.triangle_count()) return "render: triangle count differs";
  return {};
}

// A fresh directory for files written by one test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("catmull_import_" + std::to_string(::getpid()) + "_" +
                                         info->test_suite_name() + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  void write(const std::string& name, const std::string& data) const {
    fs::create_directories((path_ / name).parent_path());
    std::ofstream(path_ / name, std::ios::binary) << data;
  }

 private:
  fs::path path_;
};

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

float srgb_decode(float c) {
  return c <= 0.04045f ? c / 12.92f : float(std::pow((c + 0.055) / 1.055, 2.4));
}

// ---- (a) the directory walk -------------------------------------------------------

class ImportWalk : public ::testing::TestWithParam<const char*> {};

TEST_P(ImportWalk, EveryReadableModelLoadsOrFailsClearlyAndRenders) {
  REQUIRE_MODELS();
  static const std::set<std::string> kExtensions = {".gltf", ".glb", ".obj", ".ply", ".stl"};
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(kModels / GetParam())) {
    if (!entry.is_regular_file()) continue;
    const fs::path& p = entry.path();
    bool invalid = false;
    for (const auto& part : p) invalid = invalid || part == "invalid";
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (invalid || !kExtensions.count(ext)) continue;
    files.push_back(p);
  }
  std::sort(files.begin(), files.end());
  int loaded = 0, errored = 0, unreadable = 0;
  for (const fs::path& p : files) {
    const std::string path = p.string();
    {
      Assimp::Importer bare;
      if (bare.ReadFile(path, 0) == nullptr) {
        ++unreadable;  // assimp itself refuses it: the broken-file tests cover the issue's ones
        continue;
      }
    }
    Result<ImportResult> r = load_model(path);
    if (!r) {
      ++errored;
      // assimp read it, so only our policy can refuse it: nothing drawable.
      EXPECT_THAT(r.error().message, StartsWith(path + ": no triangles to render")) << path;
      continue;
    }
    ++loaded;
    for (const std::string& w : r.value().warnings) EXPECT_THAT(w, StartsWith(path + ": "));
    EXPECT_GT(r.value().scene.triangle_count(), 0u) << path;
    EXPECT_EQ(render_problem(r.value().scene), "") << path;
  }
  std::printf(
      "[ import   ] %s: %zu files: %d loaded and rendered, %d refused (no triangles), %d "
      "unreadable by assimp\n",
      GetParam(), files.size(), loaded, errored, unreadable);
  RecordProperty("loaded", loaded);
  RecordProperty("errored", errored);
  RecordProperty("unreadable", unreadable);
  EXPECT_GT(loaded, 0);
}

INSTANTIATE_TEST_SUITE_P(AssimpTestModels, ImportWalk,
                         ::testing::Values("glTF2", "glTF", "OBJ", "PLY", "STL"));

// ---- (b) the issue's broken files ---------------------------------------------------

TEST(ImportBroken, BoxWithInfinitesIsAnErrorNamingTheFile) {
  REQUIRE_MODELS();
  // Every vertex has an infinite x: all 12 triangles are dropped, nothing is left.
  const std::string path = model("glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb");
  Result<ImportResult> r = load_model(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, path +
                                   ": no triangles to render (all 12 triangles had NaN/Inf "
                                   "positions or out-of-range indices)");
}

TEST(ImportBroken, IndexOutOfRangeRendersWithOneWarningGivingTheCount) {
  REQUIRE_MODELS();
  const std::string path = model("glTF2/IndexOutOfRange/IndexOutOfRange.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().scene.triangle_count(), 11u);
  EXPECT_THAT(r.value().warnings,
              ::testing::ElementsAre(
                  path + ": dropped 1 triangles with NaN/Inf positions or out-of-range indices"));
  EXPECT_EQ(render_problem(r.value().scene), "");
}

TEST(ImportBroken, AllIndicesOutOfRangeIsAnErrorNamingTheFile) {
  REQUIRE_MODELS();
  const std::string path = model("glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, path + ": Mesh \"Mesh\" has no faces");
}

TEST(ImportBroken, MissingBinIsAnErrorNamingTheFile) {
  REQUIRE_MODELS();
  const std::string path = model("glTF2/MissingBin/BoxTextured.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            path + ": GLTF: could not open referenced file \"BoxTextured0.bin\"");
}

TEST(ImportBroken, RecursiveNodesIsAnErrorNamingTheFile) {
  REQUIRE_MODELS();
  const std::string path = model("glTF2/RecursiveNodes/RecursiveNodes.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.error().message, StartsWith(path + ": "));
  EXPECT_THAT(r.error().message, HasSubstr("recursive reference"));
}

TEST(ImportBroken, IncorrectVertexArraysRendersWithWarnings) {
  REQUIRE_MODELS();
  // Four triangle meshes (two of them truncated by one vertex) and four line
  // meshes: the triangles render, the truncation and the lines are warnings.
  const std::string path = model("glTF2/IncorrectVertexArrays/Cube.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().scene.meshes.size(), 4u);
  EXPECT_EQ(r.value().scene.triangle_count(), 12u + 11u + 12u + 11u);
  EXPECT_THAT(r.value().warnings,
              ::testing::Contains(
                  path + ": assimp: The number of vertices was not compatible with the TRIANGLES "
                         "mode. Some vertices were dropped. (2 times)"));
  EXPECT_THAT(r.value().warnings,
              ::testing::Contains(
                  path + ": skipped 0 point and 70 line primitives (only triangles are rendered)"));
  EXPECT_EQ(render_problem(r.value().scene), "");
}

TEST(ImportBroken, NoSceneIsAnErrorNamingTheFile) {
  REQUIRE_MODELS();
  const std::string path = model("glTF2/TestNoRootNode/NoScene.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, path + ": GLTF: No scene");
  // A scene without nodes reads, but holds nothing to draw.
  const std::string empty = model("glTF2/TestNoRootNode/SceneWithoutNodes.gltf");
  Result<ImportResult> e = load_model(empty);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message, empty + ": no triangles to render");
}

TEST(ImportBroken, MissingFileIsAnError) {
  Result<ImportResult> r = load_model("/nonexistent/model.glb");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "/nonexistent/model.glb: no such file");
}

// ---- (c) known models ------------------------------------------------------------------

TEST(ImportModels, CylinderEngineFlattensEveryNodeInstance) {
  REQUIRE_MODELS();
  const std::string path = model("glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Scene& scene = r.value().scene;
  EXPECT_TRUE(r.value().warnings.empty()) << joined(r.value().warnings);
  // 34 meshes in the file, referenced by 115 nodes.
  EXPECT_EQ(scene.meshes.size(), 115u);
  EXPECT_EQ(scene.triangle_count(), 121496u);
  // assimp's own flattening puts the same triangles in the same place.
  Assimp::Importer importer;
  const aiScene* flat =
      importer.ReadFile(path, aiProcess_PreTransformVertices | aiProcess_Triangulate);
  ASSERT_NE(flat, nullptr);
  size_t faces = 0;
  aiVector3D lo(1e30f), hi(-1e30f);
  for (unsigned m = 0; m < flat->mNumMeshes; ++m) {
    faces += flat->mMeshes[m]->mNumFaces;
    for (unsigned v = 0; v < flat->mMeshes[m]->mNumVertices; ++v) {
      const aiVector3D& p = flat->mMeshes[m]->mVertices[v];
      lo = aiVector3D(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z));
      hi = aiVector3D(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
    }
  }
  EXPECT_EQ(faces, scene.triangle_count());
  const Bounds b = scene.bounds();
  const float tolerance = 1e-4f * (hi - lo).Length();
  EXPECT_NEAR(b.min.x, lo.x, tolerance);
  EXPECT_NEAR(b.min.y, lo.y, tolerance);
  EXPECT_NEAR(b.min.z, lo.z, tolerance);
  EXPECT_NEAR(b.max.x, hi.x, tolerance);
  EXPECT_NEAR(b.max.y, hi.y, tolerance);
  EXPECT_NEAR(b.max.z, hi.z, tolerance);
  for (const Mesh& m : scene.meshes) {
    ASSERT_EQ(m.normals.size(), m.positions.size());
    for (const glm::vec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-5f);
  }
  // Its camera has a zfar.
  ASSERT_EQ(scene.cameras.size(), 1u);
  EXPECT_FLOAT_EQ(scene.cameras[0].far, 1e6f);
  EXPECT_NEAR(scene.cameras[0].view_angle_deg, 0.3143463730812073 * 180.0 / M_PI, 1e-4);
  EXPECT_EQ(render_problem(scene), "");
}

TEST(ImportModels, TexturedBoxHasItsTextureAndSampler) {
  REQUIRE_MODELS();
  // External image, .glb-embedded image, data-URI image.
  for (const char* file :
       {"glTF2/BoxTextured-glTF/BoxTextured.gltf", "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
        "glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf"}) {
    SCOPED_TRACE(file);
    Result<ImportResult> r = load_model(model(file));
    ASSERT_TRUE(r.ok()) << r.error().message;
    const Scene& scene = r.value().scene;
    EXPECT_TRUE(r.value().warnings.empty()) << joined(r.value().warnings);
    ASSERT_EQ(scene.meshes.size(), 1u);
    const Material& mat = scene.meshes[0].material;
    EXPECT_TRUE(mat.pbr);
    ASSERT_TRUE(mat.base_color_texture.valid());
    ASSERT_EQ(scene.textures.size(), 1u);
    const Texture& t = *scene.textures[size_t(mat.base_color_texture.texture)];
    EXPECT_EQ(t.width(), 211);
    EXPECT_EQ(t.height(), 211);
    EXPECT_EQ(t.color_space(), ColorSpace::kSrgb);
    // The .gltf: wrapS MIRRORED_REPEAT, wrapT CLAMP_TO_EDGE; the others
    // REPEAT; all minFilter NEAREST_MIPMAP_LINEAR.
    const bool external = std::string(file).ends_with("glTF/BoxTextured.gltf");
    EXPECT_EQ(mat.base_color_texture.sampler.wrap_u,
              external ? Wrap::kMirroredRepeat : Wrap::kRepeat);
    EXPECT_EQ(mat.base_color_texture.sampler.wrap_v, external ? Wrap::kClampToEdge : Wrap::kRepeat);
    EXPECT_EQ(mat.base_color_texture.sampler.filter, TextureFilter::kTrilinear);
    EXPECT_FLOAT_EQ(mat.metallic, 0.0f);
    EXPECT_EQ(scene.meshes[0].uvs.size(), scene.meshes[0].positions.size());
    EXPECT_EQ(render_problem(scene), "");
  }
}

TEST(ImportModels, ObjWithMtlHasPerMeshMaterials) {
  REQUIRE_MODELS();
  const std::string path = model("OBJ/cube_usemtl.obj");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Scene& scene = r.value().scene;
  ASSERT_EQ(scene.meshes.size(), 4u);
  std::set<std::string> names;
  for (const Mesh& m : scene.meshes) {
    names.insert(m.material.name);
    EXPECT_FALSE(m.material.pbr);
    if (m.material.name == "mtl") {
      EXPECT_FLOAT_EQ(m.material.shininess, 200.0f);
      EXPECT_FLOAT_EQ(m.material.specular.x, 0.05f);
      EXPECT_EQ(m.material.base_color, glm::vec4(1.0f));
    } else if (m.material.name == "mtl2") {
      EXPECT_FLOAT_EQ(m.material.shininess, 16.0f);
      EXPECT_FLOAT_EQ(m.material.specular.x, 0.375f);
    } else if (m.material.name == "mtl3") {
      EXPECT_FALSE(
          m.material.base_color.has_value());  // not in the library: the renderer's default
    }
  }
  EXPECT_EQ(names, (std::set<std::string>{"mtl", "mtl2", "mtl3"}));
  EXPECT_THAT(r.value().warnings,
              ::testing::ElementsAre(
                  path + ": assimp: OBJ: failed to locate material mtl3, creating new material"));

  // Textures named with '\' (".\SpiderTex.jpg"): four of the library's five
  // materials are used, each with its own image.
  const std::string spider = model("OBJ/spider.obj");
  Result<ImportResult> s = load_model(spider);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s.value().scene.meshes.size(), 19u);
  EXPECT_EQ(s.value().scene.textures.size(), 4u);
  std::set<std::string> spider_materials;
  for (const Mesh& m : s.value().scene.meshes) {
    spider_materials.insert(m.material.name);
    EXPECT_TRUE(m.material.base_color_texture.valid()) << m.material.name;
    if (m.material.name == "Skin") {
      EXPECT_EQ(m.material.base_color, glm::vec4(0.827451f, 0.792157f, 0.772549f, 1.0f));
    }
  }
  EXPECT_EQ(spider_materials, (std::set<std::string>{"Augentex", "BeinTex", "HLeibTex", "Skin"}));
  EXPECT_EQ(render_problem(s.value().scene), "");
}

TEST(ImportModels, MissingMaterialLibraryIsAWarning) {
  REQUIRE_MODELS();
  const std::string path = model("OBJ/cube_mtllib_after_g.obj");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_THAT(r.value().warnings,
              ::testing::ElementsAre(
                  path + ": assimp: OBJ: Unable to locate material file cube_mtllib_after_g.mat"));
  Result<ImportResult> strict = load_model(path, ImportOptions{.strict = true});
  ASSERT_FALSE(strict.ok());
  EXPECT_THAT(strict.error().message, HasSubstr("Unable to locate material file"));
}

TEST(ImportModels, StlGetsUnitFlatNormals) {
  REQUIRE_MODELS();
  for (const char* file : {"STL/Spider_binary.stl", "STL/Spider_ascii.stl", "STL/Wuson.stl"}) {
    SCOPED_TRACE(file);
    Result<ImportResult> r = load_model(model(file));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r.value().warnings.empty()) << joined(r.value().warnings);
    for (const Mesh& m : r.value().scene.meshes) {
      ASSERT_EQ(m.normals.size(), m.positions.size());
      for (size_t t = 0; t < m.triangle_count(); ++t) {
        // Faceted: the three corners share one unit normal (the file's
        // facet normal, or the face's own where the file wrote zero).
        const uint32_t* i = &m.indices[t * 3];
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(glm::length(m.normals[i[k]]), 1.0f, 1e-5f);
        // (Joining identical vertices merges normals equal to within 1e-5.)
        ASSERT_LT(glm::length(m.normals[i[0]] - m.normals[i[1]]), 1e-4f) << t;
        ASSERT_LT(glm::length(m.normals[i[0]] - m.normals[i[2]]), 1e-4f) << t;
      }
    }
  }
}

TEST(ImportModels, VertexColours) {
  REQUIRE_MODELS();
  // PLY float colours are linear: as stored.
  Result<ImportResult> f = load_model(model("PLY/float-color.ply"));
  ASSERT_TRUE(f.ok()) << f.error().message;
  ASSERT_EQ(f.value().scene.meshes.size(), 1u);
  for (const glm::vec4& c : f.value().scene.meshes[0].colors)
    EXPECT_EQ(c, glm::vec4(0.0f, 0.0f, 1.0f, 1.0f));
  EXPECT_FALSE(f.value().scene.meshes[0].material.base_color.has_value());  // PLY has no materials

  // OBJ colours (8-bit values written as decimals) are sRGB-decoded.
  Result<ImportResult> o = load_model(model("OBJ/cube_with_vertexcolors.obj"));
  ASSERT_TRUE(o.ok()) << o.error().message;
  const Mesh& cube = o.value().scene.meshes.at(0);
  ASSERT_EQ(cube.colors.size(), cube.positions.size());
  bool found = false;
  for (size_t v = 0; v < cube.positions.size(); ++v) {
    if (cube.positions[v] != glm::vec3(0.0f)) continue;  // "v 0 0 0 0.48627 0.43137 0.47059"
    found = true;
    EXPECT_NEAR(cube.colors[v].r, srgb_decode(0.48627f), 1e-6f);
    EXPECT_NEAR(cube.colors[v].g, srgb_decode(0.43137f), 1e-6f);
    EXPECT_NEAR(cube.colors[v].b, srgb_decode(0.47059f), 1e-6f);
  }
  EXPECT_TRUE(found);
}

TEST(ImportModels, PlyByteColoursAreSrgbDecoded) {
  TempDir dir;
  dir.write("c.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty "
            "float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0 128 0 255 128\n1 0 0 128 0 255 128\n0 1 0 128 0 255 128\n3 0 1 2\n");
  Result<ImportResult> r = load_model(dir.file("c.ply"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Mesh& m = r.value().scene.meshes.at(0);
  ASSERT_EQ(m.colors.size(), 3u);
  for (const glm::vec4& c : m.colors) {
    EXPECT_NEAR(c.r, srgb_decode(128.0f / 255.0f), 1e-6f);
    EXPECT_EQ(c.g, 0.0f);
    EXPECT_NEAR(c.b, 1.0f, 1e-6f);
    EXPECT_NEAR(c.a, 128.0f / 255.0f, 1e-6f);  // alpha is linear
  }
}

TEST(ImportModels, GltfCameras) {
  REQUIRE_MODELS();
  Result<ImportResult> r = load_model(model("glTF2/cameras/Cameras.gltf"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const std::vector<Camera>& cams = r.value().scene.cameras;
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[0].projection, Projection::kPerspective);
  EXPECT_EQ(cams[0].position, glm::vec3(0.5f, 0.5f, 3.0f));
  EXPECT_EQ(cams[0].focal_point, glm::vec3(0.5f, 0.5f, 2.0f));
  EXPECT_EQ(cams[0].view_up, glm::vec3(0.0f, 1.0f, 0.0f));
  EXPECT_FLOAT_EQ(cams[0].view_angle_deg, float(0.7 * 180.0 / M_PI));
  EXPECT_FLOAT_EQ(cams[0].near, 0.01f);
  EXPECT_FLOAT_EQ(cams[0].far, 100.0f);
  EXPECT_EQ(cams[1].projection, Projection::kOrthographic);
  EXPECT_FLOAT_EQ(cams[1].ortho_height, 2.0f);
  EXPECT_FALSE(r.value().scene.camera.has_value());
}

// ---- (c) a glTF written here, every raw value known -----------------------------------

// Little-endian bytes of a glTF buffer.
class Buffer {
 public:
  size_t offset() const { return data_.size(); }
  Buffer& f(float v) {
    char raw[4];
    std::memcpy(raw, &v, 4);
    data_.append(raw, 4);
    return *this;
  }
  Buffer& u16(uint16_t v) {
    data_.push_back(char(v & 0xFF));
    data_.push_back(char(v >> 8));
    return *this;
  }
  void align4() {
    while (data_.size() % 4) data_.push_back('\0');
  }
  const std::string& str() const { return data_; }

 private:
  std::string data_;
};

// Two RGBA texels, as PNG.
std::string tiny_png() {
  const uint8_t texels[8] = {255, 0, 0, 255, 0, 0, 255, 255};
  std::string out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        static_cast<std::string*>(ctx)->append(static_cast<char*>(data), size_t(size));
      },
      &out, 2, 1, 4, texels, 8);
  return out;
}

// The quad's raw uvs (glTF: v down), chosen away from 0 and 1.
constexpr float kQuadUv[4][2] = {{0.1f, 0.9f}, {0.9f, 0.9f}, {0.9f, 0.1f}, {0.1f, 0.1f}};

// quad.gltf: a unit quad in z = 0 (normals +z, uvs kQuadUv), instanced by a
// translated node and a mirrored node; a three-triangle mesh whose last
// triangle has a NaN vertex; a perspective camera without zfar; an
// orthographic camera turned to look down -X. One image used by colour and
// data slots.
void write_quad_gltf(const TempDir& dir) {
  Buffer b;
  const size_t pos = b.offset();
  const float quad[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : quad) b.f(p[0]).f(p[1]).f(p[2]);
  const size_t nrm = b.offset();
  for (int i = 0; i < 4; ++i) b.f(0).f(0).f(1);
  const size_t uv = b.offset();
  for (const auto& t : kQuadUv) b.f(t[0]).f(t[1]);
  const size_t tri_pos = b.offset();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float tris[9][3] = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 0, 1},  {1, 1, 1},
                            {0, 1, 1}, {2, 0, 1}, {3, 0, 1}, {nan, 1, 1}};
  for (const auto& p : tris) b.f(p[0]).f(p[1]).f(p[2]);
  const size_t idx = b.offset();
  for (uint16_t i : {0, 1, 2, 0, 2, 3}) b.u16(i);
  b.align4();
  dir.write("quad.bin", b.str());
  dir.write("tex.png", tiny_png());
  auto view = [](size_t offset, size_t length) {
    return "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
           ",\"byteLength\":" + std::to_string(length) + "}";
  };
  const std::string json = R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [
    {"children": [1, 2, 3, 4, 5]},
    {"translation": [1, 2, 3], "mesh": 0},
    {"scale": [-1, 1, 1], "mesh": 0},
    {"mesh": 1},
    {"translation": [0, 0, 5], "camera": 0},
    {"translation": [7, 0, 0], "rotation": [0, 0.70710678, 0, 0.70710678], "camera": 1}
  ],
  "cameras": [
    {"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.05}},
    {"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 1.5, "znear": 0.1, "zfar": 50}}
  ],
  "meshes": [
    {"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 4, "material": 0}]},
    {"primitives": [{"attributes": {"POSITION": 3}}]}
  ],
  "materials": [{
    "name": "quad",
    "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1, 0.75], "metallicFactor": 0.3, "roughnessFactor": 0.7,
                             "baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1}},
    "normalTexture": {"index": 1, "scale": 0.5},
    "occlusionTexture": {"index": 1, "strength": 0.25},
    "emissiveTexture": {"index": 0},
    "emissiveFactor": [0.1, 0.2, 0.3],
    "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": true
  }],
  "textures": [{"source": 0, "sampler": 0}, {"source": 0, "sampler": 1}],
  "samplers": [{"wrapS": 10497, "wrapT": 33648, "minFilter": 9729, "magFilter": 9728},
               {"wrapS": 33071, "wrapT": 33071, "magFilter": 9728}],
  "images": [{"uri": "tex.png"}],
  "buffers": [{"uri": "quad.bin", "byteLength": )" +
                           std::to_string(b.str().size()) + R"(}],
  "bufferViews": [)" + view(pos, 48) +
                           "," + view(nrm, 48) + "," + view(uv, 32) + "," + view(tri_pos, 108) +
                           "," + view(idx, 12) + R"(],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
    {"bufferView": 3, "componentType": 5126, "count": 9, "type": "VEC3", "min": [0, 0, 1], "max": [3, 1, 1]},
    {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}
  ]
})";
  dir.write("quad.gltf", json);
}

TEST(ImportGltf, WrittenQuadKeepsEveryValue) {
  TempDir dir;
  write_quad_gltf(dir);
  const std::string path = dir.file("quad.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Scene& scene = r.value().scene;
  // The NaN triangle is dropped with one line; nothing else is reported.
  EXPECT_THAT(r.value().warnings,
              ::testing::ElementsAre(
                  path + ": dropped 1 triangles with NaN/Inf positions or out-of-range indices"));

  // Pre-order: node 1 (translated quad), node 2 (mirrored quad), node 3.
  ASSERT_EQ(scene.meshes.size(), 3u);
  EXPECT_EQ(scene.triangle_count(), 2u + 2u + 2u);
  const Mesh& moved = scene.meshes[0];
  const Mesh& mirrored = scene.meshes[1];
  ASSERT_EQ(moved.positions.size(), 4u);
  ASSERT_EQ(moved.uvs.size(), 4u);
  for (size_t v = 0; v < 4; ++v) {
    // Find the file's vertex by position; its uv is the raw value (to the
    // float rounding of assimp's 1 - v and back: 2^-24 at most).
    const glm::vec3 local = moved.positions[v] - glm::vec3(1, 2, 3);
    const int i = local.x < 0.5f ? (local.y < 0.5f ? 0 : 3) : (local.y < 0.5f ? 1 : 2);
    EXPECT_NEAR(moved.uvs[v].x, kQuadUv[i][0], 1e-7f);
    EXPECT_NEAR(moved.uvs[v].y, kQuadUv[i][1], 1e-7f);
    EXPECT_EQ(moved.normals[v], glm::vec3(0, 0, 1));
    // Tangent along +u (+x), bitangent up the image (+y): right-handed.
    ASSERT_EQ(moved.tangents.size(), 4u);
    EXPECT_NEAR(moved.tangents[v].x, 1.0f, 1e-5f);
    EXPECT_EQ(moved.tangents[v].w, 1.0f);
  }
  // The mirror (det < 0): x negated, normals still +z, winding flipped so the
  // front stays counter-clockwise about the normal, handedness flipped.
  for (size_t t = 0; t < mirrored.triangle_count(); ++t) {
    const uint32_t* i = &mirrored.indices[t * 3];
    const glm::vec3 face = glm::cross(mirrored.positions[i[1]] - mirrored.positions[i[0]],
                                      mirrored.positions[i[2]] - mirrored.positions[i[0]]);
    EXPECT_GT(face.z, 0.0f);
  }
  for (size_t v = 0; v < mirrored.positions.size(); ++v) {
    EXPECT_LE(mirrored.positions[v].x, 0.0f);
    EXPECT_EQ(mirrored.normals[v], glm::vec3(0, 0, 1));
    EXPECT_NEAR(mirrored.tangents[v].x, -1.0f, 1e-5f);
    EXPECT_EQ(mirrored.tangents[v].w, -1.0f);
  }

  // Material: every factor, slot, scale and sampler.
  const Material& m = moved.material;
  EXPECT_EQ(m.name, "quad");
  EXPECT_TRUE(m.pbr);
  EXPECT_EQ(m.base_color, glm::vec4(0.5f, 0.25f, 1.0f, 0.75f));
  EXPECT_FLOAT_EQ(m.metallic, 0.3f);
  EXPECT_FLOAT_EQ(m.roughness, 0.7f);
  EXPECT_EQ(m.emissive, glm::vec3(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(m.alpha_mode, AlphaMode::kMask);
  EXPECT_FLOAT_EQ(m.alpha_cutoff, 0.3f);
  EXPECT_TRUE(m.double_sided);
  ASSERT_TRUE(m.base_color_texture.valid());
  ASSERT_TRUE(m.emissive_texture.valid());
  ASSERT_TRUE(m.metallic_roughness_texture.valid());
  ASSERT_TRUE(m.normal_texture.valid());
  ASSERT_TRUE(m.occlusion_texture.valid());
  EXPECT_FLOAT_EQ(m.normal_texture.scale, 0.5f);
  EXPECT_FLOAT_EQ(m.occlusion_texture.scale, 0.25f);
  // One image: one sRGB Texture for the colour slots, one linear for the data slots.
  ASSERT_EQ(scene.textures.size(), 2u);
  EXPECT_EQ(m.base_color_texture.texture, m.emissive_texture.texture);
  EXPECT_EQ(m.normal_texture.texture, m.metallic_roughness_texture.texture);
  EXPECT_EQ(m.normal_texture.texture, m.occlusion_texture.texture);
  EXPECT_NE(m.base_color_texture.texture, m.normal_texture.texture);
  EXPECT_EQ(scene.textures[size_t(m.base_color_texture.texture)]->color_space(), ColorSpace::kSrgb);
  EXPECT_EQ(scene.textures[size_t(m.normal_texture.texture)]->color_space(), ColorSpace::kLinear);
  EXPECT_EQ(scene.textures[size_t(m.normal_texture.texture)]->width(), 2);
  EXPECT_EQ(m.base_color_texture.sampler.wrap_u, Wrap::kRepeat);
  EXPECT_EQ(m.base_color_texture.sampler.wrap_v, Wrap::kMirroredRepeat);
  EXPECT_EQ(m.base_color_texture.sampler.filter, TextureFilter::kBilinear);  // minFilter LINEAR
  EXPECT_EQ(m.normal_texture.sampler.wrap_u, Wrap::kClampToEdge);
  EXPECT_EQ(m.normal_texture.sampler.filter,
            TextureFilter::kNearest);  // magFilter NEAREST, no minFilter

  // Mesh without a material: glTF's default (white, metallic-roughness).
  EXPECT_TRUE(scene.meshes[2].material.pbr);
  EXPECT_EQ(scene.meshes[2].material.base_color, glm::vec4(1.0f));

  // Cameras: looking down the node's -Z; no zfar: infinite.
  ASSERT_EQ(scene.cameras.size(), 2u);
  const Camera& persp = scene.cameras[0];
  EXPECT_EQ(persp.projection, Projection::kPerspective);
  EXPECT_EQ(persp.position, glm::vec3(0, 0, 5));
  EXPECT_EQ(persp.focal_point, glm::vec3(0, 0, 4));
  EXPECT_FLOAT_EQ(persp.view_angle_deg, float(0.8 * 180.0 / M_PI));
  EXPECT_FLOAT_EQ(persp.near, 0.05f);
  EXPECT_EQ(persp.far, std::numeric_limits<float>::infinity());
  const Camera& ortho = scene.cameras[1];
  EXPECT_EQ(ortho.projection, Projection::kOrthographic);
  EXPECT_FLOAT_EQ(ortho.ortho_height, 3.0f);
  EXPECT_FLOAT_EQ(ortho.far, 50.0f);
  const glm::vec3 dir_x = ortho.focal_point - ortho.position;  // -Z turned 90 degrees about +Y: -X
  EXPECT_NEAR(dir_x.x, -1.0f, 1e-5f);
  EXPECT_NEAR(dir_x.z, 0.0f, 1e-5f);
  EXPECT_EQ(render_problem(scene), "");

  // Strict: the warning is the error.
  Result<ImportResult> strict = load_model(path, ImportOptions{.strict = true});
  ASSERT_FALSE(strict.ok());
  EXPECT_THAT(
      strict.error().message,
      StartsWith(path + ": dropped 1 triangles with NaN/Inf positions or out-of-range indices"));
}

TEST(ImportGltf, DeepHierarchyIsCutWithAWarning) {
  TempDir dir;
  Buffer b;
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) b.f(v);
  dir.write("deep.bin", b.str());
  // A chain of 1100 nodes, the triangle on the first and on the last.
  constexpr int kNodes = 1100;
  std::string nodes;
  for (int i = 0; i < kNodes; ++i) {
    nodes += std::string(i ? "," : "") + "{" + (i == 0 || i == kNodes - 1 ? "\"mesh\":0" : "") +
             (i + 1 < kNodes ? std::string(i == 0 || i == kNodes - 1 ? "," : "") +
                                   "\"children\":[" + std::to_string(i + 1) + "]"
                             : "") +
             "}";
  }
  dir.write("deep.gltf",
            R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[)" + nodes +
                R"(],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
"buffers":[{"uri":"deep.bin","byteLength":36}],"bufferViews":[{"buffer":0,"byteLength":36}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}]})");
  const std::string path = dir.file("deep.gltf");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().scene.triangle_count(), 1u);
  EXPECT_THAT(r.value().warnings,
              ::testing::ElementsAre(
                  path + ": node hierarchy deeper than 1024 levels; deeper nodes skipped"));
}

TEST(ImportObj, MissingTextureIsAWarningAndBackslashPathsResolve) {
  TempDir dir;
  dir.write("sub/lib.mtl",
            "newmtl red\nKd 0.8 0.1 0.1\nmap_Kd missing.png\n\nnewmtl tex\nKd 1 1 1\nmap_Kd "
            ".\\img\\t.png\n");
  dir.write("sub/img/t.png", tiny_png());
  dir.write("m.obj",
            "mtllib sub\\lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
            "usemtl red\nf 1/1 2/2 3/3\nusemtl tex\nf 2/2 4/1 3/3\n");
  // The library is found through the '\' path, textures relative to the model's folder.
  dir.write("img/t.png", tiny_png());
  const std::string path = dir.file("m.obj");
  Result<ImportResult> r = load_model(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Scene& scene = r.value().scene;
  ASSERT_EQ(scene.meshes.size(), 2u);
  const Mesh& red = scene.meshes[0].material.name == "red" ? scene.meshes[0] : scene.meshes[1];
  const Mesh& tex = scene.meshes[0].material.name == "red" ? scene.meshes[1] : scene.meshes[0];
  EXPECT_EQ(red.material.base_color, glm::vec4(0.8f, 0.1f, 0.1f, 1.0f));
  EXPECT_FALSE(red.material.base_color_texture.valid());
  EXPECT_TRUE(tex.material.base_color_texture.valid());
  EXPECT_THAT(
      r.value().warnings,
      ::testing::ElementsAre(
          path +
          ": texture 'missing.png' of material 'red' not found; the material colour is used"));
  EXPECT_EQ(render_problem(scene), "");
  Result<ImportResult> strict = load_model(path, ImportOptions{.strict = true});
  ASSERT_FALSE(strict.ok());
  EXPECT_THAT(strict.error().message, HasSubstr("missing.png"));
}

}  // namespace
}  // namespace catmull::io
