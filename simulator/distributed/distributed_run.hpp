#pragma once
// run_circuit over MPI ranks: simulator/run.hpp's run_circuit on a DistributedState, with the
// same results (docs/distributed.md): the same deferral of measurements, the state before the
// final measurements (gathered at rank 0 in logical order), and counts drawn with the same
// generator calls, so the same seed gives the same counts whatever the rank count. A circuit that
// still has mid-circuit measure, reset or if after deferral (run_circuit branches over outcomes)
// runs on every rank in one process with run_circuit itself: the same output, not distributed.
// Collective: every rank calls it with the same arguments.
#include <cstdint>

#include "circuit/circuit.hpp"
#include "simulator/distributed/distributed_state.hpp"
#include "simulator/run.hpp"

namespace qlasim::distributed {

struct DistributedRun {
  CircuitRun run;       // at rank 0: as run_circuit's (state gathered when asked); elsewhere counts empty, no state
  ExchangeStats stats;  // this rank's exchanges
  int global_qubits = 0;
};

// Throws as DistributedState (rank counts that cannot split the state, before any allocation),
// and ResourceLimit if `gather_state` and the whole state does not fit in rank 0's memory.
DistributedRun run_circuit_distributed(const Comm& comm, const Circuit& circuit, std::uint64_t shots, Rng& rng,
                                       const DistributedOptions& options = {}, bool gather_state = true,
                                       const CancelCheck& cancel = {});

}  // namespace qlasim::distributed
