#pragma once
// StateVector: 2^n complex<double> amplitudes, 64-byte aligned; qubit 0 is the least significant
// bit of the basis index. The size is checked against n <= kMaxQubits and available memory before
// anything is allocated.
//
// Distributed seam: a future MPI backend splits the amplitudes by the top qubits across ranks.
// Everything above the executor (circuit/, qla/) talks only to Executor and measure.hpp, which take
// a StateVector; a distributed state type slots in behind those same calls.
#include <complex>
#include <cstdint>
#include <string>
#include <memory>
#include <span>

#include "simulator/parallel.hpp"

namespace qlasim {

using Amp = std::complex<double>;

class StateVector {
 public:
  static constexpr int kMaxQubits = 40;
  static constexpr std::size_t kAlignment = 64;

  // |0...0> on n qubits. Throws ResourceLimit if n > kMaxQubits or the vector does not fit in the
  // memory available now, InvalidArgument if n < 0.
  explicit StateVector(int num_qubits, const Parallel& parallel = {});
  StateVector(const StateVector& other);
  StateVector& operator=(const StateVector& other);
  StateVector(StateVector&&) noexcept = default;
  StateVector& operator=(StateVector&&) noexcept = default;

  static std::uint64_t bytes_needed(int num_qubits) noexcept;
  // Bytes the operating system reports as available (MemAvailable), 0 if unknown.
  static std::uint64_t bytes_available() noexcept;
  // "268435456 bytes (256.0 MiB)": a byte count as the memory messages print it.
  static std::string bytes_text(std::uint64_t bytes);

  int num_qubits() const noexcept { return num_qubits_; }
  std::uint64_t size() const noexcept { return std::uint64_t{1} << num_qubits_; }
  Amp* data() noexcept { return amps_.get(); }
  const Amp* data() const noexcept { return amps_.get(); }
  std::span<Amp> amplitudes() noexcept { return {data(), size()}; }
  std::span<const Amp> amplitudes() const noexcept { return {data(), size()}; }
  Amp& operator[](std::uint64_t i) noexcept { return amps_[i]; }
  const Amp& operator[](std::uint64_t i) const noexcept { return amps_[i]; }

  // Sets the state to the basis state |index>. Throws InvalidArgument if index >= size().
  void set_basis_state(std::uint64_t index);
  // Copies amplitudes in (size must match); no normalisation is done.
  void assign(std::span<const Amp> amplitudes);

 private:
  struct Free {
    void operator()(Amp* p) const noexcept;
  };
  int num_qubits_;
  std::unique_ptr<Amp[], Free> amps_;
};

}  // namespace qlasim
