// OpenQASM 3 text of a syntax tree: how `convert --to qasm3` writes a program with run-time
// classical control (loops, subroutines and conditions kept as written; include files other than
// stdgates.inc inlined, so the output stands alone).
#include <sstream>

#include "circuit/qasm/semantics.hpp"

namespace qlasim::qasm::detail {
namespace {

using ast::Expr;
using ast::Stmt;

class Printer {
 public:
  explicit Printer(const Loaded& p) : p_(p) {}

  std::string run() {
    out_ << "OPENQASM 3.0;\n";
    block(p_.files.front().statements, 0);
    return out_.str();
  }

 private:
  std::string type(const ast::Type& t) {
    static const char* names[] = {"", "bool", "bit", "int", "uint", "float", "angle", "complex", "duration", "stretch", "qubit", "array"};
    std::string s = names[static_cast<int>(t.base)];
    if (t.width) s += "[" + expr(*t.width) + "]";
    return s;
  }

  // Operands of a binary operator get parentheses only where precedence needs them, so a long
  // chain is written flat (and reads back flat).
  std::string operand(const Expr& e, int parent, bool right, bool right_assoc) {
    const std::string s = expr(e);
    if (e.kind != Expr::Binary) return s;
    const int p = ast::binary_precedence(e.text);
    const bool paren = right_assoc ? (right ? p < parent : p <= parent) : (right ? p <= parent : p < parent);
    return paren ? "(" + s + ")" : s;
  }

  std::string list(const std::vector<ast::ExprPtr>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + (v[i] ? expr(*v[i]) : std::string());
    return s;
  }

  std::string expr(const Expr& e) {
    switch (e.kind) {
      case Expr::Int:
      case Expr::Real:
      case Expr::Timing:
      case Expr::Name: return e.text;
      case Expr::Bool: return e.value ? "true" : "false";
      case Expr::BitString: return "\"" + e.text + "\"";
      case Expr::Unary: {
        const Expr& a = *e.args[0];
        const bool paren = a.kind == Expr::Binary || a.kind == Expr::Unary;
        return e.text + (paren ? "(" + expr(a) + ")" : expr(a));
      }
      case Expr::Binary: {
        const int p = ast::binary_precedence(e.text);
        const bool ra = e.text == "**";
        // The base of ** is a postfix expression in the grammar: parenthesise anything else.
        std::string l = operand(*e.args[0], p, false, ra);
        if (ra && e.args[0]->kind == Expr::Unary) l = "(" + l + ")";
        return l + " " + e.text + " " + operand(*e.args[1], p, true, ra);
      }
      case Expr::Index: {
        std::string s = expr(*e.args[0]) + "[";
        for (std::size_t i = 1; i < e.args.size(); ++i) s += (i > 1 ? ", " : "") + expr(*e.args[i]);
        return s + "]";
      }
      case Expr::Range: {
        auto part = [&](std::size_t i) { return e.args[i] ? expr(*e.args[i]) : std::string(); };
        return e.args[1] ? part(0) + ":" + part(1) + ":" + part(2) : part(0) + ":" + part(2);
      }
      case Expr::Set: return "{" + list(e.args) + "}";
      case Expr::Call: return e.text + "(" + list(e.args) + ")";
      case Expr::Cast: return type(*e.cast) + "(" + expr(*e.args[0]) + ")";
      case Expr::Measure: return "measure " + expr(*e.args[0]);
      case Expr::Concat: return expr(*e.args[0]) + " ++ " + expr(*e.args[1]);
      case Expr::In: {
        const Expr& set = *e.args[1];
        return "(" + expr(*e.args[0]) + " in " + (set.kind == Expr::Range ? "[" + expr(set) + "]" : expr(set)) + ")";
      }
    }
    return "";
  }

  std::string modifiers(const std::vector<ast::Modifier>& ms) {
    std::string s;
    for (const auto& m : ms) {
      static const char* names[] = {"ctrl", "negctrl", "inv", "pow"};
      s += names[static_cast<int>(m.kind)];
      if (m.arg) s += "(" + expr(*m.arg) + ")";
      s += " @ ";
    }
    return s;
  }

  std::string params(const std::vector<ast::Param>& ps, bool typed) {
    std::string s;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      s += i ? ", " : "";
      if (typed) s += type(ps[i].type) + (ps[i].name.empty() ? "" : " ");
      s += ps[i].name;
    }
    return s;
  }

  void braced(const ast::Block& b, int depth) {
    out_ << "{\n";
    block(b, depth + 1);
    out_ << std::string(static_cast<std::size_t>(2 * depth), ' ') << "}";
  }

  void block(const ast::Block& b, int depth) {
    for (const auto& s : b) statement(*s, depth);
  }

  void statement(const Stmt& s, int depth) {
    const std::string pad(static_cast<std::size_t>(2 * depth), ' ');
    if (s.kind == Stmt::Include && s.name != "stdgates.inc") {
      const auto it = p_.includes.find(&s);
      out_ << pad << "// include \"" << s.name << "\" (inlined)\n";
      if (it != p_.includes.end()) block(p_.files[static_cast<std::size_t>(it->second)].statements, depth);
      return;
    }
    if (s.kind == Stmt::Ignored) {
      out_ << pad << "// " << s.name << " (ignored by qlasim)\n";
      return;
    }
    out_ << pad;
    switch (s.kind) {
      case Stmt::Include: out_ << "include \"" << s.name << "\";"; break;
      case Stmt::Decl:
        out_ << (s.is_const ? "const " : s.is_input ? "input " : s.is_output ? "output " : "") << type(s.type) << " " << s.name;
        if (s.value) out_ << " = " << expr(*s.value);
        out_ << ";";
        break;
      case Stmt::OldReg:
        out_ << (s.type.base == ast::Type::Qubit ? "qreg " : "creg ") << s.name;
        if (s.type.width) out_ << "[" << expr(*s.type.width) << "]";
        out_ << ";";
        break;
      case Stmt::Alias: out_ << "let " << s.name << " = " << expr(*s.value) << ";"; break;
      case Stmt::Assign: out_ << expr(*s.target) << " " << s.op << " " << expr(*s.value) << ";"; break;
      case Stmt::MeasureArrow:
        out_ << "measure " << expr(*s.args[0]);
        if (s.target) out_ << " -> " << expr(*s.target);
        out_ << ";";
        break;
      case Stmt::GateCall:
      case Stmt::GPhase:
        out_ << modifiers(s.modifiers) << s.name;
        if (!s.params.empty() || s.kind == Stmt::GPhase) out_ << "(" << list(s.params) << ")";
        if (!s.args.empty()) out_ << " " << list(s.args);
        out_ << ";";
        break;
      case Stmt::Reset: out_ << "reset " << expr(*s.args[0]) << ";"; break;
      case Stmt::Barrier: out_ << "barrier" << (s.args.empty() ? "" : " " + list(s.args)) << ";"; break;
      case Stmt::Delay: out_ << "delay[" << expr(*s.params[0]) << "]" << (s.args.empty() ? "" : " " + list(s.args)) << ";"; break;
      case Stmt::GateDef:
        out_ << "gate " << s.name;
        if (!s.gate_params.empty()) out_ << "(" << params(s.gate_params, false) << ")";
        out_ << " " << params(s.qubit_args, false) << " ";
        braced(s.body, depth);
        break;
      case Stmt::Def:
        out_ << "def " << s.name << "(" << params(s.def_params, true) << ")";
        if (s.return_type.base != ast::Type::None) out_ << " -> " << type(s.return_type);
        out_ << " ";
        braced(s.body, depth);
        break;
      case Stmt::Extern:
        out_ << "extern " << s.name << "(" << params(s.def_params, true) << ")";
        if (s.return_type.base != ast::Type::None) out_ << " -> " << type(s.return_type);
        out_ << ";";
        break;
      case Stmt::If:
        out_ << "if (" << expr(*s.value) << ") ";
        braced(s.body, depth);
        if (!s.else_body.empty()) {
          out_ << " else ";
          braced(s.else_body, depth);
        }
        break;
      case Stmt::For:
        out_ << "for " << (s.type.base == ast::Type::None ? std::string("int") : type(s.type)) << " " << s.name << " in ";
        out_ << (s.value->kind == Expr::Range ? "[" + expr(*s.value) + "]" : expr(*s.value)) << " ";
        braced(s.body, depth);
        break;
      case Stmt::While:
        out_ << "while (" << expr(*s.value) << ") ";
        braced(s.body, depth);
        break;
      case Stmt::Break: out_ << "break;"; break;
      case Stmt::Continue: out_ << "continue;"; break;
      case Stmt::End: out_ << "end;"; break;
      case Stmt::Return: out_ << "return" << (s.value ? " " + expr(*s.value) : "") << ";"; break;
      case Stmt::Switch:
        out_ << "switch (" << expr(*s.value) << ") {\n";
        for (const auto& c : s.cases) {
          out_ << pad << "  " << (c.labels.empty() ? "default" : "case " + list(c.labels)) << " ";
          braced(c.body, depth + 1);
          out_ << "\n";
        }
        out_ << pad << "}";
        break;
      case Stmt::Scope: braced(s.body, depth); break;
      case Stmt::Box:
        out_ << "box" << (s.value ? "[" + expr(*s.value) + "]" : "") << " ";
        braced(s.body, depth);
        break;
      case Stmt::ExprStmt: out_ << expr(*s.value) << ";"; break;
      case Stmt::Ignored: break;
    }
    out_ << "\n";
  }

  const Loaded& p_;
  std::ostringstream out_;
};

}  // namespace

std::string print_program(const Loaded& program) { return Printer(program).run(); }

}  // namespace qlasim::qasm::detail
