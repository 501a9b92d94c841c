cmake_minimum_required(VERSION 3.25)
project(comicpass VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Comic-book compositing filter for multi-layer EXR G-buffers")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
option(COMICPASS_BUILD_TESTS "Build the test suite" ON)
option(COMICPASS_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(COMICPASS_FUZZ "Build the libFuzzer target (needs clang)" OFF)

find_package(OpenImageIO 2.4 CONFIG REQUIRED)
# Debian's OpenImageIO config names OpenCV's include folder, which exists
# only when libopencv-dev is installed; comicpass does not use OpenCV.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "opencv")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
  endif()
endforeach()
find_package(OpenEXR 3.1 CONFIG REQUIRED)
find_package(OpenColorIO 2.1 CONFIG REQUIRED PATHS /usr/share/cmake)
# Debian bookworm installs OpenColorIO's CMake config in /usr/share/cmake,
# one level shallower than the config expects, so its import prefix comes
# out as "/" and the include path as "/include". Point the target at the
# real header location.
find_path(COMICPASS_OCIO_INCLUDE_DIR OpenColorIO/OpenColorIO.h REQUIRED)
set_target_properties(OpenColorIO::OpenColorIO PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${COMICPASS_OCIO_INCLUDE_DIR}")
find_package(glm CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Eigen3 3.3 CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)

# The default OCIO config, compiled into the library (OCIO 2.1 has no
# built-in configs).
set(COMICPASS_OCIO_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/src/ocio/default_config.ocio)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
  COMMAND ${CMAKE_COMMAND} -DINPUT=${COMICPASS_OCIO_CONFIG}
          -DINPUT_NAME=src/ocio/default_config.ocio
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
          -DSYMBOL=default_ocio_config
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${COMICPASS_OCIO_CONFIG} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the default OCIO config")

# A pass is one file in src/passes/ (and one line of its registry.cpp).
file(GLOB COMICPASS_PASS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/passes/*.cpp)
add_library(comicpass_lib
  src/params.cpp
  src/looks.cpp
  src/roles.cpp
  src/renderers.cpp
  src/cryptomatte.cpp
  src/object_looks.cpp
  src/warnings.cpp
  src/gbuffer.cpp
  src/survey.cpp
  src/exr_guards.cpp
  src/exr_header.cpp
  src/parallel.cpp
  src/display_output.cpp
  src/aov_mapping.cpp
  src/gbuffer_reader.cpp
  src/decoder.cpp
  src/exr_zip.cpp
  src/sample_unpack.cpp
  src/plan.cpp
  src/frame.cpp
  src/scheduler.cpp
  src/frame_writer.cpp
  src/render.cpp
  src/batch.cpp
  src/kernel.cpp
  src/noise.cpp
  src/color.cpp
  src/camera.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
  ${COMICPASS_PASS_SOURCES}
)
add_library(comicpass::comicpass ALIAS comicpass_lib)
set_target_properties(comicpass_lib PROPERTIES OUTPUT_NAME comicpass)
target_include_directories(comicpass_lib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(comicpass_lib
  PUBLIC glm::glm OpenColorIO::OpenColorIO OpenEXR::OpenEXR fmt::fmt
  PRIVATE OpenEXR::OpenEXRCore TBB::tbb ${CMAKE_DL_LIBS} tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
          Eigen3::Eigen PkgConfig::LIBDEFLATE
          Threads::Threads)
# OpenImageIO's headers only (simd.h, its version): the library is not
# linked, so an EXR run never loads it (see src/display_output.h).
target_include_directories(comicpass_lib SYSTEM PUBLIC
  $<TARGET_PROPERTY:OpenImageIO::OpenImageIO,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(comicpass_lib PUBLIC
  COMICPASS_VERSION="${PROJECT_VERSION}"
  PRIVATE COMICPASS_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")

# PNG, JPEG and TIFF output: OpenImageIO in a module loaded on first use,
# built beside the executable and installed in <libdir>/comicpass.
add_library(comicpass_oiio MODULE src/display_output_oiio.cpp)
set_target_properties(comicpass_oiio PROPERTIES PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(comicpass_oiio PRIVATE OpenImageIO::OpenImageIO)
target_compile_options(comicpass_oiio PRIVATE -Wall -Wextra)
target_compile_options(comicpass_lib PRIVATE -Wall -Wextra)
if(COMICPASS_FUZZ)
  # Coverage feedback from the library itself (the reader, the passes, the
  # writer), not only from the fuzz target's own file.
  target_compile_options(comicpass_lib PRIVATE -fsanitize=fuzzer-no-link)
endif()

add_executable(comicpass src/main.cpp src/cli.cpp src/cli_options.cpp src/cli_text.cpp
               src/zlib_libdeflate.cpp)
target_link_libraries(comicpass PRIVATE comicpass::comicpass CLI11::CLI11
                      OpenColorIO::OpenColorIO OpenEXR::OpenEXR
                      PkgConfig::LIBDEFLATE ZLIB::ZLIB ${CMAKE_DL_LIBS})
# OpenEXR's ZIP calls bind to the executable's libdeflate versions of
# zlib's one-shot functions (src/zlib_libdeflate.cpp).
target_link_options(comicpass PRIVATE
  "LINKER:--export-dynamic-symbol=uncompress,--export-dynamic-symbol=compress2,--export-dynamic-symbol=compress")
target_compile_options(comicpass PRIVATE -Wall -Wextra)
add_dependencies(comicpass comicpass_oiio)

install(TARGETS comicpass_oiio
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/comicpass)
install(TARGETS comicpass comicpass_lib
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/comicpass DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES man/comicpass.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# The Blender add-on (hosts/blender/comicpass), as the zip Blender installs:
# build/comicpass-blender-addon.zip.
file(GLOB COMICPASS_ADDON_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/hosts/blender/comicpass/*.py)
set(COMICPASS_ADDON_ZIP ${CMAKE_CURRENT_BINARY_DIR}/comicpass-blender-addon.zip)
set(COMICPASS_ADDON_FILES)
foreach(file ${COMICPASS_ADDON_SOURCES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR}/hosts/blender ${file})
  list(APPEND COMICPASS_ADDON_FILES ${rel})
endforeach()
add_custom_command(OUTPUT ${COMICPASS_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E rm -f ${COMICPASS_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E tar cf ${COMICPASS_ADDON_ZIP} --format=zip
          ${COMICPASS_ADDON_FILES}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/hosts/blender
  DEPENDS ${COMICPASS_ADDON_SOURCES}
  COMMENT "Zipping the Blender add-on")
add_custom_target(comicpass_blender_addon ALL DEPENDS ${COMICPASS_ADDON_ZIP})

if(COMICPASS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COMICPASS_BUILD_BENCH AND COMICPASS_BUILD_TESTS)
  find_package(benchmark CONFIG)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
