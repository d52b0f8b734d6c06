// StateVector: initial state, size limits refused before allocating (with bytes needed and
// available in the message), 64-byte alignment, copy and move semantics, basis states, assign.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "circuit/error.hpp"
#include "reference/dense_reference.hpp"
#include "sim_helpers.hpp"
#include "simulator/state_vector.hpp"

using namespace qlasim;
using qlasim::test_support::load;
using qlasim::test_support::to_vec;

namespace {

template <class E>
std::string message_of(int n) {
  try {
    StateVector s(n);
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST(StateVector, StartsInAllZeros) {
  for (int n = 0; n <= 10; ++n) {
    StateVector s(n);
    ASSERT_EQ(s.num_qubits(), n);
    ASSERT_EQ(s.size(), std::uint64_t{1} << n);
    ASSERT_EQ(s.amplitudes().size(), s.size());
    EXPECT_EQ(s[0], Amp(1.0, 0.0));
    for (std::uint64_t i = 1; i < s.size(); ++i) ASSERT_EQ(s[i], Amp(0.0, 0.0)) << "n=" << n << " i=" << i;
  }
}

TEST(StateVector, AmplitudesAre64ByteAligned) {
  for (int n = 0; n <= 14; ++n) {
    StateVector s(n);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(s.data()) % 64, 0u) << "n=" << n;
    const StateVector copy = s;
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(copy.data()) % 64, 0u) << "copy, n=" << n;
  }
  StateVector threaded(15, Parallel::forced(2));
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(threaded.data()) % 64, 0u);
  EXPECT_EQ(threaded[0], Amp(1.0));
  EXPECT_EQ(threaded[threaded.size() - 1], Amp(0.0));
}

// From 2 MiB (17 qubits) on, vectors start on a 2 MiB boundary so that madvise can give them
// transparent huge pages (an unaligned range gets none); copies too.
TEST(StateVector, BigVectorsAreHugePageAligned) {
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  for (int n : {17, 18}) {
    StateVector s(n);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(s.data()) % kHuge, 0u) << "n=" << n;
    const StateVector copy = s;
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(copy.data()) % kHuge, 0u) << "copy, n=" << n;
    EXPECT_EQ(copy[0], Amp(1.0));
  }
}

TEST(StateVector, BytesNeeded) {
  EXPECT_EQ(StateVector::bytes_needed(0), 16u);
  EXPECT_EQ(StateVector::bytes_needed(10), 16384u);
  EXPECT_EQ(StateVector::bytes_needed(40), std::uint64_t{16} << 40);
}

// More than 40 qubits: refused before allocating, naming the qubits, the bytes needed, the bytes
// available and the limit.
TEST(StateVector, RefusesMoreThanFortyQubits) {
  const std::string m = message_of<ResourceLimit>(41);
  EXPECT_NE(m.find("StateVector: 41 qubits need 35184372088832 bytes (32.0 TiB), "), std::string::npos) << m;
  EXPECT_NE(m.find("allowed at most 40 qubits"), std::string::npos) << m;
  EXPECT_TRUE(std::regex_search(m, std::regex(R"(, [0-9]+ bytes \([0-9.]+ [KMGTP]?i?B\) available;)"))) << m;
  EXPECT_NE(message_of<ResourceLimit>(64).find("StateVector: 64 qubits need 2^68 bytes, "), std::string::npos);
  EXPECT_NE(message_of<ResourceLimit>(100).find("StateVector: 100 qubits need 2^104 bytes, "), std::string::npos);
}

// 40 qubits (16 TiB) is within the qubit limit but beyond this machine's memory: refused with the
// bytes needed and the bytes available, before any allocation.
TEST(StateVector, RefusesSizesBeyondAvailableMemory) {
  const std::uint64_t avail = StateVector::bytes_available();
  ASSERT_GT(avail, 0u) << "MemAvailable is readable on Linux";
  ASSERT_LT(avail, StateVector::bytes_needed(40)) << "the test assumes less than 16 TiB available";
  const std::string m = message_of<ResourceLimit>(40);
  EXPECT_TRUE(std::regex_match(
      m, std::regex(R"(StateVector: 40 qubits need 17592186044416 bytes \(16\.0 TiB\), only [0-9]+ bytes \([0-9.]+ [KMGTP]?i?B\) available)")))
      << m;
}

TEST(StateVector, RejectsNegativeQubitCount) {
  EXPECT_EQ(message_of<InvalidArgument>(-1), "StateVector: num_qubits is -1, allowed 0..40");
}

TEST(StateVector, CopiesAreDeepAndIndependent) {
  ref::RefRng rng(1);
  const ref::Vec v = ref::random_state(6, rng);
  StateVector a(6);
  load(a, v);
  StateVector b = a;
  EXPECT_NE(a.data(), b.data());
  EXPECT_EQ(to_vec(b), v);
  b[5] = Amp(7.0, 0.0);
  EXPECT_EQ(a[5], Amp(v(5)));

  StateVector c(2);
  c = a;  // copy assignment to a different size
  EXPECT_EQ(c.num_qubits(), 6);
  EXPECT_EQ(to_vec(c), v);
  c[0] = 0.0;
  EXPECT_EQ(a[0], Amp(v(0)));

  StateVector& self = c;
  c = self;  // self-assignment keeps the contents
  EXPECT_EQ(c[1], Amp(v(1)));

  const Amp* before = a.data();
  StateVector moved = std::move(a);
  EXPECT_EQ(moved.data(), before);  // a move hands over the buffer
  EXPECT_EQ(to_vec(moved), v);
}

TEST(StateVector, SetBasisStateAndAssign) {
  StateVector s(3);
  s.set_basis_state(6);
  for (std::uint64_t i = 0; i < 8; ++i) EXPECT_EQ(s[i], Amp(i == 6 ? 1.0 : 0.0));
  try {
    s.set_basis_state(8);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "set_basis_state: index 8 is out of range, allowed 0..7");
  }
  std::vector<Amp> four(4, Amp(0.5));
  try {
    s.assign(four);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "assign: got 4 amplitudes, the state has 8");
  }
  std::vector<Amp> eight(8, Amp(0.0, 2.0));
  s.assign(eight);  // no normalisation
  for (std::uint64_t i = 0; i < 8; ++i) EXPECT_EQ(s[i], Amp(0.0, 2.0));
}
