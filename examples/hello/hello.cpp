// Renders one lit triangle and the teapot with catmull, embedded as a library.
//   hello OUT.png
#include <cstdio>

#include <catmull/catmull.h>

int main(int argc, char** argv) {
  const char* out = argc > 1 ? argv[1] : "hello.png";

  catmull::Scene scene;
  scene.meshes.push_back(catmull::make_teapot());

  catmull::RenderOptions options;
  options.width = 320;
  options.height = 240;
  options.shading = catmull::Shading::kBlinn;
  const catmull::Camera camera =
      catmull::frame_bounds(scene.bounds(), float(options.width) / float(options.height));

  catmull::Renderer renderer;
  catmull::Framebuffer fb;
  auto stats = renderer.render(scene, camera, options, fb);
  if (!stats) {
    std::fprintf(stderr, "hello: %s\n", stats.error().message.c_str());
    return 1;
  }
  if (auto written = catmull::write_png(out, fb); !written) {
    std::fprintf(stderr, "hello: %s\n", written.error().message.c_str());
    return 1;
  }
  std::printf("hello: %llu triangles, %llu fragments shaded -> %s\n",
              (unsigned long long)stats.value().triangles_in,
              (unsigned long long)stats.value().fragments_shaded, out);
  return 0;
}
