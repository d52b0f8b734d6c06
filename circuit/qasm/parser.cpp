// The OpenQASM reader: OpenQASM 2.0 in full and the OpenQASM 3.0 subset qlasim writes.
//
// One recursive-descent parser serves both versions; `version_` switches the few places where
// they differ (declarations, measurement syntax, modifiers, gphase, the power operator, the
// standard library). Statements are parsed and executed at once: a gate call expands through the
// gate definitions into qlasim gates, so the parser never builds a syntax tree for the program,
// only for the bodies of gate definitions.
#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "circuit/qasm/lexer.hpp"
#include "circuit/qasm/library.hpp"
#include "circuit/qasm/parser3.hpp"
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/qasm.hpp"

namespace qlasim::qasm {
namespace {

using detail::describe;
using detail::LibraryGate;
using detail::Sequence;
using detail::Tok;
using detail::Token;

// Thrown inside the parser for one error; caught at statement level, recorded, then the parser
// skips to the next statement.
struct Failure {
  ParseError error;
};

// ---------------------------------------------------------------------------------------------
// Parameter expressions (kept as trees inside gate definitions).

enum class Fn { Sin, Cos, Tan, Exp, Ln, Sqrt, Asin, Acos, Atan };

// A flat chain `t0 + t1 - t2 ...` (Sum) or `t0 * t1 / t2 ...` (Product) is one node holding its
// terms, evaluated left to right in a loop: a long chain is not nesting, so neither the parser nor
// the evaluation recurses along it and the tree is only as deep as the real nesting.
struct Expr {
  enum Op { Number, Param, Neg, Sum, Product, Pow, Call } op = Number;
  double value = 0.0;
  int param = 0;
  Fn fn = Fn::Sin;
  std::unique_ptr<Expr> a, b;                // Neg, Call: a; Pow: a ** b
  std::vector<std::unique_ptr<Expr>> terms;  // Sum, Product
  std::vector<char> inverse;                 // Sum: term i is subtracted; Product: divided by
  std::size_t line = 0, column = 0;
};
using ExprPtr = std::unique_ptr<Expr>;

// ---------------------------------------------------------------------------------------------
// Gate definitions.

struct GateDef;

struct Modifier {
  enum Kind { Ctrl, NegCtrl, Inv } kind = Ctrl;
  int count = 1;  // controls added (Ctrl, NegCtrl)
};

// One statement of a gate body: a call, a barrier or a gphase.
struct BodyOp {
  enum Kind { Call, Barrier, GPhase } kind = Call;
  const GateDef* gate = nullptr;
  std::vector<Modifier> modifiers;
  std::vector<ExprPtr> params;
  std::vector<int> args;  // indices into the definition's qubit arguments
  Token where;
};

struct GateDef {
  std::string name;
  int num_params = 0;
  int num_qubits = 0;
  const LibraryGate* native = nullptr;  // library gate: build directly
  bool opaque = false;
  bool user = false;  // defined in the program (not from a library)
  std::string file;   // where a user gate is defined (for messages)
  // Operations one call expands to, not counting phase gates that modifiers may add (a lower
  // bound, saturated at kHuge): lets a call be refused before anything is expanded.
  std::uint64_t size = 0;
  std::vector<BodyOp> body;
};

struct Register {
  int offset = 0;
  int size = 0;
  bool single = false;  // 3.0 `qubit q;` / `bit c;`: a scalar, not an array
};

// A qubit or clbit operand: a whole register (index = -1) or one element.
struct Operand {
  const Register* reg = nullptr;
  std::string name;
  long long index = -1;
  Token where;
};

double checked_pow(double a, double b) { return std::pow(a, b); }

constexpr std::uint64_t kHuge = std::uint64_t{1} << 62;
std::uint64_t saturating_add(std::uint64_t a, std::uint64_t b) { return a >= kHuge - std::min(b, kHuge) ? kHuge : a + b; }
std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
  if (a == 0 || b == 0) return 0;
  return a > kHuge / b ? kHuge : a * b;
}

class Parser : detail::TokenCursor<Parser> {
  friend class detail::TokenCursor<Parser>;

 public:
  Parser(const Limits& limits, std::string filename) : limits_(limits), main_file_(std::move(filename)) {}

  Circuit run(std::string_view text) {
    try {
      run_file(text, main_file_, /*main=*/true);
    } catch (const Failure& f) {
      errors_.push_back(f.error);
    } catch (const StopParsing&) {
    }
    if (!errors_.empty()) throw ParseErrors(errors_);
    return build();
  }

 private:
  struct StopParsing {};
  struct Suppressed {};  // an error that follows only from an earlier, reported one

  // -------------------------------------------------------------------------------------------
  // Files and statements.

  void run_file(std::string_view text, const std::string& file, bool main) {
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

  void header() {
    const Token& t = peek();
    if (!(t.kind == Tok::Identifier && t.text == "OPENQASM"))
      fail(t, "expected 'OPENQASM 2.0;' or 'OPENQASM 3.0;' header, found " + describe(t));
    next();
    const Token& v = peek();
    if (v.kind == Tok::Real || v.kind == Tok::Integer) {
      if (v.text == "2.0" || v.text == "2") version_ = 2;
      else if (v.text == "3.0" || v.text == "3" || v.text == "3.1") version_ = 3;
      else fail(v, "unsupported OpenQASM version " + v.text + ", supported: 2.0, 3.0");
      next();
    } else {
      fail(v, "expected a version number after 'OPENQASM', found " + describe(v));
    }
    expect(";");
    for (const auto& g : detail::builtin_gates(version_)) define_library_gate(g);
  }

  void statement_with_recovery() {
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

  void reset_after_error() {
    params_ = nullptr;
    gate_depth_ = 0;
    gate_stack_.clear();
    pending_ = 0;
    open_braces_ = 0;
  }

  // After a failed declaration (register or gate) starting at token `start`, remembers its name so
  // that later uses of it are skipped silently instead of each reporting "undefined ...": one
  // error per mistake.
  void note_failed_declaration(std::size_t start) {
    if (start + 1 >= tokens_.size() || tokens_[start].kind != Tok::Identifier) return;
    const std::string& kw = tokens_[start].text;
    std::size_t i = start + 1;
    if (kw == "qubit" || kw == "bit") {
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
  void synchronize(int open) {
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

  void statement() {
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
    if (w == "qreg") return declare_register(true, false);
    if (w == "creg") return declare_register(false, false);
    if (w == "gate") return gate_definition(false);
    if (w == "opaque") {
      if (version_ == 3) not_supported(t, "'opaque'");
      return gate_definition(true);
    }
    if (w == "if") return if_statement();
    quantum_statement();
  }

  // A statement that may follow `if (...)`: gate call, measure, reset, barrier (and in 3.0
  // declarations of qubit/bit, gphase, measure assignment).
  void quantum_statement() {
    const Token& t = peek();
    if (t.kind != Tok::Identifier) fail(t, "expected a statement, found " + describe(t));
    const std::string& w = t.text;
    if (w == "measure") return measure_arrow();
    if (w == "reset") return reset();
    if (w == "barrier") return barrier();
    if (version_ == 3) {
      if (w == "qubit") return declare_register(true, true);
      if (w == "bit") return declare_register(false, true);
      if (w == "gphase") return top_gphase();
      static const std::set<std::string> unsupported = {
          "int", "uint", "float", "angle", "bool", "complex", "const", "let", "def", "for", "while",
          "else", "box", "delay", "duration", "stretch", "input", "output", "return", "break",
          "continue", "extern", "defcal", "cal", "defcalgrammar", "switch", "array", "pragma", "end",
          "qreg_", "durationof", "sizeof", "case", "default"};
      if (unsupported.count(w)) not_supported(t, "'" + w + "'");
      if (peek(1).kind == Tok::Symbol && (peek(1).text == "=" || peek(1).text == "["))
        if (is_measure_assignment()) return measure_assignment();
    }
    gate_call();
  }

  [[noreturn]] void not_supported(const Token& t, const std::string& what) {
    fail(t, what + " is not supported (qlasim reads OpenQASM 2.0 and the OpenQASM 3.0 subset it writes)");
  }

  void include() {
    const Token& kw = next();
    if (gate_depth_ > 0) fail(kw, "'include' is only allowed at the top level");
    const Token& name = peek();
    if (name.kind != Tok::String) fail(name, "expected a file name in quotes after 'include', found " + describe(name));
    next();
    expect(";");
    if ((version_ == 2 && name.text == "qelib1.inc") || (version_ == 3 && name.text == "stdgates.inc")) {
      if (library_loaded_) return;
      library_loaded_ = true;
      for (const auto& g : detail::standard_library(version_)) define_library_gate(g);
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
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(name, "cannot open include file '" + path.string() + "'");
    const std::string text = detail::read_file(path.string(), limits_, 2);
    ++include_depth_;
    run_file(text, path.string(), false);
    --include_depth_;
  }

  void declare_register(bool quantum, bool v3_style) {
    const Token kw = next();
    int size = 1;
    bool single = false;
    Token size_tok = kw;
    if (v3_style) {
      if (is_symbol("[")) {
        next();
        size_tok = peek();
        size = register_size();
        expect("]");
      } else {
        single = true;
      }
    }
    const Token name = expect_identifier(quantum ? "a quantum register name" : "a classical register name");
    if (!v3_style) {
      expect("[");
      size_tok = peek();
      size = register_size();
      expect("]");
    }
    if (v3_style && is_symbol("=")) not_supported(peek(), "initialising a declaration");
    expect(";");
    check_new_name(name);
    if (gate_depth_ > 0) fail(kw, "registers must be declared at the top level");
    int& total = quantum ? num_qubits_ : num_clbits_;
    const int max = quantum ? Circuit::kMaxQubits : Circuit::kMaxClbits;
    if (size > max - total)
      fail(size_tok, std::string(quantum ? "qubit" : "classical bit") + " register '" + name.text + "' of size " +
                         std::to_string(size) + " makes " + std::to_string(static_cast<long long>(total) + size) +
                         (quantum ? " qubits" : " classical bits") + ", allowed at most " + std::to_string(max));
    Register r{total, size, single};
    total += size;
    (quantum ? qregs_ : cregs_)[name.text] = r;
    if (!quantum) creg_order_.push_back(name.text);
  }

  int register_size() {
    const Token& t = peek();
    if (t.kind != Tok::Integer) fail(t, "expected a register size (a positive integer), found " + describe(t));
    next();
    const auto v = parse_uint(t);
    if (!v || *v == 0 || *v > static_cast<unsigned long long>(Circuit::kMaxClbits))
      fail(t, "register size " + t.text + " is out of range, allowed 1.." + std::to_string(Circuit::kMaxClbits));
    return static_cast<int>(*v);
  }

  // -------------------------------------------------------------------------------------------
  // Gate definitions.

  void define_library_gate(const LibraryGate& g) {
    auto def = std::make_unique<GateDef>();
    def->name = std::string(g.name);
    def->num_params = g.num_params;
    def->num_qubits = g.num_qubits;
    def->native = &g;
    Sequence probe;
    std::vector<Qubit> qs(static_cast<std::size_t>(g.num_qubits));
    for (int i = 0; i < g.num_qubits; ++i) qs[static_cast<std::size_t>(i)] = i;
    g.build(std::vector<double>(static_cast<std::size_t>(g.num_params), 0.0), qs, probe);
    def->size = probe.gates.size();
    gates_[def->name] = def.get();
    gate_store_.push_back(std::move(def));
  }

  void gate_definition(bool opaque) {
    const Token kw = next();
    const Token name = expect_identifier("a gate name");
    auto def = std::make_unique<GateDef>();
    def->name = name.text;
    def->opaque = opaque;
    def->user = true;
    std::vector<std::string> params, qubits;
    if (is_symbol("(")) {
      next();
      if (!is_symbol(")")) {
        do {
          const Token p = expect_identifier("a parameter name");
          if (std::find(params.begin(), params.end(), p.text) != params.end())
            fail(p, "parameter '" + p.text + "' is declared twice in gate '" + name.text + "'");
          params.push_back(p.text);
        } while (accept(","));
      }
      expect(")");
    }
    do {
      const Token q = expect_identifier("a qubit argument name");
      if (std::find(qubits.begin(), qubits.end(), q.text) != qubits.end())
        fail(q, "qubit argument '" + q.text + "' is declared twice in gate '" + name.text + "'");
      qubits.push_back(q.text);
    } while (accept(","));
    def->num_params = static_cast<int>(params.size());
    def->num_qubits = static_cast<int>(qubits.size());
    if (opaque) {
      expect(";");
    } else {
      expect("{");
      ++open_braces_;
      ++gate_depth_;
      params_ = &params;
      while (!is_symbol("}")) {
        if (at_end()) fail(peek(), "expected '}' to close gate '" + name.text + "', found end of file");
        def->body.push_back(body_statement(qubits, name.text));
      }
      params_ = nullptr;
      --gate_depth_;
      --open_braces_;
      next();
    }
    const auto it = gates_.find(name.text);
    if (it != gates_.end() && it->second->user)
      fail(name, "gate '" + name.text + "' is already defined");
    if (qregs_.count(name.text) || cregs_.count(name.text))
      fail(name, "'" + name.text + "' is already declared as a register");
    (void)kw;
    def->file = file_;
    for (const auto& op : def->body)
      def->size = saturating_add(def->size, op.kind == BodyOp::Barrier ? 1 : op.kind == BodyOp::Call ? op.gate->size : 0);
    gates_[name.text] = def.get();
    gate_store_.push_back(std::move(def));
  }

  BodyOp body_statement(const std::vector<std::string>& qubits, const std::string& gate_name) {
    BodyOp op;
    op.where = peek();
    if (peek().kind == Tok::Bad) fail(peek(), peek().text);
    if (peek().kind != Tok::Identifier) fail(peek(), "expected a gate call in the body of '" + gate_name + "', found " + describe(peek()));
    const std::string w = peek().text;
    auto arg_list = [&](bool allow_empty) {
      std::vector<int> args;
      if (allow_empty && is_symbol(";")) return args;
      do {
        const Token q = expect_identifier("a qubit argument");
        if (is_symbol("[")) fail(peek(), "gate bodies use their qubit arguments whole; indexing is not allowed here");
        const auto f = std::find(qubits.begin(), qubits.end(), q.text);
        if (f == qubits.end()) fail(q, "'" + q.text + "' is not a qubit argument of gate '" + gate_name + "'");
        args.push_back(static_cast<int>(f - qubits.begin()));
      } while (accept(","));
      return args;
    };
    if (w == "barrier") {
      next();
      op.kind = BodyOp::Barrier;
      op.args = arg_list(false);
      expect(";");
      return op;
    }
    if (w == "measure" || w == "reset" || w == "if" || w == "gate" || w == "qreg" || w == "creg" || w == "opaque")
      fail(peek(), "'" + w + "' is not allowed inside a gate definition");
    if (version_ == 3 && w == "gphase") {
      next();
      op.kind = BodyOp::GPhase;
      expect("(");
      op.params.push_back(expression());
      expect(")");
      expect(";");
      return op;
    }
    op.modifiers = modifiers();
    const Token name = expect_identifier("a gate name");
    op.where = name;
    if (name.text == gate_name)
      fail(name, "gate '" + gate_name + "' calls itself; recursive gate definitions are not allowed");
    op.gate = lookup_gate(name);
    if (is_symbol("(")) {
      next();
      if (!is_symbol(")")) {
        do op.params.push_back(expression());
        while (accept(","));
      }
      expect(")");
    }
    op.args = arg_list(false);
    expect(";");
    check_call_shape(name, *op.gate, op.modifiers, op.params.size(), op.args.size());
    for (std::size_t i = 0; i < op.args.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (op.args[i] == op.args[j])
          fail(name, "qubit argument '" + qubits[static_cast<std::size_t>(op.args[i])] + "' is used twice in one call of '" +
                         name.text + "'");
    return op;
  }

  const GateDef* lookup_gate(const Token& name) {
    const auto it = gates_.find(name.text);
    if (it != gates_.end()) return it->second;
    if (failed_names_.count(name.text)) throw Suppressed{};
    std::string hint;
    if (!library_loaded_) hint = version_ == 2 ? " (did you forget 'include \"qelib1.inc\";'?)" : " (did you forget 'include \"stdgates.inc\";'?)";
    if (gate_depth_ > 0) hint += "; a gate body can only call gates defined before it";
    fail(name, "undefined gate '" + name.text + "'" + hint);
  }

  std::vector<Modifier> modifiers() {
    std::vector<Modifier> mods;
    while (peek().kind == Tok::Identifier && peek(1).kind == Tok::Symbol &&
           (peek(1).text == "@" || peek(1).text == "(") &&
           (peek().text == "ctrl" || peek().text == "negctrl" || peek().text == "inv" || peek().text == "pow")) {
      const Token m = peek();
      if (version_ == 2) break;
      next();
      Modifier mod;
      if (m.text == "pow") not_supported(m, "the 'pow' modifier");
      if (m.text == "inv") {
        mod.kind = Modifier::Inv;
      } else {
        mod.kind = m.text == "ctrl" ? Modifier::Ctrl : Modifier::NegCtrl;
        if (accept("(")) {
          const Token& k = peek();
          if (k.kind != Tok::Integer) fail(k, "expected a number of controls, found " + describe(k));
          next();
          const auto v = parse_uint(k);
          if (!v || *v == 0 || *v > static_cast<unsigned long long>(Circuit::kMaxQubits))
            fail(k, "number of controls " + k.text + " is out of range, allowed 1.." + std::to_string(Circuit::kMaxQubits));
          mod.count = static_cast<int>(*v);
          expect(")");
        }
      }
      expect("@");
      mods.push_back(mod);
    }
    return mods;
  }

  void check_call_shape(const Token& name, const GateDef& g, const std::vector<Modifier>& mods, std::size_t nparams,
                        std::size_t nargs) {
    if (nparams != static_cast<std::size_t>(g.num_params))
      fail(name, "gate '" + g.name + "' takes " + std::to_string(g.num_params) + " parameter" +
                     (g.num_params == 1 ? "" : "s") + ", found " + std::to_string(nparams));
    std::size_t want = static_cast<std::size_t>(g.num_qubits);
    for (const auto& m : mods)
      if (m.kind != Modifier::Inv) want += static_cast<std::size_t>(m.count);
    if (nargs != want)
      fail(name, "gate '" + g.name + "' takes " + std::to_string(want) + " qubit argument" + (want == 1 ? "" : "s") +
                     (mods.empty() ? "" : " with its modifiers") + ", found " + std::to_string(nargs));
  }

  // -------------------------------------------------------------------------------------------
  // Expressions.

  ExprPtr expression() {
    ExprPtr e = additive(0);
    return e;
  }

  ExprPtr node(Expr::Op op, const Token& at, ExprPtr a = nullptr, ExprPtr b = nullptr) {
    auto e = std::make_unique<Expr>();
    e->op = op;
    e->line = at.line;
    e->column = at.column;
    e->a = std::move(a);
    e->b = std::move(b);
    return e;
  }

  // Appends `term` to the chain `e` (of kind `op`), making `e` a chain node first if it is not one.
  void chain(ExprPtr& e, Expr::Op op, const Token& at, bool inverse, ExprPtr term) {
    if (e->op != op) {
      ExprPtr c = node(op, at);
      c->terms.push_back(std::move(e));
      c->inverse.push_back(0);
      e = std::move(c);
    }
    e->terms.push_back(std::move(term));
    e->inverse.push_back(inverse ? 1 : 0);
  }

  void check_depth(int depth, const Token& at) {
    if (depth > limits_.max_expression_depth)
      fail(at, "expression is nested deeper than " + std::to_string(limits_.max_expression_depth) + " levels");
  }

  // `depth` is the real nesting: parentheses, function calls, unary operators and exponents each
  // add a level; the terms of a flat chain are all at the chain's level.
  ExprPtr additive(int depth) {
    ExprPtr e = multiplicative(depth);
    const Token first_op = peek();
    while (is_symbol("+") || is_symbol("-")) {
      const bool minus = next().text == "-";
      ExprPtr r = multiplicative(depth);
      chain(e, Expr::Sum, first_op, minus, std::move(r));
    }
    return e;
  }

  ExprPtr multiplicative(int depth) {
    ExprPtr e = unary(depth);
    const Token first_op = peek();
    while (is_symbol("*") || is_symbol("/")) {
      const bool divide = next().text == "/";
      ExprPtr r = unary(depth);
      chain(e, Expr::Product, first_op, divide, std::move(r));
    }
    return e;
  }

  ExprPtr unary(int depth) {
    check_depth(depth, peek());
    if (is_symbol("-")) {
      const Token op = next();
      return node(Expr::Neg, op, unary(depth + 1));
    }
    if (is_symbol("+")) {
      next();
      return unary(depth + 1);
    }
    return power(depth);
  }

  ExprPtr power(int depth) {
    ExprPtr base = primary(depth);
    const char* pow_symbol = version_ == 2 ? "^" : "**";
    if (is_symbol(pow_symbol)) {
      const Token op = next();
      ExprPtr exponent = unary(depth + 1);  // right associative: a^b^c = a^(b^c)
      return node(Expr::Pow, op, std::move(base), std::move(exponent));
    }
    if (version_ == 3 && is_symbol("^")) not_supported(peek(), "the bitwise operator '^' in a parameter (use '**' for powers)");
    return base;
  }

  ExprPtr primary(int depth) {
    check_depth(depth, peek());
    const Token t = peek();
    if (t.kind == Tok::Integer || t.kind == Tok::Real) {
      next();
      double v = 0.0;
      const auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
      if (r.ec == std::errc::result_out_of_range || !std::isfinite(v))
        fail(t, "number '" + (t.text.size() > 40 ? t.text.substr(0, 40) + "..." : t.text) +
                    "' is out of the range of a double (about 1.8e308)");
      if (r.ec != std::errc() || r.ptr != t.text.data() + t.text.size()) fail(t, "malformed number '" + t.text + "'");
      auto e = node(Expr::Number, t);
      e->value = v;
      return e;
    }
    if (t.kind == Tok::Symbol && t.text == "(") {
      next();
      ExprPtr e = additive(depth + 1);
      expect(")");
      return e;
    }
    if (t.kind == Tok::Identifier) {
      next();
      if (t.text == "pi" || t.text == "π" || (version_ == 3 && (t.text == "tau" || t.text == "τ" || t.text == "euler" ||
                                                                  t.text == "ℇ"))) {
        auto e = node(Expr::Number, t);
        e->value = t.text == "pi" || t.text == "π" ? std::numbers::pi
                   : (t.text == "tau" || t.text == "τ") ? 2 * std::numbers::pi
                                                        : std::numbers::e;
        return e;
      }
      static const std::map<std::string, Fn> fns2 = {{"sin", Fn::Sin}, {"cos", Fn::Cos}, {"tan", Fn::Tan},
                                                     {"exp", Fn::Exp}, {"ln", Fn::Ln},   {"sqrt", Fn::Sqrt}};
      static const std::map<std::string, Fn> fns3 = {{"arcsin", Fn::Asin}, {"arccos", Fn::Acos}, {"arctan", Fn::Atan}};
      auto f = fns2.find(t.text);
      bool is_fn = f != fns2.end();
      if (!is_fn && version_ == 3) {
        f = fns3.find(t.text);
        is_fn = f != fns3.end();
      }
      if (is_fn) {
        expect("(");
        ExprPtr arg = additive(depth + 1);
        expect(")");
        auto e = node(Expr::Call, t, std::move(arg));
        e->fn = f->second;
        return e;
      }
      if (params_) {
        const auto p = std::find(params_->begin(), params_->end(), t.text);
        if (p != params_->end()) {
          auto e = node(Expr::Param, t);
          e->param = static_cast<int>(p - params_->begin());
          return e;
        }
      }
      fail(t, "undefined name '" + t.text + "' in a parameter expression" +
                  (params_ ? "" : " (only numbers, pi and functions are allowed outside gate definitions)"));
    }
    fail(t, "expected a parameter expression, found " + describe(t));
  }

  double evaluate(const Expr& e, const std::vector<double>& env) const {
    switch (e.op) {
      case Expr::Number: return e.value;
      case Expr::Param: return env[static_cast<std::size_t>(e.param)];
      case Expr::Neg: return -evaluate(*e.a, env);
      case Expr::Sum: {
        double v = evaluate(*e.terms[0], env);
        for (std::size_t i = 1; i < e.terms.size(); ++i) {
          const double t = evaluate(*e.terms[i], env);
          v = e.inverse[i] ? v - t : v + t;
        }
        return v;
      }
      case Expr::Product: {
        double v = evaluate(*e.terms[0], env);
        for (std::size_t i = 1; i < e.terms.size(); ++i) {
          const double t = evaluate(*e.terms[i], env);
          v = e.inverse[i] ? v / t : v * t;
        }
        return v;
      }
      case Expr::Pow: return checked_pow(evaluate(*e.a, env), evaluate(*e.b, env));
      case Expr::Call: {
        const double x = evaluate(*e.a, env);
        switch (e.fn) {
          case Fn::Sin: return std::sin(x);
          case Fn::Cos: return std::cos(x);
          case Fn::Tan: return std::tan(x);
          case Fn::Exp: return std::exp(x);
          case Fn::Ln: return std::log(x);
          case Fn::Sqrt: return std::sqrt(x);
          case Fn::Asin: return std::asin(x);
          case Fn::Acos: return std::acos(x);
          case Fn::Atan: return std::atan(x);
        }
      }
    }
    return 0.0;
  }

  // Evaluates and insists on a finite result (NaN and infinities are refused at their position).
  double value_of(const Expr& e, const std::vector<double>& env, const Token& call) const {
    const double v = evaluate(e, env);
    if (!std::isfinite(v)) {
      std::ostringstream s;
      if (std::isnan(v)) s << "nan";
      else s << v;
      if (gate_stack_.empty())
        throw Failure{ParseError(file_, e.line, e.column, "parameter evaluates to " + s.str() + ", a gate parameter must be finite")};
      throw Failure{ParseError(gate_stack_.back()->file, e.line, e.column,
                               "parameter evaluates to " + s.str() + " in gate '" + gate_stack_.back()->name + "' called at " +
                                   file_ + ":" + std::to_string(call.line) + ":" + std::to_string(call.column) +
                                   ", a gate parameter must be finite")};
    }
    return v;
  }

  // -------------------------------------------------------------------------------------------
  // Operands and gate calls at the top level.

  Operand operand(bool quantum) {
    Operand o;
    o.where = peek();
    const Token name = expect_identifier(quantum ? "a qubit or quantum register" : "a classical bit or register");
    o.name = name.text;
    const auto& regs = quantum ? qregs_ : cregs_;
    const auto it = regs.find(name.text);
    if (it == regs.end()) {
      if (failed_names_.count(name.text)) throw Suppressed{};
      const auto& other = quantum ? cregs_ : qregs_;
      if (other.count(name.text))
        fail(name, "'" + name.text + "' is a " + (quantum ? "classical" : "quantum") + " register, expected a " +
                       (quantum ? "quantum" : "classical") + " one");
      fail(name, std::string("undefined ") + (quantum ? "quantum" : "classical") + " register '" + name.text + "'");
    }
    o.reg = &it->second;
    if (accept("[")) {
      const Token& i = peek();
      if (i.kind != Tok::Integer) {
        if (i.kind == Tok::Symbol && i.text == ":") not_supported(i, "a range index");
        fail(i, "expected an index (a non-negative integer), found " + describe(i));
      }
      next();
      if (is_symbol(":") || is_symbol(",")) not_supported(peek(), "indexing with a range or a list");
      expect("]");
      const auto v = parse_uint(i);
      if (!v || *v >= static_cast<unsigned long long>(o.reg->size))
        fail(i, "index " + i.text + " is out of range for register '" + o.name + "' of size " + std::to_string(o.reg->size) +
                    ", allowed 0.." + std::to_string(o.reg->size - 1));
      o.index = static_cast<long long>(*v);
    } else if (o.reg->single) {
      o.index = 0;
    }
    return o;
  }

  static int element(const Operand& o, int k) { return o.reg->offset + (o.index >= 0 ? static_cast<int>(o.index) : k); }
  static std::string show(const Operand& o, int k) {
    if (o.reg->single) return o.name;
    return o.name + "[" + std::to_string(o.index >= 0 ? o.index : k) + "]";
  }

  // The broadcast width of a list of operands: 1 if all are single elements, else the common
  // register size (a size mismatch is an error at the offending operand).
  int broadcast(const std::vector<Operand>& ops) {
    int width = 1;
    const Operand* first = nullptr;
    for (const auto& o : ops) {
      if (o.index >= 0) continue;
      if (!first) {
        first = &o;
        width = o.reg->size;
      } else if (o.reg->size != width) {
        fail(o.where, "register '" + o.name + "' has size " + std::to_string(o.reg->size) + " but '" + first->name +
                          "' has size " + std::to_string(width) + "; registers used together must have the same size");
      }
    }
    return width;
  }

  void gate_call() {
    const std::vector<Modifier> mods = modifiers();
    const Token name = expect_identifier("a gate name");
    const GateDef* g = lookup_gate(name);
    std::vector<ExprPtr> params;
    if (accept("(")) {
      if (!is_symbol(")")) {
        do params.push_back(expression());
        while (accept(","));
      }
      expect(")");
    }
    std::vector<Operand> args;
    if (!is_symbol(";")) {
      do args.push_back(operand(true));
      while (accept(","));
    }
    expect(";");
    check_call_shape(name, *g, mods, params.size(), args.size());
    std::vector<double> values;
    for (const auto& p : params) values.push_back(value_of(*p, {}, name));
    const int width = broadcast(args);
    const std::uint64_t total = saturating_add(ops_.size(), saturating_mul(static_cast<std::uint64_t>(width), g->size));
    if (total > limits_.max_operations)
      throw ResourceLimit(file_ + ":" + std::to_string(name.line) + ":" + std::to_string(name.column) +
                          ": the circuit exceeds the limit of " + std::to_string(limits_.max_operations) + " operations");
    for (int k = 0; k < width; ++k) {
      std::vector<Qubit> qs;
      for (const auto& a : args) qs.push_back(element(a, k));
      for (std::size_t i = 0; i < qs.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          if (qs[i] == qs[j])
            fail(args[i].where, "qubit " + show(args[i], k) + " is used twice in one call of '" + name.text + "'");
      Sequence seq = call(*g, mods, values, qs, name, 0);
      emit(std::move(seq), name);
    }
  }

  // Expands one call (modifiers applied) into qlasim gates.
  Sequence call(const GateDef& g, const std::vector<Modifier>& mods, const std::vector<double>& values,
                const std::vector<Qubit>& qs, const Token& where, int depth) {
    // Split the qubits: controls of each modifier first, then the gate's own.
    std::vector<std::vector<Control>> controls(mods.size());
    std::size_t next_q = 0;
    for (std::size_t m = 0; m < mods.size(); ++m)
      if (mods[m].kind != Modifier::Inv)
        for (int c = 0; c < mods[m].count; ++c) controls[m].push_back({qs[next_q++], mods[m].kind == Modifier::Ctrl});
    const std::vector<Qubit> own(qs.begin() + static_cast<std::ptrdiff_t>(next_q), qs.end());
    Sequence seq = expand(g, values, own, where, depth);
    for (std::size_t m = mods.size(); m-- > 0;) {
      if (mods[m].kind == Modifier::Inv) detail::invert(seq);
      else detail::add_controls(seq, controls[m]);
    }
    return seq;
  }

  Sequence expand(const GateDef& g, const std::vector<double>& values, const std::vector<Qubit>& qs, const Token& where,
                  int depth) {
    Sequence seq;
    if (g.native) {
      g.native->build(values, qs, seq);
      count(seq.gates.size(), where);
      return seq;
    }
    if (g.opaque)
      fail(where, "gate '" + g.name + "' is opaque (declared without a body), so qlasim cannot apply it");
    if (depth >= limits_.max_gate_call_depth)
      fail(where, "gate definitions call each other deeper than " + std::to_string(limits_.max_gate_call_depth) + " levels");
    gate_stack_.push_back(&g);
    for (const auto& op : g.body) {
      std::vector<Qubit> args;
      for (int a : op.args) args.push_back(qs[static_cast<std::size_t>(a)]);
      if (op.kind == BodyOp::Barrier) {
        seq.gates.push_back(gates::barrier(args));
        count(1, where);
        continue;
      }
      std::vector<double> inner;
      for (const auto& p : op.params) inner.push_back(value_of(*p, values, where));
      if (op.kind == BodyOp::GPhase) {
        seq.phase = add_angles(seq.phase, inner[0]);
        continue;
      }
      Sequence sub = call(*op.gate, op.modifiers, inner, args, where, depth + 1);
      seq.phase = add_angles(seq.phase, sub.phase);
      for (auto& gg : sub.gates) seq.gates.push_back(std::move(gg));
    }
    gate_stack_.pop_back();
    return seq;
  }

  void count(std::size_t n, const Token& where) {
    pending_ += n;
    if (ops_.size() + pending_ > limits_.max_operations)
      throw ResourceLimit(file_ + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) +
                          ": the circuit exceeds the limit of " + std::to_string(limits_.max_operations) + " operations");
  }

  void emit(Sequence seq, const Token& where) {
    pending_ = 0;
    for (auto& g : seq.gates) {
      if (condition_) g.condition = condition_;
      push(std::move(g), where);
    }
    if (!condition_) phase_ = add_angles(phase_, seq.phase);
  }

  void push(Gate g, const Token& where) {
    if (ops_.size() >= limits_.max_operations)
      throw ResourceLimit(file_ + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) +
                          ": the circuit exceeds the limit of " + std::to_string(limits_.max_operations) + " operations");
    ops_.push_back(std::move(g));
    where_.push_back({file_, where.line, where.column});
  }

  // -------------------------------------------------------------------------------------------
  // measure, reset, barrier, if, gphase.

  void measure_arrow() {
    const Token kw = next();
    const Operand q = operand(true);
    expect("->");
    const Operand c = operand(false);
    expect(";");
    add_measure(kw, q, c);
  }

  void add_measure(const Token& kw, const Operand& q, const Operand& c) {
    const int qn = q.index >= 0 ? 1 : q.reg->size;
    const int cn = c.index >= 0 ? 1 : c.reg->size;
    auto what = [](const Operand& o, const char* one, const char* many) {
      if (o.reg->single) return std::string(one) + " '" + o.name + "'";
      if (o.index >= 0) return std::string(one) + " '" + show(o, 0) + "'";
      return std::string(many) + " register '" + o.name + "'";
    };
    if ((q.index < 0) != (c.index < 0))
      fail(c.where, "measure: cannot measure " + what(q, "qubit", "quantum") + " into " + what(c, "bit", "classical") +
                        "; measure a qubit into a bit or a register into a register of the same size");
    if (qn != cn)
      fail(c.where, "measure: quantum register '" + q.name + "' has " + std::to_string(qn) + " qubit" +
                        (qn == 1 ? "" : "s") + " but classical register '" + c.name + "' has " + std::to_string(cn) +
                        " bit" + (cn == 1 ? "" : "s") + "; registers measured together must have the same size");
    for (int k = 0; k < qn; ++k) {
      Gate g = gates::measure(element(q, k), element(c, k));
      if (condition_) g.condition = condition_;
      push(std::move(g), kw);
    }
  }

  bool is_measure_assignment() {
    // name = measure ... ;  or  name[i] = measure ... ;
    std::size_t i = pos_ + 1;
    if (tokens_[i].kind == Tok::Symbol && tokens_[i].text == "[") {
      while (i < tokens_.size() && !(tokens_[i].kind == Tok::Symbol && (tokens_[i].text == "]" || tokens_[i].text == ";"))) ++i;
      ++i;
    }
    return i + 1 < tokens_.size() && tokens_[i].kind == Tok::Symbol && tokens_[i].text == "=" &&
           tokens_[i + 1].kind == Tok::Identifier && tokens_[i + 1].text == "measure";
  }

  void measure_assignment() {
    const Operand c = operand(false);
    expect("=");
    const Token kw = next();  // measure
    const Operand q = operand(true);
    expect(";");
    add_measure(kw, q, c);
  }

  void reset() {
    const Token kw = next();
    const Operand q = operand(true);
    expect(";");
    const int n = q.index >= 0 ? 1 : q.reg->size;
    for (int k = 0; k < n; ++k) {
      Gate g = gates::reset(element(q, k));
      if (condition_) g.condition = condition_;
      push(std::move(g), kw);
    }
  }

  void barrier() {
    const Token kw = next();
    std::vector<Qubit> qs;
    if (!is_symbol(";")) {
      do {
        const Operand o = operand(true);
        const int n = o.index >= 0 ? 1 : o.reg->size;
        for (int k = 0; k < n; ++k)
          if (std::find(qs.begin(), qs.end(), element(o, k)) == qs.end()) qs.push_back(element(o, k));
      } while (accept(","));
    } else if (version_ == 2) {
      fail(peek(), "expected a qubit or register after 'barrier', found ';'");
    } else {
      for (int i = 0; i < num_qubits_; ++i) qs.push_back(i);
    }
    expect(";");
    if (qs.empty()) return;
    push(gates::barrier(qs), kw);
  }

  void top_gphase() {
    const Token kw = next();
    expect("(");
    ExprPtr e = expression();
    expect(")");
    if (!is_symbol(";")) not_supported(peek(), "gphase on qubits");
    expect(";");
    const double v = value_of(*e, {}, kw);
    if (!condition_) phase_ = add_angles(phase_, v);
  }

  void if_statement() {
    const Token kw = next();
    if (condition_) fail(kw, "nested 'if' is not supported");
    expect("(");
    const Token name = expect_identifier("a classical register");
    const auto it = cregs_.find(name.text);
    if (it == cregs_.end() && failed_names_.count(name.text)) throw Suppressed{};
    if (it == cregs_.end()) fail(name, "undefined classical register '" + name.text + "'");
    const Register& r = it->second;
    int first = r.offset, size = r.size;
    if (is_symbol("[")) {
      if (version_ == 2) fail(peek(), "OpenQASM 2.0 compares a whole register: expected '==', found '['");
      next();
      const Token& i = peek();
      if (i.kind != Tok::Integer) fail(i, "expected an index, found " + describe(i));
      next();
      const auto v = parse_uint(i);
      if (!v || *v >= static_cast<unsigned long long>(r.size))
        fail(i, "index " + i.text + " is out of range for register '" + name.text + "' of size " + std::to_string(r.size) +
                    ", allowed 0.." + std::to_string(r.size - 1));
      expect("]");
      first = r.offset + static_cast<int>(*v);
      size = 1;
    }
    expect("==");
    const Token& vt = peek();
    if (vt.kind != Tok::Integer) fail(vt, "expected an integer to compare with, found " + describe(vt));
    next();
    expect(")");
    const auto value = parse_uint(vt);
    if (size > 64) fail(name, "register '" + name.text + "' has " + std::to_string(size) + " bits; 'if' compares at most 64");
    if (!value || (size < 64 && (*value >> size) != 0))
      fail(vt, "value " + vt.text + " does not fit in the " + std::to_string(size) + " bit" + (size == 1 ? "" : "s") +
                   " of '" + name.text + "'");
    condition_ = Condition{first, size, *value};
    struct Reset {
      std::optional<Condition>& c;
      ~Reset() { c.reset(); }
    } reset_condition{condition_};
    if (version_ == 3 && is_symbol("{")) {
      next();
      ++open_braces_;
      while (!is_symbol("}")) {
        if (at_end()) fail(peek(), "expected '}' to close the 'if' block, found end of file");
        quantum_statement();
      }
      --open_braces_;
      next();
      if (peek().kind == Tok::Identifier && peek().text == "else") not_supported(peek(), "'else'");
      return;
    }
    const Token& t = peek();
    if (t.kind == Tok::Identifier && (t.text == "if" || t.text == "gate" || t.text == "qreg" || t.text == "creg" ||
                                      t.text == "include" || t.text == "opaque"))
      fail(t, "expected a quantum operation after 'if (...)', found '" + t.text + "'");
    quantum_statement();
    if (peek().kind == Tok::Identifier && peek().text == "else" && version_ == 3) not_supported(peek(), "'else'");
  }

  // -------------------------------------------------------------------------------------------
  // Building the circuit.

  Circuit build() {
    Circuit c(num_qubits_, num_clbits_);
    c.reserve(ops_.size());
    for (std::size_t i = 0; i < ops_.size(); ++i) {
      try {
        c.append(std::move(ops_[i]));
      } catch (const InvalidArgument& e) {
        errors_.emplace_back(where_[i].file, where_[i].line, where_[i].column, e.what());
        if (errors_.size() >= limits_.max_errors) break;
      }
    }
    if (!errors_.empty()) throw ParseErrors(errors_);
    c.add_global_phase(reduce_angle(phase_));
    return c;
  }

  // -------------------------------------------------------------------------------------------
  // Token helpers.

  void check_new_name(const Token& name) {
    if (qregs_.count(name.text) || cregs_.count(name.text))
      fail(name, "register '" + name.text + "' is already declared");
    const auto g = gates_.find(name.text);
    if (g != gates_.end()) fail(name, "'" + name.text + "' is already the name of a gate");
  }
  static std::optional<unsigned long long> parse_uint(const Token& t) {
    unsigned long long v = 0;
    const auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
    if (r.ec != std::errc() || r.ptr != t.text.data() + t.text.size()) return std::nullopt;
    return v;
  }
  // A lexical problem (Bad token) is reported as itself, whatever the parser expected there.
  [[noreturn]] void fail(const Token& t, const std::string& message) const {
    throw Failure{ParseError(file_, t.line, t.column, t.kind == Tok::Bad ? t.text : message)};
  }

  struct Where {
    std::string file;
    std::size_t line, column;
  };

  const Limits& limits_;
  std::string main_file_;
  std::string file_;
  int version_ = 2;
  bool library_loaded_ = false;
  int include_depth_ = 0;
  int gate_depth_ = 0;
  const std::vector<std::string>* params_ = nullptr;
  std::vector<const GateDef*> gate_stack_;

  std::map<std::string, Register> qregs_, cregs_;
  std::set<std::string> failed_names_;  // declarations that failed (their uses are not reported again)
  std::vector<std::string> creg_order_;
  std::map<std::string, const GateDef*> gates_;
  std::vector<std::unique_ptr<GateDef>> gate_store_;  // every definition ever made (bodies point into it)
  int open_braces_ = 0;
  int num_qubits_ = 0;
  int num_clbits_ = 0;
  std::optional<Condition> condition_;
  std::vector<Gate> ops_;
  std::vector<Where> where_;
  std::size_t pending_ = 0;
  double phase_ = 0.0;
  std::vector<ParseError> errors_;
};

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
std::string read_up_to(const std::string& path, std::size_t max_bytes) {
  std::string text;
  auto read_all = [&](std::istream& in) {
    char buf[1 << 16];
    while (in && text.size() <= max_bytes) {
      in.read(buf, static_cast<std::streamsize>(std::min(sizeof buf - 1, max_bytes - text.size()) + 1));
      text.append(buf, static_cast<std::size_t>(in.gcount()));
    }
    // A read that failed (EIO on /proc/self/mem, a vanished network file) is no end of file: the
    // text so far is not the program.
    if (in.bad())
      throw IoError("cannot read '" + (path == "-" ? std::string("<stdin>") : path) + "': " + std::strerror(errno));
  };
  if (path == "-") {
    read_all(std::cin);
    return text;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InvalidArgument("cannot read '" + path + "': it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument("cannot open '" + path + "' for reading");
  read_all(in);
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
    Parser p(limits, filename);
    return p.run(text);
  }
  return load(text, filename, limits).circuit();
}

Circuit parse_file(const std::string& path, const Limits& limits) {
  const std::string text = read_program(path, limits);
  return parse(text, path == "-" ? std::string("<stdin>") : path, limits);
}

}  // namespace qlasim::qasm
