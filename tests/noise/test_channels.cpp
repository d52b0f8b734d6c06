// Channels against their defining formulas, the density matrix against U rho U^dagger, and every
// refused channel with its message.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "circuit/error.hpp"
#include "reference/dense_reference.hpp"
#include "simulator/noise/density_matrix.hpp"

namespace qlasim::noise {
namespace {

using Mat = Eigen::MatrixXcd;
constexpr double kTol = 1e-12;

// A random full-rank density matrix on n qubits: a mixture of 3 random pure states.
Mat random_density(int n, ref::RefRng& rng) {
  const Eigen::Index d = Eigen::Index{1} << n;
  Mat rho = Mat::Zero(d, d);
  double w[3] = {0.5, 0.3, 0.2};
  for (double x : w) {
    const ref::Vec v = ref::random_state(n, rng);
    rho += x * v * v.adjoint();
  }
  return rho;
}

void load(DensityMatrix& dm, const Mat& rho) {
  const std::uint64_t d = dm.dim();
  for (std::uint64_t c = 0; c < d; ++c)
    for (std::uint64_t r = 0; r < d; ++r)
      dm.vector()[r + (c << dm.num_qubits())] = rho(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
}

Mat unload(const DensityMatrix& dm) {
  const auto d = static_cast<Eigen::Index>(dm.dim());
  Mat rho(d, d);
  for (Eigen::Index c = 0; c < d; ++c)
    for (Eigen::Index r = 0; r < d; ++r) rho(r, c) = dm.at(static_cast<std::uint64_t>(r), static_cast<std::uint64_t>(c));
  return rho;
}

// (id (x) f)(rho) for a linear map f on the 2^k x 2^k blocks of `qubits` (local qubit 0 first):
// f is applied to every block rho[rest_r | a][rest_c | b].
using LocalMap = std::function<Mat(const Mat&)>;
Mat embed_map(const Mat& rho, int n, const std::vector<int>& qubits, const LocalMap& f) {
  const int k = static_cast<int>(qubits.size());
  const Eigen::Index d = Eigen::Index{1} << n, dk = Eigen::Index{1} << k;
  std::uint64_t mask = 0;
  for (int q : qubits) mask |= std::uint64_t{1} << q;
  auto place = [&](std::uint64_t rest, Eigen::Index local) {
    std::uint64_t i = rest;
    for (int t = 0; t < k; ++t)
      if ((local >> t) & 1) i |= std::uint64_t{1} << qubits[static_cast<std::size_t>(t)];
    return static_cast<Eigen::Index>(i);
  };
  Mat out = Mat::Zero(d, d);
  for (Eigen::Index rr = 0; rr < d; ++rr) {
    if (static_cast<std::uint64_t>(rr) & mask) continue;
    for (Eigen::Index cc = 0; cc < d; ++cc) {
      if (static_cast<std::uint64_t>(cc) & mask) continue;
      Mat block(dk, dk);
      for (Eigen::Index a = 0; a < dk; ++a)
        for (Eigen::Index b = 0; b < dk; ++b) block(a, b) = rho(place(static_cast<std::uint64_t>(rr), a), place(static_cast<std::uint64_t>(cc), b));
      const Mat fb = f(block);
      for (Eigen::Index a = 0; a < dk; ++a)
        for (Eigen::Index b = 0; b < dk; ++b) out(place(static_cast<std::uint64_t>(rr), a), place(static_cast<std::uint64_t>(cc), b)) = fb(a, b);
    }
  }
  return out;
}

Mat pm(char l) {
  if (l == 'X') return ref::pauli_x();
  if (l == 'Y') return ref::pauli_y();
  if (l == 'Z') return ref::pauli_z();
  return ref::identity(2);
}

struct Case {
  const char* name;
  Channel channel;
  LocalMap formula;
};

std::vector<Case> cases() {
  const double p = 0.137, g = 0.29, l = 0.41;
  const double t1 = 50.0, t2 = 70.0, t = 3.5;
  std::vector<Case> out;
  out.push_back({"depolarizing 1", depolarizing(p, 1), [p](const Mat& r) {
                   return Mat((1 - p) * r + p * r.trace() * ref::identity(2) / 2.0);
                 }});
  out.push_back({"depolarizing 2", depolarizing(p, 2), [p](const Mat& r) {
                   return Mat((1 - p) * r + p * r.trace() * ref::identity(4) / 4.0);
                 }});
  out.push_back({"amplitude damping", amplitude_damping(g), [g](const Mat& r) {
                   Mat o(2, 2);
                   o << r(0, 0) + g * r(1, 1), std::sqrt(1 - g) * r(0, 1), std::sqrt(1 - g) * r(1, 0), (1 - g) * r(1, 1);
                   return o;
                 }});
  out.push_back({"phase damping", phase_damping(l), [l](const Mat& r) {
                   Mat o(2, 2);
                   o << r(0, 0), std::sqrt(1 - l) * r(0, 1), std::sqrt(1 - l) * r(1, 0), r(1, 1);
                   return o;
                 }});
  out.push_back({"bit flip", bit_flip(p), [p](const Mat& r) { return Mat((1 - p) * r + p * pm('X') * r * pm('X')); }});
  out.push_back({"phase flip", phase_flip(p), [p](const Mat& r) { return Mat((1 - p) * r + p * pm('Z') * r * pm('Z')); }});
  out.push_back({"pauli", pauli({{"X", 0.1}, {"Y", 0.05}, {"Z", 0.2}}), [](const Mat& r) {
                   return Mat(0.65 * r + 0.1 * pm('X') * r * pm('X') + 0.05 * pm('Y') * r * pm('Y') +
                              0.2 * pm('Z') * r * pm('Z'));
                 }});
  out.push_back({"pauli 2", pauli({{"XZ", 0.1}, {"YI", 0.3}}), [](const Mat& r) {
                   // "XZ": X on local qubit 1, Z on local qubit 0; kron(A, B) puts A on the high qubit
                   const Mat xz = Eigen::kroneckerProduct(pm('X'), pm('Z')).eval();
                   const Mat yi = Eigen::kroneckerProduct(pm('Y'), pm('I')).eval();
                   return Mat(0.6 * r + 0.1 * xz * r * xz + 0.3 * yi * r * yi);
                 }});
  out.push_back({"thermal relaxation", thermal_relaxation(t1, t2, t), [=](const Mat& r) {
                   const double e1 = std::exp(-t / t1), e2 = std::exp(-t / t2);
                   Mat o(2, 2);
                   o << r(0, 0) + (1 - e1) * r(1, 1), e2 * r(0, 1), e2 * r(1, 0), e1 * r(1, 1);
                   return o;
                 }});
  return out;
}

TEST(Channels, EachMatchesItsFormulaOnRandomDensityMatrices) {
  ref::RefRng rng(1301);
  const int n = 3;
  for (const Case& c : cases()) {
    const int k = c.channel.num_qubits();
    for (const std::vector<int>& qubits : k == 1 ? std::vector<std::vector<int>>{{0}, {2}}
                                                 : std::vector<std::vector<int>>{{0, 2}, {2, 1}}) {
      const Mat rho = random_density(n, rng);
      const Mat expected = embed_map(rho, n, qubits, c.formula);
      // the Kraus form on the channel's own qubits
      if (qubits == std::vector<int>{0} || qubits == std::vector<int>{0, 2}) {
        const Mat local = random_density(k, rng);
        EXPECT_LT(ref::max_abs_diff(c.channel.apply(local), c.formula(local)), kTol) << c.name;
      }
      // the density-matrix engine (superoperator on the (q, q + n) pairs)
      DensityMatrix dm(n, Parallel::serial());
      load(dm, rho);
      dm.apply(c.channel, qubits);
      EXPECT_LT(ref::max_abs_diff(unload(dm), expected), kTol) << c.name << " on qubit " << qubits[0];
      EXPECT_NEAR(dm.trace(), 1.0, kTol) << c.name;
    }
  }
}

TEST(DensityMatrix, GatesAreURhoUdaggerForEveryKind) {
  ref::RefRng rng(1302);
  const int n = 4;
  for (int trial = 0; trial < 120; ++trial) {
    const Gate g = ref::random_gate(n, rng, 2, 2);
    const Mat rho = random_density(n, rng);
    const Mat u = ref::full_operator(g, n);
    DensityMatrix dm(n, trial % 2 ? Parallel::forced(2) : Parallel::serial());
    load(dm, rho);
    dm.apply(g);
    EXPECT_LT(ref::max_abs_diff(unload(dm), u * rho * u.adjoint()), kTol) << ref::describe(g);
  }
}

TEST(DensityMatrix, PurityResetAndPureStates) {
  DensityMatrix dm(2, Parallel::serial());
  dm.apply(gates::h(0));
  dm.apply(gates::cx(0, 1));
  EXPECT_NEAR(dm.purity(), 1.0, kTol);
  const std::vector<double> p = dm.probabilities();
  EXPECT_NEAR(p[0], 0.5, kTol);
  EXPECT_NEAR(p[3], 0.5, kTol);
  dm.reset(1);  // (|00><00| + |01><01|) / 2: qubit 0 is left maximally mixed
  EXPECT_NEAR(dm.purity(), 0.5, kTol);
  EXPECT_NEAR(dm.probabilities()[1], 0.5, kTol);
  EXPECT_NEAR(std::abs(dm.at(0, 1)), 0.0, kTol);
  EXPECT_THROW(DensityMatrix(DensityMatrix::kMaxQubits + 1), ResourceLimit);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Channels, BadOnesAreRefusedNamingTheChannelAndTheCondition) {
  const Mat half = Mat::Identity(2, 2) * 0.5;
  const std::vector<std::pair<std::function<void()>, std::string>> bad = {
      {[] { depolarizing(1.5); }, "channel 'depolarizing': p is 1.5, allowed [0, 1]"},
      {[] { depolarizing(0.1, 3); }, "channel 'depolarizing': num_qubits is 3, allowed 1 or 2"},
      {[] { amplitude_damping(-0.1); }, "channel 'amplitude_damping': gamma is -0.1, allowed [0, 1]"},
      {[] { phase_damping(2); }, "channel 'phase_damping': lambda is 2, allowed [0, 1]"},
      {[] { bit_flip(std::nan("")); }, "channel 'bit_flip': p is nan, allowed [0, 1]"},
      {[] { pauli({{"X", 0.7}, {"Z", 0.7}}); }, "channel 'pauli': the probabilities sum to 1.4, allowed at most 1"},
      {[] { pauli({{"XQ", 0.1}}); }, "channel 'pauli': Pauli string 'XQ' is not allowed"},
      {[] { thermal_relaxation(100, 250, 1); }, "channel 'thermal_relaxation': T2 (250) exceeds 2 T1 (200)"},
      {[] { thermal_relaxation(0, 1, 1); }, "channel 'thermal_relaxation': T1 is 0, allowed a finite value > 0"},
      {[] { thermal_relaxation(10, 10, -1); }, "channel 'thermal_relaxation': time is -1"},
      {[half] { Channel::kraus("mine", {half}); }, "channel 'mine': sum of K^dagger K differs from I by 0.75"},
      {[] { Channel::kraus("mine", {Mat::Identity(3, 3)}); }, "channel 'mine': operators are 3x3"},
      {[] { ReadoutError::from(0.9, 0.2, 0, 1); }, "channel 'readout_error': row 0 (qubit in |0>) sums to 1.1"},
      {[] { ReadoutError::from(1, 0, 1.5, -0.5); }, "channel 'readout_error': probability 1.5 is outside [0, 1]"},
  };
  for (const auto& [f, text] : bad) {
    const std::string m = message_of(f);
    EXPECT_NE(m.find(text), std::string::npos) << "got: " << m << "\nwanted: " << text;
  }
  // Just inside the tolerance is accepted.
  Mat k = Mat::Identity(2, 2) * std::sqrt(1.0 + 5e-11);
  EXPECT_NO_THROW(Channel::kraus("near", {k}));
}

}  // namespace
}  // namespace qlasim::noise
