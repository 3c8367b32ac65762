// catmull_aa_bench: anti-aliasing quality against cost (issue 5's closing
// note). Renders the built-in scene with its own camera at 1920x1080 (the
// CLI's defaults otherwise: Blinn shading, reversed depth) in each mode:
// 1x, MSAA 2x / 4x / 8x, SSAA 4x, and SSAA 16x, the reference. For every
// mode it prints the error against the reference over the scene's edge
// pixels, the median frame time and its ratio to 1x, and the shader
// invocations.
//
// Edge pixels (the set every mode is measured on; the same for all): pixel p
// is an edge pixel when
//   (a) the 1x image is not uniform around it: some pixel q of its 3x3
//       neighbourhood (clipped to the image) has a channel that differs from
//       p's by more than --contrast (default 16) 8-bit sRGB levels: a visible
//       discontinuity (silhouette, crease, colour boundary) rather than the
//       slow change of smooth shading; or
//   (b) the 1x image differs from the 16x SSAA reference at p by more than
//       --threshold (default 8) levels in some channel: aliasing with no
//       contrast in the 1x image (a thin or small triangle the centre
//       sample missed, or hit where the reference has little of it).
// Geometric edge pixels (a subset that MSAA is meant for): pixel p whose
// 3x3 neighbourhood in the 1x render's id and normal AOVs (an untimed extra
// render) holds a pixel of another mesh or of the background, or a normal
// more than 30 degrees from p's: silhouettes, mesh boundaries, creases and
// intersections, but neither texture edges (the floor's checks, which MSAA
// shades once per pixel like 1x) nor the smooth teapot's triangle edges.
// Error: the absolute difference to the reference in 8-bit sRGB levels,
// averaged over R, G and B, then over the edge pixels (mae_edge), the
// geometric edge pixels (mae_geom) and all pixels (mae_all).
//
// Time: median of --frames renders (after --warmup), wall clock on the
// calling thread around Renderer::render, --threads workers (default 0: all
// cores); and the median CPU time of the process over the same calls
// (cpu_ms: all threads together, less sensitive to other load on a shared
// machine than the wall clock). The modes share one Renderer and
// Framebuffer, each warmed up before it is timed.
//
// Output (stdout), key=value:
//   aa-bench: scene=builtin width=W height=H path=P simd=T threads=N frames=F edge_def="..."
//   aa-bench: edge_pixels=K edge_fraction=F geom_pixels=G geom_fraction=H
//   aa-bench: mode=M samples=S mae_edge=E mae_geom=G mae_all=A median_ms=T time_ratio=R
//             cpu_ms=C cpu_ratio=D shader_invocations=I invocation_ratio=Q  (one line per mode)
// With --out DIR: DIR/aa_<mode>.png for every mode (aa_1x.png, aa_msaa4.png,
// aa_ssaa16.png, ...), aa_edges.png and aa_geom.png (the edge and the
// geometric edge pixels in white), and aa_crops.png: the three 64x40
// windows where 1x differs most from the reference on geometric edges,
// magnified 6x, columns 1x | MSAA 4x | SSAA 16x.
//
// Usage: catmull_aa_bench [--resolution 1920,1080] [--frames 5] [--warmup 1]
//          [--threads 0] [--path fast|reference] [--simd TARGET]
//          [--contrast 16] [--threshold 8] [--out DIR]
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "catmull/builtin_scene.h"
#include "catmull/catmull.h"
#include "catmull/output.h"
#include "catmull/simd.h"
#include "args.h"
#include "scenes.h"

namespace {

using catmull::bench::median;
using catmull::bench::ms_since;
using catmull::bench::parse_int;
using catmull::bench::parse_path;
using catmull::bench::parse_simd;

struct Args {
  int width = catmull::bench::kBenchWidth;
  int height = catmull::bench::kBenchHeight;
  int frames = 5;
  int warmup = 1;
  int threads = 0;
  int contrast = 16;
  int threshold = 8;
  catmull::RenderPath path = catmull::RenderPath::kFast;
  std::string simd = "best";
  std::string out;
};

struct Mode {
  const char* name;
  int msaa;
  int ssaa;
};

constexpr Mode kModes[] = {
    {"1x", 1, 1},      {"msaa2", 2, 1}, {"msaa4", 4, 1},
    {"msaa8", 8, 1},   {"ssaa4", 1, 4}, {"ssaa16", 1, 16},
};

int usage(const std::string& problem) {
  std::fprintf(stderr,
               "catmull_aa_bench: %s\n"
               "usage: catmull_aa_bench [--resolution W,H (default 1920,1080)] [--frames N (default 5)]\n"
               "         [--warmup N (default 1)] [--threads N (default 0: all cores)] [--path fast|reference]\n"
               "         [--simd TARGET (default best)] [--contrast L (default 16)] [--threshold L (default 8)]\n"
               "         [--out DIR]\n",
               problem.c_str());
  return 2;
}

// 0 on success, -1 after --help, else the exit status to return.
int parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      usage("anti-aliasing quality (error against 16x SSAA on edge pixels) against cost");
      return -1;
    }
    if (i + 1 >= argc) return usage("missing value for " + flag);
    const std::string value = argv[++i];
    if (flag == "--resolution") {
      const size_t comma = value.find(',');
      if (comma == std::string::npos || !parse_int(value.substr(0, comma), 1, catmull::kMaxImageSide, a.width) ||
          !parse_int(value.substr(comma + 1), 1, catmull::kMaxImageSide, a.height))
        return usage("--resolution takes W,H");
    } else if (flag == "--frames") {
      if (!parse_int(value, 1, 1000, a.frames)) return usage("--frames takes N in 1..1000");
    } else if (flag == "--warmup") {
      if (!parse_int(value, 0, 1000, a.warmup)) return usage("--warmup takes N in 0..1000");
    } else if (flag == "--threads") {
      if (!parse_int(value, 0, 1024, a.threads)) return usage("--threads takes N in 0..1024 (0: all cores)");
    } else if (flag == "--contrast") {
      if (!parse_int(value, 0, 255, a.contrast)) return usage("--contrast takes 0..255 levels");
    } else if (flag == "--threshold") {
      if (!parse_int(value, 0, 255, a.threshold)) return usage("--threshold takes 0..255 levels");
    } else if (flag == "--path") {
      if (!parse_path(value, a.path)) return usage("--path takes fast or reference");
    } else if (flag == "--simd") {
      std::string problem;
      if (!parse_simd(value, a.simd, problem)) return usage(problem);
    } else if (flag == "--out") {
      a.out = value;
    } else {
      return usage("unknown flag " + flag);
    }
  }
  return 0;
}

// CPU time of the whole process (every thread), in ms.
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

struct ModeResult {
  std::vector<uint8_t> rgba;
  double median_ms = 0;
  double median_cpu_ms = 0;
  uint64_t invocations = 0;
};

// The edge mask (see the header) from the 1x image and the reference.
std::vector<uint8_t> edge_mask(const std::vector<uint8_t>& one, const std::vector<uint8_t>& ref, int w, int h,
                               int contrast, int threshold) {
  std::vector<uint8_t> mask(size_t(w) * size_t(h), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t p = size_t(y) * size_t(w) + size_t(x);
      bool edge = false;
      for (int c = 0; c < 3 && !edge; ++c) edge = std::abs(int(one[4 * p + c]) - int(ref[4 * p + c])) > threshold;
      for (int dy = -1; dy <= 1 && !edge; ++dy) {
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
          const size_t q = size_t(qy) * size_t(w) + size_t(qx);
          for (int c = 0; c < 3 && !edge; ++c) edge = std::abs(int(one[4 * q + c]) - int(one[4 * p + c])) > contrast;
        }
      }
      mask[p] = edge;
    }
  }
  return mask;
}

// The geometric edge mask (see the header) from the 1x id and normal AOVs;
// `mesh_of` maps a triangle id to its mesh (-1: background).
std::vector<uint8_t> geometric_mask(const catmull::Framebuffer& fb, const std::vector<int>& mesh_of) {
  const int w = fb.width, h = fb.height;
  const float kCos30 = 0.8660254f;
  std::vector<uint8_t> mask(size_t(w) * size_t(h), 0);
  auto mesh = [&](size_t p) { return fb.id[p] == catmull::kNoTriangle ? -1 : mesh_of[fb.id[p]]; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t p = size_t(y) * size_t(w) + size_t(x);
      const int m = mesh(p);
      const float* n = &fb.normal[3 * p];
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy) {
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
          const size_t q = size_t(qy) * size_t(w) + size_t(qx);
          const float* nq = &fb.normal[3 * q];
          edge = mesh(q) != m || (m >= 0 && n[0] * nq[0] + n[1] * nq[1] + n[2] * nq[2] < kCos30);
        }
      }
      mask[p] = edge;
    }
  }
  return mask;
}

// Mean over RGB of |a - b|, averaged over the pixels where `mask` is set (or all).
double mean_abs_error(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, const std::vector<uint8_t>* mask) {
  double sum = 0;
  size_t n = 0;
  for (size_t p = 0; p < a.size() / 4; ++p) {
    if (mask && !(*mask)[p]) continue;
    sum += (std::abs(int(a[4 * p]) - int(b[4 * p])) + std::abs(int(a[4 * p + 1]) - int(b[4 * p + 1])) +
            std::abs(int(a[4 * p + 2]) - int(b[4 * p + 2]))) /
           3.0;
    ++n;
  }
  return n ? sum / double(n) : 0.0;
}

bool write_png(const std::string& path, int w, int h, const std::vector<uint8_t>& rgba) {
  catmull::Result<void> r = catmull::write_png(path, w, h, rgba.data());
  if (!r) std::fprintf(stderr, "aa-bench: %s\n", r.error().message.c_str());
  return bool(r);
}

// The three non-overlapping kCropW x kCropH windows (on a grid of half a
// window) where 1x differs most from the reference on the pixels of
// `weight` (the geometric edges), each magnified kZoom
// times (nearest), one row per window: 1x | MSAA 4x | SSAA 16x, with a
// 4-pixel grey gutter.
constexpr int kCropW = 64, kCropH = 40, kZoom = 6, kGutter = 4;
bool write_crops(const std::string& path, int w, int h, const std::vector<const std::vector<uint8_t>*>& images,
                 const std::vector<uint8_t>& weight) {
  const std::vector<uint8_t>& one = *images.front();
  const std::vector<uint8_t>& ref = *images.back();
  struct Window {
    int x, y;
    double err;
  };
  std::vector<Window> windows;
  for (int y = 0; y + kCropH <= h; y += kCropH / 2) {
    for (int x = 0; x + kCropW <= w; x += kCropW / 2) {
      double err = 0;
      for (int j = 0; j < kCropH; ++j)
        for (int i = 0; i < kCropW; ++i) {
          const size_t p = size_t(y + j) * size_t(w) + size_t(x + i);
          if (!weight[p]) continue;
          for (int c = 0; c < 3; ++c) err += std::abs(int(one[4 * p + c]) - int(ref[4 * p + c]));
        }
      windows.push_back({x, y, err});
    }
  }
  std::sort(windows.begin(), windows.end(), [](const Window& a, const Window& b) { return a.err > b.err; });
  std::vector<Window> picked;
  for (const Window& c : windows) {
    bool overlaps = false;
    for (const Window& p : picked)
      overlaps |= std::abs(c.x - p.x) < kCropW && std::abs(c.y - p.y) < kCropH;
    if (!overlaps) picked.push_back(c);
    if (picked.size() == 3) break;
  }
  const int cols = int(images.size());
  const int tw = kCropW * kZoom, th = kCropH * kZoom;
  const int ow = cols * tw + (cols + 1) * kGutter, oh = int(picked.size()) * th + (int(picked.size()) + 1) * kGutter;
  std::vector<uint8_t> out(size_t(ow) * size_t(oh) * 4, 128);
  for (size_t r = 0; r < picked.size(); ++r) {
    std::fprintf(stderr, "aa-bench: crop row %zu: pixels x %d..%d, y %d..%d\n", r, picked[r].x,
                 picked[r].x + kCropW - 1, picked[r].y, picked[r].y + kCropH - 1);
    for (int c = 0; c < cols; ++c) {
      const std::vector<uint8_t>& img = *images[size_t(c)];
      const int ox = kGutter + c * (tw + kGutter), oy = kGutter + int(r) * (th + kGutter);
      for (int j = 0; j < th; ++j)
        for (int i = 0; i < tw; ++i) {
          const size_t src = size_t(picked[r].y + j / kZoom) * size_t(w) + size_t(picked[r].x + i / kZoom);
          const size_t dst = size_t(oy + j) * size_t(ow) + size_t(ox + i);
          std::copy_n(&img[4 * src], 4, &out[4 * dst]);
        }
    }
  }
  return write_png(path, ow, oh, out);
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (int rc = parse(argc, argv, args); rc != 0) return rc < 0 ? 0 : rc;
  if (!catmull::set_simd_target(args.simd)) return usage("--simd: cannot use " + args.simd);

  const catmull::Scene scene = catmull::make_builtin_scene();
  const catmull::Camera camera = scene.camera.value_or(catmull::Camera{});
  catmull::RenderOptions base;  // the CLI's defaults for the built-in scene
  base.width = args.width;
  base.height = args.height;
  base.path = args.path;
  base.threads = args.threads;

  std::printf(
      "aa-bench: scene=builtin width=%d height=%d path=%s simd=%s threads=%d frames=%d "
      "edge_def=\"3x3 neighbourhood of the 1x image not uniform (a channel differs by > %d levels) "
      "or 1x differs from ssaa16 by > %d levels in a channel\" error=\"|mode - ssaa16| in 8-bit sRGB "
      "levels, mean over RGB\"\n",
      args.width, args.height, args.path == catmull::RenderPath::kFast ? "fast" : "reference",
      catmull::simd_target().c_str(), args.threads, args.frames, args.contrast, args.threshold);
  std::fflush(stdout);

  catmull::Renderer renderer;
  catmull::Framebuffer fb;
  std::vector<ModeResult> results;
  for (const Mode& m : kModes) {
    catmull::RenderOptions o = base;
    o.msaa = m.msaa;
    o.ssaa = m.ssaa;
    std::vector<double> ms, cpu;
    catmull::RenderStats stats;
    for (int i = 0; i < args.warmup + args.frames; ++i) {
      const double c0 = cpu_ms();
      const auto t0 = std::chrono::steady_clock::now();
      catmull::Result<catmull::RenderStats> r = renderer.render(scene, camera, o, fb);
      const double t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const double c = cpu_ms() - c0;
      if (!r) {
        std::fprintf(stderr, "aa-bench: %s: %s\n", m.name, r.error().message.c_str());
        return 1;
      }
      stats = r.value();
      if (i >= args.warmup) {
        ms.push_back(t);
        cpu.push_back(c);
      }
    }
    ModeResult res;
    res.rgba.assign(fb.color.begin(), fb.color.end());
    res.median_ms = median(ms);
    res.median_cpu_ms = median(cpu);
    res.invocations = stats.shader_invocations;
    std::fprintf(stderr, "aa-bench: %s rendered: median %.1f ms (min %.1f, max %.1f)\n", m.name, res.median_ms,
                 *std::min_element(ms.begin(), ms.end()), *std::max_element(ms.begin(), ms.end()));
    results.push_back(std::move(res));
  }

  // The 1x id and normal AOVs, for the geometric edges (not timed).
  std::vector<int> mesh_of;
  for (size_t m = 0; m < scene.meshes.size(); ++m) mesh_of.insert(mesh_of.end(), scene.meshes[m].triangle_count(), int(m));
  catmull::RenderOptions aov_options = base;
  aov_options.aovs = catmull::kAovId | catmull::kAovNormal;
  if (catmull::Result<catmull::RenderStats> r = renderer.render(scene, camera, aov_options, fb); !r) {
    std::fprintf(stderr, "aa-bench: AOV render: %s\n", r.error().message.c_str());
    return 1;
  }
  const std::vector<uint8_t> geom = geometric_mask(fb, mesh_of);

  const ModeResult& one = results.front();
  const ModeResult& ref = results.back();
  const std::vector<uint8_t> mask = edge_mask(one.rgba, ref.rgba, args.width, args.height, args.contrast, args.threshold);
  size_t edges = 0, geoms = 0;
  for (uint8_t e : mask) edges += e;
  for (uint8_t e : geom) geoms += e;
  const double pixels = double(args.width) * double(args.height);
  std::printf("aa-bench: edge_pixels=%zu edge_fraction=%.4f geom_pixels=%zu geom_fraction=%.4f\n", edges,
              double(edges) / pixels, geoms, double(geoms) / pixels);
  for (size_t i = 0; i < results.size(); ++i) {
    const ModeResult& r = results[i];
    std::printf(
        "aa-bench: mode=%s samples=%d mae_edge=%.3f mae_geom=%.3f mae_all=%.4f median_ms=%.1f time_ratio=%.2f "
        "cpu_ms=%.1f cpu_ratio=%.2f shader_invocations=%llu invocation_ratio=%.3f\n",
        kModes[i].name, std::max(kModes[i].msaa, kModes[i].ssaa), mean_abs_error(r.rgba, ref.rgba, &mask),
        mean_abs_error(r.rgba, ref.rgba, &geom), mean_abs_error(r.rgba, ref.rgba, nullptr), r.median_ms,
        r.median_ms / one.median_ms, r.median_cpu_ms, r.median_cpu_ms / one.median_cpu_ms,
        (unsigned long long)r.invocations,
        one.invocations ? double(r.invocations) / double(one.invocations) : 0.0);
  }
  std::fflush(stdout);

  if (!args.out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(args.out, ec);
    if (ec) {
      std::fprintf(stderr, "aa-bench: cannot create %s: %s\n", args.out.c_str(), ec.message().c_str());
      return 1;
    }
    const std::string dir = args.out + "/";
    const ModeResult& msaa4 = results[2];
    bool ok = true;
    for (size_t i = 0; i < results.size() && ok; ++i)
      ok = write_png(dir + "aa_" + kModes[i].name + ".png", args.width, args.height, results[i].rgba);
    auto mask_image = [](const std::vector<uint8_t>& m) {
      std::vector<uint8_t> img(m.size() * 4);
      for (size_t p = 0; p < m.size(); ++p) {
        const uint8_t v = m[p] ? 255 : 0;
        img[4 * p] = img[4 * p + 1] = img[4 * p + 2] = v;
        img[4 * p + 3] = 255;
      }
      return img;
    };
    ok = ok && write_png(dir + "aa_edges.png", args.width, args.height, mask_image(mask)) &&
         write_png(dir + "aa_geom.png", args.width, args.height, mask_image(geom));
    if (ok && args.width >= kCropW && args.height >= kCropH)
      ok = write_crops(dir + "aa_crops.png", args.width, args.height, {&one.rgba, &msaa4.rgba, &ref.rgba}, geom);
    if (!ok) return 1;
    std::fprintf(stderr, "aa-bench: wrote %saa_<mode>.png (every mode), aa_edges.png, aa_geom.png, aa_crops.png\n", dir.c_str());
  }
  return 0;
}
