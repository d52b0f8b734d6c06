#include "simulator/distributed/distributed_run.hpp"

#include <algorithm>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>

#include "circuit/error.hpp"
#include "simulator/branching.hpp"
#include "simulator/distributed/comm.hpp"

namespace qlasim::distributed {
namespace {

// simulator/branching.hpp's backend on a DistributedState: every call is collective, and the
// reductions give every rank the same probabilities, so every rank takes the same branches. The
// Brancher asks probability_one (is the outcome certainly 0?) and then, if it is not zero,
// outcome_probabilities of the same state and qubit: here both come from one reduction (p1 is 0
// in both exactly when every amplitude of the |1> half is zero). The look-ahead of a segment or a
// conditioned gate reads the rest of the body after it (`later`), measures and conditioned gates
// included, so an exchange does not evict a qubit that the next segment needs.
struct Backend {
  using State = DistributedState;
  const BodySteps& body;
  const std::vector<Gate>& rest;                 // the body's gates in step order
  const std::vector<std::size_t>& after_segment;  // where in `rest` the gates after segment i start
  const std::vector<std::size_t>& after_op;       // ... after body.ops[i]
  struct Last {
    const DistributedState* state = nullptr;
    Qubit qubit = -1;
    std::pair<double, double> p{};
  };
  mutable Last last{};

  void segment(std::size_t index, DistributedState& st) const {
    last = {};
    st.run(body.segments[index], later(after_segment[index]));
  }
  void apply(DistributedState& st, const Gate& g) const {
    last = {};
    // The Brancher passes the conditioned gate of body.ops itself: its index gives what follows it
    // (any other gate: no look-ahead).
    const std::less<const Gate*> before;
    const Gate* ops = body.ops.data();
    const bool ours = !before(&g, ops) && before(&g, ops + body.ops.size());
    st.apply(g, ours ? later(after_op[static_cast<std::size_t>(&g - ops)]) : std::span<const Gate>());
  }
  std::span<const Gate> later(std::size_t from) const { return std::span<const Gate>(rest).subspan(from); }
  double probability_one(DistributedState& st, Qubit q) const {
    last = {&st, q, st.outcome_probabilities(q)};
    return last.p.second;
  }
  std::pair<double, double> outcome_probabilities(DistributedState& st, Qubit q) const {
    if (last.state == &st && last.qubit == q) {  // the call just before, on this state
      const std::pair<double, double> p = last.p;
      last = {};
      return p;
    }
    return st.outcome_probabilities(q);
  }
  void collapse(DistributedState& st, Qubit q, bool one, double kept, bool reset) const {
    last = {};
    st.collapse(q, one, kept, reset);
  }
};

// Live branch states the budget allows, the same on every rank (the smallest over the ranks). An
// explicit budget is for the whole state, as in one process: each rank holds 1/R of every branch,
// so the same budget allows as many branch states. The default is default_branch_memory() of this
// node over the ranks that share it. The exchange buffers are one pair per rank, shared by all
// branches (DistributedState), and not counted.
std::uint64_t branch_states(const Comm& comm, const ExecutionOptions& opt, int local_qubits) {
  const auto per_node = static_cast<std::uint64_t>(comm.node_size());  // collective: every rank calls it
  const std::uint64_t budget = opt.branch_memory_bytes != 0
                                   ? opt.branch_memory_bytes / static_cast<std::uint64_t>(comm.size())
                                   : default_branch_memory() / std::max<std::uint64_t>(per_node, 1);
  return comm.allreduce_min(budget) / std::max<std::uint64_t>(StateVector::bytes_needed(local_qubits), 1);
}

}  // namespace

DistributedRun run_circuit_distributed(const Comm& comm, const Circuit& c, std::uint64_t shots, Rng& rng,
                                       const ExecutionOptions& opt, const StateRequest& request) {
  const int n = c.num_qubits();
  DistributedRun out;
  // The single-process executor's steps (simulator/run.hpp): swap elision, deferral, then the
  // classical tail.
  const RunSplit split = split_run(c, opt.defer_measurements, opt.elide_swaps);
  CircuitRun& r = out.run;
  r = describe_run(c, shots);
  const int max_targets = max_local_targets(c);
  out.global_qubits = global_qubits_for(n, comm.size(), max_targets);
  const BodySteps body = cut_body(split.body);
  r.execution.fusion = opt.fusion;
  r.execution.deferred = split.deferred;
  r.execution.swaps_elided = split.swaps_elided;
  r.execution.segments = body.segments.size();
  const bool root = comm.rank() == 0;
  const bool gather = request.kind == StateRequest::Kind::Whole && !r.dynamic;
  if (gather && root && StateVector::bytes_available() > 0 &&
      StateVector::bytes_needed(n) > StateVector::bytes_available())
    throw ResourceLimit("run: gathering the " + std::to_string(n) + "-qubit state at rank 0 needs " +
                        std::to_string(StateVector::bytes_needed(n) >> 20) + " MiB, " +
                        std::to_string(StateVector::bytes_available() >> 20) + " MiB are available");

  DistributedOptions dist;
  dist.use_plan = opt.fusion;
  dist.parallel = opt.parallel;
  DistributedState st(comm, n, dist, max_targets);
  const std::shared_ptr<const ExchangeStats> stats = st.shared_stats();  // of st and its branches
  if (split.body_dynamic) {
    // Step 4 as in one process (simulator/branching.hpp): shots split binomially between outcomes,
    // each branch a copy of every rank's slice, the budget counted in per-rank memory.
    std::vector<Gate> rest;
    std::vector<std::size_t> after_segment(body.segments.size()), after_op(body.ops.size());
    for (const BodySteps::Step& step : body.steps) {
      if (step.segment) {
        const auto& ops = body.segments[step.index].ops();
        rest.insert(rest.end(), ops.begin(), ops.end());
        after_segment[step.index] = rest.size();
      } else {
        rest.push_back(body.ops[step.index]);
        after_op[step.index] = rest.size();
      }
    }
    const Backend backend{body, rest, after_segment, after_op};
    const Brancher<Backend>::Leaf leaf = [&](DistributedState& s, const std::vector<std::uint8_t>& clbits,
                                             std::uint64_t k) {
      for (std::uint64_t idx : s.sample(k, rng, 0)) count_outcome(r, idx, split.tail, clbits);
    };
    const std::uint64_t states = branch_states(comm, opt, st.num_local());
    Brancher<Backend>(body, backend, c.num_clbits(), opt.branch)
        .run_shots(std::move(st), r.shots, rng, leaf, r.execution, states, {});
    name_branching_method(r.execution, opt.branch, r.shots);
    out.stats = *stats;
    return out;
  }
  r.execution.method = "single pass";
  r.execution.max_live_states = 1;
  std::vector<std::uint8_t> clbits;
  st.run(split.body, rng, clbits);  // unitary: draws nothing
  if (r.shots > 0)
    for (std::uint64_t idx : st.sample(r.shots, rng, 0)) count_outcome(r, idx, split.tail, clbits);
  if (request.kind == StateRequest::Kind::Listing && !r.dynamic) {
    std::vector<BasisEntry> listing = st.select_states(request.threshold, request.top, out.above, 0);
    if (root) out.listing = std::move(listing);
  }
  if (gather) {
    const std::vector<Amp> amps = st.gather(0);
    if (root) {
      r.state.emplace(n);
      r.state->assign(amps);
    }
  }
  out.stats = *stats;
  return out;
}

}  // namespace qlasim::distributed
