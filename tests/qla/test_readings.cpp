// The readings of the literal qla rule (--reading): each one's defining behaviour on a corridor
// S . G small enough to follow by hand. With alpha 1 and k 1, the move 1 -> G sets V(1) = 100 and
// L = min(int(100), L_max) = 1; the blocked move "up" in cell 1 then gives V(1) = -1 + 0.99 * 100
// = 98 and L = int(-1 + 98) -> 1 on "up". Every register change runs compiled gates.
#include <gtest/gtest.h>

#include <string>

#include "circuit/error.hpp"
#include "qla/agents.hpp"
#include "qla/experiment.hpp"

using namespace qlasim;
using namespace qlasim::qla;

namespace {

constexpr int kUp = 0, kLeft = 2, kRight = 3;

struct Corridor {
  Gridworld world = Gridworld::parse("S.G\n", "corridor");
  Rng rng{5};
  std::unique_ptr<Agent> agent;
  explicit Corridor(QlaReading reading, double k = 1.0, const char* name = "qla") {
    AgentSettings st = default_settings(name);
    st.alpha = 1.0;
    st.k = k;
    st.reading = reading;
    agent = make_agent(name, world, st);
  }
  void move(int s, int a) { agent->step(s, a, world.step(s, a), rng); }
  double p(int s, int a) const { return agent->registers()->probability(s, a); }
  std::uint64_t updates() const { return agent->counters().updates; }
};

constexpr double kTol = 1e-12;

}  // namespace

TEST(Readings, NamesRoundTripAndBadNamesAreRefused) {
  for (const auto& n : reading_names()) EXPECT_EQ(reading_name(parse_reading(n)), n);
  try {
    parse_reading("frozen");
    ADD_FAILURE() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'frozen'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("skip-replay"), std::string::npos) << e.what();
  }
}

TEST(Readings, PaperAccumulatesSoASecondIterationUndoesTheFirst) {
  Corridor c(QlaReading::Paper);
  c.move(1, kRight);
  EXPECT_NEAR(c.p(1, kRight), 1.0, kTol);
  c.move(1, kRight);  // the same reinforcement again over-rotates: back to 1/4
  EXPECT_NEAR(c.p(1, kRight), 0.25, kTol);
  c.move(1, kUp);
  EXPECT_EQ(c.updates(), 3u);
  EXPECT_EQ(c.agent->registers()->info(1).iterations, 3u);
}

TEST(Readings, FreezeStopsARegisterOnceAnActionHasLmaxIterations) {
  Corridor c(QlaReading::Freeze);
  c.move(1, kRight);
  EXPECT_NEAR(c.p(1, kRight), 1.0, kTol);
  c.move(1, kRight);  // frozen: neither the same action ...
  c.move(1, kUp);     // ... nor another one changes it
  EXPECT_NEAR(c.p(1, kRight), 1.0, kTol);
  EXPECT_EQ(c.updates(), 1u);
  EXPECT_EQ(c.agent->greedy(1), kRight);
}

TEST(Readings, FreshReplacesTheRegisterByTheLatestUpdateAlone) {
  Corridor c(QlaReading::Fresh);
  c.move(1, kRight);
  EXPECT_NEAR(c.p(1, kRight), 1.0, kTol);
  c.move(1, kUp);  // re-prepared, then one iteration on "up": deterministic on up
  EXPECT_NEAR(c.p(1, kUp), 1.0, kTol);
  EXPECT_EQ(c.updates(), 2u);
  // Its accumulated circuit is the preparation plus that one update.
  const RegisterInfo& inf = c.agent->registers()->info(1);
  EXPECT_EQ(inf.updates, 1u);
  EXPECT_EQ(inf.iterations, 1u);
  // The gates counted include the re-preparation (2 H) on top of both updates.
  EXPECT_EQ(c.agent->counters().gates, c.agent->counters().update_gates + 4u);
}

TEST(Readings, SkipReplayLearnsBackwardAtTheEndAndSkipsTargetsAlreadyReached) {
  Corridor c(QlaReading::SkipReplay);
  c.move(0, kRight);
  c.move(1, kRight);
  // Nothing is learned during the episode.
  EXPECT_EQ(c.updates(), 0u);
  EXPECT_NEAR(c.p(0, kRight), 0.25, kTol);
  c.agent->end_episode();
  // Backward: 1 -> G first (V(1) = 100), so 0 -> 1 already sees it: V(0) = 98, L = int(99) -> 1.
  // Replayed forward, V(1) would still be 0 for 0 -> 1 and L = int(-1) would leave cell 0 alone.
  EXPECT_NEAR(c.p(1, kRight), 1.0, kTol);
  EXPECT_NEAR(c.p(0, kRight), 1.0, kTol);
  EXPECT_EQ(c.updates(), 2u);
  // The same episode again: both registers are at their targets, so both updates are skipped
  // (paper would send them back to 1/4).
  c.move(0, kRight);
  c.move(1, kRight);
  c.agent->end_episode();
  EXPECT_EQ(c.updates(), 2u);
  EXPECT_NEAR(c.p(0, kRight), 1.0, kTol);
  // Another action is not within theta/2 of its target: it is applied.
  c.move(1, kLeft);
  c.agent->end_episode();
  EXPECT_EQ(c.updates(), 3u);
  EXPECT_LT(c.p(1, kRight), 0.5);
}

// L = min(int(k (r + V)), L_max) is clamped in floating point: k = 1e20 or 1e308 gives L_max
// (here 1), not an overflowed integer conversion and no update (as before the fix); a huge
// negative k (r + V) gives no update. Every reading, and qla-phase's min(max_phase, k delta).
TEST(Readings, AHugeKGivesLmaxIterationsInEveryReading) {
  for (const double k : {1e20, 1e308}) {
    for (const auto& name : reading_names()) {
      Corridor c(parse_reading(name), k);
      c.move(0, kUp);  // blocked: V(0) = -1, k (r + V(0)) = -2k (-inf for 1e308): no update
      c.agent->end_episode();
      EXPECT_EQ(c.updates(), 0u) << name << " k " << k;
      c.move(1, kRight);
      c.agent->end_episode();  // skip-replay learns here; the others already did
      EXPECT_EQ(c.updates(), 1u) << name << " k " << k;
      EXPECT_EQ(c.agent->registers()->info(1).iterations, 1u) << name << " k " << k;
      EXPECT_NEAR(c.p(1, kRight), 1.0, kTol) << name << " k " << k;
    }
    Corridor phase(QlaReading::Paper, k, "qla-phase");
    phase.move(1, kRight);  // phase min(pi, k delta) (1 - 1/4)
    EXPECT_EQ(phase.updates(), 1u) << "qla-phase k " << k;
    EXPECT_GT(phase.p(1, kRight), 0.25) << "qla-phase k " << k;
  }
}

TEST(Readings, TheExperimentCallsTheEpisodeEndSoSkipReplayLearnsThroughIt) {
  ExperimentConfig cfg;
  cfg.map = "open13";
  cfg.agents = {"qla"};
  cfg.reading = QlaReading::SkipReplay;
  cfg.k = 0.2;
  cfg.episodes = 3;
  cfg.seeds = 1;
  const ExperimentResult r = run_experiment(cfg);
  EXPECT_GT(r.runs.front().totals.updates, 0u);
  // Iterations applied by the replay are counted in the episode that ended.
  std::uint64_t sum = 0;
  for (const auto& e : r.runs.front().episodes) sum += e.iterations;
  EXPECT_EQ(sum, r.runs.front().totals.iterations);
  EXPECT_NE(to_json(r).find("\"reading\": \"skip-replay\""), std::string::npos);
}

TEST(PhaseGuard, ProbabilityAfterIsTheUpdatesEffectAndLeavesTheRegisterAlone) {
  // Mixed phase updates leave the {|a>, |a0>} plane; from such a register some updates lower the
  // marked action's probability, which is what the qla-phase / qla-parallel guard looks for.
  RegisterBank bank(1, 4, false);
  int lowered = 0;
  for (int i = 0; i < 40; ++i) {
    const UpdateKey key{static_cast<std::uint32_t>(1 + 2 * (i % 2)), 1, true, 5 + (i * 7) % 20, 5 + (i * 7) % 20};
    const std::uint32_t id = bank.update_id(key);
    const double before = bank.probability(0, static_cast<int>(key.action));
    std::uint64_t gates = 0;
    const double predicted = bank.probability_after(0, id, static_cast<int>(key.action), gates);
    EXPECT_EQ(bank.probability(0, static_cast<int>(key.action)), before);  // unchanged by the trial
    EXPECT_EQ(gates, bank.update(id).gates);
    bank.apply(0, id);
    EXPECT_NEAR(bank.probability(0, static_cast<int>(key.action)), predicted, 1e-14);
    lowered += predicted < before ? 1 : 0;
  }
  EXPECT_GT(lowered, 0);  // the case the guard exists for does occur
}

TEST(PhaseGuard, ParallelConvergesOnOpen13WhereAlternatingTargetsUsedToUndoIt) {
  // open13 has two optimal moves in most cells; without the guard seed 1001 of qla-parallel
  // needed 1141 episodes (docs/qla.md). 40 episodes, 2 seeds: each converges within 10.
  ExperimentConfig cfg;
  cfg.map = "open13";
  cfg.agents = {"qla-parallel"};
  cfg.episodes = 40;
  cfg.seeds = 2;
  cfg.seed = 1000;
  const ExperimentResult r = run_experiment(cfg);
  for (const auto& c : r.agents.front().per_seed) {
    ASSERT_TRUE(c.has_value());
    EXPECT_LE(*c, 10);
  }
}

TEST(PhaseGuard, ARegisterStuckForMatchedPhasesIsRaisedByTheConjugateDiffusion) {
  // Alternating phase updates on two actions can turn a register's amplitude of an action against
  // its mean amplitude: then every phase-matched update (phi = varphi) on it lowers its probability
  // and the guard alone refuses them all. Find such a register (a fixed sequence), and check that the
  // conjugate diffusion phase (phi = x, varphi = -x), the escape qla-phase tries next, raises it
  // for some phases (for the register this sequence finds: 5 of the 64 levels).
  RegisterBank bank(1, 4, false);
  constexpr int kDown = 1;
  auto trial = [&](int phi, int varphi) {
    std::uint64_t gates = 0;
    return bank.probability_after(0, bank.update_id(UpdateKey{kDown, 1, true, phi, varphi}), kDown, gates);
  };
  bool stuck = false;
  for (int i = 0; i < 400 && !stuck; ++i) {
    const int level = 4 + (i * 11) % 29;
    bank.apply(0, bank.update_id(UpdateKey{static_cast<std::uint32_t>(i % 3 == 2 ? kDown : kLeft), 1, true, level, level}));
    const double p = bank.probability(0, kDown);
    if (p < 0.05 || p > 0.9) continue;
    stuck = true;
    for (int l = 1; l <= kPhaseLevels && stuck; ++l) stuck = trial(l, l) <= p;
  }
  ASSERT_TRUE(stuck) << "no register found on which every matched update lowers p(down)";
  const double p = bank.probability(0, kDown);
  int raised = 0;
  for (int l = 1; l <= kPhaseLevels; ++l) raised += trial(l, -l) > p ? 1 : 0;
  EXPECT_GT(raised, 0) << "p(down) = " << p;
}

TEST(PhaseGuard, TheEscapeUnsticksPaper13Seed114) {
  // Seed 114 of qla-phase (k 0.01, alpha 0.5) on paper13: without the escape the register at the
  // junction (9,5) got stuck at p(down) = 0.41 (every matched update lowering it) and the run never
  // converged in 3000 episodes (docs/qla.md); with it, the greedy path is optimal from episode 45.
  ExperimentConfig cfg;
  cfg.map = "paper13";
  cfg.agents = {"qla-phase"};
  cfg.k = 0.01;
  cfg.alpha = 0.5;
  cfg.episodes = 200;
  cfg.seeds = 1;
  cfg.seed = 114;
  const ExperimentResult r = run_experiment(cfg);
  ASSERT_TRUE(r.agents.front().per_seed.front().has_value());
  EXPECT_LE(*r.agents.front().per_seed.front(), 100);
}

TEST(QlaQ, TheRegisterFollowsArgmaxQAndKeepsASmallExploration) {
  // Corridor S . G, defaults (alpha 0.9, max phase 2.6 = level 53): the move 1 -> G sets
  // Q(1, right) = 0.9 * 100 = 90, the only maximum, so the register of cell 1 is re-prepared and
  // given one phase-matched iteration on "right": p(right) = 0.99620..., each other action 0.00127...
  Gridworld world = Gridworld::parse("S.G\n", "corridor");
  Rng rng{3};
  auto agent = make_agent("qla-q", world, default_settings("qla-q"));
  const RegisterBank& bank = *agent->registers();
  agent->step(1, kRight, world.step(1, kRight), rng);
  EXPECT_NEAR(bank.probability(1, kRight), 0.99620478467, 1e-9);
  EXPECT_NEAR(bank.probability(1, kUp), 0.00126507178, 1e-9);
  EXPECT_EQ(agent->greedy(1), kRight);
  EXPECT_EQ(agent->counters().updates, 1u);
  // A blocked move (s' = s, r = -1) sets Q(1, up) = 0.9 (-1 + 0.99 * 90) = 79.29 < 90: right stays
  // the target, the register is left alone.
  agent->step(1, kUp, world.step(1, kUp), rng);
  EXPECT_EQ(agent->counters().updates, 1u);
  EXPECT_NEAR(bank.probability(1, kRight), 0.99620478467, 1e-9);
  // Cell 0: "right" into cell 1 gives Q(0, right) = 79.29 > 0 = Q(0, others).
  agent->step(0, kRight, world.step(0, kRight), rng);
  EXPECT_EQ(agent->greedy(0), kRight);
  // Max phase pi makes the register exactly the target.
  AgentSettings st = default_settings("qla-q");
  st.max_phase = 3.141592653589793;
  auto exact = make_agent("qla-q", world, st);
  exact->step(1, kRight, world.step(1, kRight), rng);
  EXPECT_NEAR(exact->registers()->probability(1, kRight), 1.0, 1e-12);
}

TEST(QlaQ, ConvergesOnOpen13) {
  // Every seed of the aim table converges; seeds 1 and 2 within 300 episodes.
  ExperimentConfig cfg;
  cfg.map = "open13";
  cfg.agents = {"qla-q"};
  cfg.episodes = 300;
  cfg.seeds = 2;
  cfg.seed = 1;
  const ExperimentResult r = run_experiment(cfg);
  EXPECT_EQ(r.agents.front().converged_seeds, 2);
}
