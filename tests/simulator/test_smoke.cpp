#include <gtest/gtest.h>

#include "circuit/circuit.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"

using namespace qlasim;

TEST(Simulator, BellState) {
  Circuit c(2);
  c.append(gates::h(0)).append(gates::cx(0, 1));
  StateVector s(2);
  Executor{}.run(c, s);
  auto p = probabilities(s);
  EXPECT_NEAR(p[0], 0.5, 1e-12);
  EXPECT_NEAR(p[3], 0.5, 1e-12);
  EXPECT_NEAR(p[1] + p[2], 0.0, 1e-12);
}
