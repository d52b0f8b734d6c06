#pragma once
// Plan: a unitary circuit prepared once for fast execution on big registers.
//
// Building a plan
//  1. decodes every gate into a kernel operation (matrix, diagonal, X, basis phase, swap, dense);
//  2. fuses (PlanOptions::fuse) each run of uncontrolled one-qubit gates on one qubit into a single
//     2x2 operation, the circuit's global phase included;
//  2b. (fuse, reflections) rewrites a product of one-qubit gates, a phase on one basis state and
//     one-qubit gates as a rank-one reflection (PlanOptions::reflections): two passes, not
//     two layers of one-qubit gates;
//  3. (fuse) merges consecutive one-qubit operations, uncontrolled or with one control (cx, cz,
//     cp, ...), on qubits 0, 1 and at most PlanOptions::sequence_rows others into one pass that
//     keeps the touched amplitudes in registers (kernels::apply_sequence);
//  4. groups (PlanOptions::block) operations into cache-blocked stages. A stage has a set S of at
//     most b qubits, grown greedily from the next operations' targets (so gates on high qubits run
//     in cache too: the tile gathers them, which is a qubit remapping undone by the scatter); the state splits into tiles of 2^|S| amplitudes (the bits outside S fixed);
//     each tile is copied into a buffer (or used in place when S is the low qubits 0..b-1), all the
//     stage's operations are applied to it while it sits in cache, and it is written back. An
//     operation joins a stage when its non-diagonal targets lie in S; its controls and diagonal
//     qubits may lie anywhere (outside S they become a per-tile condition). Operations may move
//     past others they commute with (disjoint qubits, or both diagonal), never otherwise. Inside a
//     tile the same grouping repeats with smaller tiles (PlanOptions::inner_block_qubits, L1).
//  4a. (fuse, block) a run of uncontrolled swaps whose product is its own inverse and moves more
//     qubits than a stage holds (the QFT's final reversal) becomes one permutation pass
//     (kernels::permute_qubits) instead of several stages;
//  5. inside each stage (or on the whole state when it is not tiled) fuses neighbouring gates into
//     dense k-qubit blocks and runs of diagonal gates into one-pass phase runs, each when a cost
//     model (per amplitude: arithmetic plus a pass over the tile) says it pays
//     (PlanOptions::max_fused_qubits, diagonal_runs).
// The result is the same unitary as gate-by-gate execution up to rounding (tests check 1e-12).
#include <cstdint>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/parallel.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

struct PlanOptions {
  bool fuse = true;
  bool block = true;
  // Qubits per tile: 2^15 amplitudes = 512 KiB, half the 1 MiB L2 of this machine.
  int block_qubits = 15;
  // Qubits per inner tile (a second level of tiling inside each tile, e.g. 11 = 32 KiB for the
  // 48 KiB L1); 0 = one level only. Measured on this machine one level was faster (Grover n=24:
  // 14.9 sweeps with 15/0, 20.2 with 15/11), so it is off by default.
  int inner_block_qubits = 0;
  // Step 3 above (only with fuse), with at most this many qubits >= 2 per sequence
  // (1..kernels::kMaxSequenceRows), at most three of them >= 8 (see merge_sequences).
  bool sequences = true;
  int sequence_rows = 4;
  // Dense fusion (with fuse): inside every stage (or the whole state when it is not tiled),
  // neighbouring gates are grown greedily into blocks on at most k qubits (a gate's controls count
  // as block qubits); a block becomes one dense 2^k x 2^k operation when the cost model says the
  // dense kernel is cheaper than its gates one by one. max_fused_qubits = 0 lets the cost model
  // pick k in 2..kernels::kMaxRegisterDense for each stage; 1..5 fixes it (1 = no dense fusion).
  int max_fused_qubits = 0;
  // Runs of diagonal operations (cz, cp, rz, t, mcz, ... and what blocking turned into phases),
  // also moved past non-diagonal gates on other qubits, are applied as one pass
  // (kernels::apply_phase_terms) when the cost model says so.
  bool diagonal_runs = true;
  // (with fuse) One-qubit gates A on most qubits, a phase e^{i phi} on one basis state |b> of all
  // the qubits, then one-qubit gates B on most qubits, B A the identity on most (Grover's diffusion
  // H^n X^n MCZ X^n H^n, and its oracle between two H layers) run as C R: R = I + (e^{i phi} - 1)|u><u| with the product
  // state u = A^dagger |b>, one reduction and one update pass (kernel apply_reflection in plan_ops.cpp),
  // then the one-qubit gates C = B A where they are not the identity. From kMinReflectQubits qubits.
  bool reflections = true;
};
inline constexpr int kMinReflectQubits = 10;

namespace plan_detail {

// One kernel call. Qubits are positions in the array the op runs on; gmask/gvals is a condition on
// the global basis index bits that lie outside that array (the op is skipped where it fails).
struct Op {
  enum class Kind : std::uint8_t { Matrix1, Diagonal1, X, Phase, Swap, Dense, Sequence, DiagRun, Reflect, Permute };
  Kind kind = Kind::Matrix1;
  int t0 = 0, t1 = 0;
  std::uint64_t cmask = 0, cvals = 0;  // controls (Phase: the basis-state mask and values)
  std::uint64_t gmask = 0, gvals = 0;
  Amp m[4] = {};                       // Matrix1: row-major 2x2; Diagonal1: m[0], m[1]; Phase: m[0]
  std::vector<int> targets;            // Dense: targets; Sequence: the qubit of each one-qubit gate;
                                       // DiagRun: empty, or the qubit of the 2x2 m applied first;
                                       // Reflect: every qubit 0..n-1; Permute: the image of each qubit 0..n-1
  std::vector<Amp> matrix;             // Dense: row-major; Sequence: four entries per gate; DiagRun: factors;
                                       // Reflect: u_q[0], u_q[1] of each qubit q (m[0] = e^{i phi} - 1)
  std::vector<std::uint64_t> terms;    // DiagRun: mask, values, gmask, gvals of each factor;
                                       // Sequence: empty, or the control mask and values of each gate
};

struct Step {
  Op op;                                    // when qubits is empty
  std::vector<int> qubits;                  // a tiled stage: the sorted positions of S in the parent array
  std::vector<Step> inner;                  // the stage's steps, on tile-local positions 0..|S|-1
  int low = 0;                              // S starts with positions 0..low-1 (copied as runs of 2^low)
  std::vector<std::uint64_t> run_offsets;   // parent offset of each run of a tile
  std::vector<std::uint64_t> outer_bits;    // parent bit of each position outside S
  std::vector<std::uint64_t> outer_global;  // the global basis bit of each position outside S
  std::vector<std::uint64_t> scatter_offsets;  // when swaps were relabelled: where each run is written back
};

// The circuit's gates as kernel ops on n qubits (global phase included as ops), with runs of
// one-qubit gates fused when `fuse`. Throws InvalidArgument for non-unitary circuits.
std::vector<Op> decode_circuit(const Circuit& circuit, int num_qubits, bool fuse);

}  // namespace plan_detail

class Plan {
 public:
  // Throws InvalidArgument if the circuit measures, resets or is conditioned, or if num_qubits is
  // below the circuit's qubit count.
  Plan(const Circuit& circuit, int num_qubits, PlanOptions options = {});

  int num_qubits() const noexcept { return num_qubits_; }
  // Top-level steps: each is one pass over the state (a tiled stage or a single kernel).
  std::size_t num_passes() const noexcept { return steps_.size(); }
  // Kernel operations after fusion.
  std::size_t num_ops() const noexcept { return num_ops_; }
  // One line per top-level step, for diagnostics.
  std::string describe() const;

  // Applies the circuit. Throws InvalidArgument if the state has a different qubit count.
  void run(StateVector& state, const Parallel& parallel = {}) const;
  // The same on 2^num_qubits() amplitudes at `amps` (a caller-owned register, e.g. a slot of a
  // bank of registers); unchecked.
  void run(Amp* amps, const Parallel& parallel = {}) const;

 private:
  int num_qubits_;
  std::size_t num_ops_ = 0;
  std::vector<plan_detail::Step> steps_;
};

}  // namespace qlasim
