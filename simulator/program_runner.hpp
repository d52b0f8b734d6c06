#pragma once
// Running OpenQASM 3 programs whose classical control happens at run time (qasm::Program that did
// not lower to a Circuit): the program is interpreted once per shot against a state vector.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "circuit/qasm/program.hpp"
#include "simulator/executor.hpp"
#include "simulator/random.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

// A qasm::Machine on a state vector. Qubits added by the program start in |0>; the vector is
// kept between shots (reset to |0...0>), so later shots allocate nothing.
class StateMachine final : public qasm::Machine {
 public:
  StateMachine(Rng& rng, const Executor& executor = Executor()) : rng_(rng), executor_(executor) {}
  // Back to no qubits in use, |0...0>.
  void restart();
  int num_qubits() const noexcept { return used_; }
  const StateVector& state() const noexcept { return state_; }

  void add_qubits(int count) override;
  void apply(const Gate& gate) override;
  bool measure(Qubit qubit) override;
  void reset(Qubit qubit) override;
  void global_phase(double angle) override;

 private:
  Rng& rng_;
  Executor executor_;
  StateVector state_{0};
  int used_ = 0;
};

// Outcome counts of `shots` runs, keyed by the classical bits c[m-1]..c[0] (by the qubits
// q[n-1]..q[0], sampled at the end of each shot, when the program declares no bits).
std::map<std::string, std::uint64_t> run_program_shots(const qasm::Program& program, std::uint64_t shots, Rng& rng,
                                                       int* num_qubits = nullptr, int* num_clbits = nullptr);

}  // namespace qlasim
