#include "simulator/distributed/distributed_run.hpp"

#include <algorithm>
#include <string>

#include "circuit/error.hpp"
#include "simulator/classical.hpp"
#include "simulator/distributed/comm.hpp"

namespace qlasim::distributed {
namespace {

bool is_dynamic_op(const Gate& g) { return g.kind == GateKind::Measure || g.kind == GateKind::Reset || g.condition; }

}  // namespace

namespace {

// As simulator/run.cpp: the trailing unconditioned measures and barriers (has_final_measures), and
// the trailing measures, resets and barriers applied to sampled indices (the classical tail).
std::size_t trailing(const Circuit& c, bool resets) {
  std::size_t end = c.size();
  while (end > 0) {
    const Gate& g = c.ops()[end - 1];
    if (g.condition) break;
    if (g.kind != GateKind::Measure && g.kind != GateKind::Barrier && !(resets && g.kind == GateKind::Reset)) break;
    --end;
  }
  return end;
}

struct TailOp {
  bool reset = false;
  Qubit qubit = 0;
  int clbit = 0;
};

}  // namespace

DistributedRun run_circuit_distributed(const Comm& comm, const Circuit& c, std::uint64_t shots, Rng& rng,
                                       const DistributedOptions& opt, bool gather_state, const CancelCheck& cancel) {
  const int n = c.num_qubits();
  DistributedRun out;
  CircuitRun& r = out.run;
  // The single-process executor's steps (simulator/run.hpp): deferral, then the classical tail.
  std::size_t moved = 0;
  const Circuit work = defer_measurements(c, &moved);
  const std::size_t tail_start = trailing(work, true);
  Circuit body(work.num_qubits(), work.num_clbits());
  std::vector<TailOp> tail;
  bool body_dynamic = false;
  for (std::size_t i = 0; i < work.size(); ++i) {
    const Gate& g = work.ops()[i];
    if (i < tail_start) {
      body.append(g);
      body_dynamic = body_dynamic || is_dynamic_op(g);
    } else if (g.kind == GateKind::Measure) {
      for (std::size_t k = 0; k < g.targets.size(); ++k) tail.push_back({false, g.targets[k], g.clbits[k]});
    } else if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) tail.push_back({true, q, 0});
    }
  }
  body.add_global_phase(work.global_phase());
  if (body_dynamic) {
    // Branching over mid-circuit outcomes is not distributed: every rank runs the single-process
    // executor (the same draws, the same counts), rank 0 reports. docs/distributed.md.
    r = run_circuit(c, shots, rng, cancel);
    if (comm.rank() != 0) r.counts.clear();
    return out;
  }
  const int max_targets = max_local_targets(c);
  out.global_qubits = global_qubits_for(n, comm.size(), max_targets);
  r.num_qubits = n;
  r.num_clbits = c.num_clbits();
  r.dynamic = is_dynamic(c);
  r.shots = (r.dynamic && shots == 0) ? kDefaultDynamicShots : shots;
  for (const Gate& g : c.ops()) r.measures = r.measures || g.kind == GateKind::Measure;
  for (std::size_t i = trailing(c, false); i < c.size(); ++i)
    r.has_final_measures = r.has_final_measures || c.ops()[i].kind == GateKind::Measure;
  r.execution.fusion = true;
  r.execution.deferred = moved;
  r.execution.method = "single pass";
  r.execution.max_live_states = 1;
  r.execution.segments = SegmentedCircuit(body, n).num_segments();
  const bool root = comm.rank() == 0;
  const bool gather = gather_state && !r.dynamic;
  if (gather && root && StateVector::bytes_available() > 0 &&
      StateVector::bytes_needed(n) > StateVector::bytes_available())
    throw ResourceLimit("run: gathering the " + std::to_string(n) + "-qubit state at rank 0 needs " +
                        std::to_string(StateVector::bytes_needed(n) >> 20) + " MiB, " +
                        std::to_string(StateVector::bytes_available() >> 20) + " MiB are available");

  DistributedState st(comm, n, opt, max_targets);
  std::vector<std::uint8_t> clbits;
  st.run(body, rng, clbits, cancel);  // unitary: draws nothing
  if (r.shots > 0) {
    const std::vector<std::uint64_t> draws = st.sample(r.shots, rng, 0);
    std::vector<std::uint8_t> bits;
    for (std::uint64_t idx : draws) {
      bits = clbits;
      for (const TailOp& t : tail) {
        if (t.reset) {
          idx &= ~(std::uint64_t{1} << t.qubit);
        } else {
          bits[static_cast<std::size_t>(t.clbit)] = (idx >> t.qubit) & 1U;
        }
      }
      ++r.counts[r.measures ? clbit_string(bits) : bitstring(idx, n)];
    }
  }
  if (gather) {
    const std::vector<Amp> amps = st.gather(0);
    if (root) {
      r.state.emplace(n);
      r.state->assign(amps);
    }
  }
  out.stats = st.stats();
  return out;
}

}  // namespace qlasim::distributed
