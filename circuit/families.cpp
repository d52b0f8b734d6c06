#include "circuit/families.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "circuit/error.hpp"

namespace qlasim::families {

Circuit qft(int n) {
  if (n < 1) throw InvalidArgument("qft: the qubit count must be at least 1, got " + std::to_string(n));
  Circuit c(n);
  for (int i = n - 1; i >= 0; --i) {
    c.append(gates::h(i));
    for (int j = i - 1; j >= 0; --j) c.append(gates::cp(std::numbers::pi / std::ldexp(1.0, i - j), j, i));
  }
  for (int i = 0; i < n / 2; ++i) c.append(gates::swap(i, n - 1 - i));
  return c;
}

Circuit brickwork(int n, int layers) {
  if (n < 1) throw InvalidArgument("brickwork: the qubit count must be at least 1, got " + std::to_string(n));
  if (layers < 0) throw InvalidArgument("brickwork: the layer count must be at least 0, got " + std::to_string(layers));
  Circuit c(n);
  for (int l = 0; l < layers; ++l) {
    for (int q = 0; q < n; ++q) c.append(gates::rx(0.1 + 0.37 * q + 0.11 * l, q));
    for (int q = l % 2; q + 1 < n; q += 2) c.append(gates::cz(q, q + 1));
  }
  return c;
}

}  // namespace qlasim::families
