#include "qla/compiler.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "circuit/error.hpp"
#include "circuit/stats.hpp"

namespace qlasim::qla {
namespace {

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void check_qubits(const char* where, int num_qubits) {
  if (num_qubits < 1 || num_qubits > kMaxRegisterQubits)
    throw InvalidArgument(std::string(where) + ": num_qubits is " + std::to_string(num_qubits) +
                          ", allowed 1.." + std::to_string(kMaxRegisterQubits));
}

void check_spec(const char* where, const IterationSpec& spec) {
  check_qubits(where, spec.num_qubits);
  const std::uint64_t actions = std::uint64_t{1} << spec.num_qubits;
  if (spec.action >= actions)
    throw InvalidArgument(std::string(where) + ": action is " + std::to_string(spec.action) + ", allowed 0.." +
                          std::to_string(actions - 1) + " for " + std::to_string(spec.num_qubits) + " qubits");
  if (spec.phase) {
    if (!std::isfinite(spec.phi))
      throw InvalidArgument(std::string(where) + ": phi is " + show(spec.phi) + ", allowed any finite angle (radians)");
    if (!std::isfinite(spec.varphi))
      throw InvalidArgument(std::string(where) + ": varphi is " + show(spec.varphi) +
                            ", allowed any finite angle (radians)");
  }
  if (spec.form != OracleForm::ExplicitX && spec.form != OracleForm::NegatedControls)
    throw InvalidArgument(std::string(where) + ": form is " + std::to_string(static_cast<int>(spec.form)) +
                          ", allowed ExplicitX or NegatedControls");
}

std::vector<Qubit> range_qubits(int first, int last) {  // first..last-1
  std::vector<Qubit> qs;
  for (Qubit q = first; q < last; ++q) qs.push_back(q);
  return qs;
}

// The phase flip of |1...1> over qubits 0..n-1: z, cz, ccz, mcz (targets qubit n-1), or the
// multi-controlled phase p(angle) when `phase` is set.
Gate all_ones_phase(int n, bool phase, double angle) {
  const std::vector<Qubit> controls = range_qubits(0, n - 1);
  if (phase) return gates::mcp(angle, controls, n - 1);
  return gates::mcz(controls, n - 1);
}

bool bit(std::uint64_t a, int q) { return ((a >> q) & 1U) != 0; }

void append_oracle(Circuit& out, const IterationSpec& spec) {
  const int n = spec.num_qubits;
  if (spec.form == OracleForm::ExplicitX) {
    for (Qubit q = 0; q < n; ++q)
      if (!bit(spec.action, q)) out.append(gates::x(q));
    out.append(all_ones_phase(n, spec.phase, spec.phi));
    for (Qubit q = 0; q < n; ++q)
      if (!bit(spec.action, q)) out.append(gates::x(q));
    return;
  }
  // NegatedControls: the phase gate is symmetric in its qubits, so the target is the highest qubit
  // where a has a 1 bit and every other qubit is a control on |a_q>. Only for a = 0 is there no
  // such qubit: then qubit n-1 is the target, conjugated by X.
  Qubit target = -1;
  for (Qubit q = n - 1; q >= 0; --q)
    if (bit(spec.action, q)) {
      target = q;
      break;
    }
  const bool flip_target = target < 0;
  if (flip_target) target = n - 1;
  Gate g = spec.phase ? gates::p(spec.phi, target) : gates::z(target);
  std::vector<Control> controls;
  for (Qubit q = 0; q < n; ++q)
    if (q != target) controls.push_back({q, bit(spec.action, q)});
  g = gates::controlled(g, controls);
  if (flip_target) out.append(gates::x(target));
  out.append(g);
  if (flip_target) out.append(gates::x(target));
}

void append_diffusion(Circuit& out, const IterationSpec& spec) {
  const int n = spec.num_qubits;
  for (Qubit q = 0; q < n; ++q) out.append(gates::h(q));
  for (Qubit q = 0; q < n; ++q) out.append(gates::x(q));
  out.append(all_ones_phase(n, spec.phase, spec.varphi));
  for (Qubit q = 0; q < n; ++q) out.append(gates::x(q));
  for (Qubit q = 0; q < n; ++q) out.append(gates::h(q));
  // The gates give H X (I - (1 - e^{i varphi})|0><0|) X H = I - (1 - e^{i varphi})|a0><a0|, the
  // negative of the diffusion (1 - e^{i varphi})|a0><a0| - I (for varphi = pi: 2|a0><a0| - I).
  // The factor -1 = e^{i pi} goes into the circuit's global phase, so the iteration is exact.
  out.add_global_phase(std::numbers::pi);
}

}  // namespace

int register_qubits(std::uint64_t actions) {
  constexpr std::uint64_t kMaxActions = std::uint64_t{1} << kMaxRegisterQubits;
  if (actions < 2 || actions > kMaxActions)
    throw InvalidArgument("register_qubits: actions is " + std::to_string(actions) + ", allowed 2.." +
                          std::to_string(kMaxActions));
  int n = 0;
  while ((std::uint64_t{1} << n) < actions) ++n;
  return n;
}

IterationSpec register_spec(std::uint64_t actions, std::uint64_t mark, int iterations, std::optional<double> phi,
                            std::optional<double> varphi, OracleForm form) {
  constexpr std::uint64_t kMaxActions = std::uint64_t{1} << kMaxRegisterQubits;
  if (actions < 2 || actions > kMaxActions)
    throw InvalidArgument("actions is " + std::to_string(actions) + ", allowed 2.." + std::to_string(kMaxActions));
  if (mark >= actions)
    throw InvalidArgument("mark is " + std::to_string(mark) + ", allowed 0.." + std::to_string(actions - 1) + " for " +
                          std::to_string(actions) + " actions");
  if (iterations < 0) throw InvalidArgument("iterations is " + std::to_string(iterations) + ", allowed 0 or more");
  IterationSpec spec;
  spec.num_qubits = register_qubits(actions);
  spec.action = mark;
  if (phi) {
    spec.phase = true;
    spec.phi = *phi;
    spec.varphi = varphi ? *varphi : *phi;
  } else if (varphi) {
    throw InvalidArgument("varphi is given without phi; a phase-generalised update needs phi");
  }
  spec.form = form;
  return spec;
}

Circuit preparation(int num_qubits) {
  check_qubits("preparation", num_qubits);
  Circuit c(num_qubits);
  for (Qubit q = 0; q < num_qubits; ++q) c.append(gates::h(q));
  return c;
}

void append_iteration(Circuit& out, const IterationSpec& spec) {
  check_spec("append_iteration", spec);
  if (out.num_qubits() < spec.num_qubits)
    throw InvalidArgument("append_iteration: the circuit has " + std::to_string(out.num_qubits()) +
                          " qubits, the register needs " + std::to_string(spec.num_qubits));
  append_oracle(out, spec);
  append_diffusion(out, spec);
}

Circuit iterations(const IterationSpec& spec, int count) {
  check_spec("iterations", spec);
  if (count < 0) throw InvalidArgument("iterations: count is " + std::to_string(count) + ", allowed 0 or more");
  // At most 2n X + 1 phase gate in the oracle, 4n + 1 gates in the diffusion.
  const auto per_iteration = static_cast<std::size_t>(6 * spec.num_qubits + 2);
  if (static_cast<std::size_t>(count) > kMaxCompiledOps / per_iteration)
    throw ResourceLimit("iterations: count is " + std::to_string(count) + ", allowed at most " +
                        std::to_string(kMaxCompiledOps / per_iteration) + " for " + std::to_string(spec.num_qubits) +
                        " qubits (" + std::to_string(kMaxCompiledOps) + " gates)");
  Circuit c(spec.num_qubits);
  for (int i = 0; i < count; ++i) append_iteration(c, spec);
  return c;
}

Circuit register_circuit(const IterationSpec& spec, int count) {
  check_spec("register_circuit", spec);
  if (count < 0)
    throw InvalidArgument("register_circuit: count is " + std::to_string(count) + ", allowed 0 or more");
  Circuit c = preparation(spec.num_qubits);
  c.compose(iterations(spec, count));
  return c;
}

CompiledRegister compile_register(const IterationSpec& spec, int count, Basis basis) {
  check_spec("compile_register", spec);
  if (count < 0)
    throw InvalidArgument("compile_register: count is " + std::to_string(count) + ", allowed 0 or more");
  const DecomposeResult prep = decompose(preparation(spec.num_qubits), basis);
  const DecomposeResult update = decompose(iterations(spec, count), basis);
  CompiledRegister r{Circuit(update.circuit.num_qubits()), prep.circuit.size(), update.ancillas, update.method};
  r.circuit.compose(prep.circuit);
  r.circuit.compose(update.circuit);
  return r;
}

BasisCounts count_in_basis(const Circuit& circuit, Basis basis) {
  const DecomposeResult d = decompose(circuit, basis);
  BasisCounts c;
  c.basis = basis;
  c.gates = count_ops(d.circuit);
  c.total = gate_count(d.circuit);
  c.two_qubit = two_qubit_count(d.circuit);
  c.depth = depth(d.circuit);
  if (basis == Basis::CliffordT) {
    std::size_t t = 0;
    for (const char* name : {"t", "tdg"}) {
      const auto it = c.gates.find(name);
      if (it != c.gates.end()) t += it->second;
    }
    c.t_count = t;
  }
  c.ancillas = d.ancillas;
  c.method = d.method;
  return c;
}

BasisCounts update_counts(const IterationSpec& spec, int count, Basis basis) {
  return count_in_basis(iterations(spec, count), basis);
}

double parse_angle(std::string_view text) {
  auto fail = [&]() -> double {
    throw InvalidArgument("angle: '" + std::string(text) +
                          "' is not an angle, allowed a finite decimal in radians or a multiple of pi such as "
                          "pi, -pi/2, 2pi/3, 3*pi/4");
  };
  auto number = [&](std::string_view s, double& out) {
    if (s.empty()) return false;
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, out);
    return ec == std::errc() && ptr == end && std::isfinite(out);
  };
  std::string_view s = text;
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  const auto p = s.find("pi");
  if (p == std::string_view::npos) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    double v = 0;
    if (!number(s, v)) fail();
    return v;
  }
  // [sign][factor[*]]pi[/divisor]
  std::string_view head = s.substr(0, p), tail = s.substr(p + 2);
  double sign = 1;
  if (!head.empty() && (head.front() == '-' || head.front() == '+')) {
    sign = head.front() == '-' ? -1 : 1;
    head.remove_prefix(1);
  }
  if (!head.empty() && head.back() == '*') {
    head.remove_suffix(1);
    if (head.empty()) fail();
  }
  double factor = 1;
  if (!head.empty() && !number(head, factor)) fail();
  double divisor = 1;
  if (!tail.empty()) {
    if (tail.front() != '/') fail();
    tail.remove_prefix(1);
    if (!number(tail, divisor) || divisor == 0) fail();
  }
  return sign * factor * std::numbers::pi / divisor;
}

}  // namespace qlasim::qla
