// catmull/texture.h: textures, decoded once to linear RGBA with their mip
// chain, and sampled with nearest, bilinear or trilinear filtering.
// (Being written: see docs/ROADMAP.md.)
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

namespace catmull {

enum class ColorSpace { kSrgb, kLinear };
enum class Wrap { kRepeat, kClampToEdge, kMirroredRepeat };
enum class TextureFilter { kNearest, kBilinear, kTrilinear };

struct SamplerState {
  Wrap wrap_u = Wrap::kRepeat;
  Wrap wrap_v = Wrap::kRepeat;
  TextureFilter filter = TextureFilter::kTrilinear;
  int max_anisotropy = 1;  // 1: isotropic
};

class Texture;

}  // namespace catmull
