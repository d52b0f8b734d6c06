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

# MPI (OpenMPI from Debian) for simulator/distributed/: on by default when FindMPI finds it.
find_package(MPI COMPONENTS CXX QUIET)
option(QLASIM_MPI "Build the distributed state vector over MPI (simulator/distributed/, docs/distributed.md)" ${MPI_CXX_FOUND})
if(QLASIM_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "qlasim: QLASIM_MPI is ON but MPI was not found. Install the Debian packages "
                      "'libopenmpi-dev openmpi-bin' (run tools/install-deps), or configure with -DQLASIM_MPI=OFF.")
endif()
