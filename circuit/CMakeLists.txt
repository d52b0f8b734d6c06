add_library(qlasim_circuit
  gate.cpp
  circuit.cpp
  stats.cpp
  unitary.cpp
  passes/decompose.cpp
  qasm/lexer.cpp
  qasm/library.cpp
  qasm/parser.cpp
  qasm/printer.cpp)
add_library(qlasim::circuit ALIAS qlasim_circuit)
target_link_libraries(qlasim_circuit PUBLIC qlasim::options Eigen3::Eigen)
# The OpenQASM writers call the decompose pass for gates qelib1.inc / stdgates.inc cannot express.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/passes/decompose.cpp)
  set_source_files_properties(qasm/printer.cpp PROPERTIES COMPILE_DEFINITIONS QLASIM_HAVE_DECOMPOSE)
endif()
