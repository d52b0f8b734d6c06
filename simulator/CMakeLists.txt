add_library(qlasim_simulator
  parallel.cpp
  state_vector.cpp
  kernels.cpp
  kernels_sequence.cpp
  kernels_phase.cpp
  permutation.cpp
  measure.cpp
  executor.cpp
  plan.cpp
  plan_ops.cpp
  plan_stages.cpp
  plan_fusion.cpp
  product_state.cpp
  compiled.cpp
  program_runner.cpp
  run.cpp)
add_library(qlasim::simulator ALIAS qlasim_simulator)
target_link_libraries(qlasim_simulator PUBLIC qlasim::circuit qlasim::options OpenMP::OpenMP_CXX)
add_subdirectory(noise)
