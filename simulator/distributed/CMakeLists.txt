# qlasim::distributed: the state vector split over MPI ranks (docs/distributed.md). Built only with
# QLASIM_MPI; nothing below it (circuit, simulator, simulator/noise) and nothing in qla knows MPI.
add_library(qlasim_distributed
  comm.cpp
  distributed_state.cpp
  distributed_run.cpp
  distributed_program.cpp
  noisy_run.cpp)
add_library(qlasim::distributed ALIAS qlasim_distributed)
target_link_libraries(qlasim_distributed PUBLIC qlasim::simulator qlasim::noise qlasim::options PRIVATE MPI::MPI_CXX)
