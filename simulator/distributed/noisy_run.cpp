#include "simulator/distributed/noisy_run.hpp"

#include <algorithm>

#include "simulator/distributed/comm.hpp"

namespace qlasim::distributed {

void DistributedTrajectory::set_zero() {
  state_.set_basis_state(0);
  state_.choose_layout(ops_);
}

// Each rank's share of rho: the amplitudes of its slice, where a global qubit of the channel reads
// the rank's global bit (the entries between that bit's two values are on two ranks: 0 here, and
// made exact by moving the qubit local first when the norms read them); one reduction sums them.
Eigen::MatrixXcd DistributedTrajectory::reduced_density(const std::vector<Qubit>& qubits, unsigned coherences,
                                                        std::span<const Gate> ahead) {
  if (coherences != 0) state_.make_local(qubits, ahead, coherences);
  const LocalPart where = state_.local_part(qubits);
  const Eigen::MatrixXcd part = noise::reduced_density(state_.slice(), where.positions);
  const std::size_t d = std::size_t{1} << qubits.size();
  std::vector<double> v(2 * d * d, 0.0);  // rho[j][c] at 2 (j d + c): real, imaginary
  for (Eigen::Index j = 0; j < part.rows(); ++j)
    for (Eigen::Index c = 0; c < part.cols(); ++c) {
      const std::size_t at = 2 * (where.index(static_cast<std::uint64_t>(j)) * d + where.index(static_cast<std::uint64_t>(c)));
      v[at] = part(j, c).real();
      v[at + 1] = part(j, c).imag();
    }
  state_.comm().allreduce_sum(v);
  Eigen::MatrixXcd rho(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(d));
  for (std::size_t j = 0; j < d; ++j)
    for (std::size_t c = 0; c < d; ++c)
      rho(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(c)) = {v[2 * (j * d + c)], v[2 * (j * d + c) + 1]};
  return rho;
}

// After canonicalize() the slice holds the logical indices [b 2^l, (b + 1) 2^l), b = block().
void DistributedTrajectory::add_probabilities(std::vector<double>& sum) {
  state_.canonicalize();
  const StateVector& slice = state_.slice();
  const std::uint64_t base = state_.block() << state_.num_local();
  for (std::uint64_t i = 0; i < slice.size(); ++i) sum[base + i] += std::norm(slice[i]);
}

DistributedNoisyRun run_noisy_distributed(const Comm& comm, const Circuit& circuit, const noise::NoiseModel& model,
                                          noise::Method method, std::uint64_t shots, bool want_probabilities, Rng& rng,
                                          std::uint64_t trajectories, const DistributedOptions& options) {
  const noise::NoisyCircuit nc(circuit, model);
  const Circuit& c = nc.circuit();
  DistributedNoisyRun out;
  if (noise::resolve_method(c, method) == noise::Method::DensityMatrix) {
    out.result = noise::run_noisy(circuit, model, method, shots, want_probabilities, rng, trajectories, options.parallel);
    return out;
  }
  // What must be local at once: a gate's non-diagonal targets, a mixture term's, a Kraus channel's qubits.
  int max_targets = max_local_targets(c);
  Circuit terms(c.num_qubits());
  for (std::size_t i = 0; i < c.size(); ++i)
    for (const noise::NoisyCircuit::Step& s : nc.after(i)) {
      if (!s.channel->is_mixture()) max_targets = std::max(max_targets, static_cast<int>(s.qubits.size()));
      for (const std::vector<Gate>& term : s.terms)
        for (const Gate& g : term) terms.append(g);
    }
  max_targets = std::max(max_targets, max_local_targets(terms));
  DistributedState st(comm, c.num_qubits(), options, max_targets);
  DistributedTrajectory state(st, c.ops());
  out.result = noise::run_trajectories(nc, state, shots, want_probabilities, rng, trajectories);
  if (!out.result.probabilities.empty()) comm.allreduce_sum(out.result.probabilities);
  out.stats = st.stats();
  out.global_qubits = st.num_global();
  return out;
}

}  // namespace qlasim::distributed
