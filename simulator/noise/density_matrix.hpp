#pragma once
// The exact density-matrix engine: rho on n qubits held as a 2n-qubit state vector, so the
// state-vector kernels do the work.
//
// Layout: vector index r + 2^n c holds rho[r][c] (qubits 0..n-1 of the vector are the row qubits,
// n..2n-1 the column qubits). A gate U acts as U on the row qubits and conj(U) on the column
// qubits (vec(U rho U^dagger) = (conj(U) (x) U) vec(rho)); a k-qubit channel acts as its 4^k x 4^k
// superoperator on the qubit pairs (q, q + n). kMaxQubits = 14 (a 28-qubit vector, 4 GiB); the
// memory check of StateVector refuses what does not fit.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/executor.hpp"
#include "simulator/noise/channel.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim::noise {

class DensityMatrix {
 public:
  static constexpr int kMaxQubits = 14;
  // |0..0><0..0| on n qubits (0 <= n <= kMaxQubits; ResourceLimit past it or past memory).
  explicit DensityMatrix(int num_qubits, const Parallel& parallel = {});

  int num_qubits() const noexcept { return n_; }
  std::uint64_t dim() const noexcept { return std::uint64_t{1} << n_; }
  // rho[r][c].
  Amp at(std::uint64_t r, std::uint64_t c) const noexcept { return v_[r + (c << n_)]; }
  // The vectorised matrix (index r + 2^n c).
  const StateVector& vector() const noexcept { return v_; }
  StateVector& vector() noexcept { return v_; }
  // rho = |psi><psi|.
  void set_pure(const StateVector& psi);

  // rho -> U rho U^dagger for a unitary gate (barriers are no-ops).
  void apply(const Gate& gate);
  // rho -> channel(rho) on `qubits` (channel.num_qubits() of them, local qubit 0 first).
  void apply(const Channel& channel, std::span<const Qubit> qubits);
  // Reset of `qubit` to |0> (the channel |0><0|, |0><1|).
  void reset(Qubit qubit);

  // The diagonal: outcome probabilities in the computational basis.
  std::vector<double> probabilities() const;
  double trace() const;
  // tr(rho^2) = sum |rho_rc|^2 (rho is Hermitian).
  double purity() const;

 private:
  int n_;
  Executor exec_;
  StateVector v_;
};

// The gate U shifted onto qubits q + shift with its matrix conjugated (conj(U)), so that applying
// `gate` and then `conjugate_shifted(gate, n)` to a density-matrix vector computes U rho U^dagger.
Gate conjugate_shifted(const Gate& gate, int shift);

// Which engine `qlasim run --noise` uses.
enum class Method { StateVector, DensityMatrix, Auto };
Method method_from_name(const std::string& name);  // "statevector", "density-matrix", "auto"
const char* method_name(Method m) noexcept;
// auto: the density matrix up to kAutoDensityQubits qubits, trajectories above (and for circuits
// with mid-circuit measurement or classical conditions, which the density matrix does not run).
inline constexpr int kAutoDensityQubits = 10;

}  // namespace qlasim::noise
