#include "circuit/passes/decompose.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include "circuit/error.hpp"

namespace qlasim {
namespace {

using std::numbers::pi;
constexpr cplx kI{0.0, 1.0};
// Below this an entry or an angle counts as zero when choosing a formula; it never hides an
// error larger than itself in the result.
constexpr double kZero = 1e-12;
// How close an angle must be to a multiple of pi/4 for the Clifford+T basis.
constexpr double kSnap = 1e-9;

std::string show(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// Angle reduced to (-pi, pi].
double wrap(double a) {
  double r = std::remainder(a, 2 * pi);
  if (r <= -pi) r += 2 * pi;
  return r;
}

bool is_zero_angle(double a) { return std::abs(wrap(a)) < kZero; }

// m = e^{i alpha} u3(theta, phi, lambda), the OpenQASM u3 (= P(phi) Ry(theta) P(lambda)).
struct Euler {
  double theta = 0, phi = 0, lambda = 0, alpha = 0;
};

Euler euler_of(const Eigen::Matrix2cd& m) {
  Euler e;
  const double c = std::abs(m(0, 0)), s = std::abs(m(1, 0));
  e.theta = 2 * std::atan2(s, c);
  if (s < kZero) {  // diagonal
    e.alpha = std::arg(m(0, 0));
    e.lambda = wrap(std::arg(m(1, 1)) - e.alpha);
  } else if (c < kZero) {  // anti-diagonal: choose lambda = 0
    e.alpha = std::arg(-m(0, 1));
    e.phi = wrap(std::arg(m(1, 0)) - e.alpha);
  } else {
    e.alpha = std::arg(m(0, 0));
    e.phi = wrap(std::arg(m(1, 0)) - e.alpha);
    e.lambda = wrap(std::arg(-m(0, 1)) - e.alpha);
  }
  return e;
}

// m = e^{i alpha} W diag(e^{-i gamma}, e^{i gamma}) W^dagger with W = Rz(a) Ry(b): W|0> is the
// Bloch vector n = (sin b cos a, sin b sin a, cos b) of the rotation e^{-i alpha} m = R_n(2 gamma).
struct Spectral {
  double alpha = 0, gamma = 0, a = 0, b = 0;
};

Spectral spectral_of(const Eigen::Matrix2cd& m) {
  Spectral r;
  r.alpha = std::arg(m.determinant()) / 2;
  const Eigen::Matrix2cd v = std::exp(-kI * r.alpha) * m;  // in SU(2): cos g I - i sin g (n . sigma)
  const double sx = -v(1, 0).imag(), sy = v(1, 0).real(), sz = -v(0, 0).imag();
  const double sn = std::sqrt(sx * sx + sy * sy + sz * sz);
  r.gamma = std::atan2(sn, v(0, 0).real());
  if (sn < kZero) return r;  // a multiple of the identity: W = I
  r.b = std::atan2(std::sqrt(sx * sx + sy * sy), sz);
  r.a = std::atan2(sy, sx);
  return r;
}

Eigen::Matrix2cd rz_ry(double a, double b) {  // Rz(a) Ry(b)
  Eigen::Matrix2cd rz, ry;
  rz << std::exp(-kI * (a / 2)), 0, 0, std::exp(kI * (a / 2));
  ry << std::cos(b / 2), -std::sin(b / 2), std::sin(b / 2), std::cos(b / 2);
  return rz * ry;
}

Eigen::Matrix2cd matrix_x() {
  Eigen::Matrix2cd m;
  m << 0, 1, 1, 0;
  return m;
}

// A one-qubit Clifford+T token: a diagonal power of T (eighths of a turn, 1..7), or h, x, y.
struct Token {
  enum Kind { Diag, H, X, Y } kind;
  int eighths = 0;
};

// Emits the gates of one decomposed op into `ops`, tracking the global phase and the ancillas used.
// Ancillas are qubits num_qubits.. and are always returned to |0>.
class Emitter {
 public:
  Emitter(Basis basis, int num_qubits)
      : basis_(basis), n_(num_qubits), word_(static_cast<std::size_t>(num_qubits)),
        fused_(static_cast<std::size_t>(num_qubits)) {}

  std::vector<Gate>& ops() { return ops_; }
  double phase() const { return phase_; }
  int ancillas() const { return ancillas_; }

  void gate(const Gate& g) {
    context_ = g.name();
    for (std::size_t i = 0; i < g.params.size(); ++i) context_ += (i == 0 ? "(" : ", ") + show(g.params[i]);
    if (!g.params.empty()) context_ += ")";
    if (!g.is_unitary()) {
      for (Qubit q : g.targets) flush(q);
      append_as_is(g);
      return;
    }
    if (g.condition) {
      // A conditioned op: its pieces carry the condition, and its phase is a phase of one
      // measurement branch only, which no later operation can observe; it is dropped.
      flush_all();
      condition_ = g.condition;
      unitary(g);
      flush_all();
      condition_.reset();
      return;
    }
    unitary(g);
  }

  void flush_all() {
    for (std::size_t q = 0; q < std::max(word_.size(), fused_.size()); ++q) flush(static_cast<Qubit>(q));
  }

 private:
  // ---- the decomposition of one unitary op --------------------------------------------------
  void unitary(const Gate& g) {
    switch (g.kind) {
      case GateKind::I:
        return;
      case GateKind::Swap: {
        const Qubit a = g.targets[0], b = g.targets[1];
        if (g.controls.empty()) {
          cx(a, b), cx(b, a), cx(a, b);
          return;
        }
        std::vector<Control> cs = g.controls;
        cs.push_back({a, true});
        cx(b, a);
        controlled(matrix_x(), cs, b);
        cx(b, a);
        return;
      }
      case GateKind::Unitary:
        if (g.targets.size() == 1) {
          controlled(*g.matrix, g.controls, g.targets[0]);
          return;
        }
        two_level(*g.matrix, g.targets, g.controls);
        return;
      default:
        controlled(one_qubit_matrix(g.kind, g.params), g.controls, g.targets[0]);
        return;
    }
  }

  // m on target t, under `controls` (any values).
  void controlled(const Eigen::Matrix2cd& m, const std::vector<Control>& controls, Qubit t) {
    std::vector<Qubit> cs;
    for (const auto& c : controls)
      if (!c.value) x(c.qubit);
    for (const auto& c : controls) cs.push_back(c.qubit);
    positive_controlled(m, cs, t);
    for (const auto& c : controls)
      if (!c.value) x(c.qubit);
  }

  void positive_controlled(const Eigen::Matrix2cd& m, std::vector<Qubit> cs, Qubit t) {
    if (cs.empty()) {
      one_qubit(m, t);
      return;
    }
    std::vector<Qubit> all = cs;
    all.push_back(t);
    if ((m - matrix_x()).cwiseAbs().maxCoeff() < kZero) {
      if (cs.size() == 1) {
        cx(cs[0], t);
      } else {
        h(t);
        all_ones_phase(pi, all);
        h(t);
      }
      return;
    }
    if (std::abs(m(0, 1)) < kZero && std::abs(m(1, 0)) < kZero) {
      // diag(d0, d1) under controls: phase d0 on "all controls 1", then d1/d0 on "all qubits 1".
      all_ones_phase(std::arg(m(0, 0)), cs);
      all_ones_phase(std::arg(m(1, 1) / m(0, 0)), all);
      return;
    }
    // m = e^{i alpha} W diag(e^{-i gamma}, e^{i gamma}) W^dagger: the controls only reach the diagonal.
    const Spectral sp = spectral_of(m);
    const Eigen::Matrix2cd w = rz_ry(sp.a, sp.b);
    one_qubit(w.adjoint(), t);
    all_ones_phase(sp.alpha - sp.gamma, cs);
    all_ones_phase(2 * sp.gamma, all);
    one_qubit(w, t);
  }

  // e^{i lambda} on the basis states where every qubit of `wires` is 1.
  void all_ones_phase(double lambda, const std::vector<Qubit>& wires) {
    if (is_zero_angle(lambda)) return;
    const std::size_t m = wires.size();
    if (m == 1) {
      phase_gate(lambda, wires[0]);
      return;
    }
    std::size_t direct = m;  // how many wires the phase polynomial may span
    if (basis_ == Basis::CliffordT) {
      const int e = eighths(lambda, "phase");
      direct = (e % 2 != 0) ? 1 : (e % 4 != 0) ? 2 : 3;
    }
    if (m <= direct) {
      if (m == 2 && is_zero_angle(lambda - pi)) {  // cz
        h(wires[1]), cx(wires[0], wires[1]), h(wires[1]);
        return;
      }
      phase_polynomial(lambda, wires);
      return;
    }
    // Clifford+T: AND the first m - direct + 1 wires into a chain of clean ancillas, apply the
    // phase on the last ancilla and the remaining wires, and uncompute the chain.
    const std::size_t chain = m - direct;
    ancillas_ = std::max(ancillas_, static_cast<int>(chain));
    std::vector<Qubit> anc;
    for (std::size_t i = 0; i < chain; ++i) anc.push_back(n_ + static_cast<Qubit>(i));
    grow_pending();
    for (std::size_t i = 0; i < chain; ++i) and_gate(i == 0 ? wires[0] : anc[i - 1], wires[i + 1], anc[i]);
    std::vector<Qubit> rest{anc.back()};
    for (std::size_t i = chain + 1; i < m; ++i) rest.push_back(wires[i]);
    all_ones_phase(lambda, rest);
    for (std::size_t i = chain; i-- > 0;) and_gate(i == 0 ? wires[0] : anc[i - 1], wires[i + 1], anc[i]);
  }

  // Toffoli onto a clean ancilla, up to a diagonal phase (the 4-T relative-phase Toffoli). It is
  // only used in compute/uncompute pairs around diagonal operations, where that phase cancels.
  // The sequence is its own inverse, so compute and uncompute are the same gates.
  void and_gate(Qubit c1, Qubit c2, Qubit t) {
    h(t);
    phase_gate(pi / 4, t), cx(c2, t), phase_gate(-pi / 4, t), cx(c1, t);
    phase_gate(pi / 4, t), cx(c2, t), phase_gate(-pi / 4, t);
    h(t);
  }

  // e^{i lambda x_1 ... x_m} = prod over nonempty subsets S of e^{i lambda (-1)^{|S|-1} parity_S / 2^{m-1}}:
  // for each wire w_h, the subsets whose highest wire is w_h are visited in Gray-code order, the
  // parity accumulated on w_h with one cx per step. 2^m - 1 rotations, 2^m - 2 cx, no ancilla.
  void phase_polynomial(double lambda, const std::vector<Qubit>& wires) {
    const std::size_t m = wires.size();
    const double scale = lambda / std::ldexp(1.0, static_cast<int>(m) - 1);
    for (std::size_t hi = 0; hi < m; ++hi) {
      const Qubit target = wires[hi];
      phase_gate(scale, target);
      const std::uint64_t steps = std::uint64_t{1} << hi;
      for (std::uint64_t i = 1; i < steps; ++i) {
        const std::uint64_t code = i ^ (i >> 1);
        cx(wires[static_cast<std::size_t>(std::countr_zero(i))], target);
        phase_gate(std::popcount(code) % 2 == 0 ? scale : -scale, target);
      }
      if (hi > 0) cx(wires[hi - 1], target);  // the Gray code ends on {w_{hi-1}}: undo it
    }
  }

  // A dense unitary on k >= 2 targets: Givens eliminations on pairs of basis states that are
  // neighbours in Gray-code order, so that each two-level factor is a one-qubit gate under k - 1
  // controls (plus the gate's own). U = G_1^dagger ... G_N^dagger D.
  void two_level(const Eigen::MatrixXcd& u, const std::vector<Qubit>& targets, const std::vector<Control>& extra) {
    const std::size_t k = targets.size();
    const std::uint64_t d = std::uint64_t{1} << k;
    auto idx = [](std::uint64_t i) { return static_cast<Eigen::Index>(i); };
    auto gray = [](std::uint64_t i) { return i ^ (i >> 1); };
    struct Factor {
      std::uint64_t i0, i1;  // basis states (Gray neighbours) the factor mixes
      Eigen::Matrix2cd m;    // in the order (i0, i1)
    };
    std::vector<Factor> factors;
    Eigen::MatrixXcd a = u;
    for (std::uint64_t c = 0; c + 1 < d; ++c) {
      const Eigen::Index col = idx(gray(c));
      for (std::uint64_t r = d - 1; r > c; --r) {
        const std::uint64_t i0 = gray(r - 1), i1 = gray(r);
        const cplx x0 = a(idx(i0), col), x1 = a(idx(i1), col);
        if (std::abs(x1) < kZero && (r != c + 1 || std::abs(x0 - 1.0) < kZero)) continue;
        const double nrm = std::sqrt(std::norm(x0) + std::norm(x1));
        Eigen::Matrix2cd g;
        g << std::conj(x0) / nrm, std::conj(x1) / nrm, -x1 / nrm, x0 / nrm;
        for (Eigen::Index j = 0; j < a.cols(); ++j) {
          const cplx y0 = a(idx(i0), j), y1 = a(idx(i1), j);
          a(idx(i0), j) = g(0, 0) * y0 + g(0, 1) * y1;
          a(idx(i1), j) = g(1, 0) * y0 + g(1, 1) * y1;
        }
        factors.push_back({i0, i1, g.adjoint()});
      }
    }
    // What is left is diag(1, ..., 1, e^{i delta}) at the last Gray state.
    const std::uint64_t last = gray(d - 1);
    const cplx tail = a(idx(last), idx(last));
    auto emit = [&](std::uint64_t i0, std::uint64_t i1, Eigen::Matrix2cd m) {
      const std::uint64_t diff = i0 ^ i1;
      const auto bit = static_cast<std::size_t>(std::countr_zero(diff));
      if (((i0 >> bit) & 1U) != 0) m = matrix_x() * m * matrix_x();  // order (bit 0, bit 1)
      std::vector<Control> cs = extra;
      for (std::size_t j = 0; j < k; ++j)
        if (j != bit) cs.push_back({targets[j], ((i0 >> j) & 1U) != 0});
      controlled(m, cs, targets[bit]);
    };
    if (std::abs(tail - 1.0) >= kZero) {
      Eigen::Matrix2cd m;
      m << 1, 0, 0, tail / std::abs(tail);
      emit(gray(d - 2), last, m);
    }
    for (std::size_t f = factors.size(); f-- > 0;) emit(factors[f].i0, factors[f].i1, factors[f].m);
  }

  // ---- primitives: one-qubit gates are kept pending per qubit and merged ---------------------
  void x(Qubit q) {
    if (basis_ == Basis::CliffordT)
      push(q, {Token::X});
    else
      one_qubit(matrix_x(), q);
  }
  void h(Qubit q) {
    if (basis_ == Basis::CliffordT)
      push(q, {Token::H});
    else
      one_qubit(one_qubit_matrix(GateKind::H, {}), q);
  }
  void phase_gate(double lambda, Qubit q) {
    if (basis_ == Basis::CliffordT) {
      const int e = eighths(lambda, "phase");
      if (e != 0) push(q, {Token::Diag, e});
    } else {
      Eigen::Matrix2cd m;
      m << 1, 0, 0, std::exp(kI * lambda);
      one_qubit(m, q);
    }
  }
  void cx(Qubit c, Qubit t) {
    flush(c);
    flush(t);
    append(gates::cx(c, t));
  }

  // Any one-qubit matrix. cx-u: merged into the qubit's pending u. Clifford+T: written as
  // P(lambda) . sdg h P(theta) h s . P(phi) (= u3, since Ry(theta) = S H Rz(theta) H S^dagger),
  // which needs theta, phi, lambda to be multiples of pi/4.
  void one_qubit(const Eigen::Matrix2cd& m, Qubit q) {
    if (basis_ != Basis::CliffordT) {
      auto& p = fused_[static_cast<std::size_t>(q)];
      p = p ? Eigen::Matrix2cd(m * *p) : m;
      return;
    }
    if (clifford_word(m, q)) return;
    const Euler e = euler_of(m);
    add_phase(e.alpha);
    eighths(e.theta, "rotation angle theta");
    phase_gate(e.lambda, q);
    push(q, {Token::Diag, 6}), push(q, {Token::H});
    add_phase(-e.theta / 2);  // Rz(theta) = e^{-i theta/2} P(theta)
    phase_gate(e.theta, q);
    push(q, {Token::H}), push(q, {Token::Diag, 2});
    phase_gate(e.phi, q);
  }

  // The short exact forms: a diagonal gate, or a phase times x, y or h.
  bool clifford_word(const Eigen::Matrix2cd& m, Qubit q) {
    if (std::abs(m(0, 1)) < kZero && std::abs(m(1, 0)) < kZero) {
      add_phase(std::arg(m(0, 0)));
      phase_gate(std::arg(m(1, 1) / m(0, 0)), q);
      return true;
    }
    const std::pair<Token::Kind, GateKind> words[] = {{Token::X, GateKind::X}, {Token::Y, GateKind::Y},
                                                      {Token::H, GateKind::H}};
    for (const auto& [token, kind] : words) {
      const Eigen::Matrix2cd w = one_qubit_matrix(kind, {});
      const cplx ratio = (w.adjoint() * m).trace() / 2.0;  // m = ratio w if m is a multiple of w
      if ((m - ratio * w).cwiseAbs().maxCoeff() < kZero) {
        add_phase(std::arg(ratio));
        push(q, {token});
        return true;
      }
    }
    return false;
  }

  // The nearest multiple of pi/4 (mod 8), or InvalidArgument naming the gate and the angle.
  int eighths(double angle, const char* what) const {
    const double k = angle / (pi / 4);
    const double r = std::round(k);
    if (std::abs(k - r) > kSnap)
      throw InvalidArgument("decompose: basis clifford-t: gate '" + context_ + "' needs a " + what + " of " +
                            show(angle) + " rad, which is not a multiple of pi/4; clifford-t allows only gates "
                            "that are exact in h, s, sdg, t, tdg, x, y, z, cx");
    const auto e = static_cast<int>(std::fmod(r, 8.0));
    return e < 0 ? e + 8 : e;
  }

  void push(Qubit q, Token t) {
    auto& w = word_[static_cast<std::size_t>(q)];
    if (!w.empty()) {
      Token& last = w.back();
      if (t.kind == Token::Diag && last.kind == Token::Diag) {
        last.eighths = (last.eighths + t.eighths) % 8;
        if (last.eighths == 0) w.pop_back();
        return;
      }
      if (t.kind != Token::Diag && t.kind == last.kind) {  // h h, x x, y y
        w.pop_back();
        return;
      }
      // h x h = z and h z h = x (exactly, no phase).
      if (t.kind == Token::H && w.size() >= 2 && w[w.size() - 2].kind == Token::H) {
        if (last.kind == Token::X) {
          w.pop_back(), w.pop_back();
          push(q, {Token::Diag, 4});
          return;
        }
        if (last.kind == Token::Diag && last.eighths == 4) {
          w.pop_back(), w.pop_back();
          push(q, {Token::X});
          return;
        }
      }
    }
    w.push_back(t);
  }

  void flush(Qubit q) {
    const auto i = static_cast<std::size_t>(q);
    if (basis_ == Basis::CliffordT) {
      if (i >= word_.size()) return;
      for (const Token& t : word_[i]) {
        switch (t.kind) {
          case Token::H: append(gates::h(q)); break;
          case Token::X: append(gates::x(q)); break;
          case Token::Y: append(gates::y(q)); break;
          case Token::Diag:
            switch (t.eighths) {
              case 1: append(gates::t(q)); break;
              case 2: append(gates::s(q)); break;
              case 3: append(gates::s(q)), append(gates::t(q)); break;
              case 4: append(gates::z(q)); break;
              case 5: append(gates::z(q)), append(gates::t(q)); break;
              case 6: append(gates::sdg(q)); break;
              case 7: append(gates::tdg(q)); break;
              default: break;
            }
            break;
        }
      }
      word_[i].clear();
      return;
    }
    if (i >= fused_.size() || !fused_[i]) return;
    const Euler e = euler_of(*fused_[i]);
    fused_[i].reset();
    add_phase(e.alpha);
    if (std::abs(e.theta) < kZero && is_zero_angle(e.phi + e.lambda)) return;  // identity
    append(gates::u(e.theta, e.phi, e.lambda, q));
  }

  void append(Gate g) {
    if (ops_.size() >= kMaxDecomposedOps)
      throw ResourceLimit("decompose: basis " + std::string(basis_name(basis_)) + ": the result would exceed " +
                          std::to_string(kMaxDecomposedOps) + " operations (at gate '" + context_ + "')");
    g.condition = condition_;
    ops_.push_back(std::move(g));
  }
  void append_as_is(const Gate& g) {
    const auto condition = condition_;
    condition_ = g.condition;
    append(g);
    condition_ = condition;
  }
  void add_phase(double a) {
    if (!condition_) phase_ += a;
  }
  void grow_pending() {
    const auto size = static_cast<std::size_t>(n_ + ancillas_);
    if (word_.size() < size) word_.resize(size);
    if (fused_.size() < size) fused_.resize(size);
  }

  Basis basis_;
  int n_;
  std::vector<std::vector<Token>> word_;                // clifford-t: pending tokens per qubit
  std::vector<std::optional<Eigen::Matrix2cd>> fused_;  // cx-u: pending product per qubit
  std::vector<Gate> ops_;
  double phase_ = 0;
  int ancillas_ = 0;
  std::optional<Condition> condition_;
  std::string context_;
};

}  // namespace

std::string_view basis_name(Basis basis) noexcept {
  switch (basis) {
    case Basis::Native: return "native";
    case Basis::CxU: return "cx-u";
    case Basis::CliffordT: return "clifford-t";
  }
  return "native";
}

Basis basis_from_name(std::string_view name) {
  for (Basis b : {Basis::Native, Basis::CxU, Basis::CliffordT})
    if (basis_name(b) == name) return b;
  throw InvalidArgument("basis: '" + std::string(name) + "' is not a basis, allowed native, cx-u, clifford-t");
}

DecomposeResult decompose(const Circuit& circuit, Basis basis) {
  if (basis == Basis::Native) return {circuit, 0, "native: every gate kept whole, nothing decomposed"};
  Emitter em(basis, circuit.num_qubits());
  for (const Gate& g : circuit.ops()) em.gate(g);
  em.flush_all();
  DecomposeResult r{Circuit(circuit.num_qubits() + em.ancillas(), circuit.num_clbits()), em.ancillas(), ""};
  r.circuit.reserve(em.ops().size());
  for (Gate& g : em.ops()) r.circuit.append(std::move(g));
  r.circuit.add_global_phase(circuit.global_phase() + em.phase());
  if (basis == Basis::CxU) {
    r.method =
        "cx-u, no ancillas: a multi-controlled phase over m qubits is a Gray-code phase polynomial (2^m - 1 "
        "rotations, 2^m - 2 cx; cz and cx direct); mcx/mcz are h-conjugated; a controlled one-qubit U is "
        "diagonalised (U = e^{ia} W diag W^dagger, controls on the diagonal only); swap = 3 cx; dense k-qubit "
        "unitaries are two-level (Givens) factors on Gray-code neighbours; adjacent one-qubit gates fused into one u";
  } else {
    r.method = "clifford-t, " + std::to_string(em.ancillas()) +
               " clean ancilla(s): a multi-controlled phase j*pi/4 over m qubits keeps up to 3 (j = 4), 2 (j even) "
               "or 1 (j odd) qubits for its exact phase polynomial (ccz: 7 T, 6 cx; cz = h cx h) and ANDs the "
               "others into a chain of clean ancillas with 4-T relative-phase Toffolis, computed and uncomputed; "
               "mcx/mcz are h-conjugated; other gates need Euler angles that are multiples of pi/4";
  }
  return r;
}

}  // namespace qlasim
