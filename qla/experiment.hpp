#pragma once
// Experiments: agents x seeds on one gridworld, episodes, convergence, CSV / JSON / table output.
//
// Every (agent, seed) run owns its agent and its Rng (seeded from the seed and the agent's name),
// so results are bit-for-bit the same whatever the number of threads the runs are spread over.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "circuit/error.hpp"
#include "qla/agents.hpp"
#include "qla/gridworld.hpp"

namespace qlasim::qla {

struct ExperimentConfig {
  std::string map = "paper13";              // built-in name or file
  std::shared_ptr<const Gridworld> world;   // set: this map itself (its cells and action count); map and actions unused
  std::vector<std::string> agents = {"qla", "td"};
  int episodes = 3000;
  int seeds = 20;
  std::uint64_t seed = 1;                   // seeds used: seed, seed + 1, ..., seed + seeds - 1
  std::optional<double> k, alpha, epsilon, max_phase;  // unset: each agent's default
  double gamma = 0.99;
  int actions = 4;
  MeasureMode measure = MeasureMode::Probabilities;
  QlaReading reading = QlaReading::Paper;   // qla only (agents.hpp)
  int max_steps = 10000;                    // step cap per episode
  int threads = 0;                          // 0: hardware concurrency
  bool keep_history = false;                // keep register histories (for dump_circuits)
  std::shared_ptr<const noise::NoiseModel> noise;  // --noise: register agents learn on noisy registers
  std::string noise_source;                 // the model's file, for the run description
};

struct EpisodeRecord {
  int steps = 0;
  double ret = 0.0;                 // undiscounted sum of rewards
  std::uint64_t iterations = 0;     // Grover iterations applied during the episode
  std::uint64_t gates = 0;          // gates executed during the episode
};

struct RegisterExtreme {           // the largest accumulated register circuit of a run
  int state = -1;
  RegisterInfo info;
};

struct RunResult {
  std::string agent;
  std::uint64_t seed = 0;
  std::vector<EpisodeRecord> episodes;
  std::optional<int> converged;     // episodes to converge (1-based), nullopt if never
  double wall_seconds = 0.0;
  AgentCounters totals;
  RegisterExtreme largest;
  std::string dump_error;           // set if writing the circuits failed
  std::vector<std::pair<std::uint64_t, double>> purity;  // noise: (updates, tr rho^2) of every register at the end
};

struct AgentSummary {
  std::string agent;
  AgentSettings settings;
  std::vector<std::optional<int>> per_seed;
  int converged_seeds = 0;
  std::optional<double> median, q1, q3;   // nullopt when that quantile never converged
  // The earliest seed's episode (nullopt if none converged) and the latest: nullopt unless every
  // seed converged (a seed that never did is later than any; a max over the others would hide it).
  std::optional<int> min, max;
  double final_steps_mean = 0.0;          // mean over seeds of the mean of the last final_window() episodes
  double grover_iterations = 0.0;         // mean per seed (whole run)
  double gates_executed = 0.0;            // mean per seed (whole run)
  double wall_seconds = 0.0;              // sum over seeds (thread-count independent up to load)
  std::uint64_t updates = 0;              // total register updates over all seeds
  double gates_per_update = 0.0, depth_per_update = 0.0;
  RegisterExtreme largest;                // over all seeds
  std::uint64_t env_steps = 0;            // total environment steps over all seeds
};

struct ExperimentResult {
  std::string map;
  int rows = 0, cols = 0, actions = 4, optimal_steps = 0, episodes = 0, max_steps = 0;
  std::vector<RunResult> runs;            // agent-major, then seed
  std::vector<AgentSummary> agents;
  double wall_seconds = 0.0;
};

// Episodes averaged for final_steps_mean: the last max(1, min(100, episodes / 10)).
int final_window(int episodes) noexcept;

// progress(done, total) is called from the calling thread about ten times a second with the
// number of finished episodes. `dump_dir`, if not empty, receives every register agent's
// accumulated circuits as OpenQASM 2 (dump_dir/<agent>/seed-<seed>/r<row>-c<col>.qasm).
using Progress = std::function<void(std::uint64_t done, std::uint64_t total)>;
ExperimentResult run_experiment(const ExperimentConfig& config, const Progress& progress = {},
                                const std::string& dump_dir = {});

// Checkpoints (docs/qla.md, "Checkpoints"). With a folder, every (agent, seed) run saves its full
// state (tables, registers, Rng, episode records) to DIR/<agent>-seed-<seed>.ckpt every `every`
// episodes, when it finishes, and when *stop becomes non-zero (checked at every episode boundary);
// DIR/run.ckpt records the run's configuration. `resume` continues from DIR: the configuration must
// be the same (InvalidArgument names what differs), runs with a file continue from it, the others
// start afresh. The results are bit for bit those of the run left alone (timings aside).
struct CheckpointOptions {
  std::string dir;                          // empty: no checkpoints
  bool resume = false;
  int every = 100;                          // episodes between two checkpoints of one run (>= 1)
  const std::atomic<int>* stop = nullptr;   // a signal number once the run must stop, else 0
  int stop_after = 0;                       // > 0: every run stops as on a signal (signal 0) after
                                            // this many episodes of this session (runs in slices)
};

// The run stopped because *stop was set; the checkpoint (if any) is saved. exit_code() is 128 + signal.
class Interrupted : public Error {
 public:
  Interrupted(int signal, const std::string& what) : Error(what), signal_(signal) {}
  int signal() const noexcept { return signal_; }
  int exit_code() const noexcept { return 128 + signal_; }

 private:
  int signal_;
};

ExperimentResult run_experiment(const ExperimentConfig& config, const Progress& progress, const std::string& dump_dir,
                                const CheckpointOptions& checkpoint);

// Spreading one sweep over several processes (tools/cmd_learn_mpi.cpp runs one share per MPI rank;
// qla itself knows nothing of MPI). A share owns the (agent, seed) runs i (agent-major: agent *
// seeds + seed - first seed) with i % count == index; every run owns its Rng, so a run's results
// do not depend on which share ran it, and merging the shares gives the results of one process.
struct RunShare {
  std::size_t index = 0, count = 1;
  // The caller created or checked DIR/run.ckpt already (prepare_checkpoint) for every share.
  bool checkpoint_prepared = false;
  bool owns(std::size_t run) const noexcept { return run % count == index; }
};

// Validates the configuration and creates (or, on resume, checks) DIR/run.ckpt, as run_experiment
// does before its runs. Throws as run_experiment.
void prepare_checkpoint(const ExperimentConfig& config, const std::string& dump_dir, const CheckpointOptions& checkpoint);

// Runs only the share's runs: the others are left default (agent empty) and `agents` (the
// summaries) is empty; merge the shares' runs with merge_runs and call summarise_experiment.
// progress counts the share's own episodes. Throws as run_experiment (Interrupted counts the share's runs).
ExperimentResult run_experiment(const ExperimentConfig& config, const Progress& progress, const std::string& dump_dir,
                                const CheckpointOptions& checkpoint, const RunShare& share);
// The share's runs as bytes (exact: doubles by their bit patterns), and back: merge_runs copies
// every run found in `bytes` into its slot of `into` (which has the sweep's size); throws
// InvalidArgument naming `source` if the bytes do not parse or do not fit.
std::string serialize_runs(const ExperimentResult& result, const RunShare& share);
void merge_runs(ExperimentResult& into, std::string_view bytes, const std::string& source);
// Fills `agents` from `runs` (every run must be present), as run_experiment does at its end.
void summarise_experiment(const ExperimentConfig& config, ExperimentResult& result, const std::string& dump_dir = {});

// Does the greedy policy lead from start to goal in exactly the shortest-path length?
bool greedy_is_optimal(const Agent& agent, const Gridworld& world);

// Output. The CSV has one row per episode: agent,seed,episode,steps,return,grover_iterations,gates_executed.
std::string to_csv(const ExperimentResult& result);
// {"map":..., "optimal_steps":..., "agents": {name: {"episodes_to_converge": {"median":..., "per_seed": [...]},
//  "final_steps_mean":..., "grover_iterations":..., "gates_executed":..., "wall_seconds":...}, ...}}
std::string to_json(const ExperimentResult& result);
// The human summary table (and the run's circuit counts).
std::string to_table(const ExperimentResult& result);
// Files are written with qlasim::write_file_atomic (circuit/io.hpp).

}  // namespace qlasim::qla
