// Numerical health: how far a register drifts off the unit sphere over a million Grover
// iterations, without any renormalisation, on the two paths that run register circuits:
// the general executor (StateVector + Executor::run) and the learner's register fast path
// (CompiledCircuit, unfused and fused). The iteration circuit is qla::iterations(spec, 1).
//
// Bound. The drift is systematic, not a random walk: the H matrix entry 1/sqrt(2) rounds to the
// double h = 0.70710678118654746, and 2h^2 = 1 - 1.77e-16, so every H layer scales the norm by
// (1 - 0.89e-16) however the kernel rounds its sums. An iteration has 2n H gates (the diffusion's
// two H^n layers; X, CZ, CCZ are exact), so after L iterations the norm is off by about
// L * 2n * 0.89e-16: 3.5e-10 for n = 2, 5.3e-10 for n = 3 at L = 1e6. Measured (docs/hardening.md):
// 3.0e-10 and 4.1e-10 on the register fast path, 2.2e-13 and 4.1e-10 on the executor. The bound
// asserted is twice that model, linear in L. It is still 1e5 times below what a learner can
// notice (it samples probabilities, resolving ~1e-4 at best), so qlasim does not renormalise
// registers. The test also checks the state itself: the marked action's probability must follow
// the closed form sin^2((2k+1) theta), sin theta = 1/sqrt(2^n), to twice the norm bound.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "qla/compiler.hpp"
#include "simulator/compiled.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"

namespace {

using qlasim::Amp;

constexpr std::uint64_t kIterations = 1'000'000;
constexpr std::uint64_t kSampleEvery = 1000;
// |2h^2 - 1| / 2 for h = double(1/sqrt(2)): the norm lost per H layer.
constexpr double kPerHadamardLayer = 0.89e-16;
double norm_bound(int n) { return 2.0 * static_cast<double>(kIterations) * 2.0 * n * kPerHadamardLayer; }

// P(marked action) after k iterations from the uniform state of n qubits, in long double with the
// angle reduced modulo pi (sin^2 has period pi) before the sine.
double exact_marked_probability(int n, std::uint64_t k) {
  const long double theta = std::asin(1.0L / std::sqrt(static_cast<long double>(std::uint64_t{1} << n)));
  const long double pi = 3.141592653589793238462643383279502884L;
  const long double angle = std::fmod(static_cast<long double>(2 * k + 1) * theta, pi);
  const long double s = std::sin(angle);
  return static_cast<double>(s * s);
}

struct Drift {
  double max_norm_error = 0.0;
  double final_norm_error = 0.0;
  double max_probability_error = 0.0;
};

// Runs `step` (one iteration in place) kIterations times from the uniform state, sampling the norm
// error and the marked probability every kSampleEvery iterations.
template <class Step, class Amps>
Drift measure_drift(int n, std::uint64_t action, Step step, Amps amps) {
  Drift d;
  for (std::uint64_t k = 1; k <= kIterations; ++k) {
    step();
    if (k % kSampleEvery == 0 || k == 1) {
      const auto a = amps();
      const double e = qlasim::norm_error(a);
      d.max_norm_error = std::max(d.max_norm_error, e);
      const double p = std::norm(a[action]);
      d.max_probability_error = std::max(d.max_probability_error, std::abs(p - exact_marked_probability(n, k)));
    }
  }
  d.final_norm_error = qlasim::norm_error(amps());
  return d;
}

void report(const char* path, int n, const Drift& d) {
  std::printf("[ drift    ] %-22s n=%d  %llu iterations: max |norm-1| %.3e, final %.3e, max |P(a)-exact| %.3e\n", path, n,
              static_cast<unsigned long long>(kIterations), d.max_norm_error, d.final_norm_error, d.max_probability_error);
  ::testing::Test::RecordProperty(std::string(path) + "_n" + std::to_string(n) + "_max_norm_error",
                                  std::to_string(d.max_norm_error));
}

qlasim::qla::IterationSpec spec_for(int n) {
  qlasim::qla::IterationSpec spec;
  spec.num_qubits = n;
  spec.action = n == 2 ? 2 : 5;  // an action with both 0 and 1 bits, so the oracle has X gates
  return spec;
}

class NumericalHealth : public ::testing::TestWithParam<int> {};

TEST_P(NumericalHealth, ExecutorDriftStaysBelowBound) {
  const int n = GetParam();
  const auto spec = spec_for(n);
  const qlasim::Circuit iteration = qlasim::qla::iterations(spec, 1);
  const qlasim::Executor exec(qlasim::Parallel::serial());
  qlasim::StateVector state(n);
  exec.run(qlasim::qla::preparation(n), state);
  ASSERT_LT(qlasim::norm_error(state), 1e-15);
  const Drift d = measure_drift(
      n, spec.action, [&] { exec.run(iteration, state); }, [&] { return state.amplitudes(); });
  report("executor", n, d);
  EXPECT_LT(d.max_norm_error, norm_bound(n));
  EXPECT_LT(d.max_probability_error, 2.0 * norm_bound(n));
  EXPECT_NEAR(qlasim::norm_error(state), d.final_norm_error, 0.0);  // the StateVector form agrees
}

TEST_P(NumericalHealth, CompiledRegisterDriftStaysBelowBound) {
  const int n = GetParam();
  const auto spec = spec_for(n);
  for (const bool fuse : {false, true}) {
    SCOPED_TRACE(fuse ? "fused" : "unfused");
    const qlasim::CompiledCircuit prep(qlasim::qla::preparation(n), fuse);
    const qlasim::CompiledCircuit iteration(qlasim::qla::iterations(spec, 1), fuse);
    std::vector<Amp> amps(std::size_t{1} << n);
    qlasim::set_zero_state(amps.data(), n);
    prep.run(amps.data());
    const Drift d = measure_drift(
        n, spec.action, [&] { iteration.run(amps.data()); }, [&] { return std::span<const Amp>(amps); });
    report(fuse ? "compiled (fused)" : "compiled", n, d);
    EXPECT_LT(d.max_norm_error, norm_bound(n));
    EXPECT_LT(d.max_probability_error, 2.0 * norm_bound(n));
  }
}

INSTANTIATE_TEST_SUITE_P(Registers, NumericalHealth, ::testing::Values(2, 3),
                         [](const ::testing::TestParamInfo<int>& p) { return std::to_string(p.param) + "qubits"; });

TEST(NormError, HadamardRoundingModel) {
  // The constant the bound is built on: (1 - 2h^2) / 2 for the double h nearest 1/sqrt(2),
  // computed in long double (h*h rounds at 2^-64 relative, far below the 1e-18 tolerance).
  const long double h = 1.0 / std::sqrt(2.0);
  const double lost = static_cast<double>((1.0L - 2.0L * h * h) / 2.0L);
  EXPECT_GT(lost, 0.0);
  EXPECT_NEAR(lost, kPerHadamardLayer, 0.01e-16);
}

TEST(NormError, MeasuresDistanceFromTheUnitSphere) {
  qlasim::StateVector s(2);
  EXPECT_EQ(qlasim::norm_error(s), 0.0);
  const std::vector<Amp> scaled = {Amp(0.6, 0.0), Amp(0.0, 0.8 * 1.001), Amp(0.0), Amp(0.0)};
  // norm = sqrt(0.36 + 0.64 * 1.001^2) = 1.000640...; independent value from the formula by hand
  EXPECT_NEAR(qlasim::norm_error(scaled), std::sqrt(0.36 + 0.64 * 1.001 * 1.001) - 1.0, 1e-15);
  const std::vector<Amp> zero(4, Amp(0.0));
  EXPECT_EQ(qlasim::norm_error(zero), 1.0);
  s.assign(scaled);
  EXPECT_NEAR(qlasim::norm_error(s), qlasim::norm_error(scaled), 1e-16);
}

}  // namespace
