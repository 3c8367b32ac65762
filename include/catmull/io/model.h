// catmull/io/model.h: the model importer (library catmull_io; the core never
// uses it). Reads what assimp reads (glTF 2.0 .gltf/.glb, glTF 1.0, OBJ+MTL,
// PLY, STL, FBX, DAE, 3DS, OFF, ...) into a Scene: node transforms applied,
// materials, textures decoded once, and the file's cameras.
#pragma once

#include <string>
#include <vector>

#include "catmull/result.h"
#include "catmull/scene.h"

namespace catmull::io {

struct ImportOptions {
  // Every warning becomes an Error (the first one is returned).
  bool strict = false;
};

struct ImportResult {
  Scene scene;
  // One line each, naming the file: what was dropped, skipped, repaired or
  // not found. Identical lines are merged ("... (3 times)").
  std::vector<std::string> warnings;
};

// Loads a model file.
//
// The scene: node hierarchy flattened in pre-order, one Mesh per mesh
// reference of a node, in the node's order (so triangle ids follow
// conventions.md); positions by the node's global transform, normals by its
// inverse transpose (normalised), tangents by the transform itself, winding
// flipped where the transform mirrors (negative determinant). Polygons are
// triangulated, identical vertices joined; uv (0, 0) is the top-left texel.
// Vertex colours (set 0) are linear: float sources as they are, integer PLY
// colours and OBJ colours sRGB-decoded. Meshes without normals keep none (the
// renderer's flat normals apply); zero or non-finite normals are replaced by
// the geometric normal of the faces around the vertex, with a warning
// (except in STL, where zero facet normals are common and mean "compute").
//
// Materials: glTF metallic-roughness (pbr = true) with every texture slot,
// scale/strength, alpha mode and cutoff, double-sidedness and the sampler's
// wrap modes and filter; classic materials (MTL and others): diffuse ->
// base_color, specular, shininess, diffuse map -> base_color_texture. Each
// image is decoded once; colour slots (base colour, emissive) get an sRGB
// Texture, data slots a linear one. Materials assimp invents (files without
// materials) leave base_color unset.
//
// Cameras (Scene::cameras, file order; Scene::camera is left unset): from
// their node's global transform; glTF cameras look down local -Z, +Y up.
// glTF perspective: yfov, znear, zfar (absent: +infinity); orthographic:
// ortho_height = 2 ymag. A camera camera_problem() refuses is skipped with a
// warning.
//
// Errors (message names the file): assimp cannot import it (its reason), or
// nothing drawable is left ("no triangles to render"). Warnings: triangles
// with NaN/Inf positions or out-of-range indices (dropped, one line with the
// count), point and line primitives (skipped), missing or undecodable
// textures and material libraries (the material colour is used), repeated or
// too deep nodes, and what assimp itself reports having dropped.
//
// Thread-safe. Imports are serialised process-wide while assimp reads and
// post-processes (its logger, through which its warnings are collected, is
// global); textures are decoded and the scene flattened outside that lock.
Result<ImportResult> load_model(const std::string& path, const ImportOptions& options = {});

}  // namespace catmull::io
