// OpenQASM 3 semantics: name resolution over the whole program, before it runs. Lowering and
// running see only the code that runs (a branch never taken, a subroutine never called, the rest
// of a program after its first run-time construct is reached shot by shot only), but whether a
// name is declared does not depend on measured values: this pass reports every undefined gate,
// function and name wherever it stands, with the messages the interpreter gives.
//
// It is deliberately lenient where order or kind matter (the interpreter checks those when the
// code runs): a gate, a subroutine or any other top-level name counts as declared everywhere in
// the program (a subroutine's body runs when it is called, after later declarations). Names
// declared in blocks are declared from there to the end of the block. A declaration named like
// a gate defined or included before it is refused, as the interpreter refuses it.
#include "circuit/qasm/semantics_internal.hpp"

namespace qlasim::qasm::detail {
namespace {

class NameCheck {
 public:
  NameCheck(const Loaded& p, std::vector<ParseError>& errors) : p_(p), errors_(errors) {
    for (const auto& g : builtin_gates(3)) builtin_.insert(std::string(g.name));
    for (const auto& g : standard_library(3)) library_.insert(std::string(g.name));
    gates_ = builtin_;
    collect(p.files.front().statements);
  }

  void run() {
    scopes_.emplace_back();
    try {
      statements(p_.files.front().statements);
    } catch (const Full&) {
    }
  }

 private:
  struct Full {};  // max_errors reached

  // Gates, subroutines and every other top-level name, from the main file and its includes.
  void collect(const ast::Block& b) {
    for (const auto& s : b) {
      if (s->kind == Stmt::Include) {
        if (s->name == "stdgates.inc") {
          stdgates_ = true;
          gates_.insert(library_.begin(), library_.end());
        } else if (const auto it = p_.includes.find(s.get()); it != p_.includes.end()) {
          collect(p_.files[static_cast<std::size_t>(it->second)].statements);
        }
      }
      if (s->kind == Stmt::GateDef) gates_.insert(s->name);
      if (declares(*s)) globals_.insert(s->name);
    }
  }

  static bool declares(const Stmt& s) {
    return s.kind == Stmt::Decl || s.kind == Stmt::OldReg || s.kind == Stmt::Alias || s.kind == Stmt::GateDef ||
           s.kind == Stmt::Def || s.kind == Stmt::Extern;
  }

  void error(const ast::Pos& pos, const std::string& m) {
    errors_.emplace_back(p_.file_names[static_cast<std::size_t>(pos.file)], pos.line, pos.column, m);
    if (errors_.size() >= p_.limits.max_errors) throw Full{};
  }

  bool declared(const std::string& name) const {
    for (const auto& s : scopes_)
      if (s.count(name)) return true;
    return gates_.count(name) || globals_.count(name);
  }

  void statements(const ast::Block& b) {
    for (const auto& s : b) statement(*s);
  }
  void block(const ast::Block& b, const std::vector<std::string>& names = {}) {
    scopes_.emplace_back(names.begin(), names.end());
    statements(b);
    scopes_.pop_back();
  }

  void statement(const Stmt& s) {
    if (s.kind == Stmt::Ignored) return;
    if (s.kind == Stmt::Include) {
      if (s.name == "stdgates.inc") library_seen_ = true;
      if (const auto it = p_.includes.find(&s); it != p_.includes.end())
        statements(p_.files[static_cast<std::size_t>(it->second)].statements);
      return;
    }
    if (s.kind == Stmt::GateDef) gates_seen_.emplace(s.name, s.pos);
    else if (declares(s)) gate_named(s);
    if (s.kind == Stmt::GateCall && !declared(s.name))
      error(s.pos, "undefined gate '" + s.name + "'" + (stdgates_ ? "" : " (did you forget 'include \"stdgates.inc\";'?)"));
    // Every expression the statement holds, then what it declares and the blocks it opens.
    type(s.type);
    type(s.return_type);
    for (const auto& m : s.modifiers) expr(m.arg.get());
    expr(s.target.get());
    expr(s.value.get());
    for (const auto& e : s.params) expr(e.get());
    for (const auto& e : s.args) expr(e.get());
    for (const auto& c : s.cases)
      for (const auto& l : c.labels) expr(l.get());
    if (s.kind == Stmt::GateDef || s.kind == Stmt::Def) {
      std::vector<std::string> names;
      for (const auto* ps : {&s.gate_params, &s.qubit_args, &s.def_params})
        for (const auto& p : *ps) {
          type(p.type);
          names.push_back(p.name);
        }
      return block(s.body, names);
    }
    if (s.kind == Stmt::For) return block(s.body, {s.name});
    if (declares(s)) scopes_.back().insert(s.name);
    if (s.kind == Stmt::Extern) return;
    block(s.body);
    block(s.else_body);
    for (const auto& c : s.cases) block(c.body);
  }

  // A declaration named like a gate defined (or included) before it.
  void gate_named(const Stmt& s) {
    if (const auto g = gates_seen_.find(s.name); g != gates_seen_.end())
      return error(s.pos, Interpreter::gate_name_taken(s.name, "defined at " + p_.file_names[static_cast<std::size_t>(g->second.file)] + ":" +
                                                                  std::to_string(g->second.line) + ":" + std::to_string(g->second.column)));
    if (builtin_.count(s.name) || (library_seen_ && library_.count(s.name)))
      error(s.pos, Interpreter::gate_name_taken(s.name, library_seen_ ? "built in or from stdgates.inc" : "built in"));
  }

  void type(const ast::Type& t) { expr(t.width.get()); }

  // Iterative: an operator chain is a deep left spine.
  void expr(const Expr* root) {
    std::vector<const Expr*> pending{root};
    while (!pending.empty()) {
      const Expr* e = pending.back();
      pending.pop_back();
      if (!e) continue;
      if (e->kind == Expr::Name && !e->text.empty() && e->text[0] != '$' && !Interpreter::is_builtin_constant(e->text) &&
          !declared(e->text))
        error(e->pos, "undefined name '" + e->text + "'");
      if (e->kind == Expr::Call && !Interpreter::is_builtin_function(e->text) && !declared(e->text) && e->text != "sizeof" && e->text != "durationof" && e->text != "real" && e->text != "imag")
        error(e->pos, "undefined function '" + e->text + "'");
      if (e->cast) pending.push_back(e->cast->width.get());
      for (const auto& a : e->args) pending.push_back(a.get());
    }
  }

  const Loaded& p_;
  std::vector<ParseError>& errors_;
  std::set<std::string> gates_, globals_, builtin_, library_;
  std::map<std::string, ast::Pos> gates_seen_;  // user gates defined so far, in program order
  bool library_seen_ = false;                     // stdgates.inc included so far
  std::vector<std::set<std::string>> scopes_;
  bool stdgates_ = false;
};

}  // namespace

void check_names(const Loaded& program, std::vector<ParseError>& errors) {
  NameCheck(program, errors).run();
}

}  // namespace qlasim::qasm::detail
