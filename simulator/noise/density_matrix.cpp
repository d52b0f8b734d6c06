#include "simulator/noise/density_matrix.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "circuit/error.hpp"
#include "simulator/kernels.hpp"

namespace qlasim::noise {
namespace {

int checked_qubits(int n) {
  if (n < 0) throw InvalidArgument("DensityMatrix: num_qubits is " + std::to_string(n) + ", allowed 0.." +
                                   std::to_string(DensityMatrix::kMaxQubits));
  if (n > DensityMatrix::kMaxQubits)
    throw ResourceLimit("density matrix: " + std::to_string(n) + " qubits need a 2^" + std::to_string(2 * n) +
                        "-entry matrix; allowed up to " + std::to_string(DensityMatrix::kMaxQubits) +
                        " qubits (use --method statevector for trajectories)");
  return n;
}

}  // namespace

Gate conjugate_shifted(const Gate& g, int shift) {
  Gate c = g;
  for (Qubit& q : c.targets) q += shift;
  for (Control& k : c.controls) k.qubit += shift;
  c.condition.reset();
  auto negate = [&c] {
    for (double& p : c.params) p = -p;
  };
  switch (g.kind) {
    case GateKind::I: case GateKind::X: case GateKind::Z: case GateKind::H: case GateKind::Swap:
    case GateKind::RY: case GateKind::Barrier:
      break;  // real matrices
    case GateKind::S: c.kind = GateKind::Sdg; break;
    case GateKind::Sdg: c.kind = GateKind::S; break;
    case GateKind::T: c.kind = GateKind::Tdg; break;
    case GateKind::Tdg: c.kind = GateKind::T; break;
    case GateKind::SX: c.kind = GateKind::SXdg; break;
    case GateKind::SXdg: c.kind = GateKind::SX; break;
    case GateKind::RX: case GateKind::RZ: case GateKind::P: negate(); break;
    case GateKind::U:  // U(theta, phi, lambda)* = U(theta, -phi, -lambda)
      c.params[1] = -c.params[1];
      c.params[2] = -c.params[2];
      break;
    case GateKind::U2: negate(); break;
    case GateKind::Y: case GateKind::Unitary: {
      const Eigen::MatrixXcd m = target_matrix(g).conjugate();
      c.kind = GateKind::Unitary;
      c.params.clear();
      c.matrix = std::make_shared<const Eigen::MatrixXcd>(m);
      break;
    }
    case GateKind::Measure: case GateKind::Reset:
      throw InvalidArgument("density matrix: '" + g.name() + "' is not a unitary gate");
  }
  return c;
}

DensityMatrix::DensityMatrix(int num_qubits, const Parallel& parallel)
    : n_(checked_qubits(num_qubits)), exec_(parallel), v_(2 * num_qubits, parallel) {}

void DensityMatrix::set_pure(const StateVector& psi) {
  if (psi.num_qubits() != n_)
    throw InvalidArgument("DensityMatrix::set_pure: the state has " + std::to_string(psi.num_qubits()) +
                          " qubits, the matrix " + std::to_string(n_));
  const std::uint64_t d = dim();
  for (std::uint64_t c = 0; c < d; ++c)
    for (std::uint64_t r = 0; r < d; ++r) v_[r + (c << n_)] = psi[r] * std::conj(psi[c]);
}

void DensityMatrix::apply(const Gate& g) {
  if (g.kind == GateKind::Barrier || g.kind == GateKind::I) return;
  for (Qubit q : g.qubits())
    if (q < 0 || q >= n_)
      throw InvalidArgument("density matrix: gate '" + g.name() + "' uses qubit " + std::to_string(q) +
                            ", the matrix has qubits 0.." + std::to_string(n_ - 1));
  exec_.apply(v_, g);
  exec_.apply(v_, conjugate_shifted(g, n_));
}

void DensityMatrix::apply(const Channel& ch, std::span<const Qubit> qubits) {
  if (static_cast<int>(qubits.size()) != ch.num_qubits())
    throw InvalidArgument("density matrix: channel '" + ch.name() + "' acts on " + std::to_string(ch.num_qubits()) +
                          " qubits, " + std::to_string(qubits.size()) + " given");
  std::vector<int> targets;
  for (Qubit q : qubits) {
    if (q < 0 || q >= n_)
      throw InvalidArgument("density matrix: channel '" + ch.name() + "' on qubit " + std::to_string(q) +
                            ", the matrix has qubits 0.." + std::to_string(n_ - 1));
    targets.push_back(q);
  }
  for (Qubit q : qubits) targets.push_back(q + n_);
  const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> s = ch.superoperator();
  kernels::apply_dense(v_.data(), 2 * n_, targets, s.data(), {}, exec_.parallel());
}

void DensityMatrix::reset(Qubit q) {
  static const Channel reset_channel = [] {
    Eigen::MatrixXcd k0 = Eigen::MatrixXcd::Zero(2, 2), k1 = Eigen::MatrixXcd::Zero(2, 2);
    k0(0, 0) = 1.0;
    k1(0, 1) = 1.0;
    return Channel::kraus("reset", {k0, k1});
  }();
  const Qubit qs[1] = {q};
  apply(reset_channel, qs);
}

std::vector<double> DensityMatrix::probabilities() const {
  std::vector<double> p(dim());
  for (std::uint64_t i = 0; i < dim(); ++i) p[i] = std::max(0.0, v_[i + (i << n_)].real());
  return p;
}

double DensityMatrix::trace() const {
  double t = 0.0;
  for (std::uint64_t i = 0; i < dim(); ++i) t += v_[i + (i << n_)].real();
  return t;
}

double DensityMatrix::purity() const {
  double s = 0.0;
  for (std::uint64_t i = 0; i < v_.size(); ++i) s += std::norm(v_[i]);
  return s;
}

Method method_from_name(const std::string& name) {
  if (name == "statevector") return Method::StateVector;
  if (name == "density-matrix") return Method::DensityMatrix;
  if (name == "auto") return Method::Auto;
  throw InvalidArgument("method '" + name + "' is not known; allowed statevector, density-matrix, auto");
}

const char* method_name(Method m) noexcept {
  switch (m) {
    case Method::StateVector: return "statevector";
    case Method::DensityMatrix: return "density-matrix";
    case Method::Auto: return "auto";
  }
  return "auto";
}

}  // namespace qlasim::noise
