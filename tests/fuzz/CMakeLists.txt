# libFuzzer harnesses of engine/scene (docs/RELIABILITY.md), a configuration of their own
# that builds nothing else (no OpenCL, no Embree):
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DAPM_BUILD_FUZZ=ON
#   cmake --build build-fuzz
# scripts/ci_fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "APM_BUILD_FUZZ needs clang's libFuzzer: CC=clang CXX=clang++")
endif()
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(assimp REQUIRED)
find_package(pugixml REQUIRED)
find_package(spdlog REQUIRED)

set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined
               -fno-omit-frame-pointer)
file(GLOB scene_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/scene/*.cpp)
# Assimp is Debian's library, built without the sanitizers and coverage: the fuzzer steers
# by the engine's own checks, and a crash inside Assimp still ends the run.
add_library(apm_scene_fuzz STATIC ${scene_srcs})
target_include_directories(apm_scene_fuzz PUBLIC ${PROJECT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/kernels_cl/include)
target_compile_options(apm_scene_fuzz PUBLIC ${sanitizers} -g PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(apm_scene_fuzz PUBLIC ${sanitizers})
target_link_libraries(apm_scene_fuzz PUBLIC nlohmann_json::nlohmann_json fmt::fmt
                      spdlog::spdlog PRIVATE yaml-cpp assimp::assimp pugixml::pugixml)

foreach(harness scene_fuzz mesh_fuzz xml_fuzz)
  add_executable(${harness} ${harness}.cpp)
  target_compile_options(${harness} PRIVATE -fsanitize=fuzzer)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${harness} PRIVATE apm_scene_fuzz)
endforeach()
