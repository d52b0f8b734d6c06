// GoogleTest under MPI: every rank runs every test (the distributed calls are collective); only
// rank 0 prints; the exit status is non-zero if a test failed on any rank.
#include <gtest/gtest.h>

#include "distributed/helpers.hpp"
#include "simulator/distributed/comm.hpp"

namespace {
const qlasim::distributed::Comm* g_comm = nullptr;
}

const qlasim::distributed::Comm& qlasim::distributed::comm() { return *g_comm; }

int main(int argc, char** argv) {
  qlasim::distributed::Comm comm(&argc, &argv);
  g_comm = &comm;
  ::testing::InitGoogleTest(&argc, argv);
  if (comm.rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  const std::uint64_t any = comm.allreduce_max(static_cast<std::uint64_t>(failed != 0));
  return any != 0 ? 1 : 0;
}
