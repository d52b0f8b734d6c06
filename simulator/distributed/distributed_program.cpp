#include "simulator/distributed/distributed_program.hpp"

#include <string>

#include "simulator/distributed/comm.hpp"

namespace qlasim::distributed {

DistributedState& DistributedMachine::state() {
  if (!state_) state_.emplace(comm_, used_, opt_);
  return *state_;
}

void DistributedMachine::restart() {
  used_ = 0;
  if (state_) state_->set_basis_state(0);
}

void DistributedMachine::add_qubits(int count) {
  used_ += count;
  if (state_ && used_ > state_->num_qubits()) state_->add_qubits(used_ - state_->num_qubits());
}

void DistributedMachine::apply(const Gate& gate) {
  if (gate.kind == GateKind::Barrier) return;
  state().apply(gate);
}

// StateMachine's draw (outcome 1 when uniform01 * (p0 + p1) < p1, then the collapse): the state's own.
bool DistributedMachine::measure(Qubit q) { return state().measure(q, rng_); }

void DistributedMachine::reset(Qubit q) { state().reset(q, rng_); }

void DistributedMachine::measure_all(const std::vector<Qubit>& qubits, std::vector<std::uint8_t>& outcomes) {
  outcomes.clear();
  if (qubits.size() < 3) {  // as StateMachine: one by one
    for (Qubit q : qubits) outcomes.push_back(measure(q) ? 1 : 0);
    return;
  }
  // measure.hpp's measure_qubits: the joint outcome from one sampled basis index, then the
  // projection (here qubit by qubit; the same state up to rounding).
  const std::uint64_t drawn = sample_one();
  DistributedState& st = state();
  for (Qubit q : qubits) {
    const bool one = ((drawn >> q) & 1U) != 0;
    outcomes.push_back(one ? 1 : 0);
    const auto [p0, p1] = st.outcome_probabilities(q);
    st.collapse(q, one, one ? p1 : p0);
  }
}

void DistributedMachine::global_phase(double angle) {
  if (state_) state_->add_global_phase(angle);
}

std::uint64_t DistributedMachine::sample_one() { return state().sample_one(rng_); }

}  // namespace qlasim::distributed
