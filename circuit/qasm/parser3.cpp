// The OpenQASM 3 parser: tokens -> ast::File. Recursive descent, one function per construct,
// positions on every node. After a syntax error it records the error and skips to the end of the
// statement (or past the block it opened), so one run reports every independent mistake.
#include "circuit/qasm/parser3.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <set>

#include "circuit/qasm/lexer.hpp"
#include "circuit/qasm/reader_internal.hpp"

namespace qlasim::qasm::detail {
namespace {

using ast::Expr;
using ast::ExprPtr;
using ast::Stmt;
using ast::StmtPtr;

struct StopParsing {};

const std::set<std::string, std::less<>> kTypeWords = {"bool",     "bit",     "int",   "uint",  "float", "angle",
                                                      "complex",  "duration", "stretch", "qubit", "array"};

// The keywords of the OpenQASM 3 grammar: reserved, so no declaration may take one as its name.
const std::set<std::string, std::less<>> kKeywords = {
    "OPENQASM", "include", "defcalgrammar", "def",      "cal",     "defcal",  "gate",   "extern",   "box",
    "let",      "break",   "continue",      "if",       "else",    "end",     "return", "for",      "while",
    "in",       "switch",  "case",          "default",  "pragma",  "input",   "output", "const",    "readonly",
    "mutable",  "qreg",    "qubit",         "creg",     "bool",    "bit",     "int",    "uint",     "float",
    "angle",    "complex", "array",         "void",     "duration", "stretch", "gphase", "inv",     "pow",
    "ctrl",     "negctrl", "dim",           "durationof", "delay", "reset",   "measure", "barrier", "true",
    "false"};

class Parser3 : TokenCursor<Parser3> {
  friend class TokenCursor<Parser3>;

 public:
  Parser3(std::string_view text, int index, const std::string& filename, const Limits& limits,
          std::vector<ParseError>& errors)
      : TokenCursor(tokenize(text)), index_(index), file_(filename), limits_(limits), errors_(errors) {}

  ast::File run() {
    ast::File f;
    f.index = index_;
    try {
      header(f);
      while (!at_end()) {
        if (is_symbol("}")) {
          record(Failure{error_at(peek(), "unexpected '}' (no block is open)")});
          next();
          continue;
        }
        if (auto s = statement_with_recovery()) f.statements.push_back(std::move(s));
      }
    } catch (const StopParsing&) {
    }
    return f;
  }

 private:
  struct Leave {
    int& d;
    ~Leave() { --d; }
  };

  // Every name this parser reads is one being declared: a keyword is refused there.
  Token expect_identifier(const std::string& what) {
    const Token t = TokenCursor::expect_identifier(what);
    if (kKeywords.count(t.text)) fail(t, "'" + t.text + "' is a keyword and cannot be used as a name");
    return t;
  }

  // -------------------------------------------------------------------------------------------
  // Header and statements.

  void header(ast::File& f) {
    if (!(peek().kind == Tok::Identifier && peek().text == "OPENQASM")) return;
    next();
    f.version_pos = pos_of(peek());
    const Token v = peek();
    if (v.kind != Tok::Integer && v.kind != Tok::Real) {
      record(Failure{error_at(v, "expected a version number after 'OPENQASM', found " + describe(v))});
      synchronize();
      return;
    }
    next();
    f.version = v.text;
    if (v.text != "3" && v.text != "3.0" && v.text != "3.1" && v.text != "3.2")
      record(Failure{error_at(v, "unsupported OpenQASM version " + v.text + ", supported: 2.0, 3.0")});
    if (!accept(";")) {
      record(Failure{error_at(peek(), "expected ';', found " + describe(peek()))});
      synchronize();
    }
  }

  StmtPtr statement_with_recovery() {
    const std::size_t start = pos_;
    try {
      return statement();
    } catch (const Failure& f) {
      record(f);
      if (pos_ == start) next();
      // An error found right after a statement's ';' needs no skipping.
      if (!(pos_ > start && tokens_[pos_ - 1].kind == Tok::Symbol && tokens_[pos_ - 1].text == ";")) synchronize();
      return nullptr;
    }
  }

  void record(const Failure& f) {
    errors_.push_back(f.error);
    if (errors_.size() >= limits_.max_errors) throw StopParsing{};
  }

  // Skips past the next ';' at this level, or past a whole { ... } block; stops before a '}'
  // that closes an enclosing block. Brackets opened after the error are skipped whole, so a block
  // inside an expression (`f({...})`) does not end the statement early.
  void synchronize() {
    int braces = 0, brackets = 0;
    while (!at_end()) {
      const Token& t = peek();
      if (t.kind == Tok::Symbol) {
        if (t.text == "(" || t.text == "[") ++brackets;
        if ((t.text == ")" || t.text == "]") && brackets > 0) --brackets;
        if (t.text == "{") ++braces;
        if (t.text == "}") {
          if (braces == 0) return;
          if (--braces == 0 && brackets == 0) {
            next();
            accept(";");  // a braced initialiser `= {0, 1};` ends at its ';'
            return;
          }
        }
        if (t.text == ";" && braces == 0) {
          next();
          return;
        }
      }
      next();
    }
  }

  StmtPtr make(Stmt::Kind k, const Token& at) {
    auto s = std::make_unique<Stmt>();
    s->kind = k;
    s->pos = pos_of(at);
    return s;
  }

  StmtPtr statement() {
    const Token t = peek();
    if (++nesting_ > limits_.max_expression_depth)
      fail(t, "statements are nested deeper than " + std::to_string(limits_.max_expression_depth) + " levels");
    Leave leave{nesting_};
    if (t.kind == Tok::Bad) fail(t, t.text);
    if (t.kind == Tok::Symbol) {
      if (t.text == "@") return skip_line(t, "annotation");
      if (t.text == "#" && peek(1).kind == Tok::Identifier && peek(1).text == "pragma") return skip_line(t, "pragma");
      if (t.text == "{") {
        auto s = make(Stmt::Scope, t);
        s->body = block();
        return s;
      }
      if (t.text == "$") return gate_call();
      fail(t, "expected a statement, found " + describe(t));
    }
    if (t.kind != Tok::Identifier) fail(t, "expected a statement, found " + describe(t));
    const std::string& w = t.text;
    if (w == "pragma") return skip_line(t, "pragma");
    if (w == "OPENQASM") fail(t, "the 'OPENQASM' header must be the first statement");
    if (w == "include") return include();
    if (w == "qreg" || w == "creg") return old_register();
    if (w == "const" || w == "input" || w == "output") return declaration();
    if (kTypeWords.count(w) && !(w == "bit" && false)) return declaration();
    if (w == "let") return alias();
    if (w == "gate") return gate_definition();
    if (w == "opaque") fail(t, "'opaque' is OpenQASM 2.0; OpenQASM 3 declares gates without a body with 'extern' or 'defcal'");
    if (w == "def") return subroutine();
    if (w == "extern") return extern_declaration();
    if (w == "if") return if_statement();
    if (w == "for") return for_statement();
    if (w == "while") return while_statement();
    if (w == "switch") return switch_statement();
    if (w == "break" || w == "continue" || w == "end") {
      next();
      expect(";");
      // classical.rst: break and continue act on the closest enclosing for or while loop (a
      // switch is not one), and outside a loop they are errors, also where they never run.
      if (w != "end" && loop_depth_ == 0)
        fail(t, "'" + w + "' is only allowed inside a 'for' or 'while' loop" +
                    (def_ ? " (subroutine '" + def_->name + "' has none around it)" : std::string()));
      return make(w == "break" ? Stmt::Break : w == "continue" ? Stmt::Continue : Stmt::End, t);
    }
    if (w == "return") {
      next();
      auto s = make(Stmt::Return, t);
      if (!is_symbol(";")) s->value = is_word("measure") ? measure_expression() : expression();
      expect(";");
      if (def_ && s->value && def_->return_type.base == ast::Type::None)
        fail(s->value->pos, "subroutine '" + def_->name + "' has no return type, so 'return' takes no value");
      if (def_ && !s->value && def_->return_type.base != ast::Type::None)
        fail(t, "subroutine '" + def_->name + "' has a return type, so 'return' needs a value");
      return s;
    }
    if (w == "else") fail(t, "'else' without an 'if' before it");
    if ((w == "case" || w == "default") && !(peek(1).kind == Tok::Symbol && is_assign_op(peek(1).text)))
      fail(t, "'" + w + "' is only allowed inside a 'switch'");
    if (w == "box") {
      next();
      auto s = make(Stmt::Box, t);
      if (accept("[")) {
        s->value = expression();
        expect("]");
      }
      s->body = block();
      return s;
    }
    if (w == "delay") {
      next();
      auto s = make(Stmt::Delay, t);
      expect("[");
      s->params.push_back(expression());
      expect("]");
      if (!is_symbol(";")) s->args = operand_list();
      expect(";");
      return s;
    }
    if (w == "measure") {
      next();
      auto s = make(Stmt::MeasureArrow, t);
      s->args.push_back(operand());
      if (accept("->")) s->target = postfix();
      expect(";");
      return s;
    }
    if (w == "reset") {
      next();
      auto s = make(Stmt::Reset, t);
      s->args.push_back(operand());
      expect(";");
      return s;
    }
    if (w == "barrier") {
      next();
      auto s = make(Stmt::Barrier, t);
      if (!is_symbol(";")) s->args = operand_list();
      expect(";");
      return s;
    }
    if (w == "defcalgrammar") {
      next();
      auto s = make(Stmt::Ignored, t);
      s->name = w;
      while (!at_end() && !is_symbol(";")) next();
      expect(";");
      return s;
    }
    if (w == "defcal" || w == "cal") return skip_calibration(t);
    // Assignment: name = ..., name[i] = ..., name += ...
    if (peek(1).kind == Tok::Symbol && (peek(1).text == "[" || is_assign_op(peek(1).text))) return assignment();
    if (peek(1).kind == Tok::Symbol && peek(1).text == "(" && w != "gphase") {
      // f(x); is a subroutine call, g(x) q; a gate call.
      const std::size_t close = matching(pos_ + 1);
      if (close + 1 < tokens_.size() && tokens_[close + 1].kind == Tok::Symbol && tokens_[close + 1].text == ";") {
        auto s = make(Stmt::ExprStmt, t);
        s->value = expression();
        expect(";");
        return s;
      }
    }
    return gate_call();
  }

  static bool is_assign_op(const std::string& s) {
    static const std::set<std::string, std::less<>> ops = {"=",  "+=", "-=", "*=", "/=", "%=",
                                                          "&=", "|=", "^=", "<<=", ">>=", "**="};
    return ops.count(s) != 0;
  }

  // Index of the token closing the bracket at `open`, or the last token.
  std::size_t matching(std::size_t open) const {
    int depth = 0;
    for (std::size_t i = open; i < tokens_.size(); ++i) {
      const Token& t = tokens_[i];
      if (t.kind != Tok::Symbol) continue;
      if (t.text == "(" || t.text == "[" || t.text == "{") ++depth;
      if (t.text == ")" || t.text == "]" || t.text == "}")
        if (--depth == 0) return i;
      if (t.text == ";" && depth <= 1 && i > open) return i;
    }
    return tokens_.size() - 1;
  }

  StmtPtr skip_line(const Token& t, const char* what) {
    auto s = make(Stmt::Ignored, t);
    s->name = what;
    const std::size_t line = t.line;
    while (!at_end() && peek().line == line) next();
    return s;
  }

  StmtPtr skip_calibration(const Token& t) {
    auto s = make(Stmt::Ignored, t);
    s->name = t.text;
    next();
    while (!at_end() && !is_symbol("{") && !is_symbol(";")) next();
    if (accept(";")) return s;
    if (at_end()) fail(peek(), "expected '{' after '" + t.text + "', found end of file");
    int depth = 0;
    do {
      if (is_symbol("{")) ++depth;
      if (is_symbol("}")) --depth;
      next();
    } while (depth > 0 && !at_end());
    if (depth > 0) fail(peek(), "expected '}' to close '" + t.text + "', found end of file");
    return s;
  }

  StmtPtr include() {
    const Token kw = next();
    const Token name = peek();
    if (name.kind != Tok::String) fail(name, "expected a file name in quotes after 'include', found " + describe(name));
    next();
    expect(";");
    auto s = make(Stmt::Include, kw);
    s->name = name.text;
    s->pos = pos_of(name);
    return s;
  }

  StmtPtr old_register() {
    const Token kw = next();
    auto s = make(Stmt::OldReg, kw);
    s->type.base = kw.text == "qreg" ? ast::Type::Qubit : ast::Type::Bit;
    s->type.pos = pos_of(kw);
    const Token name = expect_identifier(kw.text == "qreg" ? "a quantum register name" : "a classical register name");
    s->name = name.text;
    if (accept("[")) {
      s->type.sized = true;
      s->type.width = expression();
      expect("]");
    }
    expect(";");
    return s;
  }

  ast::Type type() {
    const Token t = peek();
    if (t.kind != Tok::Identifier || !kTypeWords.count(t.text)) fail(t, "expected a type, found " + describe(t));
    next();
    ast::Type ty;
    ty.pos = pos_of(t);
    static const std::pair<const char*, ast::Type::Base> names[] = {
        {"bool", ast::Type::Bool},         {"bit", ast::Type::Bit},         {"int", ast::Type::Int},
        {"uint", ast::Type::Uint},         {"float", ast::Type::Float},     {"angle", ast::Type::Angle},
        {"complex", ast::Type::Complex},   {"duration", ast::Type::Duration}, {"stretch", ast::Type::Stretch},
        {"qubit", ast::Type::Qubit},       {"array", ast::Type::Array}};
    for (const auto& [n, b] : names)
      if (t.text == n) ty.base = b;
    if (is_symbol("[")) {
      const Token open = next();
      if (ty.base == ast::Type::Complex || ty.base == ast::Type::Array) {
        // complex[float[64]], array[int[8], 4]: skipped here, refused by the semantics.
        pos_ = matching(pos_ - 1);
        expect("]");
        ty.sized = true;
        return ty;
      }
      ty.sized = true;
      ty.width = expression();
      expect("]");
      (void)open;
    }
    return ty;
  }

  StmtPtr declaration() {
    const Token first = peek();
    auto s = make(Stmt::Decl, first);
    if (accept_word("const")) s->is_const = true;
    else if (accept_word("input")) s->is_input = true;
    else if (accept_word("output")) s->is_output = true;
    s->type = type();
    const Token name = expect_identifier("a name to declare");
    s->name = name.text;
    if (accept("=")) {
      if (s->type.base == ast::Type::Array || s->type.base == ast::Type::Complex) {
        // Not read (the semantics refuses the type by name): skip `{1, 2}`, `2.5 + 3.5im`.
        while (!at_end() && !is_symbol(";")) {
          if (is_symbol("{") || is_symbol("(") || is_symbol("[")) pos_ = matching(pos_);
          if (!is_symbol(";")) next();
        }
      } else {
        s->value = is_word("measure") ? measure_expression() : expression();
      }
    }
    expect(";");
    return s;
  }

  StmtPtr alias() {
    const Token kw = next();
    auto s = make(Stmt::Alias, kw);
    s->name = expect_identifier("a name after 'let'").text;
    expect("=");
    ExprPtr e = operand();
    while (is_symbol("++")) {
      const Token op = next();
      auto c = node(Expr::Concat, op);
      c->args.push_back(std::move(e));
      c->args.push_back(operand());
      e = std::move(c);
    }
    s->value = std::move(e);
    expect(";");
    return s;
  }

  StmtPtr assignment() {
    const Token first = peek();
    auto s = make(Stmt::Assign, first);
    s->target = postfix();
    const Token op = peek();
    if (op.kind != Tok::Symbol || !is_assign_op(op.text)) fail(op, "expected '=' or a compound assignment, found " + describe(op));
    next();
    s->op = op.text;
    s->value = is_word("measure") ? measure_expression() : expression();
    expect(";");
    return s;
  }

  ExprPtr measure_expression() {
    const Token kw = next();
    auto e = node(Expr::Measure, kw);
    e->args.push_back(operand());
    return e;
  }

  std::vector<ast::Modifier> modifiers() {
    std::vector<ast::Modifier> mods;
    while (peek().kind == Tok::Identifier &&
           (peek().text == "ctrl" || peek().text == "negctrl" || peek().text == "inv" || peek().text == "pow") &&
           peek(1).kind == Tok::Symbol && (peek(1).text == "@" || peek(1).text == "(")) {
      const Token m = next();
      ast::Modifier mod;
      mod.pos = pos_of(m);
      mod.kind = m.text == "ctrl" ? ast::Modifier::Ctrl
                 : m.text == "negctrl" ? ast::Modifier::NegCtrl
                 : m.text == "inv"     ? ast::Modifier::Inv
                                       : ast::Modifier::Pow;
      if (accept("(")) {
        if (mod.kind == ast::Modifier::Inv) fail(tokens_[pos_ - 1], "'inv' takes no argument");
        mod.arg = expression();
        expect(")");
      } else if (mod.kind == ast::Modifier::Pow) {
        fail(peek(), "expected '(' after 'pow', found " + describe(peek()));
      }
      expect("@");
      mods.push_back(std::move(mod));
    }
    return mods;
  }

  StmtPtr gate_call() {
    const Token first = peek();
    auto mods = modifiers();
    const Token name = peek();
    if (name.kind != Tok::Identifier) fail(name, "expected a gate name, found " + describe(name));
    next();
    auto s = make(name.text == "gphase" ? Stmt::GPhase : Stmt::GateCall, first);
    s->name = name.text;
    s->modifiers = std::move(mods);
    if (accept("(")) {
      if (!is_symbol(")")) {
        do s->params.push_back(expression());
        while (accept(","));
      }
      expect(")");
    }
    if (!is_symbol(";")) s->args = operand_list();
    expect(";");
    // Position of the call: its name (modifiers are reported at their own positions).
    s->pos = pos_of(name);
    return s;
  }

  std::vector<ExprPtr> operand_list() {
    std::vector<ExprPtr> out;
    do out.push_back(operand());
    while (accept(","));
    return out;
  }

  // A qubit or bit operand: name, $n, name[index].
  ExprPtr operand() {
    const Token t = peek();
    if (is_symbol("$")) {
      next();
      const Token n = peek();
      if (n.kind != Tok::Integer) fail(n, "expected a hardware qubit number after '$', found " + describe(n));
      next();
      auto e = node(Expr::Name, t);
      e->text = "$" + n.text;
      return e;
    }
    if (t.kind != Tok::Identifier) fail(t, "expected a qubit or register, found " + describe(t));
    next();
    auto e = node(Expr::Name, t);
    e->text = t.text;
    return index_suffix(std::move(e), 0);
  }

  StmtPtr gate_definition() {
    const Token kw = next();
    auto s = make(Stmt::GateDef, kw);
    const Token name = expect_identifier("a gate name");
    s->name = name.text;
    s->pos = pos_of(name);
    if (accept("(")) {
      if (!is_symbol(")")) {
        do {
          const Token p = expect_identifier("a parameter name");
          s->gate_params.push_back({{}, p.text, pos_of(p)});
        } while (accept(","));
      }
      expect(")");
    }
    if (!is_symbol("{")) {
      do {
        const Token q = expect_identifier("a qubit argument name");
        s->qubit_args.push_back({{}, q.text, pos_of(q)});
      } while (accept(","));
    }
    BodyOf body(*this, nullptr);
    s->body = block();
    return s;
  }

  // (type name, qubit q, qubit[2] r, ...) for def; names optional for extern.
  std::vector<ast::Param> typed_params(bool names_required) {
    std::vector<ast::Param> out;
    expect("(");
    if (!is_symbol(")")) {
      do {
        ast::Param p;
        p.pos = pos_of(peek());
        if (accept_word("readonly") || accept_word("mutable")) {
          p.type.base = ast::Type::Array;
          p.type.pos = p.pos;
          type();
        } else if (is_word("qreg") || is_word("creg")) {
          const Token k = next();
          p.type.base = k.text == "qreg" ? ast::Type::Qubit : ast::Type::Bit;
          p.type.pos = pos_of(k);
        } else {
          p.type = type();
        }
        if (names_required || peek().kind == Tok::Identifier) {
          const Token n = expect_identifier("an argument name");
          p.name = n.text;
          p.pos = pos_of(n);
          if (accept("[")) {  // qreg q[2] style
            p.type.sized = true;
            p.type.width = expression();
            expect("]");
          }
        }
        out.push_back(std::move(p));
      } while (accept(","));
    }
    expect(")");
    return out;
  }

  StmtPtr subroutine() {
    const Token kw = next();
    auto s = make(Stmt::Def, kw);
    const Token name = expect_identifier("a subroutine name");
    s->name = name.text;
    s->pos = pos_of(name);
    s->def_params = typed_params(true);
    if (accept("->")) s->return_type = type();
    BodyOf body(*this, s.get());
    s->body = block();
    return s;
  }

  StmtPtr extern_declaration() {
    const Token kw = next();
    auto s = make(Stmt::Extern, kw);
    const Token name = expect_identifier("a function name");
    s->name = name.text;
    s->pos = pos_of(name);
    s->def_params = typed_params(false);
    if (accept("->")) s->return_type = type();
    expect(";");
    return s;
  }

  // A braced block, or a single statement where the grammar allows one.
  ast::Block body_or_statement() {
    if (is_symbol("{")) return block();
    ast::Block b;
    if (auto s = statement()) b.push_back(std::move(s));
    return b;
  }

  ast::Block block() {
    const Token open = peek();
    expect("{");
    ast::Block b;
    while (!is_symbol("}")) {
      if (at_end()) fail(peek(), "expected '}' to close the block opened at " + std::to_string(open.line) + ":" +
                                     std::to_string(open.column) + ", found end of file");
      if (auto s = statement_with_recovery()) b.push_back(std::move(s));
    }
    next();
    return b;
  }

  StmtPtr if_statement() {
    const Token kw = next();
    auto s = make(Stmt::If, kw);
    expect("(");
    s->value = expression();
    expect(")");
    s->body = body_or_statement();
    if (accept_word("else")) s->else_body = body_or_statement();
    return s;
  }

  StmtPtr while_statement() {
    const Token kw = next();
    auto s = make(Stmt::While, kw);
    expect("(");
    s->value = expression();
    expect(")");
    s->body = loop_body();
    return s;
  }

  StmtPtr for_statement() {
    const Token kw = next();
    auto s = make(Stmt::For, kw);
    if (peek().kind == Tok::Identifier && kTypeWords.count(peek().text)) s->type = type();
    s->name = expect_identifier("a loop variable").text;
    if (!accept_word("in")) fail(peek(), "expected 'in' after the loop variable, found " + describe(peek()));
    s->value = is_symbol("[") || is_symbol("{") ? index_set("'in'") : postfix();
    s->body = loop_body();
    return s;
  }

  StmtPtr switch_statement() {
    const Token kw = next();
    auto s = make(Stmt::Switch, kw);
    expect("(");
    s->value = expression();
    expect(")");
    expect("{");
    while (!accept("}")) {
      const Token c = peek();
      ast::Case k;
      k.pos = pos_of(c);
      if (accept_word("case")) {
        do k.labels.push_back(expression());
        while (accept(","));
      } else if (!accept_word("default")) {
        fail(c, "expected 'case', 'default' or '}' in 'switch', found " + describe(c));
      }
      k.body = block();
      s->cases.push_back(std::move(k));
    }
    if (std::none_of(s->cases.begin(), s->cases.end(), [](const ast::Case& k) { return !k.labels.empty(); }))
      record(Failure{error_at(kw, "'switch' needs at least one 'case'")});
    return s;
  }

  // -------------------------------------------------------------------------------------------
  // Expressions: precedence climbing over the binary operators, then unary, power, postfix.

  ExprPtr node(Expr::Kind k, const Token& at) {
    auto e = std::make_unique<Expr>();
    e->kind = k;
    e->pos = pos_of(at);
    return e;
  }

  // ** is not taken here: it binds tighter than unary minus (unary()).
  static int precedence(const Token& t) {
    if (t.kind == Tok::Identifier && t.text == "in") return ast::binary_precedence("<");
    if (t.kind != Tok::Symbol || t.text == "**") return -1;
    return ast::binary_precedence(t.text);
  }

  void enter(const Token& at) {
    if (++depth_ > limits_.max_expression_depth)
      fail(at, "expression is nested deeper than " + std::to_string(limits_.max_expression_depth) + " levels");
  }
  ExprPtr expression() {
    const int saved = depth_;
    ExprPtr e = binary(1);
    depth_ = saved;
    // The grammar has '++' in alias expressions only (classical arrays, its other use, are not
    // supported): say so instead of "expected ';'".
    if (is_symbol("++"))
      fail(peek(), "register concatenation '++' is only supported in a 'let' alias (let ab = a ++ b;), not as a value");
    return e;
  }

  // A chain `a + b - c ...` is built in a loop into a left-leaning tree; a long chain is not
  // nesting (the semantics walks the left spine in a loop too), so only real nesting counts.
  ExprPtr binary(int min_prec) {
    ExprPtr lhs = unary();
    while (true) {
      const int p = precedence(peek());
      if (p < min_prec) break;
      const Token op = next();
      if (op.kind == Tok::Identifier) {  // `i in {0, 3}`, `i in [0:2:8]`: binds like a comparison
        auto e = node(Expr::In, op);
        e->args.push_back(std::move(lhs));
        e->args.push_back(index_set("'in'"));
        lhs = std::move(e);
        continue;
      }
      ExprPtr rhs = binary(p + 1);
      auto e = node(Expr::Binary, op);
      e->text = op.text;
      e->args.push_back(std::move(lhs));
      e->args.push_back(std::move(rhs));
      lhs = std::move(e);
    }
    return lhs;
  }

  ExprPtr unary() {
    const Token t = peek();
    enter(t);
    Leave leave{depth_};
    if (is_symbol("-") || is_symbol("!") || is_symbol("~")) {
      next();
      auto e = node(Expr::Unary, t);
      e->text = t.text;
      e->args.push_back(unary());
      return e;
    }
    if (is_symbol("+")) {
      next();
      return unary();
    }
    ExprPtr base = postfix();
    if (is_symbol("**")) {
      const Token op = next();
      auto e = node(Expr::Binary, op);
      e->text = "**";
      e->args.push_back(std::move(base));
      e->args.push_back(unary());  // right associative, binds tighter than unary minus on its left
      return e;
    }
    return base;
  }

  ExprPtr postfix() {
    ExprPtr e = primary();
    return index_suffix(std::move(e), 0);
  }

  ExprPtr index_suffix(ExprPtr e, int) {
    while (is_symbol("[")) {
      const Token open = next();
      auto ix = node(Expr::Index, open);
      ix->pos = e->pos;  // an indexed operand is reported where its name is
      ix->args.push_back(std::move(e));
      if (is_symbol("{")) {
        ix->args.push_back(set());
      } else {
        do ix->args.push_back(range_or_expression(open));
        while (accept(","));
      }
      expect("]");
      e = std::move(ix);
    }
    return e;
  }

  // a, a:b, a:s:b, :, a:, :b
  ExprPtr range_or_expression(const Token& at) {
    ExprPtr first;
    if (!is_symbol(":")) first = expression();
    if (!is_symbol(":")) {
      if (!first) fail(peek(), "expected an index, found " + describe(peek()));
      return first;
    }
    auto r = node(Expr::Range, at);
    next();
    ExprPtr second, third;
    if (!is_symbol("]") && !is_symbol(":") && !is_symbol(",")) second = expression();
    if (accept(":")) {
      if (!is_symbol("]") && !is_symbol(",")) third = expression();
      r->args.push_back(std::move(first));
      r->args.push_back(std::move(second));
      r->args.push_back(std::move(third));
    } else {
      r->args.push_back(std::move(first));
      r->args.push_back(nullptr);
      r->args.push_back(std::move(second));
    }
    return r;
  }

  // A set {a, b, ...} or a range in brackets [a:b], [a:s:b] (after `what`).
  ExprPtr index_set(const std::string& what) {
    if (is_symbol("{")) return set();
    if (!is_symbol("["))
      fail(peek(), "expected a set {a, b, ...} or a range [start:stop] after " + what + ", found " + describe(peek()));
    const Token open = next();
    ExprPtr r = range_or_expression(open);
    if (r->kind != Expr::Range) fail(open, "expected a range [start:stop] or [start:step:stop] after " + what);
    expect("]");
    return r;
  }

  ExprPtr set() {
    const Token open = next();
    auto e = node(Expr::Set, open);
    if (!is_symbol("}")) {
      do e->args.push_back(expression());
      while (accept(","));
    }
    expect("}");
    return e;
  }

  ExprPtr primary() {
    const Token t = peek();
    if (t.kind == Tok::Bad) fail(t, t.text);
    if ((t.kind == Tok::Integer || t.kind == Tok::Real) && peek(1).kind == Tok::Identifier && peek(1).text == "im")
      fail(t, "imaginary number '" + t.text + " im' is not supported (qlasim has no complex values)");
    if (t.kind == Tok::Integer) {
      next();
      auto e = node(Expr::Int, t);
      e->text = t.text;
      e->value = integer_value(t);
      return e;
    }
    if (t.kind == Tok::Real) {
      next();
      auto e = node(Expr::Real, t);
      e->text = t.text;
      return e;
    }
    if (t.kind == Tok::Timing) {
      next();
      auto e = node(Expr::Timing, t);
      e->text = t.text;
      return e;
    }
    if (t.kind == Tok::String) {
      next();
      for (char c : t.text)
        if (c != '0' && c != '1' && c != '_') fail(t, "expected a bit string of 0 and 1, found \"" + t.text + "\"");
      auto e = node(Expr::BitString, t);
      for (char c : t.text)
        if (c != '_') e->text += c;
      if (e->text.empty()) fail(t, "empty bit string");
      return e;
    }
    if (t.kind == Tok::Symbol && t.text == "(") {
      next();
      ExprPtr e = binary(1);
      expect(")");
      return e;
    }
    if (t.kind == Tok::Symbol && t.text == "$") return operand();
    if (t.kind != Tok::Identifier) fail(t, "expected an expression, found " + describe(t));
    if (t.text == "true" || t.text == "false") {
      next();
      auto e = node(Expr::Bool, t);
      e->value = t.text == "true";
      return e;
    }
    if (t.text == "measure") return measure_expression();
    if (t.text == "durationof")
      fail(t, "'durationof' is not supported (timing has no effect on an ideal simulator, so qlasim keeps no durations)");
    if (kTypeWords.count(t.text)) {
      auto e = node(Expr::Cast, t);
      e->cast = std::make_unique<ast::Type>(type());
      expect("(");
      e->args.push_back(binary(1));
      expect(")");
      return e;
    }
    next();
    if (is_symbol("(")) {
      next();
      auto e = node(Expr::Call, t);
      e->text = t.text;
      if (!is_symbol(")")) {
        do e->args.push_back(binary(1));
        while (accept(","));
      }
      expect(")");
      return e;
    }
    auto e = node(Expr::Name, t);
    e->text = t.text;
    return e;
  }

  // Decimal, 0x.., 0o.., 0b... An integer literal is of an integer type (C99's rule, which the spec
  // follows: the first of int, uint that holds it), and qlasim's integers have 64 bits, so a literal
  // past 2^64 - 1 has no type and is refused, also where a float is wanted (C refuses such a
  // constant too; "1e20" or "100000000000000000000.0" is the float).
  std::uint64_t integer_value(const Token& t) {
    int base = 10;
    std::size_t skip = 0;
    if (t.text.size() > 2 && t.text[0] == '0') {
      const char p = static_cast<char>(t.text[1] | 0x20);
      if (p == 'x') base = 16;
      if (p == 'o') base = 8;
      if (p == 'b') base = 2;
      if (base != 10) skip = 2;
    }
    std::uint64_t v = 0;
    const auto r = std::from_chars(t.text.data() + skip, t.text.data() + t.text.size(), v, base);
    if (r.ec == std::errc::result_out_of_range)
      fail(t, "integer literal '" + (t.text.size() > 40 ? t.text.substr(0, 40) + "..." : t.text) +
                  "' is out of range: integers have at most 64 bits, allowed 0..18446744073709551615; write a float "
                  "with a decimal point or an exponent");
    if (r.ec != std::errc() || r.ptr != t.text.data() + t.text.size()) fail(t, "malformed number '" + t.text + "'");
    return v;
  }

  // -------------------------------------------------------------------------------------------
  // Token helpers.

  ast::Pos pos_of(const Token& t) const { return {index_, t.line, t.column}; }
  ParseError error_at(const Token& t, const std::string& message) const {
    return ParseError(file_, t.line, t.column, t.kind == Tok::Bad ? t.text : message);
  }
  [[noreturn]] void fail(const Token& t, const std::string& message) const { throw Failure{error_at(t, message)}; }
  [[noreturn]] void fail(const ast::Pos& p, const std::string& message) const {
    throw Failure{ParseError(file_, p.line, p.column, message)};
  }
  // The body being read: loops around the statement (in this subroutine or gate, or at the
  // top level) and the subroutine it is in, for the checks of break, continue and return.
  struct BodyOf {
    Parser3& p;
    int loops;
    const Stmt* def;
    BodyOf(Parser3& in, const Stmt* d) : p(in), loops(in.loop_depth_), def(in.def_) {
      p.loop_depth_ = 0;
      p.def_ = d;
    }
    ~BodyOf() {
      p.loop_depth_ = loops;
      p.def_ = def;
    }
  };
  ast::Block loop_body() {
    ++loop_depth_;
    Leave leave{loop_depth_};
    return body_or_statement();
  }

  int index_;
  std::string file_;
  const Limits& limits_;
  std::vector<ParseError>& errors_;
  int depth_ = 0;
  int nesting_ = 0;  // statements inside statements (blocks, if, for, ...)
  int loop_depth_ = 0;
  const Stmt* def_ = nullptr;
};

}  // namespace

ast::File parse_syntax(std::string_view text, int index, const std::string& filename, const Limits& limits,
                       std::vector<ParseError>& errors) {
  return Parser3(text, index, filename, limits, errors).run();
}

std::string declared_version(std::string_view text) {
  // Reads `OPENQASM <number>`, skipping what the lexer skips before and between the two: a
  // byte-order mark (at the start), white space and comments (a // comment ends at "\n", "\r\n" or
  // a lone "\r"), so that the reader chosen here reads the same header.
  std::size_t i = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;
  const auto skip = [&] {
    while (i < text.size()) {
      const char c = text[i];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
        ++i;
      } else if (text.substr(i, 2) == "//") {
        while (i < text.size() && text[i] != '\n' && text[i] != '\r') ++i;
      } else if (text.substr(i, 2) == "/*") {
        const std::size_t e = text.find("*/", i + 2);
        if (e == std::string_view::npos) return false;
        i = e + 2;
      } else {
        break;
      }
    }
    return true;
  };
  if (!skip() || text.substr(i, 8) != "OPENQASM") return "";
  i += 8;
  if (!skip()) return "";
  std::size_t j = i;
  while (j < text.size() && (std::isdigit(static_cast<unsigned char>(text[j])) || text[j] == '.')) ++j;
  return std::string(text.substr(i, j - i));
}

int reader_version(std::string_view text) {
  const std::string v = declared_version(text);
  return v == "2.0" || v == "2" ? 2 : 3;
}

}  // namespace qlasim::qasm::detail
