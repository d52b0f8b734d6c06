// Replays the fuzz seed corpus and every saved fuzz finding through the readers, in the normal
// build (no clang, no libFuzzer needed), with the checks the fuzzers use (oracles.hpp).
//
//   corpus/<target>/ok-*    must be accepted (valid by the OpenQASM 2.0/3.0 specs or the map format)
//   corpus/<target>/bad-*   must be rejected with a qlasim::Error
//   corpus/<target>/other and regressions/<target>/*: accepted or rejected with a qlasim::Error
//   regressions/qasm/slow-*: inputs that are refused, but only after seconds of work at the default
//     limits (a fuzzer timeout); replayed with max_operations = 100000 so that the suite stays fast
//     while the same refusal path runs (docs/hardening.md lists them as open findings)
// and in every case the oracle must find nothing and no other exception may escape.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "tests/fuzz/oracles.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> files_in(const std::string& sub) {
  std::vector<fs::path> out;
  const fs::path dir = fs::path(QLASIM_FUZZ_DIR) / sub;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.' && e.path().filename() != "README.md")
      out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool starts_with(const fs::path& p, const char* prefix) { return p.filename().string().rfind(prefix, 0) == 0; }

using Check = std::function<qlasim::fuzz::Problem(std::string_view, const std::string&)>;
using Accepts = std::function<bool(std::string_view, const std::string&)>;

void replay(const std::string& target, const Check& check, const Accepts& accepts) {
  const auto corpus = files_in("corpus/" + target);
  ASSERT_GE(corpus.size(), 5u) << "the seed corpus of " << target << " is missing";
  auto all = corpus;
  const auto saved = files_in("regressions/" + target);
  all.insert(all.end(), saved.begin(), saved.end());
  for (const auto& path : all) {
    SCOPED_TRACE(path.string());
    const std::string text = read(path);
    try {
      const auto problem = check(text, path.string());
      EXPECT_FALSE(problem.has_value()) << *problem;
      if (starts_with(path, "ok-")) {
        EXPECT_TRUE(accepts(text, path.string())) << "a valid input is rejected";
      }
      if (starts_with(path, "bad-")) {
        EXPECT_FALSE(accepts(text, path.string())) << "an invalid input is accepted";
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << "an exception that is not a qlasim::Error escaped: " << e.what();
    } catch (...) {
      ADD_FAILURE() << "a non-standard exception escaped";
    }
  }
}

#ifdef QLASIM_FUZZ_QASM
qlasim::qasm::Limits limits_for(const std::string& name) {
  qlasim::qasm::Limits limits;
  if (fs::path(name).filename().string().rfind("slow-", 0) == 0) limits.max_operations = 100'000;
  return limits;
}

TEST(FuzzRegressions, QasmCorpusAndFindings) {
  const auto check = [](std::string_view text, const std::string& name) {
    return qlasim::fuzz::check_qasm(text, name, limits_for(name));
  };
  replay("qasm", check, [](std::string_view text, const std::string& name) {
    try {
      (void)qlasim::qasm::load(text, name, limits_for(name));  // 3.0 with run-time control counts as read
      return true;
    } catch (const qlasim::Error&) {
      return false;
    }
  });
}
#endif

#ifdef QLASIM_FUZZ_GRIDWORLD
TEST(FuzzRegressions, GridworldCorpusAndFindings) {
  replay("gridworld", qlasim::fuzz::check_gridworld, [](std::string_view text, const std::string& name) {
    try {
      (void)qlasim::qla::Gridworld::parse(text, name, 4);
      return true;
    } catch (const qlasim::Error&) {
      return false;
    }
  });
}
#endif

}  // namespace
