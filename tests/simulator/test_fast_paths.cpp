// Every fast path gives the plain results: the AVX-512 kernels and the portable scalar kernels
// (Parallel::simd on and off) against the dense Kronecker reference; fused and cache-blocked plans
// and compiled tiny-register programs against gate-by-gate execution of the same circuit on the
// same random state; serial and forced 2-thread paths. Tolerance: 1e-12 per amplitude (states
// have norm 1, so this is rounding, never a wrong entry). Fixed seeds throughout.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <complex>
#include <numbers>
#include <sstream>
#include <vector>

#include "circuit/families.hpp"
#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/compiled.hpp"
#include "simulator/executor.hpp"
#include "simulator/kernels.hpp"
#include "simulator/plan.hpp"

using namespace qlasim;
using namespace qlasim::test_support;

namespace {

// Applies every placement of `kind` (targets in every order, up to two controls with either value)
// on n qubits under every path and compares with the reference. Returns failure descriptions.
std::string check_kind(GateKind kind, int k, int n, ref::RefRng& rng, int& checked) {
  std::ostringstream failures;
  int failed = 0;
  for (const auto& targets : ref::ordered_choices(n, k)) {
    for (const auto& controls : ref::control_choices(n, targets, 2)) {
      const Gate g = ref::make_gate(kind, targets, controls, rng);
      Circuit c(n);
      c.append(g);
      const ref::Vec v = ref::random_state(n, rng);
      const ref::Vec expected = ref::apply_gate(g, n, v);
      for (const auto& path : all_paths()) {
        StateVector s = from_vec(v, n);
        Executor(path.parallel).apply(s, g);
        const double d = max_diff(s, expected);
        ++checked;
        if (!(d <= kTol) && failed++ < 5)
          failures << "n=" << n << " " << ref::describe(g) << " " << path.name << ": " << d << "\n";
      }
    }
  }
  return failures.str();
}

}  // namespace

TEST(FastKernels, EveryKindAndPlacementMatchesReferenceOnBothInstructionPaths) {
  ref::RefRng rng(20261212);
  int checked = 0;
  for (int n : {1, 2, 3, 5}) {
    for (GateKind kind : ref::unitary_kinds()) {
      const int k = kind == GateKind::Swap ? 2 : 1;
      if (k > n) continue;
      const std::string failures = check_kind(kind, k, n, rng, checked);
      EXPECT_TRUE(failures.empty()) << failures;
    }
    if (n >= 3) {
      for (int k = 2; k <= 3; ++k) {
        const std::string failures = check_kind(GateKind::Unitary, k, n, rng, checked);
        EXPECT_TRUE(failures.empty()) << failures;
      }
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(FastKernels, RandomGatesOnSevenQubitsMatchReference) {
  // Targets >= 2 with controls on qubits 0 and 1 (lane masks), long runs, dense gates on high qubits.
  ref::RefRng rng(7);
  const int n = 7;
  for (int i = 0; i < 400; ++i) {
    const Gate g = ref::random_gate(n, rng, 3, 4);
    const ref::Vec v = ref::random_state(n, rng);
    const ref::Vec expected = ref::apply_gate(g, n, v);
    for (const auto& path : all_paths()) {
      StateVector s = from_vec(v, n);
      Executor(path.parallel).apply(s, g);
      ASSERT_LE(max_diff(s, expected), kTol) << ref::describe(g) << " " << path.name;
    }
  }
}

// Big states take paths small ones never reach: mid targets walk whole pair blocks and prefetch
// the next block (n >= 18, targets 5..11). Every target of an 18-qubit state, uncontrolled and
// with a control below, on t + 1, on t + 2 and far above the target, for a real and a complex 2x2,
// X, a diagonal and a one-sided phase: the vector kernels (serial, 2 and 3 threads) against the
// scalar path, which the placement tests above check against the dense reference.
TEST(FastKernels, EveryTargetOfAnEighteenQubitStateMatchesScalarPath) {
  ref::RefRng rng(18);
  const int n = 18;
  const ref::Vec v = ref::random_state(n, rng);
  const std::vector<GateKind> kinds = {GateKind::H, GateKind::U, GateKind::X, GateKind::RZ, GateKind::T};
  int checked = 0;
  for (int t = 0; t < n; ++t) {
    std::vector<std::vector<Control>> control_sets = {{}};
    if (t > 0) control_sets.push_back({{0, true}});
    if (t + 1 < n) control_sets.push_back({{t + 1, true}});
    if (t + 2 < n) control_sets.push_back({{t + 2, false}});
    if (t + 1 < n - 1) control_sets.push_back({{n - 1, true}});
    for (GateKind kind : kinds)
      for (const auto& controls : control_sets) {
        const Gate g = ref::make_gate(kind, {t}, controls, rng);
        StateVector expected = from_vec(v, n);
        Executor(with_simd(Parallel::serial(), false)).apply(expected, g);
        // Three threads split the work at boundaries that depend on the alignment rounding.
        for (const Parallel& p : {with_simd(Parallel::serial(), true), with_simd(Parallel::forced(2), true),
                                  with_simd(Parallel::forced(3), true)}) {
          StateVector s = from_vec(v, n);
          Executor(p).apply(s, g);
          ASSERT_LE(max_diff(s, expected), kTol) << ref::describe(g) << " threads " << p.threads;
          ++checked;
        }
      }
  }
  // Control sets: 4 for t = 0, 5 for t = 1..15, 3 for t = 16, 2 for t = 17; 5 kinds, 3 policies.
  EXPECT_EQ(checked, 3 * 5 * (4 + 5 * 15 + 3 + 2));
}

TEST(FastKernels, MultiControlledPhaseOnAllQubitsTouchesOneAmplitude) {
  const int n = 9;
  ref::RefRng rng(3);
  const ref::Vec v = ref::random_state(n, rng);
  std::vector<Qubit> controls;
  for (int q = 0; q < n - 1; ++q) controls.push_back(q);
  const Gate g = gates::mcz(controls, n - 1);
  for (const auto& path : all_paths()) {
    StateVector s = from_vec(v, n);
    Executor(path.parallel).apply(s, g);
    for (std::uint64_t i = 0; i < s.size(); ++i) {
      const Amp want = i == s.size() - 1 ? -v(static_cast<Eigen::Index>(i)) : v(static_cast<Eigen::Index>(i));
      ASSERT_EQ(s[i], want) << "index " << i << " " << path.name;
    }
  }
}

TEST(FastKernels, OneQubitSequenceInOnePassMatchesGateByGate) {
  // Gates on qubits 0 and 1 (lane gates), up to three and then more qubits >= 2, exact Hadamards
  // (the butterfly path), real and complex matrices, and matrices with a real diagonal and an
  // imaginary off-diagonal (rx, and z times rx: unequal diagonal entries). The rx angles cross
  // |cos| = |sin| and come close to pi and 0 (cos or sin near zero), where the kernel changes which
  // entry it factors out.
  const double rx_angles[] = {0.1, 0.9, std::numbers::pi / 2 - 1e-9, std::numbers::pi / 2 + 1e-9, 2.0,
                              std::numbers::pi - 1e-9, std::numbers::pi, 1.5 * std::numbers::pi, 1e-12, -2.5};
  ref::RefRng rng(17);
  const int n = 8;
  const double r = 1.0 / std::sqrt(2.0);
  for (int rep = 0; rep < 120; ++rep) {
    const int count = ref::random_int(rng, 1, 9);
    const int spread = rep % 3 == 2 ? n - 1 : 4;  // qubits 0..spread: sometimes more than three >= 2
    std::vector<int> qubits;
    std::vector<Amp> mats;
    for (int i = 0; i < count; ++i) {
      qubits.push_back(ref::random_int(rng, 0, spread));
      const int kind = ref::random_int(rng, 0, 4);
      const ref::Mat u = ref::random_unitary(1, rng);
      const double c = std::cos(0.4 * i + 0.1), sn = std::sin(0.4 * i + 0.1);
      const double half = rx_angles[ref::random_int(rng, 0, 9)] / 2;
      if (kind == 4)
        mats.insert(mats.end(), {std::cos(half), Amp(0.0, -std::sin(half)), Amp(0.0, -std::sin(half)), std::cos(half)});
      else if (kind == 3) mats.insert(mats.end(), {c, Amp(0.0, -sn), Amp(0.0, (i % 2) ? sn : -sn), (i % 2) ? -c : c});
      else if (kind == 0) mats.insert(mats.end(), {r, r, r, -r});
      else if (kind == 1) mats.insert(mats.end(), {std::cos(0.3 * i), -std::sin(0.3 * i), std::sin(0.3 * i), std::cos(0.3 * i)});
      else mats.insert(mats.end(), {u(0, 0), u(0, 1), u(1, 0), u(1, 1)});
    }
    const ref::Vec v = ref::random_state(n, rng);
    StateVector want = from_vec(v, n);
    for (int i = 0; i < count; ++i)
      kernels::apply_1q(want.data(), n, qubits[static_cast<std::size_t>(i)], mats.data() + 4 * i, {},
                        with_simd(Parallel::serial(), false));
    for (const auto& path : all_paths()) {
      StateVector s = from_vec(v, n);
      kernels::apply_sequence(s.data(), n, qubits, mats.data(), path.parallel);
      ASSERT_LE(max_diff(s, want), kTol) << "rep " << rep << " " << path.name;
    }
  }
}

TEST(FastKernels, SequencesWithOneControlPerGateMatchGateByGate) {
  // Controlled gates in a sequence: the control on qubit 0 or 1 (a lane mask) or on a row, on |0>
  // and on |1>; X (moves only), diag(1, d) and diag(1, -1) (touch the |1> member only), real,
  // rx-like and complex matrices, mixed with uncontrolled gates (Hadamards and x rotations, whose
  // factors go to the end-of-pass scale, must not take a controlled gate's coefficients), and
  // SWAPs (kernels::kSequenceSwap: between rows a relabelling, with qubit 0 or 1 the gate-by-gate
  // fallback).
  ref::RefRng rng(29);
  const int n = 9;
  const double r = 1.0 / std::sqrt(2.0);
  for (int rep = 0; rep < 150; ++rep) {
    const int count = ref::random_int(rng, 1, 10);
    const int spread = rep % 4 == 3 ? n - 1 : 5;
    std::vector<int> qubits;
    std::vector<Amp> mats;
    std::vector<std::uint64_t> controls;
    for (int i = 0; i < count; ++i) {
      const int q = ref::random_int(rng, 0, spread);
      qubits.push_back(q);
      const int kind = ref::random_int(rng, 0, 7);
      const double c = std::cos(0.3 * rep + i), sn = std::sin(0.3 * rep + i);
      if (kind == 7) {
        // Between two qubits >= 2 (with one of qubits 0, 1 in one rep of five).
        const int lo = rep % 5 == 4 ? 0 : 2;
        int a = std::max(q, lo), b = ref::random_int(rng, lo, spread);
        if (b == a) b = a == spread ? a - 1 : a + 1;
        qubits.back() = a;
        mats.insert(mats.end(), {0.0, 0.0, 0.0, 0.0});
        controls.insert(controls.end(), {std::uint64_t{1} << b, kernels::kSequenceSwap});
        continue;
      }
      const ref::Mat u = ref::random_unitary(1, rng);
      if (kind == 0) mats.insert(mats.end(), {0.0, 1.0, 1.0, 0.0});
      else if (kind == 1) mats.insert(mats.end(), {1.0, 0.0, 0.0, -1.0});
      else if (kind == 2) mats.insert(mats.end(), {1.0, 0.0, 0.0, std::polar(1.0, 0.7 * i + 0.2)});
      else if (kind == 3) mats.insert(mats.end(), {c, Amp(0.0, -sn), Amp(0.0, -sn), c});
      else if (kind == 4) mats.insert(mats.end(), {r, r, r, -r});
      else if (kind == 5) mats.insert(mats.end(), {c, -sn, sn, c});
      else mats.insert(mats.end(), {u(0, 0), u(0, 1), u(1, 0), u(1, 1)});
      int cq = ref::random_int(rng, 0, spread);
      if (ref::random_int(rng, 0, 3) == 0 || cq == q) {
        controls.insert(controls.end(), {0, 0});
      } else {
        const std::uint64_t cb = std::uint64_t{1} << cq;
        controls.insert(controls.end(), {cb, ref::random_int(rng, 0, 1) ? cb : 0});
      }
    }
    const ref::Vec v = ref::random_state(n, rng);
    StateVector want = from_vec(v, n);
    for (int i = 0; i < count; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Parallel plain = with_simd(Parallel::serial(), false);
      if (controls[2 * k + 1] == kernels::kSequenceSwap)
        kernels::apply_swap(want.data(), n, qubits[k], std::countr_zero(controls[2 * k]), {}, plain);
      else
        kernels::apply_1q(want.data(), n, qubits[k], mats.data() + 4 * i, {controls[2 * k], controls[2 * k + 1]}, plain);
    }
    for (const auto& path : all_paths()) {
      StateVector s = from_vec(v, n);
      kernels::apply_sequence(s.data(), n, qubits, mats.data(), path.parallel, controls);
      ASSERT_LE(max_diff(s, want), kTol) << "rep " << rep << " " << path.name;
    }
  }
  StateVector s(3);
  const std::vector<int> one = {0};
  const std::vector<Amp> x = {0.0, 1.0, 1.0, 0.0};
  const std::vector<std::uint64_t> bad = {2};
  EXPECT_THROW(kernels::apply_sequence(s.data(), 3, one, x.data(), Parallel::serial(), bad), InvalidArgument);
  const std::vector<std::uint64_t> self_swap = {1, kernels::kSequenceSwap}, two_swap = {6, kernels::kSequenceSwap};
  EXPECT_THROW(kernels::apply_sequence(s.data(), 3, one, x.data(), Parallel::serial(), self_swap), InvalidArgument);
  EXPECT_THROW(kernels::apply_sequence(s.data(), 3, one, x.data(), Parallel::serial(), two_swap), InvalidArgument);
}

namespace {


void expect_plan_matches(const Circuit& c, int n, PlanOptions opts, ref::RefRng& rng, const std::string& what) {
  const ref::Vec v = ref::random_state(n, rng);
  const StateVector want = plain_run(c, v, n);
  const Plan plan(c, n, opts);
  for (const auto& path : all_paths()) {
    StateVector s = from_vec(v, n);
    plan.run(s, path.parallel);
    ASSERT_LE(max_diff(s, want), kTol) << what << " " << path.name << " fuse=" << opts.fuse
                                      << " block=" << opts.block << " b=" << opts.block_qubits << "/"
                                      << opts.inner_block_qubits << "\n"
                                      << plan.describe();
  }
}

}  // namespace

TEST(Plan, RandomCircuitsMatchGateByGate) {
  ref::RefRng rng(11);
  const PlanOptions variants[] = {
      {false, false, 15, 11},  // decode only
      {true, false, 15, 11},   // fusion only
      {false, true, 5, 0},     // blocking only, one level, tiny tiles so most gates tile
      {true, true, 6, 5},      // both, two levels
      {true, true, 7, 5},
      {true, true, 6, 0, false},  // fusion without one-pass sequences
  };
  for (int n : {5, 7, 9, 11}) {
    for (int rep = 0; rep < 4; ++rep) {
      Circuit c = ref::random_circuit(n, 60, rng, 2);
      c.add_global_phase(0.37 * rep);
      for (const auto& opts : variants) expect_plan_matches(c, n, opts, rng, "random n=" + std::to_string(n));
    }
  }
}

TEST(Plan, OneQubitHeavyCircuitsMatchGateByGate) {
  // Long runs of one-qubit gates (what fusion merges) mixed with controlled gates and swaps.
  ref::RefRng rng(12);
  const int n = 10;
  for (int rep = 0; rep < 6; ++rep) {
    Circuit c(n);
    for (int i = 0; i < 120; ++i) {
      const int r = ref::random_int(rng, 0, 9);
      const int a = ref::random_int(rng, 0, n - 1), b = (a + ref::random_int(rng, 1, n - 1)) % n;
      if (r < 6)
        c.append(ref::make_gate(ref::unitary_kinds()[static_cast<std::size_t>(ref::random_int(rng, 0, 16))], {a}, {},
                                rng));
      else if (r == 6)
        c.append(gates::cx(a, b));
      else if (r == 7)
        c.append(gates::swap(a, b));
      else if (r == 8)
        c.append(gates::crz(ref::random_angle(rng), a, b));
      else
        c.append(gates::cp(ref::random_angle(rng), a, b));
    }
    expect_plan_matches(c, n, {true, true, 6, 5}, rng, "1q-heavy");
    expect_plan_matches(c, n, {true, false, 15, 11}, rng, "1q-heavy");
    for (int rows = 1; rows <= kernels::kMaxSequenceRows; ++rows) {
      PlanOptions o{true, true, 7, 0};
      o.sequence_rows = rows;
      expect_plan_matches(c, n, o, rng, "1q-heavy rows=" + std::to_string(rows));
    }
  }
}

// Hadamard layers become butterflies whose 1/sqrt(2) factors are folded into another gate of the
// sequence or applied at its store: whole layers, layers with a lane gate (qubit 0 or 1) and
// row-only runs, with every sequence width. A CZ ladder between layers keeps the Hadamards of
// one qubit from fusing with each other (H H would fuse to the identity, not a butterfly).
TEST(Plan, HadamardLayersMatchGateByGate) {
  ref::RefRng rng(13);
  const int n = 9;
  Circuit c(n);
  auto ladder = [&] {
    for (int q = 0; q + 1 < n; ++q) c.append(gates::cz(q, q + 1));
  };
  for (int layer = 0; layer < 3; ++layer) {
    for (int q = 0; q < n; ++q) c.append(gates::h(q));
    ladder();
    c.append(gates::rz(0.3 + layer, 4));
    for (int q = 2; q < n; ++q) c.append(gates::h(q));
    ladder();
    c.append(gates::ry(0.2, 1)).append(gates::h(5)).append(gates::h(6));
    ladder();
  }
  for (int rows = 1; rows <= kernels::kMaxSequenceRows; ++rows)
    for (bool block : {false, true}) {
      PlanOptions o{true, block, 6, 0};
      o.sequence_rows = rows;
      expect_plan_matches(c, n, o, rng, "hadamard rows=" + std::to_string(rows));
    }
}

TEST(Plan, GroverIterationMatchesAndIsBlocked) {
  ref::RefRng rng(13);
  for (int n : {8, 12}) {
    const Circuit c = families::grover(n, 0b10110101 & ((1U << n) - 1), 1);
    expect_plan_matches(c, n, {true, true, 6, 5}, rng, "grover n=" + std::to_string(n));
    expect_plan_matches(c, n, {false, true, 6, 0}, rng, "grover n=" + std::to_string(n));
    // 5n + 2 gates; blocking must need far fewer passes over the state than gates.
    const Plan plan(c, n, {true, true, 6, 5});
    EXPECT_LT(plan.num_passes(), c.size() / 4) << plan.describe();
  }
}

TEST(Plan, RejectsNonUnitaryAndWrongSizes) {
  Circuit c(2, 1);
  c.append(gates::h(0)).append(gates::measure(0, 0));
  EXPECT_THROW(Plan(c, 2), InvalidArgument);
  Circuit u(3);
  u.append(gates::h(2));
  EXPECT_THROW(Plan(u, 2), InvalidArgument);
  const Plan p(u, 4);
  StateVector s(3);
  EXPECT_THROW(p.run(s), InvalidArgument);
  for (int rows : {0, kernels::kMaxSequenceRows + 1}) {
    PlanOptions o;
    o.sequence_rows = rows;
    try {
      Plan bad(u, 3, o);
      ADD_FAILURE() << "sequence_rows " << rows << " accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()), "Plan: sequence_rows is " + std::to_string(rows) + ", allowed 1.." +
                                           std::to_string(kernels::kMaxSequenceRows));
    }
  }
}

TEST(CompiledCircuit, RandomCircuitsMatchGateByGate) {
  ref::RefRng rng(21);
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 11, CompiledCircuit::kMaxQubits}) {
    // Two to five qubits get more circuits: with AVX-512 they run on the register-resident path,
    // which has its own code for every op kind and placement (run_portable is the loop every other
    // size uses).
    for (int rep = 0; rep < (n >= 2 && n <= 5 ? 150 : n <= 8 ? 20 : 2); ++rep) {
      // Up to n - 1 controls on the small sizes, so phases over all qubits (one amplitude) occur.
      Circuit c = ref::random_circuit(n, 40, rng, n <= 5 ? std::max(1, n - 1) : 3);
      c.add_global_phase(0.1 * rep);
      const ref::Vec v = ref::random_state(n, rng);
      const StateVector want = plain_run(c, v, n);
      for (bool fuse : {false, true})
        for (bool portable : {false, true}) {
          const CompiledCircuit cc(c, fuse);
          std::vector<Amp> a(v.data(), v.data() + v.size());
          if (portable)
            cc.run_portable(a.data());
          else
            cc.run(std::span<Amp>(a));
          double d = 0.0;
          for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - want[i]));
          ASSERT_LE(d, kTol) << "n=" << n << " rep=" << rep << " fuse=" << fuse << " portable=" << portable;
        }
    }
  }
}

TEST(CompiledCircuit, GroverOnTinyRegistersAndProbabilities) {
  for (int n = 2; n <= 5; ++n) {
    const std::uint64_t marked = (std::uint64_t{1} << n) - 2;
    const Circuit c = families::grover(n, marked, 1);  // preparation included
    const CompiledCircuit cc(c);
    std::vector<Amp> a(std::size_t{1} << n);
    set_zero_state(a.data(), n);
    cc.run(a.data());
    std::vector<double> p(a.size());
    probabilities(a.data(), n, p.data());
    // One Grover iteration from the uniform state gives the marked action sin^2(3 theta) with
    // sin theta = 2^(-n/2) (textbook amplitude amplification).
    const double theta = std::asin(std::pow(2.0, -n / 2.0));
    EXPECT_NEAR(p[marked], std::pow(std::sin(3 * theta), 2), 1e-12) << "n=" << n;
    double total = 0.0;
    for (double x : p) total += x;
    EXPECT_NEAR(total, 1.0, 1e-12);
  }
}

TEST(CompiledCircuit, RegisterBankMatchesSingleRegisters) {
  ref::RefRng rng(31);
  const int n = 3;
  const Circuit c = ref::random_circuit(n, 30, rng, 2);
  const CompiledCircuit cc(c);
  AmplitudeBank bank(n, 17);
  for (std::size_t r = 0; r < bank.size(); ++r) {
    const ref::Vec v = ref::random_state(n, rng);
    for (std::size_t i = 0; i < bank.dimension(); ++i) bank.data(r)[i] = v(static_cast<Eigen::Index>(i));
  }
  std::vector<std::vector<Amp>> before;
  for (std::size_t r = 0; r < bank.size(); ++r)
    before.emplace_back(bank.amplitudes(r).begin(), bank.amplitudes(r).end());
  bank.apply_all(cc);
  bank.apply(cc, 5);  // register 5 twice
  for (std::size_t r = 0; r < bank.size(); ++r) {
    std::vector<Amp> a = before[r];
    cc.run(a.data());
    if (r == 5) cc.run(a.data());
    for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(bank.data(r)[i], a[i]) << "register " << r;
  }
  bank.reset(2);
  EXPECT_EQ(bank.data(2)[0], Amp(1.0));
  EXPECT_EQ(bank.data(2)[1], Amp(0.0));
}

TEST(CompiledCircuit, RejectsWhatItCannotRun) {
  EXPECT_THROW(CompiledCircuit(Circuit(CompiledCircuit::kMaxQubits + 1)), InvalidArgument);
  Circuit m(1, 1);
  m.append(gates::measure(0, 0));
  EXPECT_THROW(CompiledCircuit{m}, InvalidArgument);
  const CompiledCircuit cc(Circuit(2));
  std::vector<Amp> wrong(3);
  EXPECT_THROW(cc.run(std::span<Amp>(wrong)), InvalidArgument);
  EXPECT_THROW(AmplitudeBank(0, 4), InvalidArgument);
  AmplitudeBank bank(3, 2);
  EXPECT_THROW(bank.apply_all(cc), InvalidArgument);
  const CompiledCircuit c3(Circuit(3));
  EXPECT_THROW(bank.apply(c3, 2), InvalidArgument);
}
