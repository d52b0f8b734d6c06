#include "simulator/executor.hpp"

#include <string>

#include "circuit/error.hpp"
#include "simulator/classical.hpp"
#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"

namespace qlasim {
namespace {

void check_fits(const Circuit& c, const StateVector& s) {
  if (c.num_qubits() > s.num_qubits())
    throw InvalidArgument("run: circuit has " + std::to_string(c.num_qubits()) + " qubits, the state only " +
                          std::to_string(s.num_qubits()));
}

}  // namespace

void Executor::apply(StateVector& s, const Gate& g) const {
  using namespace kernels;
  const int n = s.num_qubits();
  for (Qubit q : g.qubits())
    if (q < 0 || q >= n)
      throw InvalidArgument("apply: gate '" + g.name() + "' uses qubit " + std::to_string(q) +
                            ", the state has qubits 0.." + std::to_string(n - 1));
  Amp* a = s.data();
  const ControlSet cs = ControlSet::from(g.controls);
  switch (g.kind) {
    case GateKind::I:
    case GateKind::Barrier:
      return;
    case GateKind::X:
      apply_x(a, n, g.targets[0], cs, parallel_);
      return;
    case GateKind::Z: case GateKind::S: case GateKind::Sdg: case GateKind::T: case GateKind::Tdg:
    case GateKind::P: {
      const auto m = one_qubit_matrix(g.kind, g.params);
      const std::uint64_t tb = std::uint64_t{1} << g.targets[0];
      apply_basis_phase(a, n, cs.mask | tb, cs.values | tb, m(1, 1), parallel_);
      return;
    }
    case GateKind::RZ: {
      const auto m = one_qubit_matrix(g.kind, g.params);
      apply_diagonal(a, n, g.targets[0], m(0, 0), m(1, 1), cs, parallel_);
      return;
    }
    case GateKind::Y: case GateKind::H: case GateKind::SX: case GateKind::SXdg:
    case GateKind::RX: case GateKind::RY: case GateKind::U: case GateKind::U2: {
      const auto m = one_qubit_matrix(g.kind, g.params);
      const Amp mm[4] = {m(0, 0), m(0, 1), m(1, 0), m(1, 1)};
      apply_1q(a, n, g.targets[0], mm, cs, parallel_);
      return;
    }
    case GateKind::Swap:
      apply_swap(a, n, g.targets[0], g.targets[1], cs, parallel_);
      return;
    case GateKind::Unitary: {
      const Eigen::MatrixXcd& m = *g.matrix;
      if (g.targets.size() == 1) {
        const Amp mm[4] = {m(0, 0), m(0, 1), m(1, 0), m(1, 1)};
        apply_1q(a, n, g.targets[0], mm, cs, parallel_);
      } else {
        const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
        apply_dense(a, n, g.targets, rm.data(), cs, parallel_);
      }
      return;
    }
    case GateKind::Measure:
    case GateKind::Reset:
      throw InvalidArgument("apply: '" + g.name() + "' needs a random generator; run the circuit instead");
  }
  throw InvalidArgument("apply: unsupported gate kind '" + g.name() + "'");
}

void Executor::run(const Circuit& c, StateVector& s, Rng& rng, std::vector<std::uint8_t>& clbits) const {
  check_fits(c, s);
  clbits.assign(static_cast<std::size_t>(c.num_clbits()), 0);  // every run starts with all bits 0
  for (const auto& g : c.ops()) {
    if (cancel_ && cancel_()) throw Cancelled("run: cancelled");
    if (!condition_holds(g, clbits)) continue;
    if (g.kind == GateKind::Measure) {
      for (std::size_t i = 0; i < g.targets.size(); ++i)
        clbits[static_cast<std::size_t>(g.clbits[i])] = measure(s, g.targets[i], rng, parallel_) ? 1 : 0;
    } else if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) reset(s, q, rng, parallel_);
    } else {
      apply(s, g);
    }
  }
  if (c.global_phase() != 0.0)
    kernels::scale(s.data(), s.num_qubits(), std::polar(1.0, c.global_phase()), parallel_);
}

void Executor::run(const Circuit& c, StateVector& s) const {
  if (!c.is_unitary())
    throw InvalidArgument("run: the circuit measures, resets or is conditioned; pass a generator and classical bits");
  Rng unused(0);
  std::vector<std::uint8_t> bits;
  run(c, s, unused, bits);
}

}  // namespace qlasim
