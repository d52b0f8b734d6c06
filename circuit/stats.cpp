#include "circuit/stats.hpp"

#include <algorithm>
#include <vector>

namespace qlasim {

std::map<std::string, std::size_t> count_ops(const Circuit& c) {
  std::map<std::string, std::size_t> counts;
  for (const auto& g : c.ops())
    if (g.kind != GateKind::Barrier) ++counts[g.name()];
  return counts;
}

std::size_t gate_count(const Circuit& c) {
  return static_cast<std::size_t>(std::count_if(c.ops().begin(), c.ops().end(), [](const Gate& g) { return g.is_unitary(); }));
}

std::size_t two_qubit_count(const Circuit& c) {
  return static_cast<std::size_t>(std::count_if(c.ops().begin(), c.ops().end(),
                                                [](const Gate& g) { return g.is_unitary() && g.num_qubits() == 2; }));
}

std::size_t multi_qubit_count(const Circuit& c) {
  return static_cast<std::size_t>(std::count_if(c.ops().begin(), c.ops().end(),
                                                [](const Gate& g) { return g.is_unitary() && g.num_qubits() >= 2; }));
}

std::size_t depth(const Circuit& c) {
  std::vector<std::size_t> qlevel(static_cast<std::size_t>(c.num_qubits()), 0);
  std::vector<std::size_t> clevel(static_cast<std::size_t>(c.num_clbits()), 0);
  std::size_t total = 0;
  for (const auto& g : c.ops()) {
    const auto qs = g.qubits();
    std::size_t start = 0;
    for (Qubit q : qs) start = std::max(start, qlevel[static_cast<std::size_t>(q)]);
    if (g.kind == GateKind::Barrier) {
      for (Qubit q : qs) qlevel[static_cast<std::size_t>(q)] = start;
      continue;
    }
    std::vector<int> bits = g.clbits;
    if (g.condition)
      for (int b = g.condition->first; b < g.condition->first + g.condition->size; ++b) bits.push_back(b);
    for (int b : bits) start = std::max(start, clevel[static_cast<std::size_t>(b)]);
    const std::size_t end = start + 1;
    for (Qubit q : qs) qlevel[static_cast<std::size_t>(q)] = end;
    for (int b : bits) clevel[static_cast<std::size_t>(b)] = end;
    total = std::max(total, end);
  }
  return total;
}

}  // namespace qlasim
