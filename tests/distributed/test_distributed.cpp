// The distributed state vector against the single-process simulator (which tests/simulator checks
// against the dense reference), under mpirun with 1, 2 and 4 ranks: every gate kind with targets
// and controls on global qubits, random circuits of 8 to 16 qubits, QFT, Grover, mid-circuit
// measurement, reset and if, sampling, the layout and the exchange counts. Tolerance 1e-12.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "circuit/error.hpp"
#include "circuit/families.hpp"
#include "distributed/helpers.hpp"
#include "reference/dense_reference.hpp"
#include "simulator/distributed/comm.hpp"
#include "circuit/qasm/program.hpp"
#include "simulator/distributed/distributed_program.hpp"
#include "simulator/distributed/distributed_run.hpp"
#include "simulator/distributed/distributed_state.hpp"
#include "simulator/classical.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"
#include "simulator/program_runner.hpp"
#include "simulator/run.hpp"

namespace qlasim::distributed {
using qlasim::families::qft;

namespace {

constexpr double kTol = 1e-12;

StateVector random_state(int n, ref::RefRng& rng) {
  const ref::Vec v = ref::random_state(n, rng);
  StateVector s(n);
  s.assign({v.data(), static_cast<std::size_t>(v.size())});
  return s;
}

// A random state, the gate run on both, compared; with several gates to move the layout first.
double gate_error(int n, const Gate& g, ref::RefRng& rng, const Circuit* before = nullptr) {
  StateVector ref = random_state(n, rng);
  DistributedState st(comm(), n, {}, 3);
  st.assign(ref.amplitudes());
  const Executor ex(Parallel::serial());
  if (before) {
    st.run(*before);
    ex.run(*before, ref);
  }
  st.apply(g);
  ex.apply(ref, g);
  return max_error(st, ref);
}

int ranks() { return comm().size(); }

// CI starts every rank on one node: the exchanges can go through shared memory there.
TEST(DistributedLayout, RanksOnOneNodeShareMemory) { EXPECT_EQ(comm().shares_memory(), ranks() > 1); }

TEST(DistributedLayout, GlobalQubitsForRankCounts) {
  EXPECT_EQ(global_qubits_for(10, 1), 0);
  EXPECT_EQ(global_qubits_for(0, 1), 0);  // one rank takes what one process takes
  EXPECT_EQ(global_qubits_for(10, 4), 2);
  EXPECT_THROW(global_qubits_for(10, 3), InvalidArgument);
  EXPECT_THROW(global_qubits_for(10, 6), InvalidArgument);
  EXPECT_THROW(global_qubits_for(3, 8), InvalidArgument);   // no local qubit left
  EXPECT_THROW(global_qubits_for(4, 4, 3), InvalidArgument);  // a 3-target gate needs 3 local qubits
  try {
    global_qubits_for(10, 3);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("3 ranks"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("power of two"), std::string::npos) << e.what();
  }
  // Too many ranks: the message names the count, the local qubits left and the most allowed.
  const auto message = [](int n, int r, int targets) {
    try {
      global_qubits_for(n, r, targets);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  EXPECT_EQ(message(3, 8, 1), "distributed: 8 ranks for 3 qubits leave 0 local qubits per rank; each rank needs at "
                              "least 1 local, so at most 4 ranks are allowed");
  EXPECT_EQ(message(1, 2, 1), "distributed: 2 ranks for 1 qubit leave 0 local qubits per rank; each rank needs at "
                              "least 1 local, so at most 1 rank is allowed");
  EXPECT_EQ(message(4, 4, 3), "distributed: 4 ranks for 4 qubits leave 2 local qubits per rank; a gate of the "
                              "circuit needs 3 local, so at most 2 ranks are allowed");
}

// The memory check counts every rank of a node: a slice that fits alone is refused when the node's
// ranks together need more than it has (CI runs every rank on one node). The message names the
// whole state. `available` stands in for MemAvailable: nothing is allocated.
TEST(DistributedLayout, MemoryCheckCountsTheRanksOfANode) {
  const int r = ranks();
  const int g = global_qubits_for(30, r);
  const std::uint64_t slice = StateVector::bytes_needed(30 - g);
  const int on_node = comm().node_size();
  EXPECT_EQ(on_node, r);
  // Room for every slice of the node: accepted.
  EXPECT_NO_THROW(check_state_memory(comm(), 30, g, slice * static_cast<std::uint64_t>(on_node)));
  // Room for one slice and a half: refused with more than one rank on the node.
  const std::uint64_t some = slice + slice / 2;
  if (on_node == 1) {
    EXPECT_NO_THROW(check_state_memory(comm(), 30, g, some));
    return;
  }
  try {
    check_state_memory(comm(), 30, g, some);
    FAIL() << "refused on no rank";
  } catch (const ResourceLimit& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("distributed: 30 qubits need 17179869184 bytes (16.0 GiB) over " + std::to_string(r) + " ranks"),
              std::string::npos) << what;
    EXPECT_NE(what.find("the " + std::to_string(r) + " ranks on one node need 17179869184 bytes"), std::string::npos) << what;
    EXPECT_NE(what.find("only " + std::to_string(some) + " bytes"), std::string::npos) << what;
  }
}

// Every kind on every placement of its targets and of up to two controls (global and local, both
// control values) on 6 qubits, from a random state.
TEST(DistributedGates, EveryKindOnEveryPlacement) {
  ref::RefRng rng(11);
  const int n = 6;
  double worst = 0.0;
  int checked = 0;
  for (GateKind kind : ref::unitary_kinds()) {
    const int k = kind == GateKind::Swap ? 2 : 1;
    for (const auto& targets : ref::ordered_choices(n, k)) {
      for (int c0 = -1; c0 < n; ++c0) {
        if (std::find(targets.begin(), targets.end(), c0) != targets.end()) continue;
        std::vector<Control> cs;
        if (c0 >= 0) cs.push_back({c0, (c0 + checked) % 3 != 0});
        const Gate g = ref::make_gate(kind, targets, cs, rng);
        const double e = gate_error(n, g, rng);
        worst = std::max(worst, e);
        ++checked;
      }
    }
  }
  // Dense unitaries on 2 and 3 targets, global ones among them, with a global control.
  for (const auto& targets : std::vector<std::vector<Qubit>>{{5, 0}, {4, 5}, {5, 4, 1}, {0, 1, 2}}) {
    const Gate g = ref::make_gate(GateKind::Unitary, targets, {{3, true}}, rng);
    worst = std::max(worst, gate_error(n, g, rng));
    const Gate u = ref::make_gate(GateKind::Unitary, targets, {}, rng);
    worst = std::max(worst, gate_error(n, u, rng));
  }
  EXPECT_GT(checked, 500);
  EXPECT_LT(worst, kTol);
}

// Gates after the layout has been permuted (swaps relabel, exchanges move qubits), multi-controlled.
TEST(DistributedGates, AfterPermutedLayout) {
  ref::RefRng rng(12);
  const int n = 7;
  Circuit before(n);
  before.append(gates::swap(0, 6)).append(gates::h(5)).append(gates::swap(6, 2)).append(gates::h(6)).append(gates::x(4));
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) worst = std::max(worst, gate_error(n, ref::random_gate(n, rng, 4, 3), rng, &before));
  EXPECT_LT(worst, kTol);
}

TEST(DistributedCircuits, RandomCircuits8To16Qubits) {
  ref::RefRng rng(13);
  for (int n : {8, 10, 12, 14, 16}) {
    const Circuit c = ref::random_circuit(n, n == 16 ? 120 : 200, rng, 3);
    for (int path = 0; path < 3; ++path) {
      const bool plan = path != 1, shared = path != 2;  // Plan or gate by gate; shared memory or messages
      DistributedOptions opt;
      opt.use_plan = plan;
      opt.shared_memory = shared;
      if (path != 1) opt.chunk_amplitudes = 64;  // many chunks per exchange
      StateVector ref(n);
      Executor().run(c, ref);
      DistributedState st(comm(), n, opt, 3);
      st.run(c);
      EXPECT_LT(max_error(st, ref), kTol) << "n=" << n << " plan=" << plan << " shared=" << shared;
      EXPECT_NEAR(st.norm_squared(), 1.0, 1e-12);
      if (ranks() == 1) {
        EXPECT_EQ(st.stats().exchanges, 0u);
      } else {
        EXPECT_GT(st.stats().exchanges, 0u);
      }
      EXPECT_EQ(st.stats().through_shared_memory, shared ? st.stats().exchanges : 0u);
    }
  }
}

// QFT on 2^g ranks from |0...0> needs at most g exchanges with the look-ahead (the swapped qubits
// stay put), at most 2g from a random state (the first evictions cannot pick a finished qubit).
TEST(DistributedCircuits, QftExchanges) {
  const int n = 12;
  ref::RefRng rng(14);
  {
    StateVector ref(n);
    Executor().run(qft(n), ref);
    DistributedState st(comm(), n);
    st.run(qft(n));
    EXPECT_LE(st.stats().exchanges, static_cast<std::uint64_t>(st.num_global()));
    EXPECT_LT(max_error(st, ref), kTol);
  }
  const StateVector input = random_state(n, rng);
  StateVector ref = input;
  Executor().run(qft(n), ref);
  DistributedState st(comm(), n);
  st.assign(input.amplitudes());
  st.run(qft(n));
  EXPECT_LE(st.stats().exchanges, static_cast<std::uint64_t>(2 * st.num_global()));
  EXPECT_LT(max_error(st, ref), kTol);
}

TEST(DistributedCircuits, Grover) {
  const int n = 10;
  const Circuit c = families::grover(n, 613, 25);
  StateVector ref(n);
  Executor().run(c, ref);
  DistributedState st(comm(), n);
  st.run(c);
  // An X is carried into its MCZ (or is a relabel on a global qubit), so an iteration exchanges
  // at most for its two Hadamard layers, once per global qubit each (it was four layers once: the
  // X layers exchanged too; the reflections now leave only the last H layer's, as below).
  DistributedState three(comm(), n);
  three.run(families::grover(n, 613, 3));
  EXPECT_LE(three.stats().exchanges, static_cast<std::uint64_t>((1 + 2 * 3) * st.num_global()));
  EXPECT_LT(max_error(st, ref), kTol);
  EXPECT_NEAR(st.probability_one(0), probability_one(ref, 0), 1e-12);
  EXPECT_NEAR(st.expectation_z(9), 1.0 - 2.0 * probability_one(ref, 9), 1e-12);
  const std::vector<Amp> all = st.gather(0);
  if (comm().rank() == 0) {
    ASSERT_EQ(all.size(), ref.size());
    EXPECT_GT(std::norm(all[613]), 0.99);
  } else {
    EXPECT_TRUE(all.empty());
  }
}

// Grover's oracle and diffusion run as rank-one reflections (one reduction, no exchange), as
// Plan runs them in one process: only the last H layer exchanges. With fusion off (no
// reflections) every H layer does. Both equal one process; and a random conjugation (A random,
// B = A^-1 on most qubits and random on the others, a random phase on a random basis state).
TEST(DistributedCircuits, ReflectionsNeedNoExchange) {
  const int n = 12;
  const Circuit c = families::grover(n, 1234, 3);
  StateVector ref(n);
  Executor().run(c, ref);
  DistributedState st(comm(), n);
  st.run(c);
  EXPECT_LE(st.stats().exchanges, static_cast<std::uint64_t>(st.num_global()));  // before reading (it canonicalizes)
  EXPECT_LT(max_error(st, ref), kTol);
  DistributedOptions plain;
  plain.use_plan = false;
  DistributedState slow(comm(), n, plain);
  slow.run(c);
  EXPECT_GE(slow.stats().exchanges, static_cast<std::uint64_t>(3 * st.num_global()));
  EXPECT_LT(max_error(slow, ref), kTol);

  ref::RefRng rng(77);
  for (int m : {11, 12}) {
    // All qubits conjugated, the last two by fresh unitaries (C = B A left there).
    const std::uint64_t b = static_cast<std::uint64_t>(ref::random_int(rng, 0, (1 << m) - 1));
    const Circuit r = ref::conjugated_phase(m, b, ref::random_angle(rng), m, m - 2, 2, rng);
    const ref::Vec v = ref::random_state(m, rng);
    StateVector want(m);
    want.assign(std::span<const Amp>(v.data(), static_cast<std::size_t>(v.size())));
    Executor().run(r, want);
    DistributedState got(comm(), m);
    got.assign(std::span<const Amp>(v.data(), static_cast<std::size_t>(v.size())));
    got.run(r);
    EXPECT_LT(max_error(got, want), kTol) << m;
  }
}

// Exchanges of the size real runs make: 18 qubits, so 4 chunks of Comm::kSharedChunk per
// exchange through shared memory on 2 ranks, 2 on 4 (the tests above stay below one chunk).
TEST(DistributedCircuits, ExchangesOfSeveralSharedChunks) {
  ref::RefRng rng(92);
  const int n = 18;
  Circuit c(n);
  for (int q = 0; q < n; ++q) c.append(gates::h(q));
  for (int i = 0; i < 30; ++i) {
    const int a = ref::random_int(rng, 0, n - 1), b = (a + 1 + ref::random_int(rng, 0, n - 2)) % n;
    c.append(gates::cx(a, b)).append(gates::ry(ref::random_angle(rng), b));
  }
  StateVector ref(n);
  Executor().run(c, ref);
  DistributedState st(comm(), n);
  st.run(c);
  EXPECT_LT(max_error(st, ref), kTol);
  if (ranks() > 1) {
    ASSERT_GT(std::uint64_t{1} << (st.num_local() - 1), Comm::kSharedChunk);
    EXPECT_GT(st.stats().exchanges, 0u);
    EXPECT_EQ(st.stats().through_shared_memory, st.stats().exchanges);
  }
}

// Comm::exchange_chunks both ways with a slow partner, so that a rank which stored or read a chunk
// too early would see the wrong values: odd ranks sleep before storing each received chunk, then
// (second round) before giving each chunk to send. Two calls in a row (1 chunk, then 3) with each
// partner, and on 4 ranks a second partner; every value received is checked.
TEST(DistributedComm, ExchangeChunksWithASlowPartner) {
  if (ranks() < 2) GTEST_SKIP() << "needs a partner";
  const Comm& c = comm();
  const bool slow = c.rank() % 2 == 1;
  const auto pause = [] { std::this_thread::sleep_for(std::chrono::milliseconds(3)); };
  std::vector<int> partners = {c.rank() ^ 1};
  if (ranks() >= 4) partners.push_back(c.rank() ^ 2);
  const std::size_t chunk = 8;
  for (bool shared : {true, false})
    for (int slow_sink = 1; slow_sink >= 0; --slow_sink) {
      int call = 0;
      std::uint64_t wrong = 0;
      for (int partner : partners)
        for (std::uint64_t chunks : {std::uint64_t{1}, std::uint64_t{3}}) {
          ++call;
          const auto value = [&](int rank, std::uint64_t k, std::size_t i) {
            return Amp(1000.0 * call + rank, 100.0 * static_cast<double>(k) + static_cast<double>(i));
          };
          std::vector<Amp> recv(2 * chunk), scratch(2 * chunk), got(chunks * chunk);
          c.exchange_chunks(
              chunks, chunk, partner, recv, scratch,
              [&](std::uint64_t k, Amp* out) -> const Amp* {
                if (slow && !slow_sink) pause();
                for (std::size_t i = 0; i < chunk; ++i) out[i] = value(c.rank(), k, i);
                return out;
              },
              [&](std::uint64_t k, const Amp* in) {
                if (slow && slow_sink) pause();
                std::copy(in, in + chunk, got.begin() + static_cast<std::ptrdiff_t>(k * chunk));
              },
              shared);
          for (std::uint64_t k = 0; k < chunks; ++k)
            for (std::size_t i = 0; i < chunk; ++i) wrong += got[k * chunk + i] != value(partner, k, i) ? 1 : 0;
        }
      // Summed over the ranks once the calls are done (a collective between calls would hide a
      // missing sync), so that rank 0 reports what a slow rank received wrong.
      EXPECT_EQ(c.allreduce_sum(wrong), 0u) << "shared=" << shared << " slow sink=" << slow_sink;
    }
}

// Uncontrolled X gates are carried forward past controls (their values flipped) on the split
// state: random circuits where every other gate is an X, the rest random gates with up to three
// controls of either value (diagonal, dense, swaps, multi-target), against one process.
TEST(DistributedCircuits, CarriedXGatesMatchOneProcess) {
  ref::RefRng rng(91);
  for (int n : {6, 9, 12}) {
    Circuit c(n);
    for (int i = 0; i < 160; ++i)
      c.append(i % 2 == 0 ? gates::x(ref::random_int(rng, 0, n - 1)) : ref::random_gate(n, rng, 3, 2));
    c.append(gates::x(n - 1));  // one left at the end
    const ref::Vec v = ref::random_state(n, rng);
    StateVector want(n);
    want.assign(std::span<const Amp>(v.data(), static_cast<std::size_t>(v.size())));
    Executor().run(c, want);
    DistributedState got(comm(), n, {}, 2);
    got.assign(std::span<const Amp>(v.data(), static_cast<std::size_t>(v.size())));
    got.run(c);
    EXPECT_LT(max_error(got, want), kTol) << n;
  }
}

// The look-ahead needs no more exchanges than evicting the highest free qubit, and on a circuit
// that alternates between a few qubits, fewer.
TEST(DistributedCircuits, LookaheadSavesExchanges) {
  if (ranks() < 2) GTEST_SKIP() << "needs global qubits";
  const int n = 10;
  Circuit c(n);
  for (int rep = 0; rep < 20; ++rep) c.append(gates::h(9)).append(gates::h(8)).append(gates::h(7)).append(gates::h(6));
  std::uint64_t with = 0, without = 0;
  for (bool look : {true, false}) {
    DistributedOptions opt;
    opt.lookahead = look;
    DistributedState st(comm(), n, opt);
    st.run(c);
    (look ? with : without) = st.stats().exchanges;
    StateVector ref(n);
    Executor().run(c, ref);
    EXPECT_LT(max_error(st, ref), kTol);
  }
  EXPECT_LE(with, static_cast<std::uint64_t>(ranks() == 2 ? 1 : 2));
  EXPECT_GT(without, with);
}

// Measurement and reset on local and global qubits draw as measure.hpp does: the same outcomes and
// the same collapsed states for the same generator.
TEST(DistributedMeasure, SameOutcomesAndStates) {
  ref::RefRng rng(15);
  const int n = 8;
  for (int trial = 0; trial < 8; ++trial) {
    StateVector ref = random_state(n, rng);
    DistributedState st(comm(), n);
    st.assign(ref.amplitudes());
    Rng a(100 + static_cast<std::uint64_t>(trial)), b(100 + static_cast<std::uint64_t>(trial));
    for (int q : {7, 0, 6, 3}) {
      EXPECT_EQ(st.measure(q, a), measure(ref, q, b));
      EXPECT_LT(max_error(st, ref), kTol);
    }
    st.reset(5, a);
    reset(ref, 5, b);
    st.reset(1, a);
    reset(ref, 1, b);
    EXPECT_LT(max_error(st, ref), kTol);
  }
}

TEST(DistributedMeasure, SampleEqualsSingleProcess) {
  ref::RefRng rng(16);
  const int n = 10;
  const Circuit c = ref::random_circuit(n, 40, rng);  // leaves a permuted layout before sampling
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    StateVector ref = random_state(n, rng);
    DistributedState st(comm(), n);
    st.assign(ref.amplitudes());
    st.run(c);
    Executor().run(c, ref);
    Rng a(seed), b(seed);
    const auto got = st.sample(5000, a);
    const auto want = sample(ref, 5000, b);
    if (comm().rank() == 0) {
      EXPECT_EQ(got, want);
    }
    EXPECT_EQ(a(), b());  // the generators advanced alike
  }
}

// An uncontrolled X on a global qubit moves no data (the ranks read that bit inverted); every
// later operation sees the flipped blocks: global controls and phases, an exchange that brings the
// qubit local, measurement, reset, sampling, gathering and listing.
TEST(DistributedGates, GlobalXIsARelabel) {
  ref::RefRng rng(19);
  const int n = 8;
  StateVector ref = random_state(n, rng);
  DistributedState st(comm(), n);
  st.assign(ref.amplitudes());
  const Executor ex(Parallel::serial());
  Circuit flips(n);
  for (int q = n - st.num_global(); q < n; ++q) flips.append(gates::x(q));
  st.run(flips);
  ex.run(flips, ref);
  EXPECT_EQ(st.stats().exchanges, 0u);
  EXPECT_EQ(st.block(), static_cast<std::uint64_t>(comm().rank()) ^ ((std::uint64_t{1} << st.num_global()) - 1));
  EXPECT_LT(max_error(st, ref), kTol);
  Circuit after(n);
  after.append(gates::cx(n - 1, 0)).append(gates::rz(0.7, n - 1)).append(gates::cp(0.4, n - 2, 3));
  Gate cx0 = gates::cx(2, n - 1);
  cx0.controls[0].value = false;  // a control on |0> of a local qubit, a global target
  after.append(cx0).append(gates::h(n - 1)).append(gates::x(n - 2)).append(gates::swap(n - 1, 1));
  st.run(after);
  ex.run(after, ref);
  EXPECT_LT(max_error(st, ref), kTol);
  // Leave the top global position relabelled, so that the reads below see flipped blocks.
  const auto rank = static_cast<std::uint64_t>(comm().rank());
  if (st.num_global() > 0 && (((st.block() ^ rank) >> (st.num_global() - 1)) & 1) == 0) {
    const auto& layout = st.layout();
    const auto q = static_cast<Qubit>(std::find(layout.begin(), layout.end(), n - 1) - layout.begin());
    st.apply(gates::x(q));
    ex.apply(ref, gates::x(q));
  }
  if (st.num_global() > 0) {
    EXPECT_NE(st.block(), rank);
  }
  Rng a(5), b(5);
  const auto got = st.sample(3000, a);
  const auto want = sample(ref, 3000, b);
  const std::vector<Amp> all = st.gather(0);
  if (comm().rank() == 0) {
    EXPECT_EQ(got, want);
    ASSERT_EQ(all.size(), ref.size());
    double err = 0.0;
    for (std::uint64_t i = 0; i < ref.size(); ++i) err = std::max(err, std::abs(all[i] - ref[i]));
    EXPECT_LT(err, kTol);
  }
  EXPECT_EQ(st.measure(n - 2, a), measure(ref, n - 2, b));
  st.reset(n - 1, a);
  reset(ref, n - 1, b);
  EXPECT_LT(max_error(st, ref), kTol);
}

// The merged listing equals the single-process one: all states above a threshold in index order,
// the top k by probability (a uniform state: every entry ties, so the lowest indices win).
TEST(DistributedMeasure, SelectStatesEqualsSingleProcess) {
  ref::RefRng rng(20);
  const int n = 9;
  StateVector ref = random_state(n, rng);
  DistributedState st(comm(), n);
  st.assign(ref.amplitudes());
  Circuit c(n);
  c.append(gates::x(n - 1)).append(gates::h(3)).append(gates::x(n - 2)).append(gates::cx(0, n - 1));
  st.run(c);
  Executor(Parallel::serial()).run(c, ref);
  for (const auto& [threshold, top] : std::vector<std::pair<double, std::size_t>>{{0.0, 0}, {1.5 / 512, 0}, {0.0, 7}, {1e-3, 600}}) {
    std::uint64_t above = 0, want_above = 0;
    const std::vector<BasisEntry> got = st.select_states(threshold, top, above);
    const std::vector<BasisEntry> want = select_states(ref.amplitudes(), threshold, top, want_above);
    EXPECT_EQ(above, want_above);
    if (comm().rank() == 0) {
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].index, want[i].index) << "entry " << i;
        EXPECT_LT(std::abs(got[i].amplitude - want[i].amplitude), kTol);
      }
    } else {
      EXPECT_TRUE(got.empty());
    }
  }
  Circuit hs(n);
  for (int q = 0; q < n; ++q) hs.append(gates::h(q));
  DistributedState uniform(comm(), n);
  uniform.run(hs);
  std::uint64_t above = 0;
  const std::vector<BasisEntry> ties = uniform.select_states(0.0, 7, above);
  EXPECT_EQ(above, std::uint64_t{1} << n);
  if (comm().rank() == 0) {
    ASSERT_EQ(ties.size(), 7u);
    for (std::size_t i = 0; i < ties.size(); ++i) EXPECT_EQ(ties[i].index, i);
  }
}

// run_circuit_distributed against run_circuit: static circuits (state and counts) and dynamic
// ones (mid-circuit measurement, reset, if), same seed, identical counts.
Circuit dynamic_circuit(int n, ref::RefRng& rng) {
  Circuit c(n, 4);
  for (int i = 0; i < 30; ++i) c.append(ref::random_gate(n, rng, 2, 2));
  c.append(gates::measure(n - 1, 0));
  c.append(gates::measure(0, 1));
  c.append(gates::reset(n - 2));
  Gate x = gates::x(n - 1);
  x.condition = Condition{0, 1, 1};
  c.append(x);
  Gate h = gates::h(1);
  h.condition = Condition{1, 1, 0};
  c.append(h);
  for (int i = 0; i < 10; ++i) c.append(ref::random_gate(n, rng, 2, 2));
  c.append(gates::measure(n - 1, 2));
  c.append(gates::measure(n - 2, 3));
  return c;
}

// DistributedState::run with mid-circuit measure, reset and if against Executor::run: the same
// classical bits and the same final state for the same generator, shot after shot.
TEST(DistributedRunCircuit, DynamicRunEqualsExecutor) {
  ref::RefRng rng(18);
  const int n = 10;
  const Circuit c = dynamic_circuit(n, rng);
  Rng a(21), b(21);
  for (int shot = 0; shot < 20; ++shot) {
    DistributedState st(comm(), n);
    StateVector ref(n);
    std::vector<std::uint8_t> got, want;
    st.run(c, a, got);
    Executor().run(c, ref, b, want);
    EXPECT_EQ(got, want);
    EXPECT_LT(max_error(st, ref), kTol);
  }
}

TEST(DistributedRunCircuit, StaticAndDynamicCountsEqual) {
  ref::RefRng rng(17);
  for (int n : {8, 12}) {
    Circuit stat = ref::random_circuit(n, 60, rng, 2);
    stat.append(gates::swap(0, n - 1)).append(gates::h(0));  // at least one SWAP to elide
    Circuit measured(n, n);
    measured.compose(stat);
    for (int q = 0; q < n; ++q) measured.append(gates::measure(q, q));
    for (const Circuit* c : {static_cast<const Circuit*>(&stat), static_cast<const Circuit*>(&measured)}) {
      Rng a(7), b(7);
      const DistributedRun d = run_circuit_distributed(comm(), *c, 2000, a);
      const CircuitRun s = run_circuit(*c, 2000, b);
      EXPECT_EQ(d.run.execution.swaps_elided, s.execution.swaps_elided);
      EXPECT_GT(s.execution.swaps_elided, 0u);
      if (comm().rank() == 0) {
        EXPECT_EQ(d.run.counts, s.counts);
        ASSERT_TRUE(d.run.state.has_value());
        double err = 0.0;
        for (std::uint64_t i = 0; i < s.state->size(); ++i) err = std::max(err, std::abs((*d.run.state)[i] - (*s.state)[i]));
        EXPECT_LT(err, kTol);
      }
    }
    const Circuit dyn = dynamic_circuit(n, rng);
    Rng a(9), b(9);
    const DistributedRun d = run_circuit_distributed(comm(), dyn, 300, a);
    const CircuitRun s = run_circuit(dyn, 300, b);
    EXPECT_TRUE(d.run.dynamic);
    EXPECT_EQ(d.run.execution.swaps_elided, s.execution.swaps_elided);
    if (comm().rank() == 0) {
      EXPECT_EQ(d.run.counts, s.counts);
      EXPECT_GT(d.run.counts.size(), 1u);
    }
  }
}

}  // namespace
}  // namespace qlasim::distributed

namespace qlasim::distributed {
namespace {

// outcome_probabilities and collapse (with and without reset) on every qubit, local and global,
// plain and after an X that relabelled the global ones, against measure.hpp's on one process.
TEST(DistributedMeasure, CollapseEveryQubit) {
  ref::RefRng rng(23);
  const int n = 6;
  for (int q = 0; q < n; ++q) {
    for (int variant = 0; variant < 8; ++variant) {
      const bool one = (variant & 1) != 0, reset = (variant & 2) != 0, flipped = (variant & 4) != 0;
      StateVector ref = random_state(n, rng);
      DistributedState st(comm(), n);
      st.assign(ref.amplitudes());
      if (flipped) {
        st.apply(gates::x(q));
        Executor().apply(ref, gates::x(q));
      }
      const auto [d0, d1] = st.outcome_probabilities(q);
      const auto [p0, p1] = outcome_probabilities(ref, q);
      EXPECT_NEAR(d0, p0, kTol);
      EXPECT_NEAR(d1, p1, kTol);
      const double kept = one ? p1 : p0;
      st.collapse(q, one, kept, reset);
      if (reset) {
        collapse_to_zero(ref, q, one, kept);
      } else {
        collapse(ref, q, one, kept);
      }
      EXPECT_LT(max_error(st, ref), kTol) << "qubit " << q << " outcome " << one << " reset " << reset
                                          << " flipped " << flipped;
      // A later gate on the qubit reads the collapsed (and relabelled) bit.
      st.apply(gates::h(q));
      Executor().apply(ref, gates::h(q));
      EXPECT_LT(max_error(st, ref), kTol);
    }
  }
}

// Dynamic circuits whose mid-circuit operations stay after deferral run branched on the
// distributed state, as run_circuit does in one process: teleportation (measure two qubits, X and
// Z on the third conditioned on the bits), resets of qubits in superposition that are used later,
// `if` on measured bits with later gates, and a measure of two qubits at once. (Which qubits sit on
// global positions then is the look-ahead's choice; CollapseEveryQubit covers every placement.)
Circuit feed_forward_circuit(int n, ref::RefRng& rng) {
  Circuit c(n, 6);
  const int src = 0, mid = 1, dst = n - 1;
  c.append(gates::ry(1.1, src));
  c.append(gates::rz(0.4, src));
  for (int q = 2; q < n - 1; ++q) c.append(gates::h(q));  // the rest in superposition
  c.append(gates::h(mid));
  c.append(gates::cx(mid, dst));
  c.append(gates::cx(src, mid));
  c.append(gates::h(src));
  c.append(gates::measure(src, 0));
  c.append(gates::measure(mid, 1));
  Gate x = gates::x(dst);
  x.condition = Condition{1, 1, 1};
  c.append(x);
  Gate z = gates::z(dst);
  z.condition = Condition{0, 1, 1};
  c.append(z);
  c.append(gates::ry(-1.1, dst));  // undoes the teleported rotation (rz before it is only a phase)
  // Resets of qubits in superposition, used afterwards (so not deferred).
  c.append(gates::reset(n - 2));
  c.append(gates::cx(n - 2, 2));
  c.append(gates::reset(n - 3));
  c.append(gates::measure(2, 2));
  Gate h = gates::h(3);
  h.condition = Condition{2, 1, 1};
  c.append(h);
  for (int i = 0; i < 12; ++i) c.append(ref::random_gate(n, rng, 1, 2));
  Gate m = gates::measure(0, 3);
  m.targets = {0, 3};
  m.clbits = {3, 4};
  c.append(m);
  Gate y = gates::ry(0.7, n - 3);
  y.condition = Condition{3, 2, 2};
  c.append(y);
  c.append(gates::measure(dst, 5));
  c.append(gates::measure(n - 3, 2));
  return c;
}

void expect_same_execution(const ExecutionStats& d, const ExecutionStats& s) {
  EXPECT_EQ(d.method, s.method);
  EXPECT_EQ(d.fusion, s.fusion);
  EXPECT_EQ(d.segments, s.segments);
  EXPECT_EQ(d.deferred, s.deferred);
  EXPECT_EQ(d.branches, s.branches);
  EXPECT_EQ(d.certain, s.certain);
  EXPECT_EQ(d.shot_by_shot, s.shot_by_shot);
  EXPECT_EQ(d.max_live_states, s.max_live_states);
  EXPECT_EQ(d.budget_states, s.budget_states);
}

TEST(DistributedRunCircuit, BranchingEqualsOneProcess) {
  ref::RefRng rng(29);
  for (int n : {7, 9}) {
    const Circuit c = feed_forward_circuit(n, rng);
    // budget_states = 64 (no limit hit), then 3 (branches give way to shot-by-shot runs), then no
    // branching at all; the same options as one process (the budget for the whole state).
    for (std::uint64_t states : {64u, 3u, 0u}) {
      ExecutionOptions one;
      one.branch = states != 0;
      one.defer_measurements = states != 0;
      one.branch_memory_bytes = std::max<std::uint64_t>(states, 2) * StateVector::bytes_needed(n);
      const std::uint64_t shots = states == 64 ? 300 : (states == 3 ? 40 : 12);
      Rng a(31 + static_cast<std::uint64_t>(n)), b(31 + static_cast<std::uint64_t>(n));
      const DistributedRun d = run_circuit_distributed(comm(), c, shots, a, one);
      const CircuitRun s = run_circuit(c, shots, b, {}, one);
      EXPECT_TRUE(d.run.dynamic);
      expect_same_execution(d.run.execution, s.execution);
      EXPECT_EQ(a(), b());  // the generators advanced alike
      if (states == 64) {
        EXPECT_GT(s.execution.branches, 3u);
        EXPECT_EQ(s.execution.shot_by_shot, 0u);
      }
      if (states == 3) {
        EXPECT_GT(s.execution.shot_by_shot, 0u);
      }
      // On the distributed state, not on a whole copy per rank: the state is split and exchanges.
      EXPECT_EQ(d.global_qubits, global_qubits_for(n, ranks()));
      if (ranks() > 1) {
        EXPECT_GT(d.stats.exchanges, 0u);
      }
      if (comm().rank() == 0) {
        EXPECT_EQ(d.run.counts, s.counts) << n << " qubits, " << states << " states";
        EXPECT_GT(d.run.counts.size(), 4u);
      }
    }
  }
}

// Qubits added to a state in use (an OpenQASM 3 declaration after gates) start in |0> on new local
// positions; the amplitudes keep their logical indices, after a permuted and relabelled layout too.
TEST(DistributedState, AddQubitsKeepsTheState) {
  ref::RefRng rng(37);
  const int n = 5, k = 2;
  const Circuit before = ref::random_circuit(n, 30, rng, 1);
  DistributedState st(comm(), n);
  StateVector small(n);
  st.run(before);
  // The X below on the qubit at the top position: global on 2 and 4 ranks, so a relabel there.
  const int top = static_cast<int>(std::find(st.layout().begin(), st.layout().end(), n - 1) - st.layout().begin());
  if (ranks() > 1) {
    ASSERT_GE(st.layout()[static_cast<std::size_t>(top)], st.num_local());
  }
  st.apply(gates::x(top));
  Executor().run(before, small);
  Executor().apply(small, gates::x(top));
  st.add_qubits(k);
  StateVector ref(n + k);
  std::copy_n(small.data(), small.size(), ref.data());
  EXPECT_EQ(st.num_qubits(), n + k);
  EXPECT_LT(max_error(st, ref), kTol);
  const Circuit after = ref::random_circuit(n + k, 30, rng, 1);
  st.run(after);
  Executor().run(after, ref);
  EXPECT_LT(max_error(st, ref), kTol);
}

// Programs with run-time classical control (a loop until a measurement succeeds, a register of
// three qubits measured at once, a declaration after gates, resets, if on a measured bit):
// DistributedMachine against StateMachine, the same counts for the same seed.
TEST(DistributedProgram, SameCountsAsOneProcess) {
  const std::string with_bits =
      "include \"stdgates.inc\";\nqubit[3] q;\nbit[3] m;\nbit ok = 1;\nuint n = 0;\nry(0.9) q[0];\n"
      "while (ok == 1 && n < 5) {\n  reset q[1];\n  h q[1];\n  cx q[1], q[2];\n  ok = measure q[1];\n  n += 1;\n}\n"
      "qubit[3] more;\nh more[0];\ncx more[0], q[2];\ncx q[0], more[1];\nry(0.5) more[2];\n"
      "m = measure more;\nif (m[0] == 1) { reset q[2]; h q[2]; }\nbit r = measure q[2];\n";
  const std::string resets =
      "include \"stdgates.inc\";\nqubit[4] q;\nbit[4] c;\nbit go = 1;\nuint n = 0;\n"
      "while (go == 1 && n < 3) {\n  h q[0];\n  cx q[0], q[3];\n  ry(0.7) q[2];\n  c = measure q;\n"
      "  go = c[0];\n  reset q[0];\n  n += 1;\n}\n";
  for (const std::string* text : {&with_bits, &resets}) {
    const qasm::Program p = qasm::load(*text, "t.qasm");
    ASSERT_FALSE(p.is_static());
    Rng a(41), b(41);
    DistributedMachine dm(comm(), a);
    int dn = 0, dc = 0, sn = 0, sc = 0;
    const auto got = run_program_shots(p, 150, dm, &dn, &dc);
    const auto want = run_program_shots(p, 150, b, &sn, &sc);
    EXPECT_EQ(got, want);
    EXPECT_EQ(dn, sn);
    EXPECT_EQ(dc, sc);
    EXPECT_GT(got.size(), 3u);
    EXPECT_EQ(a(), b());  // the generators advanced alike
    if (ranks() > 1) {  // on the split state
      EXPECT_GT(dm.stats().exchanges, 0u);
    }
  }
}

// A copy of the state (a branch) counts its exchanges with the state it was copied from, and the
// copies share one pair of exchange buffers; the original is unchanged by the copy's gates.
TEST(DistributedState, CopiesShareExchangeCounts) {
  if (ranks() < 2) GTEST_SKIP() << "needs global qubits";
  const int n = 4;
  DistributedState st(comm(), n);
  st.apply(gates::h(0));
  const std::uint64_t before = st.stats().exchanges;
  {
    DistributedState copy(st);
    const int global = n - 1;
    ASSERT_GE(copy.layout()[global], copy.num_local());
    copy.apply(gates::h(global));  // an exchange, in the copy
    EXPECT_EQ(copy.stats().exchanges, before + 1);
  }
  EXPECT_EQ(st.stats().exchanges, before + 1);
  StateVector ref(n);
  Executor().apply(ref, gates::h(0));
  EXPECT_LT(max_error(st, ref), kTol);
}

}  // namespace
}  // namespace qlasim::distributed

namespace qlasim::distributed {
namespace {

// A chunk size that is not a power of two, or more than one MPI message holds, is refused by name.
TEST(DistributedState, ChunkSizeRefused) {
  for (std::size_t chunk : {std::size_t{0}, std::size_t{96}, Comm::kMaxMessage * 2}) {
    DistributedOptions opt;
    opt.chunk_amplitudes = chunk;
    try {
      DistributedState st(comm(), 4, opt);
      ADD_FAILURE() << chunk << " was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("chunk_amplitudes is " + std::to_string(chunk) + ", allowed a power of two"),
                std::string::npos)
          << e.what();
    }
  }
  DistributedOptions opt;
  opt.chunk_amplitudes = Comm::kMaxMessage;
  EXPECT_NO_THROW(DistributedState(comm(), 4, opt));
}

// The look-ahead of a segment reads the gates after it. On 2 ranks and 4 qubits (3 local): H on
// qubits 0..3 needs qubit 3 (global) local, and every local qubit is free at that point. Reading
// only the segment, all three are never needed again and the highest position (qubit 2) goes,
// so the next segment's H on qubit 2 exchanges again: 2 exchanges. Reading the next segment too,
// qubit 2 is kept and qubit 1 goes: 1 exchange.
TEST(DistributedLookahead, SegmentSeesTheGatesAfterIt) {
  if (ranks() != 2) GTEST_SKIP() << "the hand-checked counts are for 2 ranks";
  Circuit first(4), next(4);
  for (int q = 0; q < 4; ++q) first.append(gates::h(q));
  next.append(gates::h(2));
  StateVector ref(4);
  Executor().run(first, ref);
  Executor().run(next, ref);
  for (bool later : {false, true}) {
    DistributedState st(comm(), 4);
    st.run(first, later ? std::span<const Gate>(next.ops()) : std::span<const Gate>());
    st.run(next);
    EXPECT_EQ(st.stats().exchanges, later ? 1u : 2u);
    EXPECT_LT(max_error(st, ref), kTol);
  }
}

// A fresh state's layout reads past a measure in the gates after its segment: H on qubit 3 comes
// only after it, so qubit 2 (never needed) goes global, not qubit 3 (the highest, as before).
TEST(DistributedLookahead, InitialLayoutSeesPastAMeasure) {
  if (ranks() != 2) GTEST_SKIP() << "the hand-checked counts are for 2 ranks";
  Circuit first(4, 1), next(4);
  first.append(gates::h(0)).append(gates::h(1));
  next.append(gates::h(3));
  Circuit later(4, 1);
  later.append(gates::measure(0, 0)).append(gates::h(3));
  StateVector ref(4);
  Executor().run(first, ref);
  Executor().run(next, ref);
  DistributedState st(comm(), 4);
  st.run(first, later.ops());
  st.run(next);
  EXPECT_EQ(st.stats().exchanges, 0u);
  EXPECT_LT(max_error(st, ref), kTol);
}

// The exchanges of the old look-ahead, one segment at a time, as the slow obvious reference: the
// body cut as run_circuit cuts it, each segment run with the look-ahead reading only its own
// gates and a conditioned gate that holds none, then the return to logical order that sampling
// makes. For circuits whose measures certainly read 0 (one path, no branch, no collapse).
std::uint64_t exchanges_segment_by_segment(const Circuit& c) {
  const BodySteps body = cut_body(split_run(c, true, true).body);
  DistributedState st(comm(), c.num_qubits(), {}, max_local_targets(c));
  const std::vector<std::uint8_t> zeros(static_cast<std::size_t>(c.num_clbits()), 0);
  for (const BodySteps::Step& step : body.steps) {
    if (step.segment) {
      st.run(body.segments[step.index]);
    } else if (const Gate& g = body.ops[step.index]; g.condition && condition_holds(g, zeros)) {
      st.apply(g);
    }
  }
  st.canonicalize();
  return st.stats().exchanges;
}

// The same for a conditioned gate that holds, through run_circuit_distributed, on 2 ranks and 4
// qubits: qubit 0 is measured first (certainly 0), H on 0..2, then `if (c0 == 0) h q3` needs qubit
// 3 local, then H on 2 and 3. Reading the gates after it, the conditioned H evicts qubit 1 (never
// needed again), and the last segment runs locally: 1 exchange, and 1 more to return to logical
// order for sampling. Segment by segment it evicts qubit 2 (the highest position), whose H then
// exchanges again (evicting qubit 1), and the return takes one more: 3.
TEST(DistributedLookahead, ConditionedGateSeesTheGatesAfterIt) {
  if (ranks() != 2) GTEST_SKIP() << "the hand-checked counts are for 2 ranks";
  Circuit c(4, 4);
  c.append(gates::measure(0, 0)).append(gates::h(0)).append(gates::h(1)).append(gates::h(2));
  Gate held = gates::h(3);
  held.condition = Condition{0, 1, 0};
  c.append(held).append(gates::h(2)).append(gates::h(3));
  for (int q = 1; q < 4; ++q) c.append(gates::measure(q, q));
  Rng a(3), b(3);
  const DistributedRun d = run_circuit_distributed(comm(), c, 400, a);
  const CircuitRun s = run_circuit(c, 400, b);
  EXPECT_EQ(d.stats.exchanges, 2u);
  EXPECT_EQ(exchanges_segment_by_segment(c), 3u);
  if (comm().rank() == 0) {
    EXPECT_EQ(d.run.counts, s.counts);
    EXPECT_EQ(d.run.counts.size(), 2u);  // c1 is 0 or 1; q2 and q3 are back to |0>
  }
}

// A dynamic circuit (qubit 0 measured first, while certainly |0>) cut into segments by gates
// conditioned on that bit, in turn one that never holds and an H that always does (on the first
// qubit of the next segment): segments of H on every qubit alternate with short ones on a qubit
// or two, which a segment-by-segment look-ahead evicts just before they are needed. Fewer
// exchanges than the reference above, no branch, and the counts of one process.
TEST(DistributedLookahead, DynamicCircuitExchangesLess) {
  if (ranks() < 2) GTEST_SKIP() << "needs global qubits";
  const int n = 8;
  Circuit c(n, n);
  c.append(gates::measure(0, 0));
  const std::vector<std::vector<int>> rounds = {{0, 1, 2, 3, 4, 5, 6, 7}, {6}, {0, 1, 2, 3, 4, 5, 6, 7}, {5}, {3, 4, 5, 6, 7}, {6, 5}};
  for (int rep = 0; rep < 2; ++rep) {
    for (std::size_t r = 0; r < rounds.size(); ++r) {
      for (int q : rounds[r]) c.append(gates::h(q));
      Gate cut = r % 2 == 0 ? gates::x(0) : gates::h(rounds[(r + 1) % rounds.size()][0]);
      cut.condition = Condition{0, 1, r % 2 == 0 ? 1u : 0u};
      c.append(cut);
    }
  }
  for (int q = 1; q < n; ++q) c.append(gates::h(q)).append(gates::measure(q, q));
  Rng a(5), b(5);
  const DistributedRun d = run_circuit_distributed(comm(), c, 500, a);
  const CircuitRun s = run_circuit(c, 500, b);
  const std::uint64_t old = exchanges_segment_by_segment(c);
  EXPECT_LT(d.stats.exchanges, old);  // 7 < 10 on 2 ranks, 14 < 17 on 4
  EXPECT_EQ(d.run.execution.branches, 0u);
  EXPECT_EQ(a(), b());
  if (comm().rank() == 0) {
    EXPECT_EQ(d.run.counts, s.counts);
    EXPECT_GT(d.run.counts.size(), 4u);
  }
}

}  // namespace
}  // namespace qlasim::distributed
