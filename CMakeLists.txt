cmake_minimum_required(VERSION 3.22)
project(catmull VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(CATMULL_BUILD_TESTS "Build the test suite" ON)
option(CATMULL_BUILD_BENCH "Build the benchmarks (bench/, not part of ctest)" ON)
option(CATMULL_WERROR "Treat warnings as errors" OFF)
set(CATMULL_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

include(GNUInstallDirs)

find_package(glm REQUIRED)
find_package(Threads REQUIRED)

# Every target: warnings on, and no floating-point contraction, so that the
# interpolation arithmetic of conventions.md is the same on every path.
add_library(catmull_flags INTERFACE)
target_compile_options(catmull_flags INTERFACE -Wall -Wextra -Wshadow -ffp-contract=off)
if(CATMULL_WERROR)
  target_compile_options(catmull_flags INTERFACE -Werror)
endif()
if(CATMULL_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized in libstdc++ (std::regex,
  # std::function) once the sanitizers instrument it; the plain build keeps
  # the warning.
  target_compile_options(catmull_flags INTERFACE -fsanitize=${CATMULL_SANITIZE} -fno-omit-frame-pointer
    -fno-sanitize-recover=all -Wno-maybe-uninitialized)
  target_link_options(catmull_flags INTERFACE -fsanitize=${CATMULL_SANITIZE})
endif()

# ---- the core library: one folder per pipeline stage --------------------------
add_library(catmull
  src/scene/scene.cpp
  src/scene/camera.cpp
  src/scene/builtin_scene.cpp
  src/scene/teapot.cpp
  src/geometry/vertex_stage.cpp
  src/geometry/clip.cpp
  src/geometry/vertex_batch.cpp
  src/setup/triangle_setup.cpp
  src/setup/setup_batch.cpp
  src/shading/shading.cpp
  src/shading/pbr.cpp
  src/shading/material.cpp
  src/frame/framebuffer.cpp
  src/frame/memory.cpp
  src/frame/output.cpp
  src/frame/exr_output.cpp
  src/pipeline/renderer.cpp
  src/pipeline/front_end.cpp
  src/pipeline/tiled_path.cpp
  src/pipeline/record_tiles.cpp
  src/pipeline/msaa.cpp
  src/pipeline/transparency.cpp
  src/raster/block_kernels.cpp
  src/threading/pool.cpp
  src/texture/texture.cpp
  src/texture/sample_batch.cpp
  src/simd/simd_targets.cpp
  src/simd/cpu_traits.cpp
  src/simd/largest.cpp
  src/shading/shade_batch.cpp
)
add_library(catmull::catmull ALIAS catmull)
target_include_directories(catmull
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(catmull PUBLIC glm::glm PRIVATE Threads::Threads $<BUILD_INTERFACE:catmull_flags>)
target_include_directories(catmull SYSTEM PRIVATE /usr/include/stb)
# EXR AOVs: Debian's libtinyexr-dev is a shared library (it links zlib
# itself) with a CMake package; the header is only included, without
# TINYEXR_IMPLEMENTATION.
find_package(tinyexr REQUIRED)
target_link_libraries(catmull PRIVATE tinyexr::tinyexr)
# SIMD kernels: Google Highway with runtime dispatch. Every attainable
# target is compiled (the portable one included: SCALAR with Highway 1.0.3
# on GCC 12.2, EMU128 elsewhere) so that the equivalence tests can run each
# of them (catmull/simd.h).
find_package(hwy REQUIRED)
target_link_libraries(catmull PRIVATE hwy::hwy)
target_compile_definitions(catmull PRIVATE HWY_COMPILE_ALL_ATTAINABLE)

# ---- io: model files (depends on the core, never the reverse) ----------------
# assimp reads the model formats; Debian's package exports assimp::assimp.
# catmull_io is static, so the installed package finds assimp too
# (cmake/catmullConfig.cmake.in).
find_package(assimp REQUIRED)
add_library(catmull_io src/io/ply.cpp src/io/model_import.cpp)
add_library(catmull::catmull_io ALIAS catmull_io)
target_include_directories(catmull_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(catmull_io SYSTEM PRIVATE /usr/include/stb)
target_link_libraries(catmull_io PUBLIC catmull PRIVATE assimp::assimp $<BUILD_INTERFACE:catmull_flags>)

# ---- apps ---------------------------------------------------------------------
find_package(CLI11 REQUIRED)
add_executable(catmull_cli apps/catmull/main.cpp apps/catmull/cli_options.cpp apps/catmull/views.cpp)
set_target_properties(catmull_cli PROPERTIES OUTPUT_NAME catmull)
target_link_libraries(catmull_cli PRIVATE catmull catmull_io CLI11::CLI11 catmull_flags)

# ---- install + CMake package ------------------------------------------------------
install(TARGETS catmull catmull_io EXPORT catmullTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS catmull_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/catmull DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT catmullTargets NAMESPACE catmull:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/catmull)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/catmullConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/catmullConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/catmull)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/catmullConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/catmullConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/catmullConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/catmull)

# ---- EGL/GL helpers shared by tests/peer and bench (the llvmpipe peer) -----------
if(CATMULL_BUILD_BENCH OR CATMULL_BUILD_TESTS)
  find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
  add_library(catmull_gl_peer STATIC tools/gl_peer/gl_context.cpp)
  target_include_directories(catmull_gl_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
  target_link_libraries(catmull_gl_peer PUBLIC catmull OpenGL::OpenGL OpenGL::EGL PRIVATE catmull_flags)
endif()

if(CATMULL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(CATMULL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
