add_library(qlasim_circuit
  gate.cpp
  circuit.cpp
  families.cpp
  stats.cpp
  unitary.cpp
  io.cpp
  passes/decompose.cpp
  passes/swaps.cpp
  qasm/ast_printer.cpp
  qasm/lexer.cpp
  qasm/library.cpp
  qasm/parser2.cpp
  qasm/parser2_expressions.cpp
  qasm/parser2_gates.cpp
  qasm/parser2_program.cpp
  qasm/parser2_statements.cpp
  qasm/parser3.cpp
  qasm/printer.cpp
  qasm/program.cpp
  qasm/semantics.cpp
  qasm/semantics_declarations.cpp
  qasm/semantics_gates.cpp
  qasm/semantics_names.cpp
  qasm/semantics_values.cpp)
add_library(qlasim::circuit ALIAS qlasim_circuit)
target_link_libraries(qlasim_circuit PUBLIC qlasim::options Eigen3::Eigen)
