#pragma once
// The standard gates as the OpenQASM readers read them: every name that qelib1.inc, stdgates.inc
// and the built-in U and CX define, with the circuit gates one call of it becomes. It is computed
// from the readers' own table (circuit/qasm/library.cpp), so code that takes gate names as
// programs write them (a noise model's "u3", docs/noise.md) folds them as the readers do.
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace qlasim::qasm {

struct StandardGate {
  std::string_view name;  // as a program calls it: "u3", "cphase", "rzz"
  int num_params = 0;
  int num_qubits = 0;
  bool in_qasm2 = false;  // qelib1.inc or a built-in gate of OpenQASM 2.0 (U, CX)
  bool in_qasm3 = false;  // stdgates.inc or the built-in U of OpenQASM 3
  // Gate::name() of each gate one call becomes, in order: {"u"} for u3, {"mcx"} for c3x,
  // {"cx", "rz", "cx"} for rzz. One name: the call is that gate; several: the reader expands it.
  std::vector<std::string> gates;
};

// Every standard gate, once per name, sorted by name ("U" and "u" are two). A name both versions
// define becomes the same gates in both (u2 and u3 differ only by a global phase, not a gate).
std::span<const StandardGate> standard_gates();
// The standard gate called `name`, or nullptr.
const StandardGate* find_standard_gate(std::string_view name);

}  // namespace qlasim::qasm
