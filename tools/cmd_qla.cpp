// qlasim learn: the QLA learner on gridworlds (issue 4). Option parsing and printing only; the work
// is in qla/experiment.hpp.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include "circuit/io.hpp"
#include "qla/experiment.hpp"
#include "simulator/noise/model.hpp"
#include "tools/commands.hpp"
#include "tools/mpi_hooks.hpp"

namespace qlasim::cli {
namespace {

struct LearnOptions {
  qla::ExperimentConfig cfg;
  double k = 0, alpha = 0, epsilon = 0, max_phase = 0;
  std::string measure = "probabilities";
  std::string reading = "paper";
  std::string out = "out/learn";
  std::string dump;
  bool json = false;
  bool quiet = false;
  std::string checkpoint, resume;
  int checkpoint_every = 100;
  std::string noise;  // --noise MODEL.json
};

// Set by SIGINT / SIGTERM while a checkpointed run is going: the run saves and stops at the next
// episode boundary. The handler only stores the signal number (a lock-free atomic); a second
// signal while stopping restores the default action and re-raises it (both async-signal-safe), so
// a second Ctrl-C ends the process at once (the resume then uses the last periodic checkpoints).
std::atomic<int> g_stop{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void on_stop_signal(int sig) {
  if (g_stop.exchange(sig) != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

// Installs the handler for the lifetime of a run, restores the previous ones after.
class StopSignals {
 public:
  StopSignals() {
    g_stop.store(0);
    old_int_ = std::signal(SIGINT, on_stop_signal);
    old_term_ = std::signal(SIGTERM, on_stop_signal);
  }
  ~StopSignals() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  void (*old_int_)(int) = SIG_DFL;
  void (*old_term_)(int) = SIG_DFL;
};

// Option combinations CLI11 cannot check by itself; one clear line each.
void check_learn_options(const LearnOptions& o, const CLI::App& cmd) {
  if (!o.checkpoint.empty() && !o.resume.empty() && o.checkpoint != o.resume)
    throw CLI::ValidationError("--checkpoint " + o.checkpoint + " and --resume " + o.resume +
                               " name different folders; --resume DIR keeps checkpointing into DIR");
  if (cmd.count("--checkpoint-every") && o.checkpoint.empty() && o.resume.empty())
    throw CLI::ValidationError("--checkpoint-every needs --checkpoint DIR or --resume DIR");
}

// A bar on a terminal; on a pipe or file, a line at every 10% for runs of 20000 episodes or more.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : tty_(isatty(STDERR_FILENO) == 1), quiet_(quiet) {}
  void operator()(std::uint64_t done, std::uint64_t total) {
    if (quiet_ || total == 0) return;
    const int percent = static_cast<int>(100 * done / total);
    if (tty_) {
      const int width = 40, filled = width * percent / 100;
      std::fprintf(stderr, "\r[%s%s] %3d%% (%llu/%llu episodes)", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), '.').c_str(), percent,
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(total));
      if (done == total) std::fprintf(stderr, "\n");
    } else if (total >= 20000 && percent / 10 > last_decile_) {
      last_decile_ = percent / 10;
      std::fprintf(stderr, "learn: %d%% (%llu/%llu episodes)\n", percent, static_cast<unsigned long long>(done),
                   static_cast<unsigned long long>(total));
    }
  }

 private:
  bool tty_, quiet_;
  int last_decile_ = 0;
};

void run_learn(const LearnOptions& o, const CLI::App& cmd) {
  check_learn_options(o, cmd);
  qla::ExperimentConfig cfg = o.cfg;
  if (cmd.count("--k")) cfg.k = o.k;
  if (cmd.count("--alpha")) cfg.alpha = o.alpha;
  if (cmd.count("--epsilon")) cfg.epsilon = o.epsilon;
  if (cmd.count("--max-phase")) cfg.max_phase = o.max_phase;
  cfg.measure = o.measure == "shots" ? qla::MeasureMode::Shots : qla::MeasureMode::Probabilities;
  cfg.reading = qla::parse_reading(o.reading);
  if (!o.noise.empty()) {
    cfg.noise = std::make_shared<const noise::NoiseModel>(noise::read_noise_model_file(o.noise));
    cfg.noise_source = o.noise;
  }
  // Read once: the run, its checkpoints and its summary all take this map (a FIFO such as
  // --map <(gen) can be read only once).
  cfg.world = std::make_shared<const qla::Gridworld>(qla::Gridworld::load(cfg.map, cfg.actions));
  qla::CheckpointOptions ck;
  ck.dir = o.resume.empty() ? o.checkpoint : o.resume;
  ck.resume = !o.resume.empty();
  ck.every = o.checkpoint_every;
  // Refuse unusable output folders before the run, not after it (nothing computed is lost).
  check_folder_writable(o.out);
  if (!o.dump.empty()) check_folder_writable(o.dump);
  ProgressPrinter printer(o.quiet);
  std::optional<StopSignals> signals;
  if (!ck.dir.empty()) {
    signals.emplace();
    ck.stop = &g_stop;
  }
  const qla::ExperimentResult res =
      cli_run_experiment(cfg, [&](std::uint64_t d, std::uint64_t t) { printer(d, t); }, o.dump, ck);  // spread over ranks under mpirun
  signals.reset();
  if (!is_output_rank()) return;
  const std::string csv = o.out + "/learn.csv";
  const std::string json = qla::to_json(res);
  const std::string table = qla::to_table(res);
  // All three or none: each goes to a temporary file first, and they replace the old outputs only
  // once every one is written. A failed write leaves the previous run's files as they were (only a
  // failed rename, rare within one folder, could leave some of them replaced).
  const std::string rows = qla::to_csv(res);
  write_files_atomic({{csv, rows}, {o.out + "/summary.json", json}, {o.out + "/summary.txt", table}});
  if (o.json) {
    std::cout << json;
  } else {
    std::cout << table << "\nwrote " << csv << ", " << o.out << "/summary.json, " << o.out << "/summary.txt";
    if (!o.dump.empty()) std::cout << "; circuits in " << o.dump;
    std::cout << "\n";
  }
}

}  // namespace

void add_qla_commands(CLI::App& app) {
  auto opts = std::make_shared<LearnOptions>();
  opts->cfg.agents.clear();
  CLI::App* cmd = app.add_subcommand(
      "learn",
      "Run learning agents on a gridworld: qla (the paper), qla-phase, qla-parallel, qla-q (Q-based register), td (Q-learning), sarsa.\n"
      "Every register update is compiled to gates and executed on the simulator. Writes OUT/learn.csv\n"
      "(agent,seed,episode,steps,return,grover_iterations,gates_executed), OUT/summary.json and\n"
      "OUT/summary.txt, and prints the summary table (or the JSON with --json). See docs/qla.md.");
  cmd->add_option("--map", opts->cfg.map, "Built-in map (paper13, paper20, open13) or a map file")
      ->capture_default_str();
  cmd->add_option("--agent", opts->cfg.agents, "Agent to run (repeatable): qla, qla-phase, qla-parallel, qla-q, td, sarsa")
      ->check(CLI::IsMember({"qla", "qla-phase", "qla-parallel", "qla-q", "td", "sarsa"}))
      ->required();
  cmd->add_option("--episodes", opts->cfg.episodes, "Episodes per run")->capture_default_str()->check(CLI::Range(1, 10'000'000));
  cmd->add_option("--seeds", opts->cfg.seeds, "Independent runs (seeds) per agent")
      ->capture_default_str()
      ->check(CLI::Range(1, 100'000));
  cmd->add_option("--seed", opts->cfg.seed, "First seed; runs use SEED, SEED+1, ...")
      ->capture_default_str()
      ->check(not_negative("0..18446744073709551615"))
      ->check(fits_u64());
  cmd->add_option("--k", opts->k,
                  "qla: L = int(k (r + V(s'))) (default 0.01); qla-phase/qla-parallel: phase = k * TD error "
                  "radians (default qla-phase 0.01, qla-parallel 0.015); qla-q: not used")
      ->check(in_interval('[', 0.0, std::numeric_limits<double>::infinity(), ')'));
  cmd->add_option("--alpha", opts->alpha, "Learning rate (defaults: qla 0.06, qla-phase 0.5, qla-parallel 0.2, qla-q 0.9, td/sarsa 1.0)")
      ->check(in_interval('(', 0.0, 1.0, ']'));
  cmd->add_option("--max-phase", opts->max_phase, "qla-phase/qla-parallel: largest phase of one update (default pi); qla-q: the phase of its one iteration (default 2.6)")
      ->check(in_interval('(', 0.0, std::numbers::pi, ']', "pi"));
  cmd->add_option("--gamma", opts->cfg.gamma, "Discount factor")->capture_default_str()->check(in_interval('[', 0.0, 1.0, ']'));
  cmd->add_option("--epsilon", opts->epsilon, "td/sarsa: epsilon-greedy exploration (default 0.01)")
      ->check(in_interval('[', 0.0, 1.0, ']'));
  cmd->add_option("--actions", opts->cfg.actions, "4 (up/down/left/right: 2-qubit registers) or 8 (with diagonals: 3 qubits)")
      ->capture_default_str()
      ->check(CLI::IsMember({4, 8}));
  cmd->add_option("--measure", opts->measure,
                  "Action selection: probabilities (sample |C_a|^2) or shots (re-run the accumulated circuit from "
                  "|0..0> and measure once; slower, same distribution)")
      ->capture_default_str()
      ->check(CLI::IsMember({"probabilities", "shots"}));
  cmd->add_option("--reading", opts->reading,
                  "qla: how the paper's rule is read: paper (as written), freeze (a register stops learning once "
                  "an action has L_max iterations), fresh (each update re-prepares the register, then L "
                  "iterations), skip-replay (updates replayed backward after each episode, skipped within "
                  "theta/2 of the target). See docs/qla.md")
      ->capture_default_str()
      ->check(CLI::IsMember({"paper", "freeze", "fresh", "skip-replay"}));
  cmd->add_option("--max-steps", opts->cfg.max_steps, "Step cap per episode")
      ->capture_default_str()
      ->check(CLI::Range(1, 100'000'000));
  cmd->add_option("--threads", opts->cfg.threads, "Worker threads over the (agent, seed) runs; 0 = all cores. "
                                                 "Results do not depend on it")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--out", opts->out, "Output folder for learn.csv, summary.json, summary.txt")->capture_default_str();
  cmd->add_flag("--json", opts->json, "Print the summary as JSON instead of the table");
  cmd->add_option("--dump-circuits", opts->dump,
                  "Write every state's accumulated register circuit as OpenQASM 2 to "
                  "DIR/<agent>/seed-<seed>/r<row>-c<col>.qasm at the end of each run");
  cmd->add_flag("--quiet", opts->quiet, "No progress output on stderr");
  cmd->add_option("--noise", opts->noise,
                  "Noise model (JSON, docs/noise.md): every register is an exact density matrix and every update "
                  "runs through the noisy gates of the model's basis; measurements read through its readout errors");
  cmd->add_option("--checkpoint", opts->checkpoint,
                  "Save the run's full state to DIR every --checkpoint-every episodes of each run and on "
                  "SIGINT/SIGTERM (then exit 130/143); DIR must not hold a checkpoint yet");
  cmd->add_option("--checkpoint-every", opts->checkpoint_every, "Episodes between checkpoints of one (agent, seed) run")
      ->capture_default_str()
      ->check(CLI::Range(1, 10'000'000));
  cmd->add_option("--resume", opts->resume,
                  "Continue the checkpointed run in DIR (same map and options; refused otherwise) and keep "
                  "checkpointing into DIR; the results equal those of the run left alone");
  cmd->callback([opts, cmd] { run_learn(*opts, *cmd); });
}

}  // namespace qlasim::cli
