cmake_minimum_required(VERSION 3.22)
project(apm-engine VERSION 0.1.0 LANGUAGES C CXX)

# Adaptive photon mapping with automatic differentiation (docs/METHOD.md).
# Every dependency is a Debian 12 package installed by scripts/setup.sh.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(APM_BUILD_TESTS "Build the GoogleTest and pytest suites" ON)
option(APM_BUILD_VIEWER "Build apm-viewer (GLFW + Dear ImGui)" ON)
option(APM_BUILD_FUZZ "Build only engine/scene's libFuzzer harnesses (clang; tests/fuzz)" OFF)
if(APM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_package(OpenCL REQUIRED)
find_package(embree 3 REQUIRED)
# OpenImageIO's CMake config names /usr/include/opencv4, absent without OpenCV: use pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(spdlog REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of the outputs
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)

add_subdirectory(kernels_cl)
add_subdirectory(engine)
if(APM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/bench)
endif()
if(APM_BUILD_VIEWER AND EXISTS ${PROJECT_SOURCE_DIR}/viewer/CMakeLists.txt)
  add_subdirectory(viewer)
endif()
