#pragma once
// The QLA compiler backend: builds the circuits of one state's action register.
//
// A register has n = ceil(log2(actions)) qubits; action a's bit i sits on qubit i.
//   preparation:       H on every qubit
//   oracle(a):         X on each qubit where a has a 0 bit, a multi-controlled Z over the n qubits
//                      (CZ for n = 2, CCZ for n = 3), the same X again        (= I - 2|a><a|)
//   diffusion:         H^n X^n MCZ X^n H^n                                     (= 2|a0><a0| - I up to phase)
//   phase oracle(a,phi):   the same with a multi-controlled phase p(phi) in place of the MCZ
//   phase diffusion(vphi): the same with p(varphi)
// With OracleForm::NegatedControls the X conjugation of the oracle is replaced by controls on |0>.
#include <cstdint>

#include "circuit/circuit.hpp"

namespace qlasim::qla {

enum class OracleForm { ExplicitX, NegatedControls };

struct IterationSpec {
  int num_qubits = 2;          // register size n (1..kMaxRegisterQubits)
  std::uint64_t action = 0;    // marked action, < 2^n
  bool phase = false;          // phase-generalised iteration
  double phi = 0.0;            // oracle phase (phase = true)
  double varphi = 0.0;         // diffusion phase (phase = true)
  OracleForm form = OracleForm::ExplicitX;
};

inline constexpr int kMaxRegisterQubits = 16;

// Qubits needed for `actions` actions: ceil(log2(actions)), at least 1. Throws InvalidArgument for
// actions < 2 or more than 2^kMaxRegisterQubits.
int register_qubits(std::uint64_t actions);
// H on every qubit of an n-qubit register.
Circuit preparation(int num_qubits);
// Appends one Grover iteration (oracle then diffusion) to `out` on qubits 0..n-1.
void append_iteration(Circuit& out, const IterationSpec& spec);
// L iterations as a circuit on spec.num_qubits qubits (no preparation).
Circuit iterations(const IterationSpec& spec, int count);
// Preparation followed by L iterations: the register circuit of `qlasim compile`.
Circuit register_circuit(const IterationSpec& spec, int count);

}  // namespace qlasim::qla
