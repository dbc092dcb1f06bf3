# One static library per module, so that each module's tests link only what they test.
function(apm_module name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_library(apm_${name} STATIC ${srcs})
  target_include_directories(apm_${name} PUBLIC ${PROJECT_SOURCE_DIR}
                             ${PROJECT_SOURCE_DIR}/kernels_cl/include)
  target_compile_options(apm_${name} PRIVATE -Wall -Wextra)
  # The Python module (engine/python) links them into a shared object.
  set_target_properties(apm_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

apm_module(log)
target_link_libraries(apm_log PUBLIC spdlog::spdlog)

apm_module(scene)
target_link_libraries(apm_scene PUBLIC nlohmann_json::nlohmann_json PRIVATE yaml-cpp
                      assimp::assimp fmt::fmt pugixml::pugixml spdlog::spdlog)

apm_module(accel)
target_link_libraries(apm_accel PUBLIC apm_scene embree PRIVATE fmt::fmt)

apm_module(profile)
target_link_libraries(apm_profile PUBLIC OpenCL::OpenCL nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt)

apm_module(cl)
target_compile_definitions(apm_cl PUBLIC CL_HPP_TARGET_OPENCL_VERSION=120
                           CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)
target_link_libraries(apm_cl PUBLIC OpenCL::OpenCL apm_kernels apm_profile
                      PRIVATE fmt::fmt OpenSSL::Crypto)

apm_module(photon)
target_include_directories(apm_photon PUBLIC ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(apm_photon PUBLIC apm_scene apm_cl Threads::Threads PRIVATE fmt::fmt)

# OpenImageIO in a shared object of its own, which the output module loads when an image
# is written or read (engine/output/image_io.h): no command waits for its libraries
# otherwise. Installed beside the Python module and in lib/apm-engine/ beside bin/.
# APM_IMAGE_IO_AT_START links it into the programs instead, for the sanitizer builds:
# GCC 12's LeakSanitizer misreads glibc 2.36's dynamic TLS, which OpenImageIO's libraries
# take when they are loaded by dlopen, and crashes at exit ("Tracer caught signal 11").
# The loader then finds the library already loaded.
option(APM_IMAGE_IO_AT_START "Link the image library instead of loading it on first use"
       OFF)
if(APM_IMAGE_IO_AT_START)
  add_library(apm_image_io SHARED image_io/oiio_plugin.cpp)
else()
  add_library(apm_image_io MODULE image_io/oiio_plugin.cpp)
endif()
target_include_directories(apm_image_io PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(apm_image_io PRIVATE PkgConfig::OIIO)
target_compile_options(apm_image_io PRIVATE -Wall -Wextra)
install(TARGETS apm_image_io LIBRARY DESTINATION lib/apm-engine COMPONENT cli)
install(TARGETS apm_image_io LIBRARY DESTINATION apm COMPONENT python)
# Its headers, without linking it: version macros (--version) and an inline curve.
set(oiio_headers $<TARGET_PROPERTY:PkgConfig::OIIO,INTERFACE_INCLUDE_DIRECTORIES>)

apm_module(output)
target_include_directories(apm_output PRIVATE ${oiio_headers})
target_link_libraries(apm_output PUBLIC apm_scene PRIVATE OpenSSL::Crypto fmt::fmt
                      ${CMAKE_DL_LIBS})
# A build finds the library in its own tree.
target_compile_definitions(apm_output
                           PRIVATE APM_IMAGE_IO_BUILD_DIR="$<TARGET_FILE_DIR:apm_image_io>")
add_dependencies(apm_output apm_image_io)
if(APM_IMAGE_IO_AT_START)
  target_link_libraries(apm_output PRIVATE apm_image_io)
  # The tests that the library loads only on use skip themselves.
  target_compile_definitions(apm_output PUBLIC APM_IMAGE_IO_AT_START)
endif()

apm_module(render)
target_link_libraries(apm_render PUBLIC apm_scene apm_accel apm_cl apm_photon apm_output
                      TBB::tbb PRIVATE fmt::fmt)

apm_module(job)
target_link_libraries(apm_job PUBLIC apm_render PRIVATE spdlog::spdlog fmt::fmt)
target_compile_definitions(apm_job PRIVATE APM_VERSION="${PROJECT_VERSION}")

file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(apm-engine ${cli_srcs})
# OpenImageIO and nanoflann only for their version macros (--version).
target_include_directories(apm-engine PRIVATE ${NANOFLANN_INCLUDE_DIR} ${oiio_headers})
target_link_libraries(apm-engine PRIVATE apm_job apm_log CLI11::CLI11 fmt::fmt)
target_compile_options(apm-engine PRIVATE -Wall -Wextra)
install(TARGETS apm-engine COMPONENT cli)

if(APM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
