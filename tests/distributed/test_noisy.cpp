// Noisy trajectories on the split state (simulator/distributed/noisy_run.hpp) against the
// single-process engine (noise::run_noisy, which tests/noise checks against the density matrix),
// under mpirun with 1, 2 and 4 ranks: a channel's reduced density matrix (against its dense
// definition, with the coherences of any subset of its qubits) and a Kraus operator on global
// qubits (tolerance 1e-12, and no exchange where none is needed), then random noisy circuits
// of 6 to 10 qubits (depolarizing on 1 and 2 qubits, amplitude damping, a Kraus channel whose norms
// read coherences, readout errors, mid-circuit measure, reset and if): the same counts and the same
// generator state afterwards for the same seed, trajectory-averaged probabilities within 1e-12;
// and the placements those may miss (a qubit only ever a control, thermal relaxation and phase
// damping on it, a 2-qubit channel reading one qubit's coherences, 3 and 4 qubits on 4 ranks).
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

// Every a (x) b of two 1-qubit channels' operators: a on the channel's qubit 1, b on its qubit 0.
std::vector<Eigen::MatrixXcd> products(const std::vector<Eigen::MatrixXcd>& high, const std::vector<Eigen::MatrixXcd>& low) {
  std::vector<Eigen::MatrixXcd> out;
  for (const Eigen::MatrixXcd& a : high)
    for (const Eigen::MatrixXcd& b : low) {
      Eigen::MatrixXcd ab(4, 4);
      for (Eigen::Index i = 0; i < 4; ++i)
        for (Eigen::Index j = 0; j < 4; ++j) ab(i, j) = a(i >> 1, j >> 1) * b(i & 1, j & 1);
      out.push_back(ab);
    }
  return out;
}

// |+><+| and |-><-| (on 2 qubits: the four products): Kraus operators whose norms read the
// coherences of every qubit they act on.
std::vector<Eigen::MatrixXcd> x_projectors(int k) {
  Eigen::MatrixXcd plus(2, 2), minus(2, 2);
  plus << 0.5, 0.5, 0.5, 0.5;
  minus << 0.5, -0.5, -0.5, 0.5;
  if (k == 1) return {plus, minus};
  return products(x_projectors(1), x_projectors(1));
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

// The dense definition of noise::reduced_density: rho[j][l] = sum over the other qubits of
// v_i conj(v_i'), where i and i' read j and l on qubits[0], qubits[1], ... and agree elsewhere.
Eigen::MatrixXcd dense_reduced_density(const ref::Vec& v, const std::vector<Qubit>& qubits) {
  const Eigen::Index d = Eigen::Index{1} << qubits.size();
  auto with = [&](Eigen::Index i, Eigen::Index j) {  // i with its qubits' bits set to j
    for (std::size_t t = 0; t < qubits.size(); ++t)
      i = (i & ~(Eigen::Index{1} << qubits[t])) | (((j >> t) & 1) << qubits[t]);
    return i;
  };
  Eigen::MatrixXcd rho = Eigen::MatrixXcd::Zero(d, d);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (with(i, 0) == i)
      for (Eigen::Index j = 0; j < d; ++j)
        for (Eigen::Index l = 0; l < d; ++l) rho(j, l) += v(with(i, j)) * std::conj(v(with(i, l)));
  return rho;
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
      const Eigen::MatrixXcd want = dense_reduced_density(v, qs);
      EXPECT_LT((whole.reduced_density(qs, all, {}) - want).cwiseAbs().maxCoeff(), kTol);
      unsigned global = 0;
      for (int t = 0; t < k; ++t)
        if (st.layout()[static_cast<std::size_t>(qs[static_cast<std::size_t>(t)])] >= st.num_local()) global |= 1U << t;
      // With the coherences of the qubits in `mask` (made local first): exact between indices that
      // agree on the other global qubits. Without any, no exchange.
      for (unsigned mask = 0; mask <= all; ++mask) {
        const Eigen::MatrixXcd got = split.reduced_density(qs, mask, {});
        for (Eigen::Index j = 0; j < want.rows(); ++j)
          for (Eigen::Index l = 0; l < want.cols(); ++l)
            if ((static_cast<unsigned>(j ^ l) & global & ~mask) == 0) {
              EXPECT_LT(std::abs(got(j, l) - want(j, l)), kTol) << "mask " << mask;
            }
        if (mask == 0) {
          EXPECT_EQ(st.stats().exchanges, 0u);
        }
      }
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

void expect_same_run(const Circuit& c, std::uint64_t shots, bool probabilities, std::uint64_t seed,
                     const noise::NoiseModel& m = model()) {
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

// The placements the random circuits above may miss: the top qubit only ever a control (no gate
// makes it local) under thermal relaxation and phase damping, and a 2-qubit channel on cx whose
// norms read the coherences of its first qubit (the control) only: x basis on the control, amplitude
// damping on the target. On the smallest registers the ranks split (4 and 3 qubits on 4 ranks).
TEST(DistributedNoise, ControlOnlyQubitAndPartialCoherences) {
  const int ranks = comm().size();
  for (int n : {3, 4, 7}) {
    const bool two_qubit_kraus = n - global_qubits() >= 2;
    SCOPED_TRACE("n = " + std::to_string(n));
    noise::NoiseModel m;
    m.add(noise::QuantumError{{"*"}, {}, noise::thermal_relaxation(100, 80, 30), "thermal"});
    m.add(noise::QuantumError{{"rz"}, {}, noise::phase_damping(0.2), "phase damping"});
    if (two_qubit_kraus) {
      const noise::Channel damping = noise::amplitude_damping(0.3);
      m.add(noise::QuantumError{{"cx"}, {}, noise::Channel::kraus("x basis (x) damping",
                                                                 products(damping.operators(), x_projectors(1))),
                                "partial"});
    }
    m.add(noise::ReadoutAttachment{{}, noise::ReadoutError::from(0.9, 0.1, 0.2, 0.8), "readout"});
    Circuit c(n, n);
    const Qubit top = n - 1;
    for (int layer = 0; layer < 3; ++layer) {
      for (Qubit q = 0; q < top; ++q) c.append(layer % 2 ? gates::ry(0.3 + q, q) : gates::h(q));
      for (Qubit q = 0; q < top; ++q) c.append(gates::cx(top, q));
      c.append(gates::rz(0.7, top));
      c.append(gates::cz(top, layer % top));
    }
    c.append(gates::measure(0, 0));
    Gate x = gates::x(top);
    x.condition = Condition{0, 1, 1};
    c.append(x);
    for (Qubit q = 0; q < n; ++q) c.append(gates::measure(q, q));
    expect_same_run(c, 40, false, 500 + static_cast<std::uint64_t>(n + ranks), m);
  }
}

}  // namespace
}  // namespace qlasim::distributed
