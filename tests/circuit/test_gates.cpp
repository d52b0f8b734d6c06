// Every factory of circuit/gate.hpp against the matrix its OpenQASM definition gives, names,
// kind facts, and the inverse of every gate.
//
// Expected matrices are built here from the specs' own definitions, in terms of the two primitives
// U(theta, phi, lambda) and CX:
//  - one-qubit gates from OpenQASM 3 stdgates.inc (x = U(pi,0,pi), rz = gphase(-l/2) U(0,0,l), ...),
//    u3/u2 from OpenQASM 2 qelib1.inc (u3 = U, u2 = U(pi/2, phi, lambda)), which is the convention
//    qlasim follows (OpenQASM 3's u3 differs from it only by a global phase, checked below);
//  - controlled gates from the qelib1.inc decompositions into U and CX (cz, cy, crx, cry, crz,
//    cu1, cu3, swap, ccx, cswap), which are exact, and ctrl @ / negctrl @ from their OpenQASM 3
//    meaning (ch, mcx, mcz, mcp, |0> controls).
// Tolerance 1e-12 on every matrix entry.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/unitary.hpp"

using namespace qlasim;
using Mat = Eigen::MatrixXcd;

namespace {

constexpr double kTol = 1e-12;
constexpr double pi = std::numbers::pi;
const cplx kI(0.0, 1.0);

// The OpenQASM 3 specification's matrix of U(theta, phi, lambda).
Mat U(double theta, double phi, double lambda) {
  Mat m(2, 2);
  m << std::cos(theta / 2), -std::exp(kI * lambda) * std::sin(theta / 2), std::exp(kI * phi) * std::sin(theta / 2),
      std::exp(kI * (phi + lambda)) * std::cos(theta / 2);
  return m;
}

// A tiny interpreter of gate bodies: ops on n qubits multiplied in program order, embedded by
// basis-index arithmetic (bit q of an index is qubit q).
class Program {
 public:
  explicit Program(int n) : n_(n), u_(Mat::Identity(Eigen::Index{1} << n, Eigen::Index{1} << n)) {}
  Program& one(const Mat& m, int q) {
    const Eigen::Index dim = u_.rows();
    Mat e = Mat::Zero(dim, dim);
    for (Eigen::Index c = 0; c < dim; ++c) {
      const int bc = static_cast<int>((c >> q) & 1);
      for (int br = 0; br < 2; ++br) e(((c & ~(Eigen::Index{1} << q)) | (Eigen::Index{br} << q)), c) = m(br, bc);
    }
    u_ = e * u_;
    return *this;
  }
  Program& cx(int c, int t) {
    const Eigen::Index dim = u_.rows();
    Mat e = Mat::Zero(dim, dim);
    for (Eigen::Index i = 0; i < dim; ++i) e((i >> c) & 1 ? i ^ (Eigen::Index{1} << t) : i, i) = 1.0;
    u_ = e * u_;
    return *this;
  }
  Program& gphase(double g) {
    u_ *= std::exp(kI * g);
    return *this;
  }
  // Gates of the standard library, each through its definition.
  Program& u1(double l, int q) { return one(U(0, 0, l), q); }
  Program& u3(double t, double p, double l, int q) { return one(U(t, p, l), q); }
  Program& x(int q) { return one(U(pi, 0, pi), q); }
  Program& h(int q) { return one(U(pi / 2, 0, pi), q); }
  Program& s(int q) { return u1(pi / 2, q); }
  Program& sdg(int q) { return u1(-pi / 2, q); }
  Program& t(int q) { return u1(pi / 4, q); }
  Program& tdg(int q) { return u1(-pi / 4, q); }
  Program& ccx(int a, int b, int c) {  // qelib1.inc
    h(c).cx(b, c).tdg(c).cx(a, c).t(c).cx(b, c).tdg(c).cx(a, c).t(b).t(c).h(c);
    return cx(a, b).t(a).tdg(b).cx(a, b);
  }
  // ctrl @ m: m on target t where every control qubit is 1 (OpenQASM 3 semantics), with the
  // controls given by index so any number works.
  Program& ctrl(const std::vector<int>& controls, const Mat& m, int target) {
    const Eigen::Index dim = u_.rows();
    Mat e = Mat::Identity(dim, dim);
    Eigen::Index cmask = 0;
    for (int c : controls) cmask |= Eigen::Index{1} << c;
    const Eigen::Index tb = Eigen::Index{1} << target;
    for (Eigen::Index i = 0; i < dim; ++i) {
      if ((i & cmask) != cmask || (i & tb)) continue;
      e(i, i) = m(0, 0);
      e(i, i | tb) = m(0, 1);
      e(i | tb, i) = m(1, 0);
      e(i | tb, i | tb) = m(1, 1);
    }
    u_ = e * u_;
    return *this;
  }
  const Mat& matrix() const { return u_; }
  int n() const { return n_; }

 private:
  int n_;
  Mat u_;
};

Mat one_qubit(const std::function<void(Program&)>& body) {
  Program p(1);
  body(p);
  return p.matrix();
}

double diff(const Mat& a, const Mat& b) { return (a - b).cwiseAbs().maxCoeff(); }

// The gate's matrix on n qubits, as circuit/unitary.cpp builds it, checked through a circuit.
Mat actual(const Gate& g, int n) {
  Circuit c(n);
  c.append(g);
  return to_unitary(c);
}

struct Case {
  std::string label;
  Gate gate;
  int n;
  Mat expected;
};

std::vector<Case> factory_cases() {
  const double a = 0.37, b = -1.21, c = 2.05;
  std::vector<Case> cases;
  auto add1 = [&](std::string label, Gate g, const std::function<void(Program&)>& body) {
    cases.push_back({std::move(label), std::move(g), 1, one_qubit(body)});
  };
  add1("id", gates::id(0), [](Program& p) { p.u3(0, 0, 0, 0); });
  add1("x", gates::x(0), [](Program& p) { p.u3(pi, 0, pi, 0); });
  add1("y", gates::y(0), [](Program& p) { p.u3(pi, pi / 2, pi / 2, 0); });
  add1("z", gates::z(0), [](Program& p) { p.u1(pi, 0); });
  add1("h", gates::h(0), [](Program& p) { p.u3(pi / 2, 0, pi, 0); });
  add1("s", gates::s(0), [](Program& p) { p.u1(pi / 2, 0); });
  add1("sdg", gates::sdg(0), [](Program& p) { p.u1(-pi / 2, 0); });
  add1("t", gates::t(0), [](Program& p) { p.u1(pi / 4, 0); });
  add1("tdg", gates::tdg(0), [](Program& p) { p.u1(-pi / 4, 0); });
  // pow(1/2) @ x: the principal square root of X = H Z H is H sqrt(Z) H = H S H.
  add1("sx", gates::sx(0), [](Program& p) { p.h(0).s(0).h(0); });
  add1("sxdg", gates::sxdg(0), [](Program& p) { p.h(0).sdg(0).h(0); });
  add1("rx", gates::rx(a, 0), [&](Program& p) { p.u3(a, -pi / 2, pi / 2, 0); });
  add1("ry", gates::ry(a, 0), [&](Program& p) { p.u3(a, 0, 0, 0); });
  add1("rz", gates::rz(a, 0), [&](Program& p) { p.gphase(-a / 2).u1(a, 0); });
  add1("p", gates::p(b, 0), [&](Program& p) { p.u1(b, 0); });
  add1("u1", gates::u1(b, 0), [&](Program& p) { p.u1(b, 0); });
  add1("u", gates::u(a, b, c, 0), [&](Program& p) { p.u3(a, b, c, 0); });
  add1("u3", gates::u3(a, b, c, 0), [&](Program& p) { p.u3(a, b, c, 0); });
  add1("u2", gates::u2(b, c, 0), [&](Program& p) { p.u3(pi / 2, b, c, 0); });

  // Two-qubit gates on (control, target) = (0, 1) and on the reversed pair, from qelib1.inc.
  for (const auto& [q0, q1] : {std::pair<int, int>{0, 1}, {1, 0}}) {
    const std::string at = "(" + std::to_string(q0) + "," + std::to_string(q1) + ")";
    auto add2 = [&](std::string label, Gate g, const std::function<void(Program&)>& body) {
      Program p(2);
      body(p);
      cases.push_back({label + at, std::move(g), 2, p.matrix()});
    };
    const int x0 = q0, x1 = q1;
    add2("cx", gates::cx(x0, x1), [&](Program& p) { p.cx(x0, x1); });
    add2("cz", gates::cz(x0, x1), [&](Program& p) { p.h(x1).cx(x0, x1).h(x1); });
    add2("cy", gates::cy(x0, x1), [&](Program& p) { p.sdg(x1).cx(x0, x1).s(x1); });
    // ch: OpenQASM 3's ctrl @ h (qelib1.inc's decomposition is the same gate only up to a global
    // phase e^{i pi/4}; see ChMatchesQelib1UpToPhase).
    add2("ch", gates::ch(x0, x1), [&](Program& p) { p.ctrl({x0}, U(pi / 2, 0, pi), x1); });
    add2("swap", gates::swap(x0, x1), [&](Program& p) { p.cx(x0, x1).cx(x1, x0).cx(x0, x1); });
    add2("crx", gates::crx(a, x0, x1), [&](Program& p) {
      p.u1(pi / 2, x1).cx(x0, x1).u3(-a / 2, 0, 0, x1).cx(x0, x1).u3(a / 2, -pi / 2, 0, x1);
    });
    add2("cry", gates::cry(a, x0, x1),
         [&](Program& p) { p.u3(a / 2, 0, 0, x1).cx(x0, x1).u3(-a / 2, 0, 0, x1).cx(x0, x1); });
    add2("crz", gates::crz(a, x0, x1), [&](Program& p) { p.u1(a / 2, x1).cx(x0, x1).u1(-a / 2, x1).cx(x0, x1); });
    add2("cp", gates::cp(b, x0, x1),
         [&](Program& p) { p.u1(b / 2, x0).cx(x0, x1).u1(-b / 2, x1).cx(x0, x1).u1(b / 2, x1); });
    add2("cu3", gates::cu3(a, b, c, x0, x1), [&](Program& p) {
      p.u1((c + b) / 2, x0).u1((c - b) / 2, x1).cx(x0, x1).u3(-a / 2, 0, -(b + c) / 2, x1).cx(x0, x1);
      p.u3(a / 2, b, 0, x1);
    });
  }

  // Three qubits, arguments in a scrambled order.
  {
    Program p(3);
    p.ccx(2, 0, 1);
    cases.push_back({"ccx(2,0,1)", gates::ccx(2, 0, 1), 3, p.matrix()});
  }
  {
    Program p(3);  // ccz = h t; ccx; h t (ctrl @ ctrl @ z with z = h x h)
    p.h(0).ccx(1, 2, 0).h(0);
    cases.push_back({"ccz(1,2,0)", gates::ccz(1, 2, 0), 3, p.matrix()});
  }
  {
    Program p(3);  // qelib1.inc: cswap a,b,c { cx c,b; ccx a,b,c; cx c,b; }
    p.cx(0, 2).ccx(1, 2, 0).cx(0, 2);
    cases.push_back({"cswap(1,2,0)", gates::cswap(1, 2, 0), 3, p.matrix()});
  }
  // Any number of controls: ctrl(k) @ x / z / p.
  {
    Program p(5);
    p.ctrl({0, 1, 3, 4}, U(pi, 0, pi), 2);
    cases.push_back({"mcx", gates::mcx({0, 1, 3, 4}, 2), 5, p.matrix()});
  }
  {
    Program p(4);
    p.ctrl({3, 1, 2}, U(0, 0, pi), 0);
    cases.push_back({"mcz", gates::mcz({3, 1, 2}, 0), 4, p.matrix()});
  }
  {
    Program p(4);
    p.ctrl({0, 2, 3}, U(0, 0, b), 1);
    cases.push_back({"mcp", gates::mcp(b, {0, 2, 3}, 1), 4, p.matrix()});
  }
  // negctrl @ g = x c; ctrl @ g; x c.
  {
    Program p(3);
    p.x(2).ctrl({0, 2}, U(a, b, c), 1).x(2);
    cases.push_back({"controlled(u, 0 on 1, 2 on 0)", gates::controlled(gates::u(a, b, c, 1), {{0, true}, {2, false}}),
                     3, p.matrix()});
  }
  {
    Program p(3);  // negctrl @ swap: x c; cswap; x c
    p.x(0).cx(2, 1).ccx(0, 1, 2).cx(2, 1).x(0);
    cases.push_back({"controlled(swap, 0 on 0)", gates::controlled(gates::swap(1, 2), {{0, false}}), 3, p.matrix()});
  }
  // A dense unitary: its own matrix with targets[0] the low bit of the matrix index.
  {
    Mat m(4, 4);
    m << 0, 0, 1, 0,  //
        kI, 0, 0, 0,  //
        0, 0, 0, -1,  //
        0, 1, 0, 0;
    // Targets {1, 0}: matrix bit 0 = qubit 1, bit 1 = qubit 0, so the circuit's basis index
    // q1 + 2 q0 is the matrix index with the bits swapped: conjugate by the swap.
    Program sw(2);
    sw.cx(0, 1).cx(1, 0).cx(0, 1);
    cases.push_back({"unitary{1,0}", gates::unitary(m, {1, 0}), 2, sw.matrix() * m * sw.matrix()});
  }
  return cases;
}

}  // namespace

TEST(GateMatrices, EveryFactoryMatchesItsOpenQasmDefinition) {
  for (const auto& c : factory_cases()) {
    SCOPED_TRACE(c.label);
    const Mat got = actual(c.gate, c.n);
    ASSERT_EQ(got.rows(), c.expected.rows());
    EXPECT_LE(diff(got, c.expected), kTol) << "got\n" << got << "\nexpected\n" << c.expected;
    EXPECT_LE(diff(embed(c.gate, c.n), c.expected), kTol);
  }
}

TEST(GateMatrices, TargetMatrixOfOneQubitKinds) {
  for (const auto& c : factory_cases()) {
    if (c.n != 1) continue;
    SCOPED_TRACE(c.label);
    EXPECT_LE(diff(target_matrix(c.gate), c.expected), kTol);
    EXPECT_LE(diff(Mat(one_qubit_matrix(c.gate.kind, c.gate.params)), c.expected), kTol);
  }
  Mat swap = Mat::Zero(4, 4);
  swap(0, 0) = swap(1, 2) = swap(2, 1) = swap(3, 3) = 1.0;
  EXPECT_EQ(target_matrix(gates::swap(0, 1)), swap);
  try {
    (void)target_matrix(gates::measure(0, 0));
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "target_matrix: 'measure' is not a unitary gate");
  }
  try {
    (void)one_qubit_matrix(GateKind::Swap, {});
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "one_qubit_matrix: gate 'swap' is not a one-qubit gate");
  }
}

TEST(GateMatrices, ChMatchesQelib1UpToPhase) {
  Program p(2);
  p.h(1).sdg(1).cx(0, 1).h(1).t(1).cx(0, 1).t(1).h(1).s(1).x(1).s(0);
  EXPECT_LE(diff(actual(gates::ch(0, 1), 2), std::exp(-kI * (pi / 4)) * p.matrix()), kTol);
}

// OpenQASM 3 defines u3(t, p, l) = gphase(-(p + l)/2) U(t, p, l): the same gate as qlasim's u3 up to
// that global phase (and u2 likewise).
TEST(GateMatrices, U3AndU2AgreeWithOpenQasm3UpToItsGlobalPhase) {
  const double t = 0.9, p = -0.4, l = 1.7;
  const Mat oq3_u3 = std::exp(-kI * ((p + l) / 2)) * U(t, p, l);
  EXPECT_LE(diff(actual(gates::u3(t, p, l, 0), 1), std::exp(kI * ((p + l) / 2)) * oq3_u3), kTol);
  EXPECT_LE(distance_up_to_phase(actual(gates::u2(p, l, 0), 1), std::exp(-kI * ((p + l) / 2)) * U(pi / 2, p, l)), kTol);
}

TEST(GateNames, AsOpenQasmNamesThem) {
  const std::vector<std::pair<Gate, std::string>> expected = {
      {gates::id(0), "id"},          {gates::x(0), "x"},
      {gates::y(0), "y"},            {gates::z(0), "z"},
      {gates::h(0), "h"},            {gates::s(0), "s"},
      {gates::sdg(0), "sdg"},        {gates::t(0), "t"},
      {gates::tdg(0), "tdg"},        {gates::sx(0), "sx"},
      {gates::sxdg(0), "sxdg"},      {gates::rx(1, 0), "rx"},
      {gates::ry(1, 0), "ry"},       {gates::rz(1, 0), "rz"},
      {gates::p(1, 0), "p"},         {gates::u1(1, 0), "p"},
      {gates::u(1, 2, 3, 0), "u"},   {gates::u3(1, 2, 3, 0), "u"},
      {gates::u2(1, 2, 0), "u2"},    {gates::cx(0, 1), "cx"},
      {gates::cy(0, 1), "cy"},       {gates::cz(0, 1), "cz"},
      {gates::ch(0, 1), "ch"},       {gates::cp(1, 0, 1), "cp"},
      {gates::crx(1, 0, 1), "crx"},  {gates::cry(1, 0, 1), "cry"},
      {gates::crz(1, 0, 1), "crz"},  {gates::cu3(1, 2, 3, 0, 1), "cu3"},
      {gates::swap(0, 1), "swap"},   {gates::ccx(0, 1, 2), "ccx"},
      {gates::ccz(0, 1, 2), "ccz"},  {gates::cswap(0, 1, 2), "cswap"},
      {gates::mcx({0, 1, 2}, 3), "mcx"}, {gates::mcz({0, 1, 2}, 3), "mcz"},
      {gates::mcp(1, {0, 1}, 3), "mcp"}, {gates::mcx({0}, 3), "cx"},
      {gates::mcx({0, 1}, 3), "ccx"},  {gates::unitary(Mat::Identity(2, 2), {0}), "unitary"},
      {gates::measure(0, 0), "measure"}, {gates::reset(0), "reset"},
      {gates::barrier({0, 1}), "barrier"},
  };
  for (const auto& [g, name] : expected) EXPECT_EQ(g.name(), name);
  // A |0> control is still a control: the name counts it.
  const Gate neg = gates::controlled(gates::x(1), {{0, false}});
  EXPECT_EQ(neg.name(), "cx");
  EXPECT_TRUE(neg.has_negated_controls());
  EXPECT_FALSE(gates::cx(0, 1).has_negated_controls());
}

TEST(GateNames, FactoriesBuildTheDocumentedStructure) {
  const Gate cx = gates::cx(3, 1);
  EXPECT_EQ(cx.kind, GateKind::X);
  EXPECT_EQ(cx.targets, std::vector<Qubit>{1});
  EXPECT_EQ(cx.controls, (std::vector<Control>{{3, true}}));
  EXPECT_EQ(cx.qubits(), (std::vector<Qubit>{1, 3}));
  EXPECT_EQ(cx.num_qubits(), 2u);
  const Gate cs = gates::cswap(2, 0, 1);
  EXPECT_EQ(cs.kind, GateKind::Swap);
  EXPECT_EQ(cs.targets, (std::vector<Qubit>{0, 1}));
  EXPECT_EQ(cs.controls, (std::vector<Control>{{2, true}}));
  const Gate m = gates::measure(4, 7);
  EXPECT_EQ(m.targets, std::vector<Qubit>{4});
  EXPECT_EQ(m.clbits, std::vector<int>{7});
  EXPECT_FALSE(m.is_unitary());
  EXPECT_FALSE(gates::reset(0).is_unitary());
  EXPECT_FALSE(gates::barrier({0}).is_unitary());
  EXPECT_TRUE(gates::u2(0, 0, 0).is_unitary());
  EXPECT_EQ(gates::cu3(1, 2, 3, 0, 1).params, (std::vector<double>{1, 2, 3}));
}

TEST(GateKinds, FactsAndNameLookup) {
  EXPECT_EQ(kind_num_params(GateKind::U), 3u);
  EXPECT_EQ(kind_num_params(GateKind::U2), 2u);
  EXPECT_EQ(kind_num_params(GateKind::RZ), 1u);
  EXPECT_EQ(kind_num_params(GateKind::H), 0u);
  EXPECT_EQ(kind_num_targets(GateKind::Swap), 2u);
  EXPECT_EQ(kind_num_targets(GateKind::X), 1u);
  EXPECT_EQ(kind_num_targets(GateKind::Unitary), 0u);
  for (GateKind k : {GateKind::I, GateKind::Z, GateKind::S, GateKind::Sdg, GateKind::T, GateKind::Tdg, GateKind::RZ,
                     GateKind::P})
    EXPECT_TRUE(kind_is_diagonal(k)) << kind_name(k);
  for (GateKind k : {GateKind::X, GateKind::Y, GateKind::H, GateKind::SX, GateKind::RX, GateKind::U, GateKind::Swap})
    EXPECT_FALSE(kind_is_diagonal(k)) << kind_name(k);
  EXPECT_EQ(kind_from_name("u1"), GateKind::P);
  EXPECT_EQ(kind_from_name("u3"), GateKind::U);
  EXPECT_EQ(kind_from_name("sxdg"), GateKind::SXdg);
  EXPECT_EQ(kind_from_name("swap"), GateKind::Swap);
  EXPECT_EQ(kind_from_name("cx"), std::nullopt);  // base names only
  EXPECT_EQ(kind_from_name("bogus"), std::nullopt);
  // Every base kind's name maps back to it.
  for (int k = 0; k <= static_cast<int>(GateKind::Barrier); ++k) {
    const auto kind = static_cast<GateKind>(k);
    EXPECT_EQ(kind_from_name(kind_name(kind)), kind) << kind_name(kind);
  }
}

// U * U^-1 = I for every factory (with controls, |0> controls and dense matrices), and the inverse
// keeps the targets and controls.
TEST(GateInverse, EveryGateTimesItsInverseIsIdentity) {
  for (const auto& c : factory_cases()) {
    SCOPED_TRACE(c.label);
    const Gate inv = inverse(c.gate);
    EXPECT_EQ(inv.targets, c.gate.targets);
    EXPECT_EQ(inv.controls, c.gate.controls);
    const Mat product = actual(c.gate, c.n) * actual(inv, c.n);
    EXPECT_LE(diff(product, Mat::Identity(product.rows(), product.cols())), kTol);
    // The inverse is exactly the adjoint, not only up to phase.
    EXPECT_LE(diff(actual(inv, c.n), actual(c.gate, c.n).adjoint()), kTol);
  }
}

TEST(GateInverse, NonUnitaryOpsHaveNone) {
  for (const Gate& g : {gates::measure(0, 0), gates::reset(1), gates::barrier({0})}) {
    try {
      (void)inverse(g);
      FAIL() << "no exception for " << g.name();
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()), "inverse: '" + g.name() + "' is not unitary and has no inverse");
    }
  }
}

TEST(GateEquality, ComparesMatricesByValue) {
  const Mat m = Mat::Identity(2, 2);
  EXPECT_EQ(gates::unitary(m, {0}), gates::unitary(m, {0}));
  EXPECT_NE(gates::unitary(m, {0}), gates::unitary(-m, {0}));
  EXPECT_NE(gates::unitary(m, {0}), gates::unitary(m, {1}));
  EXPECT_EQ(gates::rx(0.5, 2), gates::rx(0.5, 2));
  EXPECT_NE(gates::rx(0.5, 2), gates::rx(0.25, 2));
  EXPECT_NE(gates::cx(0, 1), gates::controlled(gates::x(1), {{0, false}}));
}
