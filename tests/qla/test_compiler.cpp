// The QLA compiler backend: the register circuits against the formulas of the papers
// (docs/compiler.md, ../shared/docs/qla-algorithm.md), built independently with Eigen.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "circuit/error.hpp"
#include "circuit/families.hpp"
#include "circuit/stats.hpp"
#include "circuit/unitary.hpp"
#include "qla/compiler.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"

using namespace qlasim;
using namespace qlasim::qla;
using std::numbers::pi;

namespace {

constexpr double kTol = 1e-9;

// I - (1 - e^{i phi})|a><a| (phi = pi: I - 2|a><a|).
Eigen::MatrixXcd oracle_formula(int n, std::uint64_t a, double phi) {
  const auto dim = Eigen::Index{1} << n;
  Eigen::MatrixXcd m = Eigen::MatrixXcd::Identity(dim, dim);
  m(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(a)) -= 1.0 - std::exp(cplx(0, phi));
  return m;
}

// (1 - e^{i varphi})|a0><a0| - I with |a0> the uniform state (varphi = pi: 2|a0><a0| - I).
Eigen::MatrixXcd diffusion_formula(int n, double varphi) {
  const auto dim = Eigen::Index{1} << n;
  const Eigen::VectorXcd a0 = Eigen::VectorXcd::Constant(dim, 1.0 / std::sqrt(static_cast<double>(dim)));
  return (1.0 - std::exp(cplx(0, varphi))) * (a0 * a0.adjoint()) - Eigen::MatrixXcd::Identity(dim, dim);
}

double max_diff(const Eigen::MatrixXcd& a, const Eigen::MatrixXcd& b) { return (a - b).cwiseAbs().maxCoeff(); }

std::vector<double> run_probabilities(const Circuit& c) {
  StateVector s(c.num_qubits());
  Executor{}.run(c, s);
  return probabilities(s);
}

}  // namespace

TEST(Compiler, RegisterQubits) {
  EXPECT_EQ(register_qubits(2), 1);
  EXPECT_EQ(register_qubits(3), 2);
  EXPECT_EQ(register_qubits(4), 2);
  EXPECT_EQ(register_qubits(5), 3);
  EXPECT_EQ(register_qubits(8), 3);
  EXPECT_EQ(register_qubits(std::uint64_t{1} << 16), 16);
  EXPECT_THROW(register_qubits(1), InvalidArgument);
  EXPECT_THROW(register_qubits((std::uint64_t{1} << 16) + 1), InvalidArgument);
}

TEST(Compiler, NativeGateSequenceForTwoQubits) {
  // Action 2 = binary 10: qubit 0 has a 0 bit, so the oracle is x(0) cz x(0).
  const Circuit c = iterations({.num_qubits = 2, .action = 2}, 1);
  std::vector<std::string> names;
  for (const auto& g : c.ops()) names.push_back(g.name());
  const std::vector<std::string> want{"x", "cz", "x", "h", "h", "x", "x", "cz", "x", "x", "h", "h"};
  EXPECT_EQ(names, want);
  EXPECT_EQ(c.ops()[0].targets, std::vector<Qubit>{0});
  EXPECT_NEAR(c.global_phase(), pi, 1e-15);
}

TEST(Compiler, ThreeQubitsUseCcz) {
  const Circuit c = iterations({.num_qubits = 3, .action = 7}, 1);
  std::size_t ccz = 0;
  for (const auto& g : c.ops()) ccz += g.name() == "ccz";
  EXPECT_EQ(ccz, 2u);
  EXPECT_EQ(c.size(), 2u + 4u * 3u);  // no X in the oracle for a = 111
}

TEST(Compiler, MarkedProbabilityFollowsSinSquared) {
  for (int n = 2; n <= 5; ++n) {
    const double theta = std::asin(1.0 / std::sqrt(static_cast<double>(1U << n)));
    for (std::uint64_t a = 0; a < (std::uint64_t{1} << n); ++a) {
      for (int L = 0; L <= 4; ++L) {
        const auto p = run_probabilities(register_circuit({.num_qubits = n, .action = a}, L));
        const double want = std::pow(std::sin((2 * L + 1) * theta), 2);
        ASSERT_NEAR(p[a], want, kTol) << "n=" << n << " a=" << a << " L=" << L;
        // The other actions share the rest equally.
        const double rest = (1.0 - want) / static_cast<double>((1U << n) - 1);
        for (std::uint64_t b = 0; b < p.size(); ++b) {
          if (b != a) {
            ASSERT_NEAR(p[b], rest, kTol) << "n=" << n << " a=" << a << " b=" << b << " L=" << L;
          }
        }
      }
    }
  }
}

TEST(Compiler, FourActionsOneIterationIsDeterministic) {
  for (std::uint64_t a = 0; a < 4; ++a) {
    const auto p1 = run_probabilities(register_circuit({.num_qubits = 2, .action = a}, 1));
    EXPECT_NEAR(p1[a], 1.0, kTol);
    const auto p2 = run_probabilities(register_circuit({.num_qubits = 2, .action = a}, 2));
    EXPECT_NEAR(p2[a], 0.25, kTol);  // over-rotation: 1, 1/4, 1/4, 1, ...
  }
}

TEST(Compiler, OneIterationEqualsGroverOperatorExactly) {
  for (int n = 1; n <= 4; ++n)
    for (std::uint64_t a = 0; a < (std::uint64_t{1} << n); ++a)
      for (OracleForm form : {OracleForm::ExplicitX, OracleForm::NegatedControls}) {
        const Eigen::MatrixXcd want = diffusion_formula(n, pi) * oracle_formula(n, a, pi);
        const Eigen::MatrixXcd got = to_unitary(iterations({.num_qubits = n, .action = a, .form = form}, 1));
        ASSERT_LT(max_diff(got, want), kTol) << "n=" << n << " a=" << a;
      }
}

// The benchmarks take big registers' iterations from families::grover (qla::iterations stops at 16
// qubits): on the registers both build, the two are the same gates.
TEST(Compiler, IterationsAreTheGroverFamily) {
  for (int n = 2; n <= kMaxRegisterQubits; n += 7)
    for (std::uint64_t a : {std::uint64_t{0}, std::uint64_t{1}, (std::uint64_t{1} << n) - 3})
      for (int k : {1, 2})
        EXPECT_EQ(iterations({.num_qubits = n, .action = a}, k).ops(), families::grover(n, a, k, false).ops())
            << "n=" << n << " a=" << a << " k=" << k;
}

TEST(Compiler, PhaseIterationEqualsItsFormulaExactly) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> angle(-2 * pi, 2 * pi);
  for (int n = 1; n <= 4; ++n)
    for (std::uint64_t a = 0; a < (std::uint64_t{1} << n); ++a)
      for (OracleForm form : {OracleForm::ExplicitX, OracleForm::NegatedControls}) {
        const double phi = angle(rng), varphi = angle(rng);
        const IterationSpec spec{.num_qubits = n, .action = a, .phase = true, .phi = phi, .varphi = varphi, .form = form};
        const Eigen::MatrixXcd want = diffusion_formula(n, varphi) * oracle_formula(n, a, phi);
        ASSERT_LT(max_diff(to_unitary(iterations(spec, 1)), want), kTol) << "n=" << n << " a=" << a;
        const Eigen::MatrixXcd two = want * want;
        ASSERT_LT(max_diff(to_unitary(iterations(spec, 2)), two), kTol) << "n=" << n << " a=" << a;
      }
}

TEST(Compiler, PhaseEqualsPiIsPlainGrover) {
  const IterationSpec plain{.num_qubits = 3, .action = 5};
  const IterationSpec phase{.num_qubits = 3, .action = 5, .phase = true, .phi = pi, .varphi = pi};
  EXPECT_LT(max_diff(to_unitary(iterations(plain, 1)), to_unitary(iterations(phase, 1))), kTol);
}

TEST(Compiler, PhaseAmplificationFromQuarter) {
  // Values from ../shared/docs/qla-algorithm.md: one iteration from p = 1/4 with phi = varphi.
  // 13/16 for pi/2 is exact: amplitude 1/2 - 3i/4.
  struct Case {
    double phase, want, tol;
  };
  for (const Case& c : {Case{pi, 1.0, kTol}, Case{2 * pi / 3, 0.953, 1e-3}, Case{pi / 2, 0.8125, kTol},
                        Case{pi / 3, 0.578, 1e-3}}) {
    for (std::uint64_t a = 0; a < 4; ++a) {
      const IterationSpec spec{.num_qubits = 2, .action = a, .phase = true, .phi = c.phase, .varphi = c.phase};
      const auto p = run_probabilities(register_circuit(spec, 1));
      EXPECT_NEAR(p[a], c.want, c.tol) << "phase " << c.phase << " a=" << a;
    }
  }
}

TEST(Compiler, NegatedControlsEqualsExplicitX) {
  for (int n = 1; n <= 5; ++n)
    for (std::uint64_t a = 0; a < (std::uint64_t{1} << n); ++a) {
      const IterationSpec x{.num_qubits = n, .action = a, .phase = true, .phi = 0.7, .varphi = -1.3};
      IterationSpec neg = x;
      neg.form = OracleForm::NegatedControls;
      const Circuit cn = iterations(neg, 1);
      ASSERT_LT(max_diff(to_unitary(iterations(x, 1)), to_unitary(cn)), kTol) << "n=" << n << " a=" << a;
      // The negated form carries no X in its oracle unless a = 0.
      std::size_t oracle_x = 0;
      for (const auto& g : cn.ops()) {
        if (g.kind == GateKind::H) break;
        oracle_x += g.kind == GateKind::X && g.controls.empty();
      }
      EXPECT_EQ(oracle_x, a == 0 ? 2u : 0u);
    }
}

TEST(Compiler, RejectsBadSpecsNamingTheArgument) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_EQ(message([] { iterations({.num_qubits = 2, .action = 4}, 1); }),
            "iterations: action is 4, allowed 0..3 for 2 qubits");
  EXPECT_EQ(message([] { iterations({.num_qubits = 0}, 1); }), "iterations: num_qubits is 0, allowed 1..16");
  EXPECT_EQ(message([] { iterations({.num_qubits = 17}, 1); }), "iterations: num_qubits is 17, allowed 1..16");
  EXPECT_EQ(message([] { iterations({.num_qubits = 2}, -1); }), "iterations: count is -1, allowed 0 or more");
  EXPECT_EQ(message([] { iterations({.num_qubits = 2, .phase = true, .phi = NAN}, 1); }),
            "iterations: phi is nan, allowed any finite angle (radians)");
  EXPECT_EQ(message([] { iterations({.num_qubits = 2, .phase = true, .varphi = INFINITY}, 1); }),
            "iterations: varphi is inf, allowed any finite angle (radians)");
  EXPECT_EQ(message([] { preparation(20); }), "preparation: num_qubits is 20, allowed 1..16");
  Circuit small(1);
  EXPECT_THROW(append_iteration(small, {.num_qubits = 2}), InvalidArgument);
}

TEST(Compiler, StatsCountTheUpdateThatCompilePrints) {
  for (Basis basis : {Basis::Native, Basis::CxU, Basis::CliffordT})
    for (int n = 1; n <= 4; ++n)
      for (std::uint64_t a = 0; a < (std::uint64_t{1} << n); ++a)
        for (int L : {0, 1, 2}) {
          const IterationSpec spec{.num_qubits = n, .action = a};
          const CompiledRegister reg = compile_register(spec, L, basis);
          Circuit update(reg.circuit.num_qubits());
          for (std::size_t i = reg.preparation_ops; i < reg.circuit.size(); ++i) update.append(reg.circuit.ops()[i]);
          const BasisCounts counts = update_counts(spec, L, basis);
          ASSERT_EQ(counts.gates, count_ops(update)) << basis_name(basis) << " n=" << n << " a=" << a << " L=" << L;
          ASSERT_EQ(counts.total, update.size());
          ASSERT_EQ(counts.depth, depth(update));
          ASSERT_EQ(counts.ancillas, reg.ancillas);
          ASSERT_EQ(counts.t_count.has_value(), basis == Basis::CliffordT);
          // Native, counted from the construction: 2 X per 0 bit of a, the phase gate, then
          // 4n + 1 gates of diffusion, per iteration.
          if (basis == Basis::Native) {
            const auto zeros = static_cast<std::size_t>(n - std::popcount(a));
            ASSERT_EQ(counts.total, static_cast<std::size_t>(L) * (2 * zeros + 1 + 4 * static_cast<std::size_t>(n) + 1));
            ASSERT_EQ(reg.preparation_ops, static_cast<std::size_t>(n));
          }
          // The compiled register is exactly the register circuit (ancilla block on |0>).
          if (L == 1 && n <= 3) {
            const Eigen::MatrixXcd want = to_unitary(register_circuit(spec, L));
            const Eigen::MatrixXcd got = to_unitary(reg.circuit).topLeftCorner(want.rows(), want.cols());
            ASSERT_LT(max_diff(got, want), kTol) << basis_name(basis) << " n=" << n << " a=" << a;
          }
        }
}

TEST(Compiler, CliffordTCountsForTheRegisterSizes) {
  // n = 2: cz = h cx h, no T. n = 3: ccz = 7 T. n = 4: one ancilla, 4 + 7 + 4 T per multi-controlled
  // Z, less the tdg ending the oracle's uncompute and the t starting the diffusion's compute, which
  // meet on the ancilla (with h h between them) and cancel: 2 * 15 - 2.
  const std::size_t want_t[] = {0, 0, 0, 14, 28};
  const int want_anc[] = {0, 0, 0, 0, 1};
  for (int n = 2; n <= 4; ++n) {
    const BasisCounts c = update_counts({.num_qubits = n, .action = 1}, 1, Basis::CliffordT);
    EXPECT_EQ(c.t_count.value(), want_t[n]) << n;
    EXPECT_EQ(c.ancillas, want_anc[n]) << n;
  }
}

TEST(Compiler, ParseAngle) {
  EXPECT_DOUBLE_EQ(parse_angle("pi"), pi);
  EXPECT_DOUBLE_EQ(parse_angle("-pi/2"), -pi / 2);
  EXPECT_DOUBLE_EQ(parse_angle("2pi/3"), 2 * pi / 3);
  EXPECT_DOUBLE_EQ(parse_angle("3*pi/4"), 3 * pi / 4);
  EXPECT_DOUBLE_EQ(parse_angle(" 1.5 "), 1.5);
  EXPECT_DOUBLE_EQ(parse_angle("+0.25"), 0.25);
  EXPECT_DOUBLE_EQ(parse_angle("-1e-3"), -1e-3);
  for (const char* bad : {"", "foo", "pi/0", "2**pi", "pi/", "*pi", "nan", "inf", "1.5x", "pi2"})
    EXPECT_THROW(parse_angle(bad), InvalidArgument) << bad;
}
