add_library(qlasim_circuit
  gate.cpp
  circuit.cpp
  stats.cpp
  unitary.cpp
  passes/decompose.cpp)
add_library(qlasim::circuit ALIAS qlasim_circuit)
target_link_libraries(qlasim_circuit PUBLIC qlasim::options Eigen3::Eigen)
