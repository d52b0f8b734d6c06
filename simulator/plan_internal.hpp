#pragma once
// Internal to the plan's files (simulator/plan.hpp describes the steps):
//   plan_ops.cpp     step 1, 2, 2b and 4a: decoding gates into ops, one-qubit fusion, rank-one
//                    reflections, swap layers as permutations; the ops' qubit masks;
//   plan_stages.cpp  step 3 and 4: cache-blocked stages, swaps relabelled inside tiles, sequences;
//   plan_fusion.cpp  step 5: the cost model, dense blocks and diagonal (phase) runs;
//   plan.cpp         Plan itself and the execution of its steps.
#include <array>
#include <cstdint>
#include <vector>

#include "simulator/plan.hpp"

namespace qlasim::plan_detail {

using Kind = Op::Kind;
using M2 = std::array<Amp, 4>;

constexpr std::uint64_t bit(int q) noexcept { return std::uint64_t{1} << q; }
// Tiles of a non-low stage keep at least this many low qubits, so runs are 2^4 amplitudes (256 B).
constexpr int kMinLowQubits = 4;
// How far past the first unscheduled op a stage looks for ops that can join it.
constexpr std::size_t kWindow = 4096;

inline M2 mat_mul(const M2& a, const M2& b) {  // a * b
  return {a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3], a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3]};
}

// plan_ops.cpp
bool is_diagonal(const Op& op) noexcept;
// Every qubit the op reads or writes (targets, controls, diagonal qubits).
std::uint64_t qubit_mask(const Op& op) noexcept;
// Qubits that must be inside a tile for the op to run there.
std::uint64_t target_mask(const Op& op) noexcept;
// An uncontrolled one-qubit op as its qubit and 2x2 matrix.
bool as_one_qubit(const Op& op, int& q, M2& m);
std::vector<Op> find_reflections(const std::vector<Op>& ops, int n);
void apply_reflection(Amp* a, int n, const Op& op, const Parallel& par);
std::vector<Op> gather_permutations(const std::vector<Op>& ops, int n, int b);

// plan_stages.cpp
void localize(const Op& op, const std::vector<int>& S, const std::vector<int>& loc, const std::vector<int>& gmap,
              std::vector<Op>& out);
std::vector<Step> schedule(const std::vector<Op>& ops, int n, const std::vector<int>& levels, std::size_t level,
                           const std::vector<int>& gmap);
void relabel_swaps(std::vector<Step>& steps);
void merge_sequences(std::vector<Step>& steps, int max_rows);

// plan_fusion.cpp
void fuse_steps(std::vector<Step>& steps, int n, const PlanOptions& o);

// plan.cpp: one kernel call, skipped where gbase fails the op's global condition.
void apply_op(const Op& op, Amp* a, int n, std::uint64_t gbase, const Parallel& par);

}  // namespace qlasim::plan_detail
