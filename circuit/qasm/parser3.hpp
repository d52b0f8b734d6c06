#pragma once
// The OpenQASM 3 parser (internal to circuit/qasm): text -> syntax tree, syntax only. Names,
// types and values are the semantic pass's business (semantics*.cpp).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "circuit/error.hpp"
#include "circuit/qasm/ast.hpp"
#include "circuit/qasm/qasm.hpp"

namespace qlasim::qasm::detail {

// Parses `text` (file number `index`, called `filename` in messages). Syntax errors are appended
// to `errors` (the parser skips to the next statement after each); stops after limits.max_errors.
ast::File parse_syntax(std::string_view text, int index, const std::string& filename, const Limits& limits,
                       std::vector<ParseError>& errors);

// The version a text declares: "2.0", "3", "3.0", ... or "" when it has no OPENQASM header.
std::string declared_version(std::string_view text);
// The reader a text goes to: 2 when it declares 2.0 (or 2), else 3 (3.x, and a text without header).
int reader_version(std::string_view text);

// Throws ResourceLimit when `size` bytes of `file` (`exact`: its size; else at least that) are past
// the file limit of a version-`version` program (Limits::max_file_bytes_qasm2 / _qasm3), naming the
// file, its size, the limit and --max-file-mib.
void check_file_size(const std::string& file, std::uint64_t size, bool exact, const Limits& limits, int version);
// The text of `path` ("-": standard input) checked by check_file_size: a version-`version` file (an
// include is its including program's version), or 0: the version its header declares (a file past
// both limits is read only up to the larger).
std::string read_file(const std::string& path, const Limits& limits, int version);

}  // namespace qlasim::qasm::detail
