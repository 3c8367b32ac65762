// Fixed, seeded benchmark scenes (bench/ only; nothing here is used by the
// library or the tests). Every scene comes with its camera; the generated
// ones have normals and vertex colours on every mesh, so that catmull and a
// GL peer shade exactly the same inputs.
#pragma once

#include <string>
#include <vector>

#include "catmull/catmull.h"

namespace catmull::bench {

inline constexpr int kBenchWidth = 1920;
inline constexpr int kBenchHeight = 1080;

// The model scene, from Debian's assimp-testmodels package.
inline constexpr const char* kDefaultModelPath =
    "/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb";

struct BenchScene {
  std::string name;
  Scene scene;
  Camera camera;
  size_t triangles = 0;
};

// Names in the order every benchmark runs them: builtin, soup_tiny_1m,
// soup_small_100k, soup_large_1k, grid, layers_50, engine.
const std::vector<std::string>& scene_names();

// Builds the named scene for a kBenchWidth x kBenchHeight image. An Error
// for an unknown name, or (engine) a model file that is missing or does not
// load; the message names the file, so a caller can skip with it.
Result<BenchScene> make_scene(const std::string& name,
                              const std::string& model_path = kDefaultModelPath);

}  // namespace catmull::bench
