#pragma once
// The built-in gate libraries: qelib1.inc for OpenQASM 2.0 and stdgates.inc for OpenQASM 3.0
// (internal to circuit/qasm). Each gate is a small builder that emits qlasim's own gates, so a
// ccx or c4x stays one controlled operation instead of its textbook decomposition.
#include <span>
#include <string_view>
#include <vector>

#include "circuit/gate.hpp"

namespace qlasim::qasm::detail {

// Gates plus a global phase: what one gate call expands to.
struct Sequence {
  std::vector<Gate> gates;
  double phase = 0.0;
};

using Builder = void (*)(const std::vector<double>& params, const std::vector<Qubit>& qubits, Sequence& out);

struct LibraryGate {
  std::string_view name;
  int num_params;
  int num_qubits;
  Builder build;
};

// Modifiers on an expanded call (the 3.0 reader's). invert: inv @ (reverse order,
// each gate inverted, phase negated). add_controls: ctrl @ / negctrl @ (controls put in front of
// each gate's own; a global phase under control becomes a phase gate on the controls).
void invert(Sequence& seq);
void add_controls(Sequence& seq, const std::vector<Control>& controls);

// Gates that exist without any include: U and CX in 2.0; U and gphase-free U in 3.0 (gphase is
// a statement of its own).
std::span<const LibraryGate> builtin_gates(int version);
// qelib1.inc (version 2) or stdgates.inc (version 3).
std::span<const LibraryGate> standard_library(int version);

}  // namespace qlasim::qasm::detail
