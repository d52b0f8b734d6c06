// Export and re-import: random circuits keep their unitary (exactly through 3.0, up to global
// phase through 2.0), and the 2.0 text uses nothing but qelib1.inc gates.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>

#include "circuit/error.hpp"
#include "circuit/qasm/qasm.hpp"
#include "reference/dense_reference.hpp"
#include "test_helpers.hpp"

using namespace qlasim;
using namespace qasm_test;

namespace {

// The operator of `back` restricted to its first n qubits with any extra (ancilla) qubits in |0>
// (ancillas are the highest qubits, so that block is the top-left 2^n x 2^n corner).
Mat restricted(const Circuit& back, int n) {
  const Mat u = ref::circuit_operator(back);
  return u.topLeftCorner(1L << n, 1L << n);
}

// Every gate name a 2.0 text uses, which must all be qelib1.inc names.
void expect_only_qelib1(const std::string& text) {
  static const std::set<std::string> allowed = {"u3", "u2", "u1", "cx", "id", "x", "y", "z", "h", "s", "sdg", "t",
                                                "tdg", "rx", "ry", "rz", "cz", "cy", "ch", "ccx", "crz", "cu1",
                                                "cu3", "swap", "cswap", "sx"};
  std::istringstream in(text);
  std::string line;
  const std::regex head(R"(^(if\([a-z0-9]+==[0-9]+\) )?([a-z0-9]+))");
  while (std::getline(in, line)) {
    if (line.empty() || line.rfind("OPENQASM", 0) == 0 || line.rfind("include", 0) == 0 || line.rfind("qreg", 0) == 0 ||
        line.rfind("creg", 0) == 0 || line.rfind("//", 0) == 0)
      continue;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, head)) << line;
    const std::string name = m[2];
    if (name == "measure" || name == "reset" || name == "barrier") continue;
    EXPECT_TRUE(allowed.count(name)) << "not a qelib1.inc gate: " << line;
  }
}

}  // namespace

TEST(QasmRoundTrip, RandomCircuitsThroughQasm3AreExact) {
  ref::RefRng rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 1 + trial % 5;
    Circuit c = ref::random_circuit(n, 25, rng, 3);
    c.add_global_phase(ref::random_angle(rng));
    const std::string text = qasm::to_qasm3(c);
    const Circuit back = qasm::parse(text, "roundtrip.qasm");
    ASSERT_GE(back.num_qubits(), n);
    EXPECT_LT(diff(restricted(back, n), ref::circuit_operator(c)), 1e-9) << text;
  }
}

TEST(QasmRoundTrip, RandomCircuitsThroughQasm2AreEqualUpToGlobalPhase) {
  ref::RefRng rng(12);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 1 + trial % 5;
    const Circuit c = ref::random_circuit(n, 20, rng, 3);
    const std::string text = qasm::to_qasm2(c);
    expect_only_qelib1(text);
    const Circuit back = qasm::parse(text, "roundtrip.qasm");
    ASSERT_GE(back.num_qubits(), n);
    EXPECT_LT(diff_up_to_phase(restricted(back, n), ref::circuit_operator(c)), 1e-9) << text;
  }
}

TEST(QasmRoundTrip, NamedGatesComeBackIdenticalThroughQasm3) {
  // Gates with a 3.0 name of their own read back as the very same Gate values (parameters exact).
  ref::RefRng rng(13);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 2 + trial % 4;
    Circuit c(n, n);
    for (int i = 0; i < 30; ++i) {
      Gate g = ref::random_gate(n, rng, 3);
      if (g.kind == GateKind::Unitary || g.kind == GateKind::U2) continue;
      c.append(g);
    }
    c.append(gates::measure(0, 0));
    Gate cond = gates::x(n - 1);
    cond.condition = Condition{0, n, 1};
    c.append(cond);
    c.append(gates::reset(0));
    c.append(gates::barrier({}));
    const Circuit back = qasm::parse(qasm::to_qasm3(c));
    EXPECT_EQ(back, c) << qasm::to_qasm3(c);
  }
}

TEST(QasmRoundTrip, ConditionsSplitTheClassicalBitsIntoRegisters) {
  Circuit c(2, 5);
  Gate a = gates::x(0);
  a.condition = Condition{0, 2, 3};
  Gate b = gates::h(1);
  b.condition = Condition{3, 1, 1};
  c.append(gates::measure(0, 4)).append(a).append(b);
  const std::string text = qasm::to_qasm2(c);
  EXPECT_NE(text.find("creg c0[2];\ncreg c1[1];\ncreg c2[1];\ncreg c3[1];\n"), std::string::npos) << text;
  EXPECT_NE(text.find("if(c0==3) x q[0];"), std::string::npos) << text;
  EXPECT_NE(text.find("if(c2==1) h q[1];"), std::string::npos) << text;
  EXPECT_EQ(qasm::parse(text), c);
  EXPECT_EQ(qasm::parse(qasm::to_qasm3(c)), c);
  Gate overlapping = gates::z(0);
  overlapping.condition = Condition{1, 2, 0};
  c.append(overlapping);
  EXPECT_THROW(qasm::to_qasm2(c), InvalidArgument);
}

TEST(QasmRoundTrip, ParametersPrintExactly) {
  EXPECT_EQ(qasm::format_angle(ref::kPi), "pi");
  EXPECT_EQ(qasm::format_angle(-ref::kPi / 2), "-pi/2");
  EXPECT_EQ(qasm::format_angle(3 * ref::kPi / 4), "3*pi/4");
  EXPECT_EQ(qasm::format_angle(0.1), "0.1");
  EXPECT_EQ(qasm::format_angle(1e-5), "1.0e-05");
  EXPECT_EQ(qasm::format_angle(0.0), "0");
  ref::RefRng rng(14);
  for (int i = 0; i < 200; ++i) {
    const double v = ref::random_angle(rng) * std::pow(10.0, ref::random_int(rng, -8, 8));
    const Circuit c = qasm::parse(header2() + "qreg q[1];\nrz(" + qasm::format_angle(v) + ") q[0];\n");
    EXPECT_EQ(c.ops()[0].params[0], v) << qasm::format_angle(v);
  }
}

TEST(QasmRoundTrip, Qasm2DropsTheGlobalPhaseAndSaysSo) {
  Circuit c(1);
  c.append(gates::h(0));
  c.add_global_phase(0.25);
  const std::string text = qasm::to_qasm2(c);
  EXPECT_NE(text.find("// global phase 0.25 dropped"), std::string::npos);
  EXPECT_EQ(qasm::parse(text).global_phase(), 0.0);
  EXPECT_NE(qasm::to_qasm3(c).find("gphase(0.25);"), std::string::npos);
}

// An accumulated phase (a learner's register: 689*pi/13 = 53 pi) is stated modulo 2 pi, in
// [-pi, pi], and one that is a whole number of turns is not mentioned.
TEST(QasmRoundTrip, Qasm2StatesTheDroppedGlobalPhaseModuloTwoPi) {
  Circuit c(1);
  c.append(gates::h(0));
  c.add_global_phase(689 * std::numbers::pi / 13 + 0.5);
  const std::string text = qasm::to_qasm2(c);
  const std::string head = "// global phase ";
  const auto at = text.find(head);
  ASSERT_NE(at, std::string::npos) << text;
  const std::string angle = text.substr(at + head.size(), text.find(' ', at + head.size()) - at - head.size());
  const double v = qasm::parse(header2() + "qreg q[1];\nrz(" + angle + ") q[0];\n").ops()[0].params[0];
  EXPECT_LE(std::abs(v), std::numbers::pi) << text;
  EXPECT_NEAR(std::remainder(v - (53 * std::numbers::pi + 0.5), 2 * std::numbers::pi), 0.0, 1e-12) << text;
  Circuit turns(1);
  turns.add_global_phase(2 * std::numbers::pi);
  EXPECT_EQ(qasm::to_qasm2(turns).find(head), std::string::npos) << qasm::to_qasm2(turns);
  // A pi fraction is reduced in whole numbers, not as a double (whose rounding gave -3.14159...).
  Circuit fraction(1);
  fraction.add_global_phase(689 * std::numbers::pi / 13);
  EXPECT_NE(qasm::to_qasm2(fraction).find(head + "pi dropped"), std::string::npos) << qasm::to_qasm2(fraction);
  EXPECT_EQ(qasm::format_phase(-7 * std::numbers::pi / 4), "pi/4");
  EXPECT_EQ(qasm::format_phase(5 * std::numbers::pi / 2), "pi/2");
  EXPECT_EQ(qasm::format_phase(-std::numbers::pi), "pi");
  EXPECT_EQ(qasm::format_phase(4 * std::numbers::pi), "0");
  EXPECT_EQ(qasm::format_phase(0.25), "0.25");
}

TEST(QasmRoundTrip, ControlledU3IsWrittenSoBothCu3ConventionsAgree) {
  // The writer never emits cu3 (whose control phase differs between the original qelib1.inc and
  // Qiskit's): a controlled u3 becomes u1/cx/u3 only, and reads back exactly.
  Circuit c(2);
  c.append(gates::cu3(0.3, 0.5, -0.9, 0, 1));
  const std::string text = qasm::to_qasm2(c);
  EXPECT_EQ(text.find("cu3"), std::string::npos) << text;
  EXPECT_LT(diff(ref::circuit_operator(qasm::parse(text)), op(2, {0}, {1}, u3(0.3, 0.5, -0.9))), 1e-12);
}

TEST(QasmRoundTrip, ManyControlsAndDenseUnitariesBecomeQelib1Gates) {
  ref::RefRng rng(15);
  Circuit c(5);
  c.append(gates::mcx({0, 1, 2, 3}, 4));
  c.append(gates::controlled(gates::ry(0.4, 2), {{0, false}, {4, true}, {1, false}}));
  c.append(gates::unitary(ref::random_unitary(2, rng), {3, 1}));
  c.append(gates::controlled(gates::unitary(ref::random_unitary(2, rng), {0, 2}), {{4, true}}));
  c.append(gates::mcp(0.7, {0, 1, 2, 3}, 4));
  const std::string text = qasm::to_qasm2(c);
  expect_only_qelib1(text);
  const Circuit back = qasm::parse(text);
  EXPECT_LT(diff_up_to_phase(restricted(back, 5), ref::circuit_operator(c)), 1e-9);
  const Circuit back3 = qasm::parse(qasm::to_qasm3(c));
  EXPECT_LT(diff(restricted(back3, 5), ref::circuit_operator(c)), 1e-9);
}

TEST(QasmRoundTrip, ABarrierOnACircuitWithoutQubitsReadsBack) {
  // A barrier over "all qubits" of a circuit with none has no operand: writing `barrier ;` or
  // `barrier q;` (no q declared) would give text the readers refuse. It orders nothing, so it is
  // left out, and both texts read back as the same empty circuit.
  Circuit c(0, 1);
  c.append(gates::barrier({}));
  for (const std::string& text : {qasm::to_qasm2(c), qasm::to_qasm3(c)}) {
    SCOPED_TRACE(text);
    const Circuit back = qasm::parse(text);
    EXPECT_EQ(back.num_qubits(), 0);
    EXPECT_EQ(back.num_clbits(), 1);
    EXPECT_EQ(text.find("barrier"), std::string::npos);
  }
}

TEST(QasmRoundTrip, AReadThatFailsIsAnErrorNotAnEmptyProgram) {
  // /proc/self/mem opens but reading it fails (EIO): the reader must not take the empty text it
  // got so far as the program. The message names the cause (read()'s errno).
  try {
    qasm::parse_file("/proc/self/mem");
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), std::string("cannot read '/proc/self/mem': ") + std::strerror(EIO));
  }
  // An include that cannot be read is an error at the include, the same in both readers.
  for (const std::string header : {"OPENQASM 2.0;\n", "OPENQASM 3.0;\n"}) {
    try {
      qasm::parse(header + "include \"/proc/self/mem\";\n", "t.qasm");
      ADD_FAILURE() << "no error";
    } catch (const ParseError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("t.qasm:2:9: cannot read '/proc/self/mem': ") + std::strerror(EIO)) << header;
    }
  }
}
