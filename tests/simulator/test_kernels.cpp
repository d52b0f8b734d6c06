// The kernels of simulator/kernels.hpp called directly (not through the Executor), each against the
// dense Kronecker reference on random normalised states, for every target/control placement with
// every control value on 1..6 qubits (1..5 with QLASIM_TEST_QUICK=1, see sim_helpers.hpp), under the serial, the forced 2-thread and the serial scalar
// (non-SIMD) path.
// Tolerance: 1e-12 per amplitude (kTol).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <functional>
#include <sstream>

#include "circuit/error.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/kernels.hpp"

using namespace qlasim;
using qlasim::test_support::both_paths;
using qlasim::test_support::kTol;
using qlasim::test_support::load;
using qlasim::test_support::to_vec;

namespace {

const int kMaxN = qlasim::test_support::placement_max_qubits();

std::size_t pow3(int e) {
  std::size_t r = 1;
  for (int i = 0; i < e; ++i) r *= 3;
  return r;
}
// One-qubit placements on 1..kMaxN qubits: n targets, each with 3^(n-1) control sets.
std::size_t one_qubit_placements() {
  std::size_t total = 0;
  for (int n = 1; n <= kMaxN; ++n) total += static_cast<std::size_t>(n) * pow3(n - 1);
  return total;
}
// (mask, values) pairs with values under mask on 1..kMaxN qubits: 3^n for each n.
std::size_t mask_value_pairs() {
  std::size_t total = 0;
  for (int n = 1; n <= kMaxN; ++n) total += pow3(n);
  return total;
}
using KernelCall = std::function<void(Amp* amps, int n, const Parallel& par)>;

struct Tally {
  std::size_t checked = 0, failed = 0;
  std::ostringstream log;
};

// Runs `call` on a random state under both paths and compares with ref::apply_gate(expected_gate).
void check(const KernelCall& call, const Gate& expected_gate, int n, ref::RefRng& rng, Tally& t,
           const std::string& what) {
  const ref::Vec v = ref::random_state(n, rng);
  const ref::Vec expected = ref::apply_gate(expected_gate, n, v);
  static std::vector<StateVector> states;  // one reusable state per size
  while (static_cast<int>(states.size()) <= n) states.emplace_back(static_cast<int>(states.size()));
  StateVector& s = states[static_cast<std::size_t>(n)];
  for (const auto& path : both_paths()) {
    load(s, v);
    call(s.data(), n, path.parallel);
    const double diff = ref::max_abs_diff(to_vec(s), expected);
    ++t.checked;
    if (!(diff <= kTol)) {
      if (t.failed < 8) t.log << "  n=" << n << " " << what << " path " << path.name << ": diff " << diff << "\n";
      ++t.failed;
    }
  }
}

Gate one_qubit_unitary(const ref::Mat& m, Qubit t, std::vector<Control> controls) {
  Gate g = gates::unitary(m, {t});
  g.controls = std::move(controls);
  return g;
}

ref::Mat diag2(Amp d0, Amp d1) {
  ref::Mat m = ref::Mat::Zero(2, 2);
  m(0, 0) = d0;
  m(1, 1) = d1;
  return m;
}

Amp random_phase(ref::RefRng& rng) { return std::polar(1.0, ref::random_angle(rng)); }

}  // namespace

TEST(Kernels, ControlSetMasks) {
  const auto cs = kernels::ControlSet::from({{3, true}, {0, false}, {5, true}});
  EXPECT_EQ(cs.mask, (1u << 3) | 1u | (1u << 5));
  EXPECT_EQ(cs.values, (1u << 3) | (1u << 5));
}

TEST(Kernels, InsertZerosSpreadsACounterAroundFixedBits) {
  // Fixed bits 1 and 3: counter 0b111 -> 0b10101 (bits 0, 2, 4).
  const auto b = kernels::BitPositions::from_mask(0b1010);
  EXPECT_EQ(b.count, 2);
  EXPECT_EQ(b.insert_zeros(0b111), 0b10101u);
  EXPECT_EQ(b.insert_zeros(0), 0u);
  // Every counter value gives a distinct index with the fixed bits clear.
  const auto c = kernels::BitPositions::from_mask(0b100101);
  std::vector<bool> seen(64, false);
  for (std::uint64_t i = 0; i < 8; ++i) {
    const std::uint64_t x = c.insert_zeros(i);
    EXPECT_EQ(x & 0b100101u, 0u);
    ASSERT_LT(x, 64u);
    EXPECT_FALSE(seen[x]);
    seen[x] = true;
  }
}

TEST(Kernels, General2x2EveryPlacement) {
  ref::RefRng rng(11);
  Tally t;
  for (int n = 1; n <= kMaxN; ++n)
    for (Qubit q = 0; q < n; ++q)
      for (const auto& controls : ref::control_choices(n, {q})) {
        const ref::Mat m = ref::random_unitary(1, rng);
        const Amp mm[4] = {m(0, 0), m(0, 1), m(1, 0), m(1, 1)};
        const auto cs = kernels::ControlSet::from(controls);
        check([&](Amp* a, int nn, const Parallel& p) { kernels::apply_1q(a, nn, q, mm, cs, p); },
              one_qubit_unitary(m, q, controls), n, rng, t, "apply_1q " + ref::describe(one_qubit_unitary(m, q, controls)));
      }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
  EXPECT_EQ(t.checked, both_paths().size() * one_qubit_placements());
}

TEST(Kernels, DiagonalBothBranchesEveryPlacement) {
  ref::RefRng rng(12);
  Tally t;
  for (int n = 1; n <= kMaxN; ++n)
    for (Qubit q = 0; q < n; ++q)
      for (const auto& controls : ref::control_choices(n, {q})) {
        const auto cs = kernels::ControlSet::from(controls);
        // d0 != 1 (both halves scaled) and d0 == 1 exactly (only the |1> half touched).
        for (const Amp d0 : {random_phase(rng), Amp(1.0, 0.0)}) {
          const Amp d1 = random_phase(rng);
          const Gate g = one_qubit_unitary(diag2(d0, d1), q, controls);
          check([&](Amp* a, int nn, const Parallel& p) { kernels::apply_diagonal(a, nn, q, d0, d1, cs, p); }, g, n,
                rng, t, "apply_diagonal " + ref::describe(g));
        }
      }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
}

// The phase of one basis state of the masked qubits: every mask and every value pattern under
// it, on 1..6 qubits (3^n patterns), including the empty mask (a global phase) and the full mask
// (a single amplitude, the Grover oracle).
TEST(Kernels, BasisPhaseEveryMaskAndValue) {
  ref::RefRng rng(13);
  Tally t;
  for (int n = 1; n <= kMaxN; ++n) {
    const std::uint64_t dim = std::uint64_t{1} << n;
    for (std::uint64_t mask = 0; mask < dim; ++mask)
      for (std::uint64_t values = 0; values < dim; ++values) {
        if ((values & ~mask) != 0) continue;
        const Amp phase = random_phase(rng);
        Gate g;
        if (mask == 0) {
          g = one_qubit_unitary(diag2(phase, phase), 0, {});
        } else {
          // The lowest masked qubit carries the phase on its value; the others are controls.
          const int low = std::countr_zero(mask);
          std::vector<Control> controls;
          for (int q = low + 1; q < n; ++q)
            if ((mask >> q) & 1U) controls.push_back({q, ((values >> q) & 1U) != 0});
          const bool on_one = ((values >> low) & 1U) != 0;
          g = one_qubit_unitary(on_one ? diag2(1.0, phase) : diag2(phase, 1.0), low, controls);
        }
        check([&](Amp* a, int nn, const Parallel& p) { kernels::apply_basis_phase(a, nn, mask, values, phase, p); },
              g, n, rng, t, "apply_basis_phase mask " + std::to_string(mask) + " values " + std::to_string(values));
      }
  }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
  EXPECT_EQ(t.checked, both_paths().size() * mask_value_pairs());
}

// Touches only the amplitudes it changes: with every qubit in the mask, exactly one entry changes
// (multiplied by i) and every other entry stays bit-identical.
TEST(Kernels, BasisPhaseOnFullMaskTouchesOneAmplitude) {
  for (const auto& path : both_paths()) {
    const int n = 8;
    StateVector s(n);
    for (std::uint64_t i = 0; i < s.size(); ++i) s[i] = Amp(static_cast<double>(i), -1.0);
    const std::uint64_t target = 0b10110101;
    kernels::apply_basis_phase(s.data(), n, s.size() - 1, target, Amp(0.0, 1.0), path.parallel);
    for (std::uint64_t i = 0; i < s.size(); ++i) {
      const Amp before(static_cast<double>(i), -1.0);
      if (i == target)
        EXPECT_EQ(s[i], Amp(1.0, static_cast<double>(i))) << path.name;
      else
        EXPECT_EQ(s[i], before) << "index " << i << " " << path.name;
    }
  }
}

TEST(Kernels, XEveryPlacement) {
  ref::RefRng rng(14);
  Tally t;
  for (int n = 1; n <= kMaxN; ++n)
    for (Qubit q = 0; q < n; ++q)
      for (const auto& controls : ref::control_choices(n, {q})) {
        const auto cs = kernels::ControlSet::from(controls);
        Gate g = gates::x(q);
        g.controls = controls;
        check([&](Amp* a, int nn, const Parallel& p) { kernels::apply_x(a, nn, q, cs, p); }, g, n, rng, t,
              "apply_x " + ref::describe(g));
      }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
}

TEST(Kernels, SwapEveryOrderedPair) {
  ref::RefRng rng(15);
  Tally t;
  for (int n = 2; n <= kMaxN; ++n)
    for (const auto& pair : ref::ordered_choices(n, 2))
      for (const auto& controls : ref::control_choices(n, pair)) {
        const auto cs = kernels::ControlSet::from(controls);
        Gate g = gates::swap(pair[0], pair[1]);
        g.controls = controls;
        check([&](Amp* a, int nn, const Parallel& p) { kernels::apply_swap(a, nn, pair[0], pair[1], cs, p); }, g, n,
              rng, t, "apply_swap " + ref::describe(g));
      }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
}

namespace {
// A random permutation of n qubits that is its own inverse: a random number of disjoint pairs.
std::vector<int> random_involution(int n, ref::RefRng& rng) {
  std::vector<int> order(static_cast<std::size_t>(n)), image(static_cast<std::size_t>(n));
  for (int q = 0; q < n; ++q) order[static_cast<std::size_t>(q)] = image[static_cast<std::size_t>(q)] = q;
  std::shuffle(order.begin(), order.end(), rng);
  const int pairs = ref::random_int(rng, 0, n / 2);
  for (int p = 0; p < pairs; ++p) {
    const int a = order[static_cast<std::size_t>(2 * p)], b = order[static_cast<std::size_t>(2 * p + 1)];
    image[static_cast<std::size_t>(a)] = b;
    image[static_cast<std::size_t>(b)] = a;
  }
  return image;
}
}  // namespace

TEST(Kernels, QubitInvolutionsMatchTheirDefinition) {
  // permute_qubits against the definition (the amplitude at x moves to the index whose bit
  // image[q] is bit q of x) on random states: random disjoint pairs on 1..13 qubits (tiles of
  // the low 6 qubits and their images: one tile, self-mapped tiles, pairs of tiles), the
  // reversal, and pairs among the low qubits only or among the high ones only; serial and a
  // forced 2-thread team. The values must be the input's entries exactly.
  ref::RefRng rng(1201);
  std::vector<std::pair<int, std::vector<int>>> cases;
  for (int n = 1; n <= 13; ++n)
    for (int rep = 0; rep < 4; ++rep) cases.emplace_back(n, random_involution(n, rng));
  for (int n : {7, 12, 13}) {
    std::vector<int> rev(static_cast<std::size_t>(n)), low(rev), high(rev);
    for (int q = 0; q < n; ++q) {
      rev[static_cast<std::size_t>(q)] = n - 1 - q;
      low[static_cast<std::size_t>(q)] = q < 4 ? 3 - q : q;
      high[static_cast<std::size_t>(q)] = q;
    }
    for (int q = 6; q + 1 < n; q += 2) {
      high[static_cast<std::size_t>(q)] = q + 1;
      high[static_cast<std::size_t>(q + 1)] = q;
    }
    for (auto* v : {&rev, &low, &high}) cases.emplace_back(n, *v);
  }
  for (const auto& [n, image] : cases) {
    kernels::check_involution(n, image);  // the generator's own check
    const ref::Vec v = ref::random_state(n, rng);
    for (const Parallel& par : {Parallel::serial(), Parallel::forced(2)}) {
      StateVector s(n);
      load(s, v);
      kernels::permute_qubits(s.data(), n, image, par);
      for (std::uint64_t x = 0; x < s.size(); ++x) {
        std::uint64_t y = 0;
        for (int q = 0; q < n; ++q)
          if ((x >> q) & 1U) y |= std::uint64_t{1} << image[static_cast<std::size_t>(q)];
        ASSERT_EQ(s[y], v(static_cast<Eigen::Index>(x))) << "n=" << n << " x=" << x;
      }
    }
  }
}

TEST(Kernels, QubitPermutationsThatAreNotInvolutionsAreRefused) {
  StateVector s(3);
  const std::vector<int> cycle = {1, 2, 0}, out_of_range = {0, 3, 2}, short_image = {0, 1};
  for (const auto* image : {&cycle, &out_of_range, &short_image})
    EXPECT_THROW(kernels::permute_qubits(s.data(), 3, *image, Parallel::serial()), InvalidArgument);
  try {
    kernels::permute_qubits(s.data(), 3, cycle, Parallel::serial());
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("qubit 0 maps to 1, which maps to 2"), std::string::npos) << e.what();
  }
}

// Permutation kernels move amplitudes without arithmetic: the result is bit-identical to the input
// entries (a multiplication by 1 would also be exact, so this checks values, not instructions).
TEST(Kernels, PermutationsMoveExactValues) {
  ref::RefRng rng(16);
  const int n = 5;
  const ref::Vec v = ref::random_state(n, rng);
  StateVector s(n);
  load(s, v);
  kernels::apply_swap(s.data(), n, 1, 3, {}, Parallel::serial());
  for (std::uint64_t i = 0; i < s.size(); ++i) {
    const std::uint64_t b1 = (i >> 1) & 1U, b3 = (i >> 3) & 1U;
    const std::uint64_t j = (i & ~std::uint64_t{0b1010}) | (b1 << 3) | (b3 << 1);
    EXPECT_EQ(s[i], v(static_cast<Eigen::Index>(j)));
  }
}

TEST(Kernels, DenseOneAndTwoTargetsEveryPlacement) {
  ref::RefRng rng(17);
  Tally t;
  for (int k = 1; k <= 2; ++k)
    for (int n = k; n <= kMaxN; ++n)
      for (const auto& targets : ref::ordered_choices(n, k))
        for (const auto& controls : ref::control_choices(n, targets)) {
          const ref::Mat m = ref::random_unitary(k, rng);
          const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
          const auto cs = kernels::ControlSet::from(controls);
          Gate g = gates::unitary(m, targets);
          g.controls = controls;
          check([&](Amp* a, int nn, const Parallel& p) { kernels::apply_dense(a, nn, targets, rm.data(), cs, p); },
                g, n, rng, t, "apply_dense " + ref::describe(g));
        }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
}

TEST(Kernels, ScaleIsAGlobalPhase) {
  ref::RefRng rng(18);
  Tally t;
  for (int n = 1; n <= kMaxN; ++n) {
    const Amp f = random_phase(rng);
    check([&](Amp* a, int nn, const Parallel& p) { kernels::scale(a, nn, f, p); },
          one_qubit_unitary(diag2(f, f), 0, {}), n, rng, t, "scale");
  }
  EXPECT_EQ(t.failed, 0u) << t.log.str();
}

// Above the default threshold (2^14 indices) the default policy itself runs threaded: a 16-qubit
// state through every kernel once, default policy against serial.
TEST(Kernels, DefaultPolicyAboveThresholdMatchesSerial) {
  ref::RefRng rng(19);
  const int n = 16;
  const ref::Vec v = ref::random_state(n, rng);
  StateVector a(n), b(n);
  load(a, v);
  load(b, v);
  const ref::Mat u1 = ref::random_unitary(1, rng), u3 = ref::random_unitary(3, rng);
  const Amp m[4] = {u1(0, 0), u1(0, 1), u1(1, 0), u1(1, 1)};
  const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r3 = u3;
  const std::vector<int> t3 = {9, 2, 15};
  const kernels::ControlSet cs = kernels::ControlSet::from({{4, false}});
  for (StateVector* s : {&a, &b}) {
    const Parallel p = s == &a ? Parallel{} : Parallel::serial();
    kernels::apply_1q(s->data(), n, 3, m, cs, p);
    kernels::apply_diagonal(s->data(), n, 0, Amp(0.6, 0.8), Amp(0.0, 1.0), {}, p);
    kernels::apply_basis_phase(s->data(), n, 0b1011, 0b1001, Amp(0.0, -1.0), p);
    kernels::apply_x(s->data(), n, 14, cs, p);
    kernels::apply_swap(s->data(), n, 1, 13, {}, p);
    kernels::apply_dense(s->data(), n, t3, r3.data(), cs, p);
    kernels::scale(s->data(), n, Amp(0.0, 1.0), p);
  }
  EXPECT_LE(ref::max_abs_diff(to_vec(a), to_vec(b)), kTol);
}

// Per-kind thresholds (simulator/thresholds.hpp): below a kind's threshold no team, at it a team of
// two, one more doubling per doubling of the state, never more than the policy's threads; fixed
// thresholds (serial, forced, explicit) are left alone.
TEST(ParallelForWork, KindsChooseTheirTeamFromTheirOwnThreshold) {
  if (!have_openmp()) GTEST_SKIP() << "without OpenMP a policy never has more than one thread";
  for (const WorkThreshold& t : kWorkThresholds) {
    SCOPED_TRACE(t.name);
    EXPECT_GE(t.log2_amplitudes, 2);
    EXPECT_LE(t.log2_amplitudes, 40);
    const int at = t.log2_amplitudes;
    const Parallel eight{Parallel::kByWork, 8};
    const Parallel below = eight.for_work(t.work, at - 1);
    EXPECT_FALSE(below.runs_parallel(UINT64_MAX - 2));
    EXPECT_EQ(below.threads, 1);
    const Parallel p0 = eight.for_work(t.work, at), p1 = eight.for_work(t.work, at + 1),
                   p2 = eight.for_work(t.work, at + 2), p9 = eight.for_work(t.work, at + 9);
    EXPECT_TRUE(p0.runs_parallel(1));
    EXPECT_EQ(p0.threads, 2);
    EXPECT_EQ(p1.threads, 4);
    EXPECT_EQ(p2.threads, 8);
    EXPECT_EQ(p9.threads, 8);
    // One thread in the policy: never a team.
    const Parallel one{Parallel::kByWork, 1};
    EXPECT_EQ(one.for_work(t.work, at + 5).threads, 1);
    // The kernel's result: serial below, a team from the threshold on.
    const Parallel two{Parallel::kByWork, 2};
    EXPECT_FALSE(two.for_work(t.work, at - 1).runs_parallel(std::uint64_t{1} << 40));
    // Fixed rules are returned unchanged.
    const Parallel fixed{1024, 3};
    EXPECT_EQ(fixed.for_work(t.work, 30).threshold, 1024u);
    EXPECT_EQ(fixed.for_work(t.work, 30).threads, 3);
    EXPECT_EQ(Parallel::serial().for_work(t.work, 30).threads, 1);
    EXPECT_EQ(Parallel::forced(2).for_work(t.work, 3).threshold, 0u);
    EXPECT_EQ(Parallel::forced(2).for_work(t.work, 3).threads, 2);
  }
  // The table names every kind once, in the enum's order (also a static_assert).
  for (std::size_t i = 0; i < kWorkKinds; ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kWorkThresholds[i].work), i);
    for (std::size_t j = 0; j < i; ++j) EXPECT_STRNE(kWorkThresholds[i].name, kWorkThresholds[j].name);
  }
  // The simd choice travels with the policy.
  Parallel scalar{Parallel::kByWork, 2};
  scalar.simd = false;
  EXPECT_FALSE(scalar.for_work(Work::OneQubit, 30).simd);
  EXPECT_FALSE(scalar.for_work(Work::OneQubit, 3).simd);
}
