# Each tests/<stage>/<name>_test.cpp is one GoogleTest program, registered
# with ctest per test case. Shared scene generators live in tests/support.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(catmull_test_support STATIC
  support/test_scenes.cpp
  support/npy_read.cpp
  support/cli_run.cpp)
target_include_directories(catmull_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(catmull_test_support PUBLIC catmull catmull_io GTest::gtest catmull_flags)

function(catmull_add_tests dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} ${ARGN})
    target_link_libraries(${name} PRIVATE catmull_test_support GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      CATMULL_CLI_PATH="$<TARGET_FILE:catmull_cli>"
      CATMULL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${dir})
  endforeach()
endfunction()

catmull_add_tests(raster)
catmull_add_tests(geometry)
catmull_add_tests(depth)
catmull_add_tests(shading)
catmull_add_tests(equivalence)
catmull_add_tests(io)
catmull_add_tests(cli)
catmull_add_tests(camera)
catmull_add_tests(texture)
catmull_add_tests(frame)
catmull_add_tests(pipeline)
catmull_add_tests(threading)
add_dependencies(catmull_test_support catmull_cli)

# The llvmpipe reference peer: OpenGL through EGL, surfaceless. Not under the
# sanitizers (Mesa is not built with them).
option(CATMULL_ASAN_BUILD "This is the sanitizer build" OFF)
if(NOT CATMULL_ASAN_BUILD)
  file(GLOB peer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/peer/*_test.cpp)
  foreach(src ${peer_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} peer/gl_reference.cpp)
    target_link_libraries(${name} PRIVATE catmull_test_support GTest::gtest_main catmull_gl_peer)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS peer)
  endforeach()

  # The installed CMake package: install to a scratch prefix, then build and
  # run examples/hello against it with find_package(catmull).
  add_test(NAME install.find_package_example
    COMMAND ${CMAKE_COMMAND}
      -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_check
      -P ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.cmake)
  set_tests_properties(install.find_package_example PROPERTIES LABELS install RUN_SERIAL TRUE)
endif()

# ---- io/import_test (catmull/io/model.h) --------------------------------------------
# It also opens models with assimp directly, to tell the files assimp itself
# cannot read.
target_link_libraries(import_test PRIVATE assimp::assimp)

# ---- frame/exr_output_test, cli/views_test: read EXR back with tinyexr ----------
target_link_libraries(exr_output_test PRIVATE tinyexr::tinyexr)
target_link_libraries(views_test PRIVATE tinyexr::tinyexr)
# ...and fuzzes the views-file parser of the CLI directly.
target_sources(views_test PRIVATE ${PROJECT_SOURCE_DIR}/apps/catmull/views.cpp)
target_include_directories(views_test PRIVATE ${PROJECT_SOURCE_DIR}/apps/catmull)
