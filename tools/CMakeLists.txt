add_executable(qlasim
  qlasim.cpp
  cmd_info.cpp
  cmd_qasm.cpp
  cmd_compile.cpp
  cmd_qla.cpp
  cmd_noise.cpp
  mpi_hooks.cpp)
target_link_libraries(qlasim PRIVATE qlasim::circuit qlasim::simulator qlasim::noise CLI11::CLI11 nlohmann_json::nlohmann_json)
# Under mpirun (docs/distributed.md): the MPI entry of run and learn.
if(QLASIM_MPI)
  target_sources(qlasim PRIVATE cmd_run_mpi.cpp cmd_learn_mpi.cpp)
  target_link_libraries(qlasim PRIVATE qlasim::distributed)
  target_compile_definitions(qlasim PRIVATE QLASIM_WITH_MPI)
endif()
if(TARGET qlasim::qla)
  target_link_libraries(qlasim PRIVATE qlasim::qla)
endif()
if(QLASIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
