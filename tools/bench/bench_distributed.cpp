// The distributed state vector's costs (docs/distributed.md), Google Benchmark under mpirun:
// every rank runs the same benchmarks with fixed iteration and repetition counts (the calls are
// collective), times are the slowest rank's (barrier before and after, manual time) and only rank 0
// reports. tools/bench/distributed runs it at 1 and 2 ranks and prints the tables.
//   Memcpy     memcpy of one rank's slice (the memory bandwidth of this run)
//   LocalSweep one gate (H) on a local qubit: one pass over the slice
//   Exchange   one global/local qubit swap, half the slice in chunks: through the memory the ranks
//              of a node share (1, the default) or by messages (0: MPI_Isend/MPI_Irecv, double-buffered)
//   Grover     one Grover iteration (oracle + diffusion) on all n qubits
//   QFT        the QFT of n qubits from |0..0>; look-ahead on (1) or off (0)
//   Random     200 random one- and two-qubit gates (fixed seed); look-ahead on (1) or off (0)
//   Single*    the same circuits in one process on a StateVector (planned and run by Plan, both
//              timed): the 1-rank baseline
//   Dynamic    a dynamic circuit (segments cut by conditions), one shot: its exchanges with the
//              look-ahead reading past each segment (1: run_circuit_distributed) or segment by
//              segment (0: each segment run on its own, as before), the return for sampling included
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/families.hpp"
#include "simulator/distributed/comm.hpp"
#include "simulator/distributed/distributed_run.hpp"
#include "simulator/distributed/distributed_state.hpp"
#include "simulator/executor.hpp"

namespace {

using namespace qlasim;
using qlasim::families::qft;
using namespace qlasim::distributed;
using Clock = std::chrono::steady_clock;

const Comm* g_comm = nullptr;


Circuit random_circuit(int n) {
  std::mt19937_64 rng(2024);
  Circuit c(n);
  std::uniform_int_distribution<int> q(0, n - 1);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const int a = q(rng);
    int b = q(rng);
    while (b == a) b = q(rng);
    switch (i % 5) {
      case 0: c.append(gates::h(a)); break;
      case 1: c.append(gates::cx(a, b)); break;
      case 2: c.append(gates::ry(angle(rng), a)); break;
      case 3: c.append(gates::cp(angle(rng), a, b)); break;
      default: c.append(gates::u(angle(rng), angle(rng), angle(rng), a)); break;
    }
  }
  return c;
}

// Qubit 0 measured first (certainly 0), then segments cut by a gate conditioned on that bit that
// never holds, four times: H on every qubit, H on qubit n - 2, H on every qubit, H on n - 3, H on
// the top half, H on n - 2 and n - 3.
Circuit dynamic_circuit(int n) {
  Circuit c(n, 1);
  c.append(gates::measure(0, 0));
  Gate never = gates::x(0);
  never.condition = Condition{0, 1, 1};
  const auto layer = [&](int from, int to) {
    for (int q = from; q < to; ++q) c.append(gates::h(q));
    c.append(never);
  };
  for (int round = 0; round < 4; ++round) {
    layer(0, n);
    layer(n - 2, n - 1);
    layer(0, n);
    layer(n - 3, n - 2);
    layer(n / 2, n);
    layer(n - 3, n - 1);
  }
  return c;
}

// Seconds of `body` on the slowest rank.
template <class F>
double timed(F&& body) {
  g_comm->barrier();
  const auto t0 = Clock::now();
  body();
  g_comm->barrier();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

int global_qubits() {
  int g = 0;
  while ((1 << (g + 1)) <= g_comm->size()) ++g;
  return g;
}

void set_common(benchmark::State& state, int n) {
  state.counters["ranks"] = g_comm->size();
  state.counters["slice_MiB"] = static_cast<double>(StateVector::bytes_needed(n - global_qubits()) >> 20);
}

void BM_Memcpy(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  StateVector a(n - global_qubits()), b(n - global_qubits());
  for (auto _ : state) {
    state.SetIterationTime(timed([&] { std::memcpy(static_cast<void*>(b.data()), a.data(), a.size() * sizeof(Amp)); }));
    benchmark::DoNotOptimize(b.data());
  }
  set_common(state, n);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(2 * a.size() * sizeof(Amp)));
}

void BM_LocalSweep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  DistributedState st(*g_comm, n);
  st.slice();
  for (auto _ : state) {
    state.SetIterationTime(timed([&] {
      st.apply(gates::h(0));
      st.slice();  // applies the pending gate: one pass
    }));
  }
  set_common(state, n);
}

void BM_Exchange(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  if (g_comm->size() < 2) {
    state.SkipWithError("one rank: no exchange");
    for (auto _ : state) {
    }
    return;
  }
  DistributedOptions opt;
  opt.shared_memory = state.range(1) != 0;  // through shared memory (1) or by messages (0)
  DistributedState st(*g_comm, n, opt);
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    // The logical qubit on the lowest global position: H on it needs one exchange.
    int q = 0;
    while (st.layout()[static_cast<std::size_t>(q)] != st.num_local()) ++q;
    const double before = st.stats().seconds;
    const std::uint64_t sent = st.stats().bytes_sent;
    timed([&] { st.apply(gates::h(q)); });
    st.slice();
    double secs[1] = {st.stats().seconds - before};
    std::vector<double> all = g_comm->allgather(secs[0]);
    double worst = 0;
    for (double s : all) worst = std::max(worst, s);
    state.SetIterationTime(worst);
    bytes += st.stats().bytes_sent - sent;
  }
  set_common(state, n);
  state.counters["MiB_sent_per_rank"] = static_cast<double>(bytes >> 20) / static_cast<double>(state.iterations());
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

void run_circuit_bench(benchmark::State& state, const Circuit& c) {
  const int n = c.num_qubits();
  DistributedOptions opt;
  opt.lookahead = state.range(1) != 0;
  std::uint64_t exchanges = 0;
  for (auto _ : state) {
    DistributedState st(*g_comm, n, opt);
    st.slice();
    state.SetIterationTime(timed([&] {
      st.run(c);
      exchanges = st.stats().exchanges;  // the circuit's own
      st.canonicalize();  // back to logical order, as a run's results are read: timed, not counted
      st.slice();
    }));
  }
  set_common(state, n);
  state.counters["exchanges"] = static_cast<double>(exchanges);
  state.counters["gates"] = static_cast<double>(c.size());
}

void BM_Grover(benchmark::State& state) { run_circuit_bench(state, families::grover(static_cast<int>(state.range(0)), 12345, 1, false)); }
void BM_QFT(benchmark::State& state) { run_circuit_bench(state, qft(static_cast<int>(state.range(0)))); }
void BM_Random(benchmark::State& state) { run_circuit_bench(state, random_circuit(static_cast<int>(state.range(0)))); }

void BM_Dynamic(benchmark::State& state) {
  const Circuit c = dynamic_circuit(static_cast<int>(state.range(0)));
  std::uint64_t exchanges = 0;
  for (auto _ : state) {
    state.SetIterationTime(timed([&] {
      if (state.range(1) != 0) {
        Rng rng(1);
        exchanges = run_circuit_distributed(*g_comm, c, 1, rng).stats.exchanges;
      } else {  // its measure is certain and its conditions fail: the segments are the whole run
        const BodySteps body = cut_body(split_run(c, true, true).body);
        DistributedState st(*g_comm, c.num_qubits());
        for (const BodySteps::Step& step : body.steps)
          if (step.segment) st.run(body.segments[step.index]);
        st.canonicalize();
        exchanges = st.stats().exchanges;
      }
    }));
  }
  set_common(state, c.num_qubits());
  state.counters["exchanges"] = static_cast<double>(exchanges);
}

void single_bench(benchmark::State& state, const Circuit& c) {
  if (g_comm->size() != 1) {
    state.SkipWithError("the single-process baseline runs with one rank");
    for (auto _ : state) {
    }
    return;
  }
  for (auto _ : state) {
    StateVector s(c.num_qubits());
    const auto t0 = Clock::now();
    const Plan plan(c, c.num_qubits());  // planned in the timed run, as DistributedState::run plans its gates
    plan.run(s);
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  set_common(state, c.num_qubits());
}

void BM_SingleGrover(benchmark::State& state) { single_bench(state, families::grover(static_cast<int>(state.range(0)), 12345, 1, false)); }
void BM_SingleQFT(benchmark::State& state) { single_bench(state, qft(static_cast<int>(state.range(0)))); }
void BM_SingleRandom(benchmark::State& state) { single_bench(state, random_circuit(static_cast<int>(state.range(0)))); }

std::vector<int> qubit_sizes() {
  std::vector<int> out;
  const char* env = std::getenv("QLASIM_BENCH_QUBITS");
  std::stringstream in(env ? env : "24,26");
  for (std::string part; std::getline(in, part, ',');) out.push_back(std::stoi(part));
  return out;
}

void register_all() {
  const int reps = std::getenv("QLASIM_BENCH_REPS") ? std::atoi(std::getenv("QLASIM_BENCH_REPS")) : 5;
  for (int n : qubit_sizes()) {
    auto fixed = [&](benchmark::internal::Benchmark* b, int iterations) {
      b->Iterations(iterations)->Repetitions(reps)->UseManualTime()->Unit(benchmark::kMillisecond)->ReportAggregatesOnly(true);
    };
    fixed(benchmark::RegisterBenchmark("Memcpy", BM_Memcpy)->Arg(n), 3);
    fixed(benchmark::RegisterBenchmark("LocalSweep", BM_LocalSweep)->Arg(n), 3);
    fixed(benchmark::RegisterBenchmark("Exchange", BM_Exchange)->Args({n, 1})->Args({n, 0}), 3);
    // Grover takes tens of ms: 5 iterations per repetition, for a steadier 1-rank ratio.
    fixed(benchmark::RegisterBenchmark("Grover", BM_Grover)->Args({n, 1}), 5);
    fixed(benchmark::RegisterBenchmark("QFT", BM_QFT)->Args({n, 1})->Args({n, 0}), 1);
    fixed(benchmark::RegisterBenchmark("Random", BM_Random)->Args({n, 1})->Args({n, 0}), 1);
    fixed(benchmark::RegisterBenchmark("Dynamic", BM_Dynamic)->Args({n, 1})->Args({n, 0}), 1);
    fixed(benchmark::RegisterBenchmark("SingleGrover", BM_SingleGrover)->Arg(n), 5);
    fixed(benchmark::RegisterBenchmark("SingleQFT", BM_SingleQFT)->Arg(n), 1);
    fixed(benchmark::RegisterBenchmark("SingleRandom", BM_SingleRandom)->Arg(n), 1);
  }
}

class Silent : public benchmark::BenchmarkReporter {
 public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>&) override {}
};

}  // namespace

int main(int argc, char** argv) {
  Comm comm(&argc, &argv);
  g_comm = &comm;
  // Ranks other than 0 drop the output flags (only rank 0 writes the JSON).
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i)
    if (comm.rank() == 0 || std::strncmp(argv[i], "--benchmark_out", 15) != 0) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  register_all();
  if (comm.rank() == 0) {
    benchmark::RunSpecifiedBenchmarks();
  } else {
    Silent silent;
    benchmark::RunSpecifiedBenchmarks(&silent);
  }
  benchmark::Shutdown();
  return 0;
}
