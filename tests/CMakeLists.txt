# One GoogleTest binary per engine module, <module>_tests from tests/<module>_test*.cpp,
# plus the pytest suite. The BVH traversal test is render's (it runs the render kernels
# over accel's BVH); viewer_tests is defined in viewer/CMakeLists.txt.
find_package(GTest REQUIRED)
# The tests' own PoCL kernel cache (docs/PERFORMANCE.md, "PoCL pitfalls", 4).
set(APM_POCL_CACHE ${CMAKE_BINARY_DIR}/pocl-cache)
# And their own program cache (engine/cl/program_cache.h), out of the user's.
set(APM_KERNEL_CACHE ${CMAKE_BINARY_DIR}/kernel-cache)
include(GoogleTest)
# The probe and benchmark kernels (apm_test_kernels), linked by tests only.
add_subdirectory(kernels_cl)

# What every test binary here links: GoogleTest's main, tests/support/ (headers,
# included as "tests/support/..."), and the paths the tests run with.
add_library(apm_test_support INTERFACE)
target_include_directories(apm_test_support INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(apm_test_support INTERFACE GTest::gtest_main fmt::fmt)
target_compile_definitions(apm_test_support INTERFACE
    APM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    APM_ENGINE_EXE="$<TARGET_FILE:apm-engine>")

function(apm_test module)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}_test*.cpp)
  if(NOT srcs)
    message(FATAL_ERROR "apm_test(${module}): no tests/${module}_test*.cpp")
  endif()
  add_executable(${module}_tests ${srcs})
  target_link_libraries(${module}_tests PRIVATE apm_${module} apm_test_support ${ARGN})
  gtest_discover_tests(${module}_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                       ENVIRONMENT
                       "POCL_CACHE_DIR=${APM_POCL_CACHE};APM_KERNEL_CACHE=${APM_KERNEL_CACHE}")
endfunction()

apm_test(scene)
apm_test(photon)
apm_test(output PkgConfig::OIIO)
apm_test(render PkgConfig::OIIO apm_test_kernels)
add_dependencies(render_tests apm-engine)  # render_test_cli runs it
# The CLI's progress line is not a library of its own: its test compiles it in.
target_sources(render_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/cli/progress.cpp)

# The pyopencl kernel tests, run with the project venv's interpreter.
add_test(NAME pytest_kernels
         COMMAND ${APM_PYTHON} -m pytest -q ${PROJECT_SOURCE_DIR}/python/tests
                 --ignore=${PROJECT_SOURCE_DIR}/python/tests/test_distributed.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# The Python API's tests (test_engine_api.py) import this build's apm._engine, from
# build/python/apm (engine/python), and fail if it is missing.
if(APM_BUILD_PYTHON)
  set(APM_PYTEST_MODULE
      "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${CMAKE_BINARY_DIR}/python;APM_REQUIRE_ENGINE_MODULE=1")
endif()
set_tests_properties(pytest_kernels PROPERTIES TIMEOUT 1200
    ENVIRONMENT "APM_ENGINE_EXE=$<TARGET_FILE:apm-engine>;POCL_CACHE_DIR=${APM_POCL_CACHE};APM_KERNEL_CACHE=${APM_KERNEL_CACHE};PYOPENCL_NO_CACHE=1;${APM_PYTEST_MODULE}")

# apm.distributed on a LocalCluster (docs/SCALING.md); alone: ctest -R pytest_distributed.
add_test(NAME pytest_distributed
         COMMAND ${APM_PYTHON} -m pytest -q -p no:logging
                 ${PROJECT_SOURCE_DIR}/python/tests/test_distributed.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(pytest_distributed PROPERTIES TIMEOUT 600 LABELS "python"
    ENVIRONMENT "APM_ENGINE_EXE=$<TARGET_FILE:apm-engine>;POCL_CACHE_DIR=${APM_POCL_CACHE};${APM_PYTEST_MODULE}")

# `pip install .` into a fresh venv, then import and render (docs/PYTHON.md); alone:
# ctest --test-dir build -L pip. Its scikit-build-core build folder persists in
# build/pip-test/ and compiles through ccache when there is one.
if(APM_BUILD_PYTHON)
  add_test(NAME pip_install
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_test.sh ${PROJECT_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR}/pip-test ${APM_PYTHON})
  set_tests_properties(pip_install PROPERTIES TIMEOUT 1200 LABELS "pip;python"
      ENVIRONMENT "POCL_CACHE_DIR=${APM_POCL_CACHE};APM_KERNEL_CACHE=${APM_KERNEL_CACHE}")
endif()
