# A program that embeds catmull through its installed CMake package.
cmake_minimum_required(VERSION 3.22)
project(catmull_hello LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(catmull REQUIRED)
add_executable(hello hello.cpp)
target_link_libraries(hello PRIVATE catmull::catmull)
