#pragma once
// The yardstick of the speed figures (docs/performance.md): an in-place sweep of a state vector,
// every double read, multiplied by 1.0 and written back, so the state is unchanged. It moves the
// bytes a one-pass kernel must move and does no other work; a circuit's time divided by it is its
// cost in "sweeps". tools/bench/bench_threads times it on its own vector; `qlasim run` times it on
// the run's final state when QLASIM_SWEEP_PROBE is set (tools/bench/cli), so that figure and
// yardstick come from the same vector in the same process.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include "simulator/state_vector.hpp"

namespace qlasim {

// One sweep of `state` with `threads` OpenMP threads (static schedule, as the kernels).
inline void sweep_in_place(StateVector& state, int threads) {
  double* d = reinterpret_cast<double*>(state.data());
  const auto len = static_cast<std::int64_t>(2 * state.size());
  volatile double one_v = 1.0;
  const double one = one_v;  // not a constant the compiler could fold away
#pragma omp parallel for simd schedule(static) num_threads(threads)
  for (std::int64_t i = 0; i < len; ++i) d[i] *= one;
}

// The median wall time of `reps` sweeps, in seconds, after one warm-up sweep.
inline double median_sweep_seconds(StateVector& state, int threads, int reps = 9) {
  sweep_in_place(state, threads);
  std::vector<double> t;
  for (int r = 0; r < std::max(reps, 1); ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    sweep_in_place(state, threads);
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

}  // namespace qlasim
