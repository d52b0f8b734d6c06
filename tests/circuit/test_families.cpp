// circuit/families.hpp: the QFT against the discrete Fourier matrix, the brickwork circuit's gates
// against its definition, Grover's marked probability against its closed form, and the
// refusals. Tolerance 1e-12.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdint>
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

// From |0...0>, k iterations leave the marked state with probability sin^2((2k + 1) theta),
// sin theta = 2^(-n/2), every other state with the same share of the rest; without the H layer,
// one iteration is the oracle and the diffusion alone.
TEST(Families, GroverAmplifiesTheMarkedState) {
  for (int n = 2; n <= 6; ++n) {
    const Eigen::Index dim = Eigen::Index{1} << n;
    const double theta = std::asin(std::pow(2.0, -0.5 * n));
    for (std::uint64_t marked : {std::uint64_t{0}, static_cast<std::uint64_t>(dim - 1), std::uint64_t{5} % dim})
      for (int k = 0; k <= 3; ++k) {
        const Circuit c = families::grover(n, marked, k);
        const Eigen::VectorXcd psi = to_unitary(c).col(0);
        const double want = std::pow(std::sin((2 * k + 1) * theta), 2);
        for (Eigen::Index i = 0; i < dim; ++i)
          EXPECT_NEAR(std::norm(psi(i)), static_cast<std::uint64_t>(i) == marked ? want : (1 - want) / static_cast<double>(dim - 1), 1e-12)
              << "n " << n << " marked " << marked << " k " << k << " i " << i;
      }
  }
  const Circuit bare = families::grover(4, 9, 1, false), full = families::grover(4, 9, 1);
  ASSERT_EQ(full.size(), bare.size() + 4);
  for (std::size_t i = 0; i < bare.size(); ++i) EXPECT_EQ(bare.ops()[i], full.ops()[i + 4]) << i;
  EXPECT_EQ(bare.size(), 2U * 2 + 1 + 4 * 4 + 1);  // 9 = 1001b: X on two qubits, twice
}

TEST(Families, RefuseBadSizes) {
  EXPECT_THROW(families::qft(0), InvalidArgument);
  EXPECT_THROW(families::brickwork(0, 1), InvalidArgument);
  EXPECT_THROW(families::brickwork(3, -1), InvalidArgument);
  EXPECT_THROW(families::grover(1, 0, 1), InvalidArgument);
  EXPECT_THROW(families::grover(3, 8, 1), InvalidArgument);  // bit 3 of a 3-qubit register
  EXPECT_THROW(families::grover(3, 1, -1), InvalidArgument);
}
