#include "circuit/families.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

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

Circuit grover(int n, std::uint64_t marked, int iterations, bool prepare) {
  if (n < 2) throw InvalidArgument("grover: the qubit count must be at least 2, got " + std::to_string(n));
  if (n < 64 && (marked >> n) != 0)
    throw InvalidArgument("grover: the marked state " + std::to_string(marked) + " has bits at or above qubit " +
                          std::to_string(n) + ", allowed 0.." + std::to_string((std::uint64_t{1} << n) - 1));
  if (iterations < 0)
    throw InvalidArgument("grover: the iteration count must be at least 0, got " + std::to_string(iterations));
  Circuit c(n);
  std::vector<Qubit> controls;
  for (int q = 0; q + 1 < n; ++q) controls.push_back(q);
  // H (or X) on every qubit whose bit in `skip` is 0.
  const auto layer = [&](bool h, std::uint64_t skip) {
    for (int q = 0; q < n; ++q)
      if (!((skip >> q) & 1U)) c.append(h ? gates::h(q) : gates::x(q));
  };
  if (prepare) layer(true, 0);
  for (int it = 0; it < iterations; ++it) {
    layer(false, marked);
    c.append(gates::mcz(controls, n - 1));
    layer(false, marked);
    layer(true, 0);
    layer(false, 0);
    c.append(gates::mcz(controls, n - 1));
    layer(false, 0);
    layer(true, 0);
  }
  return c;
}

}  // namespace qlasim::families
