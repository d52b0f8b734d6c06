// Plan's dense fusion, diagonal runs and greedy cache-blocked stages (issue 11): the register
// dense kernel and the phase-run kernel against the dense reference, and fused, blocked plans
// against gate-by-gate execution on random circuits of every gate kind (controls on |0> and |1>,
// dense k-qubit gates, diagonal runs, swaps, global phase), 2 to 20 qubits, serial and forced
// 2-thread, vector and portable kernels. Tolerance 1e-12 per amplitude; fixed seeds.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/families.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/executor.hpp"
#include "simulator/kernels.hpp"
#include "simulator/plan.hpp"

using namespace qlasim;
using qlasim::families::brickwork;
using qlasim::families::qft;
using namespace qlasim::test_support;

namespace {

// Top-level steps of a plan (describe() indents the ops inside a stage) that are diagonal passes.
int diagonal_passes(const std::string& text) {
  int c = 0;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end - at);
    if (line.rfind("phase", 0) == 0 || line.rfind("diagonal1", 0) == 0 || line.rfind("diagrun", 0) == 0) ++c;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return c;
}

int count_of(const std::string& text, const std::string& word) {
  int c = 0;
  for (std::size_t p = text.find(word); p != std::string::npos; p = text.find(word, p + 1)) ++c;
  return c;
}

// The plan's result on a random state under every path equals gate-by-gate execution.
void expect_plan_matches(const Circuit& c, int n, const PlanOptions& o, ref::RefRng& rng, const std::string& what,
                         const std::vector<Path>& paths = all_paths()) {
  const ref::Vec v = ref::random_state(n, rng);
  const StateVector want = plain_run(c, v, n);
  const Plan plan(c, n, o);
  for (const auto& path : paths) {
    StateVector s = from_vec(v, n);
    plan.run(s, path.parallel);
    ASSERT_LE(max_diff(s, want), kTol) << what << " " << path.name << " block=" << o.block << "/" << o.block_qubits
                                      << " k=" << o.max_fused_qubits << " diag=" << o.diagonal_runs << "\n"
                                      << plan.describe();
  }
}

PlanOptions options(bool block, int b, int k, bool diag = true) {
  PlanOptions o;
  o.block = block;
  o.block_qubits = b;
  o.max_fused_qubits = k;
  o.diagonal_runs = diag;
  return o;
}

// A random gate of any kind with a bias to few qubits (so blocks fill up): the reference's random
// gates (every kind, up to 3 controls with either value, dense gates on up to 3 targets), and
// diagonal runs (cz, cp, crz, mcz, mcp, t, rz), swaps, 2- to 4-qubit dense gates, cx ladders.
Gate biased_gate(int n, ref::RefRng& rng) {
  const int r = ref::random_int(rng, 0, 11);
  const int span = std::min(n, ref::random_int(rng, 0, 1) ? 4 : n);  // often near qubits 0..3
  auto pick = [&](std::vector<int>& qs, int count) {
    while (static_cast<int>(qs.size()) < count) {
      const int q = ref::random_int(rng, 0, span - 1 + (static_cast<int>(qs.size()) >= span ? n - span : 0));
      if (std::find(qs.begin(), qs.end(), q) == qs.end()) qs.push_back(q);
    }
  };
  std::vector<int> qs;
  if (r <= 3 || n < 2) return ref::random_gate(n, rng, std::min(3, n - 1), std::min(3, n));
  if (r <= 6) {
    pick(qs, 2);
    const double a = ref::random_angle(rng);
    switch (r) {
      case 4: return gates::cz(qs[0], qs[1]);
      case 5: return gates::cp(a, qs[0], qs[1]);
      default: return gates::crz(a, qs[0], qs[1]);
    }
  }
  if (r == 7) {
    pick(qs, std::min(n, ref::random_int(rng, 2, 5)));
    const int t = qs.back();
    qs.pop_back();
    std::vector<Qubit> cs(qs.begin(), qs.end());
    return ref::random_int(rng, 0, 1) ? gates::mcz(cs, t) : gates::mcp(ref::random_angle(rng), cs, t);
  }
  if (r == 8) {
    pick(qs, 2);
    return gates::swap(qs[0], qs[1]);
  }
  if (r == 9) {
    pick(qs, 2);
    return gates::cx(qs[0], qs[1]);
  }
  if (r == 10) {
    pick(qs, 1);
    return ref::random_int(rng, 0, 1) ? gates::t(qs[0]) : gates::rz(ref::random_angle(rng), qs[0]);
  }
  pick(qs, std::min(n, ref::random_int(rng, 2, 4)));
  std::vector<Qubit> ts(qs.begin(), qs.end());
  return gates::unitary(ref::random_unitary(static_cast<int>(ts.size()), rng), ts);
}

Circuit biased_circuit(int n, int count, ref::RefRng& rng) {
  Circuit c(n);
  for (int i = 0; i < count; ++i) c.append(biased_gate(n, rng));
  c.add_global_phase(0.25 * ref::random_angle(rng));
  return c;
}



// apply_phase_terms with the one-qubit matrix m on t first, on every path, against the matrix
// applied pair by pair and then every term's factor amplitude by amplitude.
void expect_phase_terms_with_pre(const ref::Vec& v, int n, const std::vector<kernels::PhaseTerm>& terms, int t,
                                 const Amp* m, const std::string& what) {
  const std::uint64_t tbit = std::uint64_t{1} << t;
  ref::Vec want = v;
  for (Eigen::Index i = 0; i < want.size(); ++i) {
    const auto j = static_cast<std::uint64_t>(i);
    if ((j >> t) & 1U) continue;
    const Eigen::Index k = static_cast<Eigen::Index>(j | tbit);
    want(i) = m[0] * v(i) + m[1] * v(k);
    want(k) = m[2] * v(i) + m[3] * v(k);
  }
  for (Eigen::Index i = 0; i < want.size(); ++i)
    for (const auto& term : terms)
      if ((static_cast<std::uint64_t>(i) & term.mask) == term.values) want(i) *= term.factor;
  for (const auto& path : all_paths()) {
    StateVector s = from_vec(v, n);
    kernels::apply_phase_terms(s.data(), n, terms, path.parallel, t, m);
    ASSERT_LE(max_diff(s, want), kTol) << what << ", pre on " << t << ", " << path.name;
  }
}

}  // namespace

TEST(PlanKernels, RegisterDenseMatchesReferenceOnAnyTargetsAndControls) {
  // Every k <= 5 with targets among the lane qubits 0, 1 and above, in random order, with 0 to 2
  // controls of either value on lane and row qubits.
  ref::RefRng rng(1101);
  const int n = 7;
  int checked = 0;
  for (int k = 1; k <= kernels::kMaxRegisterDense; ++k) {
    for (int rep = 0; rep < 24; ++rep) {
      std::vector<int> qs(static_cast<std::size_t>(n));
      for (int q = 0; q < n; ++q) qs[static_cast<std::size_t>(q)] = q;
      std::shuffle(qs.begin(), qs.end(), rng);
      if (rep % 4 == 0) std::sort(qs.begin(), qs.begin() + k);  // sorted targets too
      std::vector<Qubit> targets(qs.begin(), qs.begin() + k);
      std::vector<Control> controls;
      const int c = std::min(n - k, rep % 3);
      for (int j = 0; j < c; ++j) controls.push_back({qs[static_cast<std::size_t>(k + j)], ref::random_int(rng, 0, 1) == 1});
      const Gate g = ref::make_gate(GateKind::Unitary, targets, controls, rng);
      const ref::Vec v = ref::random_state(n, rng);
      const ref::Vec want = ref::apply_gate(g, n, v);
      const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = *g.matrix;
      for (const auto& path : all_paths()) {
        StateVector s = from_vec(v, n);
        kernels::apply_dense(s.data(), n, g.targets, rm.data(), kernels::ControlSet::from(g.controls), path.parallel);
        ASSERT_LE(max_diff(s, want), kTol) << ref::describe(g) << " " << path.name;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 5 * 24 * 4);
}

TEST(PlanKernels, StructuredDenseMatricesMatchThePortableLoop) {
  // The vector dense kernel's cheaper modes: real matrices, and matrices whose entry (r, c) is real
  // for even popcount(r ^ c) and imaginary for odd (rx products with +-1 diagonals between), on
  // every k <= 5 with lane and row targets, with and without controls, against the portable loop
  // (itself checked against the reference above). A general matrix for contrast.
  ref::RefRng rng(1108);
  const int n = 7;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 1; k <= kernels::kMaxRegisterDense; ++k) {
    for (int rep = 0; rep < 9; ++rep) {
      std::vector<int> qs(static_cast<std::size_t>(n));
      for (int q = 0; q < n; ++q) qs[static_cast<std::size_t>(q)] = q;
      std::shuffle(qs.begin(), qs.end(), rng);
      const std::vector<int> targets(qs.begin(), qs.begin() + k);
      kernels::ControlSet cs;
      if (rep % 3 == 2 && k < n) {
        cs.mask = std::uint64_t{1} << qs[static_cast<std::size_t>(k)];
        cs.values = (rep & 1) ? cs.mask : 0;
      }
      const std::size_t dim = std::size_t{1} << k;
      std::vector<Amp> m(dim * dim);
      for (std::size_t r = 0; r < dim; ++r)
        for (std::size_t c = 0; c < dim; ++c) {
          const double x = u(rng), y = u(rng);
          const bool odd = (std::popcount(r ^ c) & 1) != 0;
          m[r * dim + c] = rep % 3 == 0 ? Amp(x, 0.0) : (rep % 3 == 1 ? (odd ? Amp(0.0, y) : Amp(x, 0.0)) : Amp(x, y));
        }
      const ref::Vec v = ref::random_state(n, rng);
      StateVector want = from_vec(v, n);
      kernels::apply_dense(want.data(), n, targets, m.data(), cs, with_simd(Parallel::serial(), false));
      for (const auto& path : all_paths()) {
        StateVector s = from_vec(v, n);
        kernels::apply_dense(s.data(), n, targets, m.data(), cs, path.parallel);
        ASSERT_LE(max_diff(s, want), kTol) << "k=" << k << " rep " << rep << " " << path.name;
      }
    }
  }
}

TEST(PlanKernels, PhaseTermsMatchOneByOne) {
  // Terms on the low 8 bits only, on high bits only, mixed with one or several low bits, the empty
  // mask (a global factor), on 1 to 11 qubits.
  ref::RefRng rng(1102);
  for (int n : {1, 2, 5, 8, 9, 11}) {
    for (int rep = 0; rep < 6; ++rep) {
      std::vector<kernels::PhaseTerm> terms;
      const int count = ref::random_int(rng, 1, 30);
      for (int t = 0; t < count; ++t) {
        std::uint64_t mask = 0;
        const int bits = ref::random_int(rng, 0, std::min(n, 4));
        for (int b = 0; b < bits; ++b) mask |= std::uint64_t{1} << ref::random_int(rng, 0, n - 1);
        const std::uint64_t values = mask & static_cast<std::uint64_t>(rng());
        terms.push_back({mask, values, std::polar(1.0, ref::random_angle(rng))});
      }
      const ref::Vec v = ref::random_state(n, rng);
      ref::Vec want = v;
      for (Eigen::Index i = 0; i < want.size(); ++i)
        for (const auto& t : terms)
          if ((static_cast<std::uint64_t>(i) & t.mask) == t.values) want(i) *= t.factor;
      for (const auto& path : all_paths()) {
        StateVector s = from_vec(v, n);
        kernels::apply_phase_terms(s.data(), n, terms, path.parallel);
        ASSERT_LE(max_diff(s, want), kTol) << "n=" << n << " rep " << rep << " " << path.name;
      }
      // With a one-qubit matrix first, in the same pass (targets inside and above the 256-amplitude
      // blocks): a complex matrix and a real one (kept real by the kernel, with the blocks' scalars
      // applied after the tables), with the random terms and with terms that all need the target
      // set (a QFT's run: no factor where it is 0) or all need it clear.
      const int t = ref::random_int(rng, 0, n - 1);
      const ref::Mat u = ref::random_unitary(1, rng);
      const double th = ref::random_angle(rng);
      const Amp complex_m[4] = {u(0, 0), u(0, 1), u(1, 0), u(1, 1)};
      const Amp real_m[4] = {std::cos(th), -std::sin(th), std::sin(th), std::cos(th)};
      const std::uint64_t tbit = std::uint64_t{1} << t;
      std::vector<kernels::PhaseTerm> need_set = terms, need_clear = terms;
      for (auto& term : need_set) term.mask |= tbit, term.values |= tbit;
      for (auto& term : need_clear) term.mask |= tbit, term.values &= ~tbit;
      // Terms on t and one other qubit each, t set or clear (cp(t, j) ladders, both orientations
      // of a QFT): above the block they scale the halves of a block, below they fill its table.
      std::vector<kernels::PhaseTerm> pairs;
      for (int j = 0; j < n; ++j) {
        if (j == t) continue;
        const std::uint64_t jb = std::uint64_t{1} << j;
        pairs.push_back({tbit | jb, tbit | jb, std::polar(1.0, ref::random_angle(rng))});
        if (j % 3 == 0) pairs.push_back({tbit | jb, jb, std::polar(1.0, ref::random_angle(rng))});
      }
      for (const Amp* m : {complex_m, real_m})
        for (const auto* ts : {&terms, &need_set, &need_clear, &pairs})
          expect_phase_terms_with_pre(v, n, *ts, t, m,
                                      "n=" + std::to_string(n) + " rep " + std::to_string(rep) + " " +
                                          (m == real_m ? "real" : "complex") + " terms " +
                                          (ts == &terms ? "random" : ts == &need_set ? "need set" : ts == &pairs ? "pairs" : "need clear"));
    }
  }
}

// Every path of the kernel's one-qubit target with fixed terms: targets on a lane (0, 1), inside
// the 256-amplitude blocks (3, 7) and above them (8, 10, 11); halves (terms on t and one qubit above
// the blocks), a table (terms on t and a qubit below 8), and patterns on other high bits, some
// several (the blocks are then visited with those bits varying slowest), at 11 and 12 qubits.
TEST(PlanKernels, PhaseRunTargetsHalvesAndPatternsMatchOneByOne) {
  ref::RefRng rng(1105);
  const ref::Mat u = ref::random_unitary(1, rng);
  const double r = 1.0 / std::sqrt(2.0);
  const Amp complex_m[4] = {u(0, 0), u(0, 1), u(1, 0), u(1, 1)}, hadamard[4] = {r, r, r, -r};
  auto b = [](int q) { return std::uint64_t{1} << q; };
  for (int n : {11, 12})
    for (int t : {0, 1, 3, 7, 8, 10, 11}) {
      if (t >= n) continue;
      std::vector<kernels::PhaseTerm> terms;
      auto add = [&](std::uint64_t mask, std::uint64_t values) {
        terms.push_back({mask, values, std::polar(1.0, ref::random_angle(rng))});
      };
      for (int j = 0; j < n; ++j)
        if (j != t) add(b(t) | b(j), b(t) | b(j));  // halves above 8, a table below
      add(b(t) | b(9), b(9));                        // the half with t clear
      const int lo = t == 2 ? 4 : 2, hi = t == 9 ? 10 : 9;
      add(b(lo) | b(hi), b(lo) | b(hi));                     // patterns on bits other than t
      add(b(lo + 1) | b(hi) | b(n - 1), b(lo + 1) | b(n - 1));
      if (t != 5) add(b(5) | b(n - 2), b(5) | b(n - 2));
      const ref::Vec v = ref::random_state(n, rng);
      for (const Amp* m : {complex_m, hadamard})
        expect_phase_terms_with_pre(v, n, terms, t, m,
                                    "n=" + std::to_string(n) + " t=" + std::to_string(t) +
                                        (m == hadamard ? " hadamard" : " complex"));
    }
}

TEST(PlanFusion, RandomCircuitsOfEveryKindMatchGateByGate) {
  // 2 to 12 qubits, whole-state plans and tiled ones (tiles of 5..7 qubits so that the greedy
  // stages gather high qubits), the cost model's k and every fixed k, with and without runs.
  ref::RefRng rng(1103);
  for (int n : {2, 3, 4, 6, 9, 12}) {
    for (int rep = 0; rep < 3; ++rep) {
      const Circuit c = biased_circuit(n, 50 + 10 * rep, rng);
      const std::string what = "n=" + std::to_string(n) + " rep " + std::to_string(rep);
      expect_plan_matches(c, n, options(false, 15, 0), rng, what);
      expect_plan_matches(c, n, options(true, 5 + rep, 0), rng, what);
      for (int k = 1; k <= kernels::kMaxRegisterDense; ++k)
        expect_plan_matches(c, n, options(n > 6, 6, k, k % 2 == 0), rng, what);
    }
  }
}

TEST(PlanFusion, LargeRegistersMatchGateByGate) {
  // Few and big: 16 and 20 qubits with 15- and 12-qubit tiles (the greedy stages and tile
  // gathers of real sizes), serial vector path and forced 2 threads with both kernel sets.
  ref::RefRng rng(1104);
  const std::vector<Path> paths = {{"forced2/simd", with_simd(Parallel::forced(2), true)},
                                        {"serial/scalar", with_simd(Parallel::serial(), false)}};
  expect_plan_matches(biased_circuit(16, 120, rng), 16, options(true, 12, 0), rng, "n=16", paths);
  expect_plan_matches(biased_circuit(20, 100, rng), 20, options(true, 15, 0), rng, "n=20", paths);
  expect_plan_matches(qft(20), 20, options(true, 15, 0), rng, "qft n=20", paths);
}

TEST(PlanFusion, BrickworkFoldsEveryCz) {
  // rx on every qubit then cz on alternate pairs: every cz is folded into a fused op (a dense
  // block, or a phase run sharing the pass of the one-qubit gate before it, whichever the cost
  // model finds cheaper), so no cz is an op of its own, in a tile or at the top; two tiles per
  // layer at most. With k = 2 fixed, the blocks are rx rx cz as one 4x4.
  ref::RefRng rng(1105);
  const int n = 14;
  const int layers = 4;
  const Circuit c = brickwork(n, layers);
  const Plan plan(c, n, options(true, 10, 0));
  const std::string d = plan.describe();
  EXPECT_EQ(count_of(d, "phase"), 0) << d;
  EXPECT_EQ(count_of(d, "diagonal1"), 0) << d;
  EXPECT_EQ(diagonal_passes(d), 0) << d;
  const Plan pairs(c, n, options(true, 10, 2));
  EXPECT_GE(count_of(pairs.describe(), "dense"), 2 * layers) << pairs.describe();
  EXPECT_LE(plan.num_passes(), static_cast<std::size_t>(2 * layers)) << d;
  expect_plan_matches(c, n, options(true, 10, 0), rng, "brickwork");
  expect_plan_matches(c, n, options(true, 6, 0), rng, "brickwork");
  expect_plan_matches(c, n, options(false, 15, 0), rng, "brickwork");
}

TEST(PlanFusion, QftDiagonalsRunInFewPasses) {
  // The controlled phases after each H gather into one phase run (a pass each), not one per cp;
  // the final swaps are gathered into the tiles of greedy stages.
  ref::RefRng rng(1106);
  const int n = 12;
  const Circuit c = qft(n);
  const Plan plan(c, n, options(true, 8, 0));
  const std::string d = plan.describe();
  EXPECT_GT(count_of(d, "diagrun"), n / 2) << d;
  EXPECT_LT(count_of(d, "phase"), n) << d;
  EXPECT_EQ(diagonal_passes(d), 0) << d;
  EXPECT_LE(plan.num_passes(), 6U) << d;
  expect_plan_matches(c, n, options(true, 8, 0), rng, "qft");
  expect_plan_matches(c, n, options(true, 8, 0, false), rng, "qft no runs");
  expect_plan_matches(c, n, options(false, 15, 0), rng, "qft untiled");
}

TEST(PlanFusion, PhaseRunsKeepTheirTablesFew) {
  // cz from qubits 0 and 1 (inside the kernel's 256-amplitude blocks) to four qubits above them:
  // one run would need 2^4 tables per pass, so it splits in two runs of two high qubits each. A
  // controlled phase on one low and three high qubits takes two tables only: it and the low cz
  // share one run.
  ref::RefRng rng(1111);
  const int n = 12;
  Circuit spread(n);
  for (int lo : {0, 1})
    for (int q = 8; q < 12; ++q) spread.append(gates::cz(lo, q));
  const std::string d = Plan(spread, n, options(false, 15, 0)).describe();
  EXPECT_EQ(count_of(d, "diagrun"), 2) << d;
  EXPECT_EQ(count_of(d, "x4"), 2) << d;
  expect_plan_matches(spread, n, options(false, 15, 0), rng, "spread");
  Circuit few(n);
  few.append(gates::mcp(0.4, {8, 9, 10}, 0));
  for (int q = 1; q < 7; ++q) few.append(gates::cz(q, q + 1));
  const std::string f = Plan(few, n, options(false, 15, 0)).describe();
  EXPECT_EQ(count_of(f, "diagrun"), 1) << f;
  EXPECT_EQ(count_of(f, "\n"), 1) << f;  // one op in all
  expect_plan_matches(few, n, options(false, 15, 0), rng, "few");
}

TEST(PlanFusion, SwapLayersWiderThanATileRunAsOnePermutation) {
  // A run of uncontrolled swaps whose product is its own inverse and moves more qubits than a tile
  // holds (the QFT's reversal; a layer of disjoint swaps) is one permute pass; a run whose product
  // is a cycle, a narrower one, and one broken by a controlled swap keep their swaps. Every plan
  // matches gate by gate.
  ref::RefRng rng(1110);
  const int n = 14;  // the permutation's tiles (the low 6 qubits and their images) leave qubits out
  auto with_swaps = [&](const std::vector<std::pair<int, int>>& swaps, bool controlled_middle) {
    Circuit c = biased_circuit(n, 30, rng);
    c.append(gates::h(0));  // so that no random swap joins the run
    for (std::size_t i = 0; i < swaps.size(); ++i) {
      Gate g = gates::swap(swaps[i].first, swaps[i].second);
      if (controlled_middle && i == swaps.size() / 2) {
        Qubit free_q = 0;
        while (free_q == swaps[i].first || free_q == swaps[i].second) ++free_q;
        g.controls = {{free_q, true}};
      }
      c.append(g);
    }
    c.append(gates::h(0));
    for (int i = 0; i < 30; ++i) c.append(biased_gate(n, rng));
    return c;
  };
  std::vector<std::pair<int, int>> reversal, layer, cycle, narrow;
  for (int q = 0; q < n / 2; ++q) reversal.emplace_back(q, n - 1 - q);
  for (int q = 0; q < 7; ++q) layer.emplace_back(q, q + 7);  // disjoint: 0-7, 1-8, ..., 6-13
  for (int q = 0; q + 1 < n; ++q) cycle.emplace_back(q, q + 1);  // a cycle through every qubit
  narrow = {{0, 5}, {1, 4}};
  struct Case {
    const char* what;
    Circuit c;
    int permutes;
  };
  const Case cases[] = {{"reversal", with_swaps(reversal, false), 1},
                        {"layer", with_swaps(layer, false), 1},
                        {"cycle", with_swaps(cycle, false), 0},
                        {"narrow", with_swaps(narrow, false), 0},
                        {"controlled in the middle", with_swaps(reversal, true), 0}};
  for (const Case& k : cases) {
    const Plan plan(k.c, n, options(true, 8, 0));
    EXPECT_EQ(count_of(plan.describe(), "permute"), k.permutes) << k.what << "\n" << plan.describe();
    expect_plan_matches(k.c, n, options(true, 8, 0), rng, k.what);
    expect_plan_matches(k.c, n, options(true, 6, 0), rng, k.what);
  }
  // The QFT's reversal at a real size: 20 qubits, 15-qubit tiles.
  const Plan plan(qft(20), 20, options(true, 15, 0));
  EXPECT_EQ(count_of(plan.describe(), "permute"), 1) << plan.describe();
}

TEST(PlanFusion, SinglyControlledGatesJoinSequences) {
  // One-qubit gates with one control (cx, cz, cp, ch, crx; controls on |0> and |1>, on qubits 0
  // and 1 or higher) between uncontrolled ones on a few qubits become gates of register sequences
  // ("c" counts a sequence's controlled gates); two controls do not. So do SWAPs of two qubits >= 2
  // ("s"), which relabel the sequence's rows; a SWAP with qubit 0 stays a pass. Every plan matches
  // gate by gate.
  ref::RefRng rng(1112);
  const int n = 12;
  Circuit c(n);
  const double a = 0.37;
  for (int layer = 0; layer < 3; ++layer) {
    for (int q = 0; q < 5; ++q) c.append(gates::rx(a + q, q));
    c.append(gates::swap(2, 4));
    c.append(gates::cx(0, 3));
    c.append(gates::cz(2, 4));
    c.append(gates::cp(0.9, 4, 1));
    Gate ch = gates::h(2);
    ch.controls = {{3, false}};
    c.append(ch);
    Gate crx = gates::rx(1.1, 0);
    crx.controls = {{1, true}};
    c.append(crx);
    c.append(gates::ccx(0, 1, 2));
    c.append(gates::swap(0, 3));
    c.append(gates::h(1));
  }
  for (bool block : {false, true}) {
    const PlanOptions o = options(block, 8, 1);
    const Plan plan(c, n, o);
    const std::string d = plan.describe();
    EXPECT_GE(count_of(d, "sequence"), 1) << d;
    EXPECT_NE(d.find("] c"), std::string::npos) << "a sequence with controlled gates\n" << d;
    EXPECT_EQ(count_of(d, "x [2] c2"), 3) << "each Toffoli stays an op of its own\n" << d;
    if (!block) {
      EXPECT_EQ(count_of(d, " s1"), 3) << "each swap(2, 4) in a sequence\n" << d;
      EXPECT_EQ(count_of(d, "swap [0,3]") + count_of(d, "swap [3,0]"), 3) << d;
    }
    expect_plan_matches(c, n, o, rng, block ? "tiled" : "whole state");
  }
  for (int rep = 0; rep < 4; ++rep)
    expect_plan_matches(biased_circuit(n, 80, rng), n, options(true, 7, 1), rng, "biased, k = 1");
}

TEST(PlanFusion, DiagonalsWaitForTheNextGateOnTheirQubits) {
  // An H layer before a QFT (the CLI's circuit): the first ladder's cp on qubit j follows the
  // layer's H on j, so each H would be folded into a run of its one cp (a pass per H). The cps
  // move past the later H's on other qubits instead: the layer runs as sequences, the ladder as
  // one run, and the QFT's own H's are folded into their ladders as before.
  ref::RefRng rng(1109);
  const int n = 12;
  Circuit c(n);
  for (int q = 0; q < n; ++q) c.append(gates::h(q));
  c.compose(qft(n));
  const Plan plan(c, n, options(true, 8, 0));
  const std::string d = plan.describe();
  EXPECT_GE(count_of(d, "sequence"), 2) << d;
  EXPECT_LE(count_of(d, "diagrun"), n + 1) << d;
  expect_plan_matches(c, n, options(true, 8, 0), rng, "h layer + qft");
  expect_plan_matches(c, n, options(false, 15, 0), rng, "h layer + qft untiled");
  // Diagonals that wait on other qubits' gates, with conditioned (outside-tile) controls.
  Circuit w(n);
  for (int rep = 0; rep < 3; ++rep) {
    for (int q = 0; q < n; ++q) w.append(gates::ry(0.3 + 0.1 * q, q)).append(gates::cp(0.7, q, (q + 5) % n));
    w.append(gates::mcz({1, 9}, 10)).append(gates::cx(10, 2)).append(gates::rz(0.4, 11));
  }
  expect_plan_matches(w, n, options(true, 8, 0), rng, "waiting diagonals");
  expect_plan_matches(w, n, options(true, 6, 0), rng, "waiting diagonals");
  expect_plan_matches(w, n, options(false, 15, 0), rng, "waiting diagonals untiled");
}

TEST(PlanFusion, GatesOnHighQubitsRunInTiles) {
  // Gates on the top qubits only (swaps and dense gates among them): the greedy stage gathers
  // them into one tile, so the plan is one pass.
  ref::RefRng rng(1107);
  const int n = 12;
  Circuit c(n);
  for (int rep = 0; rep < 6; ++rep) {
    c.append(gates::swap(11, 8)).append(gates::h(10)).append(gates::cx(9, 11));
    c.append(gates::unitary(ref::random_unitary(2, rng), {10, 8}));
  }
  const Plan plan(c, n, options(true, 8, 0));
  EXPECT_EQ(plan.num_passes(), 1U) << plan.describe();
  expect_plan_matches(c, n, options(true, 8, 0), rng, "high");
}

TEST(PlanFusion, ConjugatedBasisPhasesRunAsReflections) {
  // Grover's iterations and random conjugations (A and B independent, so C = B A remains; the
  // phase on a random basis state with a random angle) against gate by gate, whole-state and
  // tiled, every path; each plan has the reflections it should.
  ref::RefRng rng(1107);
  for (int n : {kMinReflectQubits, 11, 12, 13, 16}) {
    const std::uint64_t marked = static_cast<std::uint64_t>(ref::random_int(rng, 0, (1 << n) - 1));
    const Circuit g = families::grover(n, marked, 3);
    for (const PlanOptions& o : {options(false, 15, 0), options(true, 8, 0)}) {
      EXPECT_EQ(count_of(Plan(g, n, o).describe(), "reflect"), 3) << n << "\n" << Plan(g, n, o).describe();
      expect_plan_matches(g, n, o, rng, "grover n=" + std::to_string(n));
    }
    for (int rep = 0; rep < 3; ++rep) {
      // A on all or all but `rep` qubits; B: A^-1 on n - 1 - rep of them, then 1 + rep fresh ones
      // (C = B A not the identity there), and a global phase (folded into qubit 0's A).
      const std::uint64_t b = static_cast<std::uint64_t>(ref::random_int(rng, 0, (1 << n) - 1));
      Circuit c = ref::conjugated_phase(n, b, ref::random_angle(rng), n - rep, n - 1 - rep, 1 + rep, rng);
      c.add_global_phase(0.3 * (rep + 1));
      for (const PlanOptions& o : {options(false, 15, 0), options(true, 8, 0)}) {
        EXPECT_EQ(count_of(Plan(c, n, o).describe(), "reflect"), 1) << n << " rep " << rep;
        expect_plan_matches(c, n, o, rng, "conjugated phase n=" + std::to_string(n));
      }
    }
  }
}

TEST(PlanFusion, ReflectionsOnlyWhereBothSidesHaveLayers) {
  // A layer on fewer than half the qubits on one side, B A the identity on fewer than half,
  // too few qubits, or the option off: no reflection (and the same result).
  ref::RefRng rng(1108);
  const int n = 12;
  const Circuit thin = ref::conjugated_phase(n, 5, 0.7, n, n / 2 - 1, 0, rng);
  EXPECT_EQ(count_of(Plan(thin, n, options(true, 8, 0)).describe(), "reflect"), 0);
  expect_plan_matches(thin, n, options(true, 8, 0), rng, "thin");
  const Circuit uncancelled = ref::conjugated_phase(n, 5, 0.7, n, n / 2 - 1, n / 2 + 1, rng);
  EXPECT_EQ(count_of(Plan(uncancelled, n, options(true, 8, 0)).describe(), "reflect"), 0);
  expect_plan_matches(uncancelled, n, options(true, 8, 0), rng, "uncancelled");
  const Circuit small = families::grover(kMinReflectQubits - 1, 3, 2);
  EXPECT_EQ(count_of(Plan(small, kMinReflectQubits - 1, options(false, 15, 0)).describe(), "reflect"), 0);
  PlanOptions off = options(true, 8, 0);
  off.reflections = false;
  const Circuit g = families::grover(n, 9, 2);
  EXPECT_EQ(count_of(Plan(g, n, off).describe(), "reflect"), 0);
  expect_plan_matches(g, n, off, rng, "reflections off");
}

TEST(PlanFusion, RejectsBadFusionWidth) {
  Circuit c(3);
  c.append(gates::h(0));
  for (int k : {-1, kernels::kMaxRegisterDense + 1}) {
    PlanOptions o;
    o.max_fused_qubits = k;
    try {
      Plan bad(c, 3, o);
      ADD_FAILURE() << "max_fused_qubits " << k << " accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()), "Plan: max_fused_qubits is " + std::to_string(k) +
                                           ", allowed 0 (cost model) or 1.." +
                                           std::to_string(kernels::kMaxRegisterDense));
    }
  }
}
