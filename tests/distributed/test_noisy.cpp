// Noisy trajectories on the split state (simulator/distributed/noisy_run.hpp) against the
// single-process engine (noise::run_noisy, which tests/noise checks against the density matrix),
// under mpirun with 1, 2 and 4 ranks: a channel's reduced density matrix and a Kraus operator on
// global qubits (tolerance 1e-12, and no exchange where none is needed), then random noisy circuits
// of 6 to 10 qubits (depolarizing on 1 and 2 qubits, amplitude damping, a Kraus channel whose norms
// read coherences, readout errors, mid-circuit measure, reset and if): the same counts and the same
// generator state afterwards for the same seed, trajectory-averaged probabilities within 1e-12.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "distributed/helpers.hpp"
#include "reference/dense_reference.hpp"
#include "simulator/distributed/comm.hpp"
#include "simulator/distributed/noisy_run.hpp"
#include "simulator/executor.hpp"
#include "simulator/noise/trajectory.hpp"

namespace qlasim::distributed {
namespace {

constexpr double kTol = 1e-12;

int global_qubits() { return std::countr_zero(static_cast<unsigned>(comm().size())); }

// |+><+| and |-><-| (on 2 qubits: the four products): Kraus operators whose norms read the
// coherences of every qubit they act on.
std::vector<Eigen::MatrixXcd> x_projectors(int k) {
  Eigen::MatrixXcd plus(2, 2), minus(2, 2);
  plus << 0.5, 0.5, 0.5, 0.5;
  minus << 0.5, -0.5, -0.5, 0.5;
  if (k == 1) return {plus, minus};
  std::vector<Eigen::MatrixXcd> out;
  for (const Eigen::MatrixXcd* a : {&plus, &minus})
    for (const Eigen::MatrixXcd* b : {&plus, &minus}) {
      Eigen::MatrixXcd ab(4, 4);  // a on local qubit 1, b on local qubit 0
      for (Eigen::Index i = 0; i < 4; ++i)
        for (Eigen::Index j = 0; j < 4; ++j) ab(i, j) = (*a)(i >> 1, j >> 1) * (*b)(i & 1, j & 1);
      out.push_back(ab);
    }
  return out;
}

noise::NoiseModel model() {
  noise::NoiseModel m;
  m.add(noise::QuantumError{{"h", "sx", "ry", "x"}, {}, noise::depolarizing(0.04), "depolarizing"});
  m.add(noise::QuantumError{{"cx"}, {}, noise::depolarizing(0.06, 2), "depolarizing 2"});
  m.add(noise::QuantumError{{"*"}, {}, noise::amplitude_damping(0.05), "damping"});
  m.add(noise::QuantumError{{"rz"}, {}, noise::Channel::kraus("x basis", x_projectors(1)), "x basis"});
  m.add(noise::QuantumError{{"cz"}, {}, noise::Channel::kraus("x basis 2", x_projectors(2)), "x basis 2"});
  m.add(noise::ReadoutAttachment{{}, noise::ReadoutError::from(0.93, 0.07, 0.12, 0.88), "readout"});
  return m;
}

// Layers of 1-qubit gates, cx and cz on random pairs, an rz on the top qubit (global at first);
// with `dynamic` a mid-circuit measure of the top qubit, an if on it and a reset, and final
// measurements of every qubit.
Circuit noisy_circuit(int n, bool dynamic, ref::RefRng& rng) {
  Circuit c(n, dynamic ? n : 0);
  auto layers = [&](int count) {
    for (int layer = 0; layer < count; ++layer) {
      for (Qubit q = 0; q < n; ++q) {
        switch (ref::random_int(rng, 0, 3)) {
          case 0: c.append(gates::h(q)); break;
          case 1: c.append(gates::sx(q)); break;
          case 2: c.append(gates::ry(ref::random_angle(rng), q)); break;
          default: c.append(gates::x(q)); break;
        }
      }
      const Qubit a = ref::random_int(rng, 0, n - 1);
      const Qubit b = (a + ref::random_int(rng, 1, n - 1)) % n;
      c.append(gates::cx(a, b));
      c.append(gates::cz(b, (b + 1) % n));
      c.append(gates::rz(ref::random_angle(rng), n - 1));
    }
  };
  layers(3);
  if (dynamic) {
    c.append(gates::measure(n - 1, 0));
    Gate x = gates::x(0);
    x.condition = Condition{0, 1, 1};
    c.append(x);
    c.append(gates::reset(n - 2));
  }
  layers(2);
  if (dynamic)
    for (Qubit q = 0; q < n; ++q) c.append(gates::measure(q, q));
  return c;
}

// A channel's reduced density matrix and a Kraus operator on qubits that sit on global positions:
// the entries the norms read, and the state after the operator, equal the single-process ones; a
// reduction without coherences and a block-diagonal operator need no exchange.
TEST(DistributedNoise, ReducedDensityAndKrausOnGlobalQubits) {
  const int n = 7;
  ref::RefRng rng(41);
  const ref::Vec v = ref::random_state(n, rng);
  const std::vector<std::vector<Qubit>> placements = {{n - 1}, {n - 1, 0}, {2, n - 2}, {n - 2, n - 1}};
  for (const std::vector<Qubit>& qs : placements) {
    for (bool diagonal : {true, false}) {
      StateVector ref(n);
      ref.assign({v.data(), static_cast<std::size_t>(v.size())});
      DistributedState st(comm(), n);
      st.assign(ref.amplitudes());
      const Executor exec(Parallel::serial());
      noise::StateVectorTrajectory whole(ref, exec);
      DistributedTrajectory split(st, {});
      const int k = static_cast<int>(qs.size());
      const unsigned all = (1U << k) - 1;
      // Without coherences: the entries between indices that agree on the global qubits.
      const Eigen::MatrixXcd want = whole.reduced_density(qs, all, {});
      const Eigen::MatrixXcd blocks = split.reduced_density(qs, 0, {});
      unsigned global = 0;
      for (int t = 0; t < k; ++t)
        if (st.layout()[static_cast<std::size_t>(qs[static_cast<std::size_t>(t)])] >= st.num_local()) global |= 1U << t;
      for (Eigen::Index j = 0; j < want.rows(); ++j)
        for (Eigen::Index l = 0; l < want.cols(); ++l)
          if (((static_cast<unsigned>(j ^ l)) & global) == 0) {
            EXPECT_LT(std::abs(blocks(j, l) - want(j, l)), kTol);
          }
      EXPECT_EQ(st.stats().exchanges, 0u);
      EXPECT_LT((split.reduced_density(qs, all, {}) - want).cwiseAbs().maxCoeff(), kTol);
      // A Kraus-like operator (not unitary): diagonal, or dense.
      Eigen::MatrixXcd m = ref::random_unitary(k, rng) * 0.7;
      if (diagonal) m = Eigen::MatrixXcd(m.diagonal().asDiagonal());
      DistributedState fresh(comm(), n);
      fresh.assign(ref.amplitudes());
      split.apply_matrix(qs, m, {});
      whole.apply_matrix(qs, m, {});
      EXPECT_LT(max_error(st, ref), kTol) << "diagonal " << diagonal;
      DistributedTrajectory unmoved(fresh, {});
      unmoved.apply_matrix(qs, m, {});
      if (diagonal) {
        EXPECT_EQ(fresh.stats().exchanges, 0u);
      }
      EXPECT_LT(max_error(fresh, ref), kTol);
    }
  }
}

void expect_same_run(const Circuit& c, std::uint64_t shots, bool probabilities, std::uint64_t seed) {
  const noise::NoiseModel m = model();
  Rng one(seed), split(seed);
  const noise::NoisyRunResult want =
      noise::run_noisy(c, m, noise::Method::StateVector, shots, probabilities, one, 30, Parallel::serial());
  const DistributedNoisyRun got =
      run_noisy_distributed(comm(), c, m, noise::Method::StateVector, shots, probabilities, split, 30);
  EXPECT_EQ(got.result.counts, want.counts);
  EXPECT_EQ(got.result.trajectories, want.trajectories);
  ASSERT_EQ(got.result.probabilities.size(), want.probabilities.size());
  for (std::size_t i = 0; i < want.probabilities.size(); ++i)
    EXPECT_NEAR(got.result.probabilities[i], want.probabilities[i], kTol) << "index " << i;
  EXPECT_EQ(split(), one()) << "the generators drew differently";
  // Really split: every qubit a rank count allows is global, and the top qubit's gates exchanged.
  EXPECT_EQ(got.global_qubits, global_qubits());
  if (comm().size() > 1) {
    EXPECT_GT(got.stats.exchanges, 0u);
  }
}

// Mid-circuit measure, reset and if, final measurements through the readout errors: the counts.
TEST(DistributedNoise, DynamicCountsEqualOneProcess) {
  ref::RefRng rng(43);
  for (int n : {6, 8, 10}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    expect_same_run(noisy_circuit(n, true, rng), 40, false, 100 + static_cast<std::uint64_t>(n));
  }
}

// No measurements: the trajectory-averaged probabilities, and counts sampled from the final state
// and read through the readout errors.
TEST(DistributedNoise, ProbabilitiesAndSampledCountsEqualOneProcess) {
  ref::RefRng rng(47);
  for (int n : {6, 9}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const Circuit c = noisy_circuit(n, false, rng);
    expect_same_run(c, 0, true, 200 + static_cast<std::uint64_t>(n));
    expect_same_run(c, 40, false, 300 + static_cast<std::uint64_t>(n));
  }
}

}  // namespace
}  // namespace qlasim::distributed
