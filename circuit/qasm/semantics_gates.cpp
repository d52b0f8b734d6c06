// OpenQASM 3 semantics: quantum operations. Gate definitions and calls, modifiers (ctrl, inv,
// pow), gphase, reset, barrier and measure, and emitting the operations into the circuit.
#include <algorithm>
#include <bit>
#include <cmath>
#include <sstream>

#include "circuit/qasm/semantics_internal.hpp"
#include "circuit/unitary.hpp"

namespace qlasim::qasm::detail {

// -------------------------------------------------------------------------------------------
// Gates.

void Interpreter::gate_definition(const Stmt& s) {
  if (!top_level()) fail(s.pos, "gates can only be defined at the top level");
  Symbol sym;
  sym.kind = Symbol::Gate;
  sym.def = &s;
  sym.size = 0;
  std::set<std::string> names;
  for (const auto& p : s.gate_params)
    if (!names.insert(p.name).second) fail(p.pos, "parameter '" + p.name + "' is declared twice in gate '" + s.name + "'");
  for (const auto& q : s.qubit_args)
    if (!names.insert(q.name).second) fail(q.pos, "qubit argument '" + q.name + "' is declared twice in gate '" + s.name + "'");
  sym.size = body_size(s.body, s);
  if (const auto old = gates_.find(s.name); old != gates_.end() && !old->second.lib)
    fail(s.pos, "gate '" + s.name + "' is already defined");
  if (const auto v = scopes_.front().find(s.name); v != scopes_.front().end())
    fail(s.pos, "'" + s.name + "' is already declared (at " + where(v->second.pos) + ")");
  sym.pos = s.pos;
  gates_[s.name] = std::move(sym);
}

// Operations a body expands to; every gate it calls must already exist.
std::uint64_t Interpreter::body_size(const ast::Block& body, const Stmt& def) {
  std::uint64_t n = 0;
  for (const auto& st : body) {
    if (!allowed_in_gate(*st))
      fail(st->pos, std::string(statement_name(*st)) + " is not allowed inside a gate definition (only gate calls, "
                    "gphase, barrier and for loops are)");
    if (st->kind == Stmt::GateCall) {
      if (st->name == def.name) fail(st->pos, "gate '" + def.name + "' calls itself; recursive gate definitions are not allowed");
      const Symbol* g = find_gate(st->name);
      if (!g) {
        if (failed_.count(st->name)) throw Suppressed{};
        fail(st->pos, "undefined gate '" + st->name + "'" + include_hint() + "; a gate body can only call gates defined before it");
      }
      n = sat_add(n, g->size);
    } else if (st->kind == Stmt::For || st->kind == Stmt::Scope) {
      n = sat_add(n, body_size(st->body, def));
    } else if (st->kind == Stmt::Barrier) {
      n = sat_add(n, 1);
    }
  }
  return n;
}

std::vector<double> Interpreter::gate_params(const Stmt& s) {
  std::vector<double> out;
  for (const auto& p : s.params) {
    const Val v = eval(*p);
    if (!v.known) dynamic(p->pos, "a gate parameter");
    if (!(v.t.b == B::Float || v.t.b == B::Angle || is_integer(v.t.b)))
      fail(p->pos, "a gate parameter must be a number, found " + type_name(v.t));
    const double x = as_float(v);
    if (!std::isfinite(x)) {
      std::ostringstream o;
      if (std::isnan(x)) o << "nan";
      else o << x;
      fail(p->pos, "parameter evaluates to " + o.str() + ", a gate parameter must be finite");
    }
    out.push_back(x);
  }
  return out;
}

std::vector<Interpreter::Mod> Interpreter::modifiers(const std::vector<ast::Modifier>& ms) {
  std::vector<Mod> out;
  for (const auto& m : ms) {
    Mod x{m.kind, 1, {}};
    if ((m.kind == ast::Modifier::Ctrl || m.kind == ast::Modifier::NegCtrl) && m.arg) {
      const long long k = const_int(*m.arg, "the number of controls");
      if (k < 1 || k > Circuit::kMaxQubits)
        fail(m.arg->pos, "number of controls " + std::to_string(k) + " is out of range, allowed 1.." + std::to_string(Circuit::kMaxQubits));
      x.count = static_cast<int>(k);
    }
    if (m.kind == ast::Modifier::Pow) {
      const Val v = eval(*m.arg);
      if (!v.known) dynamic(m.arg->pos, "a pow exponent");
      x.power = Power::of(v);
      if (!std::isfinite(x.power.value)) fail(m.arg->pos, "the pow exponent must be finite");
    }
    out.push_back(x);
  }
  return out;
}

const Symbol* Interpreter::find_gate(const std::string& name) const {
  const auto it = gates_.find(name);
  return it == gates_.end() ? nullptr : &it->second;
}

void Interpreter::gate_call(const Stmt& s) {
  const Symbol* g = find_gate(s.name);
  if (!g) {
    if (failed_.count(s.name)) throw Suppressed{};
    if (const Symbol* other = find(s.name)) {
      if (other->kind == Symbol::Sub) fail(s.pos, "'" + s.name + "' is a subroutine, not a gate; call it as " + s.name + "(...);");
      fail(s.pos, "'" + s.name + "' is not a gate");
    }
    fail(s.pos, "undefined gate '" + s.name + "'" + include_hint());
  }
  const std::vector<Mod> mods = modifiers(s.modifiers);
  const std::vector<double> params = gate_params(s);
  const int nparams = g->lib ? g->lib->num_params : static_cast<int>(g->def->gate_params.size());
  const int own = g->lib ? g->lib->num_qubits : static_cast<int>(g->def->qubit_args.size());
  if (static_cast<int>(params.size()) != nparams)
    fail(s.pos, "gate '" + s.name + "' takes " + std::to_string(nparams) + " parameter" + (nparams == 1 ? "" : "s") +
                    ", found " + std::to_string(params.size()));
  apply_call(s, mods, own, [&](const std::vector<Qubit>& qs, int depth) { return expand(*g, s.name, params, qs, s.pos, depth); },
             g->size);
}

// Resolves the operands, broadcasts over registers, applies modifiers, emits.
template <class Body>
void Interpreter::apply_call(const Stmt& s, const std::vector<Mod>& mods, int own, Body body, std::uint64_t size) {
  std::size_t want = static_cast<std::size_t>(own);
  for (const auto& m : mods)
    if (m.kind == ast::Modifier::Ctrl || m.kind == ast::Modifier::NegCtrl) want += static_cast<std::size_t>(m.count);
  std::vector<QubitRef> ops;
  for (const auto& a : s.args) ops.push_back(resolve(*a));
  if (ops.size() != want)
    fail(s.pos, "gate '" + s.name + "' takes " + std::to_string(want) + " qubit argument" + (want == 1 ? "" : "s") +
                    (mods.empty() ? "" : " with its modifiers") + ", found " + std::to_string(ops.size()));
  std::size_t width = 1;
  const QubitRef* first_reg = nullptr;
  for (const auto& o : ops) {
    if (o.single) continue;
    if (!first_reg) {
      first_reg = &o;
      width = o.qubits.size();
    } else if (o.qubits.size() != width) {
      fail(o.pos, "register '" + o.name + "' has size " + std::to_string(o.qubits.size()) + " but '" + first_reg->name +
                      "' has size " + std::to_string(width) + "; registers used together must have the same size");
    }
  }
  for (std::size_t k = 0; k < width; ++k) {
    std::vector<Qubit> qs;
    for (std::size_t i = 0; i < ops.size(); ++i) {
      const Qubit q = ops[i].single ? ops[i].qubits[0] : ops[i].qubits[k];
      for (std::size_t j = 0; j < i; ++j)
        if (qs[j] == q)
          fail(ops[i].pos, "qubit " + ops[i].show(ops[i].single ? 0 : k) + " is used twice in one call of '" + s.name + "'");
      qs.push_back(q);
    }
    if (mode_ == Mode::Lower && !collect_ && ops_.size() + size > p_.limits.max_operations) too_many(s.pos);
    Sequence seq = modified(mods, qs, body, s.pos);
    emit(std::move(seq), s.pos);
  }
}

template <class Body>
Sequence Interpreter::modified(const std::vector<Mod>& mods, const std::vector<Qubit>& qs, Body body, const ast::Pos& pos) {
  std::vector<std::vector<Control>> controls(mods.size());
  std::size_t next = 0;
  for (std::size_t m = 0; m < mods.size(); ++m)
    if (mods[m].kind == ast::Modifier::Ctrl || mods[m].kind == ast::Modifier::NegCtrl)
      for (int c = 0; c < mods[m].count; ++c) controls[m].push_back({qs[next++], mods[m].kind == ast::Modifier::Ctrl});
  const std::vector<Qubit> own(qs.begin() + static_cast<std::ptrdiff_t>(next), qs.end());
  Sequence seq = body(own, gate_depth_);
  for (std::size_t m = mods.size(); m-- > 0;) {
    if (mods[m].kind == ast::Modifier::Inv) invert(seq);
    else if (mods[m].kind == ast::Modifier::Pow) seq = power(std::move(seq), mods[m].power, own, pos);
    else add_controls(seq, controls[m]);
  }
  return seq;
}

Sequence Interpreter::expand(const Symbol& g, const std::string& name, const std::vector<double>& params, const std::vector<Qubit>& qs,
                const ast::Pos& pos, int depth) {
  Sequence seq;
  if (g.lib) {
    g.lib->build(params, qs, seq);
    count(seq.gates.size(), pos);
    return seq;
  }
  if (depth >= p_.limits.max_gate_call_depth)
    fail(pos, "gate definitions call each other deeper than " + std::to_string(p_.limits.max_gate_call_depth) + " levels");
  const Stmt& def = *g.def;
  // A gate body sees its parameters, its qubits and the global constants and gates.
  const std::size_t saved_base = frame_base_;
  const bool saved_gate = gate_frame_;
  Sequence* saved_collect = collect_;
  const auto saved_cond = cond_;
  scopes_.emplace_back();
  frame_base_ = scopes_.size() - 1;
  gate_frame_ = true;
  collect_ = &seq;
  cond_.reset();
  ++gate_depth_;
  struct Restore {
    Interpreter& in;
    std::size_t base;
    bool gate;
    Sequence* collect;
    std::optional<Condition> cond;
    ~Restore() {
      in.scopes_.pop_back();
      in.frame_base_ = base;
      in.gate_frame_ = gate;
      in.collect_ = collect;
      in.cond_ = cond;
      --in.gate_depth_;
    }
  } restore{*this, saved_base, saved_gate, saved_collect, saved_cond};
  for (std::size_t i = 0; i < def.gate_params.size(); ++i) {
    Symbol p;
    p.kind = Symbol::Var;
    p.is_const = true;
    p.type = {B::Float, 0, false};
    p.value = make_float(params[i]);
    scopes_.back()[def.gate_params[i].name] = p;
  }
  for (std::size_t i = 0; i < def.qubit_args.size(); ++i) {
    Symbol q;
    q.kind = Symbol::Qubits;
    q.single = true;
    q.qubits = {qs[i]};
    scopes_.back()[def.qubit_args[i].name] = q;
  }
  for (const auto& st : def.body) exec(*st);
  (void)name;
  (void)depth;
  return seq;
}

namespace {

// The principal k-th power of e^{i phi}: e^{i k a}, a = phi reduced to (-pi, pi]. For an integer k
// the angle is multiplied by binary doubling modulo 2 pi, so a huge k never overflows and
// pow(2^62) @ gphase(pi) is exactly 1.
double phase_power(double phi, const Power& k) {
  double a = reduce_angle(phi);
  if (a < -std::numbers::pi + 1e-12) a += kTwoPi;  // the principal branch: (-pi, pi], as for matrices
  if (!k.integer || std::abs(k.value) * std::abs(a) <= 1024) return k.value * a;
  double result = 0.0, base = a;
  for (std::uint64_t m = k.magnitude; m != 0; m >>= 1) {
    if (m & 1) result = reduce_angle(result + base);
    base = reduce_angle(2 * base);
  }
  for (int i = 0; i < k.shift; ++i) result = reduce_angle(2 * result);
  return k.negative ? -result : result;
}

// One Newton-Schulz step towards the nearest unitary, M (3 - M^dagger M) / 2: keeps the rounding
// of repeated products from growing (each squaring would double a deviation from unitarity).
void reunitarise(Eigen::MatrixXcd& m) {
  const Eigen::Index d = m.rows();
  m = 0.5 * m * (3.0 * Eigen::MatrixXcd::Identity(d, d) - m.adjoint() * m);
}

// u^|k| for an integer k by repeated squaring: O(log |k|) products.
Eigen::MatrixXcd integer_power(const Eigen::MatrixXcd& u, const Power& k) {
  Eigen::MatrixXcd result = Eigen::MatrixXcd::Identity(u.rows(), u.cols()), base = u;
  for (std::uint64_t m = k.magnitude; m != 0; m >>= 1) {
    if (m & 1) {
      result = result * base;
      reunitarise(result);
    }
    if (m > 1) {
      base = base * base;
      reunitarise(base);
    }
  }
  for (int i = 0; i < k.shift; ++i) {
    result = result * result;
    reunitarise(result);
  }
  return result;
}

}  // namespace

// pow(k) @: an integer k repeats the gates (the inverse for k < 0) up to 10^6 times (within the
// operation limit); beyond, the k-th power of the gate's matrix by repeated squaring, as one
// dense unitary (refused when its products would pass kMaxPowerWork). Any other k is the
// principal power of the gate's matrix, as one dense unitary. A gate
// on no qubits (gphase, a gate without qubit arguments) is a phase: its principal power.
Power Power::of(const Val& v) {
  Power p;
  p.value = as_float(v);
  if (v.t.b == B::Int) {
    const std::int64_t i = as_int(v);
    p.negative = i < 0;
    p.magnitude = p.negative ? ~static_cast<std::uint64_t>(i) + 1 : static_cast<std::uint64_t>(i);  // |INT64_MIN| too
  } else if (is_integer(v.t.b)) {
    p.magnitude = v.u;
  } else if (p.value == std::round(p.value) && std::isfinite(p.value)) {
    // Every double from 2^53 up is an even integer: |k| = m * 2^shift exactly, m < 2^53.
    p.negative = p.value < 0;
    int e = 0;
    const double m = std::frexp(std::abs(p.value), &e);  // |k| = m * 2^e, m in [0.5, 1)
    p.magnitude = e <= 53 ? static_cast<std::uint64_t>(std::abs(p.value)) : static_cast<std::uint64_t>(std::ldexp(m, 53));
    p.shift = e <= 53 ? 0 : e - 53;
  } else {
    p.integer = false;
  }
  return p;
}

Power Power::abs() const {
  Power p = *this;
  p.value = std::abs(value);
  p.negative = false;
  return p;
}

std::string Power::text() const {
  if (integer && shift == 0) return (negative ? "-" : "") + std::to_string(magnitude);
  return format_angle(value);
}

Sequence Interpreter::power(Sequence seq, const Power& k, const std::vector<Qubit>& qs, const ast::Pos& pos) {
  std::vector<Qubit> local;
  for (const auto& g : seq.gates)
    for (Qubit q : g.qubits())
      if (std::find(local.begin(), local.end(), q) == local.end()) local.push_back(q);
  for (Qubit q : qs)
    if (std::find(local.begin(), local.end(), q) == local.end()) local.push_back(q);
  if (local.empty()) {
    Sequence out;
    out.phase = phase_power(seq.phase, k);
    return out;
  }
  const bool integer = k.integer;
  const bool dense_ok = static_cast<int>(local.size()) <= Circuit::kMaxUnitaryQubits;
  // Repeated gates stay gates (a noise model charges each), as far as the operation limit allows.
  if (integer && k.shift == 0 && k.magnitude <= 1000000) {
    if (k.negative) invert(seq);
    const auto n = static_cast<std::size_t>(k.magnitude);
    count(seq.gates.size() * n, pos);
    Sequence out;
    out.gates.reserve(seq.gates.size() * n);
    for (std::size_t i = 0; i < n; ++i) out.gates.insert(out.gates.end(), seq.gates.begin(), seq.gates.end());
    out.phase = phase_power(seq.phase, k.abs());
    return out;
  }
  if (!dense_ok)
    fail(pos, "pow(" + k.text() + ") @ on " + std::to_string(local.size()) + " qubits: " +
                  (integer ? "a power beyond 10^6 repetitions" : "a non-integer power") +
                  " is computed as a dense matrix, allowed at most " + std::to_string(Circuit::kMaxUnitaryQubits) + " qubits");
  Circuit c(static_cast<int>(local.size()));
  for (Gate g : seq.gates) {
    if (g.kind == GateKind::Barrier) continue;
    auto map = [&](Qubit q) { return static_cast<Qubit>(std::find(local.begin(), local.end(), q) - local.begin()); };
    for (auto& t : g.targets) t = map(t);
    for (auto& cc : g.controls) cc.qubit = map(cc.qubit);
    c.append(std::move(g));
  }
  c.add_global_phase(seq.phase);
  const Eigen::MatrixXcd u = to_unitary(c);
  Eigen::MatrixXcd m;
  bool diagonal = true;
  for (Eigen::Index j = 0; j < u.cols() && diagonal; ++j)
    for (Eigen::Index i = 0; i < u.rows() && diagonal; ++i) diagonal = i == j || u(i, j) == cplx(0.0, 0.0);
  if (diagonal) {
    // Phase gates (z, s, t, p, rz, ...): each phase to the power on its own, by angle doubling for
    // an integer k, so that pow(2**52 + 1) @ t is exactly t.
    m = Eigen::MatrixXcd::Zero(u.rows(), u.cols());
    for (Eigen::Index i = 0; i < u.rows(); ++i) m(i, i) = std::polar(1.0, phase_power(std::arg(u(i, i)), k));
  } else if (integer) {
    // Each squaring or product is three d x d matrix products (with the re-unitarising step): a
    // power whose products would pass kMaxPowerWork (d^3 per product; some 10^11 flops, tens of
    // seconds) is refused rather than left to run for minutes (k near 1e308 on 10 qubits).
    const double products = 3.0 * (2.0 * static_cast<double>(std::bit_width(k.magnitude)) + k.shift);
    const double d = static_cast<double>(u.rows());
    constexpr double kMaxPowerWork = 2e10;
    if (products * d * d * d > kMaxPowerWork)
      fail(pos, "pow(" + k.text() + ") @ on " + std::to_string(local.size()) + " qubits needs " +
                    std::to_string(static_cast<long long>(products)) + " products of " + std::to_string(u.rows()) +
                    "x" + std::to_string(u.rows()) + " matrices, more than allowed (" +
                    std::to_string(static_cast<long long>(kMaxPowerWork)) +
                    " multiply-adds); use a smaller power or fewer qubits");
    m = integer_power(k.negative ? Eigen::MatrixXcd(u.adjoint()) : u, k);
  } else {
    // A unitary is normal, so its Schur form U = Q T Q^H has T diagonal (to rounding) and Q unitary:
    // U^k = Q diag(t_ii^k) Q^H is unitary by construction and exact for degenerate eigenvalues (a
    // layer of h, a swap), where an eigenvector matrix need not be orthogonal or even invertible.
    // On 10 qubits (1024 x 1024) it takes tens of seconds, the order of the largest integer power
    // that kMaxPowerWork lets through.
    const Eigen::ComplexSchur<Eigen::MatrixXcd> schur(u);
    Eigen::VectorXcd phases = schur.matrixT().diagonal();
    for (Eigen::Index i = 0; i < phases.size(); ++i) {
      double a = std::arg(phases[i]);
      if (a < -std::numbers::pi + 1e-12) a += kTwoPi;  // principal branch: arguments in (-pi, pi]
      phases[i] = std::exp(cplx(0.0, k.value * a));
    }
    m = schur.matrixU() * phases.asDiagonal() * schur.matrixU().adjoint();
  }
  Sequence out;
  out.gates.push_back(gates::unitary(m, local));
  count(1, pos);
  return out;
}

void Interpreter::gphase(const Stmt& s) {
  if (s.params.size() != 1) fail(s.pos, "gphase takes 1 parameter, found " + std::to_string(s.params.size()));
  const std::vector<Mod> mods = modifiers(s.modifiers);
  const std::vector<double> params = gate_params(s);
  int controls = 0;
  for (const auto& m : mods)
    if (m.kind == ast::Modifier::Ctrl || m.kind == ast::Modifier::NegCtrl) controls += m.count;
  if (static_cast<int>(s.args.size()) != controls && !(controls == 0 && !s.args.empty()))
    fail(s.pos, "gphase takes " + std::to_string(controls) + " qubit argument" + (controls == 1 ? "" : "s") +
                    " with its modifiers, found " + std::to_string(s.args.size()));
  if (controls == 0) {
    for (const auto& a : s.args) resolve(*a);  // gphase(t) q; names its qubits but acts on all alike
    Sequence seq;
    seq.phase = params[0];
    for (std::size_t m = mods.size(); m-- > 0;)  // innermost first, as on gates
      if (mods[m].kind == ast::Modifier::Inv) invert(seq);
      else if (mods[m].kind == ast::Modifier::Pow) seq = power(std::move(seq), mods[m].power, {}, s.pos);
    emit(std::move(seq), s.pos);
    return;
  }
  apply_call(s, mods, 0, [&](const std::vector<Qubit>&, int) {
    Sequence seq;
    seq.phase = params[0];
    return seq;
  }, 1);
}

void Interpreter::reset(const Stmt& s) {
  const QubitRef r = resolve(*s.args[0]);
  for (Qubit q : r.qubits) {
    if (mode_ == Mode::Run) {
      machine_->reset(q);
      continue;
    }
    Gate g = gates::reset(q);
    if (cond_) g.condition = cond_;
    push(std::move(g), s.pos);
  }
}

void Interpreter::barrier(const Stmt& s) {
  std::vector<Qubit> qs;
  for (const auto& a : s.args)
    for (Qubit q : resolve(*a).qubits)
      if (std::find(qs.begin(), qs.end(), q) == qs.end()) qs.push_back(q);
  if (s.args.empty() && !collect_)
    for (int i = 0; i < num_qubits_; ++i) qs.push_back(i);
  if (qs.empty()) return;
  Sequence seq;
  seq.gates.push_back(gates::barrier(qs));
  emit(std::move(seq), s.pos);
}

// Measures `q` into `target` (null: the outcome is dropped).
void Interpreter::measure_into(const Expr& qubit, const Expr* target, const ast::Pos& pos) {
  const QubitRef q = resolve(qubit);
  if (!target) {
    if (mode_ == Mode::Lower) dynamic(pos, "'measure' without a target");
    std::vector<std::uint8_t> dropped;
    machine_->measure_all(q.qubits, dropped);
    return;
  }
  const Expr* base = target->kind == Expr::Index ? target->args[0].get() : target;
  if (base->kind != Expr::Name) fail(target->pos, "expected a bit or bit register to measure into");
  Symbol& c = lookup(base->text, base->pos);
  // Bits of an int, uint or angle may be written one by one (`measure q -> a[0];`), as the
  // spec's bit-level access allows; the whole variable takes only bits.
  const bool bit_level = c.kind == Symbol::Var && target->kind == Expr::Index &&
                         (c.type.b == B::Int || c.type.b == B::Uint || c.type.b == B::Angle);
  if (c.kind != Symbol::Var || (c.type.b != B::Bit && !bit_level))
    fail(target->pos, "'" + base->text + "' is " + (c.kind == Symbol::Var ? "a " + type_name(c.type) : std::string("not a variable")) +
                          "; a measurement goes into a bit, a bit register or bits of an int, uint or angle (a[i])");
  std::vector<long long> bits;
  if (target->kind == Expr::Index) bits = bit_indices(c, base->text, *target);
  else
    for (long long i = 0; i < c.type.w; ++i) bits.push_back(i);
  const std::size_t nbits = bits.size();
  const bool qsingle = q.single, csingle = target->kind == Expr::Index ? (target->args[1]->kind != Expr::Range && target->args[1]->kind != Expr::Set) : !c.type.reg;
  if (qsingle != csingle)  // the sizes may well be equal: the cause is mixing a register and a bit
    fail(target->pos, "measure: cannot measure " + std::string(qsingle ? "qubit '" : "quantum register '") + q.name +
                          "' into " + (csingle ? "bit '" : "classical register '") + base->text +
                          "'; measure a qubit into a bit or a register into a register of the same size");
  if (q.qubits.size() != nbits) {
    const std::size_t qn = q.qubits.size();
    fail(target->pos, "measure: quantum register '" + q.name + "' has " + std::to_string(qn) + " qubit" +
                          (qn == 1 ? "" : "s") + " but classical register '" + base->text + "' has " +
                          std::to_string(nbits) + " bit" + (nbits == 1 ? "" : "s") +
                          "; registers measured together must have the same size");
  }
  if (cond_ && c.clbit >= 0)
    for (long long i : bits)
      if (cond_->first <= clbit_of(c, i) && clbit_of(c, i) < cond_->first + cond_->size)
        dynamic(pos, "a measurement into the bits its own condition reads");
  if (mode_ == Mode::Run) {
    std::vector<std::uint8_t> outcomes;
    machine_->measure_all(q.qubits, outcomes);
    for (std::size_t k = 0; k < nbits; ++k)
      write(c, base->text, make({B::Bit, 1, false}, outcomes[k]), pos, std::span(&bits[k], 1));
    return;
  }
  for (std::size_t k = 0; k < nbits; ++k) {
    if (c.clbit < 0) dynamic(pos, "a measurement into a local bit (only top-level bits are circuit bits)");
    Gate g = gates::measure(q.qubits[k], clbit_of(c, bits[k]));
    if (cond_) g.condition = cond_;
    push(std::move(g), pos);
    clbit_[static_cast<std::size_t>(clbit_of(c, bits[k]))] = -1;
  }
}

// -------------------------------------------------------------------------------------------
// Emitting.

void Interpreter::count(std::size_t n, const ast::Pos& pos) {
  if (mode_ != Mode::Lower) return;
  pending_ += n;
  if (ops_.size() + pending_ > p_.limits.max_operations) too_many(pos);
}

void Interpreter::too_many(const ast::Pos& pos) const {
  throw ResourceLimit(where(pos) + ": the circuit exceeds the limit of " + std::to_string(p_.limits.max_operations) + " operations");
}

void Interpreter::emit(Sequence seq, const ast::Pos& pos) {
  if (collect_) {
    collect_->phase = add_angles(collect_->phase, seq.phase);
    for (auto& g : seq.gates) collect_->gates.push_back(std::move(g));
    return;
  }
  pending_ = 0;
  if (mode_ == Mode::Run) {
    for (const auto& g : seq.gates)
      if (g.kind != GateKind::Barrier) machine_->apply(g);
    if (seq.phase != 0.0) machine_->global_phase(reduce_angle(seq.phase));
    return;
  }
  for (auto& g : seq.gates) {
    if (cond_) g.condition = cond_;
    push(std::move(g), pos);
  }
  if (!cond_) phase_ = add_angles(phase_, seq.phase);
}

void Interpreter::push(Gate g, const ast::Pos& pos) {
  if (ops_.size() >= p_.limits.max_operations) too_many(pos);
  ops_.push_back(std::move(g));
  where_.push_back(pos);
}

Circuit Interpreter::build(std::vector<ParseError>& errors) {
  return assemble(num_qubits_, num_clbits_, ops_, phase_, p_.limits.max_errors, errors,
                  [&](std::size_t i, const char* m) { return error_at(where_[i], m); });
}

}  // namespace qlasim::qasm::detail
