// `qlasim run` and `qlasim convert`, run as the real program.
#include <gtest/gtest.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "reference/program.hpp"

namespace {

using qlasim::test_support::Result;

// Runs the qlasim binary with `args` (stderr discarded unless `with_stderr`).
Result run_qlasim(const std::string& args, bool with_stderr = false) {
  return qlasim::test_support::run_program(QLASIM_EXE, args, with_stderr);
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = std::string(QLASIM_TEST_TMP) + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const std::string kBell =
    "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[2];\ncreg c[2];\nh q[0];\ncx q[0],q[1];\nmeasure q -> c;\n";

}  // namespace

TEST(QasmCli, RunJsonHasProbabilitiesByBasisIndex) {
  const Result r = run_qlasim("run '" + write("bell.qasm", kBell) + "' --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("num_qubits"), 2);
  const auto& p = j.at("probabilities");
  ASSERT_EQ(p.size(), 4u);
  EXPECT_NEAR(p[0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(p[1].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(p[2].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(p[3].get<double>(), 0.5, 1e-12);
  EXPECT_FALSE(j.contains("counts"));
  EXPECT_FALSE(j.contains("amplitudes"));
}

// SWAPs are relabellings (execution.swaps_elided), applied as written under --no-fusion: the same
// probabilities either way.
TEST(QasmCli, RunElidesSwapsUnlessNoFusion) {
  const std::string f = write("swaps.qasm",
                              "OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[3] q;\nx q[0];\nry(0.7) q[1];\n"
                              "swap q[0], q[2];\ncx q[2], q[1];\nswap q[1], q[2];\n");
  const auto a = nlohmann::json::parse(run_qlasim("run '" + f + "' --json").out);
  const auto b = nlohmann::json::parse(run_qlasim("run '" + f + "' --json --no-fusion").out);
  EXPECT_EQ(a.at("execution").at("swaps_elided"), 2);
  EXPECT_EQ(b.at("execution").at("swaps_elided"), 0);
  ASSERT_EQ(a.at("probabilities").size(), 8u);
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_NEAR(a.at("probabilities")[i].get<double>(), b.at("probabilities")[i].get<double>(), 1e-12) << i;
  // x on 0, swapped to 2; cx 2 -> 1 flips 1; swap 1, 2: qubit 1 is |1>, qubit 2 is ry(0.7)|0> flipped.
  EXPECT_NEAR(a.at("probabilities")[0b010].get<double>() + a.at("probabilities")[0b110].get<double>(), 1.0, 1e-12);
}

TEST(QasmCli, RunJsonBitOrderPutsQubitZeroLeastSignificant) {
  // x on q[0] only: basis index 1, bitstring "001" (q[2] q[1] q[0]).
  const std::string f = write("x0.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[3];\nx q[0];\n");
  const auto j = nlohmann::json::parse(run_qlasim("run '" + f + "' --json --shots 10 --seed 3").out);
  EXPECT_NEAR(j.at("probabilities")[1].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(j.at("counts").at("001"), 10);
  const Result text = run_qlasim("run '" + f + "'");
  EXPECT_NE(text.out.find("\n001"), std::string::npos) << text.out;
}

TEST(QasmCli, RunJsonCountsAndAmplitudes) {
  const std::string f = write("bell2.qasm", kBell);
  const auto j = nlohmann::json::parse(run_qlasim("run '" + f + "' --json --shots 4000 --seed 9 --statevector").out);
  const auto& counts = j.at("counts");
  ASSERT_EQ(counts.size(), 2u);
  const int c00 = counts.at("00"), c11 = counts.at("11");
  EXPECT_EQ(c00 + c11, 4000);
  // Binomial(4000, 1/2): standard deviation about 32; allow 5 sigma.
  EXPECT_NEAR(c00, 2000, 160);
  const auto& amps = j.at("amplitudes");
  ASSERT_EQ(amps.size(), 4u);
  EXPECT_NEAR(amps[0][0].get<double>(), 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(amps[0][1].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(amps[3][0].get<double>(), 1 / std::sqrt(2.0), 1e-12);
  // The same seed gives the same counts.
  const auto again = nlohmann::json::parse(run_qlasim("run '" + f + "' --json --shots 4000 --seed 9").out);
  EXPECT_EQ(again.at("counts"), counts);
}

TEST(QasmCli, MidCircuitMeasurementIsSampledPerShot) {
  // Measure a |+> qubit, then copy the outcome to q[1] with if: c reads 00 or 11, never mixed.
  const std::string f = write("mid.qasm",
                              "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[2];\ncreg a[1];\ncreg b[1];\n"
                              "h q[0];\nmeasure q[0] -> a[0];\nif(a==1) x q[1];\nmeasure q[1] -> b[0];\n");
  const auto j = nlohmann::json::parse(run_qlasim("run '" + f + "' --json --shots 2000 --seed 4").out);
  const auto& counts = j.at("counts");
  EXPECT_FALSE(counts.contains("01"));
  EXPECT_FALSE(counts.contains("10"));
  EXPECT_EQ(counts.at("00").get<int>() + counts.at("11").get<int>(), 2000);
  EXPECT_NEAR(counts.at("11").get<int>(), 1000, 120);  // 5 sigma of Binomial(2000, 1/2)
  EXPECT_FALSE(j.contains("probabilities"));
}

TEST(QasmCli, LargeRegistersListOnlyTheTopStates) {
  std::string text = "OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[21] q;\nh q[0];\nh q[1];\nh q[2];\n";
  const std::string f = write("wide.qasm", text);
  const auto j = nlohmann::json::parse(run_qlasim("run '" + f + "' --json --top 5").out);
  EXPECT_EQ(j.at("num_qubits"), 21);
  EXPECT_FALSE(j.contains("probabilities"));
  ASSERT_EQ(j.at("top").size(), 5u);
  EXPECT_EQ(j.at("omitted"), 3);
  EXPECT_NEAR(j.at("top")[0].at("probability").get<double>(), 0.125, 1e-12);
  EXPECT_EQ(j.at("top")[0].at("bitstring").get<std::string>().size(), 21u);
  const Result table = run_qlasim("run '" + f + "' --top 2");
  EXPECT_NE(table.out.find("# 6 more states"), std::string::npos) << table.out;
}

TEST(QasmCli, RunReadsStdinAndReportsErrors) {
  const std::string f = write("stdin.qasm", kBell);
  const Result r = run_qlasim("run - --json < '" + f + "'");
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(nlohmann::json::parse(r.out).at("num_qubits"), 2);
  const std::string bad = write("bad.qasm", "OPENQASM 2.0;\nqreg q[1];\nh q[0];\n");
  const Result e = run_qlasim("run '" + bad + "'", true);
  EXPECT_EQ(e.status, 1);
  EXPECT_NE(e.out.find("bad.qasm:3:1: undefined gate 'h'"), std::string::npos) << e.out;
  EXPECT_EQ(run_qlasim("run '" + f + "' --shots 0").status, 2);
  // A closed standard input is a read that fails (EBADF), not an empty program.
  const Result closed = run_qlasim("run - <&-", true);
  EXPECT_EQ(closed.status, 1);
  EXPECT_NE(closed.out.find("cannot read '<stdin>': " + std::string(std::strerror(EBADF))), std::string::npos) << closed.out;
}

TEST(QasmCli, ConvertWritesBothLanguages) {
  const std::string in = write("conv.qasm", kBell);
  const std::string out = std::string(QLASIM_TEST_TMP) + "/conv3.qasm";
  ASSERT_EQ(run_qlasim("convert '" + in + "' --to qasm3 -o '" + out + "'").status, 0);
  std::ifstream f(out);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.rfind("OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[2] q;\nbit[2] c;\n", 0), 0u) << text;
  EXPECT_NE(text.find("c = measure q;"), std::string::npos);
  const Result two = run_qlasim("convert '" + out + "' --to qasm2");
  EXPECT_EQ(two.out.rfind("OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[2];\ncreg c[2];\n", 0), 0u) << two.out;
  EXPECT_EQ(run_qlasim("convert '" + in + "' --to qasm4").status, 2);
}

TEST(QasmCli, ExamplesRunAsDocumented) {
  const std::string dir = QLASIM_EXAMPLES;
  // Grover over 3 qubits for |101>: success probability sin^2(5 asin(1/sqrt 8)) = 0.9453125.
  const auto g = nlohmann::json::parse(run_qlasim("run '" + dir + "/grover3.qasm' --json").out);
  EXPECT_NEAR(g.at("probabilities")[5].get<double>(), 0.9453125, 1e-12);
  // Teleportation, then the inverse preparation on q[2]: the out bit (c[2], leftmost) is always 0,
  // and the two correction bits are uniform.
  const auto t = nlohmann::json::parse(run_qlasim("run '" + dir + "/teleport.qasm' --json --shots 2000 --seed 8").out);
  int total = 0;
  for (const auto& [key, count] : t.at("counts").items()) {
    EXPECT_EQ(key[0], '0') << key;
    EXPECT_NEAR(count.get<int>(), 500, 110) << key;  // 5 sigma of Binomial(2000, 1/4)
    total += count.get<int>();
  }
  EXPECT_EQ(total, 2000);
  EXPECT_EQ(t.at("counts").size(), 4u);
}

TEST(QasmCli, RunTimeControlIsSimulatedShotByShot) {
  // A while on a measured bit: flip until the qubit reads 1 (then the bit is 1 in every shot).
  const std::string rus = "include \"stdgates.inc\";\nqubit q;\nbit c;\nh q;\nc = measure q;\n"
                          "while (!c) { h q; c = measure q; }\n";
  const Result r = run_qlasim("run '" + write("rus.qasm", rus) + "' --shots 50 --seed 1 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("shots"), 50);
  EXPECT_EQ(j.at("num_clbits"), 1);
  EXPECT_EQ(j.at("counts"), nlohmann::json({{"1", 50}}));
  // 3.0 output keeps the loop; 2.0 cannot say it.
  const Result c3 = run_qlasim("convert '" + write("rus.qasm", rus) + "' --to qasm3", true);
  EXPECT_EQ(c3.status, 0) << c3.out;
  EXPECT_NE(c3.out.find("while (!c) {\n  h q;\n  c = measure q;\n}\n"), std::string::npos) << c3.out;
  const Result c2 = run_qlasim("convert '" + write("rus.qasm", rus) + "' --to qasm2", true);
  EXPECT_EQ(c2.status, 1);
  EXPECT_NE(c2.out.find("rus.qasm:6:8: a 'while' condition depends on a value measured at run time"), std::string::npos) << c2.out;
}

TEST(QasmCli, ParamsBindInputs) {
  const std::string text = "include \"stdgates.inc\";\ninput float theta;\nqubit q;\nrx(theta) q;\n";
  const std::string f = write("input.qasm", text);
  const Result r = run_qlasim("run '" + f + "' --param theta=3.141592653589793 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NEAR(nlohmann::json::parse(r.out).at("probabilities")[1].get<double>(), 1.0, 1e-12);
  const Result missing = run_qlasim("run '" + f + "'", true);
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.out.find("input.qasm:2:1: input 'theta' has no value; give it with --param theta=VALUE"), std::string::npos)
      << missing.out;
}

TEST(QasmCli, WideCircuitsConvertAndOnlySimulationIsBounded) {
  std::string text = "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[100];\n";
  for (int i = 0; i < 100; ++i) text += "h q[" + std::to_string(i) + "];\n";
  const std::string f = write("wide100.qasm", text);
  const Result c = run_qlasim("convert '" + f + "' --to qasm3");
  ASSERT_EQ(c.status, 0) << c.out;
  EXPECT_NE(c.out.find("qubit[100] q;"), std::string::npos);
  const Result r = run_qlasim("run '" + f + "'", true);
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.out.find("100 qubits need 2^104 bytes"), std::string::npos) << r.out;
}

TEST(QasmCli, LoopLimitIsAnOption) {
  // 30 iterations of a for loop: refused under --max-loop-iterations 20, run under 30 and by default.
  const std::string loop = "include \"stdgates.inc\";\nqubit q;\nbit c;\nfor int i in [1:30] { x q; }\nc = measure q;\n";
  const std::string path = write("loop30.qasm", loop);
  const Result low = run_qlasim("run '" + path + "' --shots 4 --max-loop-iterations 20", true);
  EXPECT_EQ(low.status, 3) << low.out;
  EXPECT_NE(low.out.find("loops ran more than 20 iterations"), std::string::npos) << low.out;
  for (const std::string& limit : {std::string(" --max-loop-iterations 30"), std::string()}) {
    const Result ok = run_qlasim("run '" + path + "' --shots 4 --seed 1 --json" + limit);
    ASSERT_EQ(ok.status, 0) << limit << ok.out;
    EXPECT_EQ(nlohmann::json::parse(ok.out).at("counts"), nlohmann::json({{"0", 4}})) << limit;
  }
  EXPECT_EQ(run_qlasim("run '" + path + "' --max-loop-iterations 0", true).status, 2);
}

TEST(QasmCli, SeedsOutsideZeroTo2To64MinusOneAreRefused) {
  const std::string path = write("seed3.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[3];\nh q;\n");
  // strtoull would read -1 as 2^64-1 and saturate 10^24 to it: both are usage errors.
  Result r = run_qlasim("run '" + path + "' --shots 20 --seed -1", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--seed: is -1, negative; allowed 0..18446744073709551615"), std::string::npos) << r.out;
  r = run_qlasim("run '" + path + "' --shots 20 --seed 1000000000000000000000000", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--seed: is 1000000000000000000000000, out of range; allowed 0..18446744073709551615"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(run_qlasim("run '" + path + "' --shots 20 --seed 18446744073709551616", true).status, 2);
  // The ends of the range are accepted.
  for (const std::string seed : {"0", "18446744073709551615"})
    EXPECT_EQ(run_qlasim("run '" + path + "' --shots 20 --seed " + seed).status, 0) << seed;
}

TEST(QasmCli, ConvertRefusesAMissingOutputFolder) {
  const std::string in = write("conv-in.qasm", kBell);
  const std::string dir = std::string(QLASIM_TEST_TMP) + "/no-such-folder";
  std::filesystem::remove_all(dir);
  const Result r = run_qlasim("convert '" + in + "' --to qasm3 -o '" + dir + "/x.qasm'", true);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("cannot write '" + dir + "/x.qasm': folder '" + dir + "' does not exist"), std::string::npos)
      << r.out;
  EXPECT_FALSE(std::ifstream(dir + "/x.qasm").good());
  EXPECT_FALSE(std::filesystem::exists(dir));  // not created
  // A file in an existing folder, and a bare file name, are written.
  const std::string ok = std::string(QLASIM_TEST_TMP) + "/conv-out.qasm";
  EXPECT_EQ(run_qlasim("convert '" + in + "' --to qasm3 -o '" + ok + "'").status, 0);
  EXPECT_TRUE(std::ifstream(ok).good());
}

TEST(QasmCli, SubroutineCallLimitIsAnOption) {
  // f(60) calls itself 2^61 times at depth 60: refused at the default limit (exit 3, naming it).
  const std::string bomb = "OPENQASM 3.0;\ndef f(int n) -> int {\n  if (n <= 0) { return 0; }\n"
                           "  return f(n - 1) + f(n - 1) + 1;\n}\nint y = f(60);\n";
  Result r = run_qlasim("run '" + write("call-bomb.qasm", bomb) + "'", true);
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("call-bomb.qasm:4:"), std::string::npos) << r.out;  // at one of the two calls
  EXPECT_NE(r.out.find(": the program made more than 1000000 subroutine calls, the limit "
                       "(Limits::max_subroutine_calls; qlasim run and convert: --max-subroutine-calls)"),
            std::string::npos)
      << r.out;
  // f(4) makes 31 calls: refused under 30, run under 31.
  std::string small = bomb;
  small.replace(small.find("f(60)"), 5, "f(4)");
  const std::string path = write("calls31.qasm", small + "qubit q;\n");
  r = run_qlasim("run '" + path + "' --max-subroutine-calls 30", true);
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_EQ(run_qlasim("run '" + path + "' --max-subroutine-calls 31").status, 0);
  EXPECT_EQ(run_qlasim("convert '" + path + "' --to qasm3 --max-subroutine-calls 30", true).status, 3);
  EXPECT_EQ(run_qlasim("run '" + path + "' --max-subroutine-calls 0", true).status, 2);
}

TEST(QasmCli, FileSizeOptionAppliesToBothVersions) {
  // A 1.5 MiB OpenQASM 2.0 file (a long comment): refused under --max-file-mib 1 (exit 3, naming the
  // file, its size, the 2.0 limit and the option), read under 2, as a 3.0 file of that size is.
  for (const std::string& header : {std::string("OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[1];\n"),
                                    std::string("OPENQASM 3.0;\nqubit q;\n")}) {
    const bool v2 = header.find("2.0") != std::string::npos;
    const std::string text = header + "// " + std::string((std::size_t{3} << 19) - header.size() - 4, 'x') + "\n";
    const std::string path = write(v2 ? "big2.qasm" : "big3.qasm", text);
    const Result low = run_qlasim("run '" + path + "' --max-file-mib 1", true);
    EXPECT_EQ(low.status, 3) << low.out;
    EXPECT_NE(low.out.find(path + ": the file is 1572864 bytes, more than the limit of 1048576 bytes for an OpenQASM " +
                           (v2 ? "2.0 file (Limits::max_file_bytes_qasm2" : "3 file (Limits::max_file_bytes_qasm3") +
                           "; qlasim run and convert: --max-file-mib)"),
              std::string::npos)
        << low.out;
    EXPECT_EQ(run_qlasim("convert '" + path + "' --to qasm3 --max-file-mib 1", true).status, 3);
    EXPECT_EQ(run_qlasim("run '" + path + "' --max-file-mib 2").status, 0);
  }
}
