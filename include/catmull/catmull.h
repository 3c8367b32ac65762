// catmull/catmull.h: everything in the public API.
#pragma once

#include "catmull/blend.h"
#include "catmull/builtin_scene.h"
#include "catmull/camera.h"
#include "catmull/framebuffer.h"
#include "catmull/limits.h"
#include "catmull/memory.h"
#include "catmull/options.h"
#include "catmull/output.h"
#include "catmull/renderer.h"
#include "catmull/result.h"
#include "catmull/sample_pattern.h"
#include "catmull/scene.h"
#include "catmull/texture.h"
