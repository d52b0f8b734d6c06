#pragma once
// Moving states between the simulator and the dense reference, and the execution paths every
// kernel test runs under.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "reference/dense_reference.hpp"
#include "simulator/executor.hpp"
#include "simulator/parallel.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim::test_support {

// Every kernel comparison uses this absolute tolerance on each amplitude (states have norm 1, so
// this is about 10^4 ulps of the largest amplitude: rounding only, never a wrong entry).
inline constexpr double kTol = 1e-12;

// The largest register of the exhaustive placement sweeps (every ordered target tuple and every
// control set on 1..N qubits): 6, or 5 when QLASIM_TEST_QUICK=1. tools/sanitize sets it: under
// AddressSanitizer the sweeps run 5-10 times slower, and the 6-qubit registers are about nine
// tenths of their work; at 5 qubits every kernel branch (targets inside and above the vector
// width, controls on both sides of the target) is still reached. See docs/hardening.md.
inline int placement_max_qubits() {
  const char* quick = std::getenv("QLASIM_TEST_QUICK");
  return quick != nullptr && std::string(quick) == "1" ? 5 : 6;
}

struct Path {
  const char* name;
  Parallel parallel;
};

// The serial path and the threaded path with a forced 2-thread team (threshold 0), both with the
// vector kernels where the build has them (Parallel::simd, the default), plus the serial portable
// scalar kernels (simd = false) so both kernel implementations meet the reference.
inline std::vector<Path> both_paths() {
  Parallel scalar = Parallel::serial();
  scalar.simd = false;
  return {{"serial", Parallel::serial()}, {"forced(2)", Parallel::forced(2)}, {"serial scalar", scalar}};
}

inline ref::Vec to_vec(const StateVector& s) {
  ref::Vec v(static_cast<Eigen::Index>(s.size()));
  for (std::uint64_t i = 0; i < s.size(); ++i) v(static_cast<Eigen::Index>(i)) = s[i];
  return v;
}

inline void load(StateVector& s, const ref::Vec& v) {
  s.assign(std::span<const std::complex<double>>(v.data(), static_cast<std::size_t>(v.size())));
}

inline StateVector from_vec(const ref::Vec& v, int n) {
  StateVector s(n, Parallel::serial());
  load(s, v);
  return s;
}

inline Parallel with_simd(Parallel p, bool simd) {
  p.simd = simd;
  return p;
}

// Serial and forced 2-thread, each with the vector kernels and with the scalar path (the fast
// path tests: plans and compiled circuits under every kernel implementation and thread policy).
inline std::vector<Path> all_paths() {
  return {{"serial/simd", with_simd(Parallel::serial(), true)},
          {"serial/scalar", with_simd(Parallel::serial(), false)},
          {"forced2/simd", with_simd(Parallel::forced(2), true)},
          {"forced2/scalar", with_simd(Parallel::forced(2), false)}};
}

inline double max_diff(const StateVector& s, const ref::Vec& v) {
  double d = 0.0;
  for (std::uint64_t i = 0; i < s.size(); ++i) d = std::max(d, std::abs(s[i] - v(static_cast<Eigen::Index>(i))));
  return d;
}

inline double max_diff(const StateVector& a, const StateVector& b) {
  double d = 0.0;
  for (std::uint64_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

// The gate-by-gate result with the scalar kernels, serial, from the state v: the plain path the
// fast paths are compared to.
inline StateVector plain_run(const Circuit& c, const ref::Vec& v, int n) {
  StateVector s = from_vec(v, n);
  Executor(with_simd(Parallel::serial(), false)).run(c, s);
  return s;
}

}  // namespace qlasim::test_support
