cmake_minimum_required(VERSION 3.25)
project(lumitree VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_compile_options(-Wall -Wextra -Wpedantic)
# tools/fuzz builds with clang and this option: libFuzzer programs besides the replay tests.
option(LUMITREE_FUZZ "build the libFuzzer programs of tests/fuzz (needs clang)" OFF)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Debian 12's OpenImageIOConfig.cmake lists /usr/include/opencv4 as an include directory even
# without OpenCV installed, which CMake rejects; its pkg-config file is correct.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Ceres 2.1 REQUIRED)

include(native/cmake/lumitree.cmake)
enable_testing()
add_subdirectory(native)
add_subdirectory(tests/native)
add_subdirectory(tests/fuzz)
