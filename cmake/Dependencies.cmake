# comicpass's dependencies, all from Debian bookworm, with the fixes their
# Debian packages need.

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
# Previews are written directly: libpng and libjpeg-turbo.
find_package(PNG 1.6 REQUIRED)
find_package(JPEG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# PDF output (a module of its own): cairo's PDF surface.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo-pdf)

# The versions found, for the command-line tests' --version check.
set(COMICPASS_DEP_VERSIONS
    "OpenImageIO ${OpenImageIO_VERSION}"
    "OpenEXR ${OpenEXR_VERSION}"
    "OpenColorIO ${OpenColorIO_VERSION}")
