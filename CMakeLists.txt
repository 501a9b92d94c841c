cmake_minimum_required(VERSION 3.25)
project(comicpass VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Comic-book compositing filter for multi-layer EXR G-buffers")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# For the include check (.ci/includes) and editors.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
option(COMICPASS_BUILD_TESTS "Build the test suite" ON)
option(COMICPASS_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(COMICPASS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(COMICPASS_WERROR "Treat compiler warnings as errors" OFF)
option(COMICPASS_PYTHON
       "Build the Python module when Python 3 and pybind11 are found" ON)
set(COMICPASS_PYTHON_DIR lib/python3/dist-packages CACHE STRING
    "Where the Python package is installed, under the prefix")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(Sanitizers)
include(Warnings)

# The library, the OpenImageIO and cairo modules and the executable, stage by stage.
add_subdirectory(src)

include(CMakePackageConfigHelpers)
install(TARGETS comicpass_oiio comicpass_pdf
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/comicpass)
install(TARGETS comicpass RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS comicpass_lib EXPORT comicpassTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/comicpass DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES man/comicpass.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${COMICPASS_COMPLETION_DIR}/comicpass.bash
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME comicpass)
install(FILES ${COMICPASS_COMPLETION_DIR}/comicpass.zsh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/zsh/site-functions
        RENAME _comicpass)
set(COMICPASS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/comicpass)
install(EXPORT comicpassTargets NAMESPACE comicpass::
        DESTINATION ${COMICPASS_CMAKE_DIR})
configure_package_config_file(cmake/comicpassConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/comicpassConfig.cmake
  INSTALL_DESTINATION ${COMICPASS_CMAKE_DIR})
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/comicpassConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/comicpassConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/comicpassConfigVersion.cmake
        DESTINATION ${COMICPASS_CMAKE_DIR})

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
