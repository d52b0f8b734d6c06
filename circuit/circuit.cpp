#include "circuit/circuit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

#include "circuit/error.hpp"

namespace qlasim {
namespace {

[[noreturn]] void fail(const Gate& g, const std::string& argument, const std::string& what) {
  throw InvalidArgument("append: gate '" + g.name() + "' " + argument + ": " + what);
}

std::string range(int n) { return n == 0 ? std::string("none (the circuit has none)") : "0.." + std::to_string(n - 1); }

}  // namespace

Circuit::Circuit(int num_qubits, int num_clbits) : num_qubits_(num_qubits), num_clbits_(num_clbits) {
  if (num_qubits < 0 || num_qubits > kMaxQubits)
    throw InvalidArgument("Circuit: num_qubits is " + std::to_string(num_qubits) + ", allowed 0.." +
                          std::to_string(kMaxQubits));
  if (num_clbits < 0 || num_clbits > kMaxClbits)
    throw InvalidArgument("Circuit: num_clbits is " + std::to_string(num_clbits) + ", allowed 0.." +
                          std::to_string(kMaxClbits));
}

void Circuit::validate(const Gate& g) const {
  const std::size_t want_targets = kind_num_targets(g.kind);
  if (want_targets != 0 && g.targets.size() != want_targets)
    fail(g, "targets", "got " + std::to_string(g.targets.size()) + " target qubits, needs " +
                           std::to_string(want_targets));
  if (g.targets.empty() && g.kind != GateKind::Barrier) fail(g, "targets", "no target qubit given");
  if (g.params.size() != kind_num_params(g.kind))
    fail(g, "params", "got " + std::to_string(g.params.size()) + " parameters, needs " +
                          std::to_string(kind_num_params(g.kind)));
  for (std::size_t i = 0; i < g.params.size(); ++i)
    if (!std::isfinite(g.params[i])) {
      std::ostringstream v;
      v << g.params[i];
      fail(g, "parameter " + std::to_string(i), "value " + v.str() + " is not finite");
    }
  if (!g.is_unitary() && !g.controls.empty())
    fail(g, "controls", "a " + g.name() + " cannot be controlled");

  std::vector<Qubit> seen;
  auto check_qubit = [&](Qubit q, const char* role) {
    if (q < 0 || q >= num_qubits_)
      fail(g, role, "qubit " + std::to_string(q) + " is out of range, allowed " + range(num_qubits_));
    if (std::find(seen.begin(), seen.end(), q) != seen.end())
      fail(g, role, "qubit " + std::to_string(q) + " appears more than once in one operation");
    seen.push_back(q);
  };
  for (Qubit q : g.targets) check_qubit(q, "target");
  for (const auto& c : g.controls) check_qubit(c.qubit, "control");

  if (g.kind == GateKind::Measure) {
    if (g.clbits.size() != g.targets.size())
      fail(g, "clbits", "got " + std::to_string(g.clbits.size()) + " classical bits for " +
                            std::to_string(g.targets.size()) + " qubits");
    for (int b : g.clbits)
      if (b < 0 || b >= num_clbits_)
        fail(g, "clbit", "classical bit " + std::to_string(b) + " is out of range, allowed " + range(num_clbits_));
  } else if (!g.clbits.empty()) {
    fail(g, "clbits", "only measure writes classical bits");
  }

  if (g.kind == GateKind::Unitary) {
    if (!g.matrix) fail(g, "matrix", "no matrix given");
    const auto k = static_cast<int>(g.targets.size());
    if (k > kMaxUnitaryQubits)
      fail(g, "targets", std::to_string(k) + " target qubits, allowed at most " + std::to_string(kMaxUnitaryQubits));
    const Eigen::Index dim = Eigen::Index{1} << k;
    if (g.matrix->rows() != dim || g.matrix->cols() != dim)
      fail(g, "matrix", "is " + std::to_string(g.matrix->rows()) + "x" + std::to_string(g.matrix->cols()) +
                            ", needs " + std::to_string(dim) + "x" + std::to_string(dim) + " for " +
                            std::to_string(k) + " target qubits");
    if (!g.matrix->allFinite()) fail(g, "matrix", "has a non-finite entry");
    const double err = (g.matrix->adjoint() * *g.matrix - Eigen::MatrixXcd::Identity(dim, dim)).cwiseAbs().maxCoeff();
    if (err > kUnitaryTolerance) {
      std::ostringstream v;
      v << err;
      fail(g, "matrix", "is not unitary: max |U^dagger U - I| = " + v.str() + ", allowed " + "1e-09");
    }
  } else if (g.matrix) {
    fail(g, "matrix", "only a unitary gate carries a matrix");
  }

  if (g.condition) {
    const auto& c = *g.condition;
    if (c.size < 1 || c.size > 64)
      fail(g, "condition", "width " + std::to_string(c.size) + " is not allowed, needs 1..64 classical bits");
    if (c.first < 0 || std::int64_t{c.first} + c.size > num_clbits_)
      fail(g, "condition", "classical bits " + std::to_string(c.first) + ".." + std::to_string(std::int64_t{c.first} + c.size - 1) +
                               " are out of range, allowed " + range(num_clbits_));
    if (c.size < 64 && (c.value >> c.size) != 0)
      fail(g, "condition", "value " + std::to_string(c.value) + " does not fit in " + std::to_string(c.size) + " bits");
  }
}

Circuit& Circuit::append(Gate g) {
  if (g.kind == GateKind::Barrier && g.targets.empty()) {
    for (Qubit q = 0; q < num_qubits_; ++q) g.targets.push_back(q);
  }
  validate(g);
  ops_.push_back(std::move(g));
  return *this;
}

Circuit& Circuit::compose(const Circuit& other) {
  std::vector<Qubit> identity(static_cast<std::size_t>(other.num_qubits()));
  for (std::size_t i = 0; i < identity.size(); ++i) identity[i] = static_cast<Qubit>(i);
  return compose(other, identity);
}

Circuit& Circuit::compose(const Circuit& other, const std::vector<Qubit>& map) {
  if (map.size() != static_cast<std::size_t>(other.num_qubits()))
    throw InvalidArgument("compose: qubit map has " + std::to_string(map.size()) + " entries, the circuit has " +
                          std::to_string(other.num_qubits()) + " qubits");
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (map[i] < 0 || map[i] >= num_qubits_)
      throw InvalidArgument("compose: qubit map entry " + std::to_string(i) + " is " + std::to_string(map[i]) +
                            ", allowed " + range(num_qubits_));
    for (std::size_t j = 0; j < i; ++j)
      if (map[j] == map[i])
        throw InvalidArgument("compose: qubit map sends qubits " + std::to_string(j) + " and " + std::to_string(i) +
                              " both to qubit " + std::to_string(map[i]));
  }
  if (other.num_clbits() > num_clbits_)
    throw InvalidArgument("compose: the appended circuit has " + std::to_string(other.num_clbits()) +
                          " classical bits, allowed at most " + std::to_string(num_clbits_));
  std::vector<Gate> added;
  added.reserve(other.size());
  for (Gate g : other.ops()) {
    for (auto& t : g.targets) t = map[static_cast<std::size_t>(t)];
    for (auto& c : g.controls) c.qubit = map[static_cast<std::size_t>(c.qubit)];
    validate(g);
    added.push_back(std::move(g));
  }
  ops_.insert(ops_.end(), std::make_move_iterator(added.begin()), std::make_move_iterator(added.end()));
  global_phase_ = add_angles(global_phase_, other.global_phase());
  return *this;
}

void Circuit::add_global_phase(double phase) {
  if (!std::isfinite(phase)) throw InvalidArgument("add_global_phase: phase is not finite");
  global_phase_ = add_angles(global_phase_, phase);  // reduced modulo 2 pi once large: never overflows
}

bool Circuit::is_unitary() const noexcept {
  return std::all_of(ops_.begin(), ops_.end(), [](const Gate& g) {
    return g.kind != GateKind::Measure && g.kind != GateKind::Reset && !g.condition;
  });
}

Circuit Circuit::inverse() const {
  if (!is_unitary())
    throw InvalidArgument("inverse: the circuit measures, resets or is classically conditioned; only unitary circuits invert");
  Circuit r(num_qubits_, num_clbits_);
  r.ops_.reserve(ops_.size());
  for (auto it = ops_.rbegin(); it != ops_.rend(); ++it)
    r.ops_.push_back(it->kind == GateKind::Barrier ? *it : qlasim::inverse(*it));
  r.global_phase_ = -global_phase_;
  return r;
}

}  // namespace qlasim
