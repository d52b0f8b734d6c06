#pragma once
// The OpenQASM 2.0 reader, internal to circuit/qasm (not installed): the Parser class and the
// structs it works on, with its members defined by concern in parser2*.cpp:
//
//  - parser2.cpp: reading files (read_source, read_program, detail::read_file, check_file_size),
//    ParseErrors, and the public entry points parse and parse_file, which hand OPENQASM 2.0 texts
//    to Parser and everything else to the 3.0 front end;
//  - parser2_program.cpp: a run over the program and its includes: the header, statement dispatch,
//    error recovery, include, building the circuit, and the token helpers (fail, parse_uint);
//  - parser2_statements.cpp: register declarations, operands, measure, reset, barrier, if;
//  - parser2_gates.cpp: gate definitions (library and user), gate calls and their expansion
//    through the definitions into qlasim gates;
//  - parser2_expressions.cpp: parameter expressions: parsing into trees and evaluating them.
//
// Statements are parsed and executed at once: a gate call expands through the gate definitions
// into qlasim gates, so the parser never builds a syntax tree for the program, only for the bodies
// of gate definitions. It reads OpenQASM 2.0 only: parse gives it the texts whose header says 2.0
// (reader_version, which finds the header where the lexer does) and every 3.0 text to the 3.0
// front end.
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "circuit/qasm/lexer.hpp"
#include "circuit/qasm/library.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/qasm/reader_internal.hpp"

// A namespace of its own inside detail: the 3.0 front end's detail namespace has an Expr of its own.
// Failure (reader_internal.hpp) is caught at statement level and recorded, then the parser skips to
// the next statement.
namespace qlasim::qasm::detail::qasm2 {

// ---------------------------------------------------------------------------------------------
// Parameter expressions (kept as trees inside gate definitions).

enum class Fn { Sin, Cos, Tan, Exp, Ln, Sqrt };

// A flat chain `t0 + t1 - t2 ...` (Sum) or `t0 * t1 / t2 ...` (Product) is one node holding its
// terms, evaluated left to right in a loop: a long chain is not nesting, so neither the parser nor
// the evaluation recurses along it and the tree is only as deep as the real nesting.
struct Expr {
  enum Op { Number, Param, Neg, Sum, Product, Pow, Call } op = Number;
  double value = 0.0;
  int param = 0;
  Fn fn = Fn::Sin;
  std::unique_ptr<Expr> a, b;                // Neg, Call: a; Pow: a ^ b
  std::vector<std::unique_ptr<Expr>> terms;  // Sum, Product
  std::vector<char> inverse;                 // Sum: term i is subtracted; Product: divided by
  std::size_t line = 0, column = 0;
};
using ExprPtr = std::unique_ptr<Expr>;

// ---------------------------------------------------------------------------------------------
// Gate definitions.

struct GateDef;

// One statement of a gate body: a call or a barrier.
struct BodyOp {
  enum Kind { Call, Barrier } kind = Call;
  const GateDef* gate = nullptr;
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
  // Operations one call expands to (saturated at kHuge): lets a call be refused before anything
  // is expanded.
  std::uint64_t size = 0;
  std::vector<BodyOp> body;
};

struct Register {
  int offset = 0;
  int size = 0;
};

// A qubit or clbit operand: a whole register (index = -1) or one element.
struct Operand {
  const Register* reg = nullptr;
  std::string name;
  long long index = -1;
  Token where;
};

class Parser : detail::TokenCursor<Parser> {
  friend class detail::TokenCursor<Parser>;

 public:
  Parser(const Limits& limits, std::string filename) : limits_(limits), main_file_(std::move(filename)) {}
  Circuit run(std::string_view text);

 private:
  struct StopParsing {};
  struct Suppressed {};  // an error that follows only from an earlier, reported one

  // parser2_program.cpp: files and statements.
  void run_file(std::string_view text, const std::string& file, bool main);
  void header();
  void statement_with_recovery();
  void reset_after_error();
  void note_failed_declaration(std::size_t start);
  void synchronize(int open);
  void statement();
  void quantum_statement();
  [[noreturn]] void not_supported(const Token& t, const std::string& what);
  void include();
  Circuit build();
  void check_new_name(const Token& name);
  static std::optional<unsigned long long> parse_uint(const Token& t);
  [[noreturn]] void fail(const Token& t, const std::string& message) const;

  // parser2_statements.cpp: registers, operands, measure, reset, barrier, if.
  void declare_register(bool quantum);
  int register_size();
  Operand operand(bool quantum);
  static int element(const Operand& o, int k);
  static std::string show(const Operand& o, int k);
  int broadcast(const std::vector<Operand>& ops);
  void measure();
  void reset();
  void barrier();
  void if_statement();

  // parser2_gates.cpp: gate definitions, calls and their expansion.
  void define_library_gate(const LibraryGate& g);
  void gate_definition(bool opaque);
  BodyOp body_statement(const std::vector<std::string>& qubits, const std::string& gate_name);
  const GateDef* lookup_gate(const Token& name);
  void check_call_shape(const Token& name, const GateDef& g, std::size_t nparams, std::size_t nargs);
  void gate_call();
  Sequence expand(const GateDef& g, const std::vector<double>& values, const std::vector<Qubit>& qs, const Token& where,
                  int depth);
  void count(std::size_t n, const Token& where);
  void emit(Sequence seq, const Token& where);
  void push(Gate g, const Token& where);

  // parser2_expressions.cpp: parameter expressions.
  ExprPtr expression();
  ExprPtr node(Expr::Op op, const Token& at, ExprPtr a = nullptr, ExprPtr b = nullptr);
  void chain(ExprPtr& e, Expr::Op op, const Token& at, bool inverse, ExprPtr term);
  void check_depth(int depth, const Token& at);
  ExprPtr additive(int depth);
  ExprPtr multiplicative(int depth);
  ExprPtr unary(int depth);
  ExprPtr power(int depth);
  ExprPtr primary(int depth);
  double evaluate(const Expr& e, const std::vector<double>& env) const;
  double value_of(const Expr& e, const std::vector<double>& env, const Token& call) const;

  struct Where {
    std::string file;
    std::size_t line, column;
  };

  const Limits& limits_;
  std::string main_file_;
  std::string file_;
  bool library_loaded_ = false;
  int include_depth_ = 0;
  int gate_depth_ = 0;
  const std::vector<std::string>* params_ = nullptr;
  std::vector<const GateDef*> gate_stack_;

  std::map<std::string, Register> qregs_, cregs_;
  std::set<std::string> failed_names_;  // declarations that failed (their uses are not reported again)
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

}  // namespace qlasim::qasm::detail::qasm2
