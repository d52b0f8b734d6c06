#pragma once
// `qlasim run --noise` over MPI ranks (docs/distributed.md, docs/noise.md): the trajectories of
// simulator/noise/trajectory.hpp on a DistributedState, with the same draws as one process, so
// the same seed gives the same counts and trajectory-averaged probabilities whatever the rank
// count (up to draws within rounding of a boundary). The density-matrix engine (at most 14
// qubits) runs whole on every rank. Collective: every rank calls it with the same arguments and
// the same generator; every rank gets the whole result.
#include <cstdint>

#include "simulator/distributed/distributed_state.hpp"
#include "simulator/noise/trajectory.hpp"

namespace qlasim::distributed {

// A trajectory's state split over the ranks. A channel's norms are read from each rank's slice (a
// global qubit's value is the rank's global bit) and summed by one reduction; only a Kraus
// channel whose norms read coherences of a global qubit makes it local first. Its operator is
// applied by DistributedState::apply_matrix.
class DistributedTrajectory final : public noise::TrajectoryState {
 public:
  // `ops`: the circuit the trajectories run (each starts from the layout its gates favour).
  DistributedTrajectory(DistributedState& state, std::span<const Gate> ops) : state_(state), ops_(ops) {}
  void set_zero() override;
  void apply(const Gate& gate, std::span<const Gate> ahead) override { state_.apply(gate, ahead); }
  bool measure(Qubit qubit, Rng& rng) override { return state_.measure(qubit, rng); }
  void reset(Qubit qubit, Rng& rng) override { state_.reset(qubit, rng); }
  Eigen::MatrixXcd reduced_density(const std::vector<Qubit>& qubits, unsigned coherences,
                                   std::span<const Gate> ahead) override;
  void apply_matrix(const std::vector<Qubit>& qubits, const Eigen::MatrixXcd& m, std::span<const Gate> ahead) override {
    state_.apply_matrix(qubits, m, ahead);
  }
  std::uint64_t sample_one(Rng& rng) override { return state_.sample_one(rng); }
  void add_probabilities(std::vector<double>& sum) override;

 private:
  DistributedState& state_;
  std::span<const Gate> ops_;
};

struct DistributedNoisyRun {
  noise::NoisyRunResult result;  // the same on every rank
  ExchangeStats stats;           // this rank's exchanges (state-vector engine)
  int global_qubits = 0;
};

// noise::run_noisy on the ranks. Throws as it does, and as DistributedState for rank counts that
// cannot split the state. With want_probabilities every rank holds 2^n sums (the command line asks
// for them up to 20 qubits); counts need only the slices.
DistributedNoisyRun run_noisy_distributed(const Comm& comm, const Circuit& circuit, const noise::NoiseModel& model,
                                          noise::Method method, std::uint64_t shots, bool want_probabilities, Rng& rng,
                                          std::uint64_t trajectories = noise::kDefaultTrajectories,
                                          const DistributedOptions& options = {});

}  // namespace qlasim::distributed
