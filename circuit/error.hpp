#pragma once
// Typed exceptions shared by every qlasim library. Libraries throw; only main() prints.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace qlasim {

// Base of every error qlasim throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A caller passed a value outside the allowed range. The message names the operation, the
// argument, the bad value and what is allowed.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// A request would exceed a resource bound (memory, qubits, nesting, ...), refused before spending it.
class ResourceLimit : public Error {
 public:
  using Error::Error;
};

// Opening, reading or writing a file or standard output failed; the message names it and gives the
// system's reason. error_number() is that reason's errno (ENOENT, EISDIR, ...), 0 if none applies
// (Python raises the matching OSError subclass: FileNotFoundError, IsADirectoryError, ...).
class IoError : public Error {
 public:
  explicit IoError(const std::string& what, int error_number = 0) : Error(what), error_number_(error_number) {}
  int error_number() const noexcept { return error_number_; }

 private:
  int error_number_;
};

// A long run was stopped on request (a cancel check returned true); nothing it computed is kept.
class Cancelled : public Error {
 public:
  using Error::Error;
};

// Malformed input text; the message starts with "file:line:col: ".
class ParseError : public Error {
 public:
  ParseError(std::string file, std::size_t line, std::size_t column, const std::string& what)
      : Error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what),
        file_(std::move(file)), line_(line), column_(column) {}
  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }
  std::size_t column() const noexcept { return column_; }

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
};

}  // namespace qlasim
