// circuit/families.hpp: the QFT against the discrete Fourier matrix, the brickwork circuit's gates
// against its definition, and the refusals. Tolerance 1e-12.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "circuit/error.hpp"
#include "circuit/families.hpp"
#include "circuit/unitary.hpp"

using namespace qlasim;

TEST(Families, QftIsTheDiscreteFourierTransform) {
  for (int n = 1; n <= 6; ++n) {
    const Eigen::Index dim = Eigen::Index{1} << n;
    Eigen::MatrixXcd f(dim, dim);
    for (Eigen::Index k = 0; k < dim; ++k)
      for (Eigen::Index j = 0; j < dim; ++j)
        f(k, j) = std::polar(1.0 / std::sqrt(static_cast<double>(dim)),
                             2.0 * std::numbers::pi * static_cast<double>((j * k) % dim) / static_cast<double>(dim));
    const Circuit c = families::qft(n);
    EXPECT_EQ(c.size(), static_cast<std::size_t>(n * (n + 1) / 2 + n / 2)) << n;
    EXPECT_LE((to_unitary(c) - f).cwiseAbs().maxCoeff(), 1e-12) << "n = " << n;  // exactly, global phase included
  }
}

TEST(Families, BrickworkHasItsLayers) {
  const Circuit c = families::brickwork(5, 3);
  // Layer l: 5 rx, then cz on (0,1), (2,3) for even l and (1,2), (3,4) for odd l.
  ASSERT_EQ(c.size(), 3U * (5 + 2));
  for (int l = 0; l < 3; ++l) {
    for (int q = 0; q < 5; ++q) {
      const Gate& g = c.ops()[static_cast<std::size_t>(7 * l + q)];
      EXPECT_EQ(g, gates::rx(0.1 + 0.37 * q + 0.11 * l, q)) << l << " " << q;
    }
    for (int p = 0; p < 2; ++p)
      EXPECT_EQ(c.ops()[static_cast<std::size_t>(7 * l + 5 + p)], gates::cz(l % 2 + 2 * p, l % 2 + 2 * p + 1)) << l;
  }
  EXPECT_EQ(families::brickwork(4, 0).size(), 0U);
}

TEST(Families, RefuseBadSizes) {
  EXPECT_THROW(families::qft(0), InvalidArgument);
  EXPECT_THROW(families::brickwork(0, 1), InvalidArgument);
  EXPECT_THROW(families::brickwork(3, -1), InvalidArgument);
}
