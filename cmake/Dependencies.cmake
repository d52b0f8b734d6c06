# Every dependency is a Debian package; a missing one stops configuration with the package name.
macro(qlasim_require package debian)
  find_package(${package} ${ARGN} QUIET)
  if(NOT ${package}_FOUND)
    message(FATAL_ERROR
      "qlasim: dependency ${package} not found. Install the Debian package '${debian}' "
      "(run tools/install-deps, or as root: apt-get install ${debian}).")
  endif()
endmacro()

qlasim_require(Eigen3 libeigen3-dev 3.3 NO_MODULE)
qlasim_require(OpenMP "g++ (libgomp)")
qlasim_require(CLI11 libcli11-dev CONFIG)
qlasim_require(nlohmann_json nlohmann-json3-dev 3.9 CONFIG)
if(QLASIM_BUILD_TESTS)
  qlasim_require(GTest libgtest-dev CONFIG)
endif()
if(QLASIM_BUILD_BENCH)
  qlasim_require(benchmark libbenchmark-dev CONFIG)
endif()
