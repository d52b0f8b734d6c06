// qlasim compile / stats: one action register's circuit and the gate counts of one update.
//
// compile: the preparation layer plus L iterations on the marked action, in a gate basis, as text
// (one gate per line) or OpenQASM. stats: the counts of exactly those L iterations (preparation
// excluded) in one basis or in all three.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "circuit/error.hpp"
#include "circuit/passes/decompose.hpp"
#include "circuit/qasm/qasm.hpp"
#include "qla/compiler.hpp"
#include "tools/commands.hpp"

namespace qlasim::cli {
namespace {

struct CompileOptions {
  std::uint64_t actions = 4;
  std::uint64_t mark = 0;
  int iterations = 1;
  std::string phase;   // empty = plain Grover
  std::string varphi;  // empty = same as phase
  std::string form = "x";
  std::string format = "text";
  std::string basis;  // empty: native for compile, all three for stats
  bool json = false;
};

void add_register_options(CLI::App* cmd, CompileOptions& o) {
  cmd->add_option("--actions", o.actions, "Number of actions; the register has ceil(log2(actions)) qubits")
      ->capture_default_str()
      ->check(not_negative("2..65536"));
  cmd->add_option("--mark", o.mark, "The marked (reinforced) action, 0..actions-1")
      ->required()
      ->check(not_negative("0..actions-1"));
  cmd->add_option("--iterations", o.iterations, "Grover iterations L of the update (0 or more)")->capture_default_str();
  auto* phase = cmd->add_option("--phase", o.phase,
                                "Phase-generalised iteration: oracle phase phi in radians (e.g. 1.2, pi/2, 2pi/3); "
                                "pi is plain Grover")
                    ->check(not_empty("an angle in radians (e.g. 1.2, pi/2); leave the option out for plain Grover"));
  cmd->add_option("--varphi", o.varphi, "Diffusion phase varphi (default: the same as --phase)")
      ->needs(phase)
      ->check(not_empty("an angle in radians (e.g. 1.2, pi/2); leave the option out to use --phase"));
  cmd->add_option("--form", o.form, "Oracle form: x (X gates around the phase gate) or negctrl (controls on |0>)")
      ->check(CLI::IsMember({"x", "negctrl"}))
      ->capture_default_str();
}

qla::IterationSpec spec_from(const CompileOptions& o) {
  std::optional<double> phi, varphi;
  if (!o.phase.empty()) phi = qla::parse_angle(o.phase);
  if (!o.varphi.empty()) varphi = qla::parse_angle(o.varphi);
  return qla::register_spec(o.actions, o.mark, o.iterations, phi, varphi,
                            o.form == "negctrl" ? qla::OracleForm::NegatedControls : qla::OracleForm::ExplicitX);
}

// A readable angle: a small pi fraction when it is one, else 12 significant digits.
std::string angle_text(double v) {
  if (v == 0) return "0";  // -0 too
  for (int den = 1; den <= 16; ++den) {
    const double num = v * den / std::numbers::pi;
    const double r = std::round(num);
    if (r != 0 && std::abs(num - r) < 1e-12 && std::abs(r) < 1000) {
      const auto k = static_cast<long>(r);
      std::string s = (k == 1 ? "" : k == -1 ? "-" : std::to_string(k) + "*") + std::string("pi");
      return den == 1 ? s : s + "/" + std::to_string(den);
    }
  }
  std::ostringstream s;
  s << std::setprecision(12) << v;
  return s.str();
}

// One gate per line: name(params) then its controls (~ marks a control on |0>) and targets.
std::string to_text(const Circuit& c, std::size_t preparation_ops, const std::string& header) {
  std::ostringstream out;
  out << header;
  out << "# " << c.num_qubits() << (c.num_qubits() == 1 ? " qubit, " : " qubits, ") << c.size()
      << (c.size() == 1 ? " gate" : " gates") << ", global phase " << angle_text(reduce_angle(c.global_phase())) << "\n";
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i == 0 && preparation_ops > 0) out << "# preparation\n";
    if (i == preparation_ops) out << "# update\n";
    const Gate& g = c.ops()[i];
    std::string line = g.name();
    if (!g.params.empty()) {
      line += "(";
      for (std::size_t k = 0; k < g.params.size(); ++k) line += (k ? ", " : "") + angle_text(g.params[k]);
      line += ")";
    }
    std::string args;
    for (const auto& ctl : g.controls) args += (args.empty() ? " " : ", ") + std::string(ctl.value ? "" : "~") +
                                               "q[" + std::to_string(ctl.qubit) + "]";
    for (Qubit q : g.targets) args += (args.empty() ? " " : ", ") + std::string("q[") + std::to_string(q) + "]";
    out << line << args << "\n";
  }
  return out.str();
}

std::string describe_update(const CompileOptions& o, const qla::IterationSpec& spec) {
  std::ostringstream s;
  s << o.actions << " actions (" << spec.num_qubits << (spec.num_qubits == 1 ? " qubit" : " qubits") << "), mark " << spec.action << ", " << o.iterations
    << (o.iterations == 1 ? " iteration" : " iterations");
  if (spec.phase)
    s << ", phase phi = " << angle_text(spec.phi) << ", varphi = " << angle_text(spec.varphi);
  else
    s << ", plain Grover";
  s << ", oracle form " << o.form;
  return s.str();
}

void run_compile(const CompileOptions& o) {
  const qla::IterationSpec spec = spec_from(o);
  const Basis basis = o.basis.empty() ? Basis::Native : basis_from_name(o.basis);
  const qla::CompiledRegister reg = qla::compile_register(spec, o.iterations, basis);
  if (o.format == "text") {
    std::string header = "# qlasim compile: " + describe_update(o, spec) + ", basis " + std::string(basis_name(basis)) + "\n";
    if (basis != Basis::Native) header += "# method: " + reg.method + "\n";
    if (reg.ancillas > 0)
      header += "# ancillas: q[" + std::to_string(spec.num_qubits) + "].. (" + std::to_string(reg.ancillas) +
                ", start and end in |0>)\n";
    header += "# ~q[i] is a control on |0>\n";
    std::cout << to_text(reg.circuit, reg.preparation_ops, header);
    return;
  }
  std::cout << (o.format == "qasm2" ? qasm::to_qasm2(reg.circuit) : qasm::to_qasm3(reg.circuit));
}

nlohmann::json counts_json(const qla::BasisCounts& c) {
  nlohmann::json j;
  j["basis"] = std::string(basis_name(c.basis));
  j["gates"] = nlohmann::json::object();
  for (const auto& [name, n] : c.gates) j["gates"][name] = n;
  j["total"] = c.total;
  j["two_qubit"] = c.two_qubit;
  j["depth"] = c.depth;
  j["t_count"] = c.t_count ? nlohmann::json(*c.t_count) : nlohmann::json(nullptr);
  j["ancillas"] = c.ancillas;
  j["method"] = c.method;
  return j;
}

void run_stats(const CompileOptions& o) {
  const qla::IterationSpec spec = spec_from(o);
  std::vector<Basis> bases;
  if (o.basis.empty())
    bases = {Basis::Native, Basis::CxU, Basis::CliffordT};
  else
    bases = {basis_from_name(o.basis)};
  std::vector<qla::BasisCounts> counts;
  for (Basis b : bases) counts.push_back(qla::update_counts(spec, o.iterations, b));
  if (o.json) {
    if (counts.size() == 1) {
      std::cout << counts_json(counts[0]).dump(2) << "\n";
    } else {
      nlohmann::json all = nlohmann::json::array();
      for (const auto& c : counts) all.push_back(counts_json(c));
      std::cout << all.dump(2) << "\n";
    }
    return;
  }
  std::cout << "update: " << describe_update(o, spec) << " (preparation layer not counted)\n";
  for (const auto& c : counts) {
    std::cout << "\nbasis " << basis_name(c.basis) << ": total " << c.total << ", two-qubit " << c.two_qubit
              << ", depth " << c.depth;
    if (c.t_count) std::cout << ", T-count " << *c.t_count;
    std::cout << ", ancillas " << c.ancillas << "\n";
    for (const auto& [name, n] : c.gates) std::cout << "  " << std::left << std::setw(8) << name << n << "\n";
    std::cout << "  method: " << c.method << "\n";
  }
}

}  // namespace

void add_compile_commands(CLI::App& app) {
  auto opts = std::make_shared<CompileOptions>();
  auto* compile = app.add_subcommand(
      "compile", "Print one action register's circuit: H on every qubit, then L Grover iterations on the marked action");
  add_register_options(compile, *opts);
  compile->add_option("--format", opts->format, "Output: text (one gate per line), qasm2 or qasm3")
      ->check(CLI::IsMember({"text", "qasm2", "qasm3"}))
      ->capture_default_str();
  compile->add_option("--basis", opts->basis, "Gate basis: native (default), cx-u or clifford-t")
      ->check(CLI::IsMember({"native", "cx-u", "clifford-t"}));
  compile->callback([opts] { run_compile(*opts); });

  opts = std::make_shared<CompileOptions>();
  auto* stats = app.add_subcommand(
      "stats", "Count the gates of one update (the L iterations compile prints, without the preparation layer)");
  add_register_options(stats, *opts);
  stats->add_option("--basis", opts->basis, "Gate basis: native, cx-u or clifford-t (default: all three)")
      ->check(CLI::IsMember({"native", "cx-u", "clifford-t"}));
  stats->add_flag("--json", opts->json, "Print JSON: {\"basis\", \"gates\", \"total\", \"two_qubit\", \"depth\", "
                                        "\"t_count\", \"ancillas\", \"method\"} (an array of them for all bases)");
  stats->callback([opts] { run_stats(*opts); });
}

}  // namespace qlasim::cli
