// catmull/io/ply.h: a PLY reader (library catmull_io; the core never uses it).
#pragma once

#include <string>

#include "catmull/result.h"
#include "catmull/scene.h"

namespace catmull::io {

// Reads a PLY triangle soup: ASCII or binary little-endian; vertex properties
// x y z (required), nx ny nz, red green blue [alpha] (8-bit: sRGB-decoded;
// float: linear), u v / s t / texture_u texture_v; faces as lists
// (vertex_indices or vertex_index), polygons fanned from their first vertex.
// Errors (message names the file): missing or unreadable file, bad header,
// truncated or garbage data, an index out of range or negative.
// NaN/Inf positions are read as they are (the renderer drops those triangles).
Result<Mesh> read_ply(const std::string& path);

}  // namespace catmull::io
