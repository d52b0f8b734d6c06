// The decompose pass against circuit/unitary.hpp's to_unitary: every result must equal its input
// exactly, global phase included (with ancillas: the block on ancilla |0...0>).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <set>
#include <string>

#include "circuit/error.hpp"
#include "circuit/passes/decompose.hpp"
#include "circuit/stats.hpp"
#include "circuit/unitary.hpp"

using namespace qlasim;
using std::numbers::pi;

namespace {

constexpr double kTol = 1e-9;
using Rng64 = std::mt19937_64;

// max |block - U| where block is the decomposed unitary restricted to ancillas in |0> (ancillas are
// the top qubits, so it is the top-left corner); the block must also be unitary, i.e. nothing
// leaks out of ancilla |0>.
double exact_error(const Circuit& in, const DecomposeResult& r) {
  const Eigen::MatrixXcd u = to_unitary(in);
  const Eigen::MatrixXcd v = to_unitary(r.circuit);
  const Eigen::MatrixXcd block = v.topLeftCorner(u.rows(), u.cols());
  const double leak = (block.adjoint() * block - Eigen::MatrixXcd::Identity(u.rows(), u.cols())).cwiseAbs().maxCoeff();
  return std::max((block - u).cwiseAbs().maxCoeff(), leak);
}

bool in_cx_u(const Gate& g) {
  if (g.kind == GateKind::U) return g.controls.empty();
  return g.kind == GateKind::X && g.controls.size() == 1 && g.controls[0].value;
}

bool in_clifford_t(const Gate& g) {
  static const std::set<GateKind> one{GateKind::H, GateKind::S, GateKind::Sdg, GateKind::T, GateKind::Tdg,
                                      GateKind::X, GateKind::Y, GateKind::Z};
  if (g.controls.empty()) return one.count(g.kind) != 0;
  return g.kind == GateKind::X && g.controls.size() == 1 && g.controls[0].value;
}

Eigen::MatrixXcd random_unitary(int k, Rng64& rng) {
  std::normal_distribution<double> gauss;
  const auto dim = Eigen::Index{1} << k;
  Eigen::MatrixXcd a(dim, dim);
  for (Eigen::Index i = 0; i < dim; ++i)
    for (Eigen::Index j = 0; j < dim; ++j) a(i, j) = cplx(gauss(rng), gauss(rng));
  return Eigen::HouseholderQR<Eigen::MatrixXcd>(a).householderQ();
}

// `count` distinct qubits out of 0..n-1 in random order.
std::vector<Qubit> pick(int n, std::size_t count, Rng64& rng) {
  std::vector<Qubit> qs;
  for (Qubit q = 0; q < n; ++q) qs.push_back(q);
  std::shuffle(qs.begin(), qs.end(), rng);
  qs.resize(count);
  return qs;
}

// The gate `base` (targets already set to qs[0..]) with controls on the following qubits of qs,
// each on |1> or |0> at random.
Gate with_controls(Gate base, const std::vector<Qubit>& qs, std::size_t first, std::size_t count, Rng64& rng) {
  std::vector<Control> cs;
  for (std::size_t i = 0; i < count; ++i) cs.push_back({qs[first + i], (rng() & 1U) != 0});
  return gates::controlled(std::move(base), cs);
}

std::string describe(const Gate& g) {
  std::string s = g.name() + " t";
  for (Qubit q : g.targets) s += " " + std::to_string(q);
  s += " c";
  for (const auto& c : g.controls) s += " " + std::to_string(c.qubit) + (c.value ? "" : "(0)");
  for (double p : g.params) s += " p " + std::to_string(p);
  return s;
}

const GateKind kOneQubitKinds[] = {GateKind::X,  GateKind::Y,   GateKind::Z,    GateKind::H,  GateKind::S,
                                   GateKind::Sdg, GateKind::T,  GateKind::Tdg,  GateKind::SX, GateKind::SXdg,
                                   GateKind::RX, GateKind::RY,  GateKind::RZ,   GateKind::P,  GateKind::U,
                                   GateKind::U2, GateKind::I};

Gate one_qubit_gate(GateKind kind, Qubit q, const std::vector<double>& params) {
  Gate g;
  g.kind = kind;
  g.targets = {q};
  g.params.assign(params.begin(), params.begin() + static_cast<std::ptrdiff_t>(kind_num_params(kind)));
  return g;
}

}  // namespace

TEST(Decompose, BasisNames) {
  EXPECT_EQ(basis_from_name("cx-u"), Basis::CxU);
  EXPECT_EQ(basis_from_name("clifford-t"), Basis::CliffordT);
  EXPECT_EQ(basis_name(basis_from_name("native")), "native");
  try {
    basis_from_name("cxu");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "basis: 'cxu' is not a basis, allowed native, cx-u, clifford-t");
  }
}

TEST(Decompose, NativeIsACopy) {
  Circuit c(3);
  c.append(gates::mcz({0, 1}, 2)).append(gates::swap(0, 2));
  c.add_global_phase(0.5);
  const DecomposeResult r = decompose(c, Basis::Native);
  EXPECT_EQ(r.circuit, c);
  EXPECT_EQ(r.ancillas, 0);
}

TEST(Decompose, CxURandomControlledOneQubitGates) {
  Rng64 rng(2024);
  std::uniform_real_distribution<double> angle(-2 * pi, 2 * pi);
  const int n = 5;
  for (int rep = 0; rep < 4; ++rep)
    for (GateKind kind : kOneQubitKinds)
      for (std::size_t k = 0; k <= 4; ++k) {
        const auto qs = pick(n, k + 1, rng);
        const Gate g = with_controls(one_qubit_gate(kind, qs[0], {angle(rng), angle(rng), angle(rng)}), qs, 1, k, rng);
        Circuit c(n);
        c.append(g);
        c.add_global_phase(angle(rng));
        const DecomposeResult r = decompose(c, Basis::CxU);
        EXPECT_EQ(r.ancillas, 0);
        EXPECT_EQ(r.circuit.num_qubits(), n);
        ASSERT_LT(exact_error(c, r), kTol) << describe(g);
        for (const auto& o : r.circuit.ops()) ASSERT_TRUE(in_cx_u(o)) << o.name() << " from " << describe(g);
      }
}

TEST(Decompose, CxUTwoQubitCountsAreTheTextbookOnes) {
  auto cx_count = [](const Gate& g) {
    Circuit c(3);
    c.append(g);
    return count_ops(decompose(c, Basis::CxU).circuit)["cx"];
  };
  EXPECT_EQ(cx_count(gates::cx(0, 1)), 1u);
  EXPECT_EQ(cx_count(gates::cz(0, 1)), 1u);
  EXPECT_EQ(cx_count(gates::cy(0, 1)), 1u);
  EXPECT_EQ(cx_count(gates::cp(0.3, 0, 1)), 2u);
  EXPECT_EQ(cx_count(gates::cu3(0.3, 0.2, 0.1, 0, 1)), 2u);
  EXPECT_EQ(cx_count(gates::swap(0, 1)), 3u);
  EXPECT_EQ(cx_count(gates::ccz(0, 1, 2)), 6u);  // 7 rotations, 6 cx
  EXPECT_EQ(cx_count(gates::ccx(0, 1, 2)), 6u);
}

TEST(Decompose, CxUSwapsAndDenseUnitaries) {
  Rng64 rng(77);
  const int n = 5;
  for (int rep = 0; rep < 3; ++rep) {
    for (std::size_t k = 0; k <= 3; ++k) {  // (multi-)controlled swap
      const auto qs = pick(n, k + 2, rng);
      const Gate g = with_controls(gates::swap(qs[0], qs[1]), qs, 2, k, rng);
      Circuit c(n);
      c.append(g);
      const DecomposeResult r = decompose(c, Basis::CxU);
      ASSERT_LT(exact_error(c, r), kTol) << describe(g);
      for (const auto& o : r.circuit.ops()) ASSERT_TRUE(in_cx_u(o)) << o.name();
    }
    for (int targets = 1; targets <= 4; ++targets)
      for (std::size_t k = 0; k + static_cast<std::size_t>(targets) <= 5 && k <= 2; ++k) {
        const auto qs = pick(n, static_cast<std::size_t>(targets) + k, rng);
        const std::vector<Qubit> ts(qs.begin(), qs.begin() + targets);
        const Gate g = with_controls(gates::unitary(random_unitary(targets, rng), ts), qs,
                                     static_cast<std::size_t>(targets), k, rng);
        Circuit c(n);
        c.append(g);
        const DecomposeResult r = decompose(c, Basis::CxU);
        ASSERT_LT(exact_error(c, r), kTol) << describe(g);
        for (const auto& o : r.circuit.ops()) ASSERT_TRUE(in_cx_u(o)) << o.name();
      }
  }
}

TEST(Decompose, CxUWholeRandomCircuit) {
  Rng64 rng(5);
  std::uniform_real_distribution<double> angle(-pi, pi);
  const int n = 4;
  Circuit c(n);
  for (int i = 0; i < 40; ++i) {
    const auto kind = kOneQubitKinds[rng() % std::size(kOneQubitKinds)];
    const std::size_t k = rng() % 3;
    const auto qs = pick(n, k + 1, rng);
    c.append(with_controls(one_qubit_gate(kind, qs[0], {angle(rng), angle(rng), angle(rng)}), qs, 1, k, rng));
  }
  c.add_global_phase(1.25);
  const DecomposeResult r = decompose(c, Basis::CxU);
  EXPECT_LT(exact_error(c, r), kTol);
}

TEST(Decompose, CliffordTRandomExactGates) {
  Rng64 rng(99);
  const int n = 4;
  const GateKind kinds[] = {GateKind::X, GateKind::Y, GateKind::Z, GateKind::H, GateKind::S, GateKind::Sdg,
                            GateKind::T, GateKind::Tdg, GateKind::SX, GateKind::SXdg, GateKind::P, GateKind::RZ};
  for (int rep = 0; rep < 2; ++rep)
    for (GateKind kind : kinds)
      for (std::size_t k = 0; k <= 3; ++k) {
        const auto qs = pick(n, k + 1, rng);
        // P by j pi/4; RZ by j pi/2 under controls (its e^{-i theta/2} becomes a controlled phase).
        const double step = (kind == GateKind::RZ && k > 0) ? pi / 2 : pi / 4;
        const double theta = step * static_cast<double>(static_cast<int>(rng() % 15) - 7);
        const Gate g = with_controls(one_qubit_gate(kind, qs[0], {theta}), qs, 1, k, rng);
        Circuit c(n);
        c.append(g);
        const DecomposeResult r = decompose(c, Basis::CliffordT);
        ASSERT_LE(r.circuit.num_qubits(), n + 3);
        ASSERT_LT(exact_error(c, r), kTol) << describe(g);
        for (const auto& o : r.circuit.ops()) ASSERT_TRUE(in_clifford_t(o)) << o.name() << " from " << describe(g);
      }
}

TEST(Decompose, CliffordTRotationsByQuarterTurnsAndSwaps) {
  Rng64 rng(3);
  const int n = 3;
  for (GateKind kind : {GateKind::RX, GateKind::RY, GateKind::RZ, GateKind::U, GateKind::U2})
    for (int j = -8; j <= 8; ++j) {
      const double a = j * pi / 4;
      Circuit c(n);
      c.append(one_qubit_gate(kind, 1, {a, -a + pi / 4 * static_cast<double>(j % 3), pi / 2}));
      const DecomposeResult r = decompose(c, Basis::CliffordT);
      ASSERT_LT(exact_error(c, r), kTol) << describe(c.ops()[0]);
      for (const auto& o : r.circuit.ops()) ASSERT_TRUE(in_clifford_t(o)) << o.name();
    }
  for (std::size_t k = 0; k <= 1; ++k) {
    const auto qs = pick(n, k + 2, rng);
    Circuit c(n);
    c.append(with_controls(gates::swap(qs[0], qs[1]), qs, 2, k, rng));
    const DecomposeResult r = decompose(c, Basis::CliffordT);
    ASSERT_LT(exact_error(c, r), kTol);
  }
  Circuit ch(2);
  ch.append(gates::ch(0, 1));
  EXPECT_LT(exact_error(ch, decompose(ch, Basis::CliffordT)), kTol);
}

TEST(Decompose, CliffordTCountsAndAncillas) {
  auto run = [](const Gate& g, int n) {
    Circuit c(n);
    c.append(g);
    return decompose(c, Basis::CliffordT);
  };
  auto tcount = [](const DecomposeResult& r) {
    auto ops = count_ops(r.circuit);
    return ops["t"] + ops["tdg"];
  };
  const auto cz = run(gates::cz(0, 1), 2);
  EXPECT_EQ(count_ops(cz.circuit)["cx"], 1u);
  EXPECT_EQ(tcount(cz), 0u);
  const auto ccz = run(gates::ccz(0, 1, 2), 3);
  EXPECT_EQ(tcount(ccz), 7u);
  EXPECT_EQ(count_ops(ccz.circuit)["cx"], 6u);
  EXPECT_EQ(ccz.ancillas, 0);
  const auto ccx = run(gates::ccx(0, 1, 2), 3);
  EXPECT_EQ(tcount(ccx), 7u);
  // mcz over 4 qubits: one ancilla, two 4-T relative-phase Toffolis around a 7-T ccz.
  const auto c3z = run(gates::mcz({0, 1, 2}, 3), 4);
  EXPECT_EQ(c3z.ancillas, 1);
  EXPECT_EQ(tcount(c3z), 15u);
  Circuit in(4);
  in.append(gates::mcz({0, 1, 2}, 3));
  EXPECT_LT(exact_error(in, c3z), kTol);
  // mcx with 4 controls (mcz over 5): two ancillas.
  Circuit c4x(5);
  c4x.append(gates::mcx({4, 0, 2, 3}, 1));
  const auto r4 = decompose(c4x, Basis::CliffordT);
  EXPECT_EQ(r4.ancillas, 2);
  EXPECT_LT(exact_error(c4x, r4), kTol);
  // Controlled T needs one ancilla (phase pi/4 on |11>).
  const auto ct = run(gates::controlled(gates::t(1), {{0, true}}), 2);
  EXPECT_EQ(ct.ancillas, 1);
  EXPECT_NE(ct.method.find("1 clean ancilla"), std::string::npos);
}

TEST(Decompose, CliffordTRejectsInexactGatesNamingThem) {
  Circuit c(2);
  c.append(gates::rz(0.3, 0));
  try {
    decompose(c, Basis::CliffordT);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("gate 'rz(0.3)'"), std::string::npos) << m;
    EXPECT_NE(m.find("0.3"), std::string::npos) << m;
    EXPECT_NE(m.find("pi/4"), std::string::npos) << m;
  }
  Circuit cp(2);
  cp.append(gates::cp(pi / 8, 0, 1));
  EXPECT_THROW(decompose(cp, Basis::CliffordT), InvalidArgument);
}

TEST(Decompose, MeasureResetBarrierAndConditionsPassThrough) {
  Circuit c(2, 2);
  c.append(gates::h(0)).append(gates::measure(0, 0)).append(gates::barrier({}));
  Gate cz = gates::cz(0, 1);
  cz.condition = Condition{0, 1, 1};
  c.append(cz).append(gates::reset(1));
  for (Basis b : {Basis::CxU, Basis::CliffordT}) {
    const DecomposeResult r = decompose(c, b);
    const auto ops = count_ops(r.circuit);
    EXPECT_EQ(ops.at("measure"), 1u);
    EXPECT_EQ(ops.at("reset"), 1u);
    std::size_t conditioned = 0, barriers = 0;
    for (const auto& g : r.circuit.ops()) {
      conditioned += g.condition.has_value();
      barriers += g.kind == GateKind::Barrier;
      if (g.condition) {
        EXPECT_EQ(*g.condition, (Condition{0, 1, 1}));
      }
    }
    EXPECT_GE(conditioned, 1u);
    EXPECT_EQ(barriers, 1u);
    EXPECT_EQ(r.circuit.ops().back().kind, GateKind::Reset);
  }
}

TEST(Decompose, CliffordTDenseCliffordMatricesAndManyControls) {
  // Dense matrices that happen to be Clifford: the two-level factors come out as exact rotations.
  Eigen::MatrixXcd cx = Eigen::MatrixXcd::Zero(4, 4);
  cx(0, 0) = cx(2, 2) = cx(3, 1) = cx(1, 3) = 1;  // control targets[0], X on targets[1]
  Eigen::MatrixXcd sw = Eigen::MatrixXcd::Zero(4, 4);
  sw(0, 0) = sw(1, 2) = sw(2, 1) = sw(3, 3) = 1;
  for (const Eigen::MatrixXcd& m : {cx, sw}) {
    Circuit c(3);
    c.append(gates::unitary(m, {2, 0}));
    const DecomposeResult r = decompose(c, Basis::CliffordT);
    EXPECT_LT(exact_error(c, r), kTol);
    for (const auto& o : r.circuit.ops()) EXPECT_TRUE(in_clifford_t(o)) << o.name();
  }
  // Four controls (on |0> or |1>) on 5 qubits: mcz/mcx/controlled-H over 5 qubits keep 3 for the
  // phase polynomial (2 ancillas), controlled-S keeps 2 (3 ancillas). (Controlled-T with 3 controls,
  // 3 ancillas, is in CliffordTRandomExactGates.)
  Rng64 rng(11);
  for (GateKind kind : {GateKind::X, GateKind::Z, GateKind::S, GateKind::H}) {
    const auto qs = pick(5, 5, rng);
    const Gate g = with_controls(one_qubit_gate(kind, qs[0], {}), qs, 1, 4, rng);
    Circuit c(5);
    c.append(g);
    const DecomposeResult r = decompose(c, Basis::CliffordT);
    EXPECT_EQ(r.ancillas, kind == GateKind::S ? 3 : 2);
    ASSERT_LT(exact_error(c, r), kTol) << describe(g);
    for (const auto& o : r.circuit.ops()) ASSERT_TRUE(in_clifford_t(o)) << o.name();
  }
}
