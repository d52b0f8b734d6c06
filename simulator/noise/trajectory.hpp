#pragma once
// Trajectories on the state vector, and the noisy run behind `qlasim run --noise`.
//
// A trajectory runs the circuit's gates on one state vector; after each gate every channel the
// model attaches picks one Kraus operator with its probability p_i = ||K_i psi||^2 (computed from
// the reduced density matrix of the channel's qubits, one pass, no copy of the state) and applies
// K_i / sqrt(p_i). Mixtures of unitaries (Pauli channels) pick a unitary with one uniform draw
// and need no norm at all. Measurements collapse the state to the true outcome and record the
// outcome as the readout error reads it. Averages over trajectories converge to the density
// matrix (tests/noise checks it at 0.1%).
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "simulator/executor.hpp"
#include "simulator/noise/density_matrix.hpp"
#include "simulator/noise/model.hpp"
#include "simulator/random.hpp"

namespace qlasim::noise {

// A circuit in the model's basis with, for every op, the channels after it (gates of mixture
// terms already placed on circuit qubits), and every qubit's readout error. Holds pointers into
// `model`, which must outlive it.
class NoisyCircuit {
 public:
  struct Step {
    const Channel* channel;
    std::vector<Qubit> qubits;
    std::vector<std::vector<Gate>> terms;  // mixtures: term i's gates on circuit qubits
  };
  NoisyCircuit(const Circuit& circuit, const NoiseModel& model);

  const Circuit& circuit() const noexcept { return circuit_; }
  const std::vector<Step>& after(std::size_t op) const { return steps_[op]; }
  const std::optional<ReadoutError>& readout(Qubit q) const { return readout_[static_cast<std::size_t>(q)]; }
  // Ops [final_start(), size) are the final measurements (and barriers) of the circuit.
  std::size_t final_start() const noexcept { return final_start_; }
  bool measures() const noexcept { return measures_; }
  // Mid-circuit measurement or a classical condition (the density matrix does not run those).
  bool dynamic() const noexcept { return dynamic_; }

  // Runs ops [begin, end) as one trajectory on `state`. Measurements write `clbits` (sized to the
  // circuit's clbit count by the caller) as read through the readout error.
  void run_trajectory(StateVector& state, Rng& rng, std::vector<std::uint8_t>& clbits, const Executor& exec,
                      std::size_t begin, std::size_t end) const;
  // Runs ops [0, final_start()) exactly on rho (final measurements are read from the diagonal).
  void run_density(DensityMatrix& rho) const;
  // Flips a measured bit of `qubit` as its readout error would.
  bool read(Qubit qubit, bool value, Rng& rng) const;

 private:
  Circuit circuit_;
  std::vector<std::vector<Step>> steps_;
  std::vector<std::optional<ReadoutError>> readout_;
  std::size_t final_start_ = 0;
  bool measures_ = false, dynamic_ = false;
};

// Applies one Kraus operator of `channel` on `qubits`, drawn with its probability, renormalised.
void apply_sampled(StateVector& state, const NoisyCircuit::Step& step, Rng& rng, const Executor& exec);
// The reduced density matrix of 1 or 2 qubits of a (normalised) state: rho[j][l] = sum over the
// other qubits of a_j conj(a_l), local qubit 0 = qubits[0].
Eigen::MatrixXcd reduced_density(const StateVector& state, std::span<const Qubit> qubits);

// `qlasim run --noise`: probabilities of the state before the final measurements (exact on the
// density matrix; the mean over trajectories on the state vector) and counts of `shots` outcomes
// as read through the readout errors, keyed like `qlasim run` keys them (classical bits
// c[m-1]..c[0] if the circuit measures, else the qubits q[n-1]..q[0]).
struct NoisyRunResult {
  Method method = Method::StateVector;       // the engine used (never Auto)
  std::vector<double> probabilities;         // empty unless asked for
  std::map<std::string, std::uint64_t> counts;
  std::uint64_t trajectories = 0;            // state vector only
};
inline constexpr std::uint64_t kDefaultTrajectories = 1024;
// `trajectories` is the number of trajectories the state-vector engine averages probabilities
// over when shots == 0 (with shots, each shot is one trajectory).
NoisyRunResult run_noisy(const Circuit& circuit, const NoiseModel& model, Method method, std::uint64_t shots,
                         bool want_probabilities, Rng& rng, std::uint64_t trajectories = kDefaultTrajectories,
                         const Parallel& parallel = {});
// The engine `auto` picks for this circuit.
Method resolve_method(const Circuit& circuit, Method method);

}  // namespace qlasim::noise
