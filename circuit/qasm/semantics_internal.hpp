#pragma once
// OpenQASM 3 semantics, internal to circuit/qasm (not installed): classical types and values,
// symbols and the Interpreter class that semantics*.cpp define between them, member by concern.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "circuit/qasm/ast.hpp"
#include "circuit/qasm/library.hpp"
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/reader_internal.hpp"
#include "circuit/qasm/semantics.hpp"

namespace qlasim::qasm::detail {

using ast::Expr;
using ast::Stmt;
inline constexpr double kTwoPi = 2 * std::numbers::pi;

struct Suppressed {};  // follows only from an error already reported
struct Ended {};       // `end;` ran: the program stops, from whatever scope (caught by run_top)
struct Dynamic {
  ParseError reason;
};

// ---------------------------------------------------------------------------------------------
// Classical values.

enum class B { Bool, Bit, Int, Uint, Float, Angle, Duration };

struct Ty {
  B b = B::Float;
  int w = 0;          // bits (Int, Uint, Angle: 0 = unsized, 64 bits; Bit: the count)
  bool reg = false;   // Bit declared as bit[n]
};

struct Val {
  Ty t;
  std::uint64_t u = 0;  // Bool, Bit, Int (two's complement), Uint, Angle (fraction of 2 pi in w bits)
  double f = 0.0;       // Float, Duration (ns)
  bool known = true;    // false in Lower mode for values computed from measurements
};

inline int bits_of(const Ty& t) { return t.w == 0 ? 64 : t.w; }
inline std::uint64_t mask(int w) { return w >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << w) - 1; }
inline bool is_integer(B b) { return b == B::Bool || b == B::Bit || b == B::Int || b == B::Uint; }
std::uint64_t wrap(const Ty& t, std::uint64_t u);
std::int64_t as_int(const Val& v);
double as_float(const Val& v);
inline bool truthy(const Val& v) { return v.t.b == B::Float || v.t.b == B::Duration ? v.f != 0.0 : v.u != 0; }
Val make(Ty t, std::uint64_t u, bool known = true);
double round_float(int w, double x);
Val make_float(double f, bool known = true, B b = B::Float, int w = 0);
inline Val make_bool(bool x, bool known = true) { return make({B::Bool, 1, false}, x ? 1 : 0, known); }
std::uint64_t angle_bits(double radians, int w);
std::string type_name(const Ty& t);

// A pow exponent: its value and, when it is an integer, its exact sign and magnitude
// (magnitude * 2^shift): an integer-typed 2**62 + 1 is odd, its nearest double is not.
struct Power {
  double value = 1;
  bool integer = true;
  bool negative = false;
  std::uint64_t magnitude = 1;
  int shift = 0;  // > 0 only for integer-valued floats from 2^53 up (even, as every such double)
  static Power of(const Val& v);
  Power abs() const;
  std::string text() const;  // the exact integer, else the value as an angle is written
};

// ---------------------------------------------------------------------------------------------
// Symbols.

struct Symbol {
  enum Kind { Var, Qubits, Gate, Sub, Extern } kind = Var;
  ast::Pos pos;
  // Var
  Ty type;
  bool is_const = false;
  Val value;               // everything but top-level bits
  int clbit = -1;          // top-level bit variables: first classical bit (contiguous)
  std::vector<int> bits;   // an alias of top-level bits not in one run (let ab = a ++ b;): bit i is bits[i]
  // Qubits
  std::vector<Qubit> qubits;
  bool single = false;
  // Gate / Sub / Extern
  const Stmt* def = nullptr;
  const LibraryGate* lib = nullptr;
  std::uint64_t size = 1;  // operations one call expands to (a lower bound, saturated)
};

// 128-bit integers: every int and uint value, and their sums and differences, fit.
__extension__ using Wide = __int128;

// The next element of a range a:step:stop after i (step != 0): advances i and returns true, or
// returns false when i + step would pass stop (computed without overflow).
inline bool range_next(long long& i, long long step, long long stop) {
  const Wide next = Wide{i} + step;
  if (step > 0 ? next > stop : next < stop) return false;
  i = static_cast<long long>(next);
  return true;
}

inline constexpr std::uint64_t kHuge = std::uint64_t{1} << 62;
inline std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) { return a >= kHuge - std::min(b, kHuge) ? kHuge : a + b; }

enum class Flow { Normal, Break, Continue, Return };

// A qubit operand resolved: its qubits and how to name each in messages.
struct QubitRef {
  std::vector<Qubit> qubits;
  bool single = false;
  std::string name;
  ast::Pos pos;
  std::string show(std::size_t k) const { return single ? name : name + "[" + std::to_string(k) + "]"; }
};

// ---------------------------------------------------------------------------------------------

// One interpreter serves two modes:
//  - Lower (at load): runs the program with measured bits unknown and records every operation
//    into a Circuit. Loops unroll, subroutines inline, constants fold. Where control would depend
//    on an unknown (measured) value it either keeps an `if` as a Circuit condition (when the
//    condition is one a Circuit can say) or stops with Dynamic: the program then needs run time.
//  - Run (per shot): the same code against a Machine; measurements return real outcomes.
class Interpreter {
 public:
  enum class Mode { Lower, Run };
  Interpreter(const Loaded& program, Mode mode, Machine* machine);
  void lower(std::vector<ParseError>& errors, std::optional<Circuit>& circuit, std::optional<ParseError>& reason);
  void run(std::vector<std::uint8_t>& clbits);
  int num_clbits() const { return num_clbits_out_; }
  static bool is_builtin_constant(const std::string& n);
  static bool is_builtin_function(const std::string& n);
  // The refusal of a declaration named like a gate; `origin`: "built in", "defined at ...".
  static std::string gate_name_taken(const std::string& name, const std::string& origin);

 private:
  // -------------------------------------------------------------------------------------------
  // Top level, errors and recovery.
  void run_top(const ast::Block& statements, std::vector<ParseError>& errors);
  void reset_after_error();
  void note_failed(const Stmt& s);
  std::string where(const ast::Pos& p) const {
    return p_.file_names[static_cast<std::size_t>(p.file)] + ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
  }
  ParseError error_at(const ast::Pos& p, const std::string& m) const {
    return ParseError(p_.file_names[static_cast<std::size_t>(p.file)], p.line, p.column, m);
  }
  [[noreturn]] void fail(const ast::Pos& p, const std::string& m) const { throw Failure{error_at(p, m)}; }
  void refuse_bit_arithmetic(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos) const;
  [[noreturn]] void dynamic(const ast::Pos& p, const std::string& what) const {
    throw Dynamic{error_at(p, what + " depends on a value measured at run time; the program needs run-time classical "
                               "control, which a Circuit cannot hold (qlasim run simulates it shot by shot)")};
  }
  // A divisor computed from measured values: zero in some shot is an error only that shot can
  // report, so the program runs shot by shot (Lower mode; at run time every value is known).
  [[noreturn]] void unknown_divisor(const ast::Pos& p) const {
    dynamic(p, "a divisor (zero in some shots would be an error)");
  }

  // -------------------------------------------------------------------------------------------
  // Scopes.
  Symbol* find(const std::string& name);
  Symbol& lookup(const std::string& name, const ast::Pos& pos);
  void declare(const std::string& name, Symbol s, const ast::Pos& pos);
  void define_library(std::span<const LibraryGate> gates);
  struct ScopeGuard {
    Interpreter& in;
    explicit ScopeGuard(Interpreter& i) : in(i) { in.scopes_.emplace_back(); }
    ~ScopeGuard() { in.scopes_.pop_back(); }
  };

  // -------------------------------------------------------------------------------------------
  // Statements.
  Flow exec_block(const ast::Block& b);
  bool top_level() const { return scopes_.size() == 1; }
  static bool allowed_in_gate(const Stmt& s);
  // Statements, expressions and calls nest on the C++ stack: bounded as a whole, so that
  // recursion through subroutines cannot exhaust it whatever each level's depth.
  struct Nest {
    Interpreter& in;
    Nest(Interpreter& i, const ast::Pos& pos) : in(i) {
      if (++in.nesting_ > kMaxNesting)
        in.fail(pos, "statements, expressions and calls are nested deeper than " + std::to_string(kMaxNesting) + " levels");
    }
    ~Nest() { --in.nesting_; }
  };
  static constexpr int kMaxNesting = 5000;
  Flow exec(const Stmt& s);
  static const char* statement_name(const Stmt& s);
  void include(const Stmt& s);
  void run_top_included(const ast::Block& b);
  Ty resolve_type(const ast::Type& t);
  long long const_int(const Expr& e, const std::string& what);
  void declare_qubits(const std::string& name, long long n, bool single, const ast::Pos& pos, const ast::Pos& size_pos);
  void old_register(const Stmt& s);
  void declaration(const Stmt& s);
  void declare_variable(const Stmt& s, const Ty& t, const std::optional<Val>& init);
  Val input_value(const Stmt& s, const Ty& t);
  void check_constant(const Expr& e, const std::string& name);
  const Expr* non_constant(const Expr& e);
  static std::string non_constant_what(const Expr& x);
  void alias(const Stmt& s);

  // -------------------------------------------------------------------------------------------
  // Classical storage: reading and writing variables, bits included.
  Val read(const Symbol& s, const std::string& name, const ast::Pos& pos);
  Val read_bit(const Symbol& s, const std::string& name, long long i, const ast::Pos& pos);
  void write(Symbol& s, const std::string& name, Val v, const ast::Pos& pos, std::span<const long long> bits = {});
  void assignment(const Stmt& s);
  std::vector<long long> bit_indices(const Symbol& sym, const std::string& name, const Expr& ix);
  static int clbit_of(const Symbol& s, long long i) {
    return s.bits.empty() ? s.clbit + static_cast<int>(i) : s.bits[static_cast<std::size_t>(i)];
  }
  std::optional<std::vector<int>> alias_bits(const Expr& e);
  std::vector<long long> indices(const Expr& e, long long n, const std::string& name);
  Val membership(const Expr& e);

  // -------------------------------------------------------------------------------------------
  // Qubit operands.
  QubitRef resolve(const Expr& e);
  QubitRef hardware_qubit(const Expr& e);

  // -------------------------------------------------------------------------------------------
  // Gates.
  void gate_definition(const Stmt& s);
  std::uint64_t body_size(const ast::Block& body, const Stmt& def);
  std::string include_hint() const { return stdgates_ ? "" : " (did you forget 'include \"stdgates.inc\";'?)"; }
  std::vector<double> gate_params(const Stmt& s);
  struct Mod {
    ast::Modifier::Kind kind;
    int count = 1;
    Power power;
  };
  std::vector<Mod> modifiers(const std::vector<ast::Modifier>& ms);
  const Symbol* find_gate(const std::string& name) const;
  void gate_call(const Stmt& s);
  template <class Body>
  void apply_call(const Stmt& s, const std::vector<Mod>& mods, int own, Body body, std::uint64_t size);
  template <class Body>
  Sequence modified(const std::vector<Mod>& mods, const std::vector<Qubit>& qs, Body body, const ast::Pos& pos);
  Sequence expand(const Symbol& g, const std::string& name, const std::vector<double>& params, const std::vector<Qubit>& qs,
                  const ast::Pos& pos, int depth);
  Sequence power(Sequence seq, const Power& k, const std::vector<Qubit>& qs, const ast::Pos& pos);
  void gphase(const Stmt& s);
  void reset(const Stmt& s);
  void barrier(const Stmt& s);
  void measure_into(const Expr& qubit, const Expr* target, const ast::Pos& pos);

  // -------------------------------------------------------------------------------------------
  // Emitting.
  void count(std::size_t n, const ast::Pos& pos);
  [[noreturn]] void too_many(const ast::Pos& pos) const;
  void emit(Sequence seq, const ast::Pos& pos);
  void push(Gate g, const ast::Pos& pos);
  Circuit build(std::vector<ParseError>& errors);

  // -------------------------------------------------------------------------------------------
  // Control flow.
  void step(const ast::Pos& pos);
  static bool quantum_only(const ast::Block& b);
  Flow if_statement(const Stmt& s);
  std::optional<Condition> as_condition(const Expr& e, bool negate);
  Flow loop_body(const Stmt& s, const std::function<void()>& bind);
  Flow for_statement(const Stmt& s);
  Flow while_statement(const Stmt& s);
  Flow switch_statement(const Stmt& s);

  // -------------------------------------------------------------------------------------------
  // Subroutines.
  void subroutine_definition(const Stmt& s);
  Val call_subroutine(const Symbol& sub, const Expr& call);

  // -------------------------------------------------------------------------------------------
  // Expressions.
  Val eval_or_measure(const Expr& e);
  Val eval(const Expr& e);
  Val timing(const Expr& e);
  Val call(const Expr& e);
  Val unary(const std::string& op, const Val& a, const ast::Pos& pos);
  Val binary(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos);
  static Ty int_result(const Val& a, const Val& b);
  Val angle_arith(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos);
  Val angle_bits_op(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos);
  Val convert(Val v, const Ty& to, const ast::Pos& pos, bool cast = false);

  // -------------------------------------------------------------------------------------------
  const Loaded& p_;
  Mode mode_;
  Machine* machine_;
  std::vector<std::map<std::string, Symbol>> scopes_;
  std::size_t frame_base_ = 0;
  bool gate_frame_ = false;
  int gate_depth_ = 0;
  int call_depth_ = 0;
  std::string sub_name_;  // the subroutine being run (call_depth_ > 0)
  Sequence* collect_ = nullptr;
  std::optional<Condition> cond_;
  std::optional<Val> return_value_;
  std::map<std::string, Symbol> gates_;
  std::set<std::string> failed_;
  bool stdgates_ = false;
  bool hardware_ = false;
  int num_qubits_ = 0;
  int num_clbits_ = 0;
  int num_clbits_out_ = 0;
  std::vector<std::int8_t> clbit_;  // 0, 1, or -1 = unknown (Lower mode: measured)
  std::vector<Gate> ops_;
  std::vector<ast::Pos> where_;
  std::size_t pending_ = 0;
  double phase_ = 0.0;
  std::uint64_t iterations_ = 0;
  std::uint64_t calls_ = 0;  // subroutine calls made in this run (Limits::max_subroutine_calls)
  int nesting_ = 0;
};

// Every gate, subroutine, function and variable name the program uses is declared where it is
// used, also in code that never runs (semantics_names.cpp); one error per use that is not.
void check_names(const Loaded& program, std::vector<ParseError>& errors);

}  // namespace qlasim::qasm::detail
