// catmull/builtin_scene.h: the scene rendered with no model file.
#pragma once

#include "catmull/scene.h"

namespace catmull {

// The Utah teapot, tessellated from Newell's 32 bicubic Bezier patches
// (`segments` x `segments` quads per patch), with normals from the patch
// derivatives. Height about 3 units, base on y = 0, centred on x = z = 0.
Mesh make_teapot(int segments = 12);

// The built-in scene, in this order (triangle ids follow it): a
// checkerboard floor at y = 0 that recedes to the horizon, the teapot on it,
// two interpenetrating boxes, and a coplanar pair of quads, the second drawn
// with polygon offset so that it wins cleanly. Comes with its camera.
Scene make_builtin_scene();

}  // namespace catmull
