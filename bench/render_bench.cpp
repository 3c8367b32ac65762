// Google Benchmark over the bench scenes at 1920x1080: both render paths
// (fast, reference), both rasterizers, 1 and 2 worker threads, headlight
// Blinn-Phong. Each iteration times one Renderer::render call (it clears the
// targets, then renders) on the benchmark thread, with the wall clock
// (UseRealTime: the workers' time is not on this thread's CPU clock). Scenes are built once, outside the timing.
// Counters (rates, per second of wall time): Mtri, million triangles
// submitted; Mpix, million image pixels (1920 x 1080 per frame, covered or
// not).
//
// Names: SCENE/RASTER/PATH/threads:N, e.g. grid/edge/fast/threads:2 (the
// scanline rasterizer always runs on the reference path). The default run
// stays short: the fast path for every scene, the reference path (edge and
// scanline) only for kReferenceScenes; `--full` (taken out before Google
// Benchmark sees the flags) registers every combination.
// CATMULL_SIMD=TARGET (one of catmull::simd_targets(), or best) restricts
// the fast path's kernels to that SIMD target for the whole run.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "catmull/simd.h"
#include "scenes.h"

namespace {

using catmull::bench::BenchScene;

// Built on first use and kept for the whole run; nullptr once a scene could
// not be made (the message is printed once).
const BenchScene* cached_scene(const std::string& name) {
  static std::map<std::string, std::unique_ptr<BenchScene>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second.get();
  catmull::Result<BenchScene> made = catmull::bench::make_scene(name);
  if (!made) std::fprintf(stderr, "catmull_render_bench: %s\n", made.error().message.c_str());
  std::unique_ptr<BenchScene> stored = made ? std::make_unique<BenchScene>(std::move(made.value())) : nullptr;
  return cache.emplace(name, std::move(stored)).first->second.get();
}

// The reference path's scenes in the default run: per-frame overhead
// (builtin), per-triangle work (soup_tiny_1m), per-pixel work (grid), a
// real model (engine).
const std::vector<std::string> kReferenceScenes = {"builtin", "soup_tiny_1m", "grid", "engine"};

void bm_render(benchmark::State& state, std::string scene_name, catmull::Rasterizer rasterizer,
               catmull::RenderPath path, int threads) {
  const BenchScene* s = cached_scene(scene_name);
  if (s == nullptr) {
    state.SkipWithError("scene not available");
    return;
  }
  catmull::RenderOptions options;
  options.width = catmull::bench::kBenchWidth;
  options.height = catmull::bench::kBenchHeight;
  options.rasterizer = rasterizer;
  options.path = path;
  options.depth_mode = catmull::DepthMode::kStandard;
  options.shading = catmull::Shading::kBlinn;
  options.cull_single_sided = false;
  options.threads = threads;
  catmull::Renderer renderer;
  catmull::Framebuffer fb;
  // One untimed frame: allocates the targets and the renderer's scratch.
  if (catmull::Result<catmull::RenderStats> r = renderer.render(s->scene, s->camera, options, fb); !r) {
    state.SkipWithError(r.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    catmull::Result<catmull::RenderStats> r = renderer.render(s->scene, s->camera, options, fb);
    benchmark::DoNotOptimize(fb.color.data());
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      break;
    }
  }
  const double frames = double(state.iterations());
  state.counters["Mtri"] = benchmark::Counter(frames * double(s->triangles) * 1e-6,
                                                benchmark::Counter::kIsRate);
  state.counters["Mpix"] = benchmark::Counter(
      frames * double(options.width) * double(options.height) * 1e-6, benchmark::Counter::kIsRate);
}

}  // namespace

int main(int argc, char** argv) {
  // Our own flag, removed from argv before benchmark::Initialize.
  bool full = false;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--full") == 0) {
      full = true;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;

  const char* simd = std::getenv("CATMULL_SIMD");
  if (simd != nullptr && *simd != '\0' && !catmull::set_simd_target(simd)) {
    std::string valid;
    for (const std::string& t : catmull::simd_targets()) valid += t + ", ";
    std::fprintf(stderr, "catmull_render_bench: unknown CATMULL_SIMD target '%s' (valid: %sbest)\n", simd,
                 valid.c_str());
    return 2;
  }
  benchmark::AddCustomContext("catmull_simd", catmull::simd_target());

  struct Variant {
    catmull::Rasterizer rasterizer;
    catmull::RenderPath path;
    const char* label;
  };
  const Variant variants[] = {
      {catmull::Rasterizer::kEdge, catmull::RenderPath::kFast, "/edge/fast"},
      {catmull::Rasterizer::kEdge, catmull::RenderPath::kReference, "/edge/reference"},
      {catmull::Rasterizer::kScanline, catmull::RenderPath::kReference, "/scanline/reference"},
  };
  for (const std::string& name : catmull::bench::scene_names()) {
    const bool reference =
        full || std::find(kReferenceScenes.begin(), kReferenceScenes.end(), name) != kReferenceScenes.end();
    for (const Variant& v : variants) {
      if (v.path == catmull::RenderPath::kReference && !reference) continue;
      for (int threads : {1, 2}) {
        const std::string label = name + v.label + "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(label.c_str(), bm_render, name, v.rasterizer, v.path, threads)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
