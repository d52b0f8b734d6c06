#pragma once
// The OpenQASM 3 syntax tree (internal to circuit/qasm): what parser3.cpp builds and
// the semantic pass (semantics*.cpp) interprets. Every node carries the position of its first token. Nodes are plain
// structs with one `kind` and the fields that kind uses; the comments say which.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qlasim::qasm::ast {

struct Pos {
  int file = 0;  // index into the front end's file table
  std::uint32_t line = 1, column = 1;  // 12 bytes in all: every node has one (Token's 32-bit positions)
};

struct Expr;
using ExprPtr = std::unique_ptr<Expr>;
struct Stmt;
using StmtPtr = std::unique_ptr<Stmt>;
using Block = std::vector<StmtPtr>;

// A type as written: `int[8]`, `float`, `bit[n]`, `qubit[4]`, `angle[16]`, `duration`, ...
struct Type {
  enum Base { None, Bool, Bit, Int, Uint, Float, Angle, Complex, Duration, Stretch, Qubit, Array } base = None;
  ExprPtr width;        // [n] when given (Bit, Int, Uint, Float, Angle, Qubit)
  bool sized = false;   // written with [..] (bit[1] is a register, bit is a scalar)
  Pos pos;
};

struct Expr {
  enum Kind {
    Int,        // text: digits (any base already decoded in `value`)
    Real,       // number: text
    Bool,       // value 0/1
    BitString,  // text: "0101" (most significant first)
    Timing,     // text: "100ns" (durations; refused or ignored where used)
    Name,       // text: identifier, or "$3" for a hardware qubit
    Unary,      // text: "-", "!", "~"; args[0]
    Binary,     // text: operator; args[0], args[1]
    Index,      // args[0] base; args[1..] one index each (expression, Range or Set)
    Range,      // args[0] start, args[1] step, args[2] stop; any may be null
    Set,        // args: elements of {a, b, ...}
    Call,       // text: function name; args: arguments
    Cast,       // type; args[0]
    Measure,    // args[0]: the qubit operand
    Concat,     // args[0] ++ args[1]
    In,         // args[0] in args[1]: membership of an integer in an index set (a Set or a Range)
  } kind = Int;
  Pos pos;
  std::string text;
  std::uint64_t value = 0;
  std::unique_ptr<Type> cast;  // Cast: the type (a pointer: most nodes are not casts, and a Type is 48 bytes)
  std::vector<ExprPtr> args;

  Expr() = default;
  Expr(const Expr&) = delete;
  Expr& operator=(const Expr&) = delete;
  // Iterative, so that a long operator chain (a deep left spine) does not recurse.
  ~Expr() {
    std::vector<ExprPtr> pending;
    auto take = [&](Expr& e) {
      for (auto& a : e.args)
        if (a) pending.push_back(std::move(a));
      if (e.cast && e.cast->width) pending.push_back(std::move(e.cast->width));
    };
    take(*this);
    while (!pending.empty()) {
      ExprPtr e = std::move(pending.back());
      pending.pop_back();
      take(*e);
    }
  }
};

// ctrl @, negctrl @, inv @, pow(k) @; `arg` is the count (ctrl/negctrl, may be null) or exponent.
struct Modifier {
  enum Kind { Ctrl, NegCtrl, Inv, Pow } kind = Ctrl;
  ExprPtr arg;
  Pos pos;
};

// A typed argument of a def, or a gate parameter (type None).
struct Param {
  Type type;
  std::string name;
  Pos pos;
};

struct Case {
  std::vector<ExprPtr> labels;  // empty: default
  Block body;
  Pos pos;
};

struct Stmt {
  enum Kind {
    Include,     // name: file
    Decl,        // type, name, value (init, may be null); is_const / is_input / is_output
    OldReg,      // qreg/creg: name, type (Qubit or Bit, sized), old-style
    Alias,       // let name = value;
    Assign,      // target = value; op: "=", "+=", ...; value may be a Measure expression
    MeasureArrow,// measure args[0] -> target (target may be null: `measure q;`)
    GateCall,    // name, modifiers, params (classical), args (qubit operands)
    GPhase,      // modifiers, params[0], args (qubits, usually none)
    Reset,       // args[0]
    Barrier,     // args (empty: all)
    Delay,       // params[0] duration, args
    GateDef,     // name, gate_params, qubit_args, body
    Def,         // name, def_params, return_type (base None: no value), body
    Extern,      // name, def_params, return_type
    If,          // value: condition, body, else_body
    For,         // loop_type, name (variable), value: Range / Set / expression, body
    While,       // value: condition, body
    Break, Continue, End,
    Return,      // value (may be null)
    Switch,      // value, cases
    Scope,       // { body }
    Box,         // body
    ExprStmt,    // value (a call)
    Ignored,     // what: pragma, annotation, defcal, cal, defcalgrammar (text says which)
  } kind = Ignored;
  Pos pos;
  std::string name;
  std::string op;
  Type type;
  bool is_const = false, is_input = false, is_output = false;
  ExprPtr target;
  ExprPtr value;
  std::vector<Modifier> modifiers;
  std::vector<ExprPtr> params;
  std::vector<ExprPtr> args;
  std::vector<Param> gate_params;
  std::vector<Param> qubit_args;
  std::vector<Param> def_params;
  Type return_type;
  Block body, else_body;
  std::vector<Case> cases;
};

// How tightly a binary operator binds, loosest first: || 1, && 2, | 3, ^ 4, & 5, == != 6,
// < <= > >= 7, << >> 8, + - 9, * / % 10, ** 11 (right associative); -1 for anything else.
inline int binary_precedence(std::string_view op) {
  static constexpr std::pair<std::string_view, int> table[] = {
      {"||", 1}, {"&&", 2}, {"|", 3},  {"^", 4},  {"&", 5},  {"==", 6}, {"!=", 6}, {"<", 7},  {"<=", 7}, {">", 7},
      {">=", 7}, {"<<", 8}, {">>", 8}, {"+", 9},  {"-", 9},  {"*", 10}, {"/", 10}, {"%", 10}, {"**", 11}};
  for (const auto& [s, p] : table)
    if (op == s) return p;
  return -1;
}

struct File {
  int index = 0;
  std::string version;  // "2.0", "3", "3.0", "" (no header)
  Pos version_pos;
  Block statements;
};

}  // namespace qlasim::qasm::ast
