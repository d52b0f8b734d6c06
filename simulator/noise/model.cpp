#include "simulator/noise/model.hpp"

#include <algorithm>

#include "circuit/error.hpp"

namespace qlasim::noise {
namespace {

// Controls first, then targets (Qiskit's order for cx: [control, target]).
std::vector<Qubit> gate_order(const Gate& g) {
  std::vector<Qubit> q;
  q.reserve(g.num_qubits());
  for (const Control& c : g.controls) q.push_back(c.qubit);
  q.insert(q.end(), g.targets.begin(), g.targets.end());
  return q;
}

bool names(const QuantumError& e, const std::string& name) {
  for (const auto& op : e.operations)
    if (op == "*" || op == name) return true;
  return false;
}

}  // namespace

void NoiseModel::set_basis(Basis b) {
  if (b != Basis::Native && b != Basis::CxU)
    throw InvalidArgument("noise model: basis '" + std::string(basis_name(b)) + "' is not allowed; allowed native, cx-u");
  basis_ = b;
}

std::vector<Placement> NoiseModel::after(const Gate& gate) const {
  std::vector<Placement> out;
  if (!gate.is_unitary() || errors_.empty()) return out;
  const std::string name = gate.name();
  const std::vector<Qubit> qubits = gate_order(gate);
  for (const QuantumError& e : errors_) {
    if (!names(e, name)) continue;
    if (!e.gate_qubits.empty() && std::find(e.gate_qubits.begin(), e.gate_qubits.end(), qubits) == e.gate_qubits.end())
      continue;
    if (e.channel.is_identity()) continue;
    const auto k = static_cast<std::size_t>(e.channel.num_qubits());
    if (k == qubits.size()) {
      out.push_back({&e.channel, qubits});
    } else if (k == 1) {
      for (Qubit q : qubits) out.push_back({&e.channel, {q}});
    } else {
      const std::string model = source_.empty() ? std::string("noise model: ") : "noise model '" + source_ + "': ";
      throw InvalidArgument(model + e.where + ": a " + std::to_string(k) + "-qubit channel is attached to '" +
                            name + "', a gate on " + std::to_string(qubits.size()) +
                            " qubits; allowed: 1-qubit channels on any gate, k-qubit channels on k-qubit gates");
    }
  }
  return out;
}

std::optional<ReadoutError> NoiseModel::readout(Qubit qubit) const {
  std::optional<ReadoutError> out, all;
  for (const ReadoutAttachment& r : readout_) {
    if (r.qubits.empty()) all = r.error;
    else if (std::find(r.qubits.begin(), r.qubits.end(), qubit) != r.qubits.end()) out = r.error;
  }
  if (!out) out = all;  // a readout error naming the qubit wins over one on every qubit (Qiskit's rule)
  if (out && out->is_identity()) return std::nullopt;
  return out;
}

bool NoiseModel::is_noiseless_for(const Circuit& circuit) const {
  for (Qubit q = 0; q < circuit.num_qubits(); ++q)
    if (readout(q)) return false;
  if (errors_.empty()) return true;
  const Circuit c = prepare(circuit);
  for (const Gate& g : c.ops())
    if (!after(g).empty()) return false;
  return true;
}

Circuit NoiseModel::prepare(const Circuit& circuit) const {
  if (basis_ == Basis::Native) return circuit;
  return decompose(circuit, basis_).circuit;
}

}  // namespace qlasim::noise
