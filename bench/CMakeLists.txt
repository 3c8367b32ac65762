# Benchmarks (docs/PERFORMANCE.md). Programs only: nothing here is a test,
# nothing is added to ctest.
find_package(benchmark REQUIRED)

add_library(catmull_bench_scenes STATIC scenes.cpp args.cpp)
target_include_directories(catmull_bench_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(catmull_bench_scenes PUBLIC catmull catmull_io PRIVATE catmull_flags)

# Google Benchmark: catmull alone, both rasterizers, 1 and 2 threads.
add_executable(catmull_render_bench render_bench.cpp)
target_link_libraries(catmull_render_bench PRIVATE catmull_bench_scenes benchmark::benchmark catmull_flags)

# catmull against OpenGL on Mesa's llvmpipe (`make bench-peer`).
add_executable(catmull_peer_bench peer_bench.cpp gl_peer.cpp)
target_link_libraries(catmull_peer_bench PRIVATE catmull_bench_scenes catmull_gl_peer catmull_flags)

# Render time against triangle count, 1M to 10M triangles at 1920x1080, and
# a linear fit (`make bench-scale`).
add_executable(catmull_scale_bench scale_bench.cpp)
target_link_libraries(catmull_scale_bench PRIVATE catmull_bench_scenes catmull_flags)

# Anti-aliasing quality against cost: the built-in scene at 1920x1080 in 1x,
# MSAA 2x/4x/8x and SSAA 4x against 16x SSAA (`make bench-aa`).
add_executable(catmull_aa_bench aa_bench.cpp)
target_link_libraries(catmull_aa_bench PRIVATE catmull_bench_scenes catmull_flags)
