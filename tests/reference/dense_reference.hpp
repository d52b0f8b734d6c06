#pragma once
// The slow, obviously-correct dense reference the tests check the simulator and circuit/unitary.cpp
// against. It is written independently of both:
//  - the matrices of the base gates are written here from their textbook / OpenQASM definitions
//    (rotations as cos(t/2) I - i sin(t/2) P for a Pauli P), not taken from circuit/gate.cpp;
//  - the 2^n x 2^n operator of a gate is built with Kronecker products: the gate matrix on the
//    lowest k "local" qubits, |v><v| projectors on the controls above them, identity on the rest,
//    and then a permutation matrix that moves local qubit j to the gate's real qubit.
// It uses only Eigen and the Gate/Circuit data types (no simulator code, no circuit/unitary.cpp).
//
// Conventions are the project's: qubit 0 is the least significant bit of a basis index, and
// targets[0] is the least significant bit of the gate matrix index.
#include <Eigen/Dense>
#include <unsupported/Eigen/KroneckerProduct>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/gate.hpp"

namespace qlasim::ref {

using cplx = std::complex<double>;
using Mat = Eigen::MatrixXcd;
using Vec = Eigen::VectorXcd;
using RefRng = std::mt19937_64;

inline constexpr double kPi = std::numbers::pi;
inline const cplx kI{0.0, 1.0};

// ---- Base matrices -------------------------------------------------------------------------

inline Mat identity(Eigen::Index dim) { return Mat::Identity(dim, dim); }

inline Mat pauli_x() {
  Mat m(2, 2);
  m << 0.0, 1.0, 1.0, 0.0;
  return m;
}
inline Mat pauli_y() {
  Mat m(2, 2);
  m << 0.0, -kI, kI, 0.0;
  return m;
}
inline Mat pauli_z() {
  Mat m(2, 2);
  m << 1.0, 0.0, 0.0, -1.0;
  return m;
}
inline Mat phase_diag(double lambda) {
  Mat m = identity(2);
  m(1, 1) = std::polar(1.0, lambda);
  return m;
}
// exp(-i theta/2 P) for a Pauli matrix P.
inline Mat pauli_rotation(const Mat& pauli, double theta) {
  return std::cos(theta / 2) * identity(2) - kI * std::sin(theta / 2) * pauli;
}
// The OpenQASM U(theta, phi, lambda) = Rz(phi) Ry(theta) Rz(lambda) times e^{i(phi+lambda)/2}.
inline Mat u_matrix(double theta, double phi, double lambda) {
  const Mat rz_phi = pauli_rotation(pauli_z(), phi), rz_lambda = pauli_rotation(pauli_z(), lambda);
  const Mat ry = pauli_rotation(pauli_y(), theta);
  // Two factors, not polar((phi + lambda) / 2): the sum of two huge angles (1e308) overflows.
  return std::polar(1.0, phi / 2) * std::polar(1.0, lambda / 2) * (rz_phi * ry * rz_lambda);
}

// The matrix a gate applies to its targets (controls excluded).
inline Mat base_matrix(const Gate& g) {
  const auto& p = g.params;
  const double r = 1.0 / std::sqrt(2.0);
  switch (g.kind) {
    case GateKind::I: return identity(2);
    case GateKind::X: return pauli_x();
    case GateKind::Y: return pauli_y();
    case GateKind::Z: return pauli_z();
    case GateKind::H: return r * (pauli_x() + pauli_z());
    case GateKind::S: return phase_diag(kPi / 2);
    case GateKind::Sdg: return phase_diag(-kPi / 2);
    case GateKind::T: return phase_diag(kPi / 4);
    case GateKind::Tdg: return phase_diag(-kPi / 4);
    // sqrt(X) with eigenvalues 1 (on |+>) and i (on |->).
    case GateKind::SX: return 0.5 * ((1.0 + kI) * identity(2) + (1.0 - kI) * pauli_x());
    case GateKind::SXdg: return 0.5 * ((1.0 - kI) * identity(2) + (1.0 + kI) * pauli_x());
    case GateKind::RX: return pauli_rotation(pauli_x(), p.at(0));
    case GateKind::RY: return pauli_rotation(pauli_y(), p.at(0));
    case GateKind::RZ: return pauli_rotation(pauli_z(), p.at(0));
    case GateKind::P: return phase_diag(p.at(0));
    case GateKind::U: return u_matrix(p.at(0), p.at(1), p.at(2));
    case GateKind::U2: return u_matrix(kPi / 2, p.at(0), p.at(1));
    case GateKind::Swap: {
      // Exchanges |a=1,b=0> (index 1) and |a=0,b=1> (index 2).
      Mat m = Mat::Zero(4, 4);
      m(0, 0) = 1.0;
      m(2, 1) = 1.0;
      m(1, 2) = 1.0;
      m(3, 3) = 1.0;
      return m;
    }
    case GateKind::Unitary:
      if (!g.matrix) throw std::logic_error("ref::base_matrix: unitary gate without matrix");
      return *g.matrix;
    case GateKind::Measure:
    case GateKind::Reset:
    case GateKind::Barrier:
      break;
  }
  throw std::logic_error("ref::base_matrix: not a unitary gate");
}

// ---- Embedding by Kronecker products -------------------------------------------------------

inline Mat projector(bool value) {
  Mat m = Mat::Zero(2, 2);
  m(value ? 1 : 0, value ? 1 : 0) = 1.0;
  return m;
}

// The permutation matrix Q with Q |local index> = |real index>, where bit j of the local index is
// the real qubit order[j].
inline Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic> local_to_real(const std::vector<int>& order) {
  const auto n = static_cast<int>(order.size());
  const Eigen::Index dim = Eigen::Index{1} << n;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic> q(dim);
  for (Eigen::Index local = 0; local < dim; ++local) {
    Eigen::Index real = 0;
    for (int j = 0; j < n; ++j)
      if ((local >> j) & 1) real |= Eigen::Index{1} << order[static_cast<std::size_t>(j)];
    q.indices()[local] = static_cast<int>(real);  // (Q v)[indices[l]] = v[l]
  }
  return q;
}

// The pieces of a gate's embedding: `order` lists the real qubit of each local position (targets,
// then controls, then every other qubit ascending) and `block` is the operator on the lowest
// k + c local qubits: kron(P, M) + kron(I - P, I) with P the projector onto the control pattern.
struct Embedding {
  std::vector<int> order;
  Mat block;
};

inline Embedding embedding(const Gate& g, int n) {
  const Mat m = base_matrix(g);
  const auto k = static_cast<int>(g.targets.size());
  const auto c = static_cast<int>(g.controls.size());
  if (m.rows() != (Eigen::Index{1} << k) || k + c > n) throw std::logic_error("ref::embedding: bad gate");
  Embedding e;
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  for (Qubit t : g.targets) e.order.push_back(t), used[static_cast<std::size_t>(t)] = true;
  for (const auto& ctl : g.controls) e.order.push_back(ctl.qubit), used[static_cast<std::size_t>(ctl.qubit)] = true;
  for (int q = 0; q < n; ++q)
    if (!used[static_cast<std::size_t>(q)]) e.order.push_back(q);
  // Control j sits at local position k + j, so its projector multiplies the lower ones from the left.
  Mat pc = identity(1);
  for (int j = 0; j < c; ++j) {
    const Mat next = Eigen::kroneckerProduct(projector(g.controls[static_cast<std::size_t>(j)].value), pc).eval();
    pc = next;
  }
  const Eigen::Index cdim = Eigen::Index{1} << c;
  e.block = Eigen::kroneckerProduct(pc, m).eval() + Eigen::kroneckerProduct(identity(cdim) - pc, identity(m.rows())).eval();
  return e;
}

// The full 2^n x 2^n operator of a unitary gate (barrier: identity):
// Q kron(I_rest, block) Q^T with Q the local-to-real qubit permutation.
inline Mat full_operator(const Gate& g, int n) {
  const Eigen::Index dim = Eigen::Index{1} << n;
  if (g.kind == GateKind::Barrier) return identity(dim);
  const Embedding e = embedding(g, n);
  const Mat local = Eigen::kroneckerProduct(identity(dim / e.block.rows()), e.block).eval();
  const auto q = local_to_real(e.order);
  return q * local * q.transpose();
}

// full_operator(g, n) * v without forming the 2^n x 2^n matrix: kron(I_r, B) w is B applied to
// each consecutive slice of w, i.e. B * W with W the slices as columns. (Checked against
// full_operator by the reference self-test.)
inline Vec apply_gate(const Gate& g, int n, const Vec& v) {
  if (g.kind == GateKind::Barrier) return v;
  const Embedding e = embedding(g, n);
  const auto q = local_to_real(e.order);
  Vec w = q.transpose() * v;
  const Eigen::Index b = e.block.rows();
  Eigen::Map<Mat> slices(w.data(), b, w.size() / b);
  slices = (e.block * slices).eval();
  return q * w;
}

// Product of the full operators of a unitary circuit, times e^{i global phase}.
inline Mat circuit_operator(const Circuit& circuit) {
  const int n = circuit.num_qubits();
  Mat u = identity(Eigen::Index{1} << n);
  for (const auto& g : circuit.ops()) {
    if (!g.is_unitary() && g.kind != GateKind::Barrier)
      throw std::logic_error("ref::circuit_operator: circuit is not unitary");
    if (g.condition) throw std::logic_error("ref::circuit_operator: conditioned op");
    u = (full_operator(g, n) * u).eval();
  }
  return std::polar(1.0, circuit.global_phase()) * u;
}

// ---- Random inputs (fixed seeds are the caller's) ------------------------------------------

inline double gaussian(RefRng& rng) { return std::normal_distribution<double>(0.0, 1.0)(rng); }

// A random state of 2^n amplitudes with norm 1 (complex Gaussian entries, normalised).
inline Vec random_state(int n, RefRng& rng) {
  Vec v(Eigen::Index{1} << n);
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = cplx(gaussian(rng), gaussian(rng));
  return v / v.norm();
}

// A random unitary of dimension 2^k: the Q factor of a complex Gaussian matrix, with the phases of
// R's diagonal folded in (Haar distributed; any unitary would do for the tests).
inline Mat random_unitary(int k, RefRng& rng) {
  const Eigen::Index dim = Eigen::Index{1} << k;
  Mat a(dim, dim);
  for (Eigen::Index i = 0; i < dim; ++i)
    for (Eigen::Index j = 0; j < dim; ++j) a(i, j) = cplx(gaussian(rng), gaussian(rng));
  Eigen::HouseholderQR<Mat> qr(a);
  Mat q = qr.householderQ();
  const Mat r = qr.matrixQR().triangularView<Eigen::Upper>();
  for (Eigen::Index j = 0; j < dim; ++j) {
    const cplx d = r(j, j);
    if (std::abs(d) > 0) q.col(j) *= d / std::abs(d);
  }
  return q;
}

inline double random_angle(RefRng& rng) {
  return std::uniform_real_distribution<double>(-2 * kPi, 2 * kPi)(rng);
}

inline int random_int(RefRng& rng, int lo, int hi) {  // inclusive
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

// Every unitary base kind (Unitary included).
inline std::vector<GateKind> unitary_kinds() {
  return {GateKind::I,   GateKind::X,    GateKind::Y,  GateKind::Z,  GateKind::H,  GateKind::S,
          GateKind::Sdg, GateKind::T,    GateKind::Tdg, GateKind::SX, GateKind::SXdg, GateKind::RX,
          GateKind::RY,  GateKind::RZ,   GateKind::P,  GateKind::U,  GateKind::U2, GateKind::Swap,
          GateKind::Unitary};
}

// Number of real parameters of a base kind, written here from the OpenQASM definitions.
inline std::size_t param_count(GateKind kind) {
  switch (kind) {
    case GateKind::RX: case GateKind::RY: case GateKind::RZ: case GateKind::P: return 1;
    case GateKind::U2: return 2;
    case GateKind::U: return 3;
    default: return 0;
  }
}

// A gate of `kind` on the given targets and controls with random parameters (and a random
// unitary for Unitary).
inline Gate make_gate(GateKind kind, std::vector<Qubit> targets, std::vector<Control> controls, RefRng& rng) {
  Gate g;
  g.kind = kind;
  g.targets = std::move(targets);
  g.controls = std::move(controls);
  for (std::size_t i = 0; i < param_count(kind); ++i) g.params.push_back(random_angle(rng));
  if (kind == GateKind::Unitary)
    g.matrix = std::make_shared<const Mat>(random_unitary(static_cast<int>(g.targets.size()), rng));
  return g;
}

// A random unitary gate on n qubits: random kind, distinct random qubits, up to max_controls
// controls with random values.
inline Gate random_gate(int n, RefRng& rng, int max_controls = 3, int max_unitary_targets = 3) {
  const auto kinds = unitary_kinds();
  GateKind kind = kinds[static_cast<std::size_t>(random_int(rng, 0, static_cast<int>(kinds.size()) - 1))];
  if (kind == GateKind::Swap && n < 2) kind = GateKind::H;
  int k = kind == GateKind::Swap ? 2 : 1;
  if (kind == GateKind::Unitary) k = random_int(rng, 1, std::min(n, max_unitary_targets));
  std::vector<Qubit> qs(static_cast<std::size_t>(n));
  for (int q = 0; q < n; ++q) qs[static_cast<std::size_t>(q)] = q;
  std::shuffle(qs.begin(), qs.end(), rng);
  std::vector<Qubit> targets(qs.begin(), qs.begin() + k);
  const int c = random_int(rng, 0, std::min(max_controls, n - k));
  std::vector<Control> controls;
  for (int j = 0; j < c; ++j)
    controls.push_back({qs[static_cast<std::size_t>(k + j)], random_int(rng, 0, 3) != 0});
  return make_gate(kind, std::move(targets), std::move(controls), rng);
}

// A random unitary circuit of `count` gates (validated by Circuit::append).
inline Circuit random_circuit(int n, std::size_t count, RefRng& rng, int max_controls = 3) {
  Circuit c(n);
  c.reserve(count);
  for (std::size_t i = 0; i < count; ++i) c.append(random_gate(n, rng, max_controls));
  return c;
}

// Random one-qubit unitaries U_q on qubits 0..before-1, a phase e^{i angle} on the basis state `b`
// of all n qubits (mcp with X on b's zero bits), then U_q^-1 on qubits 0..inverse-1 and fresh
// random unitaries on the next `fresh` qubits (the pattern a Plan runs as a rank-one reflection
// when the inverses are most of it).
inline Circuit conjugated_phase(int n, std::uint64_t b, double angle, int before, int inverse, int fresh, RefRng& rng) {
  Circuit c(n);
  std::vector<Mat> u;
  for (int q = 0; q < before; ++q) {
    u.push_back(random_unitary(1, rng));
    c.append(gates::unitary(u.back(), {q}));
  }
  std::vector<Qubit> controls;
  for (int q = 0; q + 1 < n; ++q) controls.push_back(q);
  for (int q = 0; q < n; ++q)
    if (!((b >> q) & 1U)) c.append(gates::x(q));
  c.append(gates::mcp(angle, controls, n - 1));
  for (int q = 0; q < n; ++q)
    if (!((b >> q) & 1U)) c.append(gates::x(q));
  for (int q = 0; q < inverse; ++q) c.append(gates::unitary(u[static_cast<std::size_t>(q)].adjoint(), {q}));
  for (int q = inverse; q < inverse + fresh; ++q) c.append(gates::unitary(random_unitary(1, rng), {q}));
  return c;
}

// Every ordered choice of k distinct qubits out of n.
inline std::vector<std::vector<Qubit>> ordered_choices(int n, int k) {
  std::vector<std::vector<Qubit>> out;
  std::vector<Qubit> cur;
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  auto rec = [&](auto&& self) -> void {
    if (static_cast<int>(cur.size()) == k) {
      out.push_back(cur);
      return;
    }
    for (int q = 0; q < n; ++q) {
      if (used[static_cast<std::size_t>(q)]) continue;
      used[static_cast<std::size_t>(q)] = true;
      cur.push_back(q);
      self(self);
      cur.pop_back();
      used[static_cast<std::size_t>(q)] = false;
    }
  };
  rec(rec);
  return out;
}

// Every control set on the qubits not in `targets`, with every assignment of control values
// (3^(n-k) sets: each free qubit is absent, a |1> control or a |0> control), at most max_controls.
inline std::vector<std::vector<Control>> control_choices(int n, const std::vector<Qubit>& targets,
                                                         int max_controls = 64) {
  std::vector<Qubit> free;
  for (int q = 0; q < n; ++q)
    if (std::find(targets.begin(), targets.end(), q) == targets.end()) free.push_back(q);
  std::vector<std::vector<Control>> out;
  std::size_t total = 1;
  for (std::size_t i = 0; i < free.size(); ++i) total *= 3;
  for (std::size_t code = 0; code < total; ++code) {
    std::vector<Control> cs;
    std::size_t x = code;
    for (Qubit q : free) {
      const std::size_t digit = x % 3;
      x /= 3;
      if (digit == 1) cs.push_back({q, true});
      if (digit == 2) cs.push_back({q, false});
    }
    if (static_cast<int>(cs.size()) <= max_controls) out.push_back(std::move(cs));
  }
  return out;
}

inline double max_abs_diff(const Mat& a, const Mat& b) { return (a - b).cwiseAbs().maxCoeff(); }
inline double max_abs_diff(const Vec& a, const Vec& b) { return (a - b).cwiseAbs().maxCoeff(); }

// A readable description of a placement for failure messages.
inline std::string describe(const Gate& g) {
  std::ostringstream s;
  s << g.name() << " targets {";
  for (std::size_t i = 0; i < g.targets.size(); ++i) s << (i ? "," : "") << g.targets[i];
  s << "} controls {";
  for (std::size_t i = 0; i < g.controls.size(); ++i)
    s << (i ? "," : "") << g.controls[i].qubit << (g.controls[i].value ? "" : "(on 0)");
  s << "}";
  return s.str();
}

}  // namespace qlasim::ref
