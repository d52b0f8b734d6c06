#pragma once
// Running the qlasim program from a test: its exit status and output, and input files in a
// test's temporary folder.
#include <array>
#include <cstdio>
#include <fstream>
#include <string>
#include <sys/wait.h>

namespace qlasim::test_support {

struct Result {
  int status = -1;
  std::string out;
};

// Runs a shell command line: its standard output and exit code (-1 if it did not exit normally).
inline Result run_shell(const std::string& command) {
  Result r;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// Runs `exe args` through the shell; stderr is discarded unless `with_stderr` (then merged).
inline Result run_program(const std::string& exe, const std::string& args, bool with_stderr = false) {
  return run_shell("'" + exe + "' " + args + (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

// Writes `text` to dir/name and returns the path.
inline std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace qlasim::test_support
