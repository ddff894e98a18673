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

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
find_package(box2d REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(glm REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(Threads REQUIRED)

add_subdirectory(vision)
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(tools)

if(LFSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
