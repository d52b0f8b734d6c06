#pragma once
// The one place OpenMP lives. Kernels call for_each_index / sum_over with a Parallel policy;
// below the threshold no thread team is started at all.
#include <cstdint>
#include <utility>

#include "simulator/thresholds.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace qlasim {

struct Parallel {
  // How large a loop must be for a thread team. kByWork (the default): each kernel decides from its
  // kind's measured threshold in state amplitudes (simulator/thresholds.hpp) through for_work.
  // Any other value is a fixed rule in loop indices: loops over fewer indices run serially on the
  // calling thread, and a team gets one thread per threshold / 2 indices at most (0 = always a
  // team, UINT64_MAX = never).
  static constexpr std::uint64_t kByWork = UINT64_MAX - 1;
  std::uint64_t threshold = kByWork;
  // Thread count for parallel loops; 0 = the OpenMP default (OMP_NUM_THREADS or all cores).
  int threads = 0;
  // Use the vector kernels (AVX-512) when the build has them; false forces the portable scalar
  // path (tests compare the two).
  bool simd = true;

  static Parallel serial() { return {UINT64_MAX, 1}; }
  // Always parallel (tests use this to exercise the threaded path on small states).
  static Parallel forced(int threads = 0) { return {0, threads}; }
  bool runs_parallel(std::uint64_t count) const noexcept { return count >= threshold && threads != 1; }
  // The policy a kernel of kind `w` on a state of 2^num_qubits amplitudes runs with. Under kByWork:
  // serial below the kind's threshold, else a forced team of one thread per half threshold of
  // amplitudes (at most `threads`, or OpenMP's count); a fixed threshold is returned unchanged.
  Parallel for_work(Work w, int num_qubits) const noexcept;
};

// Number of threads an OpenMP team would use under `p`.
int parallel_threads(const Parallel& p) noexcept;
// Whether this build has OpenMP.
bool have_openmp() noexcept;

// The OpenMP wait policy of this process as libgomp read it at start-up: "passive" (idle threads
// sleep), "active" (they spin) or "default" (libgomp's short spin, then sleep), with where it came
// from. qlasim's main sets OMP_WAIT_POLICY=passive when the user has not chosen (tools/qlasim.cpp).
struct WaitPolicy {
  const char* policy;
  const char* source;  // "set by qlasim", "environment" or "libgomp default"
};
WaitPolicy wait_policy() noexcept;

namespace detail {
int team_size(const Parallel& p) noexcept;
// Threads for a loop of `count` indices: at most one per threshold / 2 indices.
int team_size(const Parallel& p, std::uint64_t count) noexcept;
}

// body(i) for i in [0, count), statically scheduled across threads when count is large enough.
template <class Body>
inline void for_each_index(std::uint64_t count, const Parallel& p, Body&& body) {
  if (!p.runs_parallel(count)) {
    for (std::uint64_t i = 0; i < count; ++i) body(i);
    return;
  }
  const int threads = detail::team_size(p, count);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::uint64_t i = 0; i < count; ++i) body(i);
}

// body(begin, end) over contiguous chunks covering [0, count), one per thread (or one in all when
// serial), every chunk boundary a multiple of `align` (a power of two), so vector kernels never
// split a vector between threads.
template <class Body>
inline void for_each_chunk_aligned(std::uint64_t count, std::uint64_t align, const Parallel& p, Body&& body) {
  if (!p.runs_parallel(count) || count < 2 * align) {
    body(std::uint64_t{0}, count);
    return;
  }
  const int threads = detail::team_size(p, count);
#pragma omp parallel num_threads(threads)
  {
#ifdef _OPENMP
    const auto t = static_cast<std::uint64_t>(omp_get_thread_num());
    const auto nt = static_cast<std::uint64_t>(omp_get_num_threads());
#else
    const std::uint64_t t = 0, nt = 1;
#endif
    const std::uint64_t begin = t == 0 ? 0 : (count * t / nt) & ~(align - 1);
    const std::uint64_t end = t + 1 == nt ? count : (count * (t + 1) / nt) & ~(align - 1);
    if (begin < end) body(begin, end);
  }
}

// body(begin, end) over contiguous chunks covering [0, count), one chunk per thread (or one chunk
// in all when serial). For kernels that need per-thread scratch space.
template <class Body>
inline void for_each_chunk(std::uint64_t count, const Parallel& p, Body&& body) {
  for_each_chunk_aligned(count, 1, p, std::forward<Body>(body));
}

// Sum of term(i) over [0, count), with the same scheduling rule. Serial and parallel sums may differ
// in the last bits (different association), nothing more.
template <class Term>
inline double sum_over(std::uint64_t count, const Parallel& p, Term&& term) {
  double total = 0.0;
  if (!p.runs_parallel(count)) {
    for (std::uint64_t i = 0; i < count; ++i) total += term(i);
    return total;
  }
  const int threads = detail::team_size(p, count);
#pragma omp parallel for schedule(static) num_threads(threads) reduction(+ : total)
  for (std::uint64_t i = 0; i < count; ++i) total += term(i);
  return total;
}

// Two sums at once: term(i, a, b) adds to a and b. Same scheduling rule as sum_over.
template <class Term>
inline std::pair<double, double> sum2_over(std::uint64_t count, const Parallel& p, Term&& term) {
  double a = 0.0, b = 0.0;
  if (!p.runs_parallel(count)) {
    for (std::uint64_t i = 0; i < count; ++i) term(i, a, b);
    return {a, b};
  }
  const int threads = detail::team_size(p, count);
#pragma omp parallel for schedule(static) num_threads(threads) reduction(+ : a, b)
  for (std::uint64_t i = 0; i < count; ++i) term(i, a, b);
  return {a, b};
}

}  // namespace qlasim
