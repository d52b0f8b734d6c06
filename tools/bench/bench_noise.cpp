// qlasim noise benchmarks (issue 13, Google Benchmark; run by tools/bench/noise, docs/noise.md).
//
// The two speed targets, each with its reference measured in the same run:
//  - register/...: one noisy 2-qubit register update (one native Grover iteration, a 1-qubit
//    depolarizing channel after every gate, exact density matrix) as the learner runs it (the
//    cached transfer matrix, "transfer") and gate by gate ("gates"), beside the noiseless
//    compiled update ("noiseless"). Target: transfer under 300 ns on one thread.
//  - trajectory/...: one trajectory of a 20-qubit circuit (layers of h, rz, cx) with a 1-qubit
//    depolarizing channel after every gate, against the same circuit with no channel, on one
//    thread. Target: noisy / noiseless <= 1.3 (the table prints the median ratio).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "qla/compiler.hpp"
#include "qla/noisy_registers.hpp"
#include "simulator/compiled.hpp"
#include "simulator/noise/trajectory.hpp"

using namespace qlasim;

namespace {

std::shared_ptr<const noise::NoiseModel> depolarizing_model(double p) {
  return std::make_shared<const noise::NoiseModel>(noise::read_noise_model(
      R"({"errors": [{"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": )" +
          std::to_string(p) + "}}]}",
      "bench"));
}

Circuit update_circuit(int n) {
  qla::IterationSpec spec;
  spec.num_qubits = n;
  spec.action = 1;
  return qla::iterations(spec, 1);
}

void register_transfer(benchmark::State& st, int n) {
  const auto model = depolarizing_model(1e-3);
  qla::NoisyRegisters regs(model, 169, n, qla::preparation(n));
  regs.add_update(0, update_circuit(n));
  int s = 0;
  for (auto _ : st) {
    regs.apply(s, 0);
    s = s + 1 == 169 ? 0 : s + 1;
    benchmark::ClobberMemory();
  }
  st.counters["purity"] = regs.purity(0);
}

void register_gates(benchmark::State& st, int n) {
  const auto model = depolarizing_model(1e-3);
  const noise::NoisyCircuit nc(update_circuit(n), *model);
  noise::DensityMatrix rho(n, Parallel::serial());
  for (auto _ : st) {
    nc.run_density(rho);
    benchmark::ClobberMemory();
  }
}

void register_noiseless(benchmark::State& st, int n) {
  const CompiledCircuit cc(update_circuit(n));
  AmplitudeBank bank(n, 169);
  std::size_t s = 0;
  for (auto _ : st) {
    cc.run(bank.data(s));
    s = s + 1 == 169 ? 0 : s + 1;
    benchmark::ClobberMemory();
  }
}

// Layers of h on every qubit, rz on every qubit, cx on neighbouring pairs: 2.5 n gates per layer.
Circuit layered(int n, int layers) {
  Circuit c(n);
  for (int l = 0; l < layers; ++l) {
    for (int q = 0; q < n; ++q) c.append(gates::h(q));
    for (int q = 0; q < n; ++q) c.append(gates::rz(0.1 * (q + 1), q));
    for (int q = l % 2; q + 1 < n; q += 2) c.append(gates::cx(q, q + 1));
  }
  return c;
}

void trajectory(benchmark::State& st, int n, double p) {
  const Circuit c = layered(n, 2);
  const auto model = p > 0 ? depolarizing_model(p) : std::make_shared<const noise::NoiseModel>();
  const noise::NoisyCircuit nc(c, *model);
  StateVector s(n, Parallel::serial());
  const Executor ex(Parallel::serial());
  Rng rng(1);
  std::vector<std::uint8_t> bits;
  for (auto _ : st) {
    s.set_basis_state(0);
    nc.run_trajectory(s, rng, bits, ex, 0, nc.circuit().size());
    benchmark::ClobberMemory();
  }
  st.counters["gates"] = static_cast<double>(c.size());
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const int reps = env_int("QLASIM_BENCH_REPS", 5);
  for (int n : {2, 3}) {
    const std::string sn = "/n:" + std::to_string(n) + "/threads:1";
    benchmark::RegisterBenchmark(("register/transfer" + sn).c_str(), register_transfer, n)->Repetitions(reps);
    benchmark::RegisterBenchmark(("register/gates" + sn).c_str(), register_gates, n)->Repetitions(reps);
    benchmark::RegisterBenchmark(("register/noiseless" + sn).c_str(), register_noiseless, n)->Repetitions(reps);
  }
  const int n = env_int("QLASIM_BENCH_TRAJECTORY_QUBITS", 20);
  for (double p : {0.0, 1e-3, 1e-1}) {
    const std::string fig = p == 0.0 ? "trajectory/noiseless" : (p < 0.01 ? "trajectory/depolarizing-1e-3" : "trajectory/depolarizing-1e-1");
    benchmark::RegisterBenchmark((fig + "/n:" + std::to_string(n) + "/threads:1").c_str(), trajectory, n, p)
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(reps);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
