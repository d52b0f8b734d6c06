// The C++ side of the Python per-call overhead benchmark (tools/bench/python-overhead): one
// run_circuit() of a 2-qubit Bell circuit, the call qlasim.simulate(bell) makes, with and without
// shots. docs/python.md has the figures.
#include <benchmark/benchmark.h>

#include "circuit/circuit.hpp"
#include "simulator/measure.hpp"
#include "simulator/run.hpp"

namespace {

qlasim::Circuit bell() {
  qlasim::Circuit c(2);
  c.append(qlasim::gates::h(0)).append(qlasim::gates::cx(0, 1));
  return c;
}

void BM_RunCircuitBell(benchmark::State& st) {
  const qlasim::Circuit c = bell();
  qlasim::Rng rng(1);
  for (auto _ : st) {
    qlasim::CircuitRun r = qlasim::run_circuit(c, 0, rng);
    benchmark::DoNotOptimize(r.state->data());
  }
}
BENCHMARK(BM_RunCircuitBell);

// With the probabilities read, as simulate(bell).probabilities does.
void BM_RunCircuitBellProbabilities(benchmark::State& st) {
  const qlasim::Circuit c = bell();
  qlasim::Rng rng(1);
  for (auto _ : st) {
    qlasim::CircuitRun r = qlasim::run_circuit(c, 0, rng);
    std::vector<double> p = qlasim::probabilities(*r.state);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_RunCircuitBellProbabilities);

}  // namespace

BENCHMARK_MAIN();
