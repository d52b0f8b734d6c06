// Circuit: validation with full messages, compose (with and without a qubit map), inverse,
// is_unitary, and the counts and ASAP depth of hand-made circuits.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/stats.hpp"
#include "circuit/unitary.hpp"

using namespace qlasim;
using Mat = Eigen::MatrixXcd;

namespace {

// The message of the InvalidArgument that appending g to c throws; c must stay unchanged.
std::string append_error(Circuit c, const Gate& g) {
  const Circuit before = c;
  try {
    c.append(g);
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(c, before) << "a failed append must leave the circuit unchanged";
    return e.what();
  }
  return "(no exception)";
}

Gate with_condition(Gate g, int first, int size, std::uint64_t value) {
  g.condition = Condition{first, size, value};
  return g;
}

}  // namespace

TEST(CircuitValidation, QubitOutOfRange) {
  const Circuit c(3);
  EXPECT_EQ(append_error(c, gates::cx(0, 7)), "append: gate 'cx' target: qubit 7 is out of range, allowed 0..2");
  EXPECT_EQ(append_error(c, gates::cx(5, 0)), "append: gate 'cx' control: qubit 5 is out of range, allowed 0..2");
  EXPECT_EQ(append_error(c, gates::x(-1)), "append: gate 'x' target: qubit -1 is out of range, allowed 0..2");
  EXPECT_EQ(append_error(c, gates::mcz({0, 1, 3}, 2)), "append: gate 'mcz' control: qubit 3 is out of range, allowed 0..2");
  EXPECT_EQ(append_error(Circuit(0), gates::h(0)),
            "append: gate 'h' target: qubit 0 is out of range, allowed none (the circuit has none)");
}

TEST(CircuitValidation, RepeatedQubit) {
  const Circuit c(4);
  EXPECT_EQ(append_error(c, gates::cx(1, 1)), "append: gate 'cx' control: qubit 1 appears more than once in one operation");
  EXPECT_EQ(append_error(c, gates::swap(2, 2)), "append: gate 'swap' target: qubit 2 appears more than once in one operation");
  EXPECT_EQ(append_error(c, gates::ccx(0, 0, 3)), "append: gate 'ccx' control: qubit 0 appears more than once in one operation");
  EXPECT_EQ(append_error(c, gates::barrier({1, 2, 1})),
            "append: gate 'barrier' target: qubit 1 appears more than once in one operation");
  EXPECT_EQ(append_error(c, gates::unitary(Mat::Identity(4, 4), {3, 3})),
            "append: gate 'unitary' target: qubit 3 appears more than once in one operation");
}

TEST(CircuitValidation, ParameterCountAndFiniteness) {
  const Circuit c(1);
  Gate extra = gates::rx(0.1, 0);
  extra.params.push_back(0.2);
  EXPECT_EQ(append_error(c, extra), "append: gate 'rx' params: got 2 parameters, needs 1");
  Gate missing = gates::u(1, 2, 3, 0);
  missing.params.pop_back();
  EXPECT_EQ(append_error(c, missing), "append: gate 'u' params: got 2 parameters, needs 3");
  Gate given = gates::h(0);
  given.params = {1.0};
  EXPECT_EQ(append_error(c, given), "append: gate 'h' params: got 1 parameters, needs 0");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(append_error(c, gates::rx(std::nan(""), 0)), "append: gate 'rx' parameter 0: value nan is not finite");
  EXPECT_EQ(append_error(c, gates::u(0, 0, inf, 0)), "append: gate 'u' parameter 2: value inf is not finite");
  EXPECT_EQ(append_error(c, gates::u2(-inf, 0, 0)), "append: gate 'u2' parameter 0: value -inf is not finite");
}

TEST(CircuitValidation, TargetCount) {
  Gate one_target_swap = gates::swap(0, 1);
  one_target_swap.targets.pop_back();
  EXPECT_EQ(append_error(Circuit(2), one_target_swap), "append: gate 'swap' targets: got 1 target qubits, needs 2");
  Gate two_target_x = gates::x(0);
  two_target_x.targets.push_back(1);
  EXPECT_EQ(append_error(Circuit(2), two_target_x), "append: gate 'x' targets: got 2 target qubits, needs 1");
  EXPECT_EQ(append_error(Circuit(2), gates::unitary(Mat::Identity(1, 1), {})), "append: gate 'unitary' targets: no target qubit given");
}

TEST(CircuitValidation, Matrices) {
  const Circuit c(11);
  EXPECT_EQ(append_error(c, gates::unitary(2.0 * Mat::Identity(2, 2), {0})),
            "append: gate 'unitary' matrix: is not unitary: max |U^dagger U - I| = 3, allowed 1e-09");
  EXPECT_EQ(append_error(c, gates::unitary(Mat::Identity(4, 4), {0})),
            "append: gate 'unitary' matrix: is 4x4, needs 2x2 for 1 target qubits");
  EXPECT_EQ(append_error(c, gates::unitary(Mat::Identity(4, 2), {0, 1})),
            "append: gate 'unitary' matrix: is 4x2, needs 4x4 for 2 target qubits");
  Mat nan = Mat::Identity(2, 2);
  nan(0, 1) = std::nan("");
  EXPECT_EQ(append_error(c, gates::unitary(nan, {0})), "append: gate 'unitary' matrix: has a non-finite entry");
  std::vector<Qubit> eleven;
  for (int q = 0; q < 11; ++q) eleven.push_back(q);
  EXPECT_EQ(append_error(c, gates::unitary(Mat::Identity(2, 2), eleven)),
            "append: gate 'unitary' targets: 11 target qubits, allowed at most 10");
  Gate no_matrix = gates::unitary(Mat::Identity(2, 2), {0});
  no_matrix.matrix.reset();
  EXPECT_EQ(append_error(c, no_matrix), "append: gate 'unitary' matrix: no matrix given");
  Gate stray = gates::h(0);
  stray.matrix = std::make_shared<const Mat>(Mat::Identity(2, 2));
  EXPECT_EQ(append_error(c, stray), "append: gate 'h' matrix: only a unitary gate carries a matrix");
  // Within tolerance (1e-9) a slightly perturbed unitary is accepted.
  Mat almost = Mat::Identity(2, 2);
  almost(0, 0) += 1e-11;
  Circuit ok(1);
  EXPECT_NO_THROW(ok.append(gates::unitary(almost, {0})));
}

TEST(CircuitValidation, ClassicalBitsAndNonUnitaryOps) {
  const Circuit c(2, 2);
  EXPECT_EQ(append_error(c, gates::measure(0, 3)),
            "append: gate 'measure' clbit: classical bit 3 is out of range, allowed 0..1");
  EXPECT_EQ(append_error(Circuit(2), gates::measure(0, 0)),
            "append: gate 'measure' clbit: classical bit 0 is out of range, allowed none (the circuit has none)");
  Gate two_bits = gates::measure(0, 0);
  two_bits.clbits.push_back(1);
  EXPECT_EQ(append_error(c, two_bits), "append: gate 'measure' clbits: got 2 classical bits for 1 qubits");
  Gate x_with_bits = gates::x(0);
  x_with_bits.clbits = {0};
  EXPECT_EQ(append_error(c, x_with_bits), "append: gate 'x' clbits: only measure writes classical bits");
  Gate controlled_measure = gates::measure(0, 0);
  controlled_measure.controls = {{1, true}};
  EXPECT_EQ(append_error(c, controlled_measure), "append: gate 'measure' controls: a measure cannot be controlled");
  Gate controlled_reset = gates::reset(0);
  controlled_reset.controls = {{1, true}};
  EXPECT_EQ(append_error(c, controlled_reset), "append: gate 'reset' controls: a reset cannot be controlled");
}

TEST(CircuitValidation, Conditions) {
  const Circuit c(1, 2);
  EXPECT_EQ(append_error(c, with_condition(gates::x(0), 1, 2, 0)),
            "append: gate 'x' condition: classical bits 1..2 are out of range, allowed 0..1");
  EXPECT_EQ(append_error(c, with_condition(gates::x(0), -1, 1, 0)),
            "append: gate 'x' condition: classical bits -1..-1 are out of range, allowed 0..1");
  EXPECT_EQ(append_error(c, with_condition(gates::x(0), 0, 2, 4)),
            "append: gate 'x' condition: value 4 does not fit in 2 bits");
  EXPECT_EQ(append_error(c, with_condition(gates::x(0), 0, 0, 0)),
            "append: gate 'x' condition: width 0 is not allowed, needs 1..64 classical bits");
  EXPECT_EQ(append_error(c, with_condition(gates::x(0), 0, 65, 0)),
            "append: gate 'x' condition: width 65 is not allowed, needs 1..64 classical bits");
  // No integer overflow for a first bit near INT_MAX.
  EXPECT_EQ(append_error(c, with_condition(gates::x(0), std::numeric_limits<int>::max(), 2, 0)),
            "append: gate 'x' condition: classical bits 2147483647..2147483648 are out of range, allowed 0..1");
  Circuit ok(1, 2);
  EXPECT_NO_THROW(ok.append(with_condition(gates::x(0), 0, 2, 3)));
  Circuit wide(1, 64);
  EXPECT_NO_THROW(wide.append(with_condition(gates::x(0), 0, 64, ~std::uint64_t{0})));
}

TEST(CircuitValidation, ConstructorAndGlobalPhase) {
  try {
    Circuit c(-1);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "Circuit: num_qubits is -1, allowed 0..1048576");
  }
  try {
    Circuit c(Circuit::kMaxQubits + 1);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "Circuit: num_qubits is 1048577, allowed 0..1048576");
  }
  try {
    Circuit c(1, -2);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "Circuit: num_clbits is -2, allowed 0..1048576");
  }
  Circuit c(1);
  try {
    c.add_global_phase(std::nan(""));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "add_global_phase: phase is not finite");
  }
  c.add_global_phase(0.5);
  c.add_global_phase(0.25);
  EXPECT_DOUBLE_EQ(c.global_phase(), 0.75);
}

TEST(Circuit, EmptyBarrierMeansEveryQubit) {
  Circuit c(3);
  c.append(gates::barrier({}));
  EXPECT_EQ(c.ops()[0].targets, (std::vector<Qubit>{0, 1, 2}));
}

TEST(CircuitCompose, WithoutMapAppendsQubitForQubit) {
  Circuit a(3, 1), b(2, 1);
  a.append(gates::h(2));
  b.append(gates::cx(0, 1)).append(gates::measure(1, 0));
  b.add_global_phase(0.5);
  a.compose(b);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.ops()[1], gates::cx(0, 1));
  EXPECT_EQ(a.ops()[2], gates::measure(1, 0));
  EXPECT_DOUBLE_EQ(a.global_phase(), 0.5);
  a.compose(a);  // composing with itself doubles it
  EXPECT_EQ(a.size(), 6u);
  EXPECT_EQ(a.ops()[3], gates::h(2));
}

TEST(CircuitCompose, WithMapRelabelsTargetsAndControls) {
  Circuit a(4), b(3);
  b.append(gates::ccx(0, 1, 2)).append(gates::rz(0.3, 1)).append(gates::controlled(gates::h(0), {{2, false}}));
  a.compose(b, {3, 0, 2});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.ops()[0], gates::ccx(3, 0, 2));
  EXPECT_EQ(a.ops()[1], gates::rz(0.3, 0));
  EXPECT_EQ(a.ops()[2], gates::controlled(gates::h(3), {{2, false}}));
}

TEST(CircuitCompose, Errors) {
  Circuit a(3, 1), b(2, 2);
  const Circuit before = a;
  auto message = [&](const Circuit& other, const std::vector<Qubit>& map) {
    try {
      a.compose(other, map);
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(a, before);
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  Circuit b1(2, 1);
  b1.append(gates::h(0)).append(gates::h(1));
  EXPECT_EQ(message(b1, {0}), "compose: qubit map has 1 entries, the circuit has 2 qubits");
  EXPECT_EQ(message(b1, {0, 3}), "compose: qubit map entry 1 is 3, allowed 0..2");
  EXPECT_EQ(message(b1, {-1, 0}), "compose: qubit map entry 0 is -1, allowed 0..2");
  EXPECT_EQ(message(b1, {2, 2}), "compose: qubit map sends qubits 0 and 1 both to qubit 2");
  EXPECT_EQ(message(b, {0, 1}), "compose: the appended circuit has 2 classical bits, allowed at most 1");
  // A circuit with more qubits than the target cannot be composed qubit for qubit.
  try {
    Circuit(2).compose(Circuit(3));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "compose: qubit map entry 2 is 2, allowed 0..1");
  }
}

TEST(CircuitInverse, ReversesAndInvertsEveryGate) {
  Circuit c(3);
  c.append(gates::h(0)).append(gates::s(1)).append(gates::barrier({0, 1})).append(gates::u2(0.1, 0.2, 2));
  c.append(gates::cu3(0.4, 0.5, 0.6, 2, 0)).append(gates::controlled(gates::sx(1), {{0, false}, {2, true}}));
  c.add_global_phase(0.8);
  const Circuit inv = c.inverse();
  ASSERT_EQ(inv.size(), c.size());
  EXPECT_EQ(inv.ops()[0], inverse(c.ops()[5]));
  EXPECT_EQ(inv.ops()[3].kind, GateKind::Barrier);  // the barrier keeps its mirrored place
  EXPECT_EQ(inv.ops()[4].kind, GateKind::Sdg);
  EXPECT_DOUBLE_EQ(inv.global_phase(), -0.8);
  const Mat product = to_unitary(inv) * to_unitary(c);
  EXPECT_LE((product - Mat::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(CircuitInverse, RefusesMeasurementResetAndConditions) {
  Circuit m(1, 1), r(1), k(1, 1);
  m.append(gates::measure(0, 0));
  r.append(gates::reset(0));
  k.append(with_condition(gates::x(0), 0, 1, 1));
  for (const Circuit* c : {&m, &r, &k}) {
    EXPECT_FALSE(c->is_unitary());
    try {
      (void)c->inverse();
      FAIL();
    } catch (const InvalidArgument& e) {
      EXPECT_STREQ(e.what(),
                   "inverse: the circuit measures, resets or is classically conditioned; only unitary circuits invert");
    }
  }
  Circuit b(2);
  b.append(gates::h(0)).append(gates::barrier({}));
  EXPECT_TRUE(b.is_unitary());
}

TEST(CircuitStats, CountsOfAHandMadeCircuit) {
  Circuit c(4, 2);
  c.append(gates::h(0)).append(gates::h(1)).append(gates::cx(0, 1)).append(gates::cx(1, 2));
  c.append(gates::ccx(0, 1, 3)).append(gates::swap(2, 3)).append(gates::cp(0.1, 0, 3));
  c.append(gates::barrier({})).append(gates::unitary(Mat::Identity(4, 4), {1, 2}));
  c.append(gates::mcz({0, 1, 2}, 3)).append(gates::measure(0, 0)).append(gates::reset(1));
  const auto counts = count_ops(c);
  const std::map<std::string, std::size_t> expected = {{"h", 2},    {"cx", 2},   {"ccx", 1},     {"swap", 1},
                                                       {"cp", 1},   {"unitary", 1}, {"mcz", 1}, {"measure", 1},
                                                       {"reset", 1}};
  EXPECT_EQ(counts, expected);  // barriers are not counted
  EXPECT_EQ(gate_count(c), 9u);
  EXPECT_EQ(two_qubit_count(c), 5u);    // cx, cx, swap, cp, unitary on 2
  EXPECT_EQ(multi_qubit_count(c), 7u);  // plus ccx and mcz
  EXPECT_EQ(gate_count(Circuit(3)), 0u);
  EXPECT_TRUE(count_ops(Circuit(3)).empty());
}

TEST(CircuitStats, DepthOfParallelAndSerialGates) {
  Circuit c(3);
  c.append(gates::h(0)).append(gates::h(1)).append(gates::cx(0, 1)).append(gates::x(2));
  EXPECT_EQ(depth(c), 2u);  // h h | cx ; x fits in layer 1
  Circuit chain(4);
  chain.append(gates::cx(0, 1)).append(gates::cx(1, 2)).append(gates::cx(2, 3)).append(gates::h(0));
  EXPECT_EQ(depth(chain), 3u);  // h(0) goes back to layer 2 beside cx(1,2)
  Circuit multi(4);
  multi.append(gates::ccx(0, 1, 2)).append(gates::h(3)).append(gates::cx(2, 3));
  EXPECT_EQ(depth(multi), 2u);  // controls count as qubits of the op
  EXPECT_EQ(depth(Circuit(5)), 0u);
}

TEST(CircuitStats, DepthRespectsBarriers) {
  Circuit without(2), with(2);
  without.append(gates::h(0)).append(gates::h(1));
  with.append(gates::h(0)).append(gates::barrier({})).append(gates::h(1));
  EXPECT_EQ(depth(without), 1u);
  EXPECT_EQ(depth(with), 2u);  // the barrier holds h(1) until h(0) is done
  Circuit partial(3);
  partial.append(gates::h(0)).append(gates::h(0)).append(gates::barrier({0, 1})).append(gates::h(1)).append(gates::h(2));
  EXPECT_EQ(depth(partial), 3u);  // qubit 2 is not behind the barrier
  Circuit only_barriers(2);
  only_barriers.append(gates::barrier({})).append(gates::barrier({0}));
  EXPECT_EQ(depth(only_barriers), 0u);
}

// Classical bits are wires too: measurements into the same bit, and conditions reading a bit,
// are ordered after the op that wrote it (Qiskit's convention for depth with classical wires).
TEST(CircuitStats, DepthWithMeasurementsAndConditions) {
  Circuit same_bit(2, 1);
  same_bit.append(gates::measure(0, 0)).append(gates::measure(1, 0));
  EXPECT_EQ(depth(same_bit), 2u);
  Circuit other_bits(2, 2);
  other_bits.append(gates::measure(0, 0)).append(gates::measure(1, 1));
  EXPECT_EQ(depth(other_bits), 1u);
  Circuit feed_forward(2, 1);
  feed_forward.append(gates::h(0)).append(gates::measure(0, 0)).append(with_condition(gates::x(1), 0, 1, 1));
  EXPECT_EQ(depth(feed_forward), 3u);  // x(1) waits for the measurement through c[0]
  Circuit two_readers(2, 1);
  two_readers.append(with_condition(gates::x(0), 0, 1, 1)).append(with_condition(gates::x(1), 0, 1, 1));
  EXPECT_EQ(depth(two_readers), 2u);
  Circuit wide_condition(3, 3);
  wide_condition.append(gates::measure(2, 2)).append(gates::h(0)).append(with_condition(gates::x(1), 0, 3, 5));
  EXPECT_EQ(depth(wide_condition), 2u);  // c[0..2] includes c[2], written in layer 1
}
