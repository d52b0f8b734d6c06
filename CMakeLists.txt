cmake_minimum_required(VERSION 3.25)
project(qlasim VERSION 0.1.0 DESCRIPTION "Gate-level quantum circuit simulator with a QLA compiler backend" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QLASIM_NATIVE "Compile for the building machine (-march=native)" ON)
option(QLASIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QLASIM_BUILD_BENCH "Build the Google Benchmark binaries" ON)
# The environment variable of the same name seeds it on the first configure (.ci/run sets it, so
# that the README's tools/test builds with -Werror in CI unchanged).
if(DEFINED ENV{QLASIM_WARNINGS_AS_ERRORS} AND NOT DEFINED CACHE{QLASIM_WARNINGS_AS_ERRORS})
  set(QLASIM_WARNINGS_AS_ERRORS "$ENV{QLASIM_WARNINGS_AS_ERRORS}" CACHE BOOL "Treat compiler warnings as errors")
endif()
option(QLASIM_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
set(QLASIM_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(QLASIM_BUILD_PYTHON "Build the Python module qlasim (pybind11, NumPy; see docs/python.md)" ON)
option(QLASIM_BUILD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; see tools/fuzz)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The Python extension module links the static libraries, so they must be position independent.
if(QLASIM_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

include(cmake/Dependencies.cmake)

# Options shared by every qlasim target (no global flags: targets link this).
add_library(qlasim_options INTERFACE)
add_library(qlasim::options ALIAS qlasim_options)
target_compile_features(qlasim_options INTERFACE cxx_std_20)
# Warnings, optimisation and sanitizers are for qlasim's own build only ($<BUILD_INTERFACE>); an
# installed package passes on -march=native alone, since code built with and without it must not
# share Eigen objects (their alignment differs).
target_compile_options(qlasim_options INTERFACE
  $<BUILD_INTERFACE:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>
  $<BUILD_INTERFACE:$<$<CONFIG:Release>:-O3>>
  $<$<BOOL:${QLASIM_NATIVE}>:-march=native>
  $<BUILD_INTERFACE:$<$<BOOL:${QLASIM_WARNINGS_AS_ERRORS}>:-Werror>>)
# GCC 12 false positives, silenced: -Wuninitialized / -Wmaybe-uninitialized fire thousands of
# times inside GCC's own avx512*intrin.h (the self-initialised `__Y = __Y` of _mm512_undefined_*,
# inlined from Eigen's AVX-512 packets under -march=native), and -Wrestrict inside libstdc++'s
# char_traits.h for std::string code at -O3. None is in qlasim code, and their flood would hide real
# warnings. The clang-14 fuzz build keeps its own -Wuninitialized. See docs/hardening.md.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(qlasim_options INTERFACE $<BUILD_INTERFACE:-Wno-uninitialized -Wno-maybe-uninitialized -Wno-restrict>)
endif()
if(QLASIM_SANITIZE)
  target_compile_options(qlasim_options INTERFACE
    $<BUILD_INTERFACE:-fsanitize=${QLASIM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all>)
  target_link_options(qlasim_options INTERFACE $<BUILD_INTERFACE:-fsanitize=${QLASIM_SANITIZE}>)
endif()
target_include_directories(qlasim_options INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated> $<INSTALL_INTERFACE:include/qlasim>)
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/qlasim_version.hpp @ONLY)

add_subdirectory(circuit)
add_subdirectory(simulator)
if(QLASIM_MPI)
  add_subdirectory(simulator/distributed)
endif()
add_subdirectory(qla)
add_subdirectory(tools)
if(QLASIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/Install.cmake)

if(QLASIM_BUILD_FUZZ)
  include(cmake/Fuzzing.cmake)
endif()

if(QLASIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(QLASIM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
