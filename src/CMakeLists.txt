# libcomicpass, stage by stage (see docs/ARCHITECTURE.md). A pass is one
# file in passes/ and one line of passes/registry.cpp.

# The default OCIO config, compiled into the library (OCIO 2.1 has no
# built-in configs).
set(COMICPASS_OCIO_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/color/default_config.ocio)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
  COMMAND ${CMAKE_COMMAND} -DINPUT=${COMICPASS_OCIO_CONFIG}
          -DINPUT_NAME=src/color/default_config.ocio
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
          -DSYMBOL=default_ocio_config
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${COMICPASS_OCIO_CONFIG} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the default OCIO config")

# The display module's interface version: the project version and a digest
# of the header both sides are built from.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/output/display_output.h display_header)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/output/output_file.h output_file_header)
string(SHA256 display_abi "${display_header}${output_file_header}")
string(SUBSTRING ${display_abi} 0 16 display_abi)
set(COMICPASS_MODULE_ABI "${PROJECT_VERSION}-${display_abi}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/output/display_output.h
             ${CMAKE_CURRENT_SOURCE_DIR}/output/output_file.h)

# Every pass: a file in passes/ (or a folder, as the outline has), plus
# passes/common/.
file(GLOB_RECURSE COMICPASS_PASS_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/passes/*.cpp)
add_library(comicpass_lib
  params/params.cpp
  params/toml_text.cpp
  params/look_files.cpp
  params/object_looks.cpp
  color/color.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp
  exr/byte_source.cpp
  exr/core_attributes.cpp
  exr/core_file.cpp
  exr/core_rows.cpp
  exr/guards.cpp
  exr/part_header.cpp
  exr/planes_exr.cpp
  exr/zip.cpp
  exr/sample_unpack.cpp
  gbuffer/roles.cpp
  gbuffer/renderer_presets.cpp
  gbuffer/cryptomatte.cpp
  gbuffer/aov_mapping.cpp
  gbuffer/gbuffer.cpp
  gbuffer/gbuffer_file.cpp
  gbuffer/gbuffer_decoder.cpp
  gbuffer/part_decode.cpp
  gbuffer/index_probe.cpp
  gbuffer/camera.cpp
  pipeline/plan.cpp
  pipeline/paper.cpp
  gbuffer/survey.cpp
  util/pixel_memory.cpp
  util/png_read.cpp
  canvas/canvas.cpp
  pipeline/prepared_passes.cpp
  denoise/light_denoise.cpp
  denoise/light_denoise_avx2.cpp
  denoise/light_denoise_band.cpp
  pipeline/object_look_mix.cpp
  pipeline/input_description.cpp
  pipeline/frame_renderer.cpp
  pipeline/survey_bands.cpp
  pipeline/views.cpp
  pipeline/render_frame.cpp
  pipeline/batch.cpp
  ${COMICPASS_PASS_SOURCES}
  strokes/chain.cpp
  strokes/refine.cpp
  strokes/shape.cpp
  strokes/raster.cpp
  pipeline/brushed_strokes.cpp
  pipeline/vector_source.cpp
  output/display_output.cpp
  output/png_output.cpp
  output/svg_output.cpp
  output/vector_lines.cpp
  output/jpeg_output.cpp
  output/exr_header_out.cpp
  output/frame_writer.cpp
  output/output_file.cpp
  output/temp_files.cpp
  util/cpu.cpp
  util/files.cpp
  util/parallel.cpp
  util/warnings.cpp
)
add_library(comicpass::comicpass ALIAS comicpass_lib)
# Position-independent, so the Python module (a shared object) can link it.
set_target_properties(comicpass_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
set_target_properties(comicpass_lib PROPERTIES OUTPUT_NAME comicpass
                      EXPORT_NAME comicpass)
target_include_directories(comicpass_lib
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The public headers use GLM's vectors and fmt's formatting; everything
# else is private. Header-only private dependencies are kept out of the
# installed link interface (BUILD_INTERFACE).
target_link_libraries(comicpass_lib
  PUBLIC glm::glm fmt::fmt
  PRIVATE OpenColorIO::OpenColorIO OpenEXR::OpenEXR OpenEXR::OpenEXRCore
          TBB::tbb PkgConfig::LIBDEFLATE Threads::Threads ${CMAKE_DL_LIBS}
          PNG::PNG JPEG::JPEG tomlplusplus::tomlplusplus
          $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
          $<BUILD_INTERFACE:Eigen3::Eigen>)
# OpenImageIO's headers only (simd.h, its version): the library is not
# linked, so an EXR run never loads it (see output/display_output.h).
target_include_directories(comicpass_lib SYSTEM PRIVATE
  $<TARGET_PROPERTY:OpenImageIO::OpenImageIO,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(comicpass_lib
  PUBLIC COMICPASS_VERSION="${PROJECT_VERSION}"
  PRIVATE COMICPASS_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
          COMICPASS_INSTALL_FULL_LIBDIR="${CMAKE_INSTALL_FULL_LIBDIR}"
          COMICPASS_MODULE_ABI="${COMICPASS_MODULE_ABI}")
comicpass_warnings(comicpass_lib)
if(COMICPASS_FUZZ)
  # Coverage feedback from the library itself (the reader, the passes, the
  # writer), not only from the fuzz target's own file.
  target_compile_options(comicpass_lib PRIVATE -fsanitize=fuzzer-no-link)
endif()

# What the tool, the tests, the fuzzers and the benchmarks build against:
# the library with its private headers and dependencies, and libdeflate's
# zlib calls (exr/zlib_libdeflate.cpp), so each runs the ZIP codec the tool
# ships. OpenEXR's calls bind to the executable's exported definitions.
add_library(comicpass_zlib_libdeflate OBJECT exr/zlib_libdeflate.cpp)
set_target_properties(comicpass_zlib_libdeflate PROPERTIES
                      POSITION_INDEPENDENT_CODE ON)
target_link_libraries(comicpass_zlib_libdeflate PRIVATE PkgConfig::LIBDEFLATE
                      ZLIB::ZLIB)
comicpass_warnings(comicpass_zlib_libdeflate)
add_library(comicpass_internal INTERFACE)
target_sources(comicpass_internal INTERFACE
               $<TARGET_OBJECTS:comicpass_zlib_libdeflate>)
target_include_directories(comicpass_internal INTERFACE
  ${CMAKE_CURRENT_SOURCE_DIR}
  $<TARGET_PROPERTY:OpenImageIO::OpenImageIO,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(comicpass_internal INTERFACE comicpass::comicpass
  OpenEXR::OpenEXR OpenEXR::OpenEXRCore OpenColorIO::OpenColorIO TBB::tbb
  PkgConfig::LIBDEFLATE ZLIB::ZLIB ${CMAKE_DL_LIBS})
target_link_options(comicpass_internal INTERFACE
  "LINKER:--export-dynamic-symbol=uncompress,--export-dynamic-symbol=compress2,--export-dynamic-symbol=compress")

# The display modules, each loaded the first time its format is written,
# built beside the executable and installed in <libdir>/comicpass: TIFF
# with OpenImageIO, PDF with cairo.
function(comicpass_display_module name source library)
  add_library(${name} MODULE ${source} output/output_file.cpp)
  set_target_properties(${name} PROPERTIES PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    COMICPASS_MODULE_ABI="${COMICPASS_MODULE_ABI}")
  target_link_libraries(${name} PRIVATE ${library})
  comicpass_warnings(${name})
endfunction()
comicpass_display_module(comicpass_oiio output/display_output_oiio.cpp
                         OpenImageIO::OpenImageIO)
comicpass_display_module(comicpass_pdf output/pdf_output.cpp PkgConfig::CAIRO)

add_executable(comicpass app/main.cpp app/cli.cpp app/cli_args.cpp app/cli_options.cpp
               app/cli_text.cpp app/cli_completion.cpp)
set_target_properties(comicpass PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(comicpass PRIVATE comicpass_internal CLI11::CLI11)
comicpass_warnings(comicpass)
add_dependencies(comicpass comicpass_oiio comicpass_pdf)

# Shell completion, generated by the tool from its own tables.
set(COMICPASS_COMPLETION_DIR ${PROJECT_BINARY_DIR}/completion)
foreach(shell bash zsh)
  add_custom_command(
    OUTPUT ${COMICPASS_COMPLETION_DIR}/comicpass.${shell}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${COMICPASS_COMPLETION_DIR}
    COMMAND sh -c "'$<TARGET_FILE:comicpass>' --print-completion ${shell} > '${COMICPASS_COMPLETION_DIR}/comicpass.${shell}'"
    DEPENDS comicpass VERBATIM)
  list(APPEND COMICPASS_COMPLETIONS ${COMICPASS_COMPLETION_DIR}/comicpass.${shell})
endforeach()
add_custom_target(comicpass_completion ALL DEPENDS ${COMICPASS_COMPLETIONS})
set(COMICPASS_COMPLETION_DIR ${COMICPASS_COMPLETION_DIR} PARENT_SCOPE)

# The Python module: the package in python/comicpass (pure Python, with its
# type hints) and its native part, _comicpass, built beside it in
# <build>/python/comicpass, so PYTHONPATH=<build>/python imports the build.
set(COMICPASS_PYTHON_BUILT OFF)
if(COMICPASS_PYTHON)
  # Debian's Python, the one Blender runs and python3-numpy and
  # python3-pytest install into, before any other python3 on the PATH.
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
  if(Python3_FOUND AND pybind11_FOUND)
    set(COMICPASS_PYTHON_BUILT ON)
    set(COMICPASS_PYTHON_PACKAGE ${PROJECT_BINARY_DIR}/python/comicpass)
    pybind11_add_module(comicpass_python MODULE NO_EXTRAS python/module.cpp
                        app/cli_text.cpp app/cli_options.cpp
                        app/cli_completion.cpp)
    set_target_properties(comicpass_python PROPERTIES OUTPUT_NAME _comicpass
      LIBRARY_OUTPUT_DIRECTORY ${COMICPASS_PYTHON_PACKAGE})
    target_link_libraries(comicpass_python PRIVATE comicpass_internal
                          CLI11::CLI11)
    comicpass_warnings(comicpass_python)
    file(GLOB COMICPASS_PYTHON_FILES CONFIGURE_DEPENDS
         ${CMAKE_CURRENT_SOURCE_DIR}/python/comicpass/*)
    foreach(f ${COMICPASS_PYTHON_FILES})
      get_filename_component(name ${f} NAME)
      configure_file(${f} ${COMICPASS_PYTHON_PACKAGE}/${name} COPYONLY)
    endforeach()
    install(TARGETS comicpass_python
            LIBRARY DESTINATION ${COMICPASS_PYTHON_DIR}/comicpass)
    install(FILES ${COMICPASS_PYTHON_FILES}
            DESTINATION ${COMICPASS_PYTHON_DIR}/comicpass)
  else()
    message(STATUS "comicpass: no Python module (needs python3-dev and "
                   "pybind11-dev)")
  endif()
endif()
set(COMICPASS_PYTHON_BUILT ${COMICPASS_PYTHON_BUILT} PARENT_SCOPE)
set(COMICPASS_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
