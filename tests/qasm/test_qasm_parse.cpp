// OpenQASM import: known circuits and every library gate against matrices written in this file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "circuit/error.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/qasm/standard_gates.hpp"
#include "reference/dense_reference.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"
#include "test_helpers.hpp"

using namespace qlasim;
using namespace qasm_test;

namespace {

Mat unitary_of(const std::string& text) { return ref::circuit_operator(qasm::parse(text)); }

std::vector<cplx> run_state(const Circuit& c) {
  StateVector s(c.num_qubits());
  Executor().run(c, s);
  return {s.amplitudes().begin(), s.amplitudes().end()};
}

}  // namespace

TEST(QasmParse, BellState) {
  const Circuit c = qasm::parse(header2() + "qreg q[2];\ncreg c[2];\nh q[0];\ncx q[0],q[1];\n");
  const auto s = run_state(c);
  const double r = 1 / std::sqrt(2.0);
  EXPECT_NEAR(std::abs(s[0] - r), 0, 1e-12);
  EXPECT_NEAR(std::abs(s[3] - r), 0, 1e-12);
  EXPECT_NEAR(std::abs(s[1]) + std::abs(s[2]), 0, 1e-12);
  EXPECT_LT(diff(ref::circuit_operator(c), op(2, {0}, {1}, X()) * op(2, {}, {0}, H())), 1e-12);
}

TEST(QasmParse, GhzWithBroadcastAndMeasure) {
  const Circuit c = qasm::parse(header2() + "qreg q[4];\ncreg c[4];\nh q[0];\ncx q[0],q[1];\ncx q[1],q[2];\ncx q[2],q[3];\n"
                                            "barrier q;\nmeasure q -> c;\n");
  ASSERT_EQ(c.num_qubits(), 4);
  ASSERT_EQ(c.num_clbits(), 4);
  int measures = 0;
  for (const auto& g : c.ops())
    if (g.kind == GateKind::Measure) {
      EXPECT_EQ(g.targets[0], g.clbits[0]);
      ++measures;
    }
  EXPECT_EQ(measures, 4);
  Circuit body(4);
  for (const auto& g : c.ops())
    if (g.kind != GateKind::Measure) body.append(g);
  const auto s = run_state(body);
  EXPECT_NEAR(std::norm(s[0]), 0.5, 1e-12);
  EXPECT_NEAR(std::norm(s[15]), 0.5, 1e-12);
}

TEST(QasmParse, QftOnFiveQubitsIsTheDft) {
  // Textbook QFT: h on the most significant qubit first, controlled phases, then reverse the order.
  std::string text = header2() + "qreg q[5];\n";
  const int n = 5;
  for (int j = n - 1; j >= 0; --j) {
    text += "h q[" + std::to_string(j) + "];\n";
    for (int k = j - 1; k >= 0; --k)
      text += "cu1(pi/" + std::to_string(1 << (j - k)) + ") q[" + std::to_string(k) + "],q[" + std::to_string(j) + "];\n";
  }
  for (int i = 0; i < n / 2; ++i) text += "swap q[" + std::to_string(i) + "],q[" + std::to_string(n - 1 - i) + "];\n";
  const long dim = 1L << n;
  Mat dft(dim, dim);
  for (long x = 0; x < dim; ++x)
    for (long y = 0; y < dim; ++y)
      dft(y, x) = std::exp(2.0 * kPi * kI * static_cast<double>(x * y) / static_cast<double>(dim)) / std::sqrt(double(dim));
  EXPECT_LT(diff(unitary_of(text), dft), 1e-12);
}

TEST(QasmParse, GroverThreeQubitsFindsMarkedState) {
  // Marked state |101> (index 5); two iterations give sin^2(5 asin(1/sqrt 8)).
  const std::string oracle = "x q[1];\nh q[2];\nccx q[0],q[1],q[2];\nh q[2];\nx q[1];\n";
  const std::string diffusion = "h q;\nx q;\nh q[2];\nccx q[0],q[1],q[2];\nh q[2];\nx q;\nh q;\n";
  const Circuit c = qasm::parse(header2() + "qreg q[3];\nh q;\n" + oracle + diffusion + oracle + diffusion);
  const auto s = run_state(c);
  const double p = std::pow(std::sin(5 * std::asin(1 / std::sqrt(8.0))), 2);
  EXPECT_NEAR(std::norm(s[5]), p, 1e-12);
  for (int i = 0; i < 8; ++i)
    if (i != 5) {
      EXPECT_NEAR(std::norm(s[static_cast<std::size_t>(i)]), (1 - p) / 7, 1e-12);
    }
}

TEST(QasmParse, TeleportationWithIfRecoversTheState) {
  const double t = 1.1, ph = 0.7, l = -0.4;
  const std::string text = header2() +
                           "qreg q[3];\ncreg m0[1];\ncreg m1[1];\n"
                           "u3(1.1,0.7,-0.4) q[0];\n"
                           "h q[1];\ncx q[1],q[2];\n"
                           "cx q[0],q[1];\nh q[0];\n"
                           "measure q[0] -> m0[0];\nmeasure q[1] -> m1[0];\n"
                           "if(m1==1) x q[2];\nif(m0==1) z q[2];\n";
  const Circuit c = qasm::parse(text);
  const Mat psi = u3(t, ph, l).col(0);
  std::map<int, int> branches;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    StateVector s(3);
    Rng rng(seed);
    std::vector<std::uint8_t> bits;
    Executor().run(c, s, rng, bits);
    const int m0 = bits[0], m1 = bits[1];
    ++branches[m0 + 2 * m1];
    const cplx a0 = s[static_cast<std::uint64_t>(m0 + 2 * m1)], a1 = s[static_cast<std::uint64_t>(m0 + 2 * m1 + 4)];
    const cplx overlap = std::conj(psi(0)) * a0 + std::conj(psi(1)) * a1;
    EXPECT_NEAR(std::abs(overlap), 1.0, 1e-12) << "seed " << seed;
  }
  EXPECT_EQ(branches.size(), 4u);  // every correction branch was exercised
}

TEST(QasmParse, UserGatesWithParametersAndNestedCalls) {
  const std::string text = header2() +
                           "gate rot(a, b) x { rz(a) x; ry(b/2 + a) x; }\n"
                           "gate pair(t) x, y { rot(t, 2*t) x; cx x, y; rot(-t, t^2) y; U(t, 0, pi) x; }\n"
                           "qreg q[2];\npair(0.3) q[0], q[1];\npair(-sqrt(2)) q[1], q[0];\n";
  auto pair = [](double t, int x, int y) -> Mat {
    const Mat rot1 = ry(2 * t / 2 + t) * rz(t);
    const Mat rot2 = ry(t * t / 2 + -t) * rz(-t);
    return op(2, {}, {x}, u3(t, 0, kPi)) * op(2, {}, {y}, rot2) * op(2, {x}, {y}, X()) * op(2, {}, {x}, rot1);
  };
  const Mat expected = pair(-std::sqrt(2.0), 1, 0) * pair(0.3, 0, 1);
  EXPECT_LT(diff(unitary_of(text), expected), 1e-12);
}

TEST(QasmParse, ExpressionsFollowPrecedence) {
  // -2^2 = -4, 2^3^2 = 2^9, functions, nested parentheses.
  const Circuit c = qasm::parse(header2() + "qreg q[1];\nrz(-2^2) q[0];\nrz(2^3^2/1000) q[0];\n"
                                            "rz(sin(pi/6)*cos(0)+exp(ln(2))-tan(0)) q[0];\nrz(((1.5e-1))) q[0];\n");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_DOUBLE_EQ(c.ops()[0].params[0], -4.0);
  EXPECT_DOUBLE_EQ(c.ops()[1].params[0], 0.512);
  EXPECT_NEAR(c.ops()[2].params[0], 2.5, 1e-12);
  EXPECT_DOUBLE_EQ(c.ops()[3].params[0], 0.15);
}

TEST(QasmParse, EveryQelib1GateMatchesItsDefinition) {
  const double a = 0.37, b = -1.21, g = 2.05, d = 0.6;
  struct Case {
    std::string call;
    int n;
    Mat expected;
  };
  const Mat sxm = sx();
  std::vector<Case> cases = {
      {"u3(0.37,-1.21,2.05) q[0];", 1, u3(a, b, g)},
      {"u2(-1.21,2.05) q[0];", 1, u3(kPi / 2, b, g)},
      {"u1(0.37) q[0];", 1, phase(a)},
      {"u(0.37,-1.21,2.05) q[0];", 1, u3(a, b, g)},
      {"U(0.37,-1.21,2.05) q[0];", 1, u3(a, b, g)},
      {"p(0.37) q[0];", 1, phase(a)},
      {"u0(1) q[0];", 1, Id()},
      {"id q[0];", 1, Id()},
      {"x q[0];", 1, X()},
      {"y q[0];", 1, Y()},
      {"z q[0];", 1, Z()},
      {"h q[0];", 1, H()},
      {"s q[0];", 1, phase(kPi / 2)},
      {"sdg q[0];", 1, phase(-kPi / 2)},
      {"t q[0];", 1, phase(kPi / 4)},
      {"tdg q[0];", 1, phase(-kPi / 4)},
      {"sx q[0];", 1, sxm},
      {"sxdg q[0];", 1, sxm.adjoint()},
      {"rx(0.37) q[0];", 1, rx(a)},
      {"ry(0.37) q[0];", 1, ry(a)},
      {"rz(0.37) q[0];", 1, rz(a)},
      {"cx q[0],q[1];", 2, op(2, {0}, {1}, X())},
      {"CX q[1],q[0];", 2, op(2, {1}, {0}, X())},
      {"cy q[0],q[1];", 2, op(2, {0}, {1}, Y())},
      {"cz q[0],q[1];", 2, op(2, {0}, {1}, Z())},
      {"ch q[0],q[1];", 2, op(2, {0}, {1}, H())},
      {"csx q[0],q[1];", 2, op(2, {0}, {1}, sxm)},
      {"swap q[0],q[1];", 2, op(2, {0}, {1}, X()) * op(2, {1}, {0}, X()) * op(2, {0}, {1}, X())},
      {"crx(0.37) q[1],q[0];", 2, op(2, {1}, {0}, rx(a))},
      {"cry(0.37) q[0],q[1];", 2, op(2, {0}, {1}, ry(a))},
      {"crz(0.37) q[0],q[1];", 2, op(2, {0}, {1}, rz(a))},
      {"cu1(0.37) q[0],q[1];", 2, op(2, {0}, {1}, phase(a))},
      {"cp(0.37) q[0],q[1];", 2, op(2, {0}, {1}, phase(a))},
      {"cu3(0.37,-1.21,2.05) q[0],q[1];", 2, op(2, {0}, {1}, u3(a, b, g))},
      {"cu(0.37,-1.21,2.05,0.6) q[0],q[1];", 2, op(2, {0}, {1}, std::exp(kI * d) * u3(a, b, g))},
      {"rzz(0.37) q[0],q[1];", 2, op(2, {}, {0, 1}, (Mat(4, 4) << std::exp(-kI * a / 2.0), 0, 0, 0, 0, std::exp(kI * a / 2.0), 0, 0, 0, 0,
                                                     std::exp(kI * a / 2.0), 0, 0, 0, 0, std::exp(-kI * a / 2.0)).finished())},
      {"rxx(0.37) q[0],q[1];", 2,
       std::cos(a / 2) * Mat::Identity(4, 4) - kI * std::sin(a / 2) * op(2, {}, {0}, X()) * op(2, {}, {1}, X())},
      {"ccx q[0],q[1],q[2];", 3, op(3, {0, 1}, {2}, X())},
      {"ccz q[2],q[0],q[1];", 3, op(3, {0, 2}, {1}, Z())},
      {"cswap q[0],q[1],q[2];", 3, op(3, {0, 1}, {2}, X()) * op(3, {0, 2}, {1}, X()) * op(3, {0, 1}, {2}, X())},
      {"c3x q[0],q[1],q[2],q[3];", 4, op(4, {0, 1, 2}, {3}, X())},
      {"c3sqrtx q[3],q[1],q[2],q[0];", 4, op(4, {3, 1, 2}, {0}, sxm)},
      {"c4x q[0],q[1],q[2],q[3],q[4];", 5, op(5, {0, 1, 2, 3}, {4}, X())},
  };
  for (const auto& k : cases) {
    const std::string text = header2() + "qreg q[" + std::to_string(k.n) + "];\n" + k.call + "\n";
    EXPECT_LT(diff(unitary_of(text), k.expected), 1e-12) << k.call;
  }
  // rccx is a Toffoli up to relative phases: the same permutation, entries of modulus 1.
  const Mat r = unitary_of(header2() + "qreg q[3];\nrccx q[0],q[1],q[2];\n");
  EXPECT_LT(diff(r.cwiseAbs().cast<cplx>(), op(3, {0, 1}, {2}, X())), 1e-12);
  // rc3x likewise for three controls: rc3x * c3x^dagger is diagonal with entries of modulus 1,
  // and not all equal (it is not c3x itself up to a global phase).
  const Mat r3 = unitary_of(header2() + "qreg q[4];\nrc3x q[0],q[1],q[2],q[3];\n");
  const Mat rel = r3 * op(4, {0, 1, 2}, {3}, X()).adjoint();
  const Mat phases = rel.diagonal().asDiagonal();
  EXPECT_LT(diff(phases, rel), 1e-12);
  EXPECT_LT(diff(rel.diagonal().cwiseAbs().cast<cplx>(), Mat::Ones(16, 1)), 1e-12);
  double spread = 0.0;
  for (int i = 1; i < 16; ++i) spread = std::max(spread, std::abs(rel(i, i) - rel(0, 0)));
  EXPECT_GT(spread, 0.5);
}

// The standard gate table (circuit/qasm/standard_gates.hpp) says what the readers do: a call of
// each name becomes the gates it lists in each version that defines the name, and is refused by
// the other.
TEST(QasmParse, StandardGatesListWhatACallOfThemBecomes) {
  int in2 = 0, in3 = 0;
  std::string_view previous;
  for (const qasm::StandardGate& g : qasm::standard_gates()) {
    EXPECT_LT(previous, g.name);  // sorted, each name once
    previous = g.name;
    EXPECT_EQ(qasm::find_standard_gate(g.name), &g);
    for (const int version : {2, 3}) {
      const std::string text = standard_call(g, version);
      if (!(version == 2 ? g.in_qasm2 : g.in_qasm3)) {
        EXPECT_THROW(qasm::parse(text), ParseError) << text;
        continue;
      }
      ++(version == 2 ? in2 : in3);
      const Circuit c = qasm::parse(text);
      std::vector<std::string> names;
      for (const Gate& gate : c.ops()) names.push_back(gate.name());
      EXPECT_EQ(names, g.gates) << text;
    }
  }
  EXPECT_EQ(in2, 43 + 2);  // qelib1.inc and the built-in U and CX
  EXPECT_EQ(in3, 32 + 1);  // stdgates.inc and the built-in U
  EXPECT_EQ(qasm::find_standard_gate("hadamard"), nullptr);
  EXPECT_EQ(qasm::find_standard_gate("u3")->gates, std::vector<std::string>{"u"});
  EXPECT_EQ(qasm::find_standard_gate("rzz")->gates, (std::vector<std::string>{"cx", "rz", "cx"}));
}

TEST(QasmParse, ThreeQubitLibraryGatesStayOneOperation) {
  const Circuit c = qasm::parse(header2() + "qreg q[5];\nccx q[0],q[1],q[2];\nc4x q[0],q[1],q[2],q[3],q[4];\n");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.ops()[1].controls.size(), 4u);
}

TEST(QasmParse, BroadcastOverRegisters) {
  const Circuit c = qasm::parse(header2() + "qreg a[3];\nqreg b[3];\ncreg m[3];\nh a;\ncx a, b;\ncx a[0], b;\nreset b;\nmeasure b -> m;\n");
  ASSERT_EQ(c.num_qubits(), 6);
  // 3 h, 3 cx pairwise, 3 cx from a[0], 3 reset, 3 measure.
  ASSERT_EQ(c.size(), 15u);
  EXPECT_EQ(c.ops()[4].controls[0].qubit, 1);
  EXPECT_EQ(c.ops()[4].targets[0], 4);
  EXPECT_EQ(c.ops()[7].controls[0].qubit, 0);
  EXPECT_EQ(c.ops()[7].targets[0], 4);
  EXPECT_EQ(c.ops()[14].kind, GateKind::Measure);
  EXPECT_EQ(c.ops()[14].targets[0], 5);
  EXPECT_EQ(c.ops()[14].clbits[0], 2);
}

TEST(QasmParse, IfComparesTheWholeRegister) {
  const Circuit c = qasm::parse(header2() + "qreg q[1];\ncreg a[2];\ncreg b[3];\nif(b==5) x q[0];\n");
  ASSERT_EQ(c.size(), 1u);
  ASSERT_TRUE(c.ops()[0].condition.has_value());
  EXPECT_EQ(c.ops()[0].condition->first, 2);
  EXPECT_EQ(c.ops()[0].condition->size, 3);
  EXPECT_EQ(c.ops()[0].condition->value, 5u);
}

TEST(QasmParse, OpaqueIsAnErrorOnlyWhenApplied) {
  EXPECT_NO_THROW(qasm::parse(header2() + "opaque magic(a) x, y;\nqreg q[2];\nh q[0];\n"));
  EXPECT_THROW(qasm::parse(header2() + "opaque magic(a) x, y;\nqreg q[2];\nmagic(1) q[0], q[1];\n"), ParseError);
}

TEST(QasmParse, CommentsAndLayoutAreIgnored) {
  const Circuit c = qasm::parse("// header comment\nOPENQASM 2.0; /* block\ncomment */ include \"qelib1.inc\";\n"
                                "qreg q[1]; x q[0]; // trailing\n");
  EXPECT_EQ(c.size(), 1u);
}

TEST(QasmParse, IncludesResolveRelativeToTheFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "qlasim_qasm_include_test";
  fs::create_directories(dir / "lib");
  {
    std::ofstream(dir / "lib" / "mygates.inc") << "gate flip a { x a; }\n";
    std::ofstream(dir / "main.qasm") << header2() << "include \"lib/mygates.inc\";\nqreg q[1];\nflip q[0];\n";
  }
  const Circuit c = qasm::parse_file((dir / "main.qasm").string());
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.ops()[0].kind, GateKind::X);
  fs::remove_all(dir);
}

// ---- OpenQASM 3.0 subset ------------------------------------------------------------------------

TEST(Qasm3Parse, ModifiersAndDeclarations) {
  const std::string text = header3() +
                           "qubit[3] q;\nbit[3] c;\n"
                           "negctrl @ x q[0], q[1];\n"
                           "ctrl(2) @ x q[0], q[1], q[2];\n"
                           "ctrl @ negctrl @ rz(0.5) q[2], q[0], q[1];\n"
                           "inv @ s q[1];\n"
                           "ctrl @ inv @ sx q[0], q[2];\n";
  // ctrl @ negctrl @ rz(0.5) q[2], q[0], q[1]: control q[2] on 1, q[0] on 0, target q[1].
  const Mat cz_neg = op(3, {}, {0}, X()) * op(3, {2, 0}, {1}, rz(0.5)) * op(3, {}, {0}, X());
  const Mat expected2 = op(3, {0}, {2}, sx().adjoint()) * op(3, {}, {1}, phase(-kPi / 2)) * cz_neg *
                        op(3, {0, 1}, {2}, X()) * op(3, {}, {0}, X()) * op(3, {0}, {1}, X()) * op(3, {}, {0}, X());
  EXPECT_LT(diff(unitary_of(text), expected2), 1e-12);
}

TEST(Qasm3Parse, MultiControlledGateStaysOneOperation) {
  std::string text = header3() + "qubit[24] q;\nctrl(23) @ x ";
  for (int i = 0; i < 24; ++i) text += (i ? ", " : "") + std::string("q[") + std::to_string(i) + "]";
  text += ";\n";
  const Circuit c = qasm::parse(text);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.ops()[0].controls.size(), 23u);
  EXPECT_EQ(c.ops()[0].targets[0], 23);
}

TEST(Qasm3Parse, GlobalPhaseAndTheU3PhaseOfStdgates) {
  // stdgates.inc: u3(t,p,l) = gphase(-(p+l)/2) U(t,p,l); gphase(a) multiplies by e^{ia}.
  const Mat u = unitary_of(header3() + "qubit q;\ngphase(pi/2);\nu3(0.3, 0.4, 0.5) q;\n");
  EXPECT_LT(diff(u, kI * std::exp(-kI * 0.45) * u3(0.3, 0.4, 0.5)), 1e-12);
  // Under ctrl, the phase becomes a phase on the control.
  const Mat cu = unitary_of(header3() + "qubit[2] q;\nctrl @ u3(0.3, 0.4, 0.5) q[0], q[1];\n");
  EXPECT_LT(diff(cu, op(2, {0}, {1}, std::exp(-kI * 0.45) * u3(0.3, 0.4, 0.5))), 1e-12);
}

TEST(Qasm3Parse, MeasureAssignmentAndIf) {
  const Circuit c = qasm::parse(header3() + "qubit[2] q;\nbit[2] c;\nbit f;\nh q[0];\nc = measure q;\n"
                                            "f = measure q[1];\nif (c == 3) x q[1];\nif (c[0] == 1) { x q[0]; reset q[1]; }\n");
  ASSERT_EQ(c.num_clbits(), 3);
  ASSERT_EQ(c.size(), 7u);
  EXPECT_EQ(c.ops()[3].clbits[0], 2);
  EXPECT_EQ(c.ops()[4].condition->value, 3u);
  EXPECT_EQ(c.ops()[5].condition->size, 1);
  EXPECT_EQ(c.ops()[6].kind, GateKind::Reset);
  EXPECT_TRUE(c.ops()[6].condition.has_value());
}

TEST(Qasm3Parse, GateDefinitionsWithModifiersInside) {
  const std::string text = header3() +
                           "gate cphase2(t) a, b { ctrl @ p(t) a, b; gphase(t/2); }\n"
                           "qubit[3] q;\nctrl @ cphase2(0.8) q[2], q[0], q[1];\n";
  // ctrl @ (controlled phase times e^{i t/2}) = ccp(t) and a cp(t/2) between q[2] and... the phase
  // lands on the new control q[2].
  const Mat expected = op(3, {}, {2}, phase(0.4)) * op(3, {2, 0}, {1}, phase(0.8));
  EXPECT_LT(diff(unitary_of(text), expected), 1e-12);
}
