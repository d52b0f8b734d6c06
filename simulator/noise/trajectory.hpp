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
//
// The trajectory engine runs on a TrajectoryState: the whole state vector in one process
// (StateVectorTrajectory), or a state split over MPI ranks (simulator/distributed/noisy_run.hpp).
// Every draw is made here, by the same code for both, so they make the same generator calls in
// the same order and the same seed gives the same counts.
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

// What a trajectory runs on. `ahead` is the circuit's coming ops (a split state's layout looks
// ahead along them; a whole state ignores it).
class TrajectoryState {
 public:
  virtual ~TrajectoryState() = default;
  virtual void set_zero() = 0;  // |0...0>
  virtual void apply(const Gate& gate, std::span<const Gate> ahead) = 0;  // a unitary gate
  virtual bool measure(Qubit qubit, Rng& rng) = 0;  // as measure.hpp's measure()
  virtual void reset(Qubit qubit, Rng& rng) = 0;    // as measure.hpp's reset()
  // The reduced density matrix of 1 or 2 qubits, as reduced_density() below. On a split state the
  // entries between basis states that differ on a global qubit not in `coherences` (a mask over
  // the positions in `qubits`) are left 0: only the entries the caller reads need be exact.
  virtual Eigen::MatrixXcd reduced_density(const std::vector<Qubit>& qubits, unsigned coherences,
                                           std::span<const Gate> ahead) = 0;
  // Any 2^k x 2^k matrix (not necessarily unitary) on k = 1 or 2 qubits, targets[0] the least
  // significant bit of its index.
  virtual void apply_matrix(const std::vector<Qubit>& qubits, const Eigen::MatrixXcd& m,
                            std::span<const Gate> ahead) = 0;
  // One basis index drawn as measure.hpp's sample(state, 1, rng) draws it (the same on every rank).
  virtual std::uint64_t sample_one(Rng& rng) = 0;
  // Adds |a_i|^2 to sum[i] (sum has 2^n entries) for the amplitudes this process holds.
  virtual void add_probabilities(std::vector<double>& sum) = 0;
};

// The whole state vector of one process.
class StateVectorTrajectory final : public TrajectoryState {
 public:
  StateVectorTrajectory(StateVector& state, const Executor& exec) : state_(state), exec_(exec) {}
  void set_zero() override { state_.set_basis_state(0); }
  void apply(const Gate& gate, std::span<const Gate>) override { exec_.apply(state_, gate); }
  bool measure(Qubit qubit, Rng& rng) override;
  void reset(Qubit qubit, Rng& rng) override;
  Eigen::MatrixXcd reduced_density(const std::vector<Qubit>& qubits, unsigned, std::span<const Gate>) override;
  void apply_matrix(const std::vector<Qubit>& qubits, const Eigen::MatrixXcd& m, std::span<const Gate>) override;
  std::uint64_t sample_one(Rng& rng) override;
  void add_probabilities(std::vector<double>& sum) override;

 private:
  StateVector& state_;
  const Executor& exec_;
};

// A circuit in the model's basis with, for every op, the channels after it (gates of mixture
// terms already placed on circuit qubits), and every qubit's readout error. Holds pointers into
// `model`, which must outlive it.
class NoisyCircuit {
 public:
  struct Step {
    const Channel* channel;
    std::vector<Qubit> qubits;
    std::vector<std::vector<Gate>> terms;  // mixtures: term i's gates on circuit qubits
    // Kraus channels: bit t set if the norms ||K_i psi||^2 read coherences of qubits[t] (some
    // K_i^dagger K_i has an entry between basis states that differ there).
    unsigned coherences = 0;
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
  void run_trajectory(TrajectoryState& state, Rng& rng, std::vector<std::uint8_t>& clbits, std::size_t begin,
                      std::size_t end) const;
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

// Applies one Kraus operator of `channel` on `qubits`, drawn with its probability, renormalised
// (one uniform draw; a mixture of unitaries picks its term with it and computes no norm).
void apply_sampled(TrajectoryState& state, const NoisyCircuit::Step& step, Rng& rng, std::span<const Gate> ahead = {});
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
// The state-vector engine on `state` (2^n amplitudes of nc's n qubits, in any form): `shots`
// trajectories read as counts, or without shots `trajectories` of them averaged into
// probabilities (with want_probabilities). On a split state the probabilities are this process's
// share of the sums (the caller adds the shares).
NoisyRunResult run_trajectories(const NoisyCircuit& nc, TrajectoryState& state, std::uint64_t shots,
                                bool want_probabilities, Rng& rng, std::uint64_t trajectories = kDefaultTrajectories);
// The engine `auto` picks for this circuit.
Method resolve_method(const Circuit& circuit, Method method);

}  // namespace qlasim::noise
