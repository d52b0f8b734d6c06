// A sweep spread over shares (qla::RunShare, what `mpirun qlasim learn` gives each rank): the
// shares' runs merged and summarised equal the sweep run in one piece (timings aside), for any
// share count; bad bytes are refused.
#include <gtest/gtest.h>

#include <string>

#include "circuit/error.hpp"
#include "qla/experiment.hpp"

using namespace qlasim;
using namespace qlasim::qla;

namespace {

ExperimentConfig sweep() {
  ExperimentConfig c;
  c.map = "open13";
  c.agents = {"qla-phase", "td", "qla-parallel"};
  c.episodes = 60;
  c.seeds = 3;
  c.seed = 5;
  c.threads = 2;
  return c;
}

std::string untimed_table(const ExperimentResult& r) {
  ExperimentResult copy = r;
  for (auto& a : copy.agents) a.wall_seconds = 0;
  for (auto& run : copy.runs) run.wall_seconds = 0;
  return to_csv(copy) + to_json(copy);
}

TEST(RunShares, MergedSharesEqualOneRun) {
  const ExperimentConfig cfg = sweep();
  const ExperimentResult whole = run_experiment(cfg);
  for (std::size_t count : {1u, 2u, 4u, 11u}) {
    ExperimentResult merged;
    for (std::size_t i = 0; i < count; ++i) {
      const RunShare share{i, count, false};
      ExperimentResult part = run_experiment(cfg, {}, {}, CheckpointOptions{}, share);
      EXPECT_TRUE(part.agents.empty());
      for (std::size_t k = 0; k < part.runs.size(); ++k) EXPECT_EQ(part.runs[k].agent.empty(), !share.owns(k));
      if (i == 0) {
        merged = part;
      } else {
        merge_runs(merged, serialize_runs(part, share), "share " + std::to_string(i));
      }
    }
    summarise_experiment(cfg, merged);
    EXPECT_EQ(untimed_table(merged), untimed_table(whole)) << count << " shares";
  }
}

TEST(RunShares, RefusesMissingRunsAndBadBytes) {
  const ExperimentConfig cfg = sweep();
  ExperimentResult part = run_experiment(cfg, {}, {}, CheckpointOptions{}, RunShare{0, 2, false});
  EXPECT_THROW(summarise_experiment(cfg, part), InvalidArgument);  // share 1's runs are missing
  const std::string bytes = serialize_runs(part, RunShare{0, 2, false});
  EXPECT_THROW(merge_runs(part, bytes.substr(0, bytes.size() - 3), "cut"), InvalidArgument);
  ExperimentResult other;
  other.runs.resize(2);  // another sweep's size
  EXPECT_THROW(merge_runs(other, bytes, "size"), InvalidArgument);
  EXPECT_THROW(run_experiment(cfg, {}, {}, CheckpointOptions{}, RunShare{2, 2, false}), InvalidArgument);
}

}  // namespace
