#pragma once
// Classical bits of a run: whether a gate's condition holds, and outcomes written as bitstrings
// (most significant bit first, so bit 0 is the last character).
#include <cstdint>
#include <string>
#include <vector>

#include "circuit/gate.hpp"

namespace qlasim {

// True if `g` has no condition or its classical bits read as the condition's value.
inline bool condition_holds(const Gate& g, const std::vector<std::uint8_t>& clbits) {
  if (!g.condition) return true;
  std::uint64_t v = 0;
  for (int i = 0; i < g.condition->size; ++i)
    if (clbits[static_cast<std::size_t>(g.condition->first + i)]) v |= std::uint64_t{1} << i;
  return v == g.condition->value;
}

// Basis index `index` of n qubits as q[n-1]..q[0].
inline std::string bitstring(std::uint64_t index, int n) {
  std::string s(static_cast<std::size_t>(n), '0');
  for (int i = 0; i < n; ++i)
    if ((index >> i) & 1U) s[static_cast<std::size_t>(n - 1 - i)] = '1';
  return s;
}

// Classical bits as c[m-1]..c[0].
inline std::string clbit_string(const std::vector<std::uint8_t>& bits) {
  std::string s(bits.size(), '0');
  for (std::size_t i = 0; i < bits.size(); ++i)
    if (bits[i]) s[bits.size() - 1 - i] = '1';
  return s;
}

}  // namespace qlasim
