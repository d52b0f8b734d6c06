#include "simulator/run.hpp"

#include <algorithm>

#include "circuit/error.hpp"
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

bool is_dynamic_op(const Gate& g) { return g.kind == GateKind::Measure || g.kind == GateKind::Reset || g.condition; }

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

namespace {

// Counts of outcomes over `shots` runs. A circuit that never measures is sampled in the
// computational basis of its qubits (bitstrings q[n-1]..q[0]); otherwise the keys are the
// classical bits c[m-1]..c[0].
std::map<std::string, std::uint64_t> sample_counts(const Circuit& c, const FinalMeasureSplit& s,
                                                   const StateVector* state, std::uint64_t shots, Rng& rng,
                                                   const CancelCheck& cancel) {
  std::map<std::string, std::uint64_t> counts;
  if (!s.dynamic) {
    const std::vector<std::uint64_t> draws = sample(*state, shots, rng);
    std::vector<std::uint8_t> bits(static_cast<std::size_t>(c.num_clbits()));
    for (std::uint64_t idx : draws) {
      if (!s.measures) {
        ++counts[bitstring(idx, c.num_qubits())];
        continue;
      }
      std::fill(bits.begin(), bits.end(), 0);
      for (const auto& [q, b] : s.final_measures) bits[static_cast<std::size_t>(b)] = (idx >> q) & 1U;
      ++counts[clbit_string(bits)];
    }
    return counts;
  }
  // Mid-circuit measurement, reset or if: run the whole circuit once per shot, starting each shot
  // from the state reached by the unitary prefix.
  std::size_t first_dynamic = 0;
  while (first_dynamic < c.size()) {
    if (is_dynamic_op(c.ops()[first_dynamic])) break;
    ++first_dynamic;
  }
  Circuit prefix(c.num_qubits()), rest(c.num_qubits(), c.num_clbits());
  for (std::size_t i = 0; i < c.size(); ++i) (i < first_dynamic ? prefix : rest).append(c.ops()[i]);
  rest.add_global_phase(c.global_phase());
  const Executor ex({}, cancel);
  StateVector start(c.num_qubits());
  ex.run(prefix, start);
  for (std::uint64_t shot = 0; shot < shots; ++shot) {
    if (cancel && cancel()) throw Cancelled("run: cancelled");
    StateVector st = start;
    std::vector<std::uint8_t> bits;
    ex.run(rest, st, rng, bits);
    ++counts[s.measures ? clbit_string(bits) : bitstring(sample(st, 1, rng).front(), c.num_qubits())];
  }
  return counts;
}

}  // namespace

CircuitRun run_circuit(const Circuit& c, std::uint64_t shots, Rng& rng, const CancelCheck& cancel) {
  const FinalMeasureSplit s = split_final_measurements(c);
  CircuitRun r;
  r.num_qubits = c.num_qubits();
  r.num_clbits = c.num_clbits();
  r.dynamic = s.dynamic;
  r.measures = s.measures;
  r.has_final_measures = !s.final_measures.empty();
  r.shots = (s.dynamic && shots == 0) ? kDefaultDynamicShots : shots;
  if (!s.dynamic) {
    r.state.emplace(c.num_qubits());
    Executor({}, cancel).run(s.body, *r.state);
  }
  if (r.shots > 0) r.counts = sample_counts(c, s, r.state ? &*r.state : nullptr, r.shots, rng, cancel);
  return r;
}

}  // namespace qlasim
