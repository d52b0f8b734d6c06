// Executor::run on whole circuits: the README's bit order, long random circuits (unitarity and norm),
// agreement of Executor::run, circuit::to_unitary and the dense reference, measurement, reset and
// classical conditions inside run.
#include <gtest/gtest.h>

#include <cmath>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/unitary.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"

using namespace qlasim;
using qlasim::test_support::both_paths;
using qlasim::test_support::from_vec;
using qlasim::test_support::kTol;
using qlasim::test_support::load;
using qlasim::test_support::to_vec;

namespace {

// The basis index the state is in (exactly one amplitude of modulus 1), or -1.
long basis_index(const StateVector& s) {
  long found = -1;
  for (std::uint64_t i = 0; i < s.size(); ++i) {
    if (std::abs(std::abs(s[i]) - 1.0) < 1e-12) {
      if (found >= 0) return -1;
      found = static_cast<long>(i);
    } else if (std::abs(s[i]) > 1e-12) {
      return -1;
    }
  }
  return found;
}

long run_on_basis(const Gate& g, int n, std::uint64_t index, const Parallel& par = {}) {
  StateVector s(n);
  s.set_basis_state(index);
  Circuit c(n);
  c.append(g);
  Executor(par).run(c, s);
  return basis_index(s);
}

}  // namespace

// README: |q[n-1] ... q[0]> has index sum q[i] 2^i; cx(0, 1) on |01> (index 1) gives |11>
// (index 3); cx(1, 0) leaves it alone.
TEST(BitOrder, CnotControlIsTheFirstArgumentAndQubitZeroIsTheLowBit) {
  for (const auto& path : both_paths()) {
    EXPECT_EQ(run_on_basis(gates::cx(0, 1), 2, 0b01, path.parallel), 0b11);
    EXPECT_EQ(run_on_basis(gates::cx(1, 0), 2, 0b01, path.parallel), 0b01);
    EXPECT_EQ(run_on_basis(gates::cx(1, 0), 2, 0b10, path.parallel), 0b11);
    EXPECT_EQ(run_on_basis(gates::cx(0, 1), 2, 0b10, path.parallel), 0b10);
    EXPECT_EQ(run_on_basis(gates::cx(0, 1), 2, 0b11, path.parallel), 0b01);
    EXPECT_EQ(run_on_basis(gates::cx(1, 0), 2, 0b11, path.parallel), 0b10);
  }
}

TEST(BitOrder, XOnQubitKSetsBitK) {
  for (int k = 0; k < 5; ++k) EXPECT_EQ(run_on_basis(gates::x(k), 5, 0, Parallel::serial()), 1L << k);
  // Toffoli with controls 0 and 2 flips qubit 4 only when bits 0 and 2 are set.
  EXPECT_EQ(run_on_basis(gates::ccx(0, 2, 4), 5, 0b00101), 0b10101);
  EXPECT_EQ(run_on_basis(gates::ccx(0, 2, 4), 5, 0b00001), 0b00001);
  // A |0> control: X on qubit 1 when qubit 0 is 0.
  EXPECT_EQ(run_on_basis(gates::controlled(gates::x(1), {{0, false}}), 2, 0b00), 0b10);
  EXPECT_EQ(run_on_basis(gates::controlled(gates::x(1), {{0, false}}), 2, 0b01), 0b01);
  EXPECT_EQ(run_on_basis(gates::swap(0, 2), 3, 0b001), 0b100);
  EXPECT_EQ(run_on_basis(gates::cswap(1, 0, 2), 3, 0b001), 0b001);
  EXPECT_EQ(run_on_basis(gates::cswap(1, 0, 2), 3, 0b011), 0b110);
}

// README: for a gate on several targets, targets[0] is the least significant bit of its matrix
// index. A permutation matrix on matrix indices 0 -> 0, 1 -> 2, 2 -> 3, 3 -> 1.
TEST(BitOrder, MultiTargetMatrixIndexUsesTargetsZeroAsLowBit) {
  Eigen::MatrixXcd m = Eigen::MatrixXcd::Zero(4, 4);
  m(0, 0) = 1.0;  // matrix index 0 -> 0
  m(2, 1) = 1.0;  // 1 -> 2
  m(3, 2) = 1.0;  // 2 -> 3
  m(1, 3) = 1.0;  // 3 -> 1
  // Targets {2, 0}: matrix bit 0 = qubit 2, bit 1 = qubit 0.
  const Gate g = gates::unitary(m, {2, 0});
  EXPECT_EQ(run_on_basis(g, 3, 0b100), 0b001);  // matrix index 1 -> 2
  EXPECT_EQ(run_on_basis(g, 3, 0b001), 0b101);  // matrix index 2 -> 3
  EXPECT_EQ(run_on_basis(g, 3, 0b101), 0b100);  // matrix index 3 -> 1
  EXPECT_EQ(run_on_basis(g, 3, 0b010), 0b010);  // qubit 1 is not touched
}

TEST(Executor, BellState) {
  Circuit c(2);
  c.append(gates::h(0)).append(gates::cx(0, 1));
  for (const auto& path : both_paths()) {
    StateVector s(2);
    Executor(path.parallel).run(c, s);
    const double r = 1.0 / std::sqrt(2.0);
    EXPECT_NEAR(std::abs(s[0] - r), 0.0, kTol);
    EXPECT_NEAR(std::abs(s[3] - r), 0.0, kTol);
    EXPECT_EQ(s[1], Amp(0.0));
    EXPECT_EQ(s[2], Amp(0.0));
  }
}

// 2000 random gates (every kind, up to 3 controls with random values, dense up to 3 targets) on
// 8 qubits: the state keeps norm 1 (|norm^2 - 1| <= 1e-10), inner products are preserved, the
// inverse circuit brings the state back, and the result matches the reference gate by gate.
TEST(Executor, LongRandomCircuitPreservesNormAndInnerProducts) {
  ref::RefRng rng(2000);
  const int n = 8;
  const Circuit c = ref::random_circuit(n, 2000, rng);
  const ref::Vec v = ref::random_state(n, rng), w = ref::random_state(n, rng);
  ref::Vec expected = v;
  for (const auto& g : c.ops()) expected = ref::apply_gate(g, n, expected);
  for (const auto& path : both_paths()) {
    SCOPED_TRACE(path.name);
    StateVector a = from_vec(v, n), b = from_vec(w, n);
    const Executor ex(path.parallel);
    ex.run(c, a);
    ex.run(c, b);
    EXPECT_NEAR(norm_squared(a), 1.0, 1e-10);
    EXPECT_NEAR(norm_squared(b), 1.0, 1e-10);
    EXPECT_LE(std::abs(to_vec(a).dot(to_vec(b)) - v.dot(w)), 1e-10);
    EXPECT_LE(ref::max_abs_diff(to_vec(a), expected), 1e-10);
    ex.run(c.inverse(), a);
    EXPECT_LE(ref::max_abs_diff(to_vec(a), v), 1e-10);
  }
}

// The operator of a 2000-gate circuit on 8 qubits, column by column from the executor on every
// basis state, is unitary: max |U^dagger U - I| <= 1e-10.
TEST(Executor, LongRandomCircuitIsUnitary) {
  ref::RefRng rng(2001);
  const int n = 8;
  const Circuit c = ref::random_circuit(n, 2000, rng);
  const auto dim = static_cast<Eigen::Index>(1) << n;
  ref::Mat u(dim, dim);
  StateVector s(n);
  const Executor ex(Parallel::serial());
  for (Eigen::Index col = 0; col < dim; ++col) {
    s.set_basis_state(static_cast<std::uint64_t>(col));
    ex.run(c, s);
    u.col(col) = to_vec(s);
  }
  EXPECT_LE(ref::max_abs_diff(u.adjoint() * u, ref::identity(dim)), 1e-10);
}

// Executor::run, circuit::to_unitary and the reference agree on random circuits with barriers and a
// global phase, on 1..6 qubits: to_unitary against the reference's operator (1e-12), and run on every
// basis state against to_unitary's columns, under both paths.
TEST(Executor, RunMatchesToUnitaryAndReference) {
  ref::RefRng rng(77);
  for (int n = 1; n <= 6; ++n) {
    for (int trial = 0; trial < 4; ++trial) {
      Circuit c = ref::random_circuit(n, 30, rng);
      c.append(gates::barrier({}));
      c.compose(ref::random_circuit(n, 10, rng));
      c.add_global_phase(ref::random_angle(rng));
      const ref::Mat u = to_unitary(c);
      ASSERT_LE(ref::max_abs_diff(u, ref::circuit_operator(c)), kTol) << "n=" << n;
      for (const auto& path : both_paths()) {
        StateVector s(n);
        for (Eigen::Index col = 0; col < u.cols(); ++col) {
          s.set_basis_state(static_cast<std::uint64_t>(col));
          Executor(path.parallel).run(c, s);
          EXPECT_LE(ref::max_abs_diff(to_vec(s), ref::Vec(u.col(col))), kTol)
              << "n=" << n << " column " << col << " " << path.name;
        }
      }
    }
  }
}

TEST(Executor, MeasurementsWriteClassicalBits) {
  // |101> measured into c[2], c[0], c[1] (qubit 0 -> c2, qubit 1 -> c0, qubit 2 -> c1).
  Circuit c(3, 3);
  c.append(gates::x(0)).append(gates::x(2));
  c.append(gates::measure(0, 2)).append(gates::measure(1, 0)).append(gates::measure(2, 1));
  for (const auto& path : both_paths()) {
    StateVector s(3);
    Rng rng(3);
    std::vector<std::uint8_t> bits;
    Executor(path.parallel).run(c, s, rng, bits);
    EXPECT_EQ(bits, (std::vector<std::uint8_t>{0, 1, 1}));
    EXPECT_EQ(basis_index(s), 0b101);
  }
}

// Conditions read the classical bits as an integer, bit `first` least significant (OpenQASM 2
// if(c==v)).
TEST(Executor, ConditionsReadClassicalBits) {
  Circuit c(4, 3);
  c.append(gates::x(0)).append(gates::measure(0, 1));  // c = 0b010 = 2
  auto conditioned = [](Gate g, int first, int size, std::uint64_t value) {
    g.condition = Condition{first, size, value};
    return g;
  };
  c.append(conditioned(gates::x(1), 0, 3, 2));  // c == 2: applies
  c.append(conditioned(gates::x(2), 0, 3, 1));  // c == 1: skipped
  c.append(conditioned(gates::x(3), 1, 1, 1));  // c[1] == 1: applies
  c.append(conditioned(gates::measure(3, 0), 0, 2, 2));  // c[0..1] == 2: measures q3 -> c0 = 1
  c.append(conditioned(gates::x(2), 0, 1, 1));  // c[0] == 1 now: applies
  for (const auto& path : both_paths()) {
    StateVector s(4);
    Rng rng(1);
    std::vector<std::uint8_t> bits;
    Executor(path.parallel).run(c, s, rng, bits);
    EXPECT_EQ(basis_index(s), 0b1111) << path.name;
    EXPECT_EQ(bits, (std::vector<std::uint8_t>{1, 1, 0}));
  }
}

// Every run starts from classical bits all 0 (OpenQASM: bits are initialised to zero), even when the
// caller reuses the vector from an earlier run.
TEST(Executor, RunStartsWithClassicalBitsCleared) {
  Circuit c(1, 2);
  Gate g = gates::x(0);
  g.condition = Condition{0, 2, 0};
  c.append(g);
  StateVector s(1);
  Rng rng(1);
  std::vector<std::uint8_t> bits = {1, 1, 1, 1};
  Executor{}.run(c, s, rng, bits);
  EXPECT_EQ(bits, (std::vector<std::uint8_t>{0, 0}));
  EXPECT_EQ(basis_index(s), 1);
}

TEST(Executor, ResetInsideRunReturnsQubitToZero) {
  Circuit c(2, 1);
  c.append(gates::h(0)).append(gates::cx(0, 1)).append(gates::reset(0)).append(gates::measure(0, 0));
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    StateVector s(2);
    Rng rng(seed);
    std::vector<std::uint8_t> bits;
    Executor{}.run(c, s, rng, bits);
    EXPECT_EQ(bits[0], 0);
    EXPECT_NEAR(probability_one(s, 0), 0.0, kTol);
    EXPECT_NEAR(norm_squared(s), 1.0, kTol);
    // Qubit 1 keeps the collapsed Bell value: the state is |00> or |10>.
    const long i = basis_index(s);
    EXPECT_TRUE(i == 0b00 || i == 0b10) << i;
  }
}

TEST(Executor, RejectsCircuitsItCannotRun) {
  StateVector s(2);
  Circuit big(3);
  try {
    Executor{}.run(big, s);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "run: circuit has 3 qubits, the state only 2");
  }
  Circuit m(2, 1);
  m.append(gates::measure(0, 0));
  try {
    Executor{}.run(m, s);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "run: the circuit measures, resets or is conditioned; pass a generator and classical bits");
  }
}

// A smaller circuit runs on a larger state, touching only its qubits.
TEST(Executor, CircuitOnFewerQubitsThanTheState) {
  ref::RefRng rng(8);
  const Circuit c = ref::random_circuit(3, 50, rng);
  const ref::Vec v = ref::random_state(5, rng);
  StateVector s = from_vec(v, 5);
  Executor{}.run(c, s);
  Circuit wide(5);
  wide.compose(c);
  EXPECT_LE(ref::max_abs_diff(to_vec(s), ref::Vec(ref::circuit_operator(wide) * v)), kTol);
}
