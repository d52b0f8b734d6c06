#pragma once
// Counting and scheduling facts about a circuit, computed without running it.
#include <cstddef>
#include <map>
#include <string>

#include "circuit/circuit.hpp"

namespace qlasim {

// Number of ops by Gate::name() ("h", "cx", "mcz", "measure", ...). Barriers are not counted.
std::map<std::string, std::size_t> count_ops(const Circuit& circuit);
// Unitary gates (measure, reset and barrier excluded).
std::size_t gate_count(const Circuit& circuit);
// Unitary gates acting on exactly two qubits (targets plus controls).
std::size_t two_qubit_count(const Circuit& circuit);
// Unitary gates acting on two or more qubits.
std::size_t multi_qubit_count(const Circuit& circuit);
// ASAP layering: every op (barriers excluded) starts one layer after the latest op on any of its
// qubits or classical bits; a barrier aligns its qubits to their latest layer. Depth = number of layers.
std::size_t depth(const Circuit& circuit);

}  // namespace qlasim
