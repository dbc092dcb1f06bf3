# Embeds the kernel sources (includes expanded, with #line directives that keep the
# real file names) and the build options of kernels_cl/kernels.json into the binary.
# python/apm/kernels.py does the expansion; the pyopencl tests use the same module,
# so they compile exactly what the engine runs.
file(GLOB_RECURSE APM_KERNEL_FILES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cl ${CMAKE_CURRENT_SOURCE_DIR}/include/apm/*.h)
set(APM_KERNELS_CPP ${CMAKE_CURRENT_BINARY_DIR}/kernels_embedded.cpp)
add_custom_command(
  OUTPUT ${APM_KERNELS_CPP}
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/python/apm/kernels.py
          --embed ${APM_KERNELS_CPP}
  DEPENDS ${APM_KERNEL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/kernels.json
          ${PROJECT_SOURCE_DIR}/python/apm/kernels.py
  COMMENT "Embedding OpenCL kernels")
add_library(apm_kernels STATIC ${APM_KERNELS_CPP})
target_include_directories(apm_kernels PUBLIC ${PROJECT_SOURCE_DIR})
