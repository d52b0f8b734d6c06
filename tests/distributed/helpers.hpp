#pragma once
// Shared by the tests of tests/distributed/: the world communicator and the distance of a split
// state from a whole one.
#include <algorithm>
#include <cmath>

#include "simulator/distributed/comm.hpp"
#include "simulator/distributed/distributed_state.hpp"

namespace qlasim::distributed {

// The world communicator test_main.cpp made (one Comm per process: it owns the shared window).
const Comm& comm();

// The largest |a - b| over the whole state, the same on every rank.
inline double max_error(DistributedState& st, const StateVector& ref) {
  st.canonicalize();
  const StateVector& s = st.slice();
  const std::uint64_t base = st.block() << st.num_local();
  double err = 0.0;
  for (std::uint64_t i = 0; i < s.size(); ++i) err = std::max(err, std::abs(s[i] - ref[base + i]));
  const auto all = comm().allgather(err);
  return *std::max_element(all.begin(), all.end());
}

}  // namespace qlasim::distributed
