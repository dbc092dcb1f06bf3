# apm-viewer: the inspection GUI (docs/VIEWER.md), GLFW + Dear ImGui on the engine's
# outputs and, for re-renders, on the engine library in-process.
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)  # Debian's: back ends included
find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED)

# Everything but OpenGL and ImGui (loading, compositing, inspection, re-render jobs),
# so that the tests link it without a window system.
file(GLOB core_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_library(apm_viewer_core STATIC ${core_srcs})
target_include_directories(apm_viewer_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(apm_viewer_core PUBLIC apm_job apm_output nlohmann_json::nlohmann_json
                      CLI11::CLI11 Threads::Threads PRIVATE PkgConfig::OIIO fmt::fmt)
target_compile_options(apm_viewer_core PRIVATE -Wall -Wextra)

file(GLOB gui_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/panels/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/gl/*.cpp)
add_executable(apm-viewer ${gui_srcs})
target_link_libraries(apm-viewer PRIVATE apm_viewer_core apm_log PkgConfig::IMGUI glfw
                      OpenGL::GL fmt::fmt ${CMAKE_DL_LIBS})
target_include_directories(apm-viewer PRIVATE ${IMGUI_INCLUDEDIR}/backends)
target_compile_options(apm-viewer PRIVATE -Wall -Wextra)
install(TARGETS apm-viewer)

if(APM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  find_program(APM_XVFB_RUN xvfb-run)
  # Synthetic renders with known refinement patterns, written by the engine's writers.
  file(GLOB testing_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/testing/*.cpp)
  add_library(apm_viewer_testing STATIC ${testing_srcs})
  target_link_libraries(apm_viewer_testing PUBLIC apm_viewer_core)

  file(GLOB test_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/viewer_test*.cpp)
  add_executable(viewer_tests ${test_srcs})
  target_link_libraries(viewer_tests PRIVATE apm_viewer_testing PkgConfig::OIIO
                        GTest::gtest_main fmt::fmt)
  target_compile_options(viewer_tests PRIVATE -Wall -Wextra)
  target_compile_definitions(viewer_tests PRIVATE
      APM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      APM_ENGINE_EXE="$<TARGET_FILE:apm-engine>"
      APM_VIEWER_EXE="$<TARGET_FILE:apm-viewer>"
      APM_XVFB_RUN="${APM_XVFB_RUN}")
  add_dependencies(viewer_tests apm-viewer apm-engine)
  # xvfb-run -a can pick the same display twice when started at once: one at a time.
  gtest_discover_tests(viewer_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 RESOURCE_LOCK apm_xvfb
                       ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;APM_KERNEL_CACHE=${CMAKE_BINARY_DIR}/kernel-cache")
endif()
