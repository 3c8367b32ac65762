// catmull_scale_bench: render time against triangle count at 1920x1080
// (the requirement: "a 10-million-triangle mesh at 1920x1080 renders, with
// time growing linearly with triangle count"). For each N (default 1M, 2M,
// 5M, 10M triangles) it builds one indexed mesh (default `layers`: grids of
// 4 x 4 pixel cells one behind the other, so triangles keep their size as N
// grows; `grid`: one watertight grid filling the view, whose cells shrink;
// `sphere`: a UV sphere), renders warm-up frames, then times the median
// of a few Renderer::render calls (clear + render, wall clock on the calling
// thread, RenderOptions::threads workers; Blinn shading, standard depth, no
// culling, no AOVs: the bench scenes' settings). The mesh and the renderer
// are made once per N and freed before the next one.
//
// Output (stdout):
//   scale-bench: path=P simd=T mesh=layers threads=N width=1920 height=1080
//   scale-bench: tris=N ms=X                         (one line per N)
//   scale-bench: fit ms = A + B * Mtri, r2=R         (least squares over the lines above)
// Progress, mesh sizes, frame spreads and peak RSS go to stderr.
//
// Usage: catmull_scale_bench [--tris 1,2,5,10 (millions)] [--mesh layers|grid|sphere]
//          [--frames 5] [--warmup 1] [--threads 0] [--path fast|reference]
//          [--simd TARGET]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "catmull/simd.h"
#include "args.h"
#include "scenes.h"

namespace {

using catmull::bench::median;
using catmull::bench::ms_since;
using catmull::bench::parse_int;
using catmull::bench::parse_path;
using catmull::bench::parse_simd;

using catmull::bench::BenchScene;

struct Args {
  std::vector<double> mtris = {1, 2, 5, 10};  // millions of triangles
  std::string mesh = "layers";
  int frames = 5;
  int warmup = 1;
  int threads = 0;  // 0: all cores
  catmull::RenderPath path = catmull::RenderPath::kFast;
  std::string simd = "best";
};

int usage(const std::string& problem) {
  std::fprintf(stderr,
               "catmull_scale_bench: %s\n"
               "usage: catmull_scale_bench [--tris 1,2,5,10 (millions of triangles)] [--mesh layers|grid|sphere]\n"
               "         [--frames N (default 5)] [--warmup N (default 1)] [--threads N (default 0: all cores)]\n"
               "         [--path fast|reference] [--simd TARGET (default best)]\n",
               problem.c_str());
  return 2;
}

// 0 on success, -1 after --help, else the exit status to return.
int parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      usage("render time against triangle count at 1920x1080 (docs/PERFORMANCE.md)");
      return -1;
    }
    if (i + 1 >= argc) return usage("missing value for " + flag);
    const std::string value = argv[++i];
    if (flag == "--tris") {
      a.mtris.clear();
      size_t start = 0;
      while (start <= value.size()) {
        const size_t end = std::min(value.find(',', start), value.size());
        const std::string item = value.substr(start, end - start);
        char* stop = nullptr;
        const double m = std::strtod(item.c_str(), &stop);
        // At most 100M: 32-bit indices, and a mesh that fits in memory.
        if (item.empty() || *stop != '\0' || !(m > 0.0 && m <= 100.0))
          return usage("--tris takes millions of triangles in (0, 100], comma-separated");
        a.mtris.push_back(m);
        start = end + 1;
      }
    } else if (flag == "--mesh") {
      if (value != "layers" && value != "grid" && value != "sphere")
        return usage("--mesh takes layers, grid or sphere");
      a.mesh = value;
    } else if (flag == "--frames") {
      if (!parse_int(value, 1, 1000, a.frames)) return usage("--frames takes N in 1..1000");
    } else if (flag == "--warmup") {
      if (!parse_int(value, 0, 1000, a.warmup)) return usage("--warmup takes N in 0..1000");
    } else if (flag == "--threads") {
      if (!parse_int(value, 0, 1024, a.threads)) return usage("--threads takes N in 0..1024 (0: all cores)");
    } else if (flag == "--path") {
      if (!parse_path(value, a.path)) return usage("--path takes fast or reference");
    } else if (flag == "--simd") {
      std::string problem;
      if (!parse_simd(value, a.simd, problem)) return usage(problem);
    } else {
      return usage("unknown flag " + flag);
    }
  }
  return 0;
}

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (int rc = parse(argc, argv, args); rc != 0) return rc < 0 ? 0 : rc;
  if (!catmull::set_simd_target(args.simd)) return usage("--simd: cannot use " + args.simd);

  catmull::RenderOptions options;
  options.width = catmull::bench::kBenchWidth;
  options.height = catmull::bench::kBenchHeight;
  options.path = args.path;
  options.depth_mode = catmull::DepthMode::kStandard;
  options.shading = catmull::Shading::kBlinn;
  options.cull_single_sided = false;
  options.threads = args.threads;
  std::printf("scale-bench: path=%s simd=%s mesh=%s threads=%d width=%d height=%d\n",
              args.path == catmull::RenderPath::kFast ? "fast" : "reference", catmull::simd_target().c_str(),
              args.mesh.c_str(), args.threads, options.width, options.height);
  std::fflush(stdout);

  std::vector<double> xs, ys;  // million triangles, median ms
  for (const double m : args.mtris) {
    const size_t wanted = size_t(std::llround(m * 1e6));
    auto t0 = std::chrono::steady_clock::now();
    const BenchScene s = args.mesh == "grid"     ? catmull::bench::make_scale_grid(wanted)
                         : args.mesh == "layers" ? catmull::bench::make_scale_layers(wanted)
                                                 : catmull::bench::make_scale_sphere(wanted);
    const size_t vertices = s.scene.meshes.front().positions.size();
    std::fprintf(stderr, "scale-bench: built a %s of %zu triangles, %zu vertices, in %.2f s\n", args.mesh.c_str(),
                 s.triangles, vertices, ms_since(t0) * 1e-3);
    if (catmull::Result<void> v = catmull::validate(s.scene); !v) {
      std::fprintf(stderr, "scale-bench: %s\n", v.error().message.c_str());
      return 1;
    }
    catmull::Renderer renderer;  // per N: its scratch goes with the mesh
    catmull::Framebuffer fb;
    std::vector<double> ms;
    for (int i = 0; i < args.warmup + args.frames; ++i) {
      t0 = std::chrono::steady_clock::now();
      catmull::Result<catmull::RenderStats> r = renderer.render(s.scene, s.camera, options, fb);
      const double t = ms_since(t0);
      if (!r) {
        std::fprintf(stderr, "scale-bench: tris %zu: %s\n", s.triangles, r.error().message.c_str());
        return 1;
      }
      if (i >= args.warmup) ms.push_back(t);
    }
    const double med = median(ms);
    std::printf("scale-bench: tris=%zu ms=%.2f\n", s.triangles, med);
    std::fflush(stdout);
    std::fprintf(stderr, "scale-bench: %zu triangles: %d frames, min %.2f ms, max %.2f ms; peak RSS %.0f MiB\n",
                 s.triangles, args.frames, *std::min_element(ms.begin(), ms.end()),
                 *std::max_element(ms.begin(), ms.end()), peak_rss_mib());
    xs.push_back(double(s.triangles) * 1e-6);
    ys.push_back(med);
  }

  // Least squares ms = a + b x over the medians; r2 = 1 - SS_res / SS_tot.
  const size_t n = xs.size();
  if (n < 2) {
    std::fprintf(stderr, "scale-bench: no fit with fewer than 2 sizes\n");
    return 0;
  }
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) {
    mx += xs[i];
    my += ys[i];
  }
  mx /= double(n);
  my /= double(n);
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxx += (xs[i] - mx) * (xs[i] - mx);
    sxy += (xs[i] - mx) * (ys[i] - my);
    syy += (ys[i] - my) * (ys[i] - my);
  }
  if (sxx <= 0.0) {
    std::fprintf(stderr, "scale-bench: no fit: every size has the same triangle count\n");
    return 0;
  }
  const double b = sxy / sxx, a = my - b * mx;
  double ss_res = 0;
  for (size_t i = 0; i < n; ++i) ss_res += (ys[i] - a - b * xs[i]) * (ys[i] - a - b * xs[i]);
  const double r2 = syy > 0.0 ? 1.0 - ss_res / syy : 1.0;
  std::printf("scale-bench: fit ms = %.2f + %.2f * Mtri, r2=%.4f\n", a, b, r2);
  return 0;
}
