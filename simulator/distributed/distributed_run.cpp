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

DistributedRun run_circuit_distributed(const Comm& comm, const Circuit& c, std::uint64_t shots, Rng& rng,
                                       const DistributedOptions& opt, bool gather_state, const CancelCheck& cancel) {
  const int n = c.num_qubits();
  const int max_targets = max_local_targets(c);
  DistributedRun out;
  out.global_qubits = global_qubits_for(n, comm.size(), max_targets);
  const FinalMeasureSplit s = split_final_measurements(c);
  CircuitRun& r = out.run;
  r.num_qubits = n;
  r.num_clbits = c.num_clbits();
  r.dynamic = s.dynamic;
  r.measures = s.measures;
  r.has_final_measures = !s.final_measures.empty();
  r.shots = (s.dynamic && shots == 0) ? kDefaultDynamicShots : shots;
  const bool root = comm.rank() == 0;
  if (!s.dynamic && gather_state && root && StateVector::bytes_available() > 0 &&
      StateVector::bytes_needed(n) > StateVector::bytes_available())
    throw ResourceLimit("run: gathering the " + std::to_string(n) + "-qubit state at rank 0 needs " +
                        std::to_string(StateVector::bytes_needed(n) >> 20) + " MiB, " +
                        std::to_string(StateVector::bytes_available() >> 20) + " MiB are available");

  if (!s.dynamic) {
    DistributedState st(comm, n, opt, max_targets);
    std::vector<std::uint8_t> unused;
    st.run(s.body, rng, unused, cancel);
    if (r.shots > 0) {
      const std::vector<std::uint64_t> draws = st.sample(r.shots, rng, 0);
      std::vector<std::uint8_t> bits(static_cast<std::size_t>(c.num_clbits()));
      for (std::uint64_t idx : draws) {
        if (!s.measures) {
          ++r.counts[bitstring(idx, n)];
          continue;
        }
        std::fill(bits.begin(), bits.end(), 0);
        for (const auto& [q, b] : s.final_measures) bits[static_cast<std::size_t>(b)] = (idx >> q) & 1U;
        ++r.counts[clbit_string(bits)];
      }
    }
    if (gather_state) {
      const std::vector<Amp> amps = st.gather(0);
      if (root) {
        r.state.emplace(n);
        r.state->assign(amps);
      }
    }
    out.stats = st.stats();
    return out;
  }
  // Mid-circuit measurement, reset or if: as run_circuit, once per shot from the state the unitary
  // prefix reaches.
  std::size_t first_dynamic = 0;
  while (first_dynamic < c.size() && !is_dynamic_op(c.ops()[first_dynamic])) ++first_dynamic;
  Circuit prefix(n), rest(n, c.num_clbits());
  for (std::size_t i = 0; i < c.size(); ++i) (i < first_dynamic ? prefix : rest).append(c.ops()[i]);
  rest.add_global_phase(c.global_phase());
  DistributedState start(comm, n, opt, max_targets);
  start.run(prefix);
  ExchangeStats total = start.stats();
  for (std::uint64_t shot = 0; shot < r.shots; ++shot) {
    if (cancel && cancel()) throw Cancelled("run: cancelled");
    DistributedState st = start;
    st.reset_stats();
    std::vector<std::uint8_t> bits;
    st.run(rest, rng, bits, cancel);
    std::string key;
    if (s.measures) {
      key = clbit_string(bits);
    } else {
      const std::vector<std::uint64_t> draw = st.sample(1, rng, 0);
      if (root) key = bitstring(draw.front(), n);
    }
    if (root) ++r.counts[key];
    total.exchanges += st.stats().exchanges;
    total.full_exchanges += st.stats().full_exchanges;
    total.bytes_sent += st.stats().bytes_sent;
    total.seconds += st.stats().seconds;
  }
  out.stats = total;
  return out;
}

}  // namespace qlasim::distributed
