// Every gate kind, applied by the Executor, against the dense Kronecker reference on random
// normalised states, for every ordered target placement and every control set with every
// assignment of control values (|1> and |0> controls) on 1..6 qubits (1..5 with QLASIM_TEST_QUICK=1, see sim_helpers.hpp), under the serial path, the
// forced 2-thread path and the serial scalar (non-SIMD) path. Tolerance: 1e-12 per amplitude (kTol).
#include <gtest/gtest.h>

#include <sstream>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/executor.hpp"

using namespace qlasim;
using qlasim::test_support::both_paths;
using qlasim::test_support::from_vec;
using qlasim::test_support::kTol;
using qlasim::test_support::load;
using qlasim::test_support::to_vec;

namespace {

const int kMaxPlacementQubits = qlasim::test_support::placement_max_qubits();

struct Tally {
  std::size_t checked = 0;
  std::size_t failed = 0;
  std::ostringstream first_failures;
};

// Applies `g` to a random state on n qubits under both paths and compares with the reference.
void check_gate(const Gate& g, int n, ref::RefRng& rng, Tally& tally) {
  Circuit c(n);
  c.append(g);  // the placement must be a valid op
  const ref::Vec v = ref::random_state(n, rng);
  const ref::Vec expected = ref::apply_gate(g, n, v);
  static std::vector<StateVector> states;  // one reusable state per size
  while (static_cast<int>(states.size()) <= n) states.emplace_back(static_cast<int>(states.size()));
  StateVector& s = states[static_cast<std::size_t>(n)];
  for (const auto& path : both_paths()) {
    load(s, v);
    Executor(path.parallel).apply(s, g);
    const double diff = ref::max_abs_diff(to_vec(s), expected);
    ++tally.checked;
    if (!(diff <= kTol)) {
      if (tally.failed < 8)
        tally.first_failures << "  n=" << n << " " << ref::describe(g) << " path " << path.name << ": max diff "
                             << diff << "\n";
      ++tally.failed;
    }
  }
}

// Every placement of a k-target gate of `kind` on 1..max_n qubits.
Tally check_all_placements(GateKind kind, int k, std::uint64_t seed, int max_n = kMaxPlacementQubits,
                           int max_controls = 64) {
  ref::RefRng rng(seed);
  Tally tally;
  for (int n = k; n <= max_n; ++n)
    for (const auto& targets : ref::ordered_choices(n, k))
      for (const auto& controls : ref::control_choices(n, targets, max_controls))
        check_gate(ref::make_gate(kind, targets, controls, rng), n, rng, tally);
  return tally;
}

// Placements of one k-target gate: sum over n of n!/(n-k)! * 3^(n-k).
std::size_t expected_placements(int k, int max_n) {
  std::size_t total = 0;
  for (int n = k; n <= max_n; ++n) {
    std::size_t perms = 1, threes = 1;
    for (int i = 0; i < k; ++i) perms *= static_cast<std::size_t>(n - i);
    for (int i = 0; i < n - k; ++i) threes *= 3;
    total += perms * threes;
  }
  return total;
}

}  // namespace

TEST(Placements, EnumerationIsComplete) {
  // 6 qubits, target 0: the other 5 qubits are each absent, |1> or |0> control.
  EXPECT_EQ(ref::control_choices(6, {0}).size(), 243u);
  EXPECT_EQ(ref::ordered_choices(6, 2).size(), 30u);
  EXPECT_EQ(ref::ordered_choices(6, 5).size(), 720u);
  EXPECT_EQ(expected_placements(1, 6), 1u + 2 * 3 + 3 * 9 + 4 * 27 + 5 * 81 + 6 * 243);
}

class OneQubitKind : public ::testing::TestWithParam<GateKind> {};

TEST_P(OneQubitKind, EveryTargetAndControlPlacementMatchesReference) {
  const GateKind kind = GetParam();
  const Tally t = check_all_placements(kind, 1, 1000 + static_cast<std::uint64_t>(kind));
  EXPECT_EQ(t.checked, both_paths().size() * expected_placements(1, kMaxPlacementQubits));
  EXPECT_EQ(t.failed, 0u) << t.first_failures.str();
}

INSTANTIATE_TEST_SUITE_P(AllKinds, OneQubitKind,
                         ::testing::Values(GateKind::I, GateKind::X, GateKind::Y, GateKind::Z, GateKind::H,
                                           GateKind::S, GateKind::Sdg, GateKind::T, GateKind::Tdg, GateKind::SX,
                                           GateKind::SXdg, GateKind::RX, GateKind::RY, GateKind::RZ, GateKind::P,
                                           GateKind::U, GateKind::U2, GateKind::Unitary),
                         [](const ::testing::TestParamInfo<GateKind>& param) {
                           return std::string(kind_name(param.param));
                         });

TEST(Placements, SwapEveryOrderedPairAndControlSet) {
  const Tally t = check_all_placements(GateKind::Swap, 2, 77);
  EXPECT_EQ(t.checked, both_paths().size() * expected_placements(2, kMaxPlacementQubits));
  EXPECT_EQ(t.failed, 0u) << t.first_failures.str();
}

class DenseK : public ::testing::TestWithParam<int> {};

// Dense k-qubit unitaries, k = 1..5: every ordered target tuple and every control set on up to
// 6 qubits (a random unitary per placement).
TEST_P(DenseK, EveryOrderedTargetTupleAndControlSet) {
  const int k = GetParam();
  const Tally t = check_all_placements(GateKind::Unitary, k, 500 + static_cast<std::uint64_t>(k));
  EXPECT_EQ(t.checked, both_paths().size() * expected_placements(k, kMaxPlacementQubits));
  EXPECT_EQ(t.failed, 0u) << t.first_failures.str();
}

INSTANTIATE_TEST_SUITE_P(K1to5, DenseK, ::testing::Values(1, 2, 3, 4, 5));

// Dense unitaries on 6..10 targets: shuffled target order, with and without a control (|1> or
// |0>), on one qubit more than the targets where that stays small.
TEST(Placements, DenseSixToTenTargets) {
  ref::RefRng rng(4242);
  Tally tally;
  for (int k = 6; k <= 10; ++k) {
    const int n = k <= 8 ? k + 1 : k;
    std::vector<Qubit> qs(static_cast<std::size_t>(n));
    for (int q = 0; q < n; ++q) qs[static_cast<std::size_t>(q)] = q;
    std::shuffle(qs.begin(), qs.end(), rng);
    const std::vector<Qubit> targets(qs.begin(), qs.begin() + k);
    check_gate(ref::make_gate(GateKind::Unitary, targets, {}, rng), n, rng, tally);
    if (n > k) {
      check_gate(ref::make_gate(GateKind::Unitary, targets, {{qs.back(), true}}, rng), n, rng, tally);
      check_gate(ref::make_gate(GateKind::Unitary, targets, {{qs.back(), false}}, rng), n, rng, tally);
    }
  }
  EXPECT_EQ(tally.checked, both_paths().size() * (3 + 3 + 3 + 1 + 1));
  EXPECT_EQ(tally.failed, 0u) << tally.first_failures.str();
}

// Many controls on a larger register (beyond the exhaustive range): random placements on 10
// qubits with up to 9 controls, including the full-register multi-controlled Z and P (the Grover
// oracle case that touches a single amplitude).
TEST(Placements, ManyControlsOnTenQubits) {
  ref::RefRng rng(99);
  Tally tally;
  const int n = 10;
  for (int trial = 0; trial < 30; ++trial) {
    Gate g = ref::random_gate(n, rng, 9, 3);
    check_gate(g, n, rng, tally);
  }
  for (GateKind kind : {GateKind::Z, GateKind::P, GateKind::X, GateKind::H}) {
    std::vector<Control> controls;
    for (int q = 1; q < n; ++q) controls.push_back({q, (q % 3) != 0});
    check_gate(ref::make_gate(kind, {0}, controls, rng), n, rng, tally);
    std::vector<Control> high;
    for (int q = 0; q < n - 1; ++q) high.push_back({q, (q % 2) == 0});
    check_gate(ref::make_gate(kind, {n - 1}, high, rng), n, rng, tally);
  }
  EXPECT_EQ(tally.failed, 0u) << tally.first_failures.str();
}

// The circuit's global phase multiplies every amplitude after the gates.
TEST(Placements, GlobalPhaseIsApplied) {
  ref::RefRng rng(5);
  for (int n : {1, 3, 6}) {
    for (const auto& path : both_paths()) {
      Circuit c(n);
      c.append(gates::h(0));
      c.add_global_phase(0.7);
      const ref::Vec v = ref::random_state(n, rng);
      StateVector s = from_vec(v, n);
      Executor(path.parallel).run(c, s);
      const ref::Vec expected = ref::circuit_operator(c) * v;
      EXPECT_LE(ref::max_abs_diff(to_vec(s), expected), kTol) << "n=" << n << " " << path.name;
      // Independent of the reference: the phase factor on a known state.
      const ref::Vec plain = ref::full_operator(gates::h(0), n) * v;
      EXPECT_LE(ref::max_abs_diff(to_vec(s), std::polar(1.0, 0.7) * plain), kTol);
    }
  }
}

TEST(Placements, ApplyRejectsQubitsBeyondTheState) {
  StateVector s(2);
  try {
    Executor{}.apply(s, gates::cx(0, 3));
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "apply: gate 'cx' uses qubit 3, the state has qubits 0..1");
  }
  Rng rng(1);
  try {
    Executor{}.apply(s, gates::measure(0, 0));
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "apply: 'measure' needs a random generator; run the circuit instead");
  }
}
