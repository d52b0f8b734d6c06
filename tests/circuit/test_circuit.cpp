#include <gtest/gtest.h>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"
#include "circuit/stats.hpp"

using namespace qlasim;

TEST(Circuit, AppendRejectsOutOfRangeQubitNamingGateAndRange) {
  Circuit c(3);
  try {
    c.append(gates::cx(0, 7));
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "append: gate 'cx' target: qubit 7 is out of range, allowed 0..2");
  }
}

TEST(Circuit, DepthAndCounts) {
  Circuit c(3);
  c.append(gates::h(0)).append(gates::h(1)).append(gates::cx(0, 1)).append(gates::x(2));
  EXPECT_EQ(depth(c), 2u);
  EXPECT_EQ(gate_count(c), 4u);
  EXPECT_EQ(two_qubit_count(c), 1u);
  EXPECT_EQ(count_ops(c).at("h"), 2u);
}
