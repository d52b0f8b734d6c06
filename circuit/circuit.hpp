#pragma once
// The Circuit value: a qubit count, a classical bit count, a global phase and ordered operations.
// append() validates every operation, so everything downstream (simulator, printers, passes) can
// trust a Circuit without checking again.
#include <cstddef>
#include <string>
#include <vector>

#include "circuit/gate.hpp"

namespace qlasim {

class Circuit {
 public:
  // Bounds of the IR. A circuit may be far wider than any state vector (reading, converting,
  // counting and decomposing need no amplitudes); only simulation is bounded, by memory
  // (StateVector::kMaxQubits and the memory available).
  static constexpr int kMaxQubits = 1 << 20;
  static constexpr int kMaxClbits = 1 << 20;
  static constexpr int kMaxUnitaryQubits = 10;
  static constexpr double kUnitaryTolerance = 1e-9;

  explicit Circuit(int num_qubits = 0, int num_clbits = 0);

  int num_qubits() const noexcept { return num_qubits_; }
  int num_clbits() const noexcept { return num_clbits_; }
  const std::vector<Gate>& ops() const noexcept { return ops_; }
  std::size_t size() const noexcept { return ops_.size(); }
  bool empty() const noexcept { return ops_.empty(); }
  double global_phase() const noexcept { return global_phase_; }

  // Validates and appends; throws InvalidArgument naming the gate, the argument, the bad value and
  // the allowed range. A barrier with no qubits means every qubit.
  Circuit& append(Gate gate);
  // Appends every op of `other` (which must not have more qubits or clbits), qubit i -> qubit i.
  Circuit& compose(const Circuit& other);
  // Appends `other` with its qubit i mapped to qubits[i] (clbits map identically).
  Circuit& compose(const Circuit& other, const std::vector<Qubit>& qubits);
  // Throws InvalidArgument for a phase that is not finite. Phases add as doubles while they stay
  // within 1024 radians; beyond, modulo 2 pi (add_angles in gate.hpp), so the sum never overflows.
  void add_global_phase(double phase);
  void reserve(std::size_t n) { ops_.reserve(n); }
  void clear() noexcept { ops_.clear(); global_phase_ = 0.0; }

  // The inverse circuit (reversed order, each gate inverted, phase negated). Throws
  // InvalidArgument if the circuit measures or resets.
  Circuit inverse() const;
  // True if no op is a measure, reset or classically conditioned.
  bool is_unitary() const noexcept;

  bool operator==(const Circuit& other) const = default;

 private:
  void validate(const Gate& gate) const;

  int num_qubits_;
  int num_clbits_;
  double global_phase_ = 0.0;
  std::vector<Gate> ops_;
};

}  // namespace qlasim
