// catmull/blend.h: blend equations (RenderOptions::blend, Material::blend).
#pragma once

namespace catmull {

// The blend equation of a transparent surface, in linear light against the
// colour already in the target (conventions.md: the target stores sRGB8).
enum class BlendMode {
  kAlpha,          // src * a + dst * (1 - a)        (glTF alphaMode BLEND)
  kAdditive,       // src * a + dst
  kPremultiplied,  // src + dst * (1 - a), src already multiplied by a
};

}  // namespace catmull
