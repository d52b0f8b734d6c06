// The OpenQASM writers: to_qasm2 (qelib1.inc gates only) and to_qasm3 (stdgates.inc + modifiers).
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <numeric>
#include <numbers>
#include <set>
#include <sstream>

#include "circuit/error.hpp"
#include "circuit/passes/decompose.hpp"
#include "circuit/qasm/qasm.hpp"

namespace qlasim::qasm {
namespace {

using std::numbers::pi;

// M = e^{i alpha} u3(theta, phi, lambda), exactly (up to rounding).
struct Euler {
  double alpha, theta, phi, lambda;
};

double tidy(double a) {
  double r = std::remainder(a, 2 * pi);
  if (std::abs(r) < 1e-15) r = 0.0;
  return r;
}

Euler euler(const Eigen::Matrix2cd& m) {
  const double a00 = std::abs(m(0, 0)), a10 = std::abs(m(1, 0));
  Euler e{};
  e.theta = 2 * std::atan2(a10, a00);
  constexpr double tiny = 1e-14;
  if (a00 < tiny) {
    e.lambda = 0.0;
    e.alpha = std::arg(-m(0, 1));
    e.phi = std::arg(m(1, 0)) - e.alpha;
  } else if (a10 < tiny) {
    e.phi = 0.0;
    e.alpha = std::arg(m(0, 0));
    e.lambda = std::arg(m(1, 1)) - e.alpha;
  } else {
    e.alpha = std::arg(m(0, 0));
    e.phi = std::arg(m(1, 0)) - e.alpha;
    e.lambda = std::arg(-m(0, 1)) - e.alpha;
  }
  e.alpha = tidy(e.alpha);
  e.phi = tidy(e.phi);
  e.lambda = tidy(e.lambda);
  return e;
}

// The classical bits split into registers so that every condition compares one whole register.
// With `bit_conditions` (OpenQASM 3.0, which can test one bit: `if (c[2] == 1)`), a condition on
// one bit needs no register of its own and is written as that bit of the register holding it.
struct ClassicalLayout {
  struct Reg {
    std::string name;
    int offset, size;
  };
  std::vector<Reg> regs;
  std::vector<int> reg_of_bit;

  bool bit_conditions;

  ClassicalLayout(const Circuit& c, const char* who, bool one_bit) : bit_conditions(one_bit) {
    const int m = c.num_clbits();
    std::set<int> cuts = {0, m};
    std::vector<Condition> conds;
    for (const auto& g : c.ops())
      if (g.condition && !(bit_conditions && g.condition->size == 1)) {
        cuts.insert(g.condition->first);
        cuts.insert(g.condition->first + g.condition->size);
        conds.push_back(*g.condition);
      }
    for (const auto& k : conds)
      for (int cut : cuts)
        if (cut > k.first && cut < k.first + k.size)
          throw InvalidArgument(std::string(who) + ": a condition on classical bits " + std::to_string(k.first) + ".." +
                                std::to_string(k.first + k.size - 1) +
                                " overlaps another condition's register; OpenQASM compares whole registers, so "
                                "conditions must use disjoint or identical bit ranges");
    std::vector<int> v(cuts.begin(), cuts.end());
    for (std::size_t i = 0; i + 1 < v.size(); ++i)
      if (v[i + 1] > v[i]) regs.push_back({"", v[i], v[i + 1] - v[i]});
    reg_of_bit.assign(static_cast<std::size_t>(m), 0);
    for (std::size_t r = 0; r < regs.size(); ++r) {
      regs[r].name.assign(1, 'c');
      if (regs.size() > 1) regs[r].name += std::to_string(r);
      for (int b = 0; b < regs[r].size; ++b) reg_of_bit[static_cast<std::size_t>(regs[r].offset + b)] = static_cast<int>(r);
    }
  }

  std::string bit(int b) const {
    const Reg& r = regs[static_cast<std::size_t>(reg_of_bit[static_cast<std::size_t>(b)])];
    return r.name + "[" + std::to_string(b - r.offset) + "]";
  }
  std::string condition(const Condition& k) const {
    const Reg& r = regs[static_cast<std::size_t>(reg_of_bit[static_cast<std::size_t>(k.first)])];
    if (bit_conditions && k.size == 1 && r.size != 1) return bit(k.first) + "==" + std::to_string(k.value);
    return r.name + "==" + std::to_string(k.value);
  }
};

std::string q(Qubit i) { return "q[" + std::to_string(i) + "]"; }

std::string params(std::initializer_list<double> ps) {
  std::string s = "(";
  bool first = true;
  for (double p : ps) {
    if (!first) s += ",";
    s += format_angle(p);
    first = false;
  }
  return s + ")";
}

// ---------------------------------------------------------------------------------------------
// OpenQASM 2.0

// The gate alone (its condition dropped: the writer puts it on every emitted line) through the
// cx-u decompose pass. depth > 0 means the pass returned a gate the writer cannot say either.
DecomposeResult decompose_alone(const Gate& g, int num_qubits, const char* writer, int depth) {
  if (depth > 0)
    throw InvalidArgument(std::string(writer) + ": the decompose pass returned gate '" + g.name() +
                          "', which is not in its basis");
  Gate bare = g;
  bare.condition.reset();
  Circuit one_gate(num_qubits);
  one_gate.append(bare);
  return decompose(one_gate, Basis::CxU);
}

class Writer2 {
 public:
  explicit Writer2(const Circuit& c) : c_(c), layout_(c, "to_qasm2", false) {}

  std::string run() {
    for (const auto& g : c_.ops()) op(g);
    std::ostringstream out;
    out << "OPENQASM 2.0;\ninclude \"qelib1.inc\";\n";
    // Modulo 2 pi (accumulated phases grow: a register's 689*pi/13 = 53 pi is pi); none when that is 0.
    if (const std::string phase = format_phase(c_.global_phase()); phase != "0")
      out << "// global phase " << phase << " dropped (OpenQASM 2.0 cannot express it)\n";
    if (c_.num_qubits() > 0) out << "qreg q[" << c_.num_qubits() << "];\n";
    if (ancillas_ > 0)
      out << "qreg anc[" << ancillas_ << "];  // ancillas of decomposed gates, |0> before and after each use\n";
    for (const auto& r : layout_.regs) out << "creg " << r.name << "[" << r.size << "];\n";
    out << body_.str();
    return out.str();
  }

 private:
  std::string qubit(Qubit i) const {
    if (i < c_.num_qubits()) return q(i);
    return "anc[" + std::to_string(i - c_.num_qubits()) + "]";
  }

  void line(const std::string& s) {
    if (prefix_.empty()) body_ << s << ";\n";
    else body_ << prefix_ << s << ";\n";
  }

  void op(const Gate& g) {
    prefix_ = g.condition ? "if(" + layout_.condition(*g.condition) + ") " : "";
    switch (g.kind) {
      case GateKind::Measure:
        for (std::size_t i = 0; i < g.targets.size(); ++i)
          line("measure " + qubit(g.targets[i]) + " -> " + layout_.bit(g.clbits[i]));
        return;
      case GateKind::Reset:
        for (Qubit t : g.targets) line("reset " + qubit(t));
        return;
      case GateKind::Barrier: {
        if (g.targets.empty()) return;  // a barrier on no qubit (a circuit without qubits) orders nothing
        std::string s = "barrier ";
        for (std::size_t i = 0; i < g.targets.size(); ++i) s += (i ? "," : "") + qubit(g.targets[i]);
        line(s);
        return;
      }
      default:
        gate(g, 0);
    }
  }

  void one(const std::string& name, Qubit t) { line(name + " " + qubit(t)); }
  void two(const std::string& name, Qubit a, Qubit b) { line(name + " " + qubit(a) + "," + qubit(b)); }

  // Controlled-u3, exactly (the control's phase included), in u1/u3/cx: the same meaning under
  // the original qelib1.inc and Qiskit's.
  void cu3(const Euler& e, Qubit c, Qubit t) {
    const double control_phase = tidy(e.alpha + (e.lambda + e.phi) / 2);
    if (control_phase != 0.0) one("u1" + params({control_phase}), c);
    const double pre = tidy((e.lambda - e.phi) / 2);
    if (pre != 0.0) one("u1" + params({pre}), t);
    two("cx", c, t);
    one("u3" + params({-e.theta / 2, 0.0, tidy(-(e.phi + e.lambda) / 2)}), t);
    two("cx", c, t);
    one("u3" + params({e.theta / 2, e.phi, 0.0}), t);
  }

  void gate(const Gate& g, int depth) {
    // Controls on |0>: conjugate them with x.
    if (g.has_negated_controls()) {
      Gate plain = g;
      std::vector<Qubit> flipped;
      for (auto& c : plain.controls)
        if (!c.value) {
          c.value = true;
          flipped.push_back(c.qubit);
        }
      for (Qubit f : flipped) one("x", f);
      gate(plain, depth);
      for (Qubit f : flipped) one("x", f);
      return;
    }
    const std::size_t nc = g.controls.size();
    const Qubit t = g.targets[0];
    if (nc == 0) {
      switch (g.kind) {
        case GateKind::I: return one("id", t);
        case GateKind::X: return one("x", t);
        case GateKind::Y: return one("y", t);
        case GateKind::Z: return one("z", t);
        case GateKind::H: return one("h", t);
        case GateKind::S: return one("s", t);
        case GateKind::Sdg: return one("sdg", t);
        case GateKind::T: return one("t", t);
        case GateKind::Tdg: return one("tdg", t);
        case GateKind::SX: return one("sx", t);
        case GateKind::RX: return one("rx" + params({g.params[0]}), t);
        case GateKind::RY: return one("ry" + params({g.params[0]}), t);
        case GateKind::RZ: return one("rz" + params({g.params[0]}), t);
        case GateKind::P: return one("u1" + params({g.params[0]}), t);
        case GateKind::U:
          if (g.params[0] == 0.0 && g.params[1] == 0.0) return one("u1" + params({g.params[2]}), t);  // the same matrix
          return one("u3" + params({g.params[0], g.params[1], g.params[2]}), t);
        case GateKind::U2: return one("u2" + params({g.params[0], g.params[1]}), t);
        case GateKind::Swap: return two("swap", g.targets[0], g.targets[1]);
        case GateKind::SXdg:
        case GateKind::Unitary:
          if (g.targets.size() == 1) {
            const Euler e = euler(target_matrix(g));  // e.alpha is a global phase: dropped
            return one("u3" + params({e.theta, e.phi, e.lambda}), t);
          }
          return general(g, depth);
        default: break;
      }
    } else if (nc == 1) {
      const Qubit c = g.controls[0].qubit;
      switch (g.kind) {
        case GateKind::I: return one("id", t);
        case GateKind::X: return two("cx", c, t);
        case GateKind::Y: return two("cy", c, t);
        case GateKind::Z: return two("cz", c, t);
        case GateKind::H: return two("ch", c, t);
        case GateKind::RZ: return two("crz" + params({g.params[0]}), c, t);
        case GateKind::P: return two("cu1" + params({g.params[0]}), c, t);
        case GateKind::S: return two("cu1" + params({pi / 2}), c, t);
        case GateKind::Sdg: return two("cu1" + params({-pi / 2}), c, t);
        case GateKind::T: return two("cu1" + params({pi / 4}), c, t);
        case GateKind::Tdg: return two("cu1" + params({-pi / 4}), c, t);
        case GateKind::Swap: return line("cswap " + qubit(c) + "," + qubit(g.targets[0]) + "," + qubit(g.targets[1]));
        default:
          if (g.targets.size() == 1) return cu3(euler(target_matrix(g)), c, t);
          return general(g, depth);
      }
    } else if (nc == 2 && g.kind == GateKind::X) {
      return line("ccx " + qubit(g.controls[0].qubit) + "," + qubit(g.controls[1].qubit) + "," + qubit(t));
    } else if (nc == 2 && g.kind == GateKind::Z) {
      one("h", t);
      line("ccx " + qubit(g.controls[0].qubit) + "," + qubit(g.controls[1].qubit) + "," + qubit(t));
      return one("h", t);
    }
    general(g, depth);
  }

  // Everything qelib1.inc cannot say in one or two gates: decomposed into cx + u3 by the
  // decompose pass, written in place.
  void general(const Gate& g, int depth) {
    const DecomposeResult r = decompose_alone(g, c_.num_qubits(), "to_qasm2", depth);
    ancillas_ = std::max(ancillas_, r.ancillas);
    for (const auto& d : r.circuit.ops()) {
      if (!d.is_unitary()) continue;  // barriers
      gate(d, depth + 1);
    }
  }

  const Circuit& c_;
  ClassicalLayout layout_;
  std::ostringstream body_;
  std::string prefix_;
  int ancillas_ = 0;
};

// ---------------------------------------------------------------------------------------------
// OpenQASM 3.0

class Writer3 {
 public:
  explicit Writer3(const Circuit& c) : c_(c), layout_(c, "to_qasm3", true), phase_(c.global_phase()) {}

  std::string run() {
    const auto& ops = c_.ops();
    for (std::size_t i = 0; i < ops.size(); ++i) {
      if (measures_all(i)) {
        prefix_.clear();
        line("c = measure q");
        i += static_cast<std::size_t>(c_.num_qubits()) - 1;
        continue;
      }
      op(ops[i]);
    }
    std::ostringstream out;
    out << "OPENQASM 3.0;\ninclude \"stdgates.inc\";\n";
    if (c_.num_qubits() > 0) out << "qubit[" << c_.num_qubits() << "] q;\n";
    if (ancillas_ > 0)
      out << "qubit[" << ancillas_ << "] anc;  // ancillas of decomposed gates, |0> before and after each use\n";
    for (const auto& r : layout_.regs) out << "bit[" << r.size << "] " << r.name << ";\n";
    const double ph = tidy(phase_);
    if (ph != 0.0) out << "gphase(" << format_angle(ph) << ");\n";
    out << body_.str();
    return out.str();
  }

 private:
  std::string qubit(Qubit i) const {
    if (i < c_.num_qubits()) return q(i);
    return "anc[" + std::to_string(i - c_.num_qubits()) + "]";
  }

  void line(const std::string& s) { body_ << prefix_ << s << ";\n"; }

  void op(const Gate& g) {
    prefix_ = g.condition ? "if (" + spaced(layout_.condition(*g.condition)) + ") " : "";
    switch (g.kind) {
      case GateKind::Measure: {
        for (std::size_t i = 0; i < g.targets.size(); ++i)
          line(layout_.bit(g.clbits[i]) + " = measure " + qubit(g.targets[i]));
        return;
      }
      case GateKind::Reset:
        for (Qubit t : g.targets) line("reset " + qubit(t));
        return;
      case GateKind::Barrier: {
        if (g.targets.empty()) return;  // a barrier on no qubit (a circuit without qubits) orders nothing
        if (static_cast<int>(g.targets.size()) == c_.num_qubits()) {
          bool all = true;
          for (std::size_t i = 0; i < g.targets.size(); ++i) all = all && g.targets[i] == static_cast<Qubit>(i);
          if (all) return line("barrier q");
        }
        std::string s = "barrier ";
        for (std::size_t i = 0; i < g.targets.size(); ++i) s += (i ? ", " : "") + qubit(g.targets[i]);
        return line(s);
      }
      default:
        gate(g, 0);
    }
  }

  // ops[i..i+n) measure q[k] into c[k] for every k, unconditioned, and c is the only register.
  bool measures_all(std::size_t i) const {
    const int n = c_.num_qubits();
    if (n == 0 || n != c_.num_clbits() || layout_.regs.size() != 1 || i + static_cast<std::size_t>(n) > c_.size())
      return false;
    for (int k = 0; k < n; ++k) {
      const Gate& g = c_.ops()[i + static_cast<std::size_t>(k)];
      if (g.kind != GateKind::Measure || g.condition || g.targets.size() != 1 || g.targets[0] != k || g.clbits[0] != k)
        return false;
    }
    return true;
  }

  static std::string spaced(const std::string& cond) {
    const auto at = cond.find("==");
    return cond.substr(0, at) + " == " + cond.substr(at + 2);
  }

  // The modifier prefix and control operands of a gate's controls: one modifier per run of equal
  // control values, in the gate's control order ("ctrl(2) @ negctrl @ x a, b, c, t").
  static std::string modifiers(const std::vector<Control>& cs, std::vector<Qubit>& operands) {
    std::string s;
    for (std::size_t i = 0; i < cs.size();) {
      std::size_t j = i;
      while (j < cs.size() && cs[j].value == cs[i].value) operands.push_back(cs[j++].qubit);
      s += cs[i].value ? "ctrl" : "negctrl";
      if (j - i > 1) {
        s += '(';
        s += std::to_string(j - i);
        s += ')';
      }
      s += " @ ";
      i = j;
    }
    return s;
  }

  void emit(const std::vector<Control>& cs, const std::string& base, const std::vector<Qubit>& targets) {
    std::vector<Qubit> operands;
    std::string s = modifiers(cs, operands) + base + " ";
    operands.insert(operands.end(), targets.begin(), targets.end());
    for (std::size_t i = 0; i < operands.size(); ++i) s += (i ? ", " : "") + qubit(operands[i]);
    line(s);
  }

  void gate(const Gate& g, int depth) {
    std::string base;
    switch (g.kind) {
      case GateKind::I: base = "id"; break;
      case GateKind::X: base = "x"; break;
      case GateKind::Y: base = "y"; break;
      case GateKind::Z: base = "z"; break;
      case GateKind::H: base = "h"; break;
      case GateKind::S: base = "s"; break;
      case GateKind::Sdg: base = "sdg"; break;
      case GateKind::T: base = "t"; break;
      case GateKind::Tdg: base = "tdg"; break;
      case GateKind::SX: base = "sx"; break;
      case GateKind::SXdg: base = "inv @ sx"; break;
      case GateKind::RX: base = "rx" + params({g.params[0]}); break;
      case GateKind::RY: base = "ry" + params({g.params[0]}); break;
      case GateKind::RZ: base = "rz" + params({g.params[0]}); break;
      case GateKind::P: base = "p" + params({g.params[0]}); break;
      case GateKind::U: base = "U" + params({g.params[0], g.params[1], g.params[2]}); break;
      case GateKind::U2: base = "U" + params({pi / 2, g.params[0], g.params[1]}); break;
      case GateKind::Swap: base = "swap"; break;
      case GateKind::Unitary:
        if (g.targets.size() == 1) {
          const Euler e = euler(*g.matrix);
          if (g.controls.empty()) {
            phase_ += e.alpha;
          } else if (e.alpha != 0.0) {
            // The phase becomes a phase on the controls: p(alpha) on the last, controlled by the rest.
            std::vector<Control> rest(g.controls.begin(), g.controls.end() - 1);
            const Control last = g.controls.back();
            if (!last.value) emit({}, "x", {last.qubit});
            emit(rest, "p" + params({e.alpha}), {last.qubit});
            if (!last.value) emit({}, "x", {last.qubit});
          }
          base = "U" + params({e.theta, e.phi, e.lambda});
          break;
        }
        return general(g, depth);
      default:
        throw InvalidArgument("to_qasm3: unexpected operation '" + g.name() + "'");
    }
    emit(g.controls, base, g.targets);
  }

  void general(const Gate& g, int depth) {
    const DecomposeResult r = decompose_alone(g, c_.num_qubits(), "to_qasm3", depth);
    ancillas_ = std::max(ancillas_, r.ancillas);
    phase_ += r.circuit.global_phase();
    for (const auto& d : r.circuit.ops())
      if (d.is_unitary()) gate(d, depth + 1);
  }

  const Circuit& c_;
  ClassicalLayout layout_;
  std::ostringstream body_;
  std::string prefix_;
  double phase_;
  int ancillas_ = 0;
};

std::string shortest(double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), r.ptr);
  // OpenQASM 2.0 reals need a digit and a point before an exponent ("1e-05" -> "1.0e-05").
  const auto e = s.find('e');
  if (e != std::string::npos && s.substr(0, e).find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

}  // namespace

namespace {

// k and m with (k * pi) / m == v exactly, as the parser reads "k*pi/m" (-pi/m as (-pi)/m), for
// the smallest m <= 64 (|k| <= 4096); m = 0 when there are none.
struct PiFraction {
  long long k = 0;
  int m = 0;
};
PiFraction pi_fraction(double v) {
  for (int m = 1; m <= 64; ++m) {
    const double k = std::round(v * m / pi);
    if (k == 0.0 || std::abs(k) > 4096) continue;
    if ((k * pi) / m == v) return {static_cast<long long>(k), m};
  }
  return {};
}

std::string fraction_text(long long k, int m) {
  std::string s = k == 1 ? "pi" : k == -1 ? "-pi" : std::to_string(k) + "*pi";
  if (m != 1) s += "/" + std::to_string(m);
  return s;
}

}  // namespace

std::string format_angle(double v) {
  if (v == 0.0) return "0";
  if (!std::isfinite(v)) throw InvalidArgument("format_angle: value is not finite");
  const PiFraction f = pi_fraction(v);
  return f.m != 0 ? fraction_text(f.k, f.m) : shortest(v);
}

std::string format_phase(double v) {
  if (!std::isfinite(v)) throw InvalidArgument("format_phase: value is not finite");
  if (const PiFraction f = pi_fraction(v); f.m != 0) {
    // k pi / m modulo 2 pi, in whole numbers: k into (-m, m], then in lowest terms.
    long long k = f.k % (2 * f.m);
    if (k > f.m) k -= 2 * f.m;
    if (k <= -f.m) k += 2 * f.m;
    if (k == 0) return "0";
    const long long g = std::gcd(k, static_cast<long long>(f.m));
    return fraction_text(k / g, static_cast<int>(f.m / g));
  }
  const double r = reduce_angle(v);
  return r == 0.0 ? "0" : shortest(r);
}

std::string to_qasm2(const Circuit& c) { return Writer2(c).run(); }
std::string to_qasm3(const Circuit& c) { return Writer3(c).run(); }

}  // namespace qlasim::qasm
