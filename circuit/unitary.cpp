#include "circuit/unitary.hpp"

#include <complex>
#include <cstdint>
#include <string>

#include "circuit/error.hpp"

namespace qlasim {

Eigen::MatrixXcd embed(const Gate& g, int n) {
  if (!g.is_unitary()) throw InvalidArgument("embed: '" + g.name() + "' is not a unitary gate");
  if (n < 0 || n > kMaxUnitaryCircuitQubits)
    throw ResourceLimit("embed: " + std::to_string(n) + " qubits, allowed 0.." + std::to_string(kMaxUnitaryCircuitQubits));
  for (Qubit q : g.qubits())
    if (q < 0 || q >= n)
      throw InvalidArgument("embed: gate '" + g.name() + "' uses qubit " + std::to_string(q) + ", allowed 0.." +
                            std::to_string(n - 1));
  const Eigen::MatrixXcd m = target_matrix(g);
  const std::uint64_t dim = std::uint64_t{1} << n;
  std::uint64_t target_mask = 0;
  for (Qubit q : g.targets) target_mask |= std::uint64_t{1} << q;
  auto controls_hold = [&](std::uint64_t index) {
    for (const auto& c : g.controls)
      if (((index >> c.qubit) & 1U) != static_cast<std::uint64_t>(c.value)) return false;
    return true;
  };
  auto sub_index = [&](std::uint64_t index) {
    std::uint64_t s = 0;
    for (std::size_t i = 0; i < g.targets.size(); ++i) s |= ((index >> g.targets[i]) & 1U) << i;
    return static_cast<Eigen::Index>(s);
  };
  Eigen::MatrixXcd full = Eigen::MatrixXcd::Zero(static_cast<Eigen::Index>(dim), static_cast<Eigen::Index>(dim));
  for (std::uint64_t col = 0; col < dim; ++col) {
    for (std::uint64_t row = 0; row < dim; ++row) {
      if ((row & ~target_mask) != (col & ~target_mask)) continue;
      const auto r = static_cast<Eigen::Index>(row), c = static_cast<Eigen::Index>(col);
      if (controls_hold(col))
        full(r, c) = m(sub_index(row), sub_index(col));
      else
        full(r, c) = row == col ? 1.0 : 0.0;
    }
  }
  return full;
}

Eigen::MatrixXcd to_unitary(const Circuit& circuit) {
  const int n = circuit.num_qubits();
  if (n > kMaxUnitaryCircuitQubits)
    throw ResourceLimit("to_unitary: circuit has " + std::to_string(n) + " qubits, allowed at most " +
                        std::to_string(kMaxUnitaryCircuitQubits));
  if (!circuit.is_unitary())
    throw InvalidArgument("to_unitary: the circuit measures, resets or is conditioned; it has no unitary");
  const auto dim = static_cast<Eigen::Index>(std::uint64_t{1} << n);
  Eigen::MatrixXcd u = Eigen::MatrixXcd::Identity(dim, dim);
  for (const auto& g : circuit.ops()) {
    if (g.kind == GateKind::Barrier) continue;
    u = embed(g, n) * u;
  }
  return u * std::exp(std::complex<double>(0.0, circuit.global_phase()));
}

double distance_up_to_phase(const Eigen::MatrixXcd& a, const Eigen::MatrixXcd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    throw InvalidArgument("distance_up_to_phase: shapes differ");
  // Align the phase on the largest entry of b.
  Eigen::Index r = 0, c = 0;
  b.cwiseAbs().maxCoeff(&r, &c);
  std::complex<double> phase = 1.0;
  if (std::abs(b(r, c)) > 0 && std::abs(a(r, c)) > 0) phase = a(r, c) / b(r, c) / std::abs(a(r, c) / b(r, c));
  return (a - phase * b).cwiseAbs().maxCoeff();
}

}  // namespace qlasim
