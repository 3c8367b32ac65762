// Google Benchmark over the bench scenes at 1920x1080: both rasterizers,
// 1 and 2 worker threads, headlight Blinn-Phong. Each iteration times one
// Renderer::render call (it clears the targets, then renders) on the
// benchmark thread, with the wall clock (UseRealTime: the workers' time is
// not on this thread's CPU clock). Scenes are built once, outside the timing.
// Counters (rates, per second of wall time): Mtri, million triangles
// submitted; Mpix, million image pixels (1920 x 1080 per frame, covered or
// not).
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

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

void bm_render(benchmark::State& state, std::string scene_name, catmull::Rasterizer rasterizer,
               int threads) {
  const BenchScene* s = cached_scene(scene_name);
  if (s == nullptr) {
    state.SkipWithError("scene not available");
    return;
  }
  catmull::RenderOptions options;
  options.width = catmull::bench::kBenchWidth;
  options.height = catmull::bench::kBenchHeight;
  options.rasterizer = rasterizer;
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
  for (const std::string& name : catmull::bench::scene_names()) {
    for (catmull::Rasterizer rasterizer : {catmull::Rasterizer::kEdge, catmull::Rasterizer::kScanline}) {
      for (int threads : {1, 2}) {
        const std::string label = name + (rasterizer == catmull::Rasterizer::kEdge ? "/edge" : "/scanline") +
                                  "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(label.c_str(), bm_render, name, rasterizer, threads)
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
