#include "qla/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "circuit/error.hpp"
#include "circuit/io.hpp"
#include "circuit/qasm/qasm.hpp"
#include "qla/checkpoint.hpp"
#include "qla/noisy_registers.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim::qla {
namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

AgentSettings settings_for(const std::string& name, const ExperimentConfig& cfg) {
  AgentSettings st = default_settings(name);
  if (cfg.alpha) st.alpha = *cfg.alpha;
  if (cfg.k) st.k = *cfg.k;
  if (cfg.epsilon) st.epsilon = *cfg.epsilon;
  if (cfg.max_phase) st.max_phase = *cfg.max_phase;
  st.gamma = cfg.gamma;
  st.measure = cfg.measure;
  st.reading = cfg.reading;
  st.keep_history = cfg.keep_history;
  st.noise = cfg.noise;
  return st;
}

void dump_registers(const RegisterBank& bank, const Gridworld& world, const std::filesystem::path& dir) {
  for (int s = 0; s < world.num_states(); ++s) {  // write_file_atomic creates the folders
    if (world.is_wall(s) || s == world.goal()) continue;
    std::ostringstream name;
    name << 'r' << world.row(s) << "-c" << world.col(s) << ".qasm";
    std::string text = "// qlasim learn: accumulated circuit of the action register of cell (" +
                       std::to_string(world.row(s)) + "," + std::to_string(world.col(s)) + ") of map " +
                       world.name() + "\n";
    text += qasm::to_qasm2(bank.accumulated_circuit(s));
    write_file_atomic((dir / name.str()).string(), text, /*durable=*/false);  // many small files: no fsync each
  }
}

// What a run needs to checkpoint itself; null `ck` in run_one: no checkpoints.
struct RunCheckpoint {
  std::filesystem::path dir;
  std::string description;  // describe_run(): the run's configuration
  bool resume = false;
  int every = 100;
  const std::atomic<int>* stop = nullptr;
  int stop_after = 0;
};

bool stop_requested(const std::atomic<int>* stop) { return stop && stop->load(std::memory_order_relaxed) != 0; }

// The shortest text that reads back as exactly v.
std::string g17(double v) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

std::string hex64(std::uint64_t v) {
  char b[32];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

constexpr const char* kNoiseKey = "noise model (FNV-1a 64 of the parsed model)";
const std::string kLabel = " (file ";  // on the noise line, the file name: shown, not compared

// The configuration of a run as key=value lines: everything the results depend on.
std::string describe_run(const ExperimentConfig& cfg, const Gridworld& world, const std::vector<AgentSettings>& settings) {
  std::ostringstream d;
  d << "map=" << world.name() << "\nmap contents (FNV-1a 64)=" << hex64(fnv1a64(world.to_text())) << "\nmap size=" << world.rows() << "x"
    << world.cols() << "\nactions=" << world.num_actions() << "\nagents=";
  for (std::size_t i = 0; i < cfg.agents.size(); ++i) d << (i ? "," : "") << cfg.agents[i];
  d << "\nepisodes=" << cfg.episodes << "\nseeds=" << cfg.seeds << "\nseed=" << cfg.seed << "\nmax-steps=" << cfg.max_steps
    << "\n";
  // The noise model by its contents, as the map; the file name is a label (after " (file "), not
  // compared: a copy under another name resumes, changed contents are refused.
  d << kNoiseKey << "=";
  if (cfg.noise)
    d << hex64(noise_model_hash(*cfg.noise)) << (cfg.noise_source.empty() ? "" : kLabel + cfg.noise_source + ")") << "\n";
  else
    d << "none\n";
  for (std::size_t i = 0; i < cfg.agents.size(); ++i) {
    const AgentSettings& st = settings[i];
    const std::string a = cfg.agents[i] + " ";
    d << a << "alpha=" << g17(st.alpha) << "\n" << a << "gamma=" << g17(st.gamma) << "\n" << a
      << "epsilon=" << g17(st.epsilon) << "\n" << a << "k=" << g17(st.k) << "\n" << a
      << "max-phase=" << g17(st.max_phase) << "\n" << a
      << "measure=" << (st.measure == MeasureMode::Shots ? "shots" : "probabilities") << "\n" << a
      << "register history (--dump-circuits)=" << (st.keep_history ? "kept" : "not kept") << "\n";
    if (cfg.agents[i] == "qla") d << a << "reading=" << reading_name(st.reading) << "\n";
  }
  return d.str();
}

// Throws InvalidArgument naming the first setting in which `saved` and `now` differ.
void check_same_run(const std::string& saved, const std::string& now, const std::string& source) {
  if (saved == now) return;
  auto lines = [](const std::string& t) {
    std::vector<std::string> v;
    std::istringstream in(t);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  };
  const auto a = lines(saved), b = lines(now);
  const auto unlabelled = [](const std::string& l) {
    return l.starts_with(kNoiseKey) ? l.substr(0, l.find(kLabel)) : l;
  };
  for (std::size_t i = 0; i < std::max(a.size(), b.size()); ++i) {
    const std::string x = i < a.size() ? a[i] : "(nothing)", y = i < b.size() ? b[i] : "(nothing)";
    if (unlabelled(x) == unlabelled(y)) continue;
    const auto key = y.substr(0, y.find('='));
    const auto value = [](const std::string& l) { return l.find('=') == std::string::npos ? l : l.substr(l.find('=') + 1); };
    if (x.substr(0, x.find('=')) == key)
      throw InvalidArgument("checkpoint '" + source + "' belongs to a different run: " + key + " is " + value(x) +
                            " there, " + value(y) + " in this run; refusing to resume");
    throw InvalidArgument("checkpoint '" + source + "' belongs to a different run: it has '" + x + "' where this run has '" +
                          y + "'; refusing to resume");
  }
}

std::filesystem::path run_file(const RunCheckpoint& ck, const std::string& agent, std::uint64_t seed) {
  return ck.dir / (agent + "-seed-" + std::to_string(seed) + ".ckpt");
}

struct RunState {
  int done = 0;          // episodes finished
  int last_failure = 0;  // the last episode (1-based) after which the greedy path was not optimal
  double wall = 0.0;     // seconds spent in earlier sessions
};

void save_run(const RunCheckpoint& ck, const RunResult& r, const RunState& st, double wall, const Rng& rng,
              const Agent& agent) {
  StateWriter w;
  w.str(ck.description);
  w.str(r.agent);
  w.u64(r.seed);
  w.i64(st.done);
  w.i64(st.last_failure);
  w.f64(wall);
  w.u64(r.episodes.size());
  for (const EpisodeRecord& e : r.episodes) {
    w.i64(e.steps);
    w.f64(e.ret);
    w.u64(e.iterations);
    w.u64(e.gates);
  }
  std::ostringstream rs;
  rs << rng;
  w.str(rs.str());
  agent.save_state(w);
  write_file_atomic(run_file(ck, r.agent, r.seed).string(), seal_checkpoint(w.bytes()));
}

// Loads the run's checkpoint if there is one; false if there is none.
bool load_run(const RunCheckpoint& ck, const ExperimentConfig& cfg, RunResult& r, RunState& st, Rng& rng, Agent& agent) {
  const std::string path = run_file(ck, r.agent, r.seed).string();
  if (!std::filesystem::exists(path)) return false;
  const std::string payload = unseal_checkpoint(read_file_bytes(path), path);
  StateReader rd(payload, path);
  check_same_run(rd.str(), ck.description, path);
  if (rd.str() != r.agent) rd.fail("it holds another agent");
  if (rd.u64() != r.seed) rd.fail("it holds another seed");
  st.done = static_cast<int>(rd.i64());
  st.last_failure = static_cast<int>(rd.i64());
  st.wall = rd.f64();
  if (st.done < 0 || st.done > cfg.episodes || st.last_failure < 0 || st.last_failure > st.done)
    rd.fail("episode counters " + std::to_string(st.done) + "/" + std::to_string(st.last_failure) + " are out of range");
  rd.expect(static_cast<std::uint64_t>(st.done), "episode record count");
  r.episodes.resize(static_cast<std::size_t>(st.done));
  for (EpisodeRecord& e : r.episodes) {
    e.steps = static_cast<int>(rd.i64());
    e.ret = rd.f64();
    e.iterations = rd.u64();
    e.gates = rd.u64();
  }
  std::istringstream rs(rd.str());
  rs >> rng;
  if (!rs) rd.fail("the random generator state does not parse");
  agent.load_state(rd);
  if (!rd.at_end()) rd.fail("bytes left over after the agent state");
  return true;
}

// One (agent, seed) run. Returns false if it stopped early on *ck->stop (after saving its checkpoint).
bool run_one(RunResult& r, const std::string& agent_name, const AgentSettings& st, const Gridworld& world,
             const ExperimentConfig& cfg, std::uint64_t seed, std::atomic<std::uint64_t>& done,
             const std::string& dump_dir, const RunCheckpoint* ck) {
  const auto t0 = Clock::now();
  r = RunResult{};
  r.agent = agent_name;
  r.seed = seed;
  Rng rng(splitmix64(seed) ^ fnv1a64(agent_name));
  auto agent = make_agent(agent_name, world, st);
  r.episodes.reserve(static_cast<std::size_t>(cfg.episodes));
  RunState state;
  if (ck && ck->resume && load_run(*ck, cfg, r, state, rng, *agent))
    done.fetch_add(static_cast<std::uint64_t>(state.done), std::memory_order_relaxed);
  auto elapsed = [&] { return state.wall + std::chrono::duration<double>(Clock::now() - t0).count(); };
  const int first = state.done + 1;
  for (int e = first; e <= cfg.episodes; ++e) {
    if (ck && (stop_requested(ck->stop) || (ck->stop_after > 0 && e - first >= ck->stop_after))) {
      if (ck && !ck->dir.empty()) save_run(*ck, r, state, elapsed(), rng, *agent);
      return false;
    }
    const AgentCounters before = agent->counters();
    EpisodeRecord rec;
    int s = world.start();
    int a = agent->begin_episode(s, rng);
    for (;;) {
      const Transition t = world.step(s, a);
      ++rec.steps;
      rec.ret += t.reward;
      const int next = agent->step(s, a, t, rng);
      if (t.done || rec.steps >= cfg.max_steps) break;
      s = t.next;
      a = next;
    }
    agent->end_episode();
    rec.iterations = agent->counters().iterations - before.iterations;
    rec.gates = agent->counters().gates - before.gates;
    r.episodes.push_back(rec);
    if (!greedy_is_optimal(*agent, world)) state.last_failure = e;
    state.done = e;
    done.fetch_add(1, std::memory_order_relaxed);
    if (ck && !ck->dir.empty() && (e % ck->every == 0 || e == cfg.episodes))
      save_run(*ck, r, state, elapsed(), rng, *agent);
  }
  if (state.last_failure < cfg.episodes) r.converged = state.last_failure + 1;
  r.totals = agent->counters();
  if (const RegisterBank* bank = agent->registers()) {
    for (int s = 0; s < world.num_states(); ++s)
      if (!world.is_wall(s) && (r.largest.state < 0 || bank->info(s).gates > r.largest.info.gates)) {
        r.largest.state = s;
        r.largest.info = bank->info(s);
      }
    if (const NoisyRegisters* noisy = bank->noisy())
      for (int s = 0; s < world.num_states(); ++s)
        if (!world.is_wall(s) && s != world.goal()) r.purity.emplace_back(bank->info(s).updates, noisy->purity(s));
    if (!dump_dir.empty())
      dump_registers(*bank, world, std::filesystem::path(dump_dir) / agent_name / ("seed-" + std::to_string(seed)));
  }
  r.wall_seconds = elapsed();
  return true;
}

std::string signal_name(int sig) {
  if (sig == 2) return "SIGINT";
  if (sig == 15) return "SIGTERM";
  return "signal " + std::to_string(sig);
}

// Quantile q of values with nullopt sorted last (never converged = infinitely late); nullopt if
// the quantile falls on a run that never converged. Linear interpolation between order statistics.
std::optional<double> quantile(std::vector<std::optional<int>> v, double q) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    if (!a) return false;
    if (!b) return true;
    return *a < *b;
  });
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos)), hi = static_cast<std::size_t>(std::ceil(pos));
  if (!v[lo] || !v[hi]) return std::nullopt;
  return *v[lo] + (pos - static_cast<double>(lo)) * (*v[hi] - *v[lo]);
}

AgentSummary summarise(const std::string& name, const AgentSettings& st, const std::vector<const RunResult*>& runs,
                       int episodes) {
  AgentSummary a;
  a.agent = name;
  a.settings = st;
  const int window = final_window(episodes);
  std::uint64_t update_gates = 0, update_depth = 0;
  for (const RunResult* r : runs) {
    a.per_seed.push_back(r->converged);
    if (r->converged) {
      ++a.converged_seeds;
      a.min = a.min ? std::min(*a.min, *r->converged) : *r->converged;
      a.max = a.max ? std::max(*a.max, *r->converged) : *r->converged;
    }
    double tail = 0.0;
    for (int e = episodes - window; e < episodes; ++e) tail += r->episodes[static_cast<std::size_t>(e)].steps;
    a.final_steps_mean += tail / window;
    a.grover_iterations += static_cast<double>(r->totals.iterations);
    a.gates_executed += static_cast<double>(r->totals.gates);
    a.wall_seconds += r->wall_seconds;
    a.updates += r->totals.updates;
    update_gates += r->totals.update_gates;
    update_depth += r->totals.update_depth;
    for (const auto& e : r->episodes) a.env_steps += static_cast<std::uint64_t>(e.steps);
    if (r->largest.state >= 0 && (a.largest.state < 0 || r->largest.info.gates > a.largest.info.gates))
      a.largest = r->largest;
  }
  const auto n = static_cast<double>(runs.size());
  a.final_steps_mean /= n;
  a.grover_iterations /= n;
  a.gates_executed /= n;
  if (a.updates > 0) {
    a.gates_per_update = static_cast<double>(update_gates) / static_cast<double>(a.updates);
    a.depth_per_update = static_cast<double>(update_depth) / static_cast<double>(a.updates);
  }
  if (a.converged_seeds < static_cast<int>(runs.size())) a.max.reset();
  a.median = quantile(a.per_seed, 0.5);
  a.q1 = quantile(a.per_seed, 0.25);
  a.q3 = quantile(a.per_seed, 0.75);
  return a;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// "1 step", "2 steps".
std::string counted(std::uint64_t n, const std::string& noun) { return std::to_string(n) + " " + noun + (n == 1 ? "" : "s"); }

// Episode counts and their quantiles as the doc tables write them (tools/experiments' num):
// one decimal, without a trailing ".0" (23.5, 32), or "never".
std::string opt(const std::optional<double>& v) {
  if (!v) return "never";
  std::string s = fixed(*v, 1);
  if (s.ends_with(".0")) s.resize(s.size() - 2);
  return s;
}

}  // namespace

int final_window(int episodes) noexcept { return std::max(1, std::min(100, episodes / 10)); }

bool greedy_is_optimal(const Agent& agent, const Gridworld& world) {
  int s = world.start();
  for (int i = 1; i <= world.shortest_path(); ++i) {
    const Transition t = world.step(s, agent.greedy(s));
    if (t.done) return i == world.shortest_path();
    s = t.next;
  }
  return false;
}

ExperimentResult run_experiment(const ExperimentConfig& cfg, const Progress& progress, const std::string& dump_dir) {
  return run_experiment(cfg, progress, dump_dir, CheckpointOptions{});
}

namespace {

void validate_config(const ExperimentConfig& cfg, const CheckpointOptions& cko) {
  if (cko.resume && cko.dir.empty()) throw InvalidArgument("learn: resume needs a checkpoint folder");
  if (cko.every < 1)
    throw InvalidArgument("learn: checkpoint-every is " + std::to_string(cko.every) + ", allowed at least 1 episode");
  if (cfg.agents.empty()) throw InvalidArgument("learn: no agent given; allowed agents: qla, qla-phase, qla-parallel, qla-q, td, sarsa");
  // The summaries are keyed by agent name: a repeated agent would be two runs under one key.
  for (std::size_t i = 0; i < cfg.agents.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (cfg.agents[i] == cfg.agents[j])
        throw InvalidArgument("learn: agent '" + cfg.agents[i] + "' is given twice (agents " + std::to_string(j + 1) +
                              " and " + std::to_string(i + 1) + "); allowed: each agent once (use --seeds for more runs)");
  if (cfg.episodes < 1 || cfg.episodes > 10'000'000)
    throw InvalidArgument("learn: episodes is " + std::to_string(cfg.episodes) + ", allowed 1..10000000");
  if (cfg.seeds < 1 || cfg.seeds > 100'000)
    throw InvalidArgument("learn: seeds is " + std::to_string(cfg.seeds) + ", allowed 1..100000");
  if (cfg.max_steps < 1 || cfg.max_steps > 100'000'000)
    throw InvalidArgument("learn: max-steps is " + std::to_string(cfg.max_steps) + ", allowed 1..100000000");
  if (cfg.threads < 0 || cfg.threads > 1024)
    throw InvalidArgument("learn: threads is " + std::to_string(cfg.threads) + ", allowed 0..1024 (0 = all cores)");
  {
    // Every (agent, seed) run keeps one record per episode until the results are written.
    const double records = static_cast<double>(cfg.agents.size()) * cfg.seeds * cfg.episodes;
    const double need = records * static_cast<double>(sizeof(EpisodeRecord));
    const auto avail = static_cast<double>(StateVector::bytes_available());
    if (avail > 0 && need > avail / 2)
      throw ResourceLimit("learn: " + std::to_string(cfg.agents.size()) + " agents x " + std::to_string(cfg.seeds) +
                          " seeds x " + std::to_string(cfg.episodes) + " episodes need " +
                          std::to_string(static_cast<std::uint64_t>(need / (1 << 20))) +
                          " MiB of episode records; allowed at most half of the " +
                          std::to_string(static_cast<std::uint64_t>(avail / (1 << 20))) + " MiB available");
  }
}

std::vector<AgentSettings> agent_settings(const ExperimentConfig& cfg, const Gridworld& world, const std::string& dump_dir) {
  std::vector<AgentSettings> settings;
  for (const auto& name : cfg.agents) {
    AgentSettings st = settings_for(name, cfg);
    if (!dump_dir.empty() && is_register_agent(name)) st.keep_history = true;
    make_agent(name, world, st);  // validates the name and the settings before any run starts
    settings.push_back(st);
  }
  return settings;
}

// Creates DIR/run.ckpt, or on resume checks it against this run's description.
void manifest(const CheckpointOptions& cko, const std::string& description) {
  const std::string path = (std::filesystem::path(cko.dir) / "run.ckpt").string();
  if (cko.resume) {
    if (!std::filesystem::exists(path)) throw InvalidArgument("resume: '" + cko.dir + "' holds no checkpoint (no run.ckpt)");
    const std::string payload = unseal_checkpoint(read_file_bytes(path), path);
    StateReader rd(payload, path);
    check_same_run(rd.str(), description, path);
  } else {
    if (std::filesystem::exists(path))
      throw InvalidArgument("checkpoint: '" + cko.dir + "' already holds a checkpoint (run.ckpt); continue it with "
                            "--resume " + cko.dir + " or choose another folder");
    StateWriter w;
    w.str(description);
    write_file_atomic(path, seal_checkpoint(w.bytes()));
  }
}

// The experiment's map: the parsed one it was given, else the built-in map or file it names.
Gridworld world_of(const ExperimentConfig& cfg) { return cfg.world ? *cfg.world : Gridworld::load(cfg.map, cfg.actions); }

}  // namespace

void prepare_checkpoint(const ExperimentConfig& cfg, const std::string& dump_dir, const CheckpointOptions& cko) {
  validate_config(cfg, cko);
  const Gridworld world = world_of(cfg);
  const std::vector<AgentSettings> settings = agent_settings(cfg, world, dump_dir);
  if (!cko.dir.empty()) manifest(cko, describe_run(cfg, world, settings));
}

ExperimentResult run_experiment(const ExperimentConfig& cfg, const Progress& progress, const std::string& dump_dir,
                                const CheckpointOptions& cko) {
  ExperimentResult res = run_experiment(cfg, progress, dump_dir, cko, RunShare{});
  const auto t0 = Clock::now();
  summarise_experiment(cfg, res, dump_dir);
  res.wall_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

ExperimentResult run_experiment(const ExperimentConfig& cfg, const Progress& progress, const std::string& dump_dir,
                                const CheckpointOptions& cko, const RunShare& share) {
  validate_config(cfg, cko);
  if (share.count < 1 || share.index >= share.count)
    throw InvalidArgument("learn: share " + std::to_string(share.index) + " of " + std::to_string(share.count) +
                          "; allowed index 0..count-1");
  const Gridworld world = world_of(cfg);
  const std::vector<AgentSettings> settings = agent_settings(cfg, world, dump_dir);

  RunCheckpoint ck;
  ck.stop = cko.stop;
  ck.stop_after = cko.stop_after;
  if (!cko.dir.empty()) {
    ck.dir = cko.dir;
    ck.description = describe_run(cfg, world, settings);
    ck.resume = cko.resume;
    ck.every = cko.every;
    if (!share.checkpoint_prepared) manifest(cko, ck.description);
  }
  if (cko.stop_after < 0)
    throw InvalidArgument("learn: stop-after is " + std::to_string(cko.stop_after) + ", allowed 0 (off) or more");
  const RunCheckpoint* ckp = (!cko.dir.empty() || cko.stop || cko.stop_after > 0) ? &ck : nullptr;

  const auto t0 = Clock::now();
  const std::size_t all_tasks = cfg.agents.size() * static_cast<std::size_t>(cfg.seeds);
  std::vector<std::size_t> owned;
  for (std::size_t i = 0; i < all_tasks; ++i)
    if (share.owns(i)) owned.push_back(i);
  const std::size_t tasks = owned.size();
  ExperimentResult res;
  res.map = world.name();
  res.rows = world.rows();
  res.cols = world.cols();
  res.actions = world.num_actions();
  res.optimal_steps = world.shortest_path();
  res.episodes = cfg.episodes;
  res.max_steps = cfg.max_steps;
  res.runs.resize(all_tasks);

  std::atomic<std::size_t> next_task{0}, finished_workers{0}, finished_runs{0};
  std::atomic<bool> stopped{false};
  std::atomic<std::uint64_t> done{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&] {
    for (;;) {
      const std::size_t k = next_task.fetch_add(1);
      if (k >= tasks) break;
      const std::size_t i = owned[k];
      if (stop_requested(cko.stop)) {  // runs not started yet start afresh on resume
        stopped.store(true);
        continue;
      }
      const std::size_t ag = i / static_cast<std::size_t>(cfg.seeds), sd = i % static_cast<std::size_t>(cfg.seeds);
      try {
        if (run_one(res.runs[i], cfg.agents[ag], settings[ag], world, cfg, cfg.seed + sd, done, dump_dir, ckp))
          finished_runs.fetch_add(1);
        else
          stopped.store(true);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next_task.store(tasks);
      }
    }
    finished_workers.fetch_add(1);
  };
  unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t nthreads = std::max<std::size_t>(
      1, std::min<std::size_t>(tasks, cfg.threads > 0 ? static_cast<std::size_t>(cfg.threads) : hw));
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < nthreads; ++t) pool.emplace_back(worker);
  if (progress) {
    // With a progress callback the calling thread reports while the pool works.
    std::thread last(worker);
    const std::uint64_t total = static_cast<std::uint64_t>(tasks) * static_cast<std::uint64_t>(cfg.episodes);
    while (finished_workers.load() < nthreads) {
      progress(done.load(), total);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    progress(done.load(), total);
    last.join();
  } else {
    worker();
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (stopped.load()) {
    const int sig = cko.stop ? cko.stop->load() : 0;
    std::string msg = "learn: stopped by " + (sig ? signal_name(sig) : std::string("stop_after")) + " after " + std::to_string(finished_runs.load()) + " of " +
                      std::to_string(tasks) + " runs";
    if (!cko.dir.empty())
      msg += "; checkpoint saved in '" + cko.dir + "'; continue with the same options and --resume " + cko.dir +
             " (in place of --checkpoint)";
    else
      msg += "; no checkpoint (no --checkpoint folder)";
    throw Interrupted(sig, msg);
  }
  res.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

void summarise_experiment(const ExperimentConfig& cfg, ExperimentResult& res, const std::string& dump_dir) {
  const Gridworld world = world_of(cfg);
  const std::vector<AgentSettings> settings = agent_settings(cfg, world, dump_dir);
  const std::size_t all_tasks = cfg.agents.size() * static_cast<std::size_t>(cfg.seeds);
  if (res.runs.size() != all_tasks)
    throw InvalidArgument("learn: " + std::to_string(res.runs.size()) + " runs to summarise, the sweep has " +
                          std::to_string(all_tasks));
  for (std::size_t i = 0; i < all_tasks; ++i)
    if (res.runs[i].agent.empty() || res.runs[i].episodes.size() != static_cast<std::size_t>(cfg.episodes))
      throw InvalidArgument("learn: run " + std::to_string(i) + " of the sweep is missing or incomplete; merge every share first");
  res.agents.clear();
  for (std::size_t ag = 0; ag < cfg.agents.size(); ++ag) {
    std::vector<const RunResult*> runs;
    for (int sd = 0; sd < cfg.seeds; ++sd)
      runs.push_back(&res.runs[ag * static_cast<std::size_t>(cfg.seeds) + static_cast<std::size_t>(sd)]);
    res.agents.push_back(summarise(cfg.agents[ag], settings[ag], runs, cfg.episodes));
  }
}

std::string serialize_runs(const ExperimentResult& res, const RunShare& share) {
  StateWriter w;
  std::uint64_t count = 0;
  for (std::size_t i = 0; i < res.runs.size(); ++i)
    if (share.owns(i) && !res.runs[i].agent.empty()) ++count;
  w.u64(res.runs.size());
  w.u64(count);
  for (std::size_t i = 0; i < res.runs.size(); ++i) {
    const RunResult& r = res.runs[i];
    if (!share.owns(i) || r.agent.empty()) continue;
    w.u64(i);
    w.str(r.agent);
    w.u64(r.seed);
    w.u64(r.episodes.size());
    for (const EpisodeRecord& e : r.episodes) {
      w.i64(e.steps);
      w.f64(e.ret);
      w.u64(e.iterations);
      w.u64(e.gates);
    }
    w.i64(r.converged ? *r.converged : -1);
    w.f64(r.wall_seconds);
    w.u64(r.totals.updates);
    w.u64(r.totals.iterations);
    w.u64(r.totals.gates);
    w.u64(r.totals.update_gates);
    w.u64(r.totals.update_depth);
    w.i64(r.largest.state);
    w.u64(r.largest.info.updates);
    w.u64(r.largest.info.iterations);
    w.u64(r.largest.info.gates);
    w.u64(r.largest.info.depth);
    w.str(r.dump_error);
    w.u64(r.purity.size());
    for (const auto& [u, p] : r.purity) {
      w.u64(u);
      w.f64(p);
    }
  }
  return w.bytes();
}

void merge_runs(ExperimentResult& into, std::string_view bytes, const std::string& source) {
  StateReader rd(bytes, source);
  rd.expect(into.runs.size(), "run count of the sweep");
  const std::uint64_t count = rd.u64();
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::uint64_t i = rd.u64();
    if (i >= into.runs.size()) rd.fail("run index " + std::to_string(i) + " is out of range");
    RunResult r;
    r.agent = rd.str();
    r.seed = rd.u64();
    const std::uint64_t episodes = rd.u64();
    if (episodes > 10'000'000) rd.fail("episode count " + std::to_string(episodes) + " is out of range");
    r.episodes.resize(static_cast<std::size_t>(episodes));
    for (EpisodeRecord& e : r.episodes) {
      e.steps = static_cast<int>(rd.i64());
      e.ret = rd.f64();
      e.iterations = rd.u64();
      e.gates = rd.u64();
    }
    const std::int64_t conv = rd.i64();
    if (conv >= 0) r.converged = static_cast<int>(conv);
    r.wall_seconds = rd.f64();
    r.totals.updates = rd.u64();
    r.totals.iterations = rd.u64();
    r.totals.gates = rd.u64();
    r.totals.update_gates = rd.u64();
    r.totals.update_depth = rd.u64();
    r.largest.state = static_cast<int>(rd.i64());
    r.largest.info.updates = rd.u64();
    r.largest.info.iterations = rd.u64();
    r.largest.info.gates = rd.u64();
    r.largest.info.depth = rd.u64();
    r.dump_error = rd.str();
    const std::uint64_t np = rd.u64();
    if (np > 100'000'000) rd.fail("purity count " + std::to_string(np) + " is out of range");
    for (std::uint64_t j = 0; j < np; ++j) {
      const std::uint64_t u = rd.u64();
      r.purity.emplace_back(u, rd.f64());
    }
    into.runs[static_cast<std::size_t>(i)] = std::move(r);
  }
  if (!rd.at_end()) rd.fail("bytes left over after the runs");
}

std::string to_csv(const ExperimentResult& res) {
  std::string out = "agent,seed,episode,steps,return,grover_iterations,gates_executed\n";
  char line[256];
  for (const auto& r : res.runs)
    for (std::size_t e = 0; e < r.episodes.size(); ++e) {
      const auto& x = r.episodes[e];
      std::snprintf(line, sizeof line, "%s,%llu,%zu,%d,%.17g,%llu,%llu\n", r.agent.c_str(),
                    static_cast<unsigned long long>(r.seed), e + 1, x.steps, x.ret,
                    static_cast<unsigned long long>(x.iterations), static_cast<unsigned long long>(x.gates));
      out += line;
    }
  return out;
}

std::string to_json(const ExperimentResult& res) {
  nlohmann::ordered_json j;
  auto number = [](const auto& v) { return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(); };
  j["map"] = res.map;
  j["optimal_steps"] = res.optimal_steps;
  j["episodes"] = res.episodes;
  j["first_seed"] = res.runs.empty() ? 0 : res.runs.front().seed;
  j["seeds"] = res.agents.empty() ? 0 : res.agents.front().per_seed.size();
  j["agents"] = nlohmann::ordered_json::object();
  for (const auto& a : res.agents) {
    nlohmann::ordered_json per_seed = nlohmann::ordered_json::array();
    for (const auto& c : a.per_seed) per_seed.push_back(c ? nlohmann::ordered_json(*c) : nlohmann::ordered_json());
    nlohmann::ordered_json x;
    x["episodes_to_converge"]["median"] = number(a.median);
    x["episodes_to_converge"]["per_seed"] = per_seed;
    x["episodes_to_converge"]["converged"] = a.converged_seeds;
    x["episodes_to_converge"]["q1"] = number(a.q1);
    x["episodes_to_converge"]["q3"] = number(a.q3);
    x["episodes_to_converge"]["min"] = number(a.min);
    x["episodes_to_converge"]["max"] = number(a.max);
    auto& st = x["settings"];
    st["alpha"] = a.settings.alpha;
    st["gamma"] = a.settings.gamma;
    if (is_register_agent(a.agent)) {
      st["k"] = a.settings.k;
      if (a.agent == "qla") st["reading"] = reading_name(a.settings.reading);
      else st["max_phase"] = a.settings.max_phase;
    } else {
      st["epsilon"] = a.settings.epsilon;
    }
    x["final_steps_mean"] = a.final_steps_mean;
    x["grover_iterations"] = a.grover_iterations;
    x["gates_executed"] = a.gates_executed;
    x["wall_seconds"] = a.wall_seconds;
    // Noise: the purity tr(rho^2) of the final registers against their number of updates, as
    // [lowest updates of the bin, mean purity, registers] with bins 0, 1, 2-3, 4-7, ...
    std::map<std::uint64_t, std::pair<double, std::uint64_t>> bins;
    for (const auto& r : res.runs)
      if (r.agent == a.agent)
        for (const auto& [updates, purity] : r.purity) {
          std::uint64_t lo = 0;
          if (updates > 0) lo = std::uint64_t{1} << (63 - std::countl_zero(updates));
          bins[lo].first += purity;
          ++bins[lo].second;
        }
    for (const auto& [lo, sum] : bins)
      x["register_purity"].push_back({lo, sum.first / static_cast<double>(sum.second), sum.second});
    j["agents"][a.agent] = x;
  }
  // The map's name is its path, whose bytes need not be UTF-8: those become U+FFFD, not an exception.
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

std::string to_table(const ExperimentResult& res) {
  std::ostringstream o;
  const std::size_t seeds = res.agents.empty() ? 0 : res.agents.front().per_seed.size();
  o << "map " << res.map << " (" << res.rows << "x" << res.cols << ", " << res.actions
    << " actions): shortest path " << counted(res.optimal_steps, "step") << "; " << counted(res.episodes, "episode")
    << " x " << counted(seeds, "seed") << ", step cap " << res.max_steps << "\n";
  o << "episodes to converge = first episode after which the greedy policy is optimal for good\n\n";
  o << std::left << std::setw(13) << "agent" << std::right << std::setw(10) << "converged" << std::setw(9) << "median"
    << std::setw(17) << "IQR" << std::setw(15) << "min..max" << std::setw(12) << "final steps" << std::setw(12)
    << "iterations" << std::setw(14) << "gates" << std::setw(9) << "g/upd" << std::setw(9) << "d/upd" << std::setw(10)
    << "wall s" << "\n";
  for (const auto& a : res.agents) {
    std::ostringstream conv, iqr, range;
    conv << a.converged_seeds << '/' << a.per_seed.size();
    iqr << '[' << opt(a.q1) << ", " << opt(a.q3) << ']';
    if (a.min) range << *a.min << ".." << (a.max ? std::to_string(*a.max) : "never");
    else range << '-';
    o << std::left << std::setw(13) << a.agent << std::right << std::setw(10) << conv.str() << std::setw(9) << opt(a.median)
      << std::setw(17) << iqr.str() << std::setw(15) << range.str() << std::setw(12) << fixed(a.final_steps_mean, 1)
      << std::setw(12) << fixed(a.grover_iterations, 0) << std::setw(14) << fixed(a.gates_executed, 0)
      << std::setw(9) << (a.updates ? fixed(a.gates_per_update, 1) : "-") << std::setw(9)
      << (a.updates ? fixed(a.depth_per_update, 1) : "-") << std::setw(10) << fixed(a.wall_seconds, 2) << "\n";
  }
  o << "\n(iterations and gates: mean per seed over the whole run; g/upd, d/upd: gates and depth per register"
       " update, native gates)\n";
  for (const auto& a : res.agents) {
    o << a.agent << ": alpha " << a.settings.alpha << ", gamma " << a.settings.gamma;
    if (is_register_agent(a.agent)) {
      if (a.agent != "qla-q") o << ", k " << a.settings.k;  // qla-q does not use k
      if (a.agent != "qla") o << ", max phase " << a.settings.max_phase;
      else o << ", reading " << reading_name(a.settings.reading);
      o << "; " << counted(a.updates, "update");
      if (a.largest.state >= 0)
        o << "; largest register circuit: cell (" << a.largest.state / res.cols << "," << a.largest.state % res.cols
          << "), " << counted(a.largest.info.gates, "gate") << ", depth " << a.largest.info.depth << ", "
          << counted(a.largest.info.iterations, "iteration");
    } else {
      o << ", epsilon " << a.settings.epsilon;
    }
    const double sps = a.wall_seconds > 0 ? static_cast<double>(a.env_steps) / a.wall_seconds : 0.0;
    o << "; " << a.env_steps << " env steps, " << fixed(sps / 1e6, 2) << " M steps/s per thread\n";
  }
  return o.str();
}

}  // namespace qlasim::qla
