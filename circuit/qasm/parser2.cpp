// The OpenQASM 2.0 reader's entry points and file reading: parse and parse_file (an OPENQASM 2.0
// text goes to the Parser of parser2_internal.hpp, every other to the 3.0 front end), ParseErrors,
// read_source, read_program and the file-size checks (detail::read_file, detail::check_file_size).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "circuit/qasm/parser2_internal.hpp"
#include "circuit/qasm/parser3.hpp"
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/qasm.hpp"

namespace qlasim::qasm {
namespace {

std::string join(const std::vector<ParseError>& errors) {
  std::string s;
  for (std::size_t i = 1; i < errors.size(); ++i) {
    s += '\n';
    s += errors[i].what();
  }
  return s;
}

std::string first_message(const std::vector<ParseError>& errors) {
  const std::string w = errors.front().what();
  const std::string prefix = errors.front().file() + ":" + std::to_string(errors.front().line()) + ":" +
                             std::to_string(errors.front().column()) + ": ";
  return w.substr(std::min(prefix.size(), w.size()));
}

}  // namespace

ParseErrors::ParseErrors(std::vector<ParseError> errors)
    : ParseError(errors.at(0).file(), errors.at(0).line(), errors.at(0).column(), first_message(errors) + join(errors)),
      errors_(std::move(errors)) {}

namespace {

// The text of `path` ("-": standard input), read up to max_bytes + 1 bytes: more means too large.
// With POSIX read(), whose failure sets errno (an istream's need not), so the error names its cause.
std::string read_up_to(const std::string& path, std::size_t max_bytes) {
  int fd = STDIN_FILENO;
  const bool own = path != "-";  // a file opened here (its fd may be 0 when standard input is closed)
  if (own) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw IoError("cannot read '" + path + "': it is a directory", EISDIR);
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      const int err = errno;
      throw IoError("cannot open '" + path + "' for reading: " + std::strerror(err), err);
    }
  }
  struct Closer {
    int fd;
    bool own;
    ~Closer() {
      if (own) ::close(fd);
    }
  } closer{fd, own};
  std::string text;
  char buf[1 << 16];
  while (text.size() <= max_bytes) {
    const ssize_t n = ::read(fd, buf, std::min(sizeof buf - 1, max_bytes - text.size()) + 1);
    if (n == 0) break;
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      // A read that failed (EIO on /proc/self/mem, a vanished network file) is no end of file: the
      // text so far is not the program.
      throw IoError("cannot read '" + (path == "-" ? std::string("<stdin>") : path) + "': " + std::strerror(err), err);
    }
    text.append(buf, static_cast<std::size_t>(n));
  }
  return text;
}

}  // namespace

std::string read_source(const std::string& path, std::size_t max_bytes) {
  std::string text = read_up_to(path, max_bytes);
  if (text.size() > max_bytes)
    throw ResourceLimit((path == "-" ? std::string("<stdin>") : path) + ": input is larger than " +
                        std::to_string(max_bytes) + " bytes, the limit for one file");
  return text;
}

std::string read_program(const std::string& path, const Limits& limits) { return detail::read_file(path, limits, 0); }

namespace detail {

std::string read_file(const std::string& path, const Limits& limits, int version) {
  // A program's version is in its header, at the start: read up to the larger limit, then hold the
  // text to its own version's.
  const std::size_t most = version == 2   ? limits.max_file_bytes_qasm2
                           : version == 3 ? limits.max_file_bytes_qasm3
                                          : std::max(limits.max_file_bytes_qasm2, limits.max_file_bytes_qasm3);
  std::string text = read_up_to(path, most);
  std::uint64_t size = text.size();
  bool exact = size <= most;
  std::error_code ec;
  if (!exact && path != "-" && std::filesystem::is_regular_file(path, ec)) {
    size = std::filesystem::file_size(path, ec);
    exact = !ec;
    if (ec) size = text.size();
  }
  check_file_size(path == "-" ? std::string("<stdin>") : path, size, exact, limits,
                  version != 0 ? version : reader_version(text));
  return text;
}

void check_file_size(const std::string& file, std::uint64_t size, bool exact, const Limits& limits, int version) {
  const bool v2 = version == 2;
  const std::size_t limit = v2 ? limits.max_file_bytes_qasm2 : limits.max_file_bytes_qasm3;
  if (size <= limit) return;
  throw ResourceLimit(file + ": the file is " + (exact ? "" : "at least ") + std::to_string(size) +
                      " bytes, more than the limit of " + std::to_string(limit) + " bytes for an OpenQASM " +
                      (v2 ? "2.0" : "3") + " file (Limits::max_file_bytes_qasm" + (v2 ? "2" : "3") +
                      "; qlasim run and convert: --max-file-mib)");
}

}  // namespace detail

Circuit parse(std::string_view text, const std::string& filename, const Limits& limits) {
  // OpenQASM 2.0 has its own reader; 3.0 (also a file without a header) goes to the 3.0 front end.
  if (detail::reader_version(text) == 2) {
    detail::qasm2::Parser p(limits, filename);
    return p.run(text);
  }
  return load(text, filename, limits).circuit();
}

Circuit parse_file(const std::string& path, const Limits& limits) {
  const std::string text = read_program(path, limits);
  return parse(text, path == "-" ? std::string("<stdin>") : path, limits);
}

}  // namespace qlasim::qasm
