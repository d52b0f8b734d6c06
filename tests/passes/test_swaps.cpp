// elide_swaps_from_zero (circuit/passes/swaps.hpp) against the dense reference: the circuit as
// written and the one without its SWAPs give the same state from |0...0>, and the pass drops
// exactly the uncontrolled, unconditioned SWAPs.
#include <gtest/gtest.h>

#include "circuit/passes/swaps.hpp"
#include "reference/dense_reference.hpp"

using namespace qlasim;

namespace {

ref::Vec from_zero(const Circuit& c) {
  ref::Vec v = ref::Vec::Zero(Eigen::Index{1} << c.num_qubits());
  v[0] = 1.0;
  return ref::circuit_operator(c) * v;
}

std::size_t plain_swaps(const Circuit& c) {
  std::size_t k = 0;
  for (const Gate& g : c.ops()) k += g.kind == GateKind::Swap && g.controls.empty() && !g.condition;
  return k;
}

}  // namespace

TEST(SwapElision, SameStateFromZeroOnRandomCircuits) {
  ref::RefRng rng(41);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = ref::random_int(rng, 2, 6);
    Circuit c(n);
    for (int i = 0; i < 40; ++i) {
      // One gate in three a plain SWAP; the others every kind (controlled swaps included).
      if (ref::random_int(rng, 0, 2) == 0) {
        const Qubit a = ref::random_int(rng, 0, n - 1);
        Qubit b = ref::random_int(rng, 0, n - 2);
        if (b >= a) ++b;
        c.append(gates::swap(a, b));
      } else {
        c.append(ref::random_gate(n, rng, 2));
      }
    }
    c.add_global_phase(0.4);
    std::size_t removed = 0;
    const Circuit e = elide_swaps_from_zero(c, &removed);
    EXPECT_EQ(removed, plain_swaps(c)) << trial;
    EXPECT_EQ(plain_swaps(e), 0u) << trial;
    EXPECT_EQ(e.size(), c.size() - removed) << trial;
    EXPECT_EQ(e.global_phase(), c.global_phase());
    EXPECT_LT(ref::max_abs_diff(from_zero(e), from_zero(c)), 1e-12) << trial;
  }
}

// Measures, resets and conditioned gates are relabelled (their clbits stay); a conditioned or
// controlled SWAP is kept, relabelled.
TEST(SwapElision, RelabelsMeasuresAndKeepsConditionedSwaps) {
  Circuit c(3, 2);
  c.append(gates::x(0)).append(gates::measure(0, 1));
  Gate cond = gates::swap(0, 2);
  cond.condition = Condition{1, 1, 1};
  c.append(cond).append(gates::cswap(2, 0, 1)).append(gates::reset(1));
  c.append(gates::swap(0, 1)).append(gates::swap(1, 2));
  std::size_t removed = 0;
  const Circuit e = elide_swaps_from_zero(c, &removed);
  EXPECT_EQ(removed, 2u);
  // Walked from the end: swap(1, 2) exchanges labels 1 and 2; swap(0, 1) then reads swap(0, 2)
  // and exchanges labels 0 and 2. The ops before them see written qubit 0 as 2, 1 as 0, 2 as 1.
  Circuit want(3, 2);
  want.append(gates::x(2)).append(gates::measure(2, 1));
  Gate wcond = gates::swap(2, 1);
  wcond.condition = Condition{1, 1, 1};
  want.append(wcond).append(gates::cswap(1, 2, 0)).append(gates::reset(0));
  EXPECT_EQ(e, want);
}
