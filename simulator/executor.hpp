#pragma once
// The executor maps a Circuit's operations onto kernel calls. It is the seam where later backends
// (fused and cache-blocked execution, a distributed state) slot in: circuit/ and qla/ call only
// this interface.
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/parallel.hpp"
#include "simulator/plan.hpp"
#include "simulator/random.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

// Called between gates and between shots of long runs; returning true stops the run with Cancelled
// (circuit/error.hpp). It must be cheap: throttle any expensive check inside it.
using CancelCheck = std::function<bool()>;

class Executor {
 public:
  explicit Executor(Parallel parallel = {}, CancelCheck cancel = {}) : parallel_(parallel), cancel_(std::move(cancel)) {}
  const Parallel& parallel() const noexcept { return parallel_; }

  // Applies one unitary gate (barriers are no-ops). The gate must come from a Circuit with at
  // most state.num_qubits() qubits; throws InvalidArgument for measure/reset (they need a
  // generator: use run) and for qubits beyond the state.
  void apply(StateVector& state, const Gate& gate) const;
  // Runs a whole circuit. Measurements write `clbits` (resized to the circuit's clbit count),
  // conditions read them, `rng` drives measurement and reset. The global phase is applied. With a
  // cancel check, it is asked before every op; the state is left part-way on Cancelled.
  void run(const Circuit& circuit, StateVector& state, Rng& rng, std::vector<std::uint8_t>& clbits) const;
  // Runs a unitary circuit (throws InvalidArgument if it measures, resets or is conditioned).
  void run(const Circuit& circuit, StateVector& state) const;
  // Runs a prepared plan (fused, cache-blocked; see simulator/plan.hpp) with this executor's
  // parallel policy. Throws InvalidArgument if the plan is for another qubit count.
  void run(const Plan& plan, StateVector& state) const { plan.run(state, parallel_); }

 private:
  Parallel parallel_;
  CancelCheck cancel_;
};

}  // namespace qlasim
