#pragma once
// State-vector kernels: free functions over an amplitude array of 2^n entries.
//
// Every kernel builds the indices it touches by inserting zero bits at the sorted positions of
// its target and control qubits into a loop counter, then OR-ing in the control values: a gate
// with k targets and c controls visits 2^(n-c) amplitudes in 2^(n-k-c) groups and never scans
// indices to test bits.
//
// Preconditions (checked by Circuit::append, not here): qubits are distinct and < n, control
// qubits are disjoint from targets, matrices have the right size.
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

#if defined(__BMI2__)
#include <immintrin.h>
#endif

#include "circuit/gate.hpp"
#include "simulator/parallel.hpp"

namespace qlasim::kernels {

using Amp = std::complex<double>;

// Control qubits as bit masks: the gate acts where (index & mask) == values.
struct ControlSet {
  std::uint64_t mask = 0;
  std::uint64_t values = 0;
  static ControlSet from(const std::vector<Control>& controls) noexcept;
};

// Sorted bit positions with a fast "insert a zero bit at each position" map.
struct BitPositions {
  int count = 0;
  std::uint64_t mask = 0;
  int pos[64] = {};
  static BitPositions from_mask(std::uint64_t mask) noexcept;
  std::uint64_t insert_zeros(std::uint64_t i) const noexcept {
#if defined(__BMI2__)
    if (count) return _pdep_u64(i, ~mask);
#endif
    for (int j = 0; j < count; ++j) {
      const std::uint64_t low = (std::uint64_t{1} << pos[j]) - 1;
      i = (i & low) | ((i & ~low) << 1);
    }
    return i;
  }
};

// General 2x2 matrix m = {m00, m01, m10, m11} on `target`.
void apply_1q(Amp* a, int n, int target, const Amp m[4], ControlSet controls, const Parallel& par);
// Diagonal diag(d0, d1) on `target`; with d0 == 1 only the |1> half is touched.
void apply_diagonal(Amp* a, int n, int target, Amp d0, Amp d1, ControlSet controls, const Parallel& par);
// Multiplies by `phase` every amplitude whose bits under `mask` equal `values`: the phase of one
// basis state of the masked qubits. A multi-controlled Z or P over all n qubits touches exactly
// one amplitude (the Grover oracle).
void apply_basis_phase(Amp* a, int n, std::uint64_t mask, std::uint64_t values, Amp phase, const Parallel& par);
// X on `target`: swaps pairs, no arithmetic.
void apply_x(Amp* a, int n, int target, ControlSet controls, const Parallel& par);
// SWAP of q0 and q1: exchanges |..0..1..> and |..1..0..>, no arithmetic.
void apply_swap(Amp* a, int n, int q0, int q1, ControlSet controls, const Parallel& par);
// A permutation of the qubits that is its own inverse (disjoint swaps: a swap layer, the QFT's
// final reversal), in one pass over the state (simulator/permutation.cpp): the amplitude at index x
// moves to the index whose bit image[q] is bit q of x. Throws InvalidArgument unless image has n
// entries in 0..n-1 with image[image[q]] == q.
void permute_qubits(Amp* a, int n, std::span<const int> image, const Parallel& par);
// permute_qubits' check of its image alone: throws InvalidArgument naming the first qubit at fault.
void check_involution(int n, std::span<const int> image);
// Dense 2^k x 2^k matrix (row-major) on targets (targets[0] = least significant bit of the matrix
// index), k = targets.size() <= 10.
void apply_dense(Amp* a, int n, std::span<const int> targets, const Amp* matrix, ControlSet controls,
                 const Parallel& par);
// Targets the register-resident dense kernel (AVX-512, any targets, the group's amplitudes kept in
// registers) handles; larger matrices run on the generic loop.
inline constexpr int kMaxRegisterDense = 5;
// A phase on the basis states of some qubits: amplitudes with (index & mask) == values are
// multiplied by factor.
struct PhaseTerm {
  std::uint64_t mask = 0;
  std::uint64_t values = 0;
  Amp factor = 1.0;
};
// Every term of a run of diagonal gates in one pass over the state: each amplitude is multiplied
// by the product of the factors of the terms it satisfies. The low kPhaseBlockBits index bits are
// handled by tables built per block of 256 amplitudes, so the cost per amplitude hardly depends on
// the number of terms (a QFT's controlled phases, CZ layers, ...). With pre_target >= 0, the
// uncontrolled 2x2 matrix `pre` (row-major) is first applied on that qubit in the same pass.
// A term on both low and high bits (a pattern) makes the block's table depend on those high bits;
// kPhaseTables tables are cached per pass (on arrays of up to 16 qubits the blocks are visited
// with those bits varying slowest), so a run whose tables take more forms than that rebuilds them
// block after block (several times the pass's own cost; plans keep runs below it). A term whose
// only low bit is pre_target (< kPhaseBlockBits) is no pattern: it scales the row of the 2x2 that
// writes bit pre_target = 0 or 1, per block.
inline constexpr int kPhaseBlockBits = 8;
inline constexpr int kPhaseTables = 4;
void apply_phase_terms(Amp* a, int n, std::span<const PhaseTerm> terms, const Parallel& par, int pre_target = -1,
                       const Amp* pre = nullptr);
// Most distinct qubits >= 2 one sequence pass handles (2^4 vectors of amplitudes in registers).
inline constexpr int kMaxSequenceRows = 4;
// The one-qubit gates matrices[4i .. 4i+3] on qubits[i], in order, in one pass over the state when
// their targets and controls involve at most kMaxSequenceRows qubits >= 2 (any number on qubits 0
// and 1) and no gate has more than one control; otherwise one pass per gate. controls is empty
// (every gate uncontrolled) or holds, per gate, the mask and values of its controls (0, 0: none).
// A gate whose control values are kSequenceSwap is SWAP(qubits[i], the one qubit of its mask)
// (its matrix is ignored); between two qubits >= 2 it costs nothing (the rows are relabelled).
// Used by fused plans. Throws InvalidArgument if controls has another size, or a SWAP's mask does
// not name one qubit other than qubits[i].
inline constexpr std::uint64_t kSequenceSwap = ~std::uint64_t{0};
void apply_sequence(Amp* a, int n, std::span<const int> qubits, const Amp* matrices, const Parallel& par,
                    std::span<const std::uint64_t> controls = {});
// Multiplies every amplitude by `factor` (global phase).
void scale(Amp* a, int n, Amp factor, const Parallel& par);

// The vector instruction set the kernels were built with: "avx512" or "scalar". Parallel::simd =
// false selects the scalar path at run time even when vector kernels are built in.
const char* simd_name() noexcept;
bool simd_compiled() noexcept;

// Calls body(start, length) for the indices insert_zeros(i) | values, i in [0, 2^(n - popcount
// mask)), grouped into runs of consecutive indices; chunks handed to different threads start on
// multiples of min(run length, 4096) and of 8.
template <class Body>
inline void for_runs(int n, std::uint64_t mask, std::uint64_t values, const Parallel& par, Body&& body) {
  const BitPositions fixed = BitPositions::from_mask(mask);
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  const int low = fixed.count ? fixed.pos[0] : 63;
  const std::uint64_t run = low >= n - fixed.count ? count : (std::uint64_t{1} << low);
  // Chunks start on run boundaries (up to 4096 indices), so kernels may walk whole pair blocks.
  const std::uint64_t align = run < 8 ? 8 : (run > 4096 ? 4096 : run);
  for_each_chunk_aligned(count, align, par, [&](std::uint64_t begin, std::uint64_t end) {
    std::uint64_t i = begin;
    while (i < end) {
      std::uint64_t len = run - (i & (run - 1));
      if (len > end - i) len = end - i;
      body(fixed.insert_zeros(i) | values, len);
      i += len;
    }
  });
}

}  // namespace qlasim::kernels
