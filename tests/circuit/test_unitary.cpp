// circuit/unitary.cpp (embed, to_unitary, distance_up_to_phase) against the independent dense
// Kronecker reference, and the reference itself against hand-worked cases. Tolerance 1e-12.
#include <gtest/gtest.h>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/unitary.hpp"
#include "reference/dense_reference.hpp"

using namespace qlasim;

namespace {
constexpr double kTol = 1e-12;

// The basis index a permutation-like operator sends `from` to (the row of the one entry of modulus 1).
Eigen::Index image(const ref::Mat& u, Eigen::Index from) {
  Eigen::Index row = -1;
  u.col(from).cwiseAbs().maxCoeff(&row);
  return row;
}
}  // namespace

// Hand-worked cases that pin down the reference's conventions (README: qubit 0 is the least
// significant bit; targets[0] is the least significant bit of a gate matrix's index).
TEST(Reference, HandWorkedCases) {
  EXPECT_EQ(image(ref::full_operator(gates::cx(0, 1), 2), 0b01), 0b11);
  EXPECT_EQ(image(ref::full_operator(gates::cx(1, 0), 2), 0b01), 0b01);
  EXPECT_EQ(image(ref::full_operator(gates::cx(1, 0), 2), 0b10), 0b11);
  EXPECT_EQ(image(ref::full_operator(gates::x(1), 3), 0b000), 0b010);
  EXPECT_EQ(image(ref::full_operator(gates::swap(0, 2), 3), 0b001), 0b100);
  EXPECT_EQ(image(ref::full_operator(gates::controlled(gates::x(0), {{1, false}}), 2), 0b00), 0b01);
  EXPECT_EQ(image(ref::full_operator(gates::controlled(gates::x(0), {{1, false}}), 2), 0b10), 0b10);
  EXPECT_EQ(image(ref::full_operator(gates::ccx(2, 0, 1), 3), 0b101), 0b111);
  EXPECT_EQ(image(ref::full_operator(gates::ccx(2, 0, 1), 3), 0b100), 0b100);
  // Matrix index 1 -> 2 on targets {2, 0}: qubit 2 set -> qubit 0 set.
  ref::Mat m = ref::Mat::Zero(4, 4);
  m(0, 0) = m(2, 1) = m(1, 2) = m(3, 3) = 1.0;
  EXPECT_EQ(image(ref::full_operator(gates::unitary(m, {2, 0}), 3), 0b100), 0b001);
  EXPECT_EQ(image(ref::full_operator(gates::unitary(m, {2, 0}), 3), 0b110), 0b011);
  // A diagonal gate: rz(t) on qubit 1 of 2 multiplies index 2 by e^{it/2} and index 1 by e^{-it/2}.
  const ref::Mat rz = ref::full_operator(gates::rz(0.6, 1), 2);
  EXPECT_LE(std::abs(rz(2, 2) - std::polar(1.0, 0.3)), kTol);
  EXPECT_LE(std::abs(rz(1, 1) - std::polar(1.0, -0.3)), kTol);
  // The reference's base matrices are unitary and the reference's U matches the OpenQASM 3
  // spec's closed form.
  const ref::Mat u = ref::u_matrix(0.7, 0.2, -1.1);
  EXPECT_LE(std::abs(u(0, 1) + std::polar(1.0, -1.1) * std::sin(0.35)), kTol);
  EXPECT_LE(std::abs(u(1, 1) - std::polar(1.0, 0.2 - 1.1) * std::cos(0.35)), kTol);
}

// apply_gate (slices times the block) gives the same as the full operator times the vector.
TEST(Reference, ApplyGateEqualsFullOperator) {
  ref::RefRng rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = ref::random_int(rng, 1, 6);
    const Gate g = ref::random_gate(n, rng, 4, 4);
    const ref::Vec v = ref::random_state(n, rng);
    EXPECT_LE(ref::max_abs_diff(ref::apply_gate(g, n, v), ref::Vec(ref::full_operator(g, n) * v)), kTol)
        << ref::describe(g);
  }
}

// The comparisons can fail: flipping one control value, moving a control or reordering the
// targets of a dense gate changes the reference operator by far more than the tolerance.
TEST(Reference, DistinguishesControlValuesAndPlacements) {
  ref::RefRng rng(6);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 5;
    Gate g = ref::make_gate(GateKind::Unitary, {3, 1}, {{0, true}, {4, false}}, rng);
    const ref::Mat base = ref::full_operator(g, n);
    Gate flipped = g;
    flipped.controls[1].value = true;
    Gate moved = g;
    moved.controls[0].qubit = 2;
    Gate reordered = g;
    reordered.targets = {1, 3};
    for (const Gate* other : {&flipped, &moved, &reordered})
      EXPECT_GT(ref::max_abs_diff(base, ref::full_operator(*other, n)), 1e-3) << ref::describe(*other);
  }
}

TEST(Reference, RandomUnitariesAndStatesAreNormalised) {
  ref::RefRng rng(2);
  for (int k = 1; k <= 5; ++k) {
    const ref::Mat u = ref::random_unitary(k, rng);
    EXPECT_LE(ref::max_abs_diff(u.adjoint() * u, ref::identity(u.rows())), kTol);
    EXPECT_NEAR(ref::random_state(k, rng).norm(), 1.0, kTol);
  }
}

// circuit::embed (index loops) and the reference (Kronecker products) agree on random gates of
// every kind with random controls (|0> and |1>), on 1..6 qubits.
TEST(Unitary, EmbedMatchesReference) {
  ref::RefRng rng(3);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = ref::random_int(rng, 1, 6);
    const Gate g = ref::random_gate(n, rng, 5, 4);
    EXPECT_LE(ref::max_abs_diff(embed(g, n), ref::full_operator(g, n)), kTol) << "n=" << n << " " << ref::describe(g);
  }
}

TEST(Unitary, ToUnitaryMatchesReference) {
  ref::RefRng rng(4);
  for (int n = 1; n <= 6; ++n) {
    Circuit c = ref::random_circuit(n, 40, rng);
    c.append(gates::barrier({}));
    c.add_global_phase(1.3);
    EXPECT_LE(ref::max_abs_diff(to_unitary(c), ref::circuit_operator(c)), kTol) << "n=" << n;
  }
  EXPECT_EQ(to_unitary(Circuit(0)), ref::identity(1));
}

TEST(Unitary, Limits) {
  try {
    (void)to_unitary(Circuit(13));
    FAIL();
  } catch (const ResourceLimit& e) {
    EXPECT_STREQ(e.what(), "to_unitary: circuit has 13 qubits, allowed at most 12");
  }
  Circuit m(1, 1);
  m.append(gates::measure(0, 0));
  try {
    (void)to_unitary(m);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "to_unitary: the circuit measures, resets or is conditioned; it has no unitary");
  }
  try {
    (void)embed(gates::cx(0, 3), 2);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "embed: gate 'cx' uses qubit 3, allowed 0..1");
  }
  try {
    (void)embed(gates::x(0), 13);
    FAIL();
  } catch (const ResourceLimit& e) {
    EXPECT_STREQ(e.what(), "embed: 13 qubits, allowed 0..12");
  }
  try {
    (void)embed(gates::reset(0), 1);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "embed: 'reset' is not a unitary gate");
  }
}

TEST(Unitary, DistanceUpToPhase) {
  ref::RefRng rng(5);
  const ref::Mat a = ref::random_unitary(3, rng), b = ref::random_unitary(3, rng);
  EXPECT_LE(distance_up_to_phase(std::polar(1.0, 2.1) * a, a), kTol);
  EXPECT_LE(distance_up_to_phase(a, a), kTol);
  EXPECT_GT(distance_up_to_phase(a, b), 0.1);
  EXPECT_GT(distance_up_to_phase(ref::full_operator(gates::z(0), 1), ref::identity(2)), 1.0);
  try {
    (void)distance_up_to_phase(a, ref::identity(2));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "distance_up_to_phase: shapes differ");
  }
}
