#pragma once
// Running OpenQASM 3 programs whose classical control happens at run time (qasm::Program that did
// not lower to a Circuit): the program is interpreted once per shot against a state vector.
//
// The unitary gates between two measurements, resets or qubit declarations (a stretch) are
// collected, not applied one by one. A stretch seen a second time (the same gates, compared
// exactly: a loop body, the same code in the next shot) is planned once (simulator/plan.hpp:
// fused, cache-blocked) and the plan is kept for every later occurrence; a stretch seen once, or
// one on a small register, runs gate by gate. Gates after a program's last measurement are never
// applied when the program declares bits (they cannot change the result).
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "circuit/qasm/program.hpp"
#include "simulator/executor.hpp"
#include "simulator/plan.hpp"
#include "simulator/random.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

struct StateMachineOptions {
  bool plans = true;            // stretches through cached plans; false: every gate applied at once
  int min_plan_qubits = 8;      // smaller registers run gate by gate (a plan cannot pay there)
  std::size_t min_plan_gates = 2;
  std::size_t max_cached = 256; // stretches remembered (seen once or planned); then gate by gate
  PlanOptions plan = {};
};

// A qasm::Machine that runs a program shot after shot (run_program_shots): StateMachine here, and
// DistributedMachine on a state split over MPI ranks (simulator/distributed/distributed_program.hpp).
class ShotMachine : public qasm::Machine {
 public:
  // Back to no qubits in use, |0...0>; gates not yet applied are dropped.
  virtual void restart() = 0;
  // Qubits in use (declared by the program in this shot).
  virtual int num_qubits() const = 0;
  // One basis index drawn from the state as measure.hpp's sample(state, 1, rng) draws it.
  virtual std::uint64_t sample_one() = 0;
};

// A ShotMachine on a state vector. Qubits added by the program start in |0>; the vector is
// kept between shots (reset to |0...0>), so later shots allocate nothing.
class StateMachine final : public ShotMachine {
 public:
  StateMachine(Rng& rng, const Executor& executor = Executor(), StateMachineOptions options = {})
      : rng_(rng), executor_(executor), options_(options) {}
  void restart() override;
  int num_qubits() const noexcept override { return used_; }
  std::uint64_t sample_one() override;
  // Applies the gates collected since the last measurement, reset or declaration.
  void flush();
  // The state after the last flush().
  const StateVector& state() const noexcept { return state_; }
  // Stretches run through a plan / planned (each plan is built once).
  std::uint64_t planned_runs() const noexcept { return planned_runs_; }
  std::size_t plans_built() const noexcept { return plans_built_; }

  void add_qubits(int count) override;
  void apply(const Gate& gate) override;
  bool measure(Qubit qubit) override;
  void measure_all(const std::vector<Qubit>& qubits, std::vector<std::uint8_t>& outcomes) override;
  void reset(Qubit qubit) override;
  void global_phase(double angle) override;

 private:
  struct Stretch {
    std::vector<Gate> gates;
    double phase = 0.0;
    int num_qubits = 0;
    std::unique_ptr<Plan> plan;  // built the second time the stretch is seen
  };
  void apply_directly();

  Rng& rng_;
  Executor executor_;
  StateMachineOptions options_;
  StateVector state_{0};
  int used_ = 0;
  std::vector<Gate> pending_;
  double pending_phase_ = 0.0;
  std::unordered_map<std::uint64_t, std::vector<Stretch>> stretches_;  // by hash
  std::size_t num_stretches_ = 0;
  std::uint64_t planned_runs_ = 0;
  std::size_t plans_built_ = 0;
};

// Outcome counts of `shots` runs, keyed by the classical bits c[m-1]..c[0] (by the qubits
// q[n-1]..q[0], sampled at the end of each shot, when the shot measured nothing or the program
// declares no bits: the rule of run_circuit, whatever values the bits were given). *by_bits: whether
// the keys are the bits.
std::map<std::string, std::uint64_t> run_program_shots(const qasm::Program& program, std::uint64_t shots, Rng& rng,
                                                       int* num_qubits = nullptr, int* num_clbits = nullptr,
                                                       const StateMachineOptions& options = {}, bool* by_bits = nullptr);
// The same on any machine (restarted before each shot; its generator draws the outcomes).
std::map<std::string, std::uint64_t> run_program_shots(const qasm::Program& program, std::uint64_t shots,
                                                       ShotMachine& machine, int* num_qubits = nullptr,
                                                       int* num_clbits = nullptr, bool* by_bits = nullptr);

}  // namespace qlasim
