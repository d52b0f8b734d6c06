// Reading states: probabilities, probability_one, norm, sampling (chi-square goodness of fit),
// measure-and-collapse statistics and post-measurement states, reset.
//
// Statistical tests use fixed seeds and state their tolerance: chi-square statistics are compared
// with the upper 0.1% critical value of the chi-square distribution for their degrees of freedom
// (df 7: 24.322, df 15: 37.697, df 31: 61.098), and binomial counts must lie within 4.5 standard
// deviations of their mean (two-sided probability about 7e-6).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include <malloc.h>

#include "circuit/error.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/classical.hpp"
#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"

using namespace qlasim;
using qlasim::test_support::both_paths;
using qlasim::test_support::from_vec;
using qlasim::test_support::kTol;
using qlasim::test_support::to_vec;

namespace {

double chi_square_critical_0001(std::size_t df) {
  switch (df) {
    case 7: return 24.322;
    case 15: return 37.697;
    case 31: return 61.098;
    default: throw std::logic_error("no critical value tabulated for this df");
  }
}

// Pearson's statistic of `samples[begin, end)` against probabilities p (bins with p = 0 must be
// empty; they add no degree of freedom).
struct ChiSquare {
  double statistic = 0.0;
  std::size_t df = 0;
  bool zero_bin_hit = false;
};

ChiSquare chi_square(const std::vector<std::uint64_t>& samples, std::size_t begin, std::size_t end,
                     const std::vector<double>& p) {
  std::vector<double> counts(p.size(), 0.0);
  for (std::size_t i = begin; i < end; ++i) counts.at(samples[i]) += 1.0;
  ChiSquare r;
  const auto shots = static_cast<double>(end - begin);
  std::size_t bins = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] == 0.0) {
      if (counts[i] > 0) r.zero_bin_hit = true;
      continue;
    }
    const double e = shots * p[i];
    r.statistic += (counts[i] - e) * (counts[i] - e) / e;
    ++bins;
  }
  r.df = bins - 1;
  return r;
}

std::vector<double> ref_probabilities(const ref::Vec& v) {
  std::vector<double> p(static_cast<std::size_t>(v.size()));
  const double total = v.squaredNorm();
  for (Eigen::Index i = 0; i < v.size(); ++i) p[static_cast<std::size_t>(i)] = std::norm(v(i)) / total;
  return p;
}

// Normalised projection of v onto `qubit` = outcome.
ref::Vec collapsed(const ref::Vec& v, int qubit, bool outcome) {
  ref::Vec w = v;
  for (Eigen::Index i = 0; i < w.size(); ++i)
    if ((((i >> qubit) & 1) != 0) != outcome) w(i) = 0.0;
  return w / w.norm();
}

bool within_binomial(std::size_t count, std::size_t trials, double p) {
  const double mean = static_cast<double>(trials) * p;
  const double sd = std::sqrt(static_cast<double>(trials) * p * (1 - p));
  return std::abs(static_cast<double>(count) - mean) <= 4.5 * sd;
}

}  // namespace

TEST(Measure, ProbabilitiesAreSquaredMagnitudes) {
  ref::RefRng rng(1);
  for (int n : {0, 1, 4, 7}) {
    const ref::Vec v = ref::random_state(n, rng);
    const StateVector s = from_vec(v, n);
    for (const auto& path : both_paths()) {
      const auto p = probabilities(s, path.parallel);
      ASSERT_EQ(p.size(), static_cast<std::size_t>(v.size()));
      double sum = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        EXPECT_NEAR(p[i], std::norm(v(static_cast<Eigen::Index>(i))), 1e-15);
        sum += p[i];
      }
      EXPECT_NEAR(sum, 1.0, kTol);
      EXPECT_NEAR(norm_squared(s, path.parallel), 1.0, kTol);
    }
  }
}

TEST(Measure, ProbabilityOneSumsTheIndicesWithTheBitSet) {
  ref::RefRng rng(2);
  const int n = 6;
  const ref::Vec v = ref::random_state(n, rng);
  const StateVector s = from_vec(v, n);
  for (int q = 0; q < n; ++q) {
    double expected = 0.0;
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if ((i >> q) & 1) expected += std::norm(v(i));
    for (const auto& path : both_paths()) EXPECT_NEAR(probability_one(s, q, path.parallel), expected, kTol);
  }
  StateVector basis(3);
  basis.set_basis_state(0b101);
  EXPECT_EQ(probability_one(basis, 0), 1.0);
  EXPECT_EQ(probability_one(basis, 1), 0.0);
  EXPECT_EQ(probability_one(basis, 2), 1.0);
}

TEST(Measure, ProbabilityOneRejectsBadQubit) {
  StateVector s(3);
  try {
    (void)probability_one(s, 3);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "probability_one: qubit 3 is out of range, allowed 0..2");
  }
  EXPECT_THROW((void)probability_one(s, -1), InvalidArgument);
}

TEST(Measure, NormalizeDividesByTheNorm) {
  ref::RefRng rng(3);
  const ref::Vec v = ref::random_state(5, rng);
  for (const auto& path : both_paths()) {
    StateVector s = from_vec(3.0 * v, 5);
    EXPECT_NEAR(norm_squared(s, path.parallel), 9.0, 1e-11);
    normalize(s, path.parallel);
    EXPECT_LE(ref::max_abs_diff(to_vec(s), v), kTol);
  }
  StateVector zero = from_vec(ref::Vec::Zero(4), 2);
  normalize(zero);  // no-op, no NaN
  for (std::uint64_t i = 0; i < zero.size(); ++i) EXPECT_EQ(zero[i], Amp(0.0));
}

// 200000 shots from a random 4-qubit state: chi-square against |a_i|^2 below the df-15 0.1%
// critical value, for all shots and for each half separately (the draws come in random order, not
// sorted by index).
TEST(Sample, ChiSquareGoodnessOfFit) {
  ref::RefRng rng(4);
  const ref::Vec v = ref::random_state(4, rng);
  const auto p = ref_probabilities(v);
  const std::size_t shots = 200000;
  ASSERT_GE(*std::min_element(p.begin(), p.end()) * shots / 2, 5.0) << "every expected count >= 5";
  const StateVector s = from_vec(v, 4);
  Rng gen(12345);
  const auto out = sample(s, shots, gen);
  ASSERT_EQ(out.size(), shots);
  for (const auto& [begin, end] : {std::pair<std::size_t, std::size_t>{0, shots}, {0, shots / 2}, {shots / 2, shots}}) {
    const ChiSquare c = chi_square(out, begin, end, p);
    EXPECT_EQ(c.df, 15u);
    EXPECT_LT(c.statistic, chi_square_critical_0001(c.df)) << "shots [" << begin << ", " << end << ")";
  }
}

// The distribution is taken from the state's own norm: a state scaled by 3 samples the same
// distribution; amplitudes that are exactly zero are never drawn.
TEST(Sample, UnnormalisedStateAndZeroAmplitudes) {
  ref::RefRng rng(5);
  ref::Vec v = ref::random_state(5, rng);
  for (Eigen::Index i = 0; i < v.size(); i += 2) v(i) = 0.0;  // only odd indices remain
  v *= 3.0 / v.norm();
  const auto p = ref_probabilities(v);
  const StateVector s = from_vec(v, 5);
  Rng gen(777);
  const std::size_t shots = 100000;
  double smallest = 1.0;
  for (double x : p)
    if (x > 0.0) smallest = std::min(smallest, x);
  ASSERT_GE(smallest * shots, 5.0) << "every expected count >= 5";
  const auto out = sample(s, shots, gen);
  const ChiSquare c = chi_square(out, 0, shots, p);
  EXPECT_FALSE(c.zero_bin_hit);
  EXPECT_EQ(c.df, 15u);
  EXPECT_LT(c.statistic, chi_square_critical_0001(c.df));
}

TEST(Sample, BasisStateAlwaysGivesItsIndex) {
  StateVector s(6);
  s.set_basis_state(45);
  Rng gen(9);
  for (std::uint64_t x : sample(s, 1000, gen)) EXPECT_EQ(x, 45u);
}

TEST(Sample, SameSeedSameShots) {
  ref::RefRng rng(6);
  const StateVector s = from_vec(ref::random_state(3, rng), 3);
  Rng a(42), b(42), c(43);
  const auto x = sample(s, 500, a), y = sample(s, 500, b), z = sample(s, 500, c);
  EXPECT_EQ(x, y);
  EXPECT_NE(x, z);
  EXPECT_TRUE(sample(s, 0, a).empty());
}

TEST(Sample, RejectsZeroNormAndTooManyShots) {
  StateVector s = from_vec(ref::Vec::Zero(4), 2);
  Rng gen(1);
  try {
    (void)sample(s, 10, gen);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "sample: the state has zero norm");
  }
  StateVector ok(1);
  try {
    (void)sample(ok, kMaxShots + 1, gen);
    FAIL() << "no exception";
  } catch (const ResourceLimit& e) {
    EXPECT_STREQ(e.what(), "sample: 1073741825 shots requested, allowed at most 1073741824");
  }
}

// 10000 measurements (serial path) and 2000 (forced 2-thread and scalar paths) of each qubit of a random
// 3-qubit state: the number of ones is binomial(trials, P(1)) within 4.5 sd, and every post-measurement state is the normalised
// projection onto the outcome (1e-12).
TEST(MeasureCollapse, OutcomeStatisticsAndPostMeasurementState) {
  ref::RefRng rng(7);
  const int n = 3;
  const ref::Vec v = ref::random_state(n, rng);
  Rng gen(2024);
  for (const auto& path : both_paths()) {
    const std::size_t trials = path.parallel.threads == 1 && path.parallel.simd ? 10000 : 2000;
    for (int q = 0; q < n; ++q) {
      double p1 = 0.0;
      for (Eigen::Index i = 0; i < v.size(); ++i)
        if ((i >> q) & 1) p1 += std::norm(v(i));
      const ref::Vec after0 = collapsed(v, q, false), after1 = collapsed(v, q, true);
      std::size_t ones = 0, bad_states = 0;
      StateVector s(n);
      for (std::size_t t = 0; t < trials; ++t) {
        qlasim::test_support::load(s, v);
        const bool one = measure(s, q, gen, path.parallel);
        ones += one ? 1 : 0;
        if (ref::max_abs_diff(to_vec(s), one ? after1 : after0) > kTol) ++bad_states;
      }
      EXPECT_TRUE(within_binomial(ones, trials, p1)) << "qubit " << q << ": " << ones << " ones, P(1) = " << p1;
      EXPECT_EQ(bad_states, 0u) << "qubit " << q << " " << path.name;
    }
  }
}

TEST(MeasureCollapse, UnnormalisedStateUsesItsOwnNorm) {
  ref::RefRng rng(8);
  const ref::Vec v = ref::random_state(2, rng);
  const double p1 = std::norm(v(1)) + std::norm(v(3));
  Rng gen(5);
  std::size_t ones = 0;
  const std::size_t trials = 10000;
  StateVector s(2);
  for (std::size_t t = 0; t < trials; ++t) {
    qlasim::test_support::load(s, 2.0 * v);
    const bool one = measure(s, 0, gen);
    ones += one ? 1 : 0;
    ASSERT_NEAR(norm_squared(s), 1.0, kTol);
  }
  EXPECT_TRUE(within_binomial(ones, trials, p1)) << ones << " ones, P(1) = " << p1;
}

TEST(MeasureCollapse, BasisStatesAreDeterministic) {
  for (const auto& path : both_paths()) {
    StateVector s(4);
    s.set_basis_state(0b0110);
    Rng gen(3);
    EXPECT_FALSE(measure(s, 0, gen, path.parallel));
    EXPECT_TRUE(measure(s, 1, gen, path.parallel));
    EXPECT_TRUE(measure(s, 2, gen, path.parallel));
    EXPECT_FALSE(measure(s, 3, gen, path.parallel));
    EXPECT_EQ(s[0b0110], Amp(1.0));
  }
}

// Reset: the qubit ends in |0>; the state is X applied to the normalised projection onto the
// measured outcome, and outcome 1 happens with probability P(1) (binomial, 4.5 sd).
TEST(Reset, LeavesTheQubitInZero) {
  ref::RefRng rng(9);
  const int n = 3, q = 1;
  const ref::Vec v = ref::random_state(n, rng);
  const ref::Vec from0 = collapsed(v, q, false);
  ref::Vec from1 = collapsed(v, q, true);
  ref::Vec flipped(from1.size());
  for (Eigen::Index i = 0; i < from1.size(); ++i) flipped(i ^ (Eigen::Index{1} << q)) = from1(i);
  double p1 = 0.0;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if ((i >> q) & 1) p1 += std::norm(v(i));
  Rng gen(11);
  std::size_t via_one = 0, neither = 0, total = 0;
  StateVector s(n);
  for (const auto& path : both_paths()) {
    const std::size_t trials = path.parallel.threads == 1 && path.parallel.simd ? 5000 : 1000;
    for (std::size_t t = 0; t < trials; ++t, ++total) {
      qlasim::test_support::load(s, v);
      reset(s, q, gen, path.parallel);
      EXPECT_NEAR(probability_one(s, q), 0.0, kTol);
      const ref::Vec got = to_vec(s);
      if (ref::max_abs_diff(got, flipped) <= kTol)
        ++via_one;
      else if (ref::max_abs_diff(got, from0) > kTol)
        ++neither;
    }
  }
  EXPECT_EQ(neither, 0u);
  EXPECT_TRUE(within_binomial(via_one, total, p1)) << via_one << " of " << total << ", P(1) = " << p1;
}

// measure_qubits on qubits {2, 0, 3} of a random 4-qubit state: the joint outcomes follow the
// marginal distribution (chi-square, df 7) and every post-measurement state is the normalised
// projection onto the outcome.
TEST(MeasureCollapse, SeveralQubitsAtOnceFollowTheJointDistribution) {
  ref::RefRng rng(8);
  const int n = 4;
  const ref::Vec v = ref::random_state(n, rng);
  const std::vector<int> qs = {2, 0, 3};
  auto pattern = [&](Eigen::Index i) {
    std::uint64_t k = 0;
    for (std::size_t j = 0; j < qs.size(); ++j) k |= static_cast<std::uint64_t>((i >> qs[j]) & 1) << j;
    return k;
  };
  std::vector<double> p(8, 0.0);
  for (Eigen::Index i = 0; i < v.size(); ++i) p[pattern(i)] += std::norm(v(i));
  Rng gen(2025);
  for (const auto& path : both_paths()) {
    const std::size_t trials = 4000;
    std::vector<std::uint64_t> drawn;
    std::size_t bad_states = 0;
    StateVector s(n);
    for (std::size_t t = 0; t < trials; ++t) {
      qlasim::test_support::load(s, v);
      const std::vector<std::uint8_t> out = measure_qubits(s, qs, gen, path.parallel);
      ASSERT_EQ(out.size(), qs.size());
      std::uint64_t k = 0;
      for (std::size_t j = 0; j < qs.size(); ++j) k |= std::uint64_t{out[j]} << j;
      drawn.push_back(k);
      ref::Vec w = v;
      for (Eigen::Index i = 0; i < w.size(); ++i)
        if (pattern(i) != k) w(i) = 0.0;
      if (ref::max_abs_diff(to_vec(s), w / w.norm()) > kTol) ++bad_states;
    }
    const ChiSquare c = chi_square(drawn, 0, drawn.size(), p);
    EXPECT_FALSE(c.zero_bin_hit);
    EXPECT_LT(c.statistic, chi_square_critical_0001(c.df)) << path.name;
    EXPECT_EQ(bad_states, 0u) << path.name;
  }
  StateVector s(n);
  EXPECT_THROW(measure_qubits(s, std::vector<int>{0, 4}, gen), InvalidArgument);
}

// The counts table's entry estimate (counts_entry_bytes, add_count's bound) against the heap a real table takes, measured
// by glibc's mallinfo2 (bytes in use, malloc's headers and rounding included): tables of distinct
// keys of 12 to 64 characters (4096 of each: a few chunks that malloc reuses are noise), built as
// run_circuit builds them. The estimate is at least what the
// table takes and at most 5% more.
TEST(CountsMemory, EstimateCoversTheHeapOfARealTable) {
#if !defined(__GLIBC__) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "measures the heap with glibc's mallinfo2 (AddressSanitizer's allocator reports nothing to it)";
#else
  for (const int chars : {12, 15, 16, 22, 30, 64}) {
    const std::uint64_t entries = 4096;
    std::vector<std::string> keys;
    for (std::uint64_t i = 0; i < entries; ++i) keys.push_back(bitstring(i * 2654435761u, chars));
    const std::size_t before = mallinfo2().uordblks;
    std::map<std::string, std::uint64_t> counts;
    for (const std::string& k : keys) ++counts[k];
    const double used = static_cast<double>(mallinfo2().uordblks - before);
    ASSERT_EQ(counts.size(), entries);
    const double estimate = static_cast<double>(counts_entry_bytes(static_cast<std::size_t>(chars)) * entries);
    // 1 KiB of slack for malloc's own chunks (a stray 32 bytes was seen in one build); an entry
    // estimate short by even one byte would miss by 4 KiB.
    EXPECT_GE(estimate + 1024, used) << chars << " characters";
    EXPECT_LE(estimate, 1.05 * used) << chars << " characters";
  }
#endif
}

// add_count counts as ++counts[key] does, past the powers of two where it checks memory (a table
// of 2^17 entries is 10 MiB, below the 64 MiB from which the memory is read: never refused).
TEST(CountsMemory, AddCountCountsEveryKey) {
  Counts counts;
  for (std::uint64_t i = 0; i < (std::uint64_t{1} << 17) + 5; ++i) add_count(counts, bitstring(i % 70000, 17), 1);
  ASSERT_EQ(counts.size(), 70000u);
  for (std::uint64_t i = 0; i < 70000; ++i)
    ASSERT_EQ(counts.at(bitstring(i, 17)), i < (std::uint64_t{1} << 17) + 5 - 70000 ? 2u : 1u) << i;
}
