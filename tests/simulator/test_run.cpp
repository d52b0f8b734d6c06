// run_circuit and SegmentedCircuit (simulator/run.hpp): planned segments against gate-by-gate
// segments on random dynamic circuits, deferral of measurements, certain outcomes, branching
// against shot-by-shot runs (chi-square at 0.1%, fixed seeds), the memory budget's fallback.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "circuit/circuit.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/executor.hpp"
#include "simulator/run.hpp"

using namespace qlasim;
using qlasim::test_support::both_paths;
using qlasim::test_support::kTol;

namespace {

Gate conditioned(Gate g, int first, int size, std::uint64_t value) {
  g.condition = Condition{first, size, value};
  return g;
}

// A random circuit with measures, resets and conditioned gates among unitary gates of every kind.
Circuit random_dynamic_circuit(int n, int m, std::size_t count, ref::RefRng& rng) {
  Circuit c(n, m);
  for (std::size_t i = 0; i < count; ++i) {
    const int r = ref::random_int(rng, 0, 19);
    const Qubit q = ref::random_int(rng, 0, n - 1);
    if (r == 0) {
      c.append(gates::measure(q, ref::random_int(rng, 0, m - 1)));
    } else if (r == 1) {
      c.append(gates::reset(q));
    } else if (r == 2) {
      const int first = ref::random_int(rng, 0, m - 1);
      const int size = ref::random_int(rng, 1, m - first);
      c.append(conditioned(ref::random_gate(n, rng, 2), first, size,
                           static_cast<std::uint64_t>(ref::random_int(rng, 0, (1 << size) - 1))));
    } else {
      c.append(ref::random_gate(n, rng, 3));
    }
  }
  c.add_global_phase(0.3);
  return c;
}

std::map<std::string, std::uint64_t> counts_of(const Circuit& c, std::uint64_t shots, std::uint64_t seed,
                                               const ExecutionOptions& o, ExecutionStats* stats = nullptr) {
  Rng rng(seed);
  CircuitRun r = run_circuit(c, shots, rng, {}, o);
  std::uint64_t total = 0;
  for (const auto& [k, v] : r.counts) total += v;
  EXPECT_EQ(total, shots);
  if (stats) *stats = r.execution;
  return r.counts;
}

ExecutionOptions shot_by_shot_options() {
  ExecutionOptions o;
  o.branch = false;
  o.defer_measurements = false;
  o.fusion = false;
  return o;
}

// The independent reference: Executor::run of the whole circuit once per shot (measure.cpp's
// measure and reset, gate by gate), keyed by the classical bits.
std::map<std::string, std::uint64_t> executor_counts(const Circuit& c, std::uint64_t shots, std::uint64_t seed) {
  Rng rng(seed);
  std::map<std::string, std::uint64_t> counts;
  std::vector<std::uint8_t> bits;
  for (std::uint64_t s = 0; s < shots; ++s) {
    StateVector st(c.num_qubits());
    Executor().run(c, st, rng, bits);
    ++counts[clbit_string(bits)];
  }
  return counts;
}

// Two-sample chi-square homogeneity test of equal-size samples at the 0.1% level; categories with
// fewer than 10 counts in both samples together are pooled. The critical value is Wilson and
// Hilferty's approximation of the chi-square quantile (z = 3.0902 for 0.1%).
void expect_same_distribution(const std::map<std::string, std::uint64_t>& a,
                              const std::map<std::string, std::uint64_t>& b, const std::string& what) {
  std::map<std::string, std::pair<double, double>> both;
  for (const auto& [k, v] : a) both[k].first += static_cast<double>(v);
  for (const auto& [k, v] : b) both[k].second += static_cast<double>(v);
  std::vector<std::pair<double, double>> bins;
  std::pair<double, double> pooled{0, 0};
  for (const auto& [k, v] : both) {
    if (v.first + v.second < 10) {
      pooled.first += v.first;
      pooled.second += v.second;
    } else {
      bins.push_back(v);
    }
  }
  if (pooled.first + pooled.second > 0) bins.push_back(pooled);
  ASSERT_GE(bins.size(), 2u) << what;
  double chi2 = 0;
  for (const auto& [x, y] : bins) chi2 += (x - y) * (x - y) / (x + y);
  const double df = static_cast<double>(bins.size() - 1);
  const double z = 3.0902, h = 2.0 / (9.0 * df);
  const double critical = df * std::pow(1.0 - h + z * std::sqrt(h), 3.0);
  EXPECT_LT(chi2, critical) << what << ": chi2 " << chi2 << " with " << df << " degrees of freedom";
}

Circuit teleportation(double theta, double phi) {
  Circuit c(3, 3);
  c.append(gates::ry(theta, 0)).append(gates::rz(phi, 0));
  c.append(gates::h(1)).append(gates::cx(1, 2));
  c.append(gates::cx(0, 1)).append(gates::h(0));
  c.append(gates::measure(0, 0)).append(gates::measure(1, 1));
  c.append(conditioned(gates::x(2), 1, 1, 1)).append(conditioned(gates::z(2), 0, 1, 1));
  c.append(gates::ry(-theta, 2)).append(gates::rx(0.4, 2));  // not quite the inverse: c[2] is random
  c.append(gates::measure(2, 2));
  return c;
}

// Up to three attempts; an attempt runs only while every earlier one failed (bits 0..r-1 all 0).
Circuit repeat_until_success() {
  Circuit c(2, 4);
  for (int r = 0; r < 3; ++r) {
    const auto when = [&](Gate g) { return r == 0 ? g : conditioned(std::move(g), 0, r, 0); };
    c.append(when(gates::reset(1)));
    c.append(when(gates::ry(0.9, 1)));
    c.append(when(gates::cx(1, 0)));
    c.append(when(gates::rx(0.7, 0)));
    c.append(when(gates::measure(1, r)));
  }
  c.append(gates::measure(0, 3));
  return c;
}

// Measure, flip back to |0> when 1 was read, then use the qubits again.
Circuit active_reset() {
  Circuit c(2, 4);
  c.append(gates::h(0)).append(gates::ry(1.1, 1)).append(gates::cx(0, 1));
  c.append(gates::measure(0, 0)).append(gates::measure(1, 1));
  c.append(conditioned(gates::x(0), 0, 1, 1)).append(conditioned(gates::x(1), 1, 1, 1));
  c.append(gates::rx(0.8, 0)).append(gates::cx(0, 1));
  c.append(gates::measure(0, 2)).append(gates::measure(1, 3));
  return c;
}

// Three-qubit bit-flip code with a coherent error: the syndrome is uncertain and the correction
// depends on both syndrome bits.
Circuit conditioned_correction() {
  Circuit c(5, 5);
  c.append(gates::ry(1.0, 0)).append(gates::cx(0, 1)).append(gates::cx(0, 2));
  c.append(gates::rx(0.6, 1)).append(gates::rx(0.3, 2));
  c.append(gates::cx(0, 3)).append(gates::cx(1, 3)).append(gates::cx(1, 4)).append(gates::cx(2, 4));
  c.append(gates::measure(3, 0)).append(gates::measure(4, 1));
  c.append(conditioned(gates::x(0), 0, 2, 1)).append(conditioned(gates::x(1), 0, 2, 3));
  c.append(conditioned(gates::x(2), 0, 2, 2));
  c.append(gates::cx(0, 2)).append(gates::cx(0, 1));
  c.append(gates::measure(0, 2)).append(gates::measure(1, 3)).append(gates::measure(2, 4));
  return c;
}

}  // namespace

// Planned (fused, cache-blocked) or compiled (2 to 5 qubits) segments against gate-by-gate
// segments: the same draws give the same outcomes and states within 1e-12, on every path. Small tiles (5 qubits, the least allowed) make the plans
// block even at these sizes.
TEST(SegmentedCircuit, PlannedSegmentsEqualGateByGateOnRandomDynamicCircuits) {
  ref::RefRng rng(11);
  for (int n : {2, 3, 5, 6, 8, 11}) {
    for (int rep = 0; rep < 3; ++rep) {
      const Circuit c = random_dynamic_circuit(n, 3, 60, rng);
      for (const auto& path : both_paths()) {
        ExecutionOptions fused, plain;
        fused.parallel = plain.parallel = path.parallel;
        fused.plan.block_qubits = rep == 0 ? 15 : 5;
        plain.fusion = false;
        const SegmentedCircuit a(c, n, fused), b(c, n, plain);
        EXPECT_EQ(a.num_segments(), b.num_segments());
        // Small registers run their segments as CompiledCircuits (the measured crossover), the
        // others through Plan; gate by gate compiles nothing.
        const bool small = n >= kCompiledFromQubits && n < kPlanFromQubits;
        EXPECT_EQ(a.num_compiled_segments(), small ? a.num_segments() : 0u) << "n=" << n;
        EXPECT_EQ(b.num_compiled_segments(), 0u);
        for (std::uint64_t seed = 1; seed <= 3; ++seed) {
          StateVector sa(n), sb(n);
          std::vector<std::uint8_t> ca, cb;
          Rng ra(seed), rb(seed);
          a.run_shot(sa, ra, ca);
          b.run_shot(sb, rb, cb);
          EXPECT_EQ(ca, cb) << "n=" << n << " " << path.name;
          double err = 0;
          for (std::uint64_t i = 0; i < sa.size(); ++i) err = std::max(err, std::abs(sa[i] - sb[i]));
          EXPECT_LT(err, kTol) << "n=" << n << " rep=" << rep << " seed=" << seed << " " << path.name;
        }
      }
    }
  }
}

// 20 qubits would be slow under the sanitizers: one unitary circuit at 16 qubits checks the
// single-pass path (tiles of 15 qubits, the default) against Executor::run.
TEST(RunCircuit, UnitaryCircuitsMatchTheExecutor) {
  ref::RefRng rng(5);
  for (int n : {1, 4, 16}) {
    Circuit c = ref::random_circuit(n, n == 16 ? 120 : 80, rng);
    c.add_global_phase(-0.7);
    Rng unused(0);
    const CircuitRun r = run_circuit(c, 0, unused);
    ASSERT_TRUE(r.state.has_value());
    EXPECT_EQ(r.execution.method, "single pass");
    StateVector want(n);
    Executor().run(c, want);
    double err = 0;
    for (std::uint64_t i = 0; i < want.size(); ++i) err = std::max(err, std::abs((*r.state)[i] - want[i]));
    EXPECT_LT(err, kTol) << n;
  }
}

// Swap elision (step 1b) in a whole run: a unitary circuit's state, and a dynamic circuit's counts,
// with SWAPs relabelled away and applied as written.
TEST(RunCircuit, ElidedSwapsGiveTheSameStateAndCounts) {
  ref::RefRng rng(8);
  const int n = 12;
  Circuit c = ref::random_circuit(n, 60, rng);
  for (int q = 0; q < n / 2; ++q) c.append(gates::swap(q, n - 1 - q));  // a QFT's closing reversal
  ExecutionOptions kept;
  kept.elide_swaps = false;
  Rng r1(0), r2(0);
  const CircuitRun a = run_circuit(c, 0, r1), b = run_circuit(c, 0, r2, {}, kept);
  std::size_t swaps = 0;
  for (const Gate& g : c.ops()) swaps += g.kind == GateKind::Swap && g.controls.empty();
  EXPECT_EQ(a.execution.swaps_elided, swaps);
  EXPECT_EQ(b.execution.swaps_elided, 0u);
  ASSERT_TRUE(a.state && b.state);
  double err = 0;
  for (std::uint64_t i = 0; i < a.state->size(); ++i) err = std::max(err, std::abs((*a.state)[i] - (*b.state)[i]));
  EXPECT_LT(err, kTol);
  // Teleportation with its qubits exchanged twice on the way: measures and conditioned gates are
  // relabelled, the counts keep their distribution.
  Circuit t(3, 3);
  t.append(gates::ry(1.2, 0)).append(gates::swap(0, 2)).append(gates::h(1)).append(gates::cx(1, 0));
  t.append(gates::cx(2, 1)).append(gates::h(2)).append(gates::swap(1, 2));
  t.append(gates::measure(1, 0)).append(gates::measure(2, 1));
  t.append(conditioned(gates::x(0), 1, 1, 1)).append(conditioned(gates::z(0), 0, 1, 1));
  t.append(gates::ry(-1.0, 0)).append(gates::measure(0, 2));
  ExecutionStats stats;
  const auto elided = counts_of(t, 5000, 31, {}, &stats);
  EXPECT_EQ(stats.swaps_elided, 2u);
  expect_same_distribution(elided, executor_counts(t, 5000, 32), "teleportation with swaps");
  // Elision comes before deferral: a measure whose qubit is swapped with one used later is
  // deferred once the swap is a relabelling (sampled once, no branch), not as written.
  Circuit m(2, 1);
  m.append(gates::ry(0.9, 0)).append(gates::measure(0, 0)).append(gates::swap(0, 1)).append(gates::h(0));
  ExecutionStats with, without;
  const auto cm = counts_of(m, 4000, 5, {}, &with);
  EXPECT_EQ(with.deferred, 1u);
  EXPECT_EQ(with.method, "single pass");
  ExecutionOptions as_written;
  as_written.elide_swaps = false;
  const auto cw = counts_of(m, 4000, 6, as_written, &without);
  EXPECT_EQ(without.deferred, 0u);
  EXPECT_EQ(without.method, "branching");
  expect_same_distribution(cm, cw, "measure before a swap");
}

TEST(Deferral, MovesOnlyWhatNothingLaterDependsOn) {
  Circuit c(3, 3);
  c.append(gates::h(0)).append(gates::measure(0, 0));  // deferrable: nothing later on q0 or c0
  c.append(gates::h(1)).append(gates::measure(1, 1));  // not: a later gate on q1
  c.append(gates::x(1));
  c.append(gates::h(2)).append(gates::measure(2, 2));  // not: c2 is read by a condition
  c.append(conditioned(gates::x(1), 2, 1, 1));
  c.append(gates::reset(0));                           // deferrable (after measure q0, in order)
  c.append(gates::h(1));
  std::size_t moved = 0;
  const Circuit d = defer_measurements(c, &moved);
  EXPECT_EQ(moved, 2u);
  ASSERT_EQ(d.size(), c.size());
  EXPECT_EQ(d.ops()[d.size() - 2], gates::measure(0, 0));
  EXPECT_EQ(d.ops()[d.size() - 1], gates::reset(0));
  EXPECT_EQ(d.ops()[3], gates::x(1));
  // A second measure into the same bit keeps the earlier one in place.
  Circuit w(2, 1);
  w.append(gates::measure(0, 0)).append(gates::h(1)).append(gates::measure(1, 0)).append(gates::h(1));
  EXPECT_EQ(defer_measurements(w, &moved), w);
  EXPECT_EQ(moved, 0u);
}

// Interleaved h / measure is sampled once (single pass, no branch) and gives uniform bits.
TEST(Deferral, InterleavedMeasurementsAreSampledOnce) {
  const int n = 12;
  Circuit c(n, n), at_end(n, n);
  for (int q = 0; q < n; ++q) c.append(gates::h(q)).append(gates::measure(q, q));
  for (int q = 0; q < n; ++q) at_end.append(gates::h(q));
  for (int q = 0; q < n; ++q) at_end.append(gates::measure(q, q));
  ExecutionStats stats;
  const auto counts = counts_of(c, 4000, 3, {}, &stats);
  EXPECT_EQ(stats.method, "single pass");
  EXPECT_EQ(stats.deferred, static_cast<std::size_t>(n - 1));
  EXPECT_EQ(stats.branches, 0u);
  EXPECT_EQ(stats.shot_by_shot, 0u);
  // The same draws as the circuit written with its measurements at the end.
  EXPECT_EQ(counts, counts_of(at_end, 4000, 3, {}));
  // Without deferral it branches (and still agrees in distribution).
  ExecutionOptions no_defer;
  no_defer.defer_measurements = false;
  ExecutionStats branched;
  const auto b = counts_of(c, 4000, 4, no_defer, &branched);
  EXPECT_EQ(branched.method, "branching");
  EXPECT_GT(branched.branches, 0u);
  // Per bit: each is Binomial(4000, 1/2); 5 sigma = 158.
  for (int q = 0; q < n; ++q) {
    std::uint64_t ones = 0;
    for (const auto& [k, v] : b)
      if (k[static_cast<std::size_t>(n - 1 - q)] == '1') ones += v;
    EXPECT_NEAR(static_cast<double>(ones), 2000.0, 158.0) << q;
  }
}

// Ancillas computed and uncomputed, then reset: every reset and the final measure of the |1>
// qubit are certain, so 1000 shots run as one, with no branch.
TEST(Branching, CertainOutcomesNeverBranch) {
  Circuit c(4, 2);
  for (int round = 0; round < 5; ++round) {
    c.append(gates::h(0)).append(gates::ccx(0, 1, 3)).append(gates::cx(0, 2)).append(gates::cx(0, 2));
    c.append(gates::ccx(0, 1, 3)).append(gates::h(0));
    c.append(gates::reset(2)).append(gates::reset(3));
  }
  c.append(gates::x(1)).append(gates::measure(1, 0)).append(gates::h(2)).append(gates::x(0));
  c.append(gates::measure(0, 1)).append(gates::h(0));
  ExecutionStats stats;
  const auto counts = counts_of(c, 1000, 9, {}, &stats);
  EXPECT_EQ(stats.method, "branching");
  EXPECT_EQ(stats.branches, 0u);
  EXPECT_EQ(stats.shot_by_shot, 0u);
  // 9 resets and the measure of q0 in the body; the last reset of q3 and the measure of q1 are
  // deferred to the classical tail.
  EXPECT_EQ(stats.certain, 10u);
  EXPECT_EQ(stats.max_live_states, 1u);
  EXPECT_EQ(counts, (std::map<std::string, std::uint64_t>{{"11", 1000}}));
}

// Branching, and this engine's own shot-by-shot mode, against Executor::run once per shot on four
// dynamic circuits; and the same counts again for the same seed.
TEST(Branching, MatchesShotByShotInDistribution) {
  const std::vector<std::pair<std::string, Circuit>> cases = {{"teleportation", teleportation(1.2, 0.5)},
                                                              {"repeat-until-success", repeat_until_success()},
                                                              {"active reset", active_reset()},
                                                              {"conditioned correction", conditioned_correction()}};
  for (const auto& [name, c] : cases) {
    ExecutionStats stats;
    const auto branched = counts_of(c, 5000, 21, {}, &stats);
    EXPECT_GT(stats.branches, 0u) << name;
    EXPECT_EQ(stats.shot_by_shot, 0u) << name;
    EXPECT_EQ(stats.method, "branching") << name;
    EXPECT_EQ(counts_of(c, 5000, 21, {}), branched) << name;
    ExecutionStats per_shot;
    const auto own = counts_of(c, 5000, 22, shot_by_shot_options(), &per_shot);
    EXPECT_EQ(per_shot.method, "shot by shot") << name;
    EXPECT_EQ(per_shot.branches, 0u) << name;
    EXPECT_EQ(per_shot.shot_by_shot, 5000u) << name;
    const auto reference = executor_counts(c, 5000, 23);
    expect_same_distribution(branched, reference, name + ", branching");
    expect_same_distribution(own, reference, name + ", shot by shot");
  }
}

// A budget of three states: splits stop when the third would be needed, the rest of those
// branches run shot by shot, and the distribution does not change.
TEST(Branching, MemoryBudgetFallsBackToShotByShot) {
  const Circuit c = conditioned_correction();
  ExecutionOptions tight;
  tight.branch_memory_bytes = 3 * StateVector::bytes_needed(c.num_qubits());
  ExecutionStats stats;
  const auto counts = counts_of(c, 3000, 31, tight, &stats);
  EXPECT_EQ(stats.budget_states, 3u);
  EXPECT_LE(stats.max_live_states, 3u);
  EXPECT_GT(stats.shot_by_shot, 0u);
  EXPECT_LT(stats.shot_by_shot, 3000u);
  expect_same_distribution(counts, executor_counts(c, 3000, 32), "budget of 3 states");
  // The whole teleportation, fused and gate by gate, with a budget of two states: shot by shot.
  ExecutionOptions two;
  two.branch_memory_bytes = 1;  // below one state: the minimum of two applies
  const auto t = counts_of(teleportation(0.8, 0.1), 2000, 41, two, &stats);
  EXPECT_EQ(stats.budget_states, 2u);
  EXPECT_EQ(stats.method, "shot by shot");
  EXPECT_EQ(stats.branches, 0u);
  expect_same_distribution(t, executor_counts(teleportation(0.8, 0.1), 2000, 42), "budget of 2");
}

// Trailing resets are applied to the sampled indices (a circuit that never measures is keyed by
// its qubits): the reset qubit reads 0 in every shot, without a run per shot.
TEST(Deferral, TrailingResetsClearTheSampledBits) {
  Circuit c(3);
  c.append(gates::h(0)).append(gates::reset(0)).append(gates::x(1)).append(gates::h(2)).append(gates::reset(2));
  ExecutionStats stats;
  const auto counts = counts_of(c, 500, 5, {}, &stats);
  EXPECT_EQ(stats.method, "single pass");
  EXPECT_EQ(counts, (std::map<std::string, std::uint64_t>{{"010", 500}}));
}
