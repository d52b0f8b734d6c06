#pragma once
// The full 2^n x 2^n unitary of a small circuit, for tests and checks (not for simulation).
#include <Eigen/Dense>

#include "circuit/circuit.hpp"

namespace qlasim {

inline constexpr int kMaxUnitaryCircuitQubits = 12;

// The matrix of one gate embedded in n qubits (controls included). Throws for non-unitary ops.
Eigen::MatrixXcd embed(const Gate& gate, int num_qubits);
// Product of every gate's embedding, times e^{i global_phase}. Barriers are ignored.
// Throws InvalidArgument if the circuit measures, resets or is conditioned, and ResourceLimit for
// more than kMaxUnitaryCircuitQubits qubits.
Eigen::MatrixXcd to_unitary(const Circuit& circuit);
// max |a - e^{i phi} b| minimised over a global phase phi (0 when a and b are equal up to phase).
double distance_up_to_phase(const Eigen::MatrixXcd& a, const Eigen::MatrixXcd& b);

}  // namespace qlasim
