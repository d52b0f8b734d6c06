// OpenQASM 3 front end: programs written from the specification, each checked against the dense
// reference or an analytic result; run-time control checked statistically with fixed seeds;
// refusals with their exact messages; limits.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "circuit/error.hpp"
#include "circuit/passes/decompose.hpp"
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/stats.hpp"
#include "reference/dense_reference.hpp"
#include "simulator/program_runner.hpp"
#include "simulator/run.hpp"
#include "test_helpers.hpp"

using namespace qlasim;
using namespace qasm_test;

namespace {

const std::string S = "include \"stdgates.inc\";\n";  // headerless programs: this is line 1

Mat unitary_of(const std::string& text) { return ref::circuit_operator(qasm::parse(text, "t.qasm")); }

std::string error_of(const std::string& text, const qasm::Limits& limits = {}, const qasm::Inputs& inputs = {}) {
  try {
    const qasm::Program p = qasm::load(text, "t.qasm", limits, inputs);
    if (!p.is_static()) return "dynamic: " + p.dynamic_reason();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The parameters of every gate, in order (an analytic check of classical evaluation).
std::vector<double> params_of(const std::string& text, const qasm::Inputs& inputs = {}) {
  const Circuit c = qasm::load(text, "t.qasm", {}, inputs).circuit();
  std::vector<double> out;
  for (const auto& g : c.ops())
    for (double p : g.params) out.push_back(p);
  return out;
}

std::map<std::string, std::uint64_t> shots_of(const std::string& text, std::uint64_t shots, std::uint64_t seed) {
  const qasm::Program p = qasm::load(text, "t.qasm");
  EXPECT_FALSE(p.is_static()) << "expected run-time control";
  Rng rng(seed);
  return run_program_shots(p, shots, rng);
}

// Whether `cond` holds after `decls`: as the static lowering evaluates it, and as the run-time
// interpreter does (the same code in an `if` on a measured bit, so that every value is computed
// in the shot; q is |0>, so m is 0 and the block runs in every shot).
std::pair<bool, bool> holds(const std::string& decls, const std::string& cond) {
  // In a block, so that bits declared in `decls` are local values, not output bits.
  const bool at_load = !qasm::parse(S + "qubit q;\n{\n" + decls + "\nif (" + cond + ") x q;\n}\n", "t.qasm").ops().empty();
  const auto counts = shots_of(S + "qubit q;\nbit m;\nbit ok;\nm = measure q;\nif (m == 0) {\n" + decls + "\nif (" + cond +
                                   ") ok = 1;\n}\n",
                               3, 1);
  EXPECT_EQ(counts.size(), 1U) << decls;
  return {at_load, !counts.empty() && counts.begin()->first == "10"};  // ok m
}
const std::pair<bool, bool> kTrue{true, true}, kFalse{false, false};

// The message of the first error a run-time program raises in a shot, without its shot suffix.
std::string run_error_of(const std::string& text) {
  try {
    shots_of(text, 1, 1);
  } catch (const Error& e) {
    const std::string m = e.what();
    return m.substr(0, m.find(" (in shot"));
  }
  return "";
}

}  // namespace

TEST(Qasm3, HeaderIsOptional) {
  const std::string body = S + "qubit[2] q;\nh q[0];\ncx q[0], q[1];\n";
  const Circuit a = qasm::parse(body), b = qasm::parse("OPENQASM 3;\n" + body), c = qasm::parse("OPENQASM 3.0;\n" + body);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  EXPECT_LT(diff(ref::circuit_operator(a), op(2, {0}, {1}, X()) * op(2, {}, {0}, H())), 1e-12);
}

// `qreg q;` and `creg c;` without a size are one qubit and one bit (the 3.0 grammar makes the size
// optional); found by the fuzzer, where an unsized qreg dereferenced a missing size.
TEST(Qasm3, UnsizedOldStyleRegistersAreSingle) {
  const Circuit a = qasm::parse(S + "qreg q;\nqreg r;\ncreg c;\nh q;\ncx q, r;\nmeasure r -> c;\n");
  const Circuit b = qasm::parse(S + "qubit q;\nqubit r;\nbit c;\nh q;\ncx q, r;\nmeasure r -> c;\n");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.num_qubits(), 2);
  EXPECT_EQ(a.num_clbits(), 1);
  EXPECT_EQ(error_of(S + "qreg q;\nh q[0];\n"), "t.qasm:3:3: 'q' is a single qubit and cannot be indexed");
}

TEST(Qasm3, IndexingRangesSetsNegativeIndicesAndAliases) {
  const Circuit c = qasm::parse(S + "qubit[6] q;\nx q[-1];\nh q[0:2];\nz q[1:2:5];\ny q[{0, 4}];\n"
                                    "let a = q[0:1] ++ q[4];\nlet b = q[5];\ns a;\ncx a[2], b;\n");
  std::vector<std::pair<std::string, int>> got;
  for (const auto& g : c.ops()) got.emplace_back(g.name(), g.targets[0]);
  const std::vector<std::pair<std::string, int>> want = {{"x", 5}, {"h", 0}, {"h", 1}, {"h", 2}, {"z", 1}, {"z", 3}, {"z", 5},
                                                         {"y", 0}, {"y", 4}, {"s", 0}, {"s", 1}, {"s", 4}, {"cx", 5}};
  EXPECT_EQ(got, want);
  EXPECT_EQ(c.ops().back().controls[0].qubit, 4);
}

TEST(Qasm3, ModifiersNestInAnyOrder) {
  // pow(0.5) @ x is sx exactly (principal root); pow(-1) @ t is tdg; ctrl @ inv @ pow(2) @ s is cz.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(0.5) @ x q;\n"), sx()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(-1) @ t q;\n"), phase(-kPi / 4)), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit[2] q;\nctrl @ inv @ pow(2) @ s q[0], q[1];\n"), op(2, {0}, {1}, Z())), 1e-12);
  // negctrl @ ctrl(2) @ rx: control values 0,1,1 on q[3], q[0], q[1]; target q[2].
  const Mat m = unitary_of(S + "qubit[4] q;\nnegctrl @ ctrl(2) @ rx(0.7) q[3], q[0], q[1], q[2];\n");
  EXPECT_LT(diff(m, op(4, {}, {3}, X()) * op(4, {0, 1, 3}, {2}, rx(0.7)) * op(4, {}, {3}, X())), 1e-12);
  // inv @ ctrl @ g with a defined gate whose body has gphase and a modifier.
  const Mat d = unitary_of(S + "gate g(t) a, b { ctrl @ ry(t) a, b; gphase(t / 2); }\nqubit[3] q;\n"
                               "inv @ ctrl @ g(0.9) q[2], q[0], q[1];\n");
  const Mat g = op(3, {2, 0}, {1}, ry(0.9)) * op(3, {}, {2}, phase(0.45));
  EXPECT_LT(diff(d, g.adjoint()), 1e-12);
  // pow(1/3) @ of a two-qubit gate, cubed, is the gate.
  EXPECT_LT(diff(unitary_of(S + "qubit[2] q;\npow(3) @ pow(1.0/3) @ cx q[0], q[1];\n"), op(2, {0}, {1}, X())), 1e-9);
}

TEST(Qasm3, MeasureBothFormsAndBroadcast) {
  const Circuit c = qasm::parse(S + "qubit[2] q;\nbit[2] c;\nbit b;\nh q;\nc = measure q;\nmeasure q[1] -> b;\n"
                                    "c[0] = measure q[1];\n");
  ASSERT_EQ(c.num_clbits(), 3);
  std::vector<std::pair<int, int>> m;
  for (const auto& g : c.ops())
    if (g.kind == GateKind::Measure) m.emplace_back(g.targets[0], g.clbits[0]);
  EXPECT_EQ(m, (std::vector<std::pair<int, int>>{{0, 0}, {1, 1}, {1, 2}, {1, 0}}));
}

TEST(Qasm3, ClassicalValuesWrapAsTheSpecSays) {
  // int[8] 127 + 1 = -128; uint[4] 15 + 1 = 0; angle[4] wraps at 2 pi in steps of pi/8;
  // integer division truncates; casts; builtins.
  const std::string text = S + "qubit q;\n"
                               "int[8] i = 127;\ni += 1;\nrz(i) q;\n"
                               "uint[4] u = 15;\nu = u + 1;\nrz(u) q;\n"
                               "angle[4] a = 3 * pi / 2;\na = a + a;\nrz(a) q;\n"
                               "const int n = -7 / 2;\nrz(n) q;\n"
                               "float f = float(int[4](13));\nrz(f) q;\n"
                               "rz(popcount(bit[8](0b1011))) q;\n"
                               "rz(rotl(uint[4](0b1001), 1)) q;\n"
                               "rz(mod(-7, 3) + sqrt(4.0) + arccos(1.0) + log(exp(2.0))) q;\n"
                               "bool w = 2 > 1 && !(3 == 4) || false;\nrz(w ? 1 : 0) q;\n";
  // ?: is not OpenQASM: this program must be refused exactly there.
  EXPECT_EQ(error_of(text), "t.qasm:20:6: expected ')', found '?'");
  const std::string ok = text.substr(0, text.find("bool w")) + "bool w = 2 > 1 && !(3 == 4) || false;\nif (w) rz(1) q;\n";
  const std::vector<double> p = params_of(ok);
  const std::vector<double> want = {-128, 0, kPi, -3, -3, 3, 3, 2 + 2 + 0 + 2, 1};
  ASSERT_EQ(p.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(p[i], want[i], 1e-12) << i;
}

TEST(Qasm3, IntegerModOfTheSmallestIntByMinusOneIsZero) {
  // INT64_MIN % -1 overflows in C++ (and aborted under UBSan); mathematically it is 0.
  const std::vector<double> p = params_of(S + "qubit q;\nint i = mod(-9223372036854775807 - 1, -1);\nrz(i + 1) q;\n");
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(p[0], 1.0);
}

TEST(Qasm3, InputsComeFromTheCaller) {
  const std::string text = "input float theta;\ninput int[4] k;\nqubit q;\nU(theta * k, 0, 0) q;\n";
  EXPECT_EQ(params_of(text, {{"theta", "0.25"}, {"k", "3"}}).front(), 0.75);
  EXPECT_EQ(error_of(text, {}, {{"theta", "0.25"}}), "t.qasm:2:1: input 'k' has no value; give it with --param k=VALUE");
  EXPECT_EQ(error_of(text, {}, {{"theta", "x"}, {"k", "1"}}), "t.qasm:1:1: input 'theta': value 'x' is not a float");
  EXPECT_EQ(error_of(text, {}, {{"theta", "1"}, {"k", "1"}, {"phi", "2"}}),
            "--param phi=2: 't.qasm' declares no input 'phi'");
}

TEST(Qasm3, ControlFlowLowersStatically) {
  // A QFT written with loops equals the textbook DFT; for over a set, while, break, continue,
  // switch, def with qubit and classical arguments and return values, end.
  const std::string qft = S + "const int n = 4;\nqubit[n] q;\n"
                              "def qft(qubit[4] r) {\n"
                              "  for int i in [n - 1:-1:0] {\n"
                              "    h r[i];\n"
                              "    for int j in [0:i - 1] { cp(pi / 2 ** (i - j)) r[j], r[i]; }\n"
                              "  }\n"
                              "  for int i in [0:n / 2 - 1] { swap r[i], r[n - 1 - i]; }\n"
                              "}\nqft(q);\n";
  const Mat u = unitary_of(qft);
  const int dim = 16;
  Mat dft(dim, dim);
  for (int r = 0; r < dim; ++r)
    for (int c = 0; c < dim; ++c) dft(r, c) = std::exp(2 * kPi * kI * double(r * c) / double(dim)) / 4.0;
  EXPECT_LT(diff(u, dft), 1e-12);

  const std::string flow = S + "qubit q;\n"
                               "def fact(int n) -> int { if (n <= 1) { return 1; } return n * fact(n - 1); }\n"
                               "rz(fact(5)) q;\n"
                               "for uint k in {3, 1, 2} { if (k == 1) continue; rz(k) q; }\n"
                               "int i = 0;\nwhile (true) { i += 1; if (i > 3) break; }\nrz(i) q;\n"
                               "switch (i) { case 1, 2 { rz(-1) q; } case 4 { rz(40) q; } default { rz(-2) q; } }\n"
                               "bit[3] c = \"101\";\n"
                               "for bit b in c { rz(b) q; }\n"
                               "end;\nrz(99) q;\n";
  EXPECT_EQ(error_of(flow), "dynamic: t.qasm:10:1: assigning a computed value to classical bit 'c' depends on a value "
                            "measured at run time; the program needs run-time classical control, which a Circuit cannot "
                            "hold (qlasim run simulates it shot by shot)")
      << "a bit register initialised to 101 cannot be a Circuit's bits";
  const std::string static_flow = flow.substr(0, flow.find("bit[3]")) + "uint[3] c = 5;\nfor int b in [0:2] { rz((c >> b) & 1) q; }\nend;\nrz(99) q;\n";
  EXPECT_EQ(params_of(static_flow), (std::vector<double>{120, 3, 2, 4, 40, 1, 0, 1}));
}

TEST(Qasm3, IfOnMeasuredBitsStaysACircuitCondition) {
  // Teleportation with feed-forward: if (m[0]) / if (m[1] == 1) are Circuit conditions.
  const std::string text = S + "qubit[3] q;\nbit[2] m;\nbit r;\nry(1.1) q[0];\nh q[1];\ncx q[1], q[2];\n"
                               "cx q[0], q[1];\nh q[0];\nm[0] = measure q[0];\nm[1] = measure q[1];\n"
                               "if (m[1] == 1) x q[2];\nif (m[0]) { z q[2]; } else { id q[2]; }\nr = measure q[2];\n";
  const qasm::Program p = qasm::load(text, "t.qasm");
  ASSERT_TRUE(p.is_static()) << p.dynamic_reason();
  int conditioned = 0;
  for (const auto& g : p.circuit().ops()) conditioned += g.condition.has_value();
  EXPECT_EQ(conditioned, 3);
  // Run per shot anyway (the interpreter path): P(r = 1) = sin^2(1.1 / 2).
  Rng rng(11);
  const std::uint64_t shots = 4000;
  std::uint64_t ones = 0;
  for (const auto& [k, n] : run_program_shots(p, shots, rng))
    if (k[0] == '1') ones += n;
  const double want = std::pow(std::sin(0.55), 2), sigma = std::sqrt(want * (1 - want) / shots);
  EXPECT_NEAR(double(ones) / shots, want, 5 * sigma);
}

TEST(Qasm3, TeleportationWithComputedFeedForwardRunsPerShot) {
  const std::string text = S + "qubit[3] q;\nbit[2] m;\nbit r;\nry(1.1) q[0];\nh q[1];\ncx q[1], q[2];\n"
                               "cx q[0], q[1];\nh q[0];\nm = measure q[0:1];\nint k = int(m);\n"
                               "switch (k) { case 1 { z q[2]; } case 2 { x q[2]; } case 3 { x q[2]; z q[2]; } }\n"
                               "r = measure q[2];\n";
  const std::uint64_t shots = 4000;
  std::uint64_t ones = 0;
  for (const auto& [k, n] : shots_of(text, shots, 12))
    if (k[0] == '1') ones += n;
  const double want = std::pow(std::sin(0.55), 2), sigma = std::sqrt(want * (1 - want) / shots);
  EXPECT_NEAR(double(ones) / shots, want, 5 * sigma);
}

TEST(Qasm3, RepeatUntilSuccess) {
  // Try: h on the ancilla, cx onto the target, measure the ancilla; success when it reads 0 (the
  // target is then |0>), else reset both and retry. Tries are geometric with p = 1/2.
  const std::string text = S + "qubit a;\nqubit w;\nbit ok = 1;\nbit[4] tries;\nbit r;\nuint n = 0;\n"
                               "while (ok == 1 && n < 15) {\n  reset a;\n  reset w;\n  h a;\n  cx a, w;\n"
                               "  ok = measure a;\n  n += 1;\n}\ntries = n;\nr = measure w;\n";
  const std::uint64_t shots = 4000;
  std::map<int, std::uint64_t> by_tries;
  for (const auto& [k, n] : shots_of(text, shots, 13)) {
    EXPECT_EQ(k[0], '0') << "target must be |0> after success: " << k;
    EXPECT_EQ(k.back(), '0') << "ok must read 0 at the end: " << k;
    by_tries[std::stoi(k.substr(1, 4), nullptr, 2)] += n;
  }
  for (int t = 1; t <= 3; ++t) {
    const double want = std::ldexp(1.0, -t), sigma = std::sqrt(want * (1 - want) / shots);
    EXPECT_NEAR(double(by_tries[t]) / shots, want, 5 * sigma) << t << " tries";
  }
}

TEST(Qasm3, IterativePhaseEstimation) {
  // U = p(2 pi 3/8) on its eigenstate |1>: three rounds, each with the phase correction computed
  // from the bits measured so far, give the bits of 3/8 = 0.011 exactly, every shot.
  // Round k measures bit k+1 of the fraction, after removing the phase of the bits already
  // found (fb = 2 pi * 0.0b_{k+2}b_{k+3}...). c[0] gets the last bit, c[2] the first.
  const std::string ipe = S + "qubit a;\nqubit w;\nbit[3] c;\nx w;\nfloat fb = 0;\n"
                              "for int k in [2:-1:0] {\n  reset a;\n  h a;\n"
                              "  ctrl @ pow(2 ** k) @ p(2 * pi * 3 / 8) a, w;\n"
                              "  p(-fb) a;\n  h a;\n  c[2 - k] = measure a;\n"
                              "  fb = fb / 2;\n  if (c[2 - k]) { fb += pi / 2; }\n}\n";
  const auto counts = shots_of(ipe, 200, 14);
  ASSERT_EQ(counts.size(), 1u);
  // Keys read c[2] c[1] c[0] = the bits of 0.011 = 3/8 in order.
  EXPECT_EQ(counts.begin()->first, "011");
}

TEST(Qasm3, TimingIsIgnoredWhereTheSpecAllows) {
  const std::string text = S + "qubit[2] q;\nduration d = 100ns;\nstretch v;\ndelay[d] q[0];\nbox [2us] { h q[0]; }\n"
                               "barrier q;\n#pragma qlasim nothing\n@annotation foo\ncx q[0], q[1];\n"
                               "defcalgrammar \"openpulse\";\ncal { anything goes here; }\n"
                               "defcal x $0 { play(d, 1); }\n";
  EXPECT_LT(diff(unitary_of(text), op(2, {0}, {1}, X()) * op(2, {}, {0}, H())), 1e-12);
}

TEST(Qasm3, RefusalsHaveExactMessagesAndPositions) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"qubit q;\nfoo q;\n", "t.qasm:2:1: undefined gate 'foo' (did you forget 'include \"stdgates.inc\";'?)"},
      {S + "qubit[2] q;\nh q[2];\n", "t.qasm:3:5: index 2 is out of range for register 'q' of size 2, allowed 0..1 (or -2..-1 from the end)"},
      {S + "qubit[2] q;\ncx q[0], q[0];\n", "t.qasm:3:10: qubit q[0] is used twice in one call of 'cx'"},
      {S + "complex c;\n", "t.qasm:2:1: 'complex' is not supported (qlasim has no complex classical values)"},
      {S + "array[int[8], 4] a;\n", "t.qasm:2:1: 'array' is not supported (qlasim has no classical arrays)"},
      {S + "extern f(int) -> int;\nqubit q;\nrz(f(1)) q;\n",
       "t.qasm:4:4: extern function 'f' has no definition qlasim can run (extern functions are provided by a host)"},
      {S + "qubit q;\nrz(durationof({x q;})) q;\n",
       "t.qasm:3:4: 'durationof' is not supported (timing has no effect on an ideal simulator, so qlasim keeps no durations)"},
      {S + "gate g a { measure a; }\n", "t.qasm:2:12: 'measure' is not allowed inside a gate definition (only gate calls, gphase, barrier and for loops are)"},
      {S + "const int n = 3;\nn = 4;\n", "t.qasm:3:1: 'n' is const and cannot be assigned"},
      {S + "int w = 1;\nconst int n = w;\n", "t.qasm:3:15: const 'n' is initialised with 'w', which is not a constant"},
      {S + "qubit q;\nint i = 1 / 0;\n", "t.qasm:3:11: division by zero"},
      {"OPENQASM 4.0;\n", "t.qasm:1:10: unsupported OpenQASM version 4.0, supported: 2.0, 3.0"},
      {S + "qubit q;\nrz(1/0) q;\n", "t.qasm:3:5: division by zero"},  // integers: 3.0 integer division
      {S + "qubit q;\nrz(1.0/0) q;\n", "t.qasm:3:7: parameter evaluates to inf, a gate parameter must be finite"},
      // found by tools/fuzz (tests/fuzz/regressions/qasm/angle-from-infinity.qasm): the float -> angle
      // conversion of inf or nan was a cast of nan to an integer
      {S + "angle[4] a = 3 * pi / 0;\n", "t.qasm:2:21: cannot convert the non-finite value to angle[4]"},
      {S + "angle[8] a = angle[8](sqrt(-1.0));\n", "t.qasm:2:14: cannot convert the non-finite value to angle[8]"},
      {S + "def f() { return; }\nreturn;\n", "t.qasm:3:1: 'return' outside a subroutine"},
      {S + "qubit q;\nbit c;\nc = measure q;\nwhile (c) { x q; c = measure q; }\n",
       "dynamic: t.qasm:5:8: a 'while' condition depends on a value measured at run time; the program needs run-time "
       "classical control, which a Circuit cannot hold (qlasim run simulates it shot by shot)"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(error_of(text), message) << text;
}

TEST(Qasm3, OneErrorPerMistake) {
  // A declaration that fails is reported once; its uses are not reported again.
  try {
    qasm::parse(S + "qubit[2000000] q;\nh q[0];\ncx q[0], q[1];\nbit[0] c;\nc[0] = measure q[0];\nfoo r;\n", "t.qasm");
    FAIL();
  } catch (const qasm::ParseErrors& e) {
    ASSERT_EQ(e.errors().size(), 3u) << e.what();
    EXPECT_EQ(std::string(e.errors()[0].what()),
              "t.qasm:2:7: qubit register 'q' of size 2000000 makes 2000000 qubits, allowed at most 1048576");
    EXPECT_EQ(std::string(e.errors()[1].what()), "t.qasm:5:5: width 0 is out of range, allowed 1..1048576");
    EXPECT_EQ(std::string(e.errors()[2].what()), "t.qasm:7:1: undefined gate 'foo'");
  }
  // Same in 2.0.
  try {
    qasm::parse(header2() + "qreg q[2000000];\nh q[0];\ncx q[0], q[1];\nmeasure q[0] -> q[1];\n", "t.qasm");
    FAIL();
  } catch (const qasm::ParseErrors& e) {
    ASSERT_EQ(e.errors().size(), 1u) << e.what();
  }
}

TEST(Qasm3, LimitsHold) {
  qasm::Limits small;
  small.max_loop_iterations = 1000;
  EXPECT_EQ(error_of(S + "int i = 0;\nwhile (true) { i += 1; }\n", small),
            "t.qasm:3:1: loops ran more than 1000 iterations, the limit (Limits::max_loop_iterations)");
  EXPECT_EQ(error_of(S + "def f(int n) -> int { return f(n + 1); }\nint w = f(0);\n"),
            "t.qasm:2:30: subroutine calls are nested deeper than 100 levels");
  std::string deep(1000, '(');
  EXPECT_EQ(error_of(S + "int w = " + deep + "1;\n"), "t.qasm:2:509: expression is nested deeper than 500 levels");
  // A long chain is not nesting: 1 + 1 + ... is read and evaluated without recursion.
  std::string chain = "1";
  for (int i = 0; i < 100000; ++i) chain += "+1";
  EXPECT_EQ(params_of(S + "qubit q;\nrz((" + chain + ") / 1000.0) q;\n").at(0), 100.001);
  std::string blocks(100000, '{');
  EXPECT_NE(error_of(blocks).find("nested deeper than"), std::string::npos);
}

TEST(Qasm3, WideCircuitsReadConvertAndDecompose) {
  // A 100-qubit QFT: read, written in both versions, read back, decomposed; only a state vector
  // is bounded.
  const std::string text = S + "qubit[100] q;\nfor int i in [0:99] {\n  h q[i];\n"
                               "  for int j in [i + 1:99] { cp(pi / 2.0 ** (j - i)) q[j], q[i]; }\n}\n";
  const Circuit c = qasm::parse(text);
  EXPECT_EQ(c.num_qubits(), 100);
  EXPECT_EQ(c.size(), 100u + 4950u);
  EXPECT_EQ(qasm::parse(qasm::to_qasm3(c)), c);
  EXPECT_EQ(qasm::parse(qasm::to_qasm2(c)).num_qubits(), 100);
  const auto d = decompose(c, Basis::CxU);
  EXPECT_EQ(d.circuit.num_qubits(), 100);
  EXPECT_EQ(count_ops(c).at("h"), 100u);
  EXPECT_EQ(count_ops(c).at("cp"), 4950u);
  EXPECT_THROW(StateVector(c.num_qubits()), ResourceLimit);
}

TEST(Qasm3, RunTimeProgramsAreWrittenBackAsPrograms) {
  // The repeat-until-success program: written as a program (loop kept), read back, written again
  // identically, and it runs identically (same seed, same counts).
  const std::string rus = S + "qubit a;\nqubit w;\nbit ok = 1;\nbit[4] tries;\nuint n = 0;\n"
                              "def body(qubit x, qubit y) -> bit { reset x; reset y; h x; cx x, y; return measure x; }\n"
                              "while (ok == 1 && n < 15) {\n  ok = body(a, w);\n  n += 1;\n}\ntries = n;\n"
                              "int[8] k = -(2 ** 3) - -1 * (3 - 1);\nif (k == -10 || !(k > 0)) { x w; } else { z w; }\n";
  const qasm::Program a = qasm::load(rus, "t.qasm");
  ASSERT_FALSE(a.is_static());
  const std::string text = a.to_qasm3();
  EXPECT_NE(text.find("while (ok == 1 && n < 15) {\n  ok = body(a, w);\n  n += 1;\n}\n"), std::string::npos) << text;
  EXPECT_NE(text.find("int[8] k = -(2 ** 3) - -1 * (3 - 1);"), std::string::npos) << text;
  const qasm::Program b = qasm::load(text, "again.qasm");
  EXPECT_EQ(b.to_qasm3(), text);
  Rng r1(5), r2(5);
  const auto ca = run_program_shots(a, 300, r1);
  EXPECT_EQ(ca, run_program_shots(b, 300, r2));
  EXPECT_GE(ca.size(), 3u) << "the number of tries varies from shot to shot";
  EXPECT_THROW(a.circuit(), qasm::ParseErrors);
}

TEST(Qasm3, FloatWidthsRoundAsIeee754) {
  // float[32] and float[16] round on assignment, cast and after each operation (to nearest, ties
  // to even); float[64] and float are doubles; an integer mixed with float[32] becomes float[32].
  const std::string text = S + "qubit q;\n"
                               "float[32] f = 0.1;\nrz(f) q;\n"
                               "float[64] d = 0.1;\nrz(d) q;\n"
                               "rz(f * 3) q;\n"                           // float[32] * int: float[32]
                               "rz(float[32](1.0) / 3.0) q;\n"            // float[32] / float: a double
                               "float[32] big = 16777217;\nrz(big) q;\n"  // 2^24 + 1: a tie, to even
                               "float[16] g = 1000.3;\nrz(g) q;\n"        // spacing 0.5 in [512, 1024)
                               "rz(float[16](65519.0)) q;\n"              // below the tie with infinity
                               "rz(-float[32](1e-46)) q;\n";               // below the smallest subnormal: -0
  const std::vector<double> p = params_of(text);
  const std::vector<double> want = {double(0.1f), 0.1, double(0.1f * 3.0f), double(1.0f) / 3.0, 16777216.0, 1000.5,
                                    65504.0, -0.0};
  ASSERT_EQ(p.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(p[i], want[i]) << i;
  EXPECT_TRUE(std::signbit(p.back()));
  EXPECT_EQ(error_of(S + "qubit q;\nrz(float[16](65520.0)) q;\n"),
            "t.qasm:3:4: parameter evaluates to inf, a gate parameter must be finite");
  EXPECT_EQ(error_of(S + "float[128] x;\n"),
            "t.qasm:2:7: float[128] is not supported; the IEEE 754 widths qlasim computes are float[16], float[32] and "
            "float[64] (float without a width is float[64])");
  // An input takes its declared width.
  EXPECT_EQ(params_of("input float[32] t;\nqubit q;\nU(t, 0, 0) q;\n", {{"t", "0.3"}}).front(), double(0.3f));
}

TEST(Qasm3, AngleAndFloatMixOnlyThroughCasts) {
  // The spec's angle operators: angle +- angle, angle * / uint, angle / angle (a uint), -angle,
  // shifts and bitwise operators on the bit pattern; a float assigned to an angle converts.
  const std::string ok = S + "qubit q;\nangle[8] a = pi;\n"
                             "rz(a / 2) q;\nrz(2 * a) q;\nrz(a + angle[8](0.5)) q;\nrz(float(a) * 0.5) q;\n"
                             "rz(-(a / 2)) q;\nuint[8] r = a / angle[8](pi / 4);\nrz(r) q;\n"
                             "angle[4] b = 9 * (pi / 8);\nrz(b << 2) q;\nrz(b >> 2) q;\nrz(b & ~b) q;\n"
                             "rz(sin(b) + popcount(b)) q;\nif (a == pi) rz(1) q;\n";
  const std::vector<double> p = params_of(ok);
  const std::vector<double> want = {kPi / 2, 0, 2 * kPi * 148 / 256, kPi / 2, 3 * kPi / 2, 4, kPi / 2, kPi / 4, 0,
                                    std::sin(9 * kPi / 8) + 2, 1};
  ASSERT_EQ(p.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(p[i], want[i], 1e-12) << i;
  const std::string pre = S + "qubit q;\nangle[8] a = pi;\nfloat f = 0.5;\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {pre + "rz(a + f) q;\n", "t.qasm:5:6: '+' of angle[8] and float needs a cast: OpenQASM 3 defines angle arithmetic "
                               "with angles and unsigned integers only; write angle[8](...) or float(...)"},
      {pre + "rz(0.5 * a) q;\n", "t.qasm:5:8: '*' of float and angle[8] needs a cast: OpenQASM 3 defines angle "
                                 "arithmetic with angles and unsigned integers only; write angle[8](...) or float(...)"},
      {pre + "a += 0.1;\n", "t.qasm:5:1: '+' of angle[8] and float needs a cast: OpenQASM 3 defines angle arithmetic "
                            "with angles and unsigned integers only; write angle[8](...) or float(...)"},
      {pre + "f = a;\n", "t.qasm:5:1: cannot convert angle[8] to float implicitly; OpenQASM 3 needs an explicit cast "
                         "here: float(...)"},
      {pre + "def g(float x) { }\ng(a);\n", "t.qasm:6:3: cannot convert angle[8] to float implicitly; OpenQASM 3 needs an "
                                            "explicit cast here: float(...)"},
      {pre + "rz(sqrt(a)) q;\n", "t.qasm:5:9: 'sqrt' takes a float, found angle[8]; cast it: float(...)"},
      {pre + "rz(a & angle[4](a)) q;\n", "t.qasm:5:6: '&' of angle[8] and angle[4]: bitwise operators on angles need two "
                                         "angles of the same width"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(error_of(text), message) << text;
  // float -> angle rounds to nearest, ties to even: pi/4 is half a step of angle[2] (rounds to
  // 0), 3 pi/4 one and a half (to 2 steps, pi); pi/2 half a step of angle[1].
  EXPECT_EQ(params_of(S + "qubit q;\nrz(angle[2](pi / 4)) q;\nrz(angle[2](3 * pi / 4)) q;\nrz(angle[1](pi / 2)) q;\n"),
            (std::vector<double>{0, kPi, 0}));
  // Gate parameters are angles held as doubles: inside a gate body they mix with floats.
  EXPECT_EQ(params_of(S + "const angle[8] k = pi / 2;\ngate g(t) a { rz(t * 0.5 + k) a; }\nqubit q;\ng(1.0) q;\n"),
            std::vector<double>{0.5 + kPi / 2});
}

TEST(Qasm3, SubroutinesSeeArgumentsAndGlobalConstantsOnly) {
  // A def sees its arguments, global constants, gates, subroutines and hardware qubits; not global
  // variables (not even to read them) and not declared qubits.
  EXPECT_EQ(params_of(S + "const int n = 3;\ndef f(qubit r, int k) -> int { rz(n + k) r; return 2 * k; }\n"
                          "qubit q;\nint w = f(q, 1);\nrz(w) q;\n"),
            (std::vector<double>{4, 2}));
  EXPECT_EQ(params_of(S + "def f() { rz(0.5) $1; }\nf();\n"), std::vector<double>{0.5});
  const std::string vis = "': a subroutine sees its arguments, global constants, gates, subroutines and hardware qubits; ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {S + "qubit q;\nint n = 3;\ndef f(qubit r) { rz(n) r; }\nf(q);\n",
       "t.qasm:4:21: variable 'n' is not visible inside subroutine 'f" + vis +
           "pass its value as an argument, return a value to assign to it, or declare it const"},
      {S + "qubit[2] q;\ndef f(qubit r) { x q[1]; }\nf(q[0]);\n",
       "t.qasm:3:20: qubit register 'q' is not visible inside subroutine 'f" + vis + "pass it as an argument"},
      {S + "qubit q;\nbit c;\ndef f(qubit r) { c = measure r; }\nf(q);\n",
       "t.qasm:4:18: variable 'c' is not visible inside subroutine 'f" + vis +
           "pass its value as an argument, return a value to assign to it, or declare it const"},
      {S + "qubit q;\ninput float w;\ndef f() -> float { return w; }\nrz(f()) q;\n",
       "t.qasm:4:27: variable 'w' is not visible inside subroutine 'f" + vis +
           "pass its value as an argument, return a value to assign to it, or declare it const"},
  };
  for (const auto& [text, message] : cases) {
    const qasm::Inputs in = text.find("input") != std::string::npos ? qasm::Inputs{{"w", "1"}} : qasm::Inputs{};
    EXPECT_EQ(error_of(text, {}, in), message) << text;
  }
}

TEST(Qasm3, RunTimeErrorsNameTheShot) {
  // An error that depends on measured values ends the run once, naming the position and the
  // shot; a divisor computed from measurements makes the program run shot by shot (static
  // lowering would drop the error).
  auto run_error = [](const std::string& text, std::uint64_t shots, const qasm::Limits& limits = {}) -> std::string {
    const qasm::Program p = qasm::load(text, "t.qasm", limits);
    EXPECT_FALSE(p.is_static()) << text;
    Rng rng(21);
    try {
      run_program_shots(p, shots, rng);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string div = S + "qubit q;\nbit c;\nh q;\nc = measure q;\nint w = 10 / int(c);\n";
  EXPECT_EQ(error_of(div), "dynamic: t.qasm:6:12: a divisor (zero in some shots would be an error) depends on a value "
                           "measured at run time; the program needs run-time classical control, which a Circuit cannot "
                           "hold (qlasim run simulates it shot by shot)");
  const std::string e1 = run_error(div, 100);
  EXPECT_EQ(e1.substr(0, e1.find('(')), "t.qasm:6:12: division by zero ");
  EXPECT_NE(e1.find(" of 100, after "), std::string::npos) << e1;  // some shots measured 1 first
  EXPECT_EQ(run_error(S + "qubit[2] q;\nbit c;\nx q[0];\nc = measure q[0];\nx q[int(c) + 1];\n", 10),
            "t.qasm:6:12: index 2 is out of range for register 'q' of size 2, allowed 0..1 (or -2..-1 from the end) "
            "(in shot 1 of 10)");
  qasm::Limits small;
  small.max_loop_iterations = 50;
  EXPECT_EQ(run_error(S + "qubit q;\nbit c;\nc = measure q;\nwhile (c == 0) { reset q; c = measure q; }\n", 10, small),
            "t.qasm:5:1: loops ran more than 50 iterations, the limit (Limits::max_loop_iterations) (in shot 1 of 10)");
}

TEST(Qasm3, RunTimeStretchesRunThroughCachedPlans) {
  // A while loop on a measured bit (always 0 here, so three rounds every shot) around a 10-qubit
  // layer: a stretch seen a second time is planned once and reused; the state equals gate-by-gate
  // execution.
  const std::string text = S + "qubit[9] q;\nqubit a;\nbit m = 0;\nint k = 0;\nh q;\n"
                               "while (m == 0 && k < 3) {\n"
                               "  for int i in [0:8] { ry(0.1 * (i + 1)) q[i]; rz(0.3) q[i]; }\n"
                               "  for int i in [0:7] { cx q[i], q[i + 1]; }\n  cp(0.7) q[8], q[0];\n"
                               "  m = measure a;\n  k += 1;\n}\nctrl @ gphase(0.4) q[0];\nt q[3];\n";
  const qasm::Program p = qasm::load(text, "t.qasm");
  ASSERT_FALSE(p.is_static());
  Rng r1(3), r2(3);
  StateMachine planned(r1), direct(r2, Executor(), StateMachineOptions{.plans = false});
  std::vector<std::uint8_t> b1, b2;
  for (int shot = 0; shot < 2; ++shot) {
    planned.restart();
    direct.restart();
    p.run_shot(planned, b1);
    p.run_shot(direct, b2);
    planned.flush();
    EXPECT_EQ(b1, b2);
    ASSERT_EQ(planned.state().size(), direct.state().size());
    double worst = 0.0;
    for (std::uint64_t i = 0; i < direct.state().size(); ++i)
      worst = std::max(worst, std::abs(planned.state().data()[i] - direct.state().data()[i]));
    EXPECT_LT(worst, 1e-12);
  }
  // Shot 1: h + round 1, round 2, the tail after the loop seen once; round 3 planned (the second
  // sighting of a round). Shot 2: all four stretches planned, two of them built now.
  EXPECT_EQ(planned.plans_built(), 3u);
  EXPECT_EQ(planned.planned_runs(), 5u);
}

TEST(Qasm3, LetAliasesBitsAndNumbersTakeUnderscores) {
  // `let` of a slice of top-level bits names the same bits: measurements into the alias and
  // conditions on it are the register's.
  const Circuit c = qasm::parse(S + "qubit[3] q;\nbit[3] c;\nlet b = c[1:2];\nlet d = c[0];\nh q;\n"
                                    "b = measure q[0:1];\nd = measure q[2];\nif (b == 2) x q[0];\nif (d) z q[1];\n");
  std::vector<std::pair<int, int>> m;
  std::vector<Condition> conds;
  for (const auto& g : c.ops()) {
    if (g.kind == GateKind::Measure) m.emplace_back(g.targets[0], g.clbits[0]);
    if (g.condition) conds.push_back(*g.condition);
  }
  EXPECT_EQ(m, (std::vector<std::pair<int, int>>{{0, 1}, {1, 2}, {2, 0}}));
  EXPECT_EQ(conds, (std::vector<Condition>{{1, 2, 2}, {0, 1, 1}}));
  EXPECT_EQ(error_of(S + "int i = 1;\nlet b = i;\n"),
            "t.qasm:3:9: 'let' can alias qubits and top-level bit registers, not 'i' (int)");
  EXPECT_EQ(params_of(S + "qubit q;\nrz(1_000.000_1e-0_3 + 0x1_F) q;\n"), std::vector<double>{1.0000001 + 31});
}

TEST(Qasm3, IterativePhaseEstimationInAnAngleRegister) {
  // The phase kept in an angle[3]: each round measures into its top bit and shifts it right, so
  // the correction of the next round is the angle itself; after three rounds the angle is the
  // eigenphase 2 pi 0.b1b2b3 exactly, every shot.
  for (const auto& [eighths, bits] : std::vector<std::pair<int, std::string>>{{5, "101"}, {3, "011"}}) {
    const std::string ipe = S + "const int n = 3;\nconst float theta = 2 * pi * " + std::to_string(eighths) + " / 8;\n"
                                "qubit q;\nqubit r;\nangle[n] c = 0;\nbit[n] out;\nx r;\n"
                                "for int k in [1:n] {\n  reset q;\n  h q;\n"
                                "  ctrl @ pow(2 ** (n - k)) @ phase(theta) q, r;\n  inv @ phase(c) q;\n  h q;\n"
                                "  measure q -> c[n - 1];\n  if (k < n) c >>= 1;\n}\nout = bit[n](c);\n";
    const auto counts = shots_of(ipe, 50, 15);
    ASSERT_EQ(counts.size(), 1u) << eighths;
    EXPECT_EQ(counts.begin()->first, bits);
  }
  EXPECT_EQ(error_of(S + "qubit q;\nint[2] i;\nmeasure q -> i;\n"),
            "t.qasm:4:14: 'i' is a int[2]; a measurement goes into a bit, a bit register or bits of an int, uint or "
            "angle (a[i])");
}

// ---------------------------------------------------------------------------------------------
// Huge finite angles, huge integer powers, powers of phases, the % overflow, call counts.

namespace {

// 1e308 modulo 2 pi, exactly (sin and cos reduce their argument exactly). fmod(1e308, 2 * pi)
// is not this angle: the double 2 * pi is 2.4e-16 below 2 pi, and 1e308 spans 1.6e307 turns.
double reduced_1e308() { return std::atan2(std::sin(1e308), std::cos(1e308)); }

}  // namespace

TEST(Qasm3, HugeFiniteAnglesAreReducedNotOverflowed) {
  const double a = reduced_1e308();
  const double f = std::fmod(1e308, 2 * kPi);
  // The matrix is that of the reduced angles: phi + lambda (1e308 + 1e308) never overflows.
  const Mat u = u3(1, a, a);
  EXPECT_LT(diff(unitary_of(header2() + "qreg q[1];\nu3(1,1e308,1e308) q[0];\n"), u), 1e-9);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nU(1, 1e308, 1e308) q;\n"), u), 1e-9);
  // fmod by the double 2*pi gives another angle (1e308 spans 1.6e307 turns of a 2 pi that is
  // 2.4e-16 too small): u3(1, f, f) differs from u3(1, 1e308, 1e308) by far more than rounding.
  EXPECT_GT(std::abs(std::remainder(f - a, 2 * kPi)), 1e-3);
  // stdgates' u3 and u2 carry e^{-i(phi+lambda)/2}: here e^{-i 1e308} = e^{-i a}.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nu3(1, 1e308, 1e308) q;\n"), std::exp(-kI * a) * u), 1e-9);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nu2(1e308, 1e308) q;\n"), std::exp(-kI * a) * u3(kPi / 2, a, a)), 1e-9);
  EXPECT_LT(diff(unitary_of(header2() + "qreg q[1];\nu2(1e308,1e308) q[0];\n"), u3(kPi / 2, a, a)), 1e-9);
  // Controlled: cu3, cu (with p(gamma) on the control).
  EXPECT_LT(diff(unitary_of(header2() + "qreg q[2];\ncu3(1,1e308,1e308) q[0],q[1];\n"), op(2, {0}, {1}, u)), 1e-9);
  EXPECT_LT(diff(unitary_of(S + "qubit[2] q;\ncu(1, 1e308, 1e308, 1e308) q[0], q[1];\n"),
                 op(2, {0}, {1}, u) * op(2, {}, {0}, phase(a))),
            1e-9);
  // Global phases add modulo 2 pi: gphase(1e308) twice is e^{2ia}, not infinity.
  const Circuit c = qasm::parse(S + "qubit[2] q;\nh q;\ngphase(1e308); gphase(1e308);\n", "t.qasm");
  EXPECT_TRUE(std::isfinite(c.global_phase()));
  EXPECT_LT(diff(ref::circuit_operator(c), std::exp(2.0 * kI * a) * op(2, {}, {1}, H()) * op(2, {}, {0}, H())), 1e-9);
  Circuit d(1);
  d.add_global_phase(1e308);
  d.add_global_phase(1e308);
  d.add_global_phase(-1.7e308);
  EXPECT_TRUE(std::isfinite(d.global_phase()));
  EXPECT_LE(std::abs(d.global_phase()), kPi);
  // Small phases still add exactly.
  Circuit e(1);
  e.add_global_phase(4.0);
  e.add_global_phase(0.25);
  EXPECT_EQ(e.global_phase(), 4.25);
}

TEST(Qasm3, HugeIntegerPowersSquareTheMatrix) {
  // x^(2^62) = 1, h^(2^52+1) = h, s^(2^70) = 1, z^1e300 = 1 (every double from 2^53 up is even),
  // t^-(2^52+1) = tdg: repeated squaring, exact for these matrices.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2**62) @ x q;\n"), Id()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2**52 + 1) @ h q;\n"), H()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2.0**70) @ s q;\n"), Id()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(1e300) @ z q;\n"), Id()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(-(2**52) - 1) @ t q;\n"), phase(-kPi / 4)), 1e-12);
  const Mat two = unitary_of(S + "qubit[2] q;\npow(2**62) @ x q[0];\npow(2**52 + 1) @ h q[1];\n");
  EXPECT_LT(diff(two, op(2, {}, {1}, H())), 1e-12);
  // A big power is one dense gate, not 2^62 repetitions; a small one still repeats.
  EXPECT_EQ(qasm::parse(S + "qubit q;\npow(2**62) @ x q;\n").size(), 1U);
  EXPECT_EQ(qasm::parse(S + "qubit q;\npow(3) @ x q;\n").size(), 3U);
  // Up to 10^6 repetitions stay gates (a noise model charges each one), within the operation limit.
  EXPECT_EQ(qasm::parse(S + "qubit q;\npow(200000) @ x q;\n").size(), 200000U);
  // A power whose repeated squaring would take minutes (k near 1e308 on 10 qubits) is refused.
  try {
    (void)qasm::parse(S + "qubit[10] q;\ngate layer a, b, c, d, e, f, g, h0, i, j { h a; h b; h c; h d; h e; h f; "
                          "h g; h h0; h i; h j; }\npow(1e308) @ layer q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], "
                          "q[8], q[9];\n");
    ADD_FAILURE() << "pow(1e308) on 10 qubits was accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("products of 1024x1024 matrices, more than allowed"), std::string::npos)
        << e.what();
  }
  // A phase to a huge integer power: e^{i pi (2^52 + 1)} = -1 (2**62 + 1 would round to the even 2^62).
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2**52 + 1) @ gphase(pi);\n"), -Id()), 1e-12);
  // rx(0.3)^(2^20) agrees with rx(0.3 * 2^20) to the rounding a million-fold power amplifies.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2**20) @ rx(0.3) q;\n"), rx(0.3 * 1048576.0)), 1e-8);
}

TEST(Qasm3, IntegerPowersPastTwoToThe53AreExact) {
  // An integer exponent keeps its exact value: 2^53 + 1 and 2^62 + 1 are odd (their nearest
  // doubles are even), so z and x to them are z and x, not the identity.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(9007199254740993) @ z q;\n"), Z()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2**62 + 1) @ x q;\n"), X()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nint[64] k = 2**62 + 1;\npow(k) @ z q;\n"), Z()), 1e-12);
  // t^-(2^62 + 1) = t^-1 (t^8 = 1); 2^64 - 1 is odd; a phase to an odd power keeps its sign.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(-(2**62) - 1) @ t q;\n"), phase(-kPi / 4)), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nuint[64] k = 18446744073709551615;\npow(k) @ h q;\n"), H()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(2**62 + 1) @ gphase(pi);\n"), -Id()), 1e-12);
  // INT64_MIN is even and its magnitude 2^63 does not fit an int64.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nint[64] k = -(2**62) * 2;\npow(k) @ x q;\n"), Id()), 1e-12);
}

TEST(Qasm3, FractionalPowersOfDegenerateGatesArePrincipalRoots) {
  // The principal square root of an involution U (eigenvalues 1 and -1, each many times) is
  // (1 + U)/2 + i (1 - U)/2: here for a layer of h on 4 qubits and for swap.
  const Mat h4 = op(4, {}, {0}, H()) * op(4, {}, {1}, H()) * op(4, {}, {2}, H()) * op(4, {}, {3}, H());
  const Mat one4 = Mat::Identity(16, 16);
  const Mat root4 = (one4 + h4) / 2.0 + kI * (one4 - h4) / 2.0;
  const std::string layer = S + "qubit[4] q;\ngate layer a, b, c, d { h a; h b; h c; h d; }\n";
  const Mat got = unitary_of(layer + "pow(0.5) @ layer q[0], q[1], q[2], q[3];\n");
  EXPECT_LT(diff(got, root4), 1e-12);
  EXPECT_LT(diff(got.adjoint() * got, one4), 1e-12);
  Mat swap = Mat::Zero(4, 4);
  swap(0, 0) = swap(1, 2) = swap(2, 1) = swap(3, 3) = 1;
  const Mat one2 = Mat::Identity(4, 4);
  EXPECT_LT(diff(unitary_of(S + "qubit[2] q;\npow(0.5) @ swap q[0], q[1];\n"), (one2 + swap) / 2.0 + kI * (one2 - swap) / 2.0),
            1e-12);
  // A fourth root, four times, is the layer again.
  EXPECT_LT(diff(unitary_of(layer + "for int i in [1:4] { pow(0.25) @ layer q[0], q[1], q[2], q[3]; }\n"), h4), 1e-12);
}

TEST(Qasm3, PowersOfPhasesArePrincipalPowers) {
  // pow(0.5) @ gphase(4): 4 > pi is the angle 4 - 2 pi, so the principal root is e^{i(2 - pi)}.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(0.5) @ gphase(4);\n"), -std::exp(2.0 * kI) * Id()), 1e-12);
  // The same as a gate whose matrix is that phase: together with its inverse, the identity.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\ngate g a { gphase(4); }\npow(0.5) @ gphase(4);\ninv @ pow(0.5) @ g q;\n"),
                 Id()),
            1e-12);
  // Modifiers apply innermost first: pow(0.5) @ inv @ gphase(pi) takes the root of e^{-i pi} = e^{i pi}.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\npow(0.5) @ inv @ gphase(pi);\n"), kI * Id()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\ninv @ pow(0.5) @ gphase(pi);\n"), -kI * Id()), 1e-12);
  // Under control a powered phase is a phase gate on the control(s): ctrl @ pow(0.5) @ gphase(pi) is s.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nctrl @ pow(0.5) @ gphase(pi) q;\n"), phase(kPi / 2)), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nnegctrl @ pow(0.5) @ gphase(pi) q;\n"), X() * phase(kPi / 2) * X()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit[2] q;\nctrl(2) @ pow(1.5) @ gphase(pi) q[0], q[1];\n"),
                 op(2, {0}, {1}, phase(1.5 * kPi))),
            1e-12);
  // A gate on no qubits powered is a global phase.
  EXPECT_LT(diff(unitary_of(S + "qubit q;\ngate g0 { gphase(pi); }\npow(0.5) @ g0;\n"), kI * Id()), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\ngate g0 { gphase(pi); }\nctrl @ pow(0.5) @ g0 q;\n"), phase(kPi / 2)), 1e-12);
}

TEST(Qasm3, SmallestIntRemainderByMinusOneIsZeroAndQuotientWraps) {
  // a % -1 is 0 for every a; INT64_MIN / -1 wraps to INT64_MIN like every int[64] result.
  const std::string text = S + "qubit[2] q;\nint[64] a = -9223372036854775807 - 1;\nint[64] b = -1;\n"
                               "int r = a % b;\nif (r == 0) x q[0];\nif (a / b == a) x q[1];\n";
  EXPECT_LT(diff(unitary_of(text), op(2, {}, {1}, X()) * op(2, {}, {0}, X())), 1e-12);
  EXPECT_LT(diff(unitary_of(S + "qubit q;\nint[8] a = -128;\nint[8] r = a % -1;\nif (r == 0) x q;\n"), X()), 1e-12);
}

TEST(Qasm3, SubroutineCallsAreCountedNotOnlyNested) {
  // f(60) makes 2^61 calls at depth 60: refused at the call limit, naming it and its option.
  const std::string bomb = "def f(int n) -> int {\n  if (n <= 0) { return 0; }\n  return f(n - 1) + f(n - 1) + 1;\n}\n"
                           "int w = f(60);\n";
  qasm::Limits small;
  small.max_subroutine_calls = 1000;
  EXPECT_EQ(error_of(bomb, small),
            "t.qasm:3:21: the program made more than 1000 subroutine calls, the limit (Limits::max_subroutine_calls; "
            "qlasim run and convert: --max-subroutine-calls)");
  try {
    qasm::load(bomb, "t.qasm", small);
    FAIL();
  } catch (const ResourceLimit&) {
  }
  // Within the limit: f(8) makes 511 calls.
  const std::string ok = S + "qubit q;\n" + bomb.substr(0, bomb.find("int w")) + "int w = f(8);\nrz(w) q;\n";
  const std::vector<double> p = params_of(ok);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(p[0], 255.0);
}

TEST(Qasm3, BreakInASwitchLeavesTheEnclosingLoop) {
  // classical.rst: break and continue act on the closest for or while loop; a switch is not one.
  // i = 0, 2, 3 reach the rx (1 continues, 4 breaks): three rotations.
  const std::string text = S + "qubit q;\nfor int i in [0:9] {\n  switch (i) { case 1 { continue; } case 4 { break; } default { } }\n"
                               "  rx(0.1) q;\n}\n";
  EXPECT_EQ(params_of(text), (std::vector<double>{0.1, 0.1, 0.1}));
  // Run time: measure until the qubit reads 1, leaving the loop from a switch on the outcome.
  // Every shot ends with c = 1 and r = 1; the tries t are geometric, P(t = 1) = 1/2.
  const std::string rt = S + "qubit q;\nbit c;\nbit[5] w;\nbit r;\nint n = 0;\n"
                             "while (n < 20) {\n  reset q;\n  h q;\n  c = measure q;\n  n += 1;\n"
                             "  switch (int(c)) { case 1 { break; } default { } }\n}\nw = n;\nr = measure q;\n";
  const std::uint64_t shots = 2000;
  std::uint64_t first = 0;
  for (const auto& [k, n] : shots_of(rt, shots, 21)) {
    EXPECT_TRUE(k[0] == '1' && k.back() == '1') << k;
    if (std::stoi(k.substr(1, 5), nullptr, 2) == 1) first += n;
  }
  EXPECT_NEAR(double(first) / shots, 0.5, 5 * std::sqrt(0.25 / shots));
}

TEST(Qasm3, EndInASubroutineEndsTheProgram) {
  // classical.rst: `end;` terminates the program from any scope. Statically the circuit ends
  // at the call: one x.
  const std::string text = S + "def stop() { for int i in [0:3] { if (i == 1) end; } }\nqubit q;\nx q;\nstop();\nx q;\nh q;\n";
  EXPECT_LT(diff(unitary_of(text), X()), 1e-12);
  // Run time: a shot that measures c = 1 ends before x r (keys: r c): "01" or "10", half each.
  const std::string rt = S + "def stop() { end; }\nqubit q;\nqubit v;\nbit c;\nbit r;\nh q;\nc = measure q;\n"
                             "if (c == 1) { stop(); }\nx v;\nr = measure v;\n";
  const std::uint64_t shots = 2000;
  const auto counts = shots_of(rt, shots, 22);
  std::uint64_t ended = 0;
  for (const auto& [k, n] : counts) {
    EXPECT_TRUE(k == "01" || k == "10") << k;
    if (k == "01") ended += n;
  }
  EXPECT_NEAR(double(ended) / shots, 0.5, 5 * std::sqrt(0.25 / shots));
}

TEST(Qasm3, EndInAnIncludedFileEndsTheProgram) {
  const auto dir = std::filesystem::temp_directory_path() / ("qlasim_end_include_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "stop.inc") << "x q;\nend;\n";
  const Circuit c = qasm::parse(S + "qubit q;\ninclude \"stop.inc\";\nx q;\n", (dir / "main.qasm").string());
  std::filesystem::remove_all(dir);
  EXPECT_LT(diff(ref::circuit_operator(c), X()), 1e-12);  // one x: the second is after the end
}

TEST(Qasm3, InTestsMembershipOfAnIndexSet) {
  // i = 0..9: {0, 3} twice (q[0] back to 0), 0:2:8 five times, 9:-3:0 = {9, 6, 3, 0} four
  // times, "not 1 and in 1:2" once (i = 2): x on q[1] and q[3].
  const std::string text = S + "qubit[4] q;\nfor int i in [0:9] {\n  if (i in {0, 3}) x q[0];\n  if (i in [0:2:8]) x q[1];\n"
                               "  if (i in [9:-3:0]) x q[2];\n  if (!(i in {1}) && i in [1:2]) x q[3];\n}\n";
  EXPECT_LT(diff(unitary_of(text), op(4, {}, {3}, X()) * op(4, {}, {1}, X())), 1e-12);
  // Run time: c is 2 or 3 (half each); r = 1 exactly when int(c) is in [3:5]. Keys r c[1] c[0].
  const std::string rt = S + "qubit[2] q;\nqubit v;\nbit[2] c;\nbit r;\nh q[0];\nx q[1];\nc = measure q;\n"
                             "if (int(c) in [3:5]) x v;\nr = measure v;\n";
  for (const auto& [k, n] : shots_of(rt, 400, 23)) EXPECT_TRUE(k == "010" || k == "111") << k;
  EXPECT_EQ(error_of(S + "bool b = 1.5 in {1};\n"), "t.qasm:2:10: 'in' tests integers against integers, found float");
  EXPECT_EQ(error_of(S + "bool b = 1 in 2;\n"), "t.qasm:2:15: expected a set {a, b, ...} or a range [start:stop] after 'in', found number '2'");
}

TEST(Qasm3, ControlFlowMisuseIsReportedWhereItIsWritten) {
  // classical.rst: break and continue outside a loop are errors (also in a subroutine that is
  // never called); a switch needs a case and constant labels; return in a subroutine without a
  // return type takes no value.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {S + "break;\n", "t.qasm:2:1: 'break' is only allowed inside a 'for' or 'while' loop"},
      {S + "def f() { if (true) { continue; } }\n",
       "t.qasm:2:23: 'continue' is only allowed inside a 'for' or 'while' loop (subroutine 'f' has none around it)"},
      {S + "for int i in [0:1] { def f() { break; } }\n",
       "t.qasm:2:32: 'break' is only allowed inside a 'for' or 'while' loop (subroutine 'f' has none around it)"},
      {S + "int w = 1;\nswitch (w) { default { } }\n", "t.qasm:3:1: 'switch' needs at least one 'case'"},
      {S + "int w = 1;\nint j = 1;\nswitch (w) { case 0, j + 1 { } }\n",
       "t.qasm:4:22: a case label must be a constant expression; it uses 'j', which is not a constant"},
      {S + "def g() { return 3; }\n", "t.qasm:2:18: subroutine 'g' has no return type, so 'return' takes no value"},
      {S + "def g() -> int { return; }\n", "t.qasm:2:18: subroutine 'g' has a return type, so 'return' needs a value"},
      {S + "qubit q;\nelse x q;\n", "t.qasm:3:1: 'else' without an 'if' before it"},
      {S + "qubit q;\ncase 1 { }\nx q;\n", "t.qasm:3:1: 'case' is only allowed inside a 'switch'"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(error_of(text), message) << text;
}

TEST(Qasm3, SteppedAndSetSlicesOfClassicalValuesAndBits) {
  // types.rst: int[32] 15 sliced [0:2:31] takes bits 0, 2, ..., 30: bits 0 and 2 are set, so 3.
  // c = "10101010": c[1:2:7] = bits 1, 3, 5, 7 = 15; c[{0, 3}] = c[0] + 2 c[3] = 2.
  // m[{0, 4}] = 2 writes 0 to bit 0 and 1 to bit 4: 15 - 1 + 16 = 30. c[0:3:7] = 7 sets bits
  // 0, 3, 6: "11101011". Each test that holds flips one qubit: all four flip.
  const std::string text = S + "qubit[4] q;\n{\n  int[32] m = 15;\n  bit[16] e = m[0:2:31];\n  if (e == 3) x q[0];\n"
                               "  bit[8] c = \"10101010\";\n  if (c[1:2:7] == 15 && c[{0, 3}] == 2) x q[1];\n"
                               "  m[{0, 4}] = 2;\n  if (m == 30) x q[2];\n  c[0:3:7] = 7;\n  if (c == \"11101011\") x q[3];\n}\n";
  EXPECT_LT(diff(unitary_of(text), op(4, {}, {3}, X()) * op(4, {}, {2}, X()) * op(4, {}, {1}, X()) * op(4, {}, {0}, X())),
            1e-12);
  // A set slice as a measurement target: q[0] -> d[3], q[1] -> d[0].
  const Circuit m = qasm::parse(S + "qubit[2] q;\nbit[4] d;\nd[{3, 0}] = measure q;\n", "t.qasm");
  ASSERT_EQ(m.ops().size(), 2u);
  EXPECT_EQ(m.ops()[0].clbits, std::vector<int>{3});
  EXPECT_EQ(m.ops()[1].clbits, std::vector<int>{0});
  // Run time: c[2] = 1, c[1] = 0, c[0] random; c[{2, 0}] is 3 exactly when c[0] = 1. Keys r c.
  const std::string rt = S + "qubit[3] q;\nqubit v;\nbit[3] c;\nbit r;\nh q[0];\nx q[2];\nc = measure q;\n"
                             "if (c[{2, 0}] == 3) x v;\nr = measure v;\n";
  for (const auto& [k, n] : shots_of(rt, 400, 24)) EXPECT_TRUE(k == "1101" || k == "0100") << k;
}

TEST(Qasm3, LetConcatenatesBitRegisters) {
  // types.rst: registers of the same type concatenate into a reference to their bits.
  // ab = b ++ a is bits (2, 0, 1): q[0] -> b = clbit 2, q[1] -> a[0] = 0, q[2] -> a[1] = 1.
  const std::string decl = S + "qubit[3] q;\nqubit v;\nbit[2] a;\nbit b;\nbit r;\nlet ab = b ++ a;\n";
  const Circuit m = qasm::parse(decl + "ab = measure q;\n", "t.qasm");
  ASSERT_EQ(m.ops().size(), 3u);
  EXPECT_EQ(m.ops()[0].clbits, std::vector<int>{2});
  EXPECT_EQ(m.ops()[1].clbits, std::vector<int>{0});
  EXPECT_EQ(m.ops()[2].clbits, std::vector<int>{1});
  // Run time: q = 011 gives b = 1, a = 01, so ab = 1 + 2 = 3 and r = 1. Keys r b a[1] a[0].
  const auto counts = shots_of(decl + "x q[0];\nx q[1];\nab = measure q;\nif (ab == 3) x v;\nr = measure v;\n", 100, 25);
  ASSERT_EQ(counts.size(), 1u);
  EXPECT_EQ(counts.begin()->first, "1101");
}

TEST(Qasm3, RegisterMisuseIsReported) {
  // types.rst: a register cannot be concatenated with any part of itself, nor indexed by an
  // empty index set; concatenation joins registers of one type.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {S + "qubit[2] q;\nlet r = q[0] ++ q[0];\n",
       "t.qasm:3:17: a register cannot be concatenated with any part of itself: qubit q[0] is on both sides of '++'"},
      {S + "bit[2] a;\nlet w = a ++ a[1];\n",
       "t.qasm:3:14: a register cannot be concatenated with any part of itself: 'a' shares bits with the left side of '++'"},
      {S + "qubit[2] q;\nbit[2] a;\nlet u = a ++ q;\n", "t.qasm:4:11: '++' joins registers of the same type; this joins bits and qubits"},
      {S + "qubit[2] q;\nx q[1:0];\n",
       "t.qasm:3:4: the index set selects no element of 'q'; a register cannot be indexed by an empty index set"},
      {S + "bit[2] a;\nbit[2] b;\nbit[4] ab = a ++ b;\n",
       "t.qasm:4:15: register concatenation '++' is only supported in a 'let' alias (let ab = a ++ b;), not as a value"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(error_of(text), message) << text;
}

TEST(Qasm3, UnsupportedConstructsAndKeywordNamesAreNamed) {
  // Refusals name the construct, initialised or not; keywords are reserved (types.rst: an
  // identifier may not override a reserved identifier).
  const std::vector<std::pair<std::string, std::string>> cases = {
      {S + "array[int[8], 2] a = {1, 2};\n", "t.qasm:2:1: 'array' is not supported (qlasim has no classical arrays)"},
      {S + "complex[float[64]] c = 2.5 + 3.5im;\n", "t.qasm:2:1: 'complex' is not supported (qlasim has no complex classical values)"},
      {S + "float f = 2 * 3.5im;\n", "t.qasm:2:15: imaginary number '3.5im' is not supported (qlasim has no complex values)"},
      {S + "float f = 3.5 im;\n", "t.qasm:2:11: imaginary number '3.5 im' is not supported (qlasim has no complex values)"},
      {S + "int[65] w;\n", "t.qasm:2:5: width 65 is out of range, allowed 1..64"},
      {S + "int for = 1;\n", "t.qasm:2:5: 'for' is a keyword and cannot be used as a name"},
      {S + "qubit[2] in;\n", "t.qasm:2:10: 'in' is a keyword and cannot be used as a name"},
      {S + "def f(int end) { }\n", "t.qasm:2:11: 'end' is a keyword and cannot be used as a name"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(error_of(text), message) << text;
}

TEST(Qasm3, UndefinedNamesAreReportedWhereverTheyStand) {
  // Whether a name is declared does not depend on measured values: a run-time program is
  // refused at load, not in the first shot that reaches the name; code that never runs is checked.
  EXPECT_EQ(error_of(S + "qubit[2] q;\nbit[3] c;\nh q;\nc[0:1] = measure q;\nif (int(c) == 7) { foo q[1]; }\n"),
            "t.qasm:6:20: undefined gate 'foo'");
  EXPECT_EQ(error_of(S + "qubit q;\ndef f() { foo q; }\nif (false) { bar q; rz(zz) q; int w = g(1); }\nx q;\n"),
            "t.qasm:3:11: undefined gate 'foo'\nt.qasm:4:14: undefined gate 'bar'\nt.qasm:4:24: undefined name 'zz'\n"
            "t.qasm:4:39: undefined function 'g'");
  EXPECT_EQ(error_of("qubit q;\nif (false) { h q; }\n"),
            "t.qasm:2:14: undefined gate 'h' (did you forget 'include \"stdgates.inc\";'?)");
  EXPECT_EQ(error_of(S + "qubit q;\n{ int w = 1; }\nif (false) { rz(w) q; }\n"), "t.qasm:4:17: undefined name 'w'");
  // Not refused: a subroutine calling one defined after it and reading a constant declared
  // after it (both exist when it runs), block-local names, loop variables, included gates.
  EXPECT_EQ(params_of(S + "qubit q;\ndef f() -> int { return g() + 1; }\ndef g() -> int { return N; }\nconst int N = 2;\n"
                          "if (false) { int w = 1; w += f(); rz(w) q; }\nfor int i in [0:0] { rz(f() + i) q; }\n"),
            std::vector<double>{3});
}

TEST(Qasm3, GateNamesCannotBeDeclaredAgain) {
  // scope.rst: gates have global scope and may not be shadowed; stdgates.inc's gates are gates.
  EXPECT_EQ(error_of(S + "int h = 1;\n"),
            "t.qasm:2:1: 'h' is already the name of a gate (built in or from stdgates.inc); gates have global scope, so no "
            "variable, qubit or subroutine can take their names");
  EXPECT_EQ(error_of("qubit U;\n"),
            "t.qasm:1:1: 'U' is already the name of a gate (built in); gates have global scope, so no variable, qubit or "
            "subroutine can take their names");
  EXPECT_EQ(error_of(S + "gate g a { x a; }\nqubit q;\n{ bit g; }\n"),
            "t.qasm:4:3: 'g' is already the name of a gate (defined at t.qasm:2:6); gates have global scope, so no "
            "variable, qubit or subroutine can take their names");
  EXPECT_EQ(error_of("qubit h;\nqubit t;\n"), "");  // no stdgates.inc: h and t are not gates
  // Also where the declaration does not run at load: after a run-time construct, in a branch
  // never taken, in a subroutine never called.
  const std::string taken = "' is already the name of a gate (built in or from stdgates.inc); gates have global scope, so "
                            "no variable, qubit or subroutine can take their names";
  EXPECT_EQ(error_of(S + "qubit q;\nbit c;\nc = measure q;\nint z = 7 / (int(c) + 1);\n"), "t.qasm:5:1: 'z" + taken);
  EXPECT_EQ(error_of(S + "if (false) { int h = 1; }\ndef f() { bit s; }\n"),
            "t.qasm:2:14: 'h" + taken + "\nt.qasm:3:11: 's" + taken);
}

TEST(Qasm3, MixedSignednessFollowsTheUsualArithmeticConversions) {
  // C99's rules, as the spec's promotion rules say: operands below int's rank (64 bits) promote to
  // int, so uint[8] 200 * int[8] 1 is 200 (not -56 as an int[8]); signed with unsigned of equal rank
  // (64 bits) becomes unsigned. Values worked out by hand.
  EXPECT_EQ(holds("uint[8] a = 200;\nint[8] b = 1;\nint[32] r = a * b;", "r == 200"), kTrue);
  EXPECT_EQ(holds("uint[8] a = 200;\nint[8] b = -1;\nint[32] r = a + b;", "r == 199"), kTrue);
  EXPECT_EQ(holds("uint[16] a = 40000;\nint[16] b = 0;\nint[32] r = a + b;", "r == 40000"), kTrue);
  EXPECT_EQ(holds("uint[32] a = 3000000000;\nint[32] b = 0;\nint r = a + b;", "r == 3000000000"), kTrue);
  EXPECT_EQ(holds("uint[8] a = 2;\nint[8] b = 7;\nint r = a ** b;", "r == 128"), kTrue);
  EXPECT_EQ(holds("uint[8] a = 200;\nuint[8] b = 100;\nint r = a + b;", "r == 300"), kTrue);  // C: int 300
  EXPECT_EQ(holds("uint[8] u = 1;\nint r = -u;", "r == -1"), kTrue);
  // (2^64 - 2) / 2 = 2^63 - 1: int 2 converts to unsigned.
  EXPECT_EQ(holds("uint[64] a = 18446744073709551614;\nint b = 2;\nuint[64] r = a / b;", "r == 9223372036854775807"),
            kTrue);
  // Comparisons compare the converted values, as C does: 2^63 as uint[64] is above 1; int -1
  // becomes 2^64 - 1 against a uint (C's -1 < 1u is false); int[8] and uint[8] both become int.
  EXPECT_EQ(holds("uint[64] a = 9223372036854775808;", "a > 1"), kTrue);
  EXPECT_EQ(holds("int i = -1;\nuint j = 1;", "i < j"), kFalse);
  EXPECT_EQ(holds("int[8] i = -1;\nuint[8] j = 1;", "i < j"), kTrue);
  EXPECT_EQ(holds("uint[64] a = 18446744073709551615;\nuint[64] b = 1;", "a % 7 == 1 && mod(a, 7) == 1 && a > b"), kTrue);
}

TEST(Qasm3, NanIsUnordered) {
  // IEEE 754: every ordered comparison with NaN is false, and != is true (also f != f).
  const std::string f = "float f = sqrt(-1.0);";
  EXPECT_EQ(holds(f, "f == 1.0"), kFalse);
  EXPECT_EQ(holds(f, "f == f"), kFalse);
  EXPECT_EQ(holds(f, "f != f"), kTrue);
  EXPECT_EQ(holds(f, "f < 1.0 || f >= 1.0 || f <= f || f > f"), kFalse);
  EXPECT_EQ(holds(f, "!(f == 1.0)"), kTrue);
}

TEST(Qasm3, BoolsPromoteToIntAndBitsHaveNoArithmetic) {
  EXPECT_EQ(holds("bool a = true;\nbool b = true;\nint n = a + b;", "n == 2"), kTrue);
  EXPECT_EQ(holds("bool a = false;\nbool b = true;\nint n = a - b;", "n == -1"), kTrue);
  EXPECT_EQ(holds("bool yes = true;\nint n = yes + 1;", "n == 2 && -yes == -1"), kTrue);
  // bit has bitwise operators, shifts and comparisons in the spec, no arithmetic: refused, at
  // load and at run time, with the cast to write.
  const std::string two = "'+' of bit and bit needs a cast: OpenQASM 3 gives bits bitwise operators, shifts and "
                          "comparisons only; write uint[1](...) to compute with the bits as an integer";
  EXPECT_EQ(error_of("bit a;\nbit b;\nint n = a + b;\n"), "t.qasm:3:11: " + two);
  EXPECT_EQ(run_error_of(S + "qubit q;\nbit a;\nbit b;\na = measure q;\nint n = a + b;\n"), "t.qasm:6:11: " + two);
  EXPECT_EQ(error_of("bit[2] a;\nint n = a * 2;\n"),
            "t.qasm:2:11: '*' of bit[2] and int needs a cast: OpenQASM 3 gives bits bitwise operators, shifts and "
            "comparisons only; write uint[2](...) to compute with the bits as an integer");
  EXPECT_EQ(error_of("bit[2] a;\nint n = -a;\n"),
            "t.qasm:2:9: '-' of bit[2] needs a cast: OpenQASM 3 gives bits no arithmetic; write uint[2](...) to "
            "negate the bits as an integer");
  // What the spec does define for bits still works: bitwise operators, shifts, comparisons, casts.
  EXPECT_EQ(holds("bit[2] a = \"01\";\nbit[2] b = \"10\";", "(a | b) == 3 && (a << 1) == b && uint[2](a) + 1 == 2"),
            kTrue);
}

TEST(Qasm3, IntegerLiteralsPast64BitsAreRefused) {
  // An integer literal is of an integer type, and qlasim's have 64 bits: a larger one is refused
  // (it used to saturate to 2^64 - 1), also as a gate parameter; 2^64 - 1 itself is read.
  const std::string range = "' is out of range: integers have at most 64 bits, allowed 0..18446744073709551615; "
                            "write a float with a decimal point or an exponent";
  EXPECT_EQ(error_of(S + "qubit q;\nrx(99999999999999999999) q;\n"), "t.qasm:3:4: integer literal '99999999999999999999" + range);
  EXPECT_EQ(error_of("uint[64] v = 18446744073709551616;\n"), "t.qasm:1:14: integer literal '18446744073709551616" + range);
  EXPECT_EQ(error_of("int v = 0x10000000000000000;\n"), "t.qasm:1:9: integer literal '0x10000000000000000" + range);
  EXPECT_EQ(holds("uint[64] v = 18446744073709551615;", "v + 1 == 0 && v == 0xFFFFFFFFFFFFFFFF"), kTrue);
}

TEST(Qasm3, BitStringsInputsAndIndicesMustHaveTheirType) {
  // A bit string has the register's length (types.rst); bits of other widths convert only by slicing.
  const std::string widths = ": OpenQASM 3 converts bits only to the same width (a bit string has the register's length); "
                             "slice the wider one, e.g. x[0:";
  EXPECT_EQ(error_of("bit[4] c = \"101\";\n"), "t.qasm:1:12: cannot convert bit[3] to bit[4]" + widths + "2]");
  EXPECT_EQ(run_error_of(S + "qubit q;\nbit m = measure q;\nbit[2] c = \"101\";\n"),
            "t.qasm:4:12: cannot convert bit[3] to bit[2]" + widths + "1]");
  EXPECT_EQ(error_of("bit c = \"10\";\n"), "t.qasm:1:9: cannot convert bit[2] to bit" + widths + "0]");
  EXPECT_EQ(holds("bit[4] c = \"0101\";\nbit[4] d;\nd[0:2] = \"101\";", "c == 5 && d == 5"), kTrue);
  // A slice obeys the register rule: bits of its own width only, integers up to 64 bits.
  EXPECT_EQ(error_of("bit[4] c;\nc[0:1] = \"111\";\n"), "t.qasm:2:10: cannot convert bit[3] to bit[2]" + widths + "1]");
  EXPECT_EQ(error_of("bit[4] c;\nbit[2] d;\nc[0:3] = d;\n"), "t.qasm:3:10: cannot convert bit[2] to bit[4]" + widths + "1]");
  EXPECT_EQ(error_of("bit[4] c;\nbit[2] d;\nc = d;\n"), "t.qasm:3:1: cannot convert bit[2] to bit[4]" + widths + "1]");
  EXPECT_EQ(error_of("bit[100] c;\nc[0:69] = 1;\n"),
            "t.qasm:2:11: a bit register of 70 bits can only take a measurement or bits of the same width");
  EXPECT_EQ(holds("bit[4] c;\nbit[2] d = \"10\";\nc[1:2] = d;\nc[3] = 3;", "c == 12"), kTrue);
  // An input outside its type's range is an error naming the input, the value and the range.
  const std::string in = "input uint[4] n;\ninput int[4] k;\n";
  EXPECT_EQ(error_of(in, {}, {{"n", "17"}, {"k", "0"}}), "t.qasm:1:1: input 'n': value 17 is out of the range of uint[4], allowed 0..15");
  EXPECT_EQ(error_of(in, {}, {{"n", "-1"}, {"k", "0"}}), "t.qasm:1:1: input 'n': value -1 is out of the range of uint[4], allowed 0..15");
  EXPECT_EQ(error_of(in, {}, {{"n", "15"}, {"k", "8"}}), "t.qasm:2:1: input 'k': value 8 is out of the range of int[4], allowed -8..7");
  EXPECT_EQ(error_of(in, {}, {{"n", "15"}, {"k", "-8"}}), "");
  EXPECT_EQ(error_of("input int k;\n", {}, {{"k", "-9223372036854775809"}}),
            "t.qasm:1:1: input 'k': value -9223372036854775809 is out of the range of int, allowed "
            "-9223372036854775808..9223372036854775807");
  EXPECT_EQ(error_of("input uint k;\n", {}, {{"k", "18446744073709551616"}}),
            "t.qasm:1:1: input 'k': value 18446744073709551616 is out of the range of uint, allowed 0..18446744073709551615");
  EXPECT_EQ(error_of("input bit k;\n", {}, {{"k", "10"}}), "t.qasm:1:1: input 'k': '10' has 2 bits, the type 1");
  // An index is an integer (signed or unsigned); bool and bit need a cast.
  EXPECT_EQ(error_of(S + "qubit[2] q;\nx q[true];\n"),
            "t.qasm:3:5: an index must be an integer (int or uint), found bool; cast it: int(...)");
  EXPECT_EQ(run_error_of(S + "qubit[2] q;\nbit b = measure q[0];\nx q[b];\n"),
            "t.qasm:4:5: an index must be an integer (int or uint), found bit; cast it: int(...)");
  EXPECT_EQ(holds("bool yes = true;\nbit[2] c = \"10\";", "c[int(yes)] == 1"), kTrue);
}

TEST(Qasm3, RangesWithHugeStepsStopAtTheirEnd) {
  // 1 + (2^63 - 1) overflows: the range 1:2^63-1:1 is {1} (it pushed a negative index).
  EXPECT_EQ(holds("bit[2] c = \"11\";\nc[1:9223372036854775807:1] = 0;", "c == 1"), kTrue);
  EXPECT_EQ(holds("bit[3] c = \"111\";\nc[2:-9223372036854775807:0] = 0;", "c == 3"), kTrue);
  const Circuit c = qasm::parse(S + "qubit[2] q;\nh q[1:9223372036854775807:1];\n", "t.qasm");
  ASSERT_EQ(c.ops().size(), 1U);
  EXPECT_EQ(c.ops()[0].targets, std::vector<Qubit>{1});
  // A loop stops where the next value would pass its end or overflow: once each here.
  const Circuit l = qasm::parse(S + "qubit q;\nfor int i in [-2:-9223372036854775807:-9223372036854775807] { x q; }\n"
                                    "for int i in [9223372036854775806:9223372036854775807:9223372036854775807] { y q; }\n"
                                    "for int i in [5:3:5] { z q; }\nfor int i in [5:3:4] { h q; }\n", "t.qasm");
  std::vector<std::string> names;
  for (const auto& g : l.ops()) names.push_back(g.name());
  EXPECT_EQ(names, (std::vector<std::string>{"x", "y", "z"}));
}

TEST(Qasm3, MembershipInARangeWithAMeasuredStepRunsPerShot) {
  EXPECT_EQ(holds("", "2 in [0:1:4] && !(3 in [0:2:4]) && 3 in [5:-2:1]"), kTrue);
  EXPECT_EQ(error_of("int s = 0;\nbool b = 2 in [0:s:4];\n"), "t.qasm:2:18: a range step cannot be 0");
  // m = 1 makes the step 1 and 2 is in [0:1:4]: x undoes the 1, so r is 0 in every shot (it
  // would equal m if x were not applied).
  const auto counts = shots_of(S + "qubit q;\nbit m;\nbit r;\nh q;\nm = measure q;\n"
                                   "if (m) { if (2 in [0:int(m):4]) x q; }\nr = measure q;\n",
                               200, 5);
  EXPECT_EQ(counts.size(), 2U);
  EXPECT_GT(counts.at("00"), 60U);  // binomial(200, 1/2): 60 is 5.7 sigma below the mean
  EXPECT_GT(counts.at("01"), 60U);  // r m
  // A step measured 0 is the run-time error in the shots where it is 0.
  EXPECT_EQ(run_error_of(S + "qubit q;\nbit m = measure q;\nbool b = 2 in [0:int(m):4];\n"), "t.qasm:4:18: a range step cannot be 0");
}

TEST(Qasm3, ConcatenatingLargeRegistersIsLinear) {
  // 2^18 elements on each side: comparing every pair (as the overlap check did) takes minutes.
  const Circuit c = qasm::parse(S + "qubit[262144] a;\nqubit[262144] b;\nlet ab = a ++ b;\nx ab[524287];\n", "t.qasm");
  ASSERT_EQ(c.ops().size(), 1U);
  EXPECT_EQ(c.ops()[0].targets, std::vector<Qubit>{524287});
  EXPECT_EQ(error_of("bit[262144] a;\nbit[262144] b;\nlet ab = a ++ b;\n"), "");
  EXPECT_EQ(error_of("bit[262144] a;\nbit[262144] b;\nlet ab = a ++ b ++ a[262143];\n"),
            "t.qasm:3:20: a register cannot be concatenated with any part of itself: 'a' shares bits with the left side of '++'");
}

TEST(Qasm3, ModOfBitsNeedsACastAsPercentDoes) {
  const std::string cast = " needs a cast: OpenQASM 3 gives bits bitwise operators, shifts and comparisons only; write uint[2](...) "
                           "to compute with the bits as an integer";
  EXPECT_EQ(error_of("bit[2] c;\nint x = mod(c, 2);\n"), "t.qasm:2:9: 'mod' of bit[2] and int" + cast);
  EXPECT_EQ(error_of("bit[2] c;\nint x = c % 2;\n"), "t.qasm:2:11: '%' of bit[2] and int" + cast);
  EXPECT_EQ(holds("bit[2] c = \"11\";", "mod(uint[2](c), 2) == 1"), kTrue);
}

TEST(Qasm2, ARangeIndexIsNotPartOfOpenQasm2) {
  EXPECT_EQ(error_of("OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[2];\nh q[0:1];\n"),
            "t.qasm:4:6: indexing with a range or a list is not part of OpenQASM 2.0 (a file with an 'OPENQASM 3.0;' "
            "header is read as OpenQASM 3.0)");
}

TEST(Qasm3, CountsAreKeyedByQubitsWhenNothingIsMeasured) {
  // The documented rule, on both paths: counts by the qubits when the program never measures,
  // whatever values its bits were given ("01" makes the program run-time, "00" does not).
  for (const std::string bits : {"01", "00"}) {
    const qasm::Program p = qasm::load(S + "qubit q;\nbit[2] o = \"" + bits + "\";\nh q;\n", "t.qasm");
    Rng rng(5);
    const auto counts = p.is_static() ? run_circuit(p.circuit(), 200, rng).counts : run_program_shots(p, 200, rng);
    ASSERT_EQ(counts.size(), 2U) << bits;
    EXPECT_EQ(counts.begin()->first, "0");
    EXPECT_GT(counts.at("0"), 60U);  // binomial(200, 1/2): 60 is 5.7 sigma below the mean
    EXPECT_GT(counts.at("1"), 60U);
  }
  // A program that measures is keyed by its bits, here o[1]o[0] with o[0] set and o[1] measured.
  const auto counts = shots_of(S + "qubit q;\nbit[2] o = \"01\";\nx q;\no[1] = measure q;\n", 10, 5);
  EXPECT_EQ(counts, (std::map<std::string, std::uint64_t>{{"11", 10}}));
}
