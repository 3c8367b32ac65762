// catmull_peer_bench: catmull against OpenGL on Mesa's llvmpipe, the same
// scenes at 1920x1080 with the same camera (standard depth, clip matrix from
// catmull::clip_matrix) and the same shading (blinn: conventions.md's
// headlight Blinn-Phong; unlit; none: visibility only, depth and triangle
// ids, no colour). Frames alternate between the two renderers
// in one process: per timed frame, catmull (Renderer::render: clear +
// render, on the calling thread with options.threads workers), then GL
// (clear + draw + glFinish on the calling thread, llvmpipe with
// LP_NUM_THREADS rasterizer threads). Vertex data is uploaded to GL once per
// scene beforehand; nothing is read back while timing. Medians are printed.
//
// llvmpipe reads LP_NUM_THREADS when the context is created, so each thread
// count runs in a child process forked before any EGL call (the parent
// builds the scenes and never touches EGL).
//
// Usage: catmull_peer_bench [--scenes a,b] [--threads 1,2] [--shading blinn,unlit,none]
//          [--frames N] [--warmup N] [--budget-s S] [--rasterizer edge|scanline]
//          [--path fast|reference] [--simd TARGET] [--model PATH] [--check]
// The path and SIMD target go on one line before the cases (stdout):
// "peer-bench: path=P simd=T" (P is the path that renders: reference with
// the scanline rasterizer, whatever --path says).
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "args.h"
#include "gl_peer.h"
#include "scenes.h"

namespace {

using catmull::bench::median;
using catmull::bench::ms_since;
using catmull::bench::parse_int;
using catmull::bench::parse_path;
using catmull::bench::parse_simd;
using catmull::bench::BenchScene;
using catmull::bench::GlPeer;

struct Args {
  std::vector<std::string> scenes = catmull::bench::scene_names();
  std::vector<int> threads = {1, 2};
  std::vector<catmull::Shading> shadings = {catmull::Shading::kBlinn, catmull::Shading::kUnlit};
  int frames = 20;
  int warmup = 3;
  // Per case, the timed frames are cut (to no fewer than kMinFrames) so that
  // frames x (catmull + GL), estimated from the warm-up, stays under this
  // many seconds; 0: always `frames`.
  double budget_s = 4.0;
  catmull::Rasterizer rasterizer = catmull::Rasterizer::kEdge;
  catmull::RenderPath path = catmull::RenderPath::kFast;
  std::string simd = "best";  // one of catmull::simd_targets(), or best
  std::string model = catmull::bench::kDefaultModelPath;
  bool check = false;
};

constexpr int kMinFrames = 5;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = std::min(s.find(',', start), s.size());
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

const char* shading_name(catmull::Shading s) {
  switch (s) {
    case catmull::Shading::kBlinn:
      return "blinn";
    case catmull::Shading::kNone:
      return "none";
    default:
      return "unlit";
  }
}

int usage(const char* problem) {
  std::fprintf(stderr,
               "catmull_peer_bench: %s\n"
               "usage: catmull_peer_bench [--scenes a,b] [--threads 1,2] [--shading blinn,unlit]\n"
               "         [--frames N] [--warmup N] [--budget-s S (0: no cut)]\n"
               "         [--rasterizer edge|scanline] [--path fast|reference] [--simd TARGET]\n"
               "         [--model PATH] [--check]\n"
               "  --shading takes blinn, unlit and/or none (default blinn,unlit); none is\n"
               "  visibility only: catmull Shading::kNone with the depth and id AOVs, GL\n"
               "  writing gl_PrimitiveID ids (R32UI) and eye depth (R32F), no colour;\n"
               "  --check then compares the id buffers\n",
               problem);
  return 2;
}

// 0 on success, -1 after --help, else the exit status to return.
int parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--check") {
      a.check = true;
      continue;
    }
    if (flag == "--help" || flag == "-h") {
      usage("catmull against OpenGL on llvmpipe (docs/PERFORMANCE.md)");
      return -1;
    }
    if (i + 1 >= argc) return usage(("missing value for " + flag).c_str());
    const std::string value = argv[++i];
    if (flag == "--scenes") {
      a.scenes = split(value);
      for (const std::string& s : a.scenes) {
        const auto& known = catmull::bench::scene_names();
        if (std::find(known.begin(), known.end(), s) == known.end())
          return usage(("unknown scene " + s).c_str());
      }
    } else if (flag == "--threads") {
      a.threads.clear();
      for (const std::string& t : split(value)) {
        int n = 0;
        if (!parse_int(t, 0, 100000, n) || n < 1) return usage("--threads takes counts >= 1");
        a.threads.push_back(n);
      }
    } else if (flag == "--shading") {
      a.shadings.clear();
      for (const std::string& s : split(value)) {
        if (s == "blinn") a.shadings.push_back(catmull::Shading::kBlinn);
        else if (s == "unlit") a.shadings.push_back(catmull::Shading::kUnlit);
        else if (s == "none") a.shadings.push_back(catmull::Shading::kNone);
        else return usage("--shading takes blinn, unlit and/or none");
      }
    } else if (flag == "--frames") {
      if (!parse_int(value, 0, 100000, a.frames) || a.frames < 1) return usage("--frames takes N >= 1");
    } else if (flag == "--warmup") {
      if (!parse_int(value, 0, 100000, a.warmup)) return usage("--warmup takes N >= 0");
    } else if (flag == "--budget-s") {
      char* end = nullptr;
      a.budget_s = std::strtod(value.c_str(), &end);
      if (end == value.c_str() || *end != '\0' || !(a.budget_s >= 0.0)) return usage("--budget-s takes S >= 0");
    } else if (flag == "--rasterizer") {
      if (value == "edge") a.rasterizer = catmull::Rasterizer::kEdge;
      else if (value == "scanline") a.rasterizer = catmull::Rasterizer::kScanline;
      else return usage("--rasterizer takes edge or scanline");
    } else if (flag == "--path") {
      if (!parse_path(value, a.path)) return usage("--path takes fast or reference");
    } else if (flag == "--simd") {
      std::string problem;
      if (!parse_simd(value, a.simd, problem)) return usage(problem.c_str());
    } else if (flag == "--model") {
      a.model = value;
    } else {
      return usage(("unknown flag " + flag).c_str());
    }
  }
  if (a.scenes.empty() || a.threads.empty() || a.shadings.empty()) return usage("nothing to run");
  return 0;
}

// Pixels whose colour differs by more than 2 codes in some channel.
size_t differing_pixels(std::span<const uint8_t> a, std::span<const uint8_t> b) {
  size_t n = 0;
  for (size_t i = 0; i + 3 < a.size() && i + 3 < b.size(); i += 4) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(int(a[i + c]) - int(b[i + c])) > 2) {
        ++n;
        break;
      }
    }
  }
  return n;
}

// Pixels whose triangle id differs; GL's clear value stands for catmull's
// kNoTriangle.
size_t differing_ids(std::span<const uint32_t> catmull_ids, std::span<const uint32_t> gl_ids) {
  size_t n = std::max(catmull_ids.size(), gl_ids.size()) - std::min(catmull_ids.size(), gl_ids.size());
  for (size_t i = 0; i < catmull_ids.size() && i < gl_ids.size(); ++i) {
    const uint32_t g = gl_ids[i] == GlPeer::kClearId ? catmull::kNoTriangle : gl_ids[i];
    if (catmull_ids[i] != g) ++n;
  }
  return n;
}

// Of the pixels where both hold the same triangle, those whose eye depths
// differ by more than 1e-4 relative.
size_t differing_depths(std::span<const uint32_t> catmull_ids, std::span<const float> catmull_depth,
                        std::span<const uint32_t> gl_ids, std::span<const float> gl_depth) {
  size_t n = 0;
  const size_t count = std::min({catmull_ids.size(), catmull_depth.size(), gl_ids.size(), gl_depth.size()});
  for (size_t i = 0; i < count; ++i) {
    if (catmull_ids[i] == catmull::kNoTriangle || catmull_ids[i] != gl_ids[i]) continue;
    const float a = catmull_depth[i], b = gl_depth[i];
    if (!(std::abs(a - b) <= 1e-4f * std::max(std::abs(a), std::abs(b)))) ++n;
  }
  return n;
}

// One thread count, in the child process: LP_NUM_THREADS is already set.
int run_thread_count(const Args& args, const std::vector<BenchScene>& scenes, int threads) {
  catmull::Result<std::unique_ptr<GlPeer>> made = GlPeer::create();
  if (!made) {
    std::fprintf(stderr, "peer-bench: %s\n", made.error().message.c_str());
    return 1;
  }
  GlPeer& gl = *made.value();
  std::fprintf(stderr, "peer-bench: threads=%d GL_RENDERER=%s\n", threads, gl.renderer().c_str());
  catmull::Renderer renderer;
  catmull::Framebuffer fb;
  for (const BenchScene& s : scenes) {
    if (catmull::Result<void> r = gl.upload(s.scene, s.camera, catmull::bench::kBenchWidth,
                                            catmull::bench::kBenchHeight);
        !r) {
      std::fprintf(stderr, "peer-bench: scene=%s: %s\n", s.name.c_str(), r.error().message.c_str());
      return 1;
    }
    for (catmull::Shading shading : args.shadings) {
      catmull::RenderOptions options;
      options.width = catmull::bench::kBenchWidth;
      options.height = catmull::bench::kBenchHeight;
      options.rasterizer = args.rasterizer;
      options.path = args.path;
      options.depth_mode = catmull::DepthMode::kStandard;  // as the GL peer: clip z in [-w, w], LESS
      options.shading = shading;
      options.cull_single_sided = false;  // GL draws with culling off
      options.threads = threads;
      // Visibility only: eye depth and triangle ids, no colour (kNone).
      if (shading == catmull::Shading::kNone) options.aovs = catmull::kAovDepth | catmull::kAovId;

      // Both renderers, one frame each, catmull first; returns false on error.
      std::vector<double> catmull_ms, gl_ms;
      auto frame_pair = [&](bool keep) {
        auto t0 = std::chrono::steady_clock::now();
        catmull::Result<catmull::RenderStats> r = renderer.render(s.scene, s.camera, options, fb);
        const double c = ms_since(t0);
        if (!r) {
          std::fprintf(stderr, "peer-bench: catmull: %s\n", r.error().message.c_str());
          return false;
        }
        t0 = std::chrono::steady_clock::now();
        catmull::Result<void> g = gl.draw(shading);
        const double o = ms_since(t0);
        if (!g) {
          std::fprintf(stderr, "peer-bench: %s\n", g.error().message.c_str());
          return false;
        }
        if (keep) {
          catmull_ms.push_back(c);
          gl_ms.push_back(o);
        }
        return true;
      };
      const auto warm0 = std::chrono::steady_clock::now();
      for (int i = 0; i < args.warmup; ++i) {
        if (!frame_pair(false)) return 1;
      }
      // The budget cut needs the warm-up's timing: none without warm-up.
      const double pair_ms = args.warmup > 0 ? ms_since(warm0) / double(args.warmup) : 0.0;
      int frames = args.frames;
      if (args.budget_s > 0.0 && pair_ms > 0.0) {
        const int fit = int(args.budget_s * 1000.0 / pair_ms);
        frames = std::clamp(fit, std::min(kMinFrames, args.frames), args.frames);
      }
      for (int i = 0; i < frames; ++i) {
        if (!frame_pair(true)) return 1;
      }
      const double c = median(catmull_ms), o = median(gl_ms);
      std::printf("peer-bench: scene=%s shading=%s threads=%d catmull_ms=%.2f llvmpipe_ms=%.2f ratio=%.2f frames=%d\n",
                  s.name.c_str(), shading_name(shading), threads, c, o, c / o, frames);
      std::fflush(stdout);
      if (args.check && shading == catmull::Shading::kNone) {
        catmull::Result<std::vector<uint32_t>> ids = gl.read_ids();
        if (!ids) {
          std::fprintf(stderr, "peer-bench: %s\n", ids.error().message.c_str());
          return 1;
        }
        catmull::Result<std::vector<float>> depth = gl.read_eye_depth();
        if (!depth) {
          std::fprintf(stderr, "peer-bench: %s\n", depth.error().message.c_str());
          return 1;
        }
        const size_t differ = differing_ids(fb.id, ids.value());
        const size_t depth_differ = differing_depths(fb.id, fb.depth, ids.value(), depth.value());
        const size_t covered = size_t(std::count_if(fb.id.begin(), fb.id.end(),
                                                    [](uint32_t id) { return id != catmull::kNoTriangle; }));
        std::printf("peer-check: scene=%s shading=none pixels_with_different_ids=%zu of %zu (catmull covers %zu)"
                    " same_id_eye_depth_differing_by_more_than_1e-4_rel=%zu\n",
                    s.name.c_str(), differ, fb.pixel_count(), covered, depth_differ);
        std::fflush(stdout);
      } else if (args.check) {
        catmull::Result<std::vector<uint8_t>> rgba = gl.read_color();
        if (!rgba) {
          std::fprintf(stderr, "peer-bench: %s\n", rgba.error().message.c_str());
          return 1;
        }
        const size_t differ = differing_pixels(fb.color, rgba.value());
        std::printf("peer-check: scene=%s shading=%s pixels_differing_by_more_than_2=%zu of %zu\n",
                    s.name.c_str(), shading_name(shading), differ, fb.pixel_count());
        std::fflush(stdout);
      }
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (int rc = parse(argc, argv, args); rc != 0) return rc < 0 ? 0 : rc;
  // Before the fork: the children inherit the choice.
  if (!catmull::set_simd_target(args.simd)) return usage(("--simd: cannot use " + args.simd).c_str());
  const bool fast = args.path == catmull::RenderPath::kFast && args.rasterizer == catmull::Rasterizer::kEdge;
  std::printf("peer-bench: path=%s simd=%s\n", fast ? "fast" : "reference", catmull::simd_target().c_str());
  std::fflush(stdout);

  std::vector<BenchScene> scenes;
  for (const std::string& name : args.scenes) {
    catmull::Result<BenchScene> s = catmull::bench::make_scene(name, args.model);
    if (!s) {
      std::fprintf(stderr, "peer-bench: %s\n", s.error().message.c_str());
      continue;
    }
    std::fprintf(stderr, "peer-bench: scene=%s triangles=%zu\n", name.c_str(), s.value().triangles);
    scenes.push_back(std::move(s.value()));
  }
  if (scenes.empty()) return 1;

  int status = 0;
  for (int threads : args.threads) {
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("peer-bench: fork");
      return 1;
    }
    if (pid == 0) {
      setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 1);
      const int rc = run_thread_count(args, scenes, threads);
      std::fflush(stdout);
      std::fflush(stderr);
      _exit(rc);
    }
    int child = 0;
    if (waitpid(pid, &child, 0) < 0 || !WIFEXITED(child) || WEXITSTATUS(child) != 0) {
      std::fprintf(stderr, "peer-bench: the threads=%d run failed\n", threads);
      status = 1;
    }
  }
  return status;
}
