#include "circuit/gate.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include "circuit/error.hpp"

namespace qlasim {
namespace {

using std::numbers::pi;
constexpr cplx I1{0.0, 1.0};

struct KindInfo {
  GateKind kind;
  std::string_view name;
  std::size_t params;
  std::size_t targets;  // 0 = any
  bool diagonal;
};

constexpr std::array<KindInfo, 22> kKinds{{
    {GateKind::I, "id", 0, 1, true},      {GateKind::X, "x", 0, 1, false},
    {GateKind::Y, "y", 0, 1, false},      {GateKind::Z, "z", 0, 1, true},
    {GateKind::H, "h", 0, 1, false},      {GateKind::S, "s", 0, 1, true},
    {GateKind::Sdg, "sdg", 0, 1, true},   {GateKind::T, "t", 0, 1, true},
    {GateKind::Tdg, "tdg", 0, 1, true},   {GateKind::SX, "sx", 0, 1, false},
    {GateKind::SXdg, "sxdg", 0, 1, false}, {GateKind::RX, "rx", 1, 1, false},
    {GateKind::RY, "ry", 1, 1, false},    {GateKind::RZ, "rz", 1, 1, true},
    {GateKind::P, "p", 1, 1, true},       {GateKind::U, "u", 3, 1, false},
    {GateKind::U2, "u2", 2, 1, false},    {GateKind::Swap, "swap", 0, 2, false},
    {GateKind::Unitary, "unitary", 0, 0, false}, {GateKind::Measure, "measure", 0, 0, false},
    {GateKind::Reset, "reset", 0, 0, false}, {GateKind::Barrier, "barrier", 0, 0, false},
}};

const KindInfo& info(GateKind kind) noexcept { return kKinds[static_cast<std::size_t>(kind)]; }

Gate make(GateKind kind, std::vector<Qubit> targets, std::vector<double> params = {},
          std::vector<Control> controls = {}) {
  Gate g;
  g.kind = kind;
  g.targets = std::move(targets);
  g.params = std::move(params);
  g.controls = std::move(controls);
  return g;
}

std::vector<Control> on_one(const std::vector<Qubit>& qs) {
  std::vector<Control> cs;
  cs.reserve(qs.size());
  for (Qubit q : qs) cs.push_back({q, true});
  return cs;
}

// e^{i(phi+lambda)} as e^{i phi} e^{i lambda}: phi + lambda may overflow (1e308 + 1e308) where
// each factor is exact.
Eigen::Matrix2cd u3_matrix(double theta, double phi, double lambda) {
  const double c = std::cos(theta / 2), s = std::sin(theta / 2);
  const cplx ep = std::exp(I1 * phi), el = std::exp(I1 * lambda);
  Eigen::Matrix2cd m;
  m << c, -el * s, ep * s, ep * el * c;
  return m;
}

constexpr double kExactSumBound = 1024.0;  // below it, phases add as plain doubles

}  // namespace

double reduce_angle(double x) noexcept {
  if (std::abs(x) <= pi) return x;
  if (std::abs(x) <= kExactSumBound) return std::remainder(x, 2 * pi);
  if (!std::isfinite(x)) return x;
  return std::atan2(std::sin(x), std::cos(x));
}

double add_angles(double a, double b) noexcept {
  if (std::abs(a) <= kExactSumBound && std::abs(b) <= kExactSumBound) return a + b;
  return reduce_angle(reduce_angle(a) + reduce_angle(b));
}

std::string_view kind_name(GateKind kind) noexcept { return info(kind).name; }
std::size_t kind_num_params(GateKind kind) noexcept { return info(kind).params; }
std::size_t kind_num_targets(GateKind kind) noexcept { return info(kind).targets; }
bool kind_is_diagonal(GateKind kind) noexcept { return info(kind).diagonal; }

std::optional<GateKind> kind_from_name(std::string_view name) noexcept {
  if (name == "u1") return GateKind::P;
  if (name == "u3") return GateKind::U;
  for (const auto& k : kKinds)
    if (k.name == name) return k.kind;
  return std::nullopt;
}

std::vector<Qubit> Gate::qubits() const {
  std::vector<Qubit> qs = targets;
  for (const auto& c : controls) qs.push_back(c.qubit);
  return qs;
}

bool Gate::has_negated_controls() const noexcept {
  for (const auto& c : controls)
    if (!c.value) return true;
  return false;
}

std::string Gate::name() const {
  const std::string base(kind_name(kind));
  const std::size_t c = controls.size();
  if (c == 0 || !is_unitary()) return base;
  if (kind == GateKind::U && c == 1) return "cu3";
  if (c == 1) return "c" + base;
  if (c == 2 && (kind == GateKind::X || kind == GateKind::Z)) return "cc" + base;
  return "mc" + base;
}

bool Gate::operator==(const Gate& o) const {
  if (kind != o.kind || targets != o.targets || controls != o.controls || params != o.params ||
      clbits != o.clbits || condition != o.condition)
    return false;
  if (kind != GateKind::Unitary) return true;
  if (!matrix || !o.matrix) return matrix == o.matrix;
  return *matrix == *o.matrix;
}

Eigen::Matrix2cd one_qubit_matrix(GateKind kind, const std::vector<double>& p) {
  Eigen::Matrix2cd m;
  const double r = std::sqrt(0.5);
  switch (kind) {
    case GateKind::I: m << 1, 0, 0, 1; break;
    case GateKind::X: m << 0, 1, 1, 0; break;
    case GateKind::Y: m << 0, -I1, I1, 0; break;
    case GateKind::Z: m << 1, 0, 0, -1; break;
    case GateKind::H: m << r, r, r, -r; break;
    case GateKind::S: m << 1, 0, 0, I1; break;
    case GateKind::Sdg: m << 1, 0, 0, -I1; break;
    case GateKind::T: m << 1, 0, 0, std::exp(I1 * (pi / 4)); break;
    case GateKind::Tdg: m << 1, 0, 0, std::exp(-I1 * (pi / 4)); break;
    case GateKind::SX: m << cplx(0.5, 0.5), cplx(0.5, -0.5), cplx(0.5, -0.5), cplx(0.5, 0.5); break;
    case GateKind::SXdg: m << cplx(0.5, -0.5), cplx(0.5, 0.5), cplx(0.5, 0.5), cplx(0.5, -0.5); break;
    case GateKind::RX: {
      const double c = std::cos(p.at(0) / 2), s = std::sin(p.at(0) / 2);
      m << c, -I1 * s, -I1 * s, c;
      break;
    }
    case GateKind::RY: {
      const double c = std::cos(p.at(0) / 2), s = std::sin(p.at(0) / 2);
      m << c, -s, s, c;
      break;
    }
    case GateKind::RZ: m << std::exp(-I1 * (p.at(0) / 2)), 0, 0, std::exp(I1 * (p.at(0) / 2)); break;
    case GateKind::P: m << 1, 0, 0, std::exp(I1 * p.at(0)); break;
    case GateKind::U: m = u3_matrix(p.at(0), p.at(1), p.at(2)); break;
    case GateKind::U2: m = u3_matrix(pi / 2, p.at(0), p.at(1)); break;
    default:
      throw InvalidArgument("one_qubit_matrix: gate '" + std::string(kind_name(kind)) +
                            "' is not a one-qubit gate");
  }
  return m;
}

Eigen::MatrixXcd target_matrix(const Gate& g) {
  switch (g.kind) {
    case GateKind::Swap: {
      Eigen::MatrixXcd m = Eigen::MatrixXcd::Zero(4, 4);
      m(0, 0) = m(1, 2) = m(2, 1) = m(3, 3) = 1;
      return m;
    }
    case GateKind::Unitary:
      if (!g.matrix) throw InvalidArgument("target_matrix: unitary gate has no matrix");
      return *g.matrix;
    case GateKind::Measure:
    case GateKind::Reset:
    case GateKind::Barrier:
      throw InvalidArgument("target_matrix: '" + g.name() + "' is not a unitary gate");
    default:
      return one_qubit_matrix(g.kind, g.params);
  }
}

Gate inverse(const Gate& g) {
  Gate r = g;
  switch (g.kind) {
    case GateKind::I: case GateKind::X: case GateKind::Y: case GateKind::Z:
    case GateKind::H: case GateKind::Swap:
      break;
    case GateKind::S: r.kind = GateKind::Sdg; break;
    case GateKind::Sdg: r.kind = GateKind::S; break;
    case GateKind::T: r.kind = GateKind::Tdg; break;
    case GateKind::Tdg: r.kind = GateKind::T; break;
    case GateKind::SX: r.kind = GateKind::SXdg; break;
    case GateKind::SXdg: r.kind = GateKind::SX; break;
    case GateKind::RX: case GateKind::RY: case GateKind::RZ: case GateKind::P:
      r.params[0] = -g.params.at(0);
      break;
    case GateKind::U:
      r.params = {-g.params.at(0), -g.params.at(2), -g.params.at(1)};
      break;
    case GateKind::U2:
      r.kind = GateKind::U;
      r.params = {-pi / 2, -g.params.at(1), -g.params.at(0)};
      break;
    case GateKind::Unitary:
      r.matrix = std::make_shared<const Eigen::MatrixXcd>(g.matrix->adjoint());
      break;
    case GateKind::Measure: case GateKind::Reset: case GateKind::Barrier:
      throw InvalidArgument("inverse: '" + g.name() + "' is not unitary and has no inverse");
  }
  return r;
}

namespace gates {
Gate id(Qubit q) { return make(GateKind::I, {q}); }
Gate x(Qubit q) { return make(GateKind::X, {q}); }
Gate y(Qubit q) { return make(GateKind::Y, {q}); }
Gate z(Qubit q) { return make(GateKind::Z, {q}); }
Gate h(Qubit q) { return make(GateKind::H, {q}); }
Gate s(Qubit q) { return make(GateKind::S, {q}); }
Gate sdg(Qubit q) { return make(GateKind::Sdg, {q}); }
Gate t(Qubit q) { return make(GateKind::T, {q}); }
Gate tdg(Qubit q) { return make(GateKind::Tdg, {q}); }
Gate sx(Qubit q) { return make(GateKind::SX, {q}); }
Gate sxdg(Qubit q) { return make(GateKind::SXdg, {q}); }
Gate rx(double theta, Qubit q) { return make(GateKind::RX, {q}, {theta}); }
Gate ry(double theta, Qubit q) { return make(GateKind::RY, {q}, {theta}); }
Gate rz(double theta, Qubit q) { return make(GateKind::RZ, {q}, {theta}); }
Gate p(double lambda, Qubit q) { return make(GateKind::P, {q}, {lambda}); }
Gate u1(double lambda, Qubit q) { return p(lambda, q); }
Gate u(double theta, double phi, double lambda, Qubit q) {
  return make(GateKind::U, {q}, {theta, phi, lambda});
}
Gate u3(double theta, double phi, double lambda, Qubit q) { return u(theta, phi, lambda, q); }
Gate u2(double phi, double lambda, Qubit q) { return make(GateKind::U2, {q}, {phi, lambda}); }
Gate cx(Qubit c, Qubit t) { return make(GateKind::X, {t}, {}, {{c, true}}); }
Gate cy(Qubit c, Qubit t) { return make(GateKind::Y, {t}, {}, {{c, true}}); }
Gate cz(Qubit c, Qubit t) { return make(GateKind::Z, {t}, {}, {{c, true}}); }
Gate ch(Qubit c, Qubit t) { return make(GateKind::H, {t}, {}, {{c, true}}); }
Gate cp(double lambda, Qubit c, Qubit t) { return make(GateKind::P, {t}, {lambda}, {{c, true}}); }
Gate crx(double theta, Qubit c, Qubit t) { return make(GateKind::RX, {t}, {theta}, {{c, true}}); }
Gate cry(double theta, Qubit c, Qubit t) { return make(GateKind::RY, {t}, {theta}, {{c, true}}); }
Gate crz(double theta, Qubit c, Qubit t) { return make(GateKind::RZ, {t}, {theta}, {{c, true}}); }
Gate cu3(double theta, double phi, double lambda, Qubit c, Qubit t) {
  return make(GateKind::U, {t}, {theta, phi, lambda}, {{c, true}});
}
Gate swap(Qubit a, Qubit b) { return make(GateKind::Swap, {a, b}); }
Gate ccx(Qubit c0, Qubit c1, Qubit t) { return make(GateKind::X, {t}, {}, {{c0, true}, {c1, true}}); }
Gate ccz(Qubit c0, Qubit c1, Qubit t) { return make(GateKind::Z, {t}, {}, {{c0, true}, {c1, true}}); }
Gate cswap(Qubit c, Qubit a, Qubit b) { return make(GateKind::Swap, {a, b}, {}, {{c, true}}); }
Gate mcx(std::vector<Qubit> controls, Qubit t) { return make(GateKind::X, {t}, {}, on_one(controls)); }
Gate mcz(std::vector<Qubit> controls, Qubit t) { return make(GateKind::Z, {t}, {}, on_one(controls)); }
Gate mcp(double lambda, std::vector<Qubit> controls, Qubit t) {
  return make(GateKind::P, {t}, {lambda}, on_one(controls));
}
Gate controlled(Gate base, std::vector<Control> controls) {
  for (const auto& c : controls) base.controls.push_back(c);
  return base;
}
Gate unitary(Eigen::MatrixXcd matrix, std::vector<Qubit> targets) {
  Gate g = make(GateKind::Unitary, std::move(targets));
  g.matrix = std::make_shared<const Eigen::MatrixXcd>(std::move(matrix));
  return g;
}
Gate measure(Qubit q, int clbit) {
  Gate g = make(GateKind::Measure, {q});
  g.clbits = {clbit};
  return g;
}
Gate reset(Qubit q) { return make(GateKind::Reset, {q}); }
Gate barrier(std::vector<Qubit> qubits) { return make(GateKind::Barrier, std::move(qubits)); }
}  // namespace gates

}  // namespace qlasim
