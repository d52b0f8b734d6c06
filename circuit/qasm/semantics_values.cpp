// OpenQASM 3 semantics: classical values. The type/value helpers (wrapping, rounding, angles,
// type names) and the Interpreter's expressions: evaluation, operators, conversions and casts,
// built-in constants and math functions.
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "circuit/qasm/semantics_internal.hpp"

namespace qlasim::qasm::detail {

std::uint64_t wrap(const Ty& t, std::uint64_t u) {
  const int w = bits_of(t);
  u &= mask(w);
  if (t.b == B::Int && w < 64 && ((u >> (w - 1)) & 1U)) u |= ~mask(w);  // sign-extend
  return u;
}

std::int64_t as_int(const Val& v) {
  if (v.t.b == B::Float || v.t.b == B::Duration) {
    // Callers refuse non-integers with a message; a float still reaching here saturates instead of
    // being cast out of range (undefined behaviour).
    if (std::isnan(v.f)) return 0;
    if (v.f >= 9.2e18) return INT64_MAX;
    if (v.f <= -9.2e18) return INT64_MIN;
    return static_cast<std::int64_t>(v.f);
  }
  return static_cast<std::int64_t>(v.u);
}

double as_float(const Val& v) {
  switch (v.t.b) {
    case B::Float:
    case B::Duration: return v.f;
    case B::Int: return static_cast<double>(static_cast<std::int64_t>(v.u));
    case B::Angle: return static_cast<double>(static_cast<long double>(v.u) / std::ldexp(1.0L, bits_of(v.t)) * kTwoPi);
    default: return static_cast<double>(v.u);
  }
}

Val make(Ty t, std::uint64_t u, bool known) {
  Val v;
  v.t = t;
  v.u = wrap(t, u);
  v.known = known;
  return v;
}

// IEEE 754 rounding of a double to float[w]: binary16 (11 significant bits, largest 65504),
// binary32; float[64] and unsized float are doubles. Round to nearest, ties to even.
double round_float(int w, double x) {
  if (w != 16 && w != 32) return x;
  if (!std::isfinite(x) || x == 0.0) return x;
  if (w == 32) {
    // The conversion itself rounds to nearest even; only values past the largest float need care.
    constexpr double overflow = 0x1.ffffffp127;  // FLT_MAX plus half an ulp: from here on, infinity
    if (std::abs(x) >= overflow) return std::copysign(std::numeric_limits<double>::infinity(), x);
    return static_cast<double>(static_cast<float>(x));
  }
  const int e = std::max(std::ilogb(x), -14);  // binary16: exponents -14..15, subnormals below
  const double r = std::ldexp(std::nearbyint(std::ldexp(x, 10 - e)), e - 10);
  return std::abs(r) > 65504.0 ? std::copysign(std::numeric_limits<double>::infinity(), x) : r;
}

// A float (w = 0: unsized, a double; 16, 32, 64: IEEE 754 binary16/32/64) or a duration (ns).
Val make_float(double f, bool known, B b, int w) {
  Val v;
  v.t = {b, b == B::Float ? w : 0, false};
  v.f = b == B::Float ? round_float(w, f) : f;
  v.known = known;
  return v;
}

std::uint64_t angle_bits(double radians, int w) {
  long double frac = std::fmod(static_cast<long double>(radians) / static_cast<long double>(kTwoPi), 1.0L);
  if (frac < 0) frac += 1.0L;
  // Round to nearest, ties to even (the spec's rule for float -> angle[w]).
  const long double scaled = std::nearbyint(frac * std::ldexp(1.0L, w));
  if (w >= 64) return scaled >= std::ldexp(1.0L, 64) ? 0 : static_cast<std::uint64_t>(scaled);
  return static_cast<std::uint64_t>(scaled) & mask(w);
}

std::string type_name(const Ty& t) {
  const char* names[] = {"bool", "bit", "int", "uint", "float", "angle", "duration"};
  std::string s = names[static_cast<int>(t.b)];
  if ((t.b == B::Bit && t.reg) || (t.b != B::Bit && t.b != B::Bool && t.w != 0)) s += "[" + std::to_string(t.w) + "]";
  return s;
}

// -------------------------------------------------------------------------------------------
// Expressions.

bool Interpreter::is_builtin_constant(const std::string& n) {
  return n == "pi" || n == "π" || n == "tau" || n == "τ" || n == "euler" || n == "ℇ";
}

bool Interpreter::is_builtin_function(const std::string& n) {
  static const std::set<std::string> f = {"sin",  "cos",  "tan",     "arcsin", "arccos",  "arctan", "exp", "log", "ln",
                                          "sqrt", "mod",  "popcount", "rotl",  "rotr",    "ceiling", "floor", "pow"};
  return f.count(n) != 0;
}

Val Interpreter::eval_or_measure(const Expr& e) {
  if (e.kind != Expr::Measure) return eval(e);
  const QubitRef q = resolve(*e.args[0]);
  if (mode_ == Mode::Lower) dynamic(e.pos, "a measurement used as a value");
  if (q.qubits.size() > 64) fail(e.pos, "a measurement used as a value has at most 64 bits");
  std::vector<std::uint8_t> outcomes;
  machine_->measure_all(q.qubits, outcomes);
  std::uint64_t u = 0;
  for (std::size_t k = 0; k < q.qubits.size(); ++k)
    if (outcomes[k]) u |= std::uint64_t{1} << k;
  return make({B::Bit, static_cast<int>(q.qubits.size()), !q.single}, u);
}

Val Interpreter::eval(const Expr& e) {
  Nest nest(*this, e.pos);
  switch (e.kind) {
    case Expr::Int:
      if (e.value > static_cast<std::uint64_t>(INT64_MAX))
        return make({B::Uint, 0, false}, e.value);
      return make({B::Int, 0, false}, e.value);
    case Expr::Real: {
      const double v = std::strtod(e.text.c_str(), nullptr);
      if (!std::isfinite(v))
        fail(e.pos, "number '" + (e.text.size() > 40 ? e.text.substr(0, 40) + "..." : e.text) + "' is out of the range of a double (about 1.8e308)");
      return make_float(v);
    }
    case Expr::Bool: return make_bool(e.value != 0);
    case Expr::BitString: {
      if (e.text.size() > 64) fail(e.pos, "bit strings have at most 64 bits here");
      return make({B::Bit, static_cast<int>(e.text.size()), true}, std::stoull(e.text, nullptr, 2));
    }
    case Expr::Timing: return timing(e);
    case Expr::Name: {
      if (is_builtin_constant(e.text) && !find(e.text)) {
        const double v = (e.text == "pi" || e.text == "π") ? std::numbers::pi
                         : (e.text == "tau" || e.text == "τ") ? kTwoPi
                                                               : std::numbers::e;
        return make_float(v);
      }
      const Symbol& s = lookup(e.text, e.pos);
      return read(s, e.text, e.pos);
    }
    case Expr::Unary: return unary(e.text, eval(*e.args[0]), e.pos);
    case Expr::Binary: {
      // Walk the left spine of an operator chain in a loop: a + b + c + ... does not recurse.
      std::vector<const Expr*> spine{&e};
      while (spine.back()->args[0]->kind == Expr::Binary) spine.push_back(spine.back()->args[0].get());
      Val v = eval(*spine.back()->args[0]);
      for (std::size_t i = spine.size(); i-- > 0;) v = binary(spine[i]->text, v, eval(*spine[i]->args[1]), spine[i]->pos);
      return v;
    }
    case Expr::Index: {
      const Expr& base = *e.args[0];
      if (base.kind != Expr::Name) fail(e.pos, "only variables can be indexed");
      const Symbol& s = lookup(base.text, base.pos);
      if (s.kind == Symbol::Qubits) fail(e.pos, "'" + base.text + "' is a qubit register, not a classical value");
      const std::vector<long long> bits = bit_indices(s, base.text, e);
      if (e.args[1]->kind != Expr::Range && e.args[1]->kind != Expr::Set) return read_bit(s, base.text, bits[0], e.pos);
      if (bits.size() > 64) fail(e.pos, "a slice used as a value has at most 64 bits");
      std::uint64_t u = 0;
      bool known = true;
      for (std::size_t k = 0; k < bits.size(); ++k) {
        const Val b = read_bit(s, base.text, bits[k], e.pos);
        known = known && b.known;
        u |= b.u << k;
      }
      return make({B::Bit, static_cast<int>(bits.size()), true}, u, known);
    }
    case Expr::Call: return call(e);
    case Expr::Cast: return convert(eval(*e.args[0]), resolve_type(*e.cast), e.pos, true);
    case Expr::Measure: return eval_or_measure(e);
    case Expr::In: return membership(e);
    case Expr::Range:
    case Expr::Set:
    case Expr::Concat: fail(e.pos, "a range, set or concatenation cannot be used as a value here");
  }
  fail(e.pos, "expected an expression");
}

Val Interpreter::timing(const Expr& e) {
  std::size_t i = 0;
  while (i < e.text.size() && (std::isdigit(static_cast<unsigned char>(e.text[i])) || e.text[i] == '.' || e.text[i] == 'e' ||
                               e.text[i] == 'E' || ((e.text[i] == '-' || e.text[i] == '+') && i > 0)))
    ++i;
  const double v = std::strtod(e.text.substr(0, i).c_str(), nullptr);
  const std::string unit = e.text.substr(i);
  const double scale = unit == "ns" ? 1 : (unit == "us" || unit == "\xC2\xB5s") ? 1e3 : unit == "ms" ? 1e6 : unit == "s" ? 1e9 : 1;
  return make_float(v * scale, true, B::Duration);
}

Val Interpreter::call(const Expr& e) {
  if (Symbol* s = find(e.text)) {
    if (s->kind == Symbol::Sub) return call_subroutine(*s, e);
    if (s->kind == Symbol::Extern)
      fail(e.pos, "extern function '" + e.text + "' has no definition qlasim can run (extern functions are provided by a host)");
    fail(e.pos, "'" + e.text + "' is not a function");
  }
  if (gates_.count(e.text)) fail(e.pos, "'" + e.text + "' is a gate; apply it to qubits: " + e.text + "(...) q;");
  if (e.text == "sizeof" || e.text == "durationof" || e.text == "real" || e.text == "imag")
    fail(e.pos, "'" + e.text + "' is not supported (qlasim has no arrays, complex values or timing)");
  if (!is_builtin_function(e.text)) {
    if (failed_.count(e.text)) throw Suppressed{};
    fail(e.pos, "undefined function '" + e.text + "'");
  }
  std::vector<Val> a;
  for (const auto& x : e.args) a.push_back(eval(*x));
  const bool two = e.text == "mod" || e.text == "rotl" || e.text == "rotr" || e.text == "pow";
  const std::size_t want = two ? 2 : 1;
  if (a.size() != want)
    fail(e.pos, "'" + e.text + "' takes " + std::to_string(want) + " argument" + (want == 1 ? "" : "s") + ", found " + std::to_string(a.size()));
  bool known = true;
  for (const auto& v : a) known = known && v.known;
  if (e.text == "pow") return binary("**", a[0], a[1], e.pos);
  // sin, cos and tan take a float or an angle; the other real functions a float only.
  const bool takes_angle = e.text == "sin" || e.text == "cos" || e.text == "tan" || e.text == "popcount" ||
                           e.text == "rotl" || e.text == "rotr";
  if (!takes_angle && !gate_frame_)
    for (std::size_t i = 0; i < a.size(); ++i)
      if (a[i].t.b == B::Angle)
        fail(e.args[i]->pos, "'" + e.text + "' takes " + (e.text == "mod" ? "integers or floats" : "a float") + ", found " +
                                 type_name(a[i].t) + "; cast it: float(...)");
  if (e.text == "mod") {
    refuse_bit_arithmetic("mod", a[0], a[1], e.pos);
    if (is_integer(a[0].t.b) && is_integer(a[1].t.b)) {
      const std::int64_t x = as_int(a[0]), y = as_int(a[1]);
      if (!a[1].known) unknown_divisor(e.args[1]->pos);
      if (y == 0) fail(e.pos, "mod by zero");
      const Ty t = int_result(a[0], a[1]);
      if (t.b == B::Uint) return make(t, a[0].u % a[1].u, known);
      std::int64_t r = y == -1 ? 0 : x % y;  // INT64_MIN % -1 overflows
      if (r != 0 && ((r < 0) != (y < 0))) r += y;
      return make(t, static_cast<std::uint64_t>(r), known);
    }
    const double x = as_float(a[0]), y = as_float(a[1]);
    return make_float(x - y * std::floor(x / y), known);
  }
  if (e.text == "popcount") {
    if (!is_integer(a[0].t.b) && a[0].t.b != B::Angle)
      fail(e.pos, "'popcount' needs a bit register, an integer or an angle, found " + type_name(a[0].t));
    return make({B::Uint, 0, false}, static_cast<std::uint64_t>(std::popcount(a[0].u & mask(bits_of(a[0].t)))), known);
  }
  if (e.text == "rotl" || e.text == "rotr") {
    if ((!is_integer(a[0].t.b) && a[0].t.b != B::Angle) || !is_integer(a[1].t.b))
      fail(e.pos, "'" + e.text + "' needs a bit register, an integer or an angle, and an integer distance");
    const int w = bits_of(a[0].t);
    long long d = as_int(a[1]) % w;
    if (e.text == "rotr") d = -d;
    if (d < 0) d += w;
    const std::uint64_t x = a[0].u & mask(w);
    const std::uint64_t r = d == 0 ? x : ((x << d) | (x >> (w - d))) & mask(w);
    return make(a[0].t, r, known);
  }
  const double x = as_float(a[0]);
  double r = 0;
  if (e.text == "sin") r = std::sin(x);
  else if (e.text == "cos") r = std::cos(x);
  else if (e.text == "tan") r = std::tan(x);
  else if (e.text == "arcsin") r = std::asin(x);
  else if (e.text == "arccos") r = std::acos(x);
  else if (e.text == "arctan") r = std::atan(x);
  else if (e.text == "exp") r = std::exp(x);
  else if (e.text == "log" || e.text == "ln") r = std::log(x);
  else if (e.text == "sqrt") r = std::sqrt(x);
  else if (e.text == "ceiling") r = std::ceil(x);
  else if (e.text == "floor") r = std::floor(x);
  return make_float(r, known);
}

Val Interpreter::unary(const std::string& op, const Val& a, const ast::Pos& pos) {
  if (op == "!") return make_bool(!truthy(a), a.known);
  if (op == "~") {
    if ((!is_integer(a.t.b) && a.t.b != B::Angle) || a.t.b == B::Bool)
      fail(pos, "'~' needs an integer, bits or an angle, found " + type_name(a.t));
    return make(a.t, ~a.u, a.known);
  }
  // unary minus
  if (a.t.b == B::Float || a.t.b == B::Duration) return make_float(-a.f, a.known, a.t.b, a.t.w);
  if (a.t.b == B::Bit) fail(pos, "'-' of " + type_name(a.t) + " needs a cast: OpenQASM 3 gives bits no arithmetic; write uint[" + std::to_string(bits_of(a.t)) + "](...) to negate the bits as an integer");
  if (a.t.b == B::Angle) return make(a.t, ~a.u + 1, a.known);  // 2 pi - a
  return make(int_result(a, a), ~a.u + 1, a.known);  // promoted first, as in C: -uint[8](1) is -1
}


// bit is a special type with bitwise operators, shifts and comparisons only (classical.rst); the
// spec's types.rst: "Standard and special classical types may only mix in expressions with
// operators defined for those mixed types, otherwise explicit casts must be provided". For the
// arithmetic operators and mod().
void Interpreter::refuse_bit_arithmetic(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos) const {
  if (a.t.b != B::Bit && b.t.b != B::Bit) return;
  const Ty& bt = a.t.b == B::Bit ? a.t : b.t;
  fail(pos, "'" + op + "' of " + type_name(a.t) + " and " + type_name(b.t) +
                " needs a cast: OpenQASM 3 gives bits bitwise operators, shifts and comparisons only; write uint[" +
                std::to_string(bits_of(bt)) + "](...) to compute with the bits as an integer");
}

Val Interpreter::binary(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos) {
  const bool known = a.known && b.known;
  if (op == "&&") return make_bool(truthy(a) && truthy(b), known);
  if (op == "||") return make_bool(truthy(a) || truthy(b), known);
  const bool flt = a.t.b == B::Float || b.t.b == B::Float || a.t.b == B::Duration || b.t.b == B::Duration;
  const bool ang = a.t.b == B::Angle || b.t.b == B::Angle;
  if (op == "==" || op == "!=" || op == "<" || op == "<=" || op == ">" || op == ">=") {
    const auto compare = [&op](auto x, auto y) {
      return op == "==" ? x == y : op == "!=" ? x != y : op == "<" ? x < y : op == "<=" ? x <= y : op == ">" ? x > y : x >= y;
    };
    // Floats and angles as doubles, with IEEE 754's comparisons: NaN is unordered, so every
    // comparison with it is false but '!='. Integers, bits and bools compare their values after the
    // usual arithmetic conversions (int_result: the spec casts the lesser type to the greater for
    // every binary operator), as C99 does: uint[64] 2^63 > 1 is true, int -1 < uint 1 is false.
    if (flt || ang) return make_bool(compare(as_float(a), as_float(b)), known);
    if (int_result(a, b).b == B::Int) return make_bool(compare(as_int(a), as_int(b)), known);
    return make_bool(compare(a.u, b.u), known);  // a signed operand converted modulo 2^64
  }
  const bool arith = op == "+" || op == "-" || op == "*" || op == "/" || op == "%" || op == "**";
  if (arith) refuse_bit_arithmetic(op, a, b, pos);
  // Angles and floats mix only through a cast (the spec defines no angle-float operator). Inside
  // a gate body the parameters are angles held as doubles, so there they mix as doubles.
  if (arith && !gate_frame_ && ((a.t.b == B::Angle && b.t.b == B::Float) || (a.t.b == B::Float && b.t.b == B::Angle))) {
    const Ty& at = a.t.b == B::Angle ? a.t : b.t;
    fail(pos, "'" + op + "' of " + type_name(a.t) + " and " + type_name(b.t) +
                  " needs a cast: OpenQASM 3 defines angle arithmetic with angles and unsigned integers only; write " +
                  type_name(at) + "(...) or float(...)");
  }
  if (ang && !flt && (op == "+" || op == "-" || op == "*" || op == "/" || op == "%")) return angle_arith(op, a, b, pos);
  if (ang && !flt && (op == "&" || op == "|" || op == "^" || op == "<<" || op == ">>")) return angle_bits_op(op, a, b, pos);
  // float[w] arithmetic: the operands are converted to the wider float type (an integer to the
  // float's type, unsized float counts as 64 bits), computed and rounded to that type.
  int fw = 0;
  if (a.t.b == B::Float || b.t.b == B::Float) {
    const bool unsized = (a.t.b == B::Float && a.t.w == 0) || (b.t.b == B::Float && b.t.w == 0);
    fw = unsized ? 0 : std::max(a.t.b == B::Float ? a.t.w : 0, b.t.b == B::Float ? b.t.w : 0);
  }
  if (op == "**") {
    if (!flt && !ang && is_integer(a.t.b) && is_integer(b.t.b) && (b.t.b != B::Int || as_int(b) >= 0)) {
      const Ty t = int_result(a, b);
      std::uint64_t r = 1, base = a.u, e = b.u;
      while (e) {
        if (e & 1U) r *= base;
        base *= base;
        e >>= 1;
      }
      return make(t, r, known);
    }
    return make_float(std::pow(round_float(fw, as_float(a)), round_float(fw, as_float(b))), known, B::Float, fw);
  }
  if (flt || ang) {
    if (op == "&" || op == "|" || op == "^" || op == "<<" || op == ">>")
      fail(pos, "'" + op + "' needs integers or bits, found " + type_name(a.t) + " and " + type_name(b.t));
    const double x = round_float(fw, as_float(a)), y = round_float(fw, as_float(b));
    const B kind = (a.t.b == B::Duration || b.t.b == B::Duration) ? B::Duration : B::Float;
    if (op == "+") return make_float(x + y, known, kind, fw);
    if (op == "-") return make_float(x - y, known, kind, fw);
    if (op == "*") return make_float(x * y, known, kind, fw);
    if (op == "/") return make_float(x / y, known, kind, fw);
    return make_float(std::fmod(x, y), known, kind, fw);
  }
  // Integers and bits.
  if (op == "<<" || op == ">>") {
    const std::int64_t n = as_int(b);
    const int w = bits_of(a.t);
    if (!b.known && mode_ == Mode::Lower) dynamic(pos, "a shift distance (negative in some shots would be an error)");
    if (n < 0) fail(pos, "shift by a negative amount " + std::to_string(n));
    if (n >= w) return make(a.t, 0, known);
    if (op == "<<") return make(a.t, a.u << n, known);
    const std::uint64_t x = a.t.b == B::Int ? static_cast<std::uint64_t>(static_cast<std::int64_t>(a.u) >> n) : (a.u & mask(w)) >> n;
    return make(a.t, x, known);
  }
  if (op == "&" || op == "|" || op == "^") {
    // Operands of one type keep it: the spec defines & | ^ on the bit representation (of bits, a
    // uint, ...), so uint[8] & uint[8] is a uint[8]; mixed ones convert as for arithmetic.
    Ty t = a.t.b == b.t.b && a.t.w == b.t.w ? Ty{a.t.b, a.t.w, false} : int_result(a, b);
    if (a.t.b == B::Bit && b.t.b == B::Bit) t = {B::Bit, std::max(a.t.w, b.t.w), a.t.reg || b.t.reg};
    const std::uint64_t r = op == "&" ? a.u & b.u : op == "|" ? a.u | b.u : a.u ^ b.u;
    return make(t, r, known);
  }
  const Ty t = int_result(a, b);
  if (op == "+") return make(t, a.u + b.u, known);
  if (op == "-") return make(t, a.u - b.u, known);
  if (op == "*") return make(t, a.u * b.u, known);
  if (!b.known) unknown_divisor(pos);
  if (b.u == 0) fail(pos, "division by zero");
  if (t.b == B::Int) {
    const std::int64_t x = as_int(a), y = as_int(b);
    // INT64_MIN / -1 overflows in C++: it wraps to INT64_MIN as every int[64] result does;
    // INT64_MIN % -1 is 0 (the remainder of any x by -1).
    if (x == INT64_MIN && y == -1) return make(t, op == "/" ? static_cast<std::uint64_t>(x) : 0, known);
    return make(t, static_cast<std::uint64_t>(op == "/" ? x / y : x % y), known);
  }
  return make(t, op == "/" ? a.u / b.u : a.u % b.u, known);
}

// The type integer operands (int[n], uint[n], bool; bits in comparisons) are computed in: the
// usual arithmetic conversions of C99 (6.3.1.1, 6.3.1.8), which the spec's implicit promotion rules
// adopt for the standard types ("the rules for rank of integer conversions mimic those of C99").
// The rank of int[n] and uint[n] is n. Unsized int and uint are qlasim's machine integers, 64
// bits, so int (C's int, the promotion target) has rank 64, the same as int[64]; bool ranks below
// every integer, and bits (in comparisons) count as uint[n].
//  1. Integer promotion: an operand of rank below int's (bool, int[n] and uint[n] for n < 64)
//     becomes int, which holds all of its values: uint[8] 200 * int[8] 1 is 200, true + true is 2.
//  2. Then both have rank 64: equal signedness keeps it, and a signed and an unsigned operand of
//     equal rank both become unsigned: uint[64] (2^64 - 2) / int 2 is 2^63 - 1. C's rules for
//     operands of different rank (the unsigned one of greater rank wins; a signed one of greater
//     rank wins if it holds every value of the unsigned one) need a rank above 64, which no integer
//     here has: widths are at most 64.
Ty Interpreter::int_result(const Val& a, const Val& b) {
  const auto promote = [](const Ty& t) -> Ty {
    if (t.b == B::Bool || bits_of(t) < 64) return {B::Int, 0, false};
    return {t.b == B::Int ? B::Int : B::Uint, t.b == B::Bit ? 64 : t.w, false};
  };
  const Ty x = promote(a.t), y = promote(b.t);
  if (x.b == y.b) return {x.b, x.w == y.w ? x.w : 0, false};
  return x.b == B::Uint ? x : y;
}

// Angles wrap around 2 pi: angle +- angle, angle * or / an integer, angle / angle (a uint).
Val Interpreter::angle_arith(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos) {
  const bool known = a.known && b.known;
  if (a.t.b == B::Angle && b.t.b == B::Angle) {
    const int w = std::max(bits_of(a.t), bits_of(b.t));
    const std::uint64_t x = a.u << (w - bits_of(a.t)), y = b.u << (w - bits_of(b.t));
    const Ty t{B::Angle, w == 64 && a.t.w == 0 && b.t.w == 0 ? 0 : w, false};
    if (op == "+") return make(t, x + y, known);
    if (op == "-") return make(t, x - y, known);
    if (op == "/") {
      if (!b.known) unknown_divisor(pos);
      if (y == 0) fail(pos, "division by a zero angle");
      return make({B::Uint, 0, false}, x / y, known);
    }
    fail(pos, "'" + op + "' of two angles is not defined (angles can be added, subtracted and divided)");
  }
  const Val& ang = a.t.b == B::Angle ? a : b;
  const Val& other = a.t.b == B::Angle ? b : a;
  if (!is_integer(other.t.b)) fail(pos, "an angle combines with angles or integers, found " + type_name(other.t));
  if (op == "*") return make(ang.t, ang.u * other.u, known);
  if (op == "/" && a.t.b == B::Angle) {
    if (!other.known) unknown_divisor(pos);
    if (other.u == 0) fail(pos, "division by zero");
    return make(ang.t, ang.u / other.u, known);
  }
  fail(pos, "'" + op + "' of an angle and an integer is not defined (angle * n and angle / n are)");
}

// Bitwise operators on angles act on their bit patterns, as on a uint of the same width.
Val Interpreter::angle_bits_op(const std::string& op, const Val& a, const Val& b, const ast::Pos& pos) {
  const bool known = a.known && b.known;
  if (op == "<<" || op == ">>") {
    if (a.t.b != B::Angle || !is_integer(b.t.b))
      fail(pos, "'" + op + "' shifts an angle by an integer, found " + type_name(a.t) + " and " + type_name(b.t));
    const std::int64_t n = as_int(b);
    if (!b.known && mode_ == Mode::Lower) dynamic(pos, "a shift distance (negative in some shots would be an error)");
    if (n < 0) fail(pos, "shift by a negative amount " + std::to_string(n));
    const int w = bits_of(a.t);
    if (n >= w) return make(a.t, 0, known);
    return make(a.t, op == "<<" ? a.u << n : (a.u & mask(w)) >> n, known);
  }
  if (a.t.b != B::Angle || b.t.b != B::Angle || bits_of(a.t) != bits_of(b.t))
    fail(pos, "'" + op + "' of " + type_name(a.t) + " and " + type_name(b.t) +
                  ": bitwise operators on angles need two angles of the same width");
  return make(a.t, op == "&" ? a.u & b.u : op == "|" ? a.u | b.u : a.u ^ b.u, known);
}

// Conversion to `to` (assignment, argument passing, casts).
Val Interpreter::convert(Val v, const Ty& to, const ast::Pos& pos, bool cast) {
  const bool known = v.known;
  Val r;
  switch (to.b) {
    case B::Bool: return make_bool(truthy(v), known);
    case B::Float:
    case B::Duration:
      // The spec's cast table has no angle -> float; its own examples write float(a), so an
      // explicit cast is read (the angle's value in radians), an implicit conversion is not.
      if (v.t.b == B::Angle && !cast && !gate_frame_)
        fail(pos, "cannot convert " + type_name(v.t) + " to " + type_name(to) +
                      " implicitly; OpenQASM 3 needs an explicit cast here: " + type_name(to) + "(...)");
      return make_float(as_float(v), known, to.b, to.w);
    case B::Int:
    case B::Uint:
      if (v.t.b == B::Angle) fail(pos, "cannot convert an angle to " + type_name(to) + " (cast it to bit[n] first)");
      if (v.t.b == B::Float || v.t.b == B::Duration) {
        if (!known) return make(to, 0, false);  // checked at run time, when the value is known
        if (!std::isfinite(v.f)) fail(pos, "cannot convert the non-finite value to " + type_name(to));
        const double t = std::trunc(v.f);
        if (std::abs(t) >= 9.2e18) fail(pos, "value " + std::to_string(t) + " does not fit a 64-bit integer");
        return make(to, static_cast<std::uint64_t>(static_cast<std::int64_t>(t)), known);
      }
      return make(to, v.u, known);
    case B::Angle:
      if (v.t.b == B::Angle) {
        const int from = bits_of(v.t), w = bits_of(to);
        return make(to, w >= from ? v.u << (w - from) : v.u >> (from - w), known);
      }
      if (v.t.b == B::Bit) return make(to, v.u, known);
      if (v.t.b == B::Float) {
        if (!std::isfinite(v.f)) fail(pos, "cannot convert the non-finite value to " + type_name(to));
        return make(to, angle_bits(v.f, bits_of(to)), known);
      }
      if (v.t.b == B::Int || v.t.b == B::Uint) return make(to, angle_bits(as_float(v), bits_of(to)), known);
      fail(pos, "cannot convert " + type_name(v.t) + " to an angle");
    case B::Bit:
      if (v.t.b == B::Float || v.t.b == B::Duration) fail(pos, "cannot convert a float to bits");
      // Bits convert to bits of the same width only: types.rst assigns a register "a text string
      // containing zeros and ones of the same length as the size of the register", and "casting
      // between bits of differing precisions is not allowed, explicit slicing syntax must be given".
      if (v.t.b == B::Bit && v.t.w != to.w)
        fail(pos, "cannot convert " + type_name(v.t) + " to " + type_name(to) + ": OpenQASM 3 converts bits only to the " +
                      "same width (a bit string has the register's length); slice the wider one, e.g. x[0:" +
                      std::to_string(std::min(v.t.w, to.w) - 1) + "]");
      if (to.w > 64 && v.t.b != B::Bit) fail(pos, "a bit register of " + std::to_string(to.w) + " bits can only take a measurement or bits of the same width");
      return make(to, to.reg || to.w > 1 ? v.u : (v.t.b == B::Bit ? v.u : (truthy(v) ? 1 : 0)), known);
  }
  (void)r;
  return v;
}

}  // namespace qlasim::qasm::detail
