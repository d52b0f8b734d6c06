// Malformed OpenQASM: each input with the exact message (file:line:col: expected ..., found ...).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <unistd.h>

#include "circuit/error.hpp"
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/qasm.hpp"
#include "test_helpers.hpp"

using namespace qlasim;
using qasm_test::header2;
using qasm_test::header3;

namespace {

// The full message of the ParseErrors thrown for `text` (named "t.qasm"), or "" if none.
std::string error_of(const std::string& text, const qasm::Limits& limits = {}) {
  try {
    qasm::parse(text, "t.qasm", limits);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

struct Case {
  const char* name;
  std::string text;
  std::string message;
};

// Header lines are lines 1-2, so the first statement of a body is on line 3.
const std::string H = header2();
const std::string Q = header2() + "qreg q[2];\ncreg c[2];\n";  // body starts on line 5

std::vector<Case> cases() {
  return {
      // No header: OpenQASM 3.0 (so without stdgates.inc there is no h), and an empty file is a program.
      {"MissingHeader", "qreg q[1];\nh q[0];\n", "t.qasm:2:1: undefined gate 'h' (did you forget 'include \"stdgates.inc\";'?)"},
      {"EmptyFile", "", ""},
      {"BadVersion", "OPENQASM 4.0;\n", "t.qasm:1:10: unsupported OpenQASM version 4.0, supported: 2.0, 3.0"},
      {"HeaderWithoutSemicolon", "OPENQASM 2.0\nqreg q[1];\n", "t.qasm:2:1: expected ';', found 'qreg'"},
      {"MissingSemicolon", Q + "h q[0]\nx q[1];\n", "t.qasm:6:1: expected ';', found 'x'"},
      {"TruncatedFile", Q + "cx q[0],", "t.qasm:5:9: expected a qubit or quantum register, found end of file"},
      {"UndefinedGate", Q + "foo q[0];\n", "t.qasm:5:1: undefined gate 'foo'"},
      {"GateWithoutInclude", "OPENQASM 2.0;\nqreg q[1];\nh q[0];\n",
       "t.qasm:3:1: undefined gate 'h' (did you forget 'include \"qelib1.inc\";'?)"},
      {"UndefinedRegister", Q + "h r[0];\n", "t.qasm:5:3: undefined quantum register 'r'"},
      {"ClassicalAsQuantum", Q + "h c[0];\n", "t.qasm:5:3: 'c' is a classical register, expected a quantum one"},
      {"IndexOutOfRange", Q + "x q[2];\n", "t.qasm:5:5: index 2 is out of range for register 'q' of size 2, allowed 0..1"},
      {"HugeIndex", Q + "x q[99999999999999999999999];\n",
       "t.qasm:5:5: index 99999999999999999999999 is out of range for register 'q' of size 2, allowed 0..1"},
      {"WrongArity", Q + "cx q[0];\n", "t.qasm:5:1: gate 'cx' takes 2 qubit arguments, found 1"},
      {"WrongParameterCount", Q + "rz q[0];\n", "t.qasm:5:1: gate 'rz' takes 1 parameter, found 0"},
      {"SameQubitTwice", Q + "cx q[0],q[0];\n", "t.qasm:5:9: qubit q[0] is used twice in one call of 'cx'"},
      {"RegisterSizeMismatch", H + "qreg a[2];\nqreg b[3];\ncx a, b;\n",
       "t.qasm:5:7: register 'b' has size 3 but 'a' has size 2; registers used together must have the same size"},
      {"TooManyQubits", H + "qreg a[1048576];\nqreg b[1];\n",
       "t.qasm:4:8: qubit register 'b' of size 1 makes 1048577 qubits, allowed at most 1048576"},
      {"ZeroSizeRegister", H + "qreg a[0];\n", "t.qasm:3:8: register size 0 is out of range, allowed 1..1048576"},
      {"DuplicateRegister", H + "qreg a[1];\ncreg a[1];\n", "t.qasm:4:6: register 'a' is already declared"},
      {"HugeNumber", Q + "rz(1e999) q[0];\n", "t.qasm:5:4: number '1e999' is out of the range of a double (about 1.8e308)"},
      {"InfiniteParameter", Q + "rz(1/0) q[0];\n", "t.qasm:5:5: parameter evaluates to inf, a gate parameter must be finite"},
      {"NaNParameter", Q + "rz(sqrt(-1)) q[0];\n", "t.qasm:5:4: parameter evaluates to nan, a gate parameter must be finite"},
      {"UnknownNameInExpression", Q + "rz(theta) q[0];\n",
       "t.qasm:5:4: undefined name 'theta' in a parameter expression (only numbers, pi and functions are allowed outside "
       "gate definitions)"},
      {"UnbalancedParenthesis", Q + "rz((1+2) q[0];\n", "t.qasm:5:10: expected ')', found 'q'"},
      {"UnexpectedCharacter", Q + "h q[0]; $\n", "t.qasm:5:9: expected a statement, found '$'"},
      {"ControlCharacter", Q + "h q[0];\x01\n", "t.qasm:5:8: unexpected character 0x01"},
      {"UnterminatedComment", Q + "h q[0]; /* never closed\n", "t.qasm:5:9: unterminated /* comment"},
      {"UnterminatedString", H + "include \"x.inc;\n", "t.qasm:3:9: unterminated string"},
      {"MalformedNumber", Q + "rz(2pi) q[0];\n", "t.qasm:5:4: malformed number '2pi'"},
      {"RecursiveGate", H + "gate g a { g a; }\n",
       "t.qasm:3:12: gate 'g' calls itself; recursive gate definitions are not allowed"},
      {"GateCallsLaterGate", H + "gate f a { g a; }\ngate g a { x a; }\n",
       "t.qasm:3:12: undefined gate 'g'; a gate body can only call gates defined before it"},
      {"UnknownArgumentInBody", H + "gate g a { h b; }\n", "t.qasm:3:14: 'b' is not a qubit argument of gate 'g'"},
      {"UnclosedGateBody", H + "gate g a { h a;\n", "t.qasm:4:1: expected '}' to close gate 'g', found end of file"},
      {"DuplicateGate", H + "gate g a { h a; }\ngate g a { x a; }\n", "t.qasm:4:6: gate 'g' is already defined"},
      {"MeasureSizeMismatch", H + "qreg q[2];\ncreg c[3];\nmeasure q -> c;\n",
       "t.qasm:5:14: measure: quantum register 'q' has 2 qubits but classical register 'c' has 3 bits; registers "
       "measured together must have the same size"},
      {"MeasureArrowMissing", Q + "measure q[0] c[0];\n", "t.qasm:5:14: expected '->', found 'c'"},
      {"IfValueTooLarge", Q + "if(c==4) x q[0];\n", "t.qasm:5:7: value 4 does not fit in the 2 bits of 'c'"},
      {"IfOnBitIn2", Q + "if(c[0]==1) x q[0];\n", "t.qasm:5:5: OpenQASM 2.0 compares a whole register: expected '==', found '['"},
      {"OpaqueApplied", H + "opaque magic a;\nqreg q[1];\nmagic q[0];\n",
       "t.qasm:5:1: gate 'magic' is opaque (declared without a body), so qlasim cannot apply it"},
      {"MissingInclude", H + "include \"does-not-exist.inc\";\n", "t.qasm:3:9: cannot open include file 'does-not-exist.inc': no such file"},
      {"DeviceInclude", H + "include \"/dev/zero\";\n", "t.qasm:3:9: cannot open include file '/dev/zero': not a regular file"},
      {"DirectoryInclude", H + "include \"/tmp\";\n", "t.qasm:3:9: cannot open include file '/tmp': not a regular file"},
      {"Qasm3Unsupported", header3() + "qubit[1] q;\ncomplex[float[64]] z;\n",
       "t.qasm:4:1: 'complex' is not supported (qlasim has no complex classical values)"},
      {"Qasm3Pow", header3() + "qubit[1] q;\npow(k) @ x q[0];\n", "t.qasm:4:5: undefined name 'k'"},
      {"Qasm3CtrlArity", header3() + "qubit[3] q;\nctrl(2) @ x q[0], q[1];\n",
       "t.qasm:4:11: gate 'x' takes 3 qubit arguments with its modifiers, found 2"},
      {"Qasm3Range", header3() + "qubit[3] q;\nx q[0:3];\n",
       "t.qasm:4:7: index 3 is out of range for register 'q' of size 3, allowed 0..2 (or -3..-1 from the end)"},
  };
}

}  // namespace

TEST(QasmErrors, EachMalformedInputHasItsMessage) {
  const auto all = cases();
  ASSERT_GE(all.size(), 25u);
  for (const auto& k : all) EXPECT_EQ(error_of(k.text), k.message) << k.name;
}

TEST(QasmErrors, SeveralErrorsAreCollected) {
  const std::string text = Q + "h q[5];\nfoo q[0];\ncx q[0];\nx q[1];\nrz(1/0) q[0];\n";
  try {
    qasm::parse(text, "t.qasm");
    FAIL() << "no error";
  } catch (const qasm::ParseErrors& e) {
    ASSERT_EQ(e.errors().size(), 4u);
    EXPECT_EQ(e.line(), 5u);
    EXPECT_EQ(e.column(), 5u);
    EXPECT_EQ(std::string(e.what()),
              "t.qasm:5:5: index 5 is out of range for register 'q' of size 2, allowed 0..1\n"
              "t.qasm:6:1: undefined gate 'foo'\n"
              "t.qasm:7:1: gate 'cx' takes 2 qubit arguments, found 1\n"
              "t.qasm:9:5: parameter evaluates to inf, a gate parameter must be finite");
  }
}

TEST(QasmErrors, ErrorInsideGateBodySkipsTheBody) {
  // One error for the bad body, none for the statements inside it or the calls of the gate.
  const std::string text = H + "gate g a { h a; bogus a; x a; }\nqreg q[1];\ng q[0];\ny r;\n";
  try {
    qasm::parse(text, "t.qasm");
    FAIL() << "no error";
  } catch (const qasm::ParseErrors& e) {
    // The call of the failed gate g follows from the first error and is not reported again.
    ASSERT_EQ(e.errors().size(), 2u) << e.what();
    EXPECT_EQ(std::string(e.errors()[0].what()), "t.qasm:3:17: undefined gate 'bogus'; a gate body can only call gates defined before it");
    EXPECT_EQ(std::string(e.errors()[1].what()), "t.qasm:6:3: undefined quantum register 'r'");
  }
}

TEST(QasmErrors, ErrorCountIsBounded) {
  std::string text = Q;
  for (int i = 0; i < 100; ++i) text += "foo q[0];\n";
  qasm::Limits limits;
  limits.max_errors = 5;
  try {
    qasm::parse(text, "t.qasm", limits);
    FAIL() << "no error";
  } catch (const qasm::ParseErrors& e) {
    EXPECT_EQ(e.errors().size(), 5u);
  }
}

TEST(QasmErrors, DeepNestingIsRefusedNotACrash) {
  // The 501st '(' (column 504) opens level 501; the error is at the first token inside it.
  std::string deep(100000, '(');
  EXPECT_EQ(error_of(Q + "rz(" + deep + "1) q[0];\n"), "t.qasm:5:505: expression is nested deeper than 500 levels");
  std::string minus(100000, '-');
  EXPECT_NE(error_of(Q + "rz(" + minus + "1) q[0];\n").find("nested deeper than 500 levels"), std::string::npos);
  // Real nesting through sums: each '(' is a level, whatever the chains in between.
  std::string nested;
  for (int i = 0; i < 600; ++i) nested += "1+(";
  nested += "1" + std::string(600, ')');
  EXPECT_EQ(error_of(Q + "rz(" + nested + ") q[0];\n"), "t.qasm:5:1507: expression is nested deeper than 500 levels");
}

TEST(QasmErrors, ExponentialGateExpansionHitsTheOperationLimit) {
  // Each level doubles: 2^40 operations if it were expanded.
  std::string text = H + "gate g0 a { x a; }\n";
  for (int i = 1; i <= 40; ++i)
    text += "gate g" + std::to_string(i) + " a { g" + std::to_string(i - 1) + " a; g" + std::to_string(i - 1) + " a; }\n";
  text += "qreg q[1];\ng40 q[0];\n";
  qasm::Limits limits;
  limits.max_operations = 100000;
  try {
    qasm::parse(text, "t.qasm", limits);
    FAIL() << "no error";
  } catch (const ResourceLimit& e) {
    EXPECT_EQ(std::string(e.what()), "t.qasm:45:1: the circuit exceeds the limit of 100000 operations");
  }
}

namespace {

// `text` and a comment line, `size` bytes in all.
std::string padded(std::string text, std::size_t size) {
  text += "//";
  text.append(size - text.size() - 1, 'x');
  return text + '\n';
}

std::string resource_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const ResourceLimit& e) {
    return e.what();
  }
  return "";
}

std::string too_large(const std::string& file, std::size_t size, std::size_t limit, bool v2) {
  return file + ": the file is " + std::to_string(size) + " bytes, more than the limit of " + std::to_string(limit) +
         " bytes for an OpenQASM " + (v2 ? "2.0" : "3") + " file (Limits::max_file_bytes_qasm" + (v2 ? "2" : "3") +
         "; qlasim run and convert: --max-file-mib)";
}

}  // namespace

// Each version has its own file-size limit (the 3.0 reader's syntax tree is the larger): texts of
// the same size, 2.0 allowed 400 bytes, 3 allowed 200; a text without header goes to the 3.0
// reader; an include is held to the limit of the program including it.
TEST(QasmErrors, FileSizeLimitIsPerVersion) {
  EXPECT_EQ(qasm::Limits{}.max_file_bytes_qasm2, std::size_t{64} << 20);
  EXPECT_EQ(qasm::Limits{}.max_file_bytes_qasm3, std::size_t{16} << 20);
  qasm::Limits limits;
  limits.max_file_bytes_qasm2 = 400;
  limits.max_file_bytes_qasm3 = 200;
  const std::string v2 = padded(header2() + "qreg q[1];\nh q[0];\n", 300);
  const std::string v3 = padded(header3() + "qubit[1] q;\nh q[0];\n", 300);
  const std::string bare = padded("include \"stdgates.inc\";\nqubit[1] q;\nh q[0];\n", 300);
  EXPECT_EQ(qasm::parse(v2, "t.qasm", limits).size(), 1u);
  EXPECT_EQ(qasm::parse(padded(header3() + "qubit[1] q;\nh q[0];\n", 200), "t.qasm", limits).size(), 1u);
  EXPECT_EQ(resource_error([&] { qasm::parse(v3, "t.qasm", limits); }), too_large("t.qasm", 300, 200, false));
  EXPECT_EQ(resource_error([&] { qasm::load(bare, "t.qasm", limits); }), too_large("t.qasm", 300, 200, false));
  qasm::Limits both = limits;  // --max-file-mib sets both
  both.max_file_bytes_qasm2 = both.max_file_bytes_qasm3 = 250;
  EXPECT_EQ(resource_error([&] { qasm::load(v2, "t.qasm", both); }), too_large("t.qasm", 300, 250, true));

  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("qlasim_file_limits_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto file = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return (dir / name).string();
  };
  // Files: read up to the larger limit, then held to their own version's; past both, the size is the file's.
  EXPECT_EQ(qasm::parse_file(file("v2.qasm", v2), limits).size(), 1u);
  const std::string f3 = file("v3.qasm", v3);
  EXPECT_EQ(resource_error([&] { qasm::parse_file(f3, limits); }), too_large(f3, 300, 200, false));
  const std::string big2 = file("big2.qasm", padded(header2() + "qreg q[1];\n", 500));
  EXPECT_EQ(resource_error([&] { qasm::load_file(big2, limits); }), too_large(big2, 500, 400, true));
  const std::string big3 = file("big3.qasm", padded(header3() + "qubit[1] q;\n", 500));
  EXPECT_EQ(resource_error([&] { qasm::read_program(big3, limits); }), too_large(big3, 500, 200, false));
  // A 300-byte include: read by a 2.0 program, refused by a 3.0 one.
  const std::string inc = file("g.inc", padded("gate g a { h a; }\n", 300));
  EXPECT_EQ(qasm::parse_file(file("inc2.qasm", header2() + "include \"g.inc\";\nqreg q[1];\ng q[0];\n"), limits).size(), 1u);
  const std::string inc3 = file("inc3.qasm", header3() + "include \"g.inc\";\nqubit[1] q;\ng q[0];\n");
  EXPECT_EQ(resource_error([&] { qasm::parse_file(inc3, limits); }), too_large(inc, 300, 200, false));
  fs::remove_all(dir);
}

TEST(QasmErrors, GarbageNeverCrashes) {
  // Every prefix of a valid program and a few byte soups: an error or a circuit, nothing else.
  const std::string good = header3() +
                           "qubit[3] q;\nbit[3] c;\ngate g(t) a, b { ctrl @ rz(t) a, b; gphase(-t); }\n"
                           "ctrl @ negctrl @ g(pi/3) q[0], q[1], q[2];\nc = measure q;\nif (c == 2) { x q[0]; }\n";
  for (std::size_t n = 0; n <= good.size(); ++n) {
    try {
      qasm::parse(good.substr(0, n), "t.qasm");
    } catch (const Error&) {
    }
  }
  std::mt19937_64 rng(7);
  for (int i = 0; i < 300; ++i) {
    std::string s = i % 2 ? header2() : header3();
    const int len = static_cast<int>(rng() % 200);
    const std::string alphabet = "qcreg[]();,{}-+*/^@ \n0123456789.xhU CX ctrl negctrl inv measure -> if == pi gate";
    for (int k = 0; k < len; ++k) s += alphabet[rng() % alphabet.size()];
    try {
      qasm::parse(s, "t.qasm");
    } catch (const Error&) {
    }
  }
  SUCCEED();
}
