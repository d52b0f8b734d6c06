#pragma once
// Noise channels as sets of Kraus operators on 1 or 2 qubits, and readout errors.
//
// A channel maps rho to sum_i K_i rho K_i^dagger. Every channel is checked when it is made: the
// parameters lie in their ranges and sum_i K_i^dagger K_i = I within kKrausTolerance; a bad one is
// refused with InvalidArgument naming the channel and the violated condition.
//
// Channels that are a probabilistic mixture of unitaries (depolarizing, bit flip, phase flip,
// Pauli, mixtures of gates) also keep that form: the trajectory engine then picks one unitary by
// its probability and needs no norm computation. The Kraus operators are always there (the exact
// density-matrix engine uses them).
//
// Local qubit order: for a 2-qubit channel, local qubit 0 is the least significant bit of the
// operators' matrix index (as for gates, circuit/gate.hpp); Pauli strings are written with the
// highest qubit first ("XZ" is X on local qubit 1 and Z on local qubit 0), as Qiskit writes them.
#include <Eigen/Dense>
#include <map>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"

namespace qlasim::noise {

inline constexpr double kKrausTolerance = 1e-10;
inline constexpr int kMaxChannelQubits = 2;

class Channel {
 public:
  // A channel from explicit Kraus operators (all 2^k x 2^k, k = 1 or 2). `name` is used in messages.
  static Channel kraus(std::string name, std::vector<Eigen::MatrixXcd> operators);
  // A mixture: with probability probabilities[i] the circuit unitaries[i] (on k qubits) is applied.
  // The probabilities must lie in [0, 1] and sum to 1 within kKrausTolerance.
  static Channel mixture(std::string name, std::vector<double> probabilities, std::vector<Circuit> unitaries);

  const std::string& name() const noexcept { return name_; }
  int num_qubits() const noexcept { return num_qubits_; }
  const std::vector<Eigen::MatrixXcd>& operators() const noexcept { return kraus_; }
  bool is_mixture() const noexcept { return !unitaries_.empty(); }
  const std::vector<double>& probabilities() const noexcept { return probabilities_; }
  const std::vector<Circuit>& unitaries() const noexcept { return unitaries_; }
  // True if the channel is the identity map (every operator a multiple of I): it can be skipped.
  bool is_identity() const noexcept { return identity_; }

  // The superoperator S on the vectorised density matrix: index (r + 2^k c) holds rho[r][c], and
  // S = sum_i conj(K_i) (x) K_i, so vec(K rho K^dagger) = S vec(rho). 4^k x 4^k.
  Eigen::MatrixXcd superoperator() const;
  // The channel applied to a 2^k x 2^k density matrix (sum_i K_i rho K_i^dagger).
  Eigen::MatrixXcd apply(const Eigen::MatrixXcd& rho) const;

 private:
  Channel() = default;
  void check();
  std::string name_;
  int num_qubits_ = 1;
  std::vector<Eigen::MatrixXcd> kraus_;
  std::vector<double> probabilities_;
  std::vector<Circuit> unitaries_;
  bool identity_ = false;
};

// The named channels (Qiskit Aer's definitions where it has them).
// depolarizing: rho -> (1 - p) rho + p I / 2^k, k = num_qubits (1 or 2), p in [0, 1]; a mixture of
// the 4^k Pauli strings (identity 1 - p + p / 4^k, each other p / 4^k).
Channel depolarizing(double p, int num_qubits = 1);
// amplitude damping: K0 = [[1, 0], [0, sqrt(1 - gamma)]], K1 = [[0, sqrt(gamma)], [0, 0]].
Channel amplitude_damping(double gamma);
// phase damping: K0 = [[1, 0], [0, sqrt(1 - lambda)]], K1 = [[0, 0], [0, sqrt(lambda)]].
Channel phase_damping(double lambda);
// bit flip: X with probability p; phase flip: Z with probability p.
Channel bit_flip(double p);
Channel phase_flip(double p);
// Pauli channel: each Pauli string (length 1 or 2, all the same length, letters I X Y Z) with its
// probability; the identity takes what is left (the given probabilities must sum to at most 1).
Channel pauli(const std::map<std::string, double>& probabilities);
// Thermal relaxation towards |0> over a gate of duration `time`: populations decay as exp(-t/T1),
// coherences as exp(-t/T2). Needs T1 > 0, 0 < T2 <= 2 T1, time >= 0 (any one unit for all three).
Channel thermal_relaxation(double t1, double t2, double time);

// Readout error of one qubit: probabilities[i][j] = P(read j | the qubit is in |i>) (Qiskit's
// layout). Rows lie in [0, 1] and sum to 1 within kKrausTolerance.
struct ReadoutError {
  double p[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
  static ReadoutError from(double p00, double p01, double p10, double p11);
  bool is_identity() const noexcept { return p[0][1] == 0.0 && p[1][0] == 0.0; }
};

}  // namespace qlasim::noise
