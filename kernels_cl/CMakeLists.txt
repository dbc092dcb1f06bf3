# apm_embed_kernels(TARGET LIBRARY [WITH_ABI_TABLE]): a static library TARGET carrying
# the kernel sources of LIBRARY (python/apm/kernels.py: "engine" is kernels_cl/, "tests"
# is tests/kernels_cl/), includes expanded, with #line directives that keep the real
# file names, and built with the base options of kernels_cl/kernels.json. The pyopencl
# tests use the same module, so they compile exactly what the engine runs.
# WITH_ABI_TABLE also writes apm/abi_table.h (the X-macro lists of abi.h that the probe
# kernel and its host test walk) and puts it on TARGET's include path.
function(apm_embed_kernels target library)
  file(GLOB_RECURSE deps CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cl
       ${PROJECT_SOURCE_DIR}/kernels_cl/include/apm/*.h)
  set(cpp ${CMAKE_CURRENT_BINARY_DIR}/${target}_embedded.cpp)
  set(generated ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(outputs ${cpp})
  set(args --embed ${cpp} --library ${library})
  if("WITH_ABI_TABLE" IN_LIST ARGN)
    list(APPEND outputs ${generated}/apm/abi_table.h)
    list(APPEND args --generated ${generated})
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_SOURCE_DIR}/python
            ${Python3_EXECUTABLE} -m apm.kernels ${args}
    DEPENDS ${deps} ${CMAKE_CURRENT_SOURCE_DIR}/kernels.json
            ${PROJECT_SOURCE_DIR}/kernels_cl/kernels.json
            ${PROJECT_SOURCE_DIR}/python/apm/kernels.py
            ${PROJECT_SOURCE_DIR}/python/apm/abi_header.py
    COMMENT "Embedding the ${library} OpenCL kernels")
  add_library(${target} STATIC ${outputs})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  if("WITH_ABI_TABLE" IN_LIST ARGN)
    target_include_directories(${target} PUBLIC ${generated})
  endif()
endfunction()

apm_embed_kernels(apm_kernels engine)
