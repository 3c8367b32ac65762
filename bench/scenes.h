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

// Meshes of a chosen size for the scaling benchmark (scale_bench.cpp), with
// the soup camera, normals and vertex colours, about `triangles` triangles
// (the exact count is in BenchScene::triangles), one indexed mesh each:
// - grid: a watertight grid of 16:9 cells in the plane z = 0, 5% past every
//   image edge (make_scene's "grid", finer), normal +z;
// - sphere: a watertight UV sphere of radius 1.8 at the origin (about 83%
//   of the view's height), twice as many slices as stacks, one vertex per
//   pole, smooth normals; back faces too (no culling in the benches).
// Vertices are shared: about triangles / 2 of them, 40 bytes each, plus 12
// bytes of indices per triangle (10M triangles: about 320 MB).
BenchScene make_scale_grid(size_t triangles);
// - layers: triangles that keep their size as N grows: grids of 4 x 4 pixel
//   cells (259,200 triangles each) filling the view, N / 259,200 of them
//   (rounded) one behind the other, drawn front to back.
BenchScene make_scale_layers(size_t triangles);
BenchScene make_scale_sphere(size_t triangles);

}  // namespace catmull::bench
