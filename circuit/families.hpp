#pragma once
// Standard circuit families, built in one place for the tests, the benchmarks and users of the
// library (the CLI benchmark, tools/bench/cli, writes the same circuits as OpenQASM).
#include <cstdint>

#include "circuit/circuit.hpp"

namespace qlasim::families {

// The quantum Fourier transform on n qubits, |j> -> 2^(-n/2) sum_k e^(2 pi i j k / 2^n) |k>: H
// and controlled phases from the top qubit down, then the swaps that reverse the qubit order
// (n(n+1)/2 + floor(n/2) gates). Throws InvalidArgument if n < 1.
Circuit qft(int n);

// `layers` layers of rx on every qubit (angle 0.1 + 0.37 q + 0.11 l on qubit q of layer l), each
// followed by cz on alternate neighbour pairs (even pairs on even layers, odd pairs on odd ones).
// Throws InvalidArgument if n < 1 or layers < 0.
Circuit brickwork(int n, int layers);

// Grover's search for the basis state `marked` on n qubits, as the QLA compiler emits its
// iterations: with `prepare`, H on every qubit first; then `iterations` times the oracle (X on the
// 0 bits of `marked`, MCZ on all n qubits, the same X) and the diffusion (H^n X^n MCZ X^n H^n).
// Throws InvalidArgument if n < 2, if `marked` has a bit at or above n, or if iterations < 0.
Circuit grover(int n, std::uint64_t marked, int iterations, bool prepare = true);

}  // namespace qlasim::families
