// Issue 16 through the real program: exact output, messages and exit codes for line ends, byte-order
// marks, long chains, big registers, 3.0 conditions, and failed writes (files and standard output,
// every command).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <iterator>
#include <fstream>
#include <sstream>
#include <string>

#include "reference/program.hpp"

namespace fs = std::filesystem;

namespace {

struct Outcome {
  int status = -1;
  std::string out, err;
};

// One folder per process: ctest runs the tests of this file in parallel processes.
const fs::path kTmp = fs::path(QLASIM_TEST_TMP) / ("cli_output-" + std::to_string(getpid()));
const struct RemoveTmp {
  ~RemoveTmp() {
    std::error_code ec;
    fs::remove_all(kTmp, ec);
  }
} kRemoveTmp;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `sh -c "<prefix> qlasim <args> <redirect>"`: stdout captured unless `redirect` sends it
// elsewhere, stderr always captured.
Outcome sh(const std::string& args, const std::string& redirect = "", const std::string& prefix = "") {
  fs::create_directories(kTmp);
  const fs::path err = kTmp / "stderr.txt";
  const std::string cmd = prefix + " '" + QLASIM_EXE + "' " + args + " " + redirect + " 2>'" + err.string() + "'";
  const qlasim::test_support::Result s = qlasim::test_support::run_shell(cmd);
  return {s.status, s.out, slurp(err)};
}

std::string file(const std::string& name, const std::string& text) {
  fs::create_directories(kTmp);
  const fs::path p = kTmp / name;
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

std::string q(const std::string& path) { return "'" + path + "'"; }

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
  return s;
}

const std::string kBell =
    "OPENQASM 2.0;\n// a Bell pair\ninclude \"qelib1.inc\";\nqreg q[2];\ncreg c[2];\nh q[0];\ncx q[0],q[1];\n"
    "measure q -> c;\n";
const std::string kBellTable =
    "# 2 qubits; bitstrings are q[1]..q[0]; probabilities before the final measurements\n"
    "bitstring  probability\n00         0.5\n11         0.5\n";

}  // namespace

TEST(CliLineEnds, CrCrlfLfAndAByteOrderMarkRunTheSameBellCircuit) {
  for (const auto& [name, eol] : {std::pair<const char*, const char*>{"lf", "\n"}, {"crlf", "\r\n"}, {"cr", "\r"}}) {
    for (const bool bom : {false, true}) {
      const std::string text = (bom ? "\xEF\xBB\xBF" : "") + replace_all(kBell, "\n", eol);
      const Outcome r = sh("run " + q(file(std::string("bell-") + name + (bom ? "-bom" : "") + ".qasm", text)));
      EXPECT_EQ(r.status, 0) << name << " bom " << bom << ": " << r.err;
      EXPECT_EQ(r.out, kBellTable) << name << " bom " << bom;
      EXPECT_EQ(r.err, "");
    }
  }
}

TEST(CliLineEnds, ErrorPositionsWithCrLineEnds) {
  const std::string f = file("bad-cr.qasm", "OPENQASM 2.0;\rinclude \"qelib1.inc\";\rqreg q[2];\rcreg c[2];\rfoo q[0];\r");
  const Outcome r = sh("run " + q(f));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "qlasim: error: " + f + ":5:1: undefined gate 'foo'\n");
}

TEST(CliChains, AFlatSumOf600TermsRuns) {
  std::string sum = "0.001";
  for (int i = 1; i < 600; ++i) sum += "+0.001";
  const std::string f = file("sum600.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[1];\nrx(" + sum + ") q[0];\n");
  const Outcome r = sh("run " + q(f));
  EXPECT_EQ(r.status, 0) << r.err;
  // rx(0.6): P(1) = sin^2(0.3) = 0.0873322...
  EXPECT_EQ(r.out, "# 1 qubit; bitstrings are q[0]\nbitstring  probability\n0          0.912668\n1          0.0873322\n");
}

TEST(CliLimits, MemoryRefusalOfA64QubitRegisterDoesNotOverflow) {
  const std::string f = file("q64.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[64];\nh q[0];\n");
  const Outcome r = sh("run " + q(f));
  EXPECT_EQ(r.status, 3);
  const std::string want = "qlasim: error: StateVector: 64 qubits need 2^68 bytes, ";
  EXPECT_EQ(r.err.substr(0, want.size()), want) << r.err;
  EXPECT_NE(r.err.find(" available; allowed at most 40 qubits\n"), std::string::npos) << r.err;
}

TEST(CliLimits, ARegisterWiderThanTheSimulatorIsAResourceLimitWithExitCode3) {
  // As the README says: past 40 qubits `run` refuses with exit code 3 (the reader takes the width).
  const std::string f = file("q65.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[65];\nh q[0];\n");
  const Outcome r = sh("run " + q(f));
  EXPECT_EQ(r.status, 3);
  const std::string want = "qlasim: error: StateVector: 65 qubits need 2^69 bytes, ";
  EXPECT_EQ(r.err.substr(0, want.size()), want) << r.err;
}

TEST(CliConvert, Qasm3WritesOneBitAndWholeRegisterConditions) {
  const std::string text =
      "OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[2] q;\nbit[2] c;\nh q[0];\nc[0] = measure q[0];\n"
      "if (c[0] == 1) x q[1];\nc[1] = measure q[1];\nif (c == 3) { x q[0]; }\n";
  const std::string f = file("cond3.qasm", text);
  const Outcome r = sh("convert " + q(f) + " --to qasm3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out,
            "OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[2] q;\nbit[2] c;\nh q[0];\nc[0] = measure q[0];\n"
            "if (c[0] == 1) x q[1];\nc[1] = measure q[1];\nif (c == 3) x q[0];\n");
  // The written file runs to the same counts.
  const std::string back = file("cond3-back.qasm", r.out);
  const Outcome a = sh("run " + q(f) + " --shots 200 --seed 5"), b = sh("run " + q(back) + " --shots 200 --seed 5");
  EXPECT_EQ(a.status, 0);
  EXPECT_EQ(a.out, b.out);
  // 2.0 cannot compare one bit of a register that is also compared whole.
  const Outcome two = sh("convert " + q(f) + " --to qasm2");
  EXPECT_EQ(two.status, 1);
  EXPECT_EQ(two.err, "qlasim: error: to_qasm2: a condition on classical bits 0..1 overlaps another condition's register; "
                     "OpenQASM compares whole registers, so conditions must use disjoint or identical bit ranges\n");
}

TEST(CliMessages, OneCauseOneMessage) {
  const std::string measure =
      file("measure-mix.qasm", "OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[1] q;\nbit c0;\nc0 = measure q;\n");
  Outcome r = sh("run " + q(measure));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: " + measure +
                       ":5:1: measure: cannot measure quantum register 'q' into bit 'c0'; measure a qubit into a bit "
                       "or a register into a register of the same size\n");

  const std::string inc = file("self.inc", "include \"self.inc\";\nqreg r[1];\n");
  const std::string main = file("self-main.qasm", "OPENQASM 2.0;\ninclude \"self.inc\";\n");
  r = sh("run " + q(main));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: " + inc + ":1:9: includes are nested deeper than 16 files\n");

  const std::string decl = file("decl.qasm", "OPENQASM 3.0;\ninclude \"stdgates.inc\";\nqubit[2] q = 0;\nx q[0];\n");
  r = sh("run " + q(decl));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: " + decl + ":3:14: a qubit declaration takes no initial value\n");
}

TEST(CliMessages, RepeatedAgentsNegativeNumbersAndEmptyPhasesAreRefused) {
  Outcome r = sh("learn --map open13 --agent td --agent qla --agent td --episodes 3 --seeds 1 --quiet --out " +
                 q((kTmp / "dup-agent").string()));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: learn: agent 'td' is given twice (agents 1 and 3); allowed: each agent once (use "
                   "--seeds for more runs)\n");
  EXPECT_FALSE(fs::exists(kTmp / "dup-agent" / "learn.csv"));
  r = sh("compile --actions 5 --mark -1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--mark: is -1, negative; allowed 0..actions-1"), std::string::npos) << r.err;
  r = sh("compile --actions -5 --mark 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--actions: is -5, negative; allowed 2..65536"), std::string::npos) << r.err;
  r = sh("stats --actions 4 --mark ' -2'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--mark: is  -2, negative"), std::string::npos) << r.err;
  r = sh("learn --map open13 --agent td --episodes 1 --seeds 1 --quiet --seed -1 --out " + q((kTmp / "neg").string()));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--seed: is -1, negative; allowed 0..18446744073709551615"), std::string::npos) << r.err;
  r = sh("run " + q(file("bell.qasm", kBell)) + " --shots 4 --seed -3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--seed: is -3, negative"), std::string::npos) << r.err;
  r = sh("compile --actions 4 --mark 1 --phase ''");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--phase: is empty; give an angle in radians"), std::string::npos) << r.err;
  r = sh("compile --actions 4 --mark 1 --phase pi/2 --varphi ''");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--varphi: is empty"), std::string::npos) << r.err;
  // The range the help text names is the one checked.
  r = sh("compile --actions 5 --mark 6");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("allowed 0..4"), std::string::npos) << r.err;
}

TEST(CliMessages, AMissingOrUnknownCommandNamesItAndListsTheCommands) {
  const std::string list = "commands: info, run, convert, compile, stats, learn";
  Outcome r = sh("noise");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("qlasim: 'noise' is not a command; " + list), std::string::npos) << r.err;
  r = sh("");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("qlasim: a command is required; " + list), std::string::npos) << r.err;
  EXPECT_EQ(sh("--version").status, 0);
}

TEST(CliMessages, HelpTextsStateTheRealRangesAndDefaults) {
  const std::string compile = sh("compile --help").out;
  EXPECT_NE(compile.find("0..actions-1"), std::string::npos) << compile;
  EXPECT_EQ(compile.find("2^n-1"), std::string::npos) << compile;
  // qla-q's defaults (qla/agents.cpp default_settings, docs/qla.md): alpha 0.9, max phase 2.6.
  const std::string learn = replace_all(replace_all(sh("learn --help").out, "\n", " "), "  ", " ");
  EXPECT_NE(learn.find("qla-q 0.9, td/sarsa 1.0"), std::string::npos) << learn;
  EXPECT_NE(learn.find("(default 2.6)"), std::string::npos) << learn;
}

// learn's number ranges are the learner's own (qla/agents.cpp validate): --help states them with
// their open ends, and a value outside is a usage error (exit 2) at parse time, pi spelt out.
TEST(CliMessages, LearnRangesAreTheLearnersAndRefusedWhenParsed) {
  const std::string help = sh("learn --help").out;
  EXPECT_NE(help.find("--alpha FLOAT:FLOAT in (0, 1]"), std::string::npos) << help;
  EXPECT_NE(help.find("--max-phase FLOAT:FLOAT in (0, pi]"), std::string::npos) << help;
  EXPECT_NE(help.find("--k FLOAT:FLOAT in [0, inf)"), std::string::npos) << help;
  const std::string run = "learn --agent qla-phase --episodes 1 --seeds 1 --quiet --out " + q((kTmp / "ranges").string());
  Outcome r = sh(run + " --alpha 0");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--alpha: is 0, allowed (0, 1]"), std::string::npos) << r.err;
  r = sh(run + " --max-phase 3.1416");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("is 3.1416, allowed (0, pi] (pi = 3.141592653589793)"), std::string::npos) << r.err;
  EXPECT_EQ(sh(run + " --max-phase 0").status, 2);
  EXPECT_EQ(sh(run + " --k -0.5").status, 2);
  EXPECT_EQ(sh(run + " --alpha nan").status, 2);
  // The closed ends are allowed.
  EXPECT_EQ(sh(run + " --alpha 1 --max-phase 3.141592653589793 --k 0 --gamma 0").status, 0);
}

// Counts agree with their nouns, one bit is q[0] (not q[0]..q[0]), no angle is -0, and qla-q's
// summary leaves out k, which it does not use.
TEST(CliMessages, OneOfAThingIsSingularAndNoAngleIsMinusZero) {
  const std::string one = sh("compile --actions 2 --mark 0 --basis cx-u").out;
  EXPECT_NE(one.find("2 actions (1 qubit), mark 0, 1 iteration,"), std::string::npos) << one;
  EXPECT_NE(one.find("# 1 qubit, 2 gates, global phase pi\n"), std::string::npos) << one;
  const std::string three = sh("compile --actions 3 --mark 0 --basis cx-u").out;
  EXPECT_NE(three.find("u(pi/2, pi, 0) q[0]"), std::string::npos) << three;
  EXPECT_EQ(three.find("-0)"), std::string::npos) << three;
  EXPECT_EQ(three.find("-0,"), std::string::npos) << three;
  const std::string qasm = file("one-bit.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[1];\nh q[0];\n");
  EXPECT_NE(sh("run " + q(qasm)).out.find("# 1 qubit; bitstrings are q[0]\n"), std::string::npos);
  EXPECT_NE(sh("run " + q(qasm) + " --shots 4 --seed 1").out.find("# 4 shots; bitstrings are q[0]\n"), std::string::npos);
  // No qubits: the bitstrings are empty, not q[-1]..q[0].
  const std::string none = file("no-qubits.qasm", "OPENQASM 3.0;\nbit[2] o = \"01\";\n");
  EXPECT_NE(sh("run " + q(none) + " --shots 3 --seed 1").out.find("bitstrings are empty (no qubits)\n"), std::string::npos)
      << sh("run " + q(none) + " --shots 3 --seed 1").out;
  const std::string map = file("two.map", "SG\n");
  const Outcome r = sh("learn --map " + q(map) + " --agent qla-q --agent qla-phase --episodes 3 --seeds 1 --quiet --out " +
                       q((kTmp / "singular").string()));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("shortest path 1 step; 3 episodes x 1 seed, step cap"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nqla-q: alpha 0.9, gamma 0.99, max phase 2.6; "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nqla-phase: alpha 0.5, gamma 0.99, k 0.01, max phase"), std::string::npos) << r.out;
}

TEST(CliInputs, MapsAndNoiseModelsReadFromFifosAndRefuseDirectories) {
  // A FIFO with a writer (what a shell's <(gen) gives) and /dev/stdin on a pipe are read like
  // files; a directory is refused before it is opened, naming it.
  fs::create_directories(kTmp);
  const fs::path fifo = kTmp / "fifo.map";
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string map = file("line.map", "S..G\n");
  const std::string learn = "learn --agent td --episodes 1 --seeds 1 --quiet --out " + q((kTmp / "fifo-out").string());
  Outcome r = sh(learn + " --map " + q(fifo.string()), "", "(cat " + q(map) + " > " + q(fifo.string()) + " &); timeout 20");
  EXPECT_EQ(r.status, 0) << r.err;
  r = sh(learn + " --map /dev/stdin", "", "cat " + q(map) + " | timeout 20");
  EXPECT_EQ(r.status, 0) << r.err;
  r = sh(learn + " --map " + q(kTmp.string()));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: map file '" + kTmp.string() + "' is a directory; allowed: a built-in map or a file\n");
  const std::string model = file("flip.json", R"({"errors": [{"type": "qerror", "operations": ["x"], "channel": {"name": "bit_flip", "p": 1.0}}]})");
  const std::string x = file("x.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[1];\nx q[0];\n");
  r = sh("run " + q(x) + " --noise " + q(fifo.string()), "", "(cat " + q(model) + " > " + q(fifo.string()) + " &); timeout 20");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\n0          1\n"), std::string::npos) << r.out;  // the flip undoes the x: P(0) = 1
  r = sh("run " + q(x) + " --noise " + q(kTmp.string()));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: noise model '" + kTmp.string() + "' is a directory; allowed: a file, a FIFO or - (standard input)\n");
  fs::remove(fifo);
}

// ---------------------------------------------------------------------------------------------
// Failed writes.

namespace {
const std::string kFullReason = "No space left on device";
bool have_dev_full() { return fs::exists("/dev/full"); }
}  // namespace

TEST(CliWrites, StandardOutputToDevFullFailsInEveryCommand) {
  if (!have_dev_full()) GTEST_SKIP() << "no /dev/full on this machine";
  const std::string bell = file("bell.qasm", kBell);
  const std::string want = "qlasim: error: cannot write 'standard output': " + kFullReason + "\n";
  const fs::path out = kTmp / "learn-stdout";
  for (const std::string& args :
       {"run " + q(bell), "run " + q(bell) + " --json", "run " + q(bell) + " --shots 10 --seed 1",
        "convert " + q(bell) + " --to qasm2", "convert " + q(bell) + " --to qasm3 -o -",
        std::string("compile --actions 4 --mark 3"), std::string("stats --actions 4 --mark 3 --json"),
        std::string("info"), std::string("--help"),
        "learn --map open13 --agent td --episodes 3 --seeds 1 --quiet --out " + q(out.string())}) {
    const Outcome r = sh(args, ">/dev/full");
    EXPECT_EQ(r.status, 1) << args;
    EXPECT_EQ(r.err, want) << args;
  }
  // learn saved its files before failing to print the table.
  EXPECT_TRUE(fs::exists(out / "learn.csv"));
  EXPECT_TRUE(fs::exists(out / "summary.txt"));
}

TEST(CliWrites, OutputFileOnDevFull) {
  if (!have_dev_full()) GTEST_SKIP() << "no /dev/full on this machine";
  const Outcome r = sh("convert " + q(file("bell.qasm", kBell)) + " --to qasm2 -o /dev/full");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '/dev/full': " + kFullReason + "\n");
  EXPECT_TRUE(fs::is_character_file("/dev/full")) << "the device was replaced";
}

TEST(CliWrites, AFolderThatCannotBeWritten) {
  // A path under a regular file cannot be created by anyone, root included (CI runs as root).
  const std::string blocker = file("not-a-folder", "x");
  const std::string bell = file("bell.qasm", kBell);
  Outcome r = sh("convert " + q(bell) + " --to qasm3 -o " + q(blocker + "/out.qasm"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '" + blocker + "/out.qasm': cannot create folder '" + blocker +
                       "': Not a directory\n");
  r = sh("learn --map open13 --agent qla --episodes 3 --seeds 1 --quiet --out " + q(blocker + "/out"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write into folder '" + blocker + "/out': Not a directory\n");
  r = sh("learn --map open13 --agent qla --episodes 3 --seeds 1 --quiet --out " + q((kTmp / "l1").string()) +
         " --dump-circuits " + q(blocker + "/dump"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write into folder '" + blocker + "/dump': Not a directory\n");
  r = sh("learn --map open13 --agent qla --episodes 3 --seeds 1 --quiet --out " + q((kTmp / "l2").string()) +
         " --checkpoint " + q(blocker + "/ck"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '" + blocker + "/ck/run.ckpt': cannot create folder '" + blocker +
                       "/ck': Not a directory\n");
}

TEST(CliWrites, AReadOnlyFolder) {
  if (geteuid() == 0) GTEST_SKIP() << "running as root, which writes into read-only folders; AFolderThatCannotBeWritten "
                                      "and AFailedWriteLeavesTheOldFileAndNoTemporary cover the failure for root";
  const fs::path dir = kTmp / "read-only";
  fs::create_directories(dir);
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  const Outcome r = sh("convert " + q(file("bell.qasm", kBell)) + " --to qasm3 -o " + q((dir / "out.qasm").string()));
  fs::permissions(dir, fs::perms::owner_all);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '" + (dir / "out.qasm").string() + "': Permission denied\n");
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(CliWrites, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  // A file size limit makes the write fail half way (EFBIG), for root too; SIGXFSZ is ignored so
  // that write() reports it.
  const fs::path dir = kTmp / "fsize";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string big = "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[2];\n";
  for (int i = 0; i < 2000; ++i) big += "rz(0.123456789) q[0];\n";
  const std::string in = file("big.qasm", big);
  const std::string out = (dir / "out.qasm").string();
  std::ofstream(out) << "old\n";
  const std::string limit = "trap '' XFSZ; ulimit -f 8;";  // 8 blocks of 512 or 1024 bytes: at most 8 KiB
  Outcome r = sh("convert " + q(in) + " --to qasm3 -o " + q(out), "", limit);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '" + out + "': File too large\n");
  EXPECT_EQ(slurp(out), "old\n");
  r = sh("learn --map paper13 --agent qla --agent td --episodes 200 --seeds 2 --quiet --out " + q(dir.string()), "",
         limit);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '" + (dir / "learn.csv").string() + "': File too large\n");
  EXPECT_FALSE(fs::exists(dir / "learn.csv"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().filename() != "out.qasm";
  EXPECT_EQ(files, 0) << "a temporary file was left behind";
}

// learn writes learn.csv, summary.json and summary.txt all or none: one that cannot be written
// leaves the other two old files as they were.
TEST(CliWrites, OneOutputThatCannotBeWrittenLeavesEveryOldOutput) {
  const fs::path dir = kTmp / "all-or-none";
  fs::remove_all(dir);
  fs::create_directories(dir / "summary.txt");  // a folder where a file should go
  std::ofstream(dir / "learn.csv") << "old csv\n";
  std::ofstream(dir / "summary.json") << "old json\n";
  const std::string learn =
      "learn --map open13 --agent td --agent sarsa --agent qla-q --episodes 3 --seeds 1 --quiet --out " + q(dir.string());
  Outcome r = sh(learn);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "qlasim: error: cannot write '" + (dir / "summary.txt").string() + "': it is a directory\n");
  EXPECT_EQ(slurp(dir / "learn.csv"), "old csv\n");
  EXPECT_EQ(slurp(dir / "summary.json"), "old json\n");
  // A later file failing half way (EFBIG under a limit of one block, 512 or 1024 bytes: learn.csv
  // of 3 x 3 episodes, about 280 bytes, fits, summary.json, about 1500, does not), after the first
  // temporary was written: still nothing replaced, nothing left behind.
  fs::remove(dir / "summary.txt");
  std::ofstream(dir / "summary.txt") << "old txt\n";
  r = sh(learn, "", "trap '' XFSZ; ulimit -f 1;");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("': File too large"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("learn.csv"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "learn.csv"), "old csv\n");
  EXPECT_EQ(slurp(dir / "summary.json"), "old json\n");
  EXPECT_EQ(slurp(dir / "summary.txt"), "old txt\n");
  const auto files = std::distance(fs::directory_iterator(dir), fs::directory_iterator());
  EXPECT_EQ(files, 3) << "a temporary file was left behind";
  // Without the obstacle all three are written.
  r = sh(learn);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(dir / "learn.csv"), "old csv\n");
  EXPECT_NE(slurp(dir / "summary.txt"), "old txt\n");
}
