// Where a thread team pays for itself (issue 11): each kernel kind of simulator/thresholds.hpp
// timed on 2^n amplitudes, one call per iteration, serially and with a forced team of 2 threads.
// tools/bench/threshold runs it under the wait policy qlasim uses (OMP_WAIT_POLICY=passive) and
// prints the break-even size of every kind (tools/bench/threshold.py); kWorkThresholds is set from
// them.
//
// Names: "<kernel>/n:<qubits>/threads:<1|2>". Wall-clock time (threads).
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "simulator/kernels.hpp"
#include "circuit/circuit.hpp"
#include "circuit/families.hpp"
#include "circuit/gate.hpp"
#include "simulator/measure.hpp"
#include "simulator/plan.hpp"
#include "simulator/state_vector.hpp"
#include "simulator/sweep_probe.hpp"

using namespace qlasim;

namespace {

constexpr int kMinQubits = 10, kMaxQubits = 24;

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

// The in-place sweep the speed figures divide by (simulator/sweep_probe.hpp).
void probe(benchmark::State& st, int n, int threads) {
  StateVector s(n, Parallel::serial());
  fill(s);
  for (auto _ : st) {
    sweep_in_place(s, threads);
    benchmark::ClobberMemory();
  }
}

// A brickwork layer pair (rx on every qubit, cz on even then odd neighbours) as one Plan: on more
// than 15 qubits every pass is a loop over 2^15-amplitude tiles (Work::Tiles).
Circuit brickwork(int n) { return families::brickwork(n, 2); }

void tiles(benchmark::State& st, int n, int threads) {
  StateVector s(n, Parallel::serial());
  fill(s);
  const Plan plan(brickwork(n), n);
  const Parallel p = policy(threads);
  for (auto _ : st) {
    plan.run(s, p);
    benchmark::ClobberMemory();
  }
  st.counters["passes"] = static_cast<double>(plan.num_passes());
}

const Amp kDense3[64] = {};  // an all-zero 8x8 block: the dense kernel's full arithmetic, no special case

void register_all() {
  for (int n : {20, 22, 24, 26})
    for (int t : {1, 2})
      benchmark::RegisterBenchmark(("probe/n:" + std::to_string(n) + "/threads:" + std::to_string(t)).c_str(),
                                   [=](benchmark::State& st) { probe(st, n, t); })
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  // Names "<kind>[ variant]/n:../threads:..": <kind> is the thresholds.hpp name the row chooses.
  for (int n = kMinQubits; n <= kMaxQubits; ++n) {
    for (int t : {1, 2}) {
      auto add = [&](const std::string& kernel, auto fn) {
        benchmark::RegisterBenchmark((kernel + "/n:" + std::to_string(n) + "/threads:" + std::to_string(t)).c_str(),
                                     [=](benchmark::State& st) { run(st, n, t, fn); })
            ->UseRealTime()
            ->Unit(benchmark::kMicrosecond);
      };
      add("one-qubit low", [](StateVector& s, const Parallel& p) { kernels::apply_1q(s.data(), s.num_qubits(), 0, kH, {}, p); });
      add("one-qubit high", [](StateVector& s, const Parallel& p) {
        kernels::apply_1q(s.data(), s.num_qubits(), s.num_qubits() - 1, kH, {}, p);
      });
      add("controlled cx", [](StateVector& s, const Parallel& p) {
        kernels::apply_x(s.data(), s.num_qubits(), 2, kernels::ControlSet{2, 2}, p);
      });
      add("diagonal", [](StateVector& s, const Parallel& p) {
        kernels::apply_diagonal(s.data(), s.num_qubits(), 1, Amp(0.6, 0.8), Amp(0.6, -0.8), {}, p);
      });
      add("swap", [](StateVector& s, const Parallel& p) {
        kernels::apply_swap(s.data(), s.num_qubits(), 1, s.num_qubits() - 1, {}, p);
      });
      add("dense 3q", [](StateVector& s, const Parallel& p) {
        const int targets[3] = {0, 3, s.num_qubits() - 1};
        kernels::apply_dense(s.data(), s.num_qubits(), targets, kDense3, {}, p);
      });
      add("reduction", [](StateVector& s, const Parallel& p) {
        benchmark::DoNotOptimize(outcome_probabilities(s, 3, p));
      });
      add("elementwise", [](StateVector& s, const Parallel& p) {
        // A collapse that keeps |0> of qubit 3 with factor 1: every amplitude rewritten, norm kept
        // up to the zeroed half (the kernel's time does not depend on the values).
        collapse(s, 3, false, 1.0, p);
      });
      if (n >= 16)
        benchmark::RegisterBenchmark(("tiles/n:" + std::to_string(n) + "/threads:" + std::to_string(t)).c_str(),
                                     [=](benchmark::State& st) { tiles(st, n, t); })
            ->UseRealTime()
            ->Unit(benchmark::kMicrosecond);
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
