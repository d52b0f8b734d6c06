#pragma once
// Swap elision: SWAP gates as relabellings of the qubits, paid for by nothing.
//
// Ops o_1 .. o_k followed by SWAP(a, b) equal SWAP(a, b) followed by the same ops with a and b
// exchanged in their qubits (SWAP o = o' SWAP). Moved to the start, a SWAP acts on the initial state, and
// a state that every qubit permutation leaves unchanged (|0...0>, what `qlasim run` starts from)
// absorbs it. So every uncontrolled, unconditioned SWAP of a circuit run from |0...0> can be
// dropped, the ops before it relabelled (measures, resets and conditioned gates included: their
// classical bits do not move), and the final state and every outcome are exactly those of the
// circuit as written. A QFT's closing reversal then costs no pass over the state at all.
#include <cstddef>

#include "circuit/circuit.hpp"

namespace qlasim {

// The circuit without its uncontrolled, unconditioned SWAPs (the same qubits, clbits and global
// phase; `removed`, if given, receives how many were dropped). Valid only for a circuit applied to
// a permutation-invariant state such as |0...0>: the result applied to that state equals the
// input's; its unitary is not the input's.
Circuit elide_swaps_from_zero(const Circuit& circuit, std::size_t* removed = nullptr);

}  // namespace qlasim
