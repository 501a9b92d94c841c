find_package(GTest REQUIRED)
include(GoogleTest)

# Synthetic G-buffers and renderer-layout writers, shared by the tests and
# the benchmarks.
add_library(comicpass_testkit STATIC testkit/synthetic.cpp
            testkit/reference_outline.cpp testkit/freestyle_lines.cpp
            testkit/strokes_testkit.cpp)
target_include_directories(comicpass_testkit PUBLIC
                           ${CMAKE_CURRENT_SOURCE_DIR}/testkit)
target_link_libraries(comicpass_testkit PUBLIC comicpass_internal
                      OpenEXR::OpenEXR OpenImageIO::OpenImageIO GTest::gtest)
comicpass_warnings(comicpass_testkit TESTS)

# The unit tests, one folder per stage of src/.
add_executable(comicpass_tests
  params/test_params.cpp
  color/test_color.cpp
  exr/test_guards.cpp
  exr/test_part_header.cpp
  exr/test_zip.cpp
  exr/test_sample_unpack.cpp
  exr/test_zlib_libdeflate.cpp
  gbuffer/test_aov_mapping.cpp
  gbuffer/test_cryptomatte.cpp
  gbuffer/test_gbuffer_decoder.cpp
  gbuffer/test_pixel_memory.cpp
  util/test_parallel.cpp
  gbuffer/test_camera.cpp
  pipeline/test_plan.cpp
  pipeline/test_batch.cpp
  params/test_object_looks.cpp
  pipeline/test_object_looks.cpp
  denoise/test_light_denoise.cpp
  passes/test_outline_quality.cpp
  passes/test_outline.cpp
  passes/test_shade.cpp
  passes/test_strokes.cpp
  passes/test_dots.cpp
  passes/test_flat.cpp
  passes/test_pass.cpp
  passes/test_halftone.cpp
  strokes/test_chain.cpp
  output/test_vector_output.cpp
  output/test_display_writers.cpp
  output/test_frame_writer.cpp
  output/test_temp_files.cpp
  output/test_output_file.cpp
  end_to_end/test_external_files.cpp
  end_to_end/test_motion.cpp
  end_to_end/test_light_noise.cpp
  pipeline/test_memory.cpp
  pipeline/test_paper.cpp
)
target_link_libraries(comicpass_tests PRIVATE comicpass_testkit GTest::gtest_main)
comicpass_warnings(comicpass_tests TESTS)
target_compile_definitions(comicpass_tests PRIVATE
  COMICPASS_TESTDATA="${PROJECT_SOURCE_DIR}/testdata")
# The display-image module is built beside the tool, not the tests.
set(COMICPASS_TEST_ENV COMICPASS_MODULE_DIR=${PROJECT_BINARY_DIR})
add_dependencies(comicpass_tests comicpass_oiio comicpass_pdf)
gtest_discover_tests(comicpass_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "${COMICPASS_TEST_ENV}")

# Fixture files for the command-line tests: synthetic G-buffers in every
# renderer layout, and broken files.
add_executable(comicpass_make_fixtures testkit/make_fixtures.cpp)
target_link_libraries(comicpass_make_fixtures PRIVATE comicpass_testkit)
set(FIXTURES ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
add_test(NAME cli.make_fixtures
         COMMAND comicpass_make_fixtures ${FIXTURES}
                 ${PROJECT_SOURCE_DIR}/testdata/blender/shapes.exr)
set_tests_properties(cli.make_fixtures PROPERTIES FIXTURES_SETUP cli_files)

# cli_test(NAME EXIT_CODE STDERR_REGEX [NO_OUTPUT path] [ONE_COLOUR]
#          -- args...): ONE_COLOUR for an input whose right picture is one
# colour (a 1x1 frame, a constant test image), which check.sh would
# otherwise call blank.
set(CLI_CHECK ${CMAKE_CURRENT_SOURCE_DIR}/cli/check.sh)
function(cli_test name rc regex)
  cmake_parse_arguments(ARG "ONE_COLOUR" "NO_OUTPUT" "" ${ARGN})
  add_test(NAME cli.${name}
           COMMAND bash ${CLI_CHECK} ${rc} "${regex}" "${ARG_NO_OUTPUT}"
                   $<TARGET_FILE:comicpass> ${ARG_UNPARSED_ARGUMENTS})
  set_tests_properties(cli.${name} PROPERTIES FIXTURES_REQUIRED cli_files
                       WORKING_DIRECTORY ${FIXTURES})
  if(ARG_ONE_COLOUR)
    set_tests_properties(cli.${name} PROPERTIES
                         ENVIRONMENT "CLI_ONE_COLOUR=1")
  endif()
endfunction()

include(cli/cli_tests.cmake)
include(cli/nothing_lost.cmake)
include(cli/messages.cmake)

if(COMICPASS_FUZZ)
  add_subdirectory(fuzz)
endif()

# The same look at any resolution: Blender renders a proxy and a full frame
# of one scene (skipped without Blender), then the comparisons run on them.
set(RESOLUTION_FRAMES ${CMAKE_CURRENT_BINARY_DIR}/resolution_frames)
add_test(NAME blender.render_resolution_frames
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/render_resolution_frames.sh
                 ${RESOLUTION_FRAMES})
set_tests_properties(blender.render_resolution_frames PROPERTIES
                     FIXTURES_SETUP resolution_frames SKIP_RETURN_CODE 77
                     TIMEOUT 300)
add_executable(comicpass_resolution_tests end_to_end/test_resolution.cpp
               end_to_end/test_stroke_scale.cpp)
target_link_libraries(comicpass_resolution_tests PRIVATE comicpass_testkit
                      GTest::gtest_main)
target_compile_definitions(comicpass_resolution_tests PRIVATE
  COMICPASS_RESOLUTION_FRAMES="${RESOLUTION_FRAMES}"
  COMICPASS_TESTDATA="${PROJECT_SOURCE_DIR}/testdata")
gtest_discover_tests(comicpass_resolution_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES FIXTURES_REQUIRED resolution_frames
                                ENVIRONMENT "${COMICPASS_TEST_ENV}")

# The Blender add-on, in headless Blender (skipped without Blender). It
# renders in process where the Python module is built beside the
# executable (not in the sanitizer build), else with the executable;
# COMICPASS_IN_PROCESS tells the tests which to expect.
if(COMICPASS_PYTHON_BUILT AND NOT COMICPASS_SANITIZE)
  set(COMICPASS_ADDON_ENV "COMICPASS_IN_PROCESS=1")
else()
  set(COMICPASS_ADDON_ENV "COMICPASS_IN_PROCESS=0")
endif()
foreach(case setup set_up_ids animation missing_executable unsaved_still
        unsaved_still_executable bad_look settings_persist convert_frames
        vector_output)
  add_test(NAME blender.addon_${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/run.sh ${case}
                   $<TARGET_FILE:comicpass> ${COMICPASS_ADDON_ZIP})
  set_tests_properties(blender.addon_${case} PROPERTIES SKIP_RETURN_CODE 77
                       TIMEOUT 300 ENVIRONMENT "${COMICPASS_ADDON_ENV}")
endforeach()

# The add-on in a real window: Blender's full UI under Xvfb (skipped
# without Blender or Xvfb).
foreach(case panel_draws set_up_passes f12_result missing_executable)
  add_test(NAME blender.addon_ui_${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_ui.sh ${case}
                   $<TARGET_FILE:comicpass> ${COMICPASS_ADDON_ZIP})
  set_tests_properties(blender.addon_ui_${case} PROPERTIES
                       SKIP_RETURN_CODE 77 TIMEOUT 400
                       ENVIRONMENT "${COMICPASS_ADDON_ENV}")
endforeach()

# A real SLURM cluster on localhost (skipped where it cannot start: not
# root, SLURM or munge not installed). Once, in the plain build: what it
# tests is the scheduler's, and under the sanitizers its 1080p frames would
# take minutes.
if(NOT COMICPASS_SANITIZE)
  add_test(NAME farm.slurm_cluster
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/farm/slurm.sh
                   $<TARGET_FILE:comicpass> ${PROJECT_SOURCE_DIR})
  set_tests_properties(farm.slurm_cluster PROPERTIES SKIP_RETURN_CODE 77
                       TIMEOUT 300 PROCESSORS 2)
endif()

# The stages include only the stages below them.
add_test(NAME structure.layers
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layers.sh ${PROJECT_SOURCE_DIR}/src)
# At most five functions over 80 lines, each saying why.
add_test(NAME structure.function_sizes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/function_sizes.sh
                 ${PROJECT_SOURCE_DIR}/src)
set_tests_properties(structure.function_sizes PROPERTIES SKIP_RETURN_CODE 77)

# The Python module against the command line (pytest), with the build's
# package on the path. Not under the sanitizers: an uninstrumented python3
# cannot load an instrumented module (the sanitizer runtime must come
# first), and .ci/run's sanitizer build leaves the module out.
if(COMICPASS_PYTHON_BUILT AND NOT COMICPASS_SANITIZE)
  add_test(NAME python.module
           COMMAND ${COMICPASS_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.module PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;COMICPASS_BIN=$<TARGET_FILE:comicpass>;COMICPASS_TESTDATA=${PROJECT_SOURCE_DIR}/testdata")
endif()

# The installed package: a ten-line program built against it.
# It is built with this build's compiler and sanitizers, which a static
# libcomicpass needs at link time.
if(COMICPASS_SANITIZE)
  set(consumer_flags "-fsanitize=${COMICPASS_SANITIZE}")
endif()
add_test(NAME install.consumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR}/testdata/blender/shapes.exr
                 ${CMAKE_CXX_COMPILER} "${consumer_flags}")
set_tests_properties(install.consumer PROPERTIES TIMEOUT 300
                     ENVIRONMENT "PYTHON=${COMICPASS_PYTHON_EXECUTABLE}")
