#pragma once
// What the two OpenQASM readers (the 2.0 Parser of parser2*.cpp; the 3.0 syntax pass, parser3.cpp,
// and semantic pass, semantics*.cpp) share, internal to circuit/qasm.
#include <cstddef>
#include <utility>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/gate.hpp"

namespace qlasim::qasm::detail {

// Thrown inside a reader for one error; caught where the reader records it and goes on, never
// thrown out of the reader.
struct Failure {
  ParseError error;
};

// The circuit of a reader's collected operations and global phase: each operation appended in
// turn; one the circuit refuses (InvalidArgument) becomes the error error_at(i, message) in
// `errors` instead, until `errors` holds max_errors.
template <class ErrorAt>
Circuit assemble(int num_qubits, int num_clbits, std::vector<Gate>& ops, double phase, std::size_t max_errors,
                 std::vector<ParseError>& errors, ErrorAt error_at) {
  Circuit c(num_qubits, num_clbits);
  c.reserve(ops.size());
  for (std::size_t i = 0; i < ops.size(); ++i) {
    try {
      c.append(std::move(ops[i]));
    } catch (const InvalidArgument& e) {
      errors.push_back(error_at(i, e.what()));
      if (errors.size() >= max_errors) break;
    }
  }
  c.add_global_phase(reduce_angle(phase));
  return c;
}

}  // namespace qlasim::qasm::detail
