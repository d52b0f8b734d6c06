#include "simulator/run.hpp"

#include <algorithm>

#include "circuit/error.hpp"
#include "circuit/passes/swaps.hpp"
#include "simulator/branching.hpp"
#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"

namespace qlasim {

namespace {

// Index of the first op of the trailing run of unconditioned measures and barriers.
std::size_t final_measure_start(const Circuit& c) {
  std::size_t end = c.size();
  while (end > 0) {
    const Gate& g = c.ops()[end - 1];
    if (g.condition) break;
    if (g.kind != GateKind::Measure && g.kind != GateKind::Barrier) break;
    --end;
  }
  return end;
}

// Index of the first op of the trailing run of unconditioned measures, resets and barriers: the
// classical tail, applied to sampled basis indices.
std::size_t classical_tail_start(const Circuit& c) {
  std::size_t end = c.size();
  while (end > 0) {
    const Gate& g = c.ops()[end - 1];
    if (g.condition) break;
    if (g.kind != GateKind::Measure && g.kind != GateKind::Reset && g.kind != GateKind::Barrier) break;
    --end;
  }
  return end;
}

bool is_dynamic_op(const Gate& g) { return g.kind == GateKind::Measure || g.kind == GateKind::Reset || g.condition; }

// Unitary segments longer than this are cut, so that a cancel check comes at least every so many
// gates (a plan runs without one) and plans stay small; the extra pass per cut is negligible.
constexpr std::size_t kMaxSegmentGates = 8192;

}  // namespace

bool is_dynamic(const Circuit& c) {
  const std::size_t end = final_measure_start(c);
  for (std::size_t i = 0; i < end; ++i)
    if (is_dynamic_op(c.ops()[i])) return true;
  return false;
}

FinalMeasureSplit split_final_measurements(const Circuit& c) {
  const std::size_t end = final_measure_start(c);
  FinalMeasureSplit s{Circuit(c.num_qubits(), c.num_clbits()), {}, false, false};
  s.body.reserve(end);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Gate& g = c.ops()[i];
    if (g.kind == GateKind::Measure) s.measures = true;
    if (i < end) {
      s.body.append(g);
      if (is_dynamic_op(g)) s.dynamic = true;
    } else if (g.kind == GateKind::Measure) {
      for (std::size_t k = 0; k < g.targets.size(); ++k) s.final_measures.emplace_back(g.targets[k], g.clbits[k]);
    }
  }
  s.body.add_global_phase(c.global_phase());
  return s;
}

Circuit defer_measurements(const Circuit& c, std::size_t* moved) {
  const std::size_t n = c.size();
  std::vector<char> deferred(n, 0);
  std::vector<char> qubit_used(static_cast<std::size_t>(c.num_qubits()), 0);
  std::vector<char> bit_used(static_cast<std::size_t>(c.num_clbits()), 0);  // read by a condition or written later
  std::size_t last_kept = n;  // the last op that stays in place (barriers aside)
  for (std::size_t k = n; k-- > 0;) {
    const Gate& g = c.ops()[k];
    if (g.kind == GateKind::Barrier) continue;
    if (!g.condition && (g.kind == GateKind::Measure || g.kind == GateKind::Reset)) {
      bool free = true;
      for (Qubit q : g.targets) free = free && !qubit_used[static_cast<std::size_t>(q)];
      for (int b : g.clbits) free = free && !bit_used[static_cast<std::size_t>(b)];
      if (free) {
        deferred[k] = 1;
        continue;
      }
    }
    if (last_kept == n) last_kept = k;
    for (Qubit q : g.qubits()) qubit_used[static_cast<std::size_t>(q)] = 1;
    for (int b : g.clbits) bit_used[static_cast<std::size_t>(b)] = 1;
    if (g.condition)
      for (int i = 0; i < g.condition->size; ++i) bit_used[static_cast<std::size_t>(g.condition->first + i)] = 1;
  }
  Circuit out(c.num_qubits(), c.num_clbits());
  out.reserve(n);
  std::size_t count = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (!deferred[k]) out.append(c.ops()[k]);
  for (std::size_t k = 0; k < n; ++k)
    if (deferred[k]) {
      out.append(c.ops()[k]);
      if (last_kept != n && k < last_kept) ++count;
    }
  out.add_global_phase(c.global_phase());
  if (moved) *moved = count;
  return out;
}

std::uint64_t default_branch_memory() noexcept {
  const std::uint64_t avail = StateVector::bytes_available();
  return avail != 0 ? avail / 2 : std::uint64_t{1} << 30;
}

BodySteps cut_body(const Circuit& body) {
  BodySteps out;
  Circuit current(body.num_qubits());
  std::size_t gates = 0;
  auto flush = [&] {
    if (gates == 0 && current.global_phase() == 0.0) return;
    out.steps.push_back({true, out.segments.size()});
    out.segments.push_back(std::move(current));
    current = Circuit(body.num_qubits());
    gates = 0;
  };
  current.add_global_phase(body.global_phase());
  for (const Gate& g : body.ops()) {
    if (g.kind == GateKind::Barrier) continue;
    if (is_dynamic_op(g)) {
      flush();
      out.steps.push_back({false, out.ops.size()});
      out.ops.push_back(g);
      continue;
    }
    current.append(g);
    if (++gates == kMaxSegmentGates) flush();
  }
  flush();
  return out;
}

// ---------------------------------------------------------------------------------------------
// SegmentedCircuit

struct SegmentedCircuit::Backend {
  using State = StateVector;
  const SegmentedCircuit& sc;

  void segment(std::size_t index, StateVector& state) const {
    if (sc.compiled_[index]) {
      if (sc.options_.parallel.simd)
        sc.compiled_[index]->run(state.data());
      else
        sc.compiled_[index]->run_portable(state.data());
    } else if (sc.plans_[index]) {
      sc.plans_[index]->run(state, sc.options_.parallel);
    } else {
      Executor(sc.options_.parallel).run(sc.body_.segments[index], state);
    }
  }
  void apply(StateVector& state, const Gate& g) const { Executor(sc.options_.parallel).apply(state, g); }
  double probability_one(StateVector& state, Qubit q) const {
    return qlasim::probability_one(state, q, sc.options_.parallel);
  }
  std::pair<double, double> outcome_probabilities(StateVector& state, Qubit q) const {
    return qlasim::outcome_probabilities(state, q, sc.options_.parallel);
  }
  void collapse(StateVector& state, Qubit q, bool one, double kept, bool reset) const {
    if (reset) {
      collapse_to_zero(state, q, one, kept, sc.options_.parallel);
    } else {
      qlasim::collapse(state, q, one, kept, sc.options_.parallel);
    }
  }
};

SegmentedCircuit::SegmentedCircuit(const Circuit& body, int num_qubits, ExecutionOptions options)
    : num_qubits_(num_qubits), num_clbits_(body.num_clbits()), options_(std::move(options)) {
  if (num_qubits < body.num_qubits())
    throw InvalidArgument("SegmentedCircuit: num_qubits is " + std::to_string(num_qubits) + ", the circuit has " +
                          std::to_string(body.num_qubits()) + " qubits");
  // Plans need at least one qubit; a 0-qubit register runs gate by gate (only phases apply).
  if (num_qubits == 0) options_.fusion = false;
  body_ = cut_body(body);
  plans_.resize(body_.segments.size());
  compiled_.resize(body_.segments.size());
  // Small registers run their segments as CompiledCircuits, larger ones through Plan (the
  // measured crossover of simulator/compiled.hpp).
  const bool small = num_qubits_ >= kCompiledFromQubits && num_qubits_ < kPlanFromQubits;
  if (options_.fusion)
    for (std::size_t i = 0; i < body_.segments.size(); ++i) {
      if (small && body_.segments[i].num_qubits() == num_qubits_)
        compiled_[i].emplace(body_.segments[i]);
      else
        plans_[i].emplace(body_.segments[i], num_qubits_, options_.plan);
    }
}

std::size_t SegmentedCircuit::num_compiled_segments() const noexcept {
  std::size_t k = 0;
  for (const auto& c : compiled_) k += c ? 1 : 0;
  return k;
}

void SegmentedCircuit::run_shot(StateVector& state, Rng& rng, std::vector<std::uint8_t>& clbits, ExecutionStats* stats,
                                const CancelCheck& cancel) const {
  if (state.num_qubits() != num_qubits_)
    throw InvalidArgument("SegmentedCircuit::run_shot: the circuit is for " + std::to_string(num_qubits_) +
                          " qubits, the state has " + std::to_string(state.num_qubits()));
  ExecutionStats local;
  const Backend backend{*this};
  Brancher<Backend>(body_, backend, num_clbits_, options_.branch).run_shot(state, rng, clbits, stats ? *stats : local,
                                                                           cancel);
}

void SegmentedCircuit::run_shots(StateVector start, std::uint64_t shots, Rng& rng, const Leaf& leaf,
                                 ExecutionStats& stats, const CancelCheck& cancel) const {
  if (start.num_qubits() != num_qubits_)
    throw InvalidArgument("SegmentedCircuit::run_shots: the circuit is for " + std::to_string(num_qubits_) +
                          " qubits, the state has " + std::to_string(start.num_qubits()));
  const std::uint64_t budget =
      options_.branch_memory_bytes != 0 ? options_.branch_memory_bytes : default_branch_memory();
  const std::uint64_t per_state = std::max<std::uint64_t>(StateVector::bytes_needed(num_qubits_), 1);
  const Backend backend{*this};
  const Brancher<Backend>::Leaf on_leaf = [&leaf](StateVector& s, const std::vector<std::uint8_t>& clbits,
                                                  std::uint64_t k) { leaf(s, clbits, k); };
  Brancher<Backend>(body_, backend, num_clbits_, options_.branch)
      .run_shots(std::move(start), shots, rng, on_leaf, stats, budget / per_state, cancel);
}

void name_branching_method(ExecutionStats& stats, bool branch, std::uint64_t shots) {
  stats.method = branch ? "branching" : "shot by shot";
  if (branch && stats.shot_by_shot == shots && shots > 1) stats.method = "shot by shot";
}

// ---------------------------------------------------------------------------------------------
// run_circuit

RunSplit split_run(const Circuit& c, bool defer, bool elide_swaps) {
  RunSplit out;
  // Elision first: a measure before a SWAP of its qubit with one that is used later becomes
  // deferrable once the SWAP is gone.
  Circuit prepared = elide_swaps ? elide_swaps_from_zero(c, &out.swaps_elided) : Circuit();
  if (defer) prepared = defer_measurements(elide_swaps ? prepared : c, &out.deferred);
  const Circuit& work = defer || elide_swaps ? prepared : c;
  const std::size_t tail_start = classical_tail_start(work);
  out.body = Circuit(work.num_qubits(), work.num_clbits());
  out.body.reserve(tail_start);
  for (std::size_t i = 0; i < work.size(); ++i) {
    const Gate& g = work.ops()[i];
    if (i < tail_start) {
      out.body.append(g);
      out.body_dynamic = out.body_dynamic || is_dynamic_op(g);
    } else if (g.kind == GateKind::Measure) {
      for (std::size_t k = 0; k < g.targets.size(); ++k) out.tail.push_back({false, g.targets[k], g.clbits[k]});
    } else if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) out.tail.push_back({true, q, 0});
    }
  }
  out.body.add_global_phase(work.global_phase());
  return out;
}

CircuitRun describe_run(const Circuit& c, std::uint64_t shots) {
  CircuitRun r;
  r.num_qubits = c.num_qubits();
  r.num_clbits = c.num_clbits();
  r.dynamic = is_dynamic(c);
  r.shots = (r.dynamic && shots == 0) ? kDefaultDynamicShots : shots;
  for (const Gate& g : c.ops()) r.measures = r.measures || g.kind == GateKind::Measure;
  for (std::size_t i = final_measure_start(c); i < c.size(); ++i)
    r.has_final_measures = r.has_final_measures || c.ops()[i].kind == GateKind::Measure;
  return r;
}

void count_outcome(CircuitRun& r, std::uint64_t idx, const std::vector<TailOp>& tail,
                   const std::vector<std::uint8_t>& clbits) {
  thread_local std::vector<std::uint8_t> bits;  // once per shot: reuse the buffer, no allocation
  bits.assign(clbits.begin(), clbits.end());
  for (const TailOp& t : tail) {
    if (t.reset) {
      idx &= ~(std::uint64_t{1} << t.qubit);
    } else {
      bits[static_cast<std::size_t>(t.clbit)] = (idx >> t.qubit) & 1U;
    }
  }
  add_count(r.counts, r.measures ? clbit_string(bits) : bitstring(idx, r.num_qubits), r.shots);
}

CircuitRun run_circuit(const Circuit& c, std::uint64_t shots, Rng& rng, const CancelCheck& cancel) {
  return run_circuit(c, shots, rng, cancel, ExecutionOptions{});
}

CircuitRun run_circuit(const Circuit& c, std::uint64_t shots, Rng& rng, const CancelCheck& cancel,
                       const ExecutionOptions& options) {
  CircuitRun r = describe_run(c, shots);
  r.execution.fusion = options.fusion;
  const RunSplit split = split_run(c, options.defer_measurements, options.elide_swaps);
  r.execution.deferred = split.deferred;
  r.execution.swaps_elided = split.swaps_elided;

  const int n = c.num_qubits();
  StateVector st(n, options.parallel);  // first: a register too big is refused before any planning
  const SegmentedCircuit sc(split.body, n, options);
  r.execution.segments = sc.num_segments();
  auto leaf = [&](const StateVector& state, const std::vector<std::uint8_t>& clbits, std::uint64_t k) {
    for (std::uint64_t idx : sample(state, k, rng)) count_outcome(r, idx, split.tail, clbits);
  };

  if (!split.body_dynamic) {
    r.execution.method = "single pass";
    std::vector<std::uint8_t> clbits;
    sc.run_shot(st, rng, clbits, &r.execution, cancel);  // unitary: draws nothing
    r.execution.max_live_states = 1;
    if (r.shots > 0) leaf(st, clbits, r.shots);
    if (!r.dynamic) r.state.emplace(std::move(st));
    return r;
  }
  sc.run_shots(std::move(st), r.shots, rng, leaf, r.execution, cancel);
  name_branching_method(r.execution, options.branch, r.shots);
  return r;
}

}  // namespace qlasim
