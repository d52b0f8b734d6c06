#pragma once
// Decomposition of a circuit into a gate basis, as a pass over circuits (no simulation).
// Every result equals the input's unitary (tests check it against to_unitary), up to the global
// phase recorded in the output Circuit's global_phase().
#include <cstddef>
#include <string>
#include <string_view>

#include "circuit/circuit.hpp"

namespace qlasim {

enum class Basis {
  Native,     // unchanged: the gates as built (mcx, mcz, mcp, swap, unitary ... stay whole)
  CxU,        // cx plus one-qubit u (u3); measure, reset, barrier pass through
  CliffordT,  // h, s, sdg, t, tdg, x, cx (plus z, y where convenient); throws InvalidArgument for
              // a gate that is not exactly representable (e.g. rz(0.3)); may add ancilla qubits
};

std::string_view basis_name(Basis basis) noexcept;        // "native", "cx-u", "clifford-t"
Basis basis_from_name(std::string_view name);             // throws InvalidArgument naming the allowed values

struct DecomposeResult {
  Circuit circuit;         // the decomposed circuit (may have more qubits: ancillas come last, start and end in |0>)
  int ancillas = 0;        // number of ancilla qubits added
  std::string method;      // one line saying how multi-controlled gates were decomposed
};

// Bound on the ops of a decomposed circuit (ResourceLimit past it): a multi-controlled gate over m
// qubits costs about 2^m ops in cx-u.
inline constexpr std::size_t kMaxDecomposedOps = std::size_t{1} << 22;

DecomposeResult decompose(const Circuit& circuit, Basis basis);

}  // namespace qlasim
