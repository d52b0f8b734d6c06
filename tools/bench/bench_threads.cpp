// Where a thread team pays for itself (issue 11): each kernel kind timed on 2^n amplitudes, one
// call per iteration, serially and with a forced team of 2 threads. tools/bench/threshold runs it
// under the wait policy qlasim uses (OMP_WAIT_POLICY=passive) and prints the break-even sizes
// (tools/bench/threshold.py); Parallel::kDefaultThreshold is set from them.
//
// Names: "<kernel>/n:<qubits>/threads:<1|2>". Wall-clock time (threads).
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"
#include "simulator/state_vector.hpp"

using namespace qlasim;

namespace {

Parallel policy(int threads) { return threads == 1 ? Parallel::serial() : Parallel::forced(threads); }

void fill(StateVector& s) {
  const double a = std::pow(2.0, -s.num_qubits() / 2.0);
  for (std::uint64_t i = 0; i < s.size(); ++i) s[i] = Amp(a, 0.0);
}

template <class Kernel>
void run(benchmark::State& st, int n, int threads, Kernel kernel) {
  StateVector s(n, Parallel::serial());
  fill(s);
  const Parallel p = policy(threads);
  for (auto _ : st) {
    kernel(s, p);
    benchmark::ClobberMemory();
  }
  st.counters["amplitudes"] = static_cast<double>(s.size());
}

const Amp kH[4] = {Amp(M_SQRT1_2), Amp(M_SQRT1_2), Amp(M_SQRT1_2), Amp(-M_SQRT1_2)};

// The in-place sweep tools/bench/cli divides by: every double read, scaled by 1.0, written back.
void probe(benchmark::State& st, int n, int threads) {
  StateVector s(n, Parallel::serial());
  fill(s);
  double* d = reinterpret_cast<double*>(s.data());
  const std::int64_t len = static_cast<std::int64_t>(2 * s.size());
  for (auto _ : st) {
    double c = 1.0;
    benchmark::DoNotOptimize(c);
#pragma omp parallel for simd schedule(static) num_threads(threads)
    for (std::int64_t i = 0; i < len; ++i) d[i] *= c;
    benchmark::ClobberMemory();
  }
}

void register_all() {
  for (int n : {20, 22, 24, 26})
    for (int t : {1, 2})
      benchmark::RegisterBenchmark(("probe/n:" + std::to_string(n) + "/threads:" + std::to_string(t)).c_str(),
                                   [=](benchmark::State& st) { probe(st, n, t); })
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  for (int n = 8; n <= 22; ++n) {
    for (int t : {1, 2}) {
      auto add = [&](const std::string& kernel, auto fn) {
        benchmark::RegisterBenchmark((kernel + "/n:" + std::to_string(n) + "/threads:" + std::to_string(t)).c_str(),
                                     [=](benchmark::State& st) { run(st, n, t, fn); })
            ->UseRealTime()
            ->Unit(benchmark::kMicrosecond);
      };
      add("1q low", [](StateVector& s, const Parallel& p) { kernels::apply_1q(s.data(), s.num_qubits(), 0, kH, {}, p); });
      add("1q high", [](StateVector& s, const Parallel& p) {
        kernels::apply_1q(s.data(), s.num_qubits(), s.num_qubits() - 1, kH, {}, p);
      });
      add("diagonal", [](StateVector& s, const Parallel& p) {
        kernels::apply_diagonal(s.data(), s.num_qubits(), 1, Amp(0.6, 0.8), Amp(0.6, -0.8), {}, p);
      });
      add("cx", [](StateVector& s, const Parallel& p) {
        kernels::apply_x(s.data(), s.num_qubits(), 2, kernels::ControlSet{1, 1}, p);
      });
      add("probabilities", [](StateVector& s, const Parallel& p) {
        benchmark::DoNotOptimize(outcome_probabilities(s, 3, p));
      });
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
