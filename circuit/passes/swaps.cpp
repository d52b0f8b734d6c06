#include "circuit/passes/swaps.hpp"

#include <numeric>
#include <utility>
#include <vector>

namespace qlasim {

Circuit elide_swaps_from_zero(const Circuit& circuit, std::size_t* removed) {
  const auto& ops = circuit.ops();
  // Walked from the end: label[q] is where the content of written qubit q lies once the later
  // swaps have moved to the front (the identity at the end, where the state must be as written).
  std::vector<Qubit> label(static_cast<std::size_t>(circuit.num_qubits()));
  std::iota(label.begin(), label.end(), Qubit{0});
  std::vector<Gate> kept;  // relabelled, last first
  kept.reserve(ops.size());
  std::size_t dropped = 0;
  for (std::size_t k = ops.size(); k-- > 0;) {
    Gate g = ops[k];
    for (Qubit& t : g.targets) t = label[static_cast<std::size_t>(t)];
    for (Control& c : g.controls) c.qubit = label[static_cast<std::size_t>(c.qubit)];
    if (g.kind == GateKind::Swap && g.controls.empty() && !g.condition) {
      // Moved past every earlier op, it exchanges the two labels those ops see.
      for (Qubit& l : label)
        if (l == g.targets[0]) l = g.targets[1];
        else if (l == g.targets[1]) l = g.targets[0];
      ++dropped;
      continue;
    }
    kept.push_back(std::move(g));
  }
  Circuit out(circuit.num_qubits(), circuit.num_clbits());
  out.reserve(kept.size());
  for (auto it = kept.rbegin(); it != kept.rend(); ++it) out.append(std::move(*it));
  out.add_global_phase(circuit.global_phase());
  if (removed) *removed = dropped;
  return out;
}

}  // namespace qlasim
