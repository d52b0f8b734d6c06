// OpenQASM 3 semantics: names and storage. Scopes, types as written, declarations (variables,
// inputs, constants, registers, aliases), reading and writing classical variables, index sets,
// and resolving qubit operands.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "circuit/qasm/semantics_internal.hpp"

namespace qlasim::qasm::detail {

// -------------------------------------------------------------------------------------------
// Scopes.

Symbol* Interpreter::find(const std::string& name) {
  for (std::size_t i = scopes_.size(); i-- > frame_base_;) {
    auto it = scopes_[i].find(name);
    if (it != scopes_[i].end()) return &it->second;
  }
  if (frame_base_ > 0) {
    auto it = scopes_.front().find(name);
    if (it != scopes_.front().end()) {
      Symbol& s = it->second;
      // Gates and subroutines see global constants, gates and subroutines (and hardware qubits),
      // not global variables or declared qubits: they cannot close over run-time state.
      if ((s.kind == Symbol::Var && !s.is_const) || s.kind == Symbol::Qubits) return nullptr;
      return &s;
    }
  }
  return nullptr;
}

Symbol& Interpreter::lookup(const std::string& name, const ast::Pos& pos) {
  if (Symbol* s = find(name)) return *s;
  if (failed_.count(name)) throw Suppressed{};
  if (gate_frame_ && scopes_.front().count(name))
    fail(pos, "'" + name + "' is not visible inside a gate definition (a gate sees its arguments and global constants)");
  if (frame_base_ > 0 && scopes_.front().count(name)) {
    const Symbol& g = scopes_.front().at(name);
    const std::string what = g.kind == Symbol::Qubits ? (g.single ? "qubit" : "qubit register") : "variable";
    fail(pos, what + " '" + name + "' is not visible inside subroutine '" + sub_name_ +
                  "': a subroutine sees its arguments, global constants, gates, subroutines and hardware qubits; " +
                  (g.kind == Symbol::Var ? "pass its value as an argument, return a value to assign to it, or declare it const"
                                              : "pass it as an argument"));
  }
  if (gates_.count(name)) fail(pos, "'" + name + "' is a gate, not a value or qubit");
  fail(pos, "undefined name '" + name + "'");
}

// Variables, qubits and subroutines. Gates are kept apart (gates_), but their names are taken
// in every scope: scope.rst gives gates global scope, not to be shadowed, and the library's
// gates (U, and stdgates.inc's once it is included) are declared like the program's own.
void Interpreter::declare(const std::string& name, Symbol s, const ast::Pos& pos) {
  auto& scope = scopes_.back();
  if (scope.count(name))
    fail(pos, "'" + name + "' is already declared in this scope (at " + where(scope.at(name).pos) + ")");
  if (const auto g = gates_.find(name); g != gates_.end())
    fail(pos, gate_name_taken(name, g->second.lib ? (stdgates_ ? "built in or from stdgates.inc" : "built in")
                                                  : "defined at " + where(g->second.pos)));
  if (scopes_.size() > 1 && (name == "pi" || name == "π" || name == "tau" || name == "τ" || name == "euler" || name == "ℇ"))
    fail(pos, "'" + name + "' is a built-in constant and cannot be declared");
  s.pos = pos;
  scope[name] = std::move(s);
}

std::string Interpreter::gate_name_taken(const std::string& name, const std::string& origin) {
  return "'" + name + "' is already the name of a gate (" + origin +
         "); gates have global scope, so no variable, qubit or subroutine can take their names";
}

void Interpreter::define_library(std::span<const LibraryGate> gates) {
  for (const auto& g : gates) {
    Symbol s;
    s.kind = Symbol::Gate;
    s.lib = &g;
    gates_[std::string(g.name)] = s;
  }
}

// Type as written -> Ty (widths must be constant).
Ty Interpreter::resolve_type(const ast::Type& t) {
  Ty ty;
  switch (t.base) {
    case ast::Type::Bool: ty.b = B::Bool; ty.w = 1; return ty;
    case ast::Type::Bit: ty.b = B::Bit; ty.w = 1; break;
    case ast::Type::Int: ty.b = B::Int; break;
    case ast::Type::Uint: ty.b = B::Uint; break;
    case ast::Type::Float: ty.b = B::Float; break;
    case ast::Type::Angle: ty.b = B::Angle; break;
    case ast::Type::Duration:
    case ast::Type::Stretch: ty.b = B::Duration; return ty;
    case ast::Type::Complex: fail(t.pos, "'complex' is not supported (qlasim has no complex classical values)");
    case ast::Type::Array: fail(t.pos, "'array' is not supported (qlasim has no classical arrays)");
    default: fail(t.pos, "expected a classical type");
  }
  if (t.width) {
    const long long max = ty.b == B::Bit ? Circuit::kMaxClbits : 64;
    const long long w = const_int(*t.width, "a type width");
    if (ty.b == B::Float && w != 16 && w != 32 && w != 64)
      fail(t.width->pos, "float[" + std::to_string(w) + "] is not supported; the IEEE 754 widths qlasim computes are "
                         "float[16], float[32] and float[64] (float without a width is float[64])");
    if (w < 1 || w > max)
      fail(t.width->pos, "width " + std::to_string(w) + " is out of range, allowed 1.." + std::to_string(max));
    ty.w = static_cast<int>(w);
    ty.reg = ty.b == B::Bit;
  }
  return ty;
}

long long Interpreter::const_int(const Expr& e, const std::string& what) {
  const Val v = eval(e);
  if (!v.known) fail(e.pos, what + " must be known before run time");
  if (!is_integer(v.t.b)) fail(e.pos, what + " must be an integer, found " + type_name(v.t));
  return v.t.b == B::Int ? as_int(v) : static_cast<long long>(std::min<std::uint64_t>(v.u, INT64_MAX));
}

void Interpreter::declare_qubits(const std::string& name, long long n, bool single, const ast::Pos& pos, const ast::Pos& size_pos) {
  if (!top_level()) fail(pos, "qubits can only be declared at the top level");
  if (hardware_) fail(pos, "qubit declarations cannot be mixed with hardware qubits ($0, $1, ...)");
  if (n < 1) fail(size_pos, "register size " + std::to_string(n) + " is out of range, allowed 1.." + std::to_string(Circuit::kMaxQubits));
  if (n > Circuit::kMaxQubits - num_qubits_)
    fail(size_pos, "qubit register '" + name + "' of size " + std::to_string(n) + " makes " +
                       std::to_string(num_qubits_ + n) + " qubits, allowed at most " + std::to_string(Circuit::kMaxQubits));
  Symbol s;
  s.kind = Symbol::Qubits;
  s.single = single;
  for (long long i = 0; i < n; ++i) s.qubits.push_back(num_qubits_ + static_cast<int>(i));
  declare(name, std::move(s), pos);
  num_qubits_ += static_cast<int>(n);
  if (mode_ == Mode::Run) machine_->add_qubits(static_cast<int>(n));
}

void Interpreter::old_register(const Stmt& s) {
  // `qreg q;` and `creg c;` (no size) declare one qubit or bit, as `qubit q;` and `bit c;` do.
  if (!s.type.width) {
    if (s.type.base == ast::Type::Qubit) return declare_qubits(s.name, 1, true, s.pos, s.pos);
    return declare_variable(s, Ty{B::Bit, 1, false}, std::nullopt);
  }
  const long long n = const_int(*s.type.width, "a register size");
  if (s.type.base == ast::Type::Qubit) return declare_qubits(s.name, n, false, s.pos, s.type.width->pos);
  Ty t{B::Bit, 0, true};
  if (n < 1 || n > Circuit::kMaxClbits)
    fail(s.type.width->pos, "register size " + std::to_string(n) + " is out of range, allowed 1.." + std::to_string(Circuit::kMaxClbits));
  t.w = static_cast<int>(n);
  declare_variable(s, t, std::nullopt);
}

void Interpreter::declaration(const Stmt& s) {
  if (s.type.base == ast::Type::Qubit) {
    if (s.value) fail(s.value->pos, "a qubit declaration takes no initial value");
    const long long n = s.type.width ? const_int(*s.type.width, "a register size") : 1;
    return declare_qubits(s.name, n, !s.type.sized, s.pos, s.type.width ? s.type.width->pos : s.pos);
  }
  const Ty t = resolve_type(s.type);
  std::optional<Val> init;
  if (s.is_input) {
    if (!top_level()) fail(s.pos, "'input' is only allowed at the top level");
    init = input_value(s, t);
  } else if (s.is_const) {
    if (!s.value) fail(s.pos, "const '" + s.name + "' needs a value");
    check_constant(*s.value, s.name);
  }
  if (s.value && s.value->kind == Expr::Measure) {
    declare_variable(s, t, std::nullopt);
    Expr target;
    target.kind = Expr::Name;
    target.text = s.name;
    target.pos = s.pos;
    measure_into(*s.value->args[0], &target, s.value->pos);
    return;
  }
  if (s.value) init = convert(eval(*s.value), t, s.value->pos);
  declare_variable(s, t, init);
}

void Interpreter::declare_variable(const Stmt& s, const Ty& t, const std::optional<Val>& init) {
  if (collect_) fail(s.pos, "declarations are not allowed inside a gate definition");
  Symbol sym;
  sym.kind = Symbol::Var;
  sym.type = t;
  sym.is_const = s.is_const;
  sym.value = make(t, 0);
  if (t.b == B::Float || t.b == B::Duration) sym.value = make_float(0.0, true, t.b);
  if (t.b == B::Bit && top_level() && call_depth_ == 0) {
    if (t.w > Circuit::kMaxClbits - num_clbits_)
      fail(s.pos, "classical bit register '" + s.name + "' of size " + std::to_string(t.w) + " makes " +
                      std::to_string(num_clbits_ + t.w) + " classical bits, allowed at most " + std::to_string(Circuit::kMaxClbits));
    sym.clbit = num_clbits_;
    num_clbits_ += t.w;
    clbit_.resize(static_cast<std::size_t>(num_clbits_), 0);
  } else if (t.b == B::Bit && t.w > 64) {
    fail(s.pos, "a bit register of " + std::to_string(t.w) + " bits is only supported at the top level (at most 64 elsewhere)");
  }
  declare(s.name, sym, s.pos);
  if (init) write(scopes_.back().at(s.name), s.name, *init, s.pos);
}

// Inputs: given by name, parsed as the declared type.
Val Interpreter::input_value(const Stmt& s, const Ty& t) {
  const auto it = p_.inputs.find(s.name);
  if (it == p_.inputs.end())
    fail(s.pos, "input '" + s.name + "' has no value; give it with --param " + s.name + "=VALUE");
  const std::string& text = it->second;
  const auto bad = [&]() -> Val {
    fail(s.pos, "input '" + s.name + "': value '" + text + "' is not a " + type_name(t));
  };
  try {
    std::size_t used = 0;
    switch (t.b) {
      case B::Bool:
        if (text == "true" || text == "1") return make_bool(true);
        if (text == "false" || text == "0") return make_bool(false);
        return bad();
      case B::Bit: {
        if (text.empty() || text.size() > 64 || text.find_first_not_of("01") != std::string::npos) return bad();
        if (static_cast<int>(text.size()) != t.w)
          fail(s.pos, "input '" + s.name + "': '" + text + "' has " + std::to_string(text.size()) + " bits, the type " + std::to_string(t.w));
        return make(t, std::stoull(text, nullptr, 2));
      }
      case B::Int:
      case B::Uint: {
        // A value outside the declared type's range is not of that type: refused, not wrapped.
        const int w = bits_of(t);
        const bool sign = t.b == B::Int;
        const long long lo = sign ? (w == 64 ? INT64_MIN : -(1LL << (w - 1))) : 0;
        const unsigned long long hi = sign ? mask(w - 1) : mask(w);
        const auto out_of_range = [&]() -> Val {
          fail(s.pos, "input '" + s.name + "': value " + text + " is out of the range of " + type_name(t) + ", allowed " +
                          std::to_string(lo) + ".." + std::to_string(hi));
        };
        if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return bad();
        const bool negative = text[0] == '-';
        std::uint64_t u = 0;
        try {
          u = negative ? static_cast<std::uint64_t>(std::stoll(text, &used)) : std::stoull(text, &used);
        } catch (const std::out_of_range&) {
          return out_of_range();
        }
        if (used != text.size()) return bad();
        if (negative ? u != 0 && (!sign || static_cast<std::int64_t>(u) < lo) : u > hi) return out_of_range();  // -0 is 0
        return make(t, u);
      }
      default: {
        const double v = std::stod(text, &used);
        if (used != text.size() || !std::isfinite(v)) return bad();
        return convert(make_float(v), t, s.pos);
      }
    }
  } catch (const std::logic_error&) {
    return bad();
  }
}

// A const's value may use only literals, constants and built-in functions.
void Interpreter::check_constant(const Expr& e, const std::string& name) {
  const Expr* x = non_constant(e);
  if (!x) return;
  if (x->kind == Expr::Name) fail(x->pos, "const '" + name + "' is initialised with " + non_constant_what(*x));
  fail(x->pos, "const '" + name + "' cannot be initialised by " + non_constant_what(*x));
}

// The first part of `e` that is not constant (a name of no constant, a measurement, a call of
// anything but a built-in function), or nullptr.
const Expr* Interpreter::non_constant(const Expr& e) {
  if (e.kind == Expr::Name) {
    if (is_builtin_constant(e.text) && !find(e.text)) return nullptr;
    const Symbol& s = lookup(e.text, e.pos);
    return s.kind == Symbol::Var && s.is_const ? nullptr : &e;
  }
  if (e.kind == Expr::Measure || (e.kind == Expr::Call && !is_builtin_function(e.text))) return &e;
  for (const auto& a : e.args)
    if (a)
      if (const Expr* x = non_constant(*a)) return x;
  return nullptr;
}

std::string Interpreter::non_constant_what(const Expr& x) {
  if (x.kind == Expr::Name) return "'" + x.text + "', which is not a constant";
  return x.kind == Expr::Measure ? "a measurement" : "a call of '" + x.text + "'";
}

void Interpreter::alias(const Stmt& s) {
  Symbol sym;
  // `let b = c;`, `let b = c[1:2:7];`, `let ab = a ++ b;` of top-level bits: the same bits
  // under another name.
  if (const auto bits = alias_bits(*s.value)) {
    const Expr& v = *s.value;
    const bool single = v.kind == Expr::Index ? v.args[1]->kind != Expr::Range && v.args[1]->kind != Expr::Set
                        : v.kind == Expr::Name ? !find(v.text)->type.reg
                                               : false;
    sym.kind = Symbol::Var;
    sym.type = {B::Bit, static_cast<int>(bits->size()), !single};
    sym.clbit = bits->front();
    for (std::size_t k = 0; k < bits->size(); ++k)
      if ((*bits)[k] != sym.clbit + static_cast<int>(k)) sym.bits = *bits;
    sym.value = make(sym.type, 0);
    return declare(s.name, std::move(sym), s.pos);
  }
  sym.kind = Symbol::Qubits;
  const QubitRef r = resolve(*s.value);
  sym.qubits = r.qubits;
  sym.single = r.single;
  declare(s.name, std::move(sym), s.pos);
}

// The register an operand names: `c` for c, c[1:2] and (the last one) a ++ c.
static std::string operand_name(const Expr& e) {
  const Expr* x = &e;
  while (x->kind == Expr::Index || x->kind == Expr::Concat) x = x->kind == Expr::Index ? x->args[0].get() : x->args[1].get();
  return x->text;
}

// The position in b of the first element of b that is also in a (elements >= 0), or b.size();
// in time linear in the sizes and the largest element.
static std::size_t first_shared(const std::vector<int>& a, const std::vector<int>& b) {
  int top = 0;
  for (int x : a) top = std::max(top, x + 1);
  std::vector<bool> in_a(static_cast<std::size_t>(top));
  for (int x : a) in_a[static_cast<std::size_t>(x)] = true;
  for (std::size_t j = 0; j < b.size(); ++j)
    if (b[j] < top && in_a[static_cast<std::size_t>(b[j])]) return j;
  return b.size();
}

// The classical bits an alias expression names (a top-level bit register, a slice of one, a
// concatenation of them), or nothing when it names qubits.
std::optional<std::vector<int>> Interpreter::alias_bits(const Expr& e) {
  if (e.kind == Expr::Concat) {
    auto a = alias_bits(*e.args[0]);
    const auto b = alias_bits(*e.args[1]);
    if (a.has_value() != b.has_value())
      fail(e.pos, "'++' joins registers of the same type; this joins " + std::string(a ? "bits" : "qubits") + " and " +
                      (b ? "bits" : "qubits"));
    if (!a) return a;
    if (first_shared(*a, *b) < b->size())
      fail(e.args[1]->pos, "a register cannot be concatenated with any part of itself: '" + operand_name(*e.args[1]) +
                               "' shares bits with the left side of '++'");
    a->insert(a->end(), b->begin(), b->end());
    return a;
  }
  const Expr* base = e.kind == Expr::Index ? e.args[0].get() : &e;
  if (base->kind != Expr::Name || base->text.empty() || base->text[0] == '$') return std::nullopt;
  const Symbol* c = find(base->text);
  if (!c || c->kind != Symbol::Var) return std::nullopt;
  if (c->type.b != B::Bit || c->clbit < 0)
    fail(e.pos, "'let' can alias qubits and top-level bit registers, not '" + base->text + "' (" + type_name(c->type) +
                    (c->type.b == B::Bit ? " declared in a block or subroutine)" : ")"));
  std::vector<int> out;
  if (e.kind == Expr::Index)
    for (long long i : bit_indices(*c, base->text, e)) out.push_back(clbit_of(*c, i));
  else
    for (int i = 0; i < c->type.w; ++i) out.push_back(clbit_of(*c, i));
  return out;
}

// -------------------------------------------------------------------------------------------
// Classical storage: reading and writing variables, bits included.

Val Interpreter::read(const Symbol& s, const std::string& name, const ast::Pos& pos) {
  if (s.kind != Symbol::Var) {
    if (s.kind == Symbol::Qubits) fail(pos, "'" + name + "' is a qubit" + (s.single ? "" : " register") + ", not a classical value");
    fail(pos, "'" + name + "' is a " + (s.kind == Symbol::Gate ? "gate" : "subroutine") + ", not a value");
  }
  if (s.clbit < 0) return s.value;
  if (s.type.w > 64) fail(pos, "bit register '" + name + "' has " + std::to_string(s.type.w) + " bits; as a value, at most 64");
  std::uint64_t u = 0;
  bool known = true;
  for (int i = 0; i < s.type.w; ++i) {
    const std::int8_t b = clbit_[static_cast<std::size_t>(clbit_of(s, i))];
    if (b < 0) known = false;
    else if (b) u |= std::uint64_t{1} << i;
  }
  return make(s.type, u, known);
}

Val Interpreter::read_bit(const Symbol& s, const std::string& name, long long i, const ast::Pos& pos) {
  if (s.kind == Symbol::Var && s.clbit >= 0) {
    const std::int8_t b = clbit_[static_cast<std::size_t>(clbit_of(s, i))];
    return make({B::Bit, 1, false}, b > 0 ? 1 : 0, b >= 0);
  }
  const Val v = read(s, name, pos);
  return make({B::Bit, 1, false}, (v.u >> i) & 1U, v.known);
}

// Writes `v` (converted to the variable's type) to the whole variable, or bit k of v to bit
// bits[k] of the variable.
void Interpreter::write(Symbol& s, const std::string& name, Val v, const ast::Pos& pos, std::span<const long long> bits) {
  if (s.kind != Symbol::Var) fail(pos, "'" + name + "' cannot be assigned (it is not a classical variable)");
  if (cond_ && mode_ == Mode::Lower) dynamic(pos, "an assignment under a condition on measured bits");
  if (bits.empty()) v = convert(v, s.type, pos);
  if (s.clbit < 0) {
    if (bits.empty()) {
      s.value = v;
      return;
    }
    std::uint64_t u = s.value.u;
    for (std::size_t k = 0; k < bits.size(); ++k)
      u = (u & ~(std::uint64_t{1} << bits[k])) | (((v.u >> k) & 1U) << bits[k]);
    s.value.u = wrap(s.type, u);
    s.value.known = s.value.known && v.known;
    return;
  }
  const std::size_t n = bits.empty() ? static_cast<std::size_t>(s.type.w) : bits.size();
  for (std::size_t k = 0; k < n; ++k) {
    std::int8_t& b = clbit_[static_cast<std::size_t>(clbit_of(s, bits.empty() ? static_cast<long long>(k) : bits[k]))];
    const std::int8_t nb = static_cast<std::int8_t>(!v.known ? -1 : static_cast<int>((v.u >> k) & 1U));
    if (mode_ == Mode::Lower && nb != b) dynamic(pos, "assigning a computed value to classical bit '" + name + "'");
    b = nb;
  }
}

void Interpreter::assignment(const Stmt& s) {
  const Expr& t = *s.target;
  if (s.value->kind == Expr::Measure) {
    if (s.op != "=") fail(s.pos, "a measurement can only be assigned with '='");
    return measure_into(*s.value->args[0], &t, s.value->pos);
  }
  const Expr* base = &t;
  if (t.kind == Expr::Index) base = t.args[0].get();
  if (base->kind != Expr::Name) fail(t.pos, "expected a variable to assign to");
  Symbol& sym = lookup(base->text, base->pos);
  if (sym.kind == Symbol::Var && sym.is_const) fail(t.pos, "'" + base->text + "' is const and cannot be assigned");
  Val v = eval(*s.value);
  if (s.op != "=") {
    const Val old = eval(t);
    v = binary(s.op.substr(0, s.op.size() - 1), old, v, s.pos);
  }
  if (t.kind == Expr::Name) return write(sym, base->text, v, t.pos);
  const std::vector<long long> bits = bit_indices(sym, base->text, t);
  if (!is_integer(v.t.b) && v.t.b != B::Angle) fail(s.value->pos, "cannot assign a " + type_name(v.t) + " to bits");
  // A slice takes what a register of its width takes (bits of that width only, integers up to 64 bits).
  v = convert(v, {B::Bit, static_cast<int>(bits.size()), true}, s.value->pos);
  write(sym, base->text, v, t.pos, bits);
}

// c[i], c[a:s:b] or c[{i, j}] of a classical variable: the bits it names, in order.
std::vector<long long> Interpreter::bit_indices(const Symbol& sym, const std::string& name, const Expr& ix) {
  if (sym.kind != Symbol::Var) fail(ix.pos, "'" + name + "' is not a classical variable");
  if (ix.args.size() != 2) fail(ix.pos, "'" + name + "' has one dimension; expected one index");
  return indices(*ix.args[1], sym.type.b == B::Bit ? sym.type.w : bits_of(sym.type), name);
}

// The indices (0..n-1) an index expression selects: i (negative counts from the end), a:b,
// a:s:b (inclusive), {i, j, ...}.
std::vector<long long> Interpreter::indices(const Expr& e, long long n, const std::string& name) {
  auto check = [&](long long i, const ast::Pos& pos) {
    if (i < -n || i >= n)
      fail(pos, "index " + std::to_string(i) + " is out of range for register '" + name + "' of size " + std::to_string(n) +
                    ", allowed " + (n > 0 ? "0.." + std::to_string(n - 1) : std::string("none")) +
                    (n > 0 ? " (or -" + std::to_string(n) + "..-1 from the end)" : ""));
    return i < 0 ? i + n : i;
  };
  auto value = [&](const Expr& x) {
    const Val v = eval(x);
    if (!v.known) dynamic(x.pos, "an index");
    // types.rst: an index is "a single integer (signed or unsigned)"; bool and bit are not
    // integers there and convert only by a cast.
    if (v.t.b != B::Int && v.t.b != B::Uint)
      fail(x.pos, "an index must be an integer (int or uint), found " + type_name(v.t) +
                      (v.t.b == B::Bool || v.t.b == B::Bit ? "; cast it: int(...)" : ""));
    if (v.t.b != B::Int && v.u > static_cast<std::uint64_t>(INT64_MAX))
      fail(x.pos, "index " + std::to_string(v.u) + " is out of range for register '" + name + "' of size " + std::to_string(n) +
                      ", allowed 0.." + std::to_string(n - 1));
    return as_int(v);
  };
  std::vector<long long> out;
  auto nonempty = [&]() {
    if (out.empty())
      fail(e.pos, "the index set selects no element of '" + name + "'; a register cannot be indexed by an empty index set");
    return out;
  };
  if (e.kind == Expr::Set) {
    for (const auto& a : e.args) out.push_back(check(value(*a), a->pos));
    return nonempty();
  }
  if (e.kind != Expr::Range) {
    out.push_back(check(value(e), e.pos));
    return out;
  }
  const long long start = e.args[0] ? check(value(*e.args[0]), e.args[0]->pos) : 0;
  const long long step = e.args[1] ? value(*e.args[1]) : 1;
  const long long stop = e.args[2] ? check(value(*e.args[2]), e.args[2]->pos) : (step > 0 ? n - 1 : 0);
  if (step == 0) fail(e.args[1]->pos, "a range step cannot be 0");
  if (step > 0 ? start <= stop : start >= stop)
    for (long long i = start;;) {
      out.push_back(i);
      if (!range_next(i, step, stop)) break;
    }
  return nonempty();
}

// `x in {a, b, ...}`, `x in [a:s:b]`: whether the integer x is in the index set (classical.rst).
// Compared as 128-bit integers (Wide).
Val Interpreter::membership(const Expr& e) {
  bool known = true;
  auto integer = [&](const Expr& a, bool* a_known = nullptr) -> Wide {
    const Val v = eval(a);
    if (!is_integer(v.t.b)) fail(a.pos, "'in' tests integers against integers, found " + type_name(v.t));
    known = known && v.known;
    if (a_known) *a_known = v.known;
    return v.t.b == B::Int ? Wide{as_int(v)} : Wide{v.u};
  };
  const Wide x = integer(*e.args[0]);
  const Expr& set = *e.args[1];
  bool in = false;
  if (set.kind == Expr::Set) {
    for (const auto& a : set.args) in = integer(*a) == x || in;
    return make_bool(in, known);
  }
  if (!set.args[0] || !set.args[2]) fail(set.pos, "a range after 'in' needs a start and a stop");
  bool step_known = true;
  const Wide start = integer(*set.args[0]), step = set.args[1] ? integer(*set.args[1], &step_known) : 1,
             stop = integer(*set.args[2]);
  if (!step_known && mode_ == Mode::Lower) dynamic(set.args[1]->pos, "a range step (0 in some shots would be an error)");
  if (step == 0) fail(set.args[1]->pos, "a range step cannot be 0");
  const Wide lo = step > 0 ? start : stop, hi = step > 0 ? stop : start;
  in = lo <= x && x <= hi && (x - start) % step == 0;
  return make_bool(in, known);
}

// -------------------------------------------------------------------------------------------
// Qubit operands.

QubitRef Interpreter::resolve(const Expr& e) {
  QubitRef r;
  r.pos = e.pos;
  if (e.kind == Expr::Concat) {
    QubitRef a = resolve(*e.args[0]);
    const QubitRef b = resolve(*e.args[1]);
    if (const std::size_t j = first_shared(a.qubits, b.qubits); j < b.qubits.size())
      fail(e.args[1]->pos, "a register cannot be concatenated with any part of itself: qubit " + b.show(j) +
                               " is on both sides of '++'");
    a.qubits.insert(a.qubits.end(), b.qubits.begin(), b.qubits.end());
    a.single = false;
    a.name = "concatenation";
    return a;
  }
  if (e.kind == Expr::Name) {
    r.name = e.text;
    if (!e.text.empty() && e.text[0] == '$') return hardware_qubit(e);
    const Symbol& s = lookup(e.text, e.pos);
    if (s.kind != Symbol::Qubits)
      fail(e.pos, "'" + e.text + "' is " + (s.kind == Symbol::Var ? "a classical variable" : "not a qubit") + ", expected a qubit or qubit register");
    r.qubits = s.qubits;
    r.single = s.single;
    return r;
  }
  if (e.kind != Expr::Index) fail(e.pos, "expected a qubit or qubit register");
  if (e.args[0]->kind == Expr::Name && e.args[0]->text[0] != '$' && e.args.size() == 2) {
    // Common case q[i]: index the register in place (no copy of a wide register).
    const Symbol& s = lookup(e.args[0]->text, e.args[0]->pos);
    if (s.kind == Symbol::Qubits && !s.single) {
      const auto idx = indices(*e.args[1], static_cast<long long>(s.qubits.size()), e.args[0]->text);
      r.name = e.args[0]->text;
      for (long long i : idx) r.qubits.push_back(s.qubits[static_cast<std::size_t>(i)]);
      r.single = e.args[1]->kind != Expr::Range && e.args[1]->kind != Expr::Set;
      if (r.single) r.name += "[" + std::to_string(idx[0]) + "]";
      return r;
    }
  }
  QubitRef base = resolve(*e.args[0]);
  if (base.single) fail(e.pos, "'" + base.name + "' is a single qubit and cannot be indexed");
  if (e.args.size() != 2) fail(e.pos, "qubit registers have one dimension; expected one index");
  const auto idx = indices(*e.args[1], static_cast<long long>(base.qubits.size()), base.name);
  r.name = base.name;
  for (long long i : idx) r.qubits.push_back(base.qubits[static_cast<std::size_t>(i)]);
  r.single = e.args[1]->kind != Expr::Range && e.args[1]->kind != Expr::Set;
  if (r.single) r.name = base.name + "[" + std::to_string(idx[0]) + "]";
  return r;
}

QubitRef Interpreter::hardware_qubit(const Expr& e) {
  if (num_qubits_ > 0 && !hardware_) fail(e.pos, "hardware qubits cannot be mixed with declared qubits");
  const std::string digits = e.text.substr(1);
  long long n = 0;
  if (digits.size() > 7 || (n = std::stoll(digits)) >= Circuit::kMaxQubits)
    fail(e.pos, "hardware qubit " + e.text + " is out of range, allowed $0..$" + std::to_string(Circuit::kMaxQubits - 1));
  hardware_ = true;
  if (n >= num_qubits_) {
    const int add = static_cast<int>(n) + 1 - num_qubits_;
    num_qubits_ += add;
    if (mode_ == Mode::Run) machine_->add_qubits(add);
  }
  QubitRef r;
  r.pos = e.pos;
  r.name = e.text;
  r.single = true;
  r.qubits = {static_cast<Qubit>(n)};
  return r;
}

}  // namespace qlasim::qasm::detail
