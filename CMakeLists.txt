cmake_minimum_required(VERSION 3.25)
project(lfsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LFSIM_WERROR "Treat compiler warnings as errors (CI builds)" OFF)
option(LFSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LFSIM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(LFSIM_BUILD_BENCH "Build the lfsim_bench Google Benchmark executable" ON)
option(LFSIM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; docs/fuzzing.md)" OFF)

# Warnings and sanitizers are attached to our own targets only, never globally,
# so that third-party headers pulled in as SYSTEM stay quiet.
add_library(lfsim_options INTERFACE)
target_compile_options(lfsim_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
if(LFSIM_WERROR)
  target_compile_options(lfsim_options INTERFACE -Werror)
endif()
if(LFSIM_SANITIZE)
  target_compile_options(lfsim_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(lfsim_options INTERFACE -fsanitize=address,undefined)
endif()
# The libraries get the fuzzer's coverage instrumentation without its main(); only the
# targets of tests/fuzz link the fuzzer runtime (-fsanitize=fuzzer, there).
if(LFSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LFSIM_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++-15 (docs/fuzzing.md)")
  endif()
  if(LFSIM_SANITIZE)
    message(FATAL_ERROR "LFSIM_FUZZ=ON brings its own sanitizers: leave LFSIM_SANITIZE off")
  endif()
  # -O1 and line tables only: reports keep their file:line, the build takes half the time.
  target_compile_options(lfsim_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1 -gline-tables-only)
  target_link_options(lfsim_options INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
# The fiducial tags beside the colour identifier (docs/fiducials.md): OpenCV's contrib
# module aruco and libapriltag 3, both PRIVATE to lfsim::vision.
find_package(OpenCV REQUIRED COMPONENTS aruco)
if(NOT TARGET opencv_aruco)
  message(FATAL_ERROR "OpenCV's aruco module is missing (Debian: libopencv-contrib-dev)")
endif()
# Debian: libapriltag-dev, /usr/share/apriltag/cmake; image_u8_destroy is in apriltag-utils.
find_package(apriltag 3.1 REQUIRED CONFIG)
find_package(box2d REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(glm REQUIRED)
find_package(PkgConfig REQUIRED)
# The renderer's OpenGL back-ends (docs/rendering.md, "Back-ends"): EGL (Mesa's
# surfaceless platform, or a GPU's EGL device) and OSMesa (gone from Mesa 25.1). Each is
# built when found unless turned off; at least one is needed.
pkg_check_modules(EGL IMPORTED_TARGET egl)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
option(LFSIM_WITH_EGL "Build the EGL render back-end (default: ON when libEGL is found)" ${EGL_FOUND})
option(LFSIM_WITH_OSMESA "Build the OSMesa render back-end (default: ON when OSMesa is found)" ${OSMESA_FOUND})
if(LFSIM_WITH_EGL AND NOT EGL_FOUND)
  message(FATAL_ERROR "LFSIM_WITH_EGL is ON but pkg-config finds no egl (Debian: libegl-dev libegl-mesa0)")
endif()
if(LFSIM_WITH_OSMESA AND NOT OSMESA_FOUND)
  message(FATAL_ERROR "LFSIM_WITH_OSMESA is ON but pkg-config finds no osmesa (Debian: libosmesa6-dev)")
endif()
if(NOT LFSIM_WITH_EGL AND NOT LFSIM_WITH_OSMESA)
  message(FATAL_ERROR "no render back-end: turn on LFSIM_WITH_EGL or LFSIM_WITH_OSMESA (docs/rendering.md)")
endif()
# The GL headers the renderer compiles against (GL/glcorearb.h), whichever back-end.
find_path(LFSIM_GLCOREARB_DIR GL/glcorearb.h REQUIRED)
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(ZLIB REQUIRED)
find_package(JPEG REQUIRED)
find_package(Threads REQUIRED)

# The Python module (python/, docs/python.md): built when Python 3's headers and pybind11
# are found. Off under the sanitizers: an extension cannot bring the ASan runtime into an
# uninstrumented python3 (it would have to be preloaded), so the module is not offered there.
# Debian's interpreter by default: it is the one python3-numpy and python3-pytest install
# for; another python3 earlier on PATH (a pyenv or venv one) would build a module whose
# tests find no numpy. -DPython3_EXECUTABLE=... picks another.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG QUIET)
set(lfsim_python_default OFF)
if(Python3_FOUND AND pybind11_FOUND AND NOT LFSIM_SANITIZE AND NOT LFSIM_FUZZ)
  set(lfsim_python_default ON)
endif()
option(LFSIM_BUILD_PYTHON "Build the Python module lfsim (default: ON when pybind11 and Python 3 dev are found, OFF under LFSIM_SANITIZE)"
       ${lfsim_python_default})
if(LFSIM_BUILD_PYTHON AND NOT (Python3_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "LFSIM_BUILD_PYTHON is ON but Python 3 dev or pybind11 is missing (Debian: python3-dev pybind11-dev)")
endif()

# Fails the configure step when `target` reaches any of the given targets through its
# link interface, directly or not: the layering of docs/architecture.md, enforced.
function(lfsim_forbid_dependencies target)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue t)
    if(t IN_LIST seen OR NOT TARGET ${t})
      continue()
    endif()
    list(APPEND seen ${t})
    get_target_property(type ${t} TYPE)
    set(deps "")
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(deps ${t} LINK_LIBRARIES)
    endif()
    get_target_property(ideps ${t} INTERFACE_LINK_LIBRARIES)
    foreach(d IN LISTS deps ideps)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" d "${d}")
      if(d AND NOT d MATCHES "NOTFOUND$")
        if(TARGET ${d})
          get_target_property(aliased ${d} ALIASED_TARGET)
          if(aliased)
            set(d ${aliased})
          endif()
        endif()
        list(APPEND queue ${d})
      endif()
    endforeach()
  endwhile()
  foreach(forbidden ${ARGN})
    set(name ${forbidden})
    if(TARGET ${forbidden})
      get_target_property(aliased ${forbidden} ALIASED_TARGET)
      if(aliased)
        set(name ${aliased})
      endif()
    endif()
    if(name IN_LIST seen)
      message(FATAL_ERROR "${target} must not depend on ${forbidden} (docs/architecture.md)")
    endif()
  endforeach()
endfunction()

add_subdirectory(control/io)  # crash-safe file output
add_subdirectory(vision)
add_subdirectory(control)  # core, control and harness
add_subdirectory(sim)      # sim and dataset
if(LFSIM_BUILD_TESTS OR LFSIM_BUILD_BENCH)
  add_subdirectory(tests/support)  # lfsim_test_support, shared by the tests and lfsim_bench
endif()
add_subdirectory(tools)

# What runs on a robot never needs the simulator.
lfsim_forbid_dependencies(lfsim_control lfsim_sim lfsim_harness lfsim_dataset box2d::box2d yaml-cpp
                          PkgConfig::OSMESA PkgConfig::EGL)
lfsim_forbid_dependencies(lfsim_vision lfsim_control lfsim_sim lfsim_harness lfsim_dataset
                          box2d::box2d yaml-cpp PkgConfig::OSMESA PkgConfig::EGL)
if(TARGET lfsim_test_support)
  # tests/deploy links it: it must not bring the simulator with it.
  lfsim_forbid_dependencies(lfsim_test_support lfsim_sim lfsim_harness lfsim_dataset box2d::box2d
                            yaml-cpp PkgConfig::OSMESA PkgConfig::EGL)
endif()

if(LFSIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(LFSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# After enable_testing(): python/ registers its pytest suite with ctest.
if(LFSIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
