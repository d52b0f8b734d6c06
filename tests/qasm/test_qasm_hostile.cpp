// Issue 16: inputs that were read wrongly or refused (line ends, byte-order marks, long chains) and
// messages that named the wrong cause. Each case with its exact result or message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "circuit/error.hpp"
#include "circuit/qasm/qasm.hpp"
#include "test_helpers.hpp"

using namespace qlasim;
using qasm_test::header2;
using qasm_test::header3;

namespace {

std::string error_of(const std::string& text) {
  try {
    qasm::parse(text, "t.qasm");
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
  return s;
}

const std::string kBellCommented = header2() +
                                   "// a Bell pair\nqreg q[2]; // two qubits\ncreg c[2];\nh q[0]; /* a block\n"
                                   "comment */ cx q[0],q[1];\nmeasure q -> c;\n";

}  // namespace

TEST(QasmLineEnds, CrCrlfAndLfGiveTheSameCircuit) {
  const Circuit lf = qasm::parse(kBellCommented, "t.qasm");
  ASSERT_EQ(lf.num_qubits(), 2);
  ASSERT_EQ(lf.size(), 4u);  // h, cx, two measures
  EXPECT_EQ(qasm::parse(replace_all(kBellCommented, "\n", "\r\n"), "t.qasm"), lf);
  // A lone CR ends a // comment: before, the comment swallowed the rest of the file ("0 qubits").
  EXPECT_EQ(qasm::parse(replace_all(kBellCommented, "\n", "\r"), "t.qasm"), lf);
}

// The reader is chosen by the header where the lexer finds it: a leading // comment ends at a lone
// CR, and white space and comments may stand between OPENQASM and the version. Before, these 2.0
// files went to the 3.0 reader ("unsupported OpenQASM version 2.0, supported: 2.0, 3.0"), and a
// 3.0 text hidden behind "//..\r" with a 2.0 header in a later comment went to the 2.0 reader.
TEST(QasmLineEnds, TheReaderIsChosenByTheHeaderTheLexerReads) {
  const Circuit lf = qasm::parse(kBellCommented, "t.qasm");
  EXPECT_EQ(qasm::parse(replace_all("// old Mac file\n" + kBellCommented, "\n", "\r"), "t.qasm"), lf);
  const std::string body = kBellCommented.substr(header2().size());
  for (const char* sep : {"\f", "\v", " /* v */ ", "// v\n"})
    EXPECT_EQ(qasm::parse(std::string("OPENQASM") + sep + "2.0;\ninclude \"qelib1.inc\";\n" + body, "t.qasm"), lf) << sep;
  const std::string v3 = "include \"stdgates.inc\";\nqubit[2] q;\nint[8] k = 1;\nrx(k) q[0];\n";
  EXPECT_EQ(qasm::parse("// c\rOPENQASM 3.0;\r" + replace_all(v3, "\n", "\r") + "/*\nOPENQASM 2.0; */\n", "t.qasm"),
            qasm::parse("OPENQASM 3.0;\n" + v3, "t.qasm"));
}

TEST(QasmLineEnds, ErrorPositionsCountEveryKindOfLineEnd) {
  const std::string text = header2() + "qreg q[2];\ncreg c[2];\nfoo q[0];\n";  // the bad line is 5
  for (const char* eol : {"\n", "\r\n", "\r"})
    EXPECT_EQ(error_of(replace_all(text, "\n", eol)), "t.qasm:5:1: undefined gate 'foo'") << "line end " << (eol[0] == '\r' ? (eol[1] ? "CRLF" : "CR") : "LF");
  // Mixed line ends count one line each; "\r\n" is one line end, not two.
  EXPECT_EQ(error_of("OPENQASM 2.0;\rinclude \"qelib1.inc\";\r\nqreg q[1];\n\rfoo q[0];"), "t.qasm:5:1: undefined gate 'foo'");
}

TEST(QasmLineEnds, AStringEndsAtACarriageReturn) {
  EXPECT_EQ(error_of("OPENQASM 2.0;\rinclude \"qelib1.inc;\rqreg q[1];\r"), "t.qasm:2:9: unterminated string");
}

TEST(QasmByteOrderMark, IsSkippedAtTheStart) {
  const std::string bom = "\xEF\xBB\xBF";
  EXPECT_EQ(qasm::parse(bom + kBellCommented, "t.qasm"), qasm::parse(kBellCommented, "t.qasm"));
  // Positions are those of the text without the mark.
  EXPECT_EQ(error_of(bom + header2() + "qreg q[1];\nfoo q[0];\n"), "t.qasm:4:1: undefined gate 'foo'");
  // Only at the start: elsewhere it is not whitespace, and the statement it starts is refused.
  EXPECT_EQ(error_of(header2() + bom + "qreg q[1];\n").substr(0, 12), "t.qasm:3:1: ");
}

// A byte that is not part of well-formed UTF-8 is refused where it stands, in both readers, and the
// message shows it as a number (printing it would write invalid UTF-8 to the terminal).
TEST(QasmUtf8, InvalidBytesAreRefusedWithTheirPosition) {
  EXPECT_EQ(error_of(header2() + "qreg q_0\xBE[1];\n"), "t.qasm:3:9: invalid UTF-8 byte 0xBE (OpenQASM text must be UTF-8)");
  EXPECT_EQ(error_of("\nqreg q_00\xBErelet;\n"), "t.qasm:2:10: invalid UTF-8 byte 0xBE (OpenQASM text must be UTF-8)");
  // Overlong, truncated and surrogate sequences.
  EXPECT_EQ(error_of(header3() + "qubit \xC0\x80;\n").substr(0, 31), "t.qasm:3:7: invalid UTF-8 byte ");
  EXPECT_EQ(error_of(header3() + "qubit a\xE2\x82;\n").substr(0, 31), "t.qasm:3:8: invalid UTF-8 byte ");
  EXPECT_EQ(error_of(header3() + "qubit \xED\xA0\x80;\n").substr(0, 31), "t.qasm:3:7: invalid UTF-8 byte ");
  // Well-formed characters of every length still make names.
  const Circuit c = qasm::parse(header3() + "qubit \xC3\xA9\xE2\x82\xAC\xF0\x9D\x9B\xBC;\nx \xC3\xA9\xE2\x82\xAC\xF0\x9D\x9B\xBC;\n", "t.qasm");
  EXPECT_EQ(c.size(), 1u);
}

TEST(QasmByteOrderMark, IsSkippedInIncludeFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "qlasim_bom_include";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "g.inc", std::ios::binary) << "\xEF\xBB\xBFgate flip a { x a; }\r\n";
  const Circuit c = qasm::parse(header2() + "include \"g.inc\";\nqreg q[1];\nflip q[0];\n", (dir / "main.qasm").string());
  EXPECT_EQ(c.size(), 1u);
  std::filesystem::remove_all(dir);
}

TEST(QasmChains, AFlatSumIsNotNesting) {
  // 600 terms (more than the 500 nesting levels): read, and summed left to right like C++ does.
  std::string sum = "0.001";
  double want = 0.001;
  for (int i = 1; i < 600; ++i) {
    sum += "+0.001";
    want += 0.001;
  }
  const Circuit c = qasm::parse(header2() + "qreg q[1];\nrz(" + sum + ") q[0];\n", "t.qasm");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.ops()[0].params[0], want);
}

TEST(QasmChains, LongChainsOfEveryOperatorAreReadWithoutDeepRecursion) {
  // 200000 terms: parsed and evaluated in loops (a recursive evaluation this deep overflows the
  // stack under the sanitizers); the values follow the left-to-right order of each chain.
  const int n = 200000;
  std::string sum = "1", mixed = "2", product = "1";
  double want_sum = 1, want_mixed = 2, want_product = 1;
  for (int i = 0; i < n; ++i) {
    sum += i % 2 ? "-0.5" : "+1.5";
    want_sum = i % 2 ? want_sum - 0.5 : want_sum + 1.5;
    mixed += i % 3 ? "*1.0001" : "/1.0002";
    want_mixed = i % 3 ? want_mixed * 1.0001 : want_mixed / 1.0002;
  }
  for (int i = 0; i < 60; ++i) {
    product += "*2";
    want_product *= 2;
  }
  const Circuit c = qasm::parse(header2() + "qreg q[1];\nrz(" + sum + ") q[0];\nrz(" + mixed + ") q[0];\nrz(" + product +
                                    ") q[0];\n",
                                "t.qasm");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.ops()[0].params[0], want_sum);
  EXPECT_EQ(c.ops()[1].params[0], want_mixed);
  EXPECT_EQ(c.ops()[2].params[0], want_product);
}

TEST(QasmChains, PrecedenceAndAssociativityAreKept) {
  const Circuit c = qasm::parse(header2() + "gate g(a, b) x { rz(a - b - 1 + 2 * a / b * 3 - -a ^ 2) x; }\n"
                                               "qreg q[1];\ng(5, 2) q[0];\nrz(8 / 4 / 2 - 2 ^ 3 ^ 2 + 10 - 2 - 3) q[0];\n",
                                "t.qasm");
  ASSERT_EQ(c.size(), 2u);
  const double a = 5, b = 2;
  EXPECT_EQ(c.ops()[0].params[0], a - b - 1 + 2 * a / b * 3 - -(a * a));
  EXPECT_EQ(c.ops()[1].params[0], 8.0 / 4 / 2 - 512.0 + 10 - 2 - 3);
}

TEST(QasmMessages, MeasuringARegisterIntoABitNamesTheMixing) {
  EXPECT_EQ(error_of(header3() + "qubit[1] q;\nbit c0;\nc0 = measure q;\n"),
            "t.qasm:5:1: measure: cannot measure quantum register 'q' into bit 'c0'; measure a qubit into a bit or a "
            "register into a register of the same size");
  EXPECT_EQ(error_of(header2() + "qreg q[1];\ncreg c[1];\nmeasure q -> c[0];\n"),
            "t.qasm:5:14: measure: cannot measure quantum register 'q' into bit 'c[0]'; measure a qubit into a bit or a "
            "register into a register of the same size");
  EXPECT_EQ(error_of(header2() + "qreg q[2];\ncreg c[2];\nmeasure q[1] -> c;\n"),
            "t.qasm:5:17: measure: cannot measure qubit 'q[1]' into classical register 'c'; measure a qubit into a bit "
            "or a register into a register of the same size");
  EXPECT_EQ(error_of(header2() + "qreg q[2];\ncreg c[3];\nmeasure q -> c;\n"),
            "t.qasm:5:14: measure: quantum register 'q' has 2 qubits but classical register 'c' has 3 bits; registers "
            "measured together must have the same size");
}

TEST(QasmMessages, IncludesNestedTooDeepAreReportedOnce) {
  const auto dir = std::filesystem::temp_directory_path() / "qlasim_self_include";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "self.inc") << "include \"self.inc\";\nqreg r[1];\n";
  const auto main = (dir / "main.qasm").string();
  std::ofstream(main) << header2() << "include \"self.inc\";\nqreg q[1];\n";
  try {
    qasm::parse_file(main);
    FAIL() << "no error";
  } catch (const qasm::ParseErrors& e) {
    ASSERT_EQ(e.errors().size(), 1u) << e.what();
    EXPECT_EQ(std::string(e.what()), (dir / "self.inc").string() + ":1:9: includes are nested deeper than 16 files");
  }
  std::filesystem::remove_all(dir);
}

TEST(QasmMessages, ARefusedDeclarationIsOneError) {
  for (const std::string& decl : {std::string("qubit[2] q = {0, 1};"), std::string("qubit[2] q = 0;"),
                                  std::string("bit[0] c;")}) {
    try {
      qasm::parse(header3() + decl + "\nqubit[1] r;\nx r[0];\n", "t.qasm");
      FAIL() << decl << ": no error";
    } catch (const qasm::ParseErrors& e) {
      EXPECT_EQ(e.errors().size(), 1u) << decl << ":\n" << e.what();
    }
  }
}

TEST(QasmWriter3, WritesConditionsOnOneBitAndOnTheWholeRegister) {
  const std::string text = header3() +
                           "qubit[2] q;\nbit[2] c;\nh q[0];\nc[0] = measure q[0];\nif (c[0] == 1) x q[1];\n"
                           "c[1] = measure q[1];\nif (c == 3) { x q[0]; }\nif (c[1] == 0) z q[1];\n";
  const Circuit c = qasm::parse(text, "t.qasm");
  const std::string written = qasm::to_qasm3(c);
  EXPECT_EQ(written, header3() +
                         "qubit[2] q;\nbit[2] c;\nh q[0];\nc[0] = measure q[0];\nif (c[0] == 1) x q[1];\n"
                         "c[1] = measure q[1];\nif (c == 3) x q[0];\nif (c[1] == 0) z q[1];\n");
  EXPECT_EQ(qasm::parse(written, "back.qasm"), c);
  // OpenQASM 2.0 can only compare whole registers: a bit of a register compared whole is refused.
  EXPECT_THROW(qasm::to_qasm2(c), InvalidArgument);
}
