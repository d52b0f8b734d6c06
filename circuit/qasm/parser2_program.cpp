// The OpenQASM 2.0 reader: one run over a program and its includes. The header, statement
// dispatch, recovery after an error (skipping to the next statement, one error per mistake),
// include, building the circuit from the collected operations, and the token helpers.
#include <charconv>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "circuit/qasm/parser2_internal.hpp"
#include "circuit/qasm/parser3.hpp"

namespace qlasim::qasm::detail::qasm2 {

Circuit Parser::run(std::string_view text) {
  try {
    run_file(text, main_file_, /*main=*/true);
  } catch (const Failure& f) {
    errors_.push_back(f.error);
  } catch (const StopParsing&) {
  }
  if (!errors_.empty()) throw ParseErrors(errors_);
  return build();
}

void Parser::run_file(std::string_view text, const std::string& file, bool main) {
  detail::check_file_size(file, text.size(), true, limits_, 2);
  std::vector<Token> tokens = detail::tokenize(text);
  std::swap(tokens_, tokens);
  std::size_t saved_pos = pos_;
  std::string saved_file = file_;
  pos_ = 0;
  file_ = file;
  if (main) header();
  while (!at_end()) statement_with_recovery();
  std::swap(tokens_, tokens);
  pos_ = saved_pos;
  file_ = saved_file;
}

void Parser::header() {
  const Token& t = peek();
  if (!(t.kind == Tok::Identifier && t.text == "OPENQASM"))
    fail(t, "expected 'OPENQASM 2.0;' or 'OPENQASM 3.0;' header, found " + describe(t));
  next();
  const Token& v = peek();
  if (v.kind == Tok::Real || v.kind == Tok::Integer) {
    if (v.text != "2.0" && v.text != "2") fail(v, "unsupported OpenQASM version " + v.text + ", supported: 2.0, 3.0");
    next();
  } else {
    fail(v, "expected a version number after 'OPENQASM', found " + describe(v));
  }
  expect(";");
  for (const auto& g : detail::builtin_gates(2)) define_library_gate(g);
}

void Parser::statement_with_recovery() {
  const std::size_t start = pos_;
  try {
    statement();
  } catch (const Suppressed&) {
    // The statement uses a name whose declaration failed: that error is already reported.
    note_failed_declaration(start);
    reset_after_error();
    synchronize(0);
    return;
  } catch (const Failure& f) {
    errors_.push_back(f.error);
    if (errors_.size() >= limits_.max_errors) throw StopParsing{};
    note_failed_declaration(start);
    const int open = open_braces_;
    reset_after_error();
    // An error found after the statement's ';' (a semantic check) needs no skipping.
    const bool finished = open == 0 && pos_ > start && tokens_[pos_ - 1].kind == Tok::Symbol && tokens_[pos_ - 1].text == ";";
    if (!finished) synchronize(open);
  }
}

void Parser::reset_after_error() {
  params_ = nullptr;
  gate_depth_ = 0;
  gate_stack_.clear();
  pending_ = 0;
  open_braces_ = 0;
}

// After a failed declaration (register or gate) starting at token `start`, remembers its name so
// that later uses of it are skipped silently instead of each reporting "undefined ...": one
// error per mistake.
void Parser::note_failed_declaration(std::size_t start) {
  if (start + 1 >= tokens_.size() || tokens_[start].kind != Tok::Identifier) return;
  const std::string& kw = tokens_[start].text;
  std::size_t i = start + 1;
  if (kw == "qubit" || kw == "bit") {
    // A 3.0 declaration (`qubit[2] q;`) fails in 2.0 as a call of an undefined gate: its name too.
    if (tokens_[i].kind == Tok::Symbol && tokens_[i].text == "[")
      while (i < tokens_.size() && !(tokens_[i].kind == Tok::Symbol && (tokens_[i].text == "]" || tokens_[i].text == ";"))) ++i;
    if (i < tokens_.size() && tokens_[i].text == "]") ++i;
  } else if (kw != "qreg" && kw != "creg" && kw != "gate" && kw != "opaque") {
    return;
  }
  if (i < tokens_.size() && tokens_[i].kind == Tok::Identifier && !qregs_.count(tokens_[i].text) &&
      !cregs_.count(tokens_[i].text) && !(gates_.count(tokens_[i].text) && gates_.at(tokens_[i].text)->user))
    failed_names_.insert(tokens_[i].text);
}

// Skips to just past the next ';' (or a whole { ... } block), or, when the error was inside
// `open` unclosed braces, past the brace that closes them, so parsing can go on.
void Parser::synchronize(int open) {
  int depth = open;
  if (open > 0) {
    while (!at_end()) {
      const Token& t = next();
      if (t.kind != Tok::Symbol) continue;
      if (t.text == "{") ++depth;
      else if (t.text == "}" && --depth == 0) return;
    }
    return;
  }
  while (!at_end()) {
    const Token& t = next();
    if (t.kind != Tok::Symbol) continue;
    if (t.text == "{") ++depth;
    else if (t.text == "}") {
      if (--depth <= 0) {
        if (depth == 0) accept(";");  // a braced initialiser `= {0, 1};` ends at its ';'
        return;
      }
    } else if (t.text == ";" && depth == 0) {
      return;
    }
  }
}

void Parser::statement() {
  const Token& t = peek();
  if (t.kind == Tok::Bad) fail(t, t.text);
  if (t.kind != Tok::Identifier) {
    if (t.kind == Tok::Symbol && t.text == "@") not_supported(t, "annotations");
    if (t.kind == Tok::Symbol && t.text == "#") not_supported(t, "pragmas");
    fail(t, "expected a statement, found " + describe(t));
  }
  const std::string& w = t.text;
  if (w == "OPENQASM") fail(t, "the 'OPENQASM' header must be the first statement");
  if (w == "include") return include();
  if (w == "qreg") return declare_register(true);
  if (w == "creg") return declare_register(false);
  if (w == "gate") return gate_definition(false);
  if (w == "opaque") return gate_definition(true);
  if (w == "if") return if_statement();
  quantum_statement();
}

// A statement that may follow `if (...)`: gate call, measure, reset, barrier.
void Parser::quantum_statement() {
  const Token& t = peek();
  if (t.kind != Tok::Identifier) fail(t, "expected a statement, found " + describe(t));
  const std::string& w = t.text;
  if (w == "measure") return measure();
  if (w == "reset") return reset();
  if (w == "barrier") return barrier();
  gate_call();
}

void Parser::not_supported(const Token& t, const std::string& what) {
  fail(t, what + " is not part of OpenQASM 2.0 (a file with an 'OPENQASM 3.0;' header is read as OpenQASM 3.0)");
}

void Parser::include() {
  const Token& kw = next();
  if (gate_depth_ > 0) fail(kw, "'include' is only allowed at the top level");
  const Token& name = peek();
  if (name.kind != Tok::String) fail(name, "expected a file name in quotes after 'include', found " + describe(name));
  next();
  expect(";");
  if (name.text == "qelib1.inc") {
    if (library_loaded_) return;
    library_loaded_ = true;
    for (const auto& g : detail::standard_library(2)) define_library_gate(g);
    return;
  }
  if (include_depth_ >= limits_.max_include_depth) {
    // Fatal: going on would repeat the rest of every file of the chain (typically a file that
    // includes itself) and report its follow-on errors once per level.
    errors_.emplace_back(file_, name.line, name.column,
                         "includes are nested deeper than " + std::to_string(limits_.max_include_depth) + " files");
    throw StopParsing{};
  }
  namespace fs = std::filesystem;
  fs::path base = fs::path(file_).parent_path();
  if (file_.empty() || file_[0] == '<') base = fs::path();
  const fs::path path = base / name.text;
  // Only regular files: opening a FIFO or a device (/dev/stdin, /dev/zero) would block or never end.
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    fail(name, "cannot open include file '" + path.string() + "': " +
                   (fs::exists(path, ec) ? "not a regular file" : "no such file"));
  std::string text;
  try {
    text = detail::read_file(path.string(), limits_, 2);
  } catch (const IoError& e) {  // it would not open or a read failed: an error at the include, as in 3.0
    fail(name, e.what());
  }
  ++include_depth_;
  run_file(text, path.string(), false);
  --include_depth_;
}

Circuit Parser::build() {
  Circuit c = assemble(num_qubits_, num_clbits_, ops_, phase_, limits_.max_errors, errors_,
                       [&](std::size_t i, const char* m) { return ParseError(where_[i].file, where_[i].line, where_[i].column, m); });
  if (!errors_.empty()) throw ParseErrors(errors_);
  return c;
}

void Parser::check_new_name(const Token& name) {
  if (qregs_.count(name.text) || cregs_.count(name.text))
    fail(name, "register '" + name.text + "' is already declared");
  const auto g = gates_.find(name.text);
  if (g != gates_.end()) fail(name, "'" + name.text + "' is already the name of a gate");
}

std::optional<unsigned long long> Parser::parse_uint(const Token& t) {
  unsigned long long v = 0;
  const auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
  if (r.ec != std::errc() || r.ptr != t.text.data() + t.text.size()) return std::nullopt;
  return v;
}

// A lexical problem (Bad token) is reported as itself, whatever the parser expected there.
void Parser::fail(const Token& t, const std::string& message) const {
  throw Failure{ParseError(file_, t.line, t.column, t.kind == Tok::Bad ? t.text : message)};
}

}  // namespace qlasim::qasm::detail::qasm2
