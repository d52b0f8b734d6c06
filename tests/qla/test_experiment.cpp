// Agents and experiments: convergence on open13 for fixed seeds, the literal qla's cap, the
// parallel sweep, reproducibility across thread counts, CSV / JSON shape, circuit dumps.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "circuit/error.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/stats.hpp"
#include "circuit/io.hpp"
#include "qla/experiment.hpp"

using namespace qlasim;
using namespace qlasim::qla;

namespace {

ExperimentConfig small(std::vector<std::string> agents, int episodes, int seeds) {
  ExperimentConfig c;
  c.map = "open13";
  c.agents = std::move(agents);
  c.episodes = episodes;
  c.seeds = seeds;
  c.seed = 7;
  return c;
}

// The summary of td runs that converged at these episodes (nullopt: never), built by hand.
ExperimentResult summarised(const std::vector<std::optional<int>>& converged) {
  const ExperimentConfig c = small({"td"}, 1, static_cast<int>(converged.size()));
  ExperimentResult r;
  for (std::size_t i = 0; i < converged.size(); ++i) {
    RunResult run;
    run.agent = "td";
    run.seed = c.seed + i;
    run.episodes.resize(1);
    run.episodes[0].steps = 20;
    run.converged = converged[i];
    r.runs.push_back(run);
  }
  summarise_experiment(c, r);
  return r;
}

// The table's row of agent `agent`.
std::string table_row(const ExperimentResult& r, const std::string& agent) {
  std::istringstream in(to_table(r));
  for (std::string l; std::getline(in, l);)
    if (l.starts_with(agent + " ")) return l;
  return "";
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  return out;
}

}  // namespace

TEST(Learning, TdAndQlaPhaseConvergeOnOpen13) {
  // Fixed seeds; the calibration in qla-algorithm.md has Q-learning converge in a few hundred
  // episodes at alpha 0.1, and qla-phase at its defaults converges on every seed of the sweep
  // in docs/qla.md within 1000 episodes.
  const ExperimentResult r = run_experiment(small({"td", "qla-phase"}, 1000, 2));
  for (const auto& a : r.agents) {
    EXPECT_EQ(a.converged_seeds, 2) << a.agent;
    // After convergence the greedy path is optimal, and the behaviour has to be close to it.
    EXPECT_LT(a.final_steps_mean, 40.0) << a.agent;
  }
  EXPECT_EQ(r.optimal_steps, 20);
}

TEST(Learning, GreedyCheckFollowsTheAgentsPolicy) {
  const Gridworld g = Gridworld::load("open13");
  // A fresh td agent's greedy action is 0 (up) everywhere: it never reaches the goal.
  auto td = make_agent("td", g, default_settings("td"));
  EXPECT_FALSE(greedy_is_optimal(*td, g));
}

TEST(Learning, LiteralQlaAppliesAtMostLmaxIterationsPerUpdate) {
  // k = 1 makes k (r + V(s')) large on every goal transition; L is capped at L_max = 1 for 4 actions.
  ExperimentConfig c = small({"qla"}, 30, 1);
  c.k = 1.0;
  const ExperimentResult r = run_experiment(c);
  const auto& run = r.runs.front();
  ASSERT_GT(run.totals.updates, 0u);
  EXPECT_EQ(run.totals.iterations, run.totals.updates);
  // One plain iteration on 2 qubits: 9 diffusion gates plus the oracle (1 cz and 0, 2 or 4 x).
  EXPECT_GE(r.agents.front().gates_per_update, 9.0);
  EXPECT_LE(r.agents.front().gates_per_update, 13.0);
}

TEST(Learning, ParallelAgentUpdatesManyStatesPerStep) {
  const ExperimentResult r = run_experiment(small({"qla-parallel"}, 5, 1));
  EXPECT_GT(r.runs.front().totals.updates, r.agents.front().env_steps);
}

TEST(Learning, EpisodesEndAtTheStepCap) {
  ExperimentConfig c = small({"qla"}, 3, 1);
  c.max_steps = 7;
  const ExperimentResult r = run_experiment(c);
  for (const auto& e : r.runs.front().episodes) EXPECT_LE(e.steps, 7);
}

TEST(Experiment, ReproducibleWhateverTheThreadCount) {
  ExperimentConfig c = small({"qla", "qla-phase", "td", "sarsa"}, 40, 3);
  c.threads = 1;
  const std::string one = to_csv(run_experiment(c));
  c.threads = 3;
  const std::string three = to_csv(run_experiment(c));
  EXPECT_EQ(one, three);
  c.seed = 8;  // and the seed matters
  EXPECT_NE(to_csv(run_experiment(c)), one);
}

TEST(Experiment, CsvShape) {
  const ExperimentResult r = run_experiment(small({"qla-phase", "td"}, 12, 2));
  std::stringstream csv(to_csv(r));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "agent,seed,episode,steps,return,grover_iterations,gates_executed");
  int rows = 0;
  while (std::getline(csv, line)) {
    const auto f = split(line);
    ASSERT_EQ(f.size(), 7u) << line;
    EXPECT_TRUE(f[0] == "qla-phase" || f[0] == "td");
    const int steps = std::stoi(f[3]);
    EXPECT_GE(steps, 1);
    // return = -1 per step, +100 instead on the goal step (or -steps if the cap ended the episode)
    const double ret = std::stod(f[4]);
    EXPECT_TRUE(ret == 101.0 - steps || ret == -static_cast<double>(steps)) << line;
    if (f[0] == "td") {
      EXPECT_EQ(f[5], "0");
    }
    ++rows;
  }
  EXPECT_EQ(rows, 2 * 2 * 12);
}

TEST(Experiment, JsonShape) {
  const ExperimentResult r = run_experiment(small({"qla", "td"}, 10, 3));
  const auto j = nlohmann::json::parse(to_json(r));
  EXPECT_EQ(j.size(), 6u);
  EXPECT_EQ(j.at("map"), "open13");
  EXPECT_EQ(j.at("optimal_steps"), 20);
  EXPECT_EQ(j.at("episodes"), 10);
  EXPECT_EQ(j.at("first_seed"), 7);
  EXPECT_EQ(j.at("seeds"), 3);
  ASSERT_EQ(j.at("agents").size(), 2u);
  for (const char* name : {"qla", "td"}) {
    const auto& a = j.at("agents").at(name);
    EXPECT_EQ(a.size(), 6u);
    const auto& e = a.at("episodes_to_converge");
    EXPECT_EQ(e.size(), 7u);
    for (const char* k : {"median", "q1", "q3", "min", "max"})
      EXPECT_TRUE(e.at(k).is_null() || e.at(k).is_number()) << k;
    EXPECT_EQ(e.at("converged"), 0);
    ASSERT_EQ(e.at("per_seed").size(), 3u);
    for (const auto& v : e.at("per_seed")) EXPECT_TRUE(v.is_null() || v.is_number_integer());
    for (const char* k : {"final_steps_mean", "grover_iterations", "gates_executed", "wall_seconds"})
      EXPECT_TRUE(a.at(k).is_number()) << k;
    EXPECT_EQ(a.at("settings").at("gamma"), 0.99);
  }
  EXPECT_EQ(j["agents"]["qla"]["settings"]["alpha"], 0.06);
  EXPECT_EQ(j["agents"]["qla"]["settings"]["reading"], "paper");
  EXPECT_EQ(j["agents"]["td"]["settings"]["epsilon"], 0.01);
  // 10 episodes are far too few for anything to converge on open13: nulls, and a null median.
  EXPECT_TRUE(j["agents"]["td"]["episodes_to_converge"]["median"].is_null());
}

TEST(Experiment, MedianTreatsNeverAsLast) {
  // Through the summary of a real run: 1 seed that never converges gives a null median.
  ExperimentConfig c = small({"td"}, 2, 1);
  const ExperimentResult r = run_experiment(c);
  EXPECT_FALSE(r.agents.front().median.has_value());
  EXPECT_EQ(r.agents.front().converged_seeds, 0);
}

// Quantiles interpolate between seeds: the table shows them to one decimal as summary.json and the
// doc tables do (23.5, not 23.5 rounded to even 24), and whole numbers without ".0".
TEST(Experiment, TableShowsQuantilesToOneDecimal) {
  // per seed 14, 15, 32, 34: median (15 + 32) / 2, q1 14 + 0.75 * 1, q3 32 + 0.25 * 2
  const std::string row = table_row(summarised({32, 14, 34, 15}), "td");
  EXPECT_NE(row.find(" 23.5 "), std::string::npos) << row;
  EXPECT_NE(row.find("[14.8, 32.5]"), std::string::npos) << row;
  const std::string whole = table_row(summarised({30, 32, 34}), "td");
  EXPECT_NE(whole.find(" 32 "), std::string::npos) << whole;
  EXPECT_NE(whole.find("[31, 33]"), std::string::npos) << whole;
}

// A seed that never converged is later than any that did: max is "never" (JSON null), not the
// latest of the others, which would hide the failure; min is the earliest seed's.
TEST(Experiment, MaxIsNeverWhenASeedNeverConverged) {
  const ExperimentResult r = summarised({5, std::nullopt, 3});
  EXPECT_EQ(r.agents.front().min, 3);
  EXPECT_FALSE(r.agents.front().max.has_value());
  EXPECT_NE(table_row(r, "td").find(" 3..never "), std::string::npos) << table_row(r, "td");
  const auto e = nlohmann::json::parse(to_json(r))["agents"]["td"]["episodes_to_converge"];
  EXPECT_TRUE(e["max"].is_null());
  EXPECT_EQ(e["min"], 3);
  const ExperimentResult all = summarised({5, 4, 3});
  EXPECT_EQ(all.agents.front().max, 5);
  EXPECT_NE(table_row(all, "td").find(" 3..5 "), std::string::npos) << table_row(all, "td");
}

TEST(Experiment, RejectsBadConfigurations) {
  ExperimentConfig c = small({"qla"}, 10, 1);
  c.agents = {"nope"};
  EXPECT_THROW(run_experiment(c), InvalidArgument);
  c = small({"qla"}, 0, 1);
  EXPECT_THROW(run_experiment(c), InvalidArgument);
  c = small({"td"}, 10, 1);
  c.alpha = 0.0;
  EXPECT_THROW(run_experiment(c), InvalidArgument);
  c = small({"td"}, 10, 1);
  c.map = "missing-map";
  EXPECT_THROW(run_experiment(c), InvalidArgument);
}

TEST(Experiment, DumpedCircuitsHoldTheAccumulatedGates) {
  const auto dir = std::filesystem::temp_directory_path() / "qlasim_test_dump";
  std::filesystem::remove_all(dir);
  const ExperimentResult r = run_experiment(small({"qla-phase"}, 20, 1), {}, dir.string());
  const auto seed_dir = dir / "qla-phase" / "seed-7";
  int files = 0;
  for (const auto& f : std::filesystem::directory_iterator(seed_dir)) {
    (void)f;
    ++files;
  }
  EXPECT_EQ(files, Gridworld::load("open13").free_cells() - 1);  // every free cell but the goal
  // The file of the run's largest register parses back to a circuit with the gate count the bank
  // kept for it (2-qubit registers use only h, x, cz and cu1, all in qelib1.inc).
  const RegisterExtreme& big = r.runs.front().largest;
  ASSERT_GE(big.state, 0);
  const auto name = "r" + std::to_string(big.state / 13) + "-c" + std::to_string(big.state % 13) + ".qasm";
  const Circuit c = qasm::parse_file((seed_dir / name).string());
  EXPECT_EQ(gate_count(c), big.info.gates);
  EXPECT_GT(big.info.updates, 0u);
  std::filesystem::remove_all(dir);
}

TEST(Experiment, WriteFileAtomicReplacesTheFile) {
  const auto p = std::filesystem::temp_directory_path() / "qlasim_atomic" / "x.txt";
  write_file_atomic(p.string(), "one");
  write_file_atomic(p.string(), "two");
  std::ifstream in(p);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "two");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(p.parent_path()), std::filesystem::directory_iterator()), 1)
      << "a temporary file was left behind";
  std::filesystem::remove_all(p.parent_path());
}
