#pragma once
// Action registers under a noise model (issue 13): every register is an exact density matrix of
// 2 or 3 qubits (16 or 64 entries), updated through the noisy gate path of simulator/noise.
//
// The preparation and each compiled update are taken to the model's basis (native or cx-u) and
// run as NoisyCircuit::run_density: the gates on rho with the model's channels after every gate.
// Running that path once on each of the d^2 basis matrices gives the update's exact transfer
// matrix T (d^2 x d^2, the noisy gates composed); it is cached with the update, as the noiseless
// CompiledUpdate is, and an update is then rho <- T rho. --measure shots re-runs the accumulated
// circuit gate by gate from |0..0> instead. Measurements (action selection) read the diagonal
// through the model's readout errors.
#include <complex>
#include <cstdint>
#include <memory>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/noise/trajectory.hpp"
#include "simulator/random.hpp"

namespace qlasim::qla {

class StateWriter;
class StateReader;

// FNV-1a 64 (checkpoint.hpp's fnv1a64) of everything in `model` that the learner's results depend
// on: the basis, and per error its gate names, placements and Kraus operators (exact bits), per
// readout error its qubits and probabilities. Not the file name nor the JSON's spelling: a copy
// of a model file, or the same model written differently, hashes the same. Checkpoints record it.
std::uint64_t noise_model_hash(const noise::NoiseModel& model);

class NoisyRegisters {
 public:
  using Amp = std::complex<double>;
  NoisyRegisters(std::shared_ptr<const noise::NoiseModel> model, int num_states, int num_qubits, const Circuit& prep);

  // Compiles the update circuit with index `id` (ids must come in order 0, 1, ...).
  void add_update(std::uint32_t id, const Circuit& update);
  // rho_s back to the (noisy) prepared state.
  void reprepare(int s) noexcept;
  // rho_s <- T_id rho_s.
  void apply(int s, std::uint32_t id) noexcept;
  // rho_s[a][a]: the probability that register s holds action a.
  double probability(int s, int a) const noexcept { return rho(s)[static_cast<std::size_t>(a) * (dim_ + 1)].real(); }
  // Samples a read-out action from the diagonal of rho_s (through the readout errors); basis
  // states >= num_actions are drawn again.
  int sample(int s, int num_actions, Rng& rng) const;
  // Re-runs preparation + the updates `history` gate by gate on a fresh density matrix and samples.
  int sample_rerun(const std::vector<std::uint32_t>& history, int num_actions, Rng& rng) const;
  // tr(rho_s^2).
  double purity(int s) const noexcept;
  const noise::NoiseModel& model() const noexcept { return *model_; }

  void save_state(StateWriter& w) const;
  void load_state(StateReader& r);
  // The update's transfer matrix, row-major d^2 x d^2 (tests compare it with the gate path).
  const std::vector<Amp>& transfer(std::uint32_t id) const { return transfer_[id]; }
  // rho_s in the layout of noise::DensityMatrix (index r + d c).
  const Amp* rho(int s) const noexcept { return rho_.data() + static_cast<std::size_t>(s) * dim_ * dim_; }

 private:
  int sample_from(const double* diag, int num_actions, Rng& rng) const;
  std::shared_ptr<const noise::NoiseModel> model_;
  int num_qubits_;
  std::size_t dim_;
  std::vector<Amp> rho_;
  std::vector<Amp> start_;  // the prepared state
  noise::NoisyCircuit prep_;
  std::vector<noise::NoisyCircuit> updates_;  // the gate path of each update, for re-runs
  std::vector<std::vector<Amp>> transfer_;
};

}  // namespace qlasim::qla
