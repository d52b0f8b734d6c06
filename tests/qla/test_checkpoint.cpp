// Checkpoints of the learner: a run cut into pieces by checkpoints (and by a stop request) gives
// the results of the run left alone, bit for bit, for every agent; damaged files, another format
// version, another map or other options are refused.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

#include "circuit/error.hpp"
#include "qla/checkpoint.hpp"
#include "circuit/io.hpp"
#include "qla/experiment.hpp"
#include "qla/noisy_registers.hpp"
#include "simulator/noise/model.hpp"

using namespace qlasim;
using namespace qlasim::qla;
namespace fs = std::filesystem;

namespace {

ExperimentConfig config(std::vector<std::string> agents, int episodes) {
  ExperimentConfig c;
  c.map = "open13";
  c.agents = std::move(agents);
  c.episodes = episodes;
  c.seeds = 2;
  c.seed = 11;
  c.threads = 2;
  return c;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("qlasim-test-checkpoint-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Everything of a result except timings.
void expect_same(const ExperimentResult& a, const ExperimentResult& b) {
  EXPECT_EQ(to_csv(a), to_csv(b));
  ASSERT_EQ(a.runs.size(), b.runs.size());
  for (std::size_t i = 0; i < a.runs.size(); ++i) {
    EXPECT_EQ(a.runs[i].converged, b.runs[i].converged);
    EXPECT_EQ(a.runs[i].totals.updates, b.runs[i].totals.updates);
    EXPECT_EQ(a.runs[i].totals.gates, b.runs[i].totals.gates);
    EXPECT_EQ(a.runs[i].totals.update_depth, b.runs[i].totals.update_depth);
    EXPECT_EQ(a.runs[i].largest.state, b.runs[i].largest.state);
    EXPECT_EQ(a.runs[i].largest.info.gates, b.runs[i].largest.info.gates);
  }
  ASSERT_EQ(a.agents.size(), b.agents.size());
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    EXPECT_EQ(a.agents[i].per_seed, b.agents[i].per_seed);
    EXPECT_EQ(a.agents[i].final_steps_mean, b.agents[i].final_steps_mean);
    EXPECT_EQ(a.agents[i].grover_iterations, b.agents[i].grover_iterations);
  }
}

const std::vector<std::string> kAgents = {"qla", "qla-phase", "qla-parallel", "qla-q", "td", "sarsa"};

// Runs `cfg` in slices of `slice` episodes per run (each slice a separate run_experiment that
// stops with Interrupted and saves), checkpoints every `every` episodes.
ExperimentResult run_in_slices(const ExperimentConfig& cfg, const fs::path& dir, int slice, int every, int& stops) {
  CheckpointOptions ck;
  ck.dir = dir.string();
  ck.every = every;
  ck.stop_after = slice;
  stops = 0;
  for (;;) {
    try {
      return run_experiment(cfg, {}, {}, ck);
    } catch (const Interrupted& e) {
      EXPECT_EQ(e.signal(), 0);
      ++stops;
      if (stops > 100) throw;
    }
    ck.resume = true;
  }
}

}  // namespace

TEST(Checkpoint, RunsInSlicesEqualTheRunLeftAloneForEveryAgent) {
  for (const auto& agent : kAgents) {
    SCOPED_TRACE(agent);
    const ExperimentConfig cfg = config({agent}, 12);
    const ExperimentResult straight = run_experiment(cfg);
    // Slices of 5 with checkpoints every 3: the stops fall between periodic checkpoints.
    for (const auto& [slice, every] : {std::pair{5, 3}, std::pair{1, 100}, std::pair{12, 4}}) {
      const fs::path dir = fresh_dir(agent);
      int stops = 0;
      const ExperimentResult sliced = run_in_slices(cfg, dir, slice, every, stops);
      EXPECT_EQ(stops, (12 + slice - 1) / slice - 1);
      expect_same(straight, sliced);
      fs::remove_all(dir);
    }
  }
}

TEST(Checkpoint, EveryQlaReadingResumesToTheRunLeftAlone) {
  // k 0.2 makes updates happen on open13 within a few episodes, so the frozen flags, the iteration
  // table and the re-prepared registers are in the checkpoints.
  for (const auto& name : reading_names()) {
    SCOPED_TRACE(name);
    ExperimentConfig cfg = config({"qla"}, 8);
    cfg.reading = parse_reading(name);
    cfg.k = 0.2;
    cfg.max_steps = 400;
    const ExperimentResult straight = run_experiment(cfg);
    ASSERT_GT(straight.runs.front().totals.updates, 0u);
    const fs::path dir = fresh_dir("reading-" + name);
    int stops = 0;
    expect_same(straight, run_in_slices(cfg, dir, 3, 2, stops));
    EXPECT_EQ(stops, 2);
    // The reading is part of the run: resuming under another one is refused, naming it.
    ExperimentConfig other = cfg;
    other.reading = cfg.reading == QlaReading::Paper ? QlaReading::Freeze : QlaReading::Paper;
    CheckpointOptions ck;
    ck.dir = dir.string();
    ck.resume = true;
    try {
      run_experiment(other, {}, {}, ck);
      ADD_FAILURE() << "resumed under another reading";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("qla reading is " + name + " there"), std::string::npos) << e.what();
    }
    fs::remove_all(dir);
  }
}

TEST(Checkpoint, ShotsAndKeptHistoriesResumeToo) {
  // --measure shots re-runs each register's history, and --dump-circuits keeps it: both must
  // survive a checkpoint (the histories are part of it).
  ExperimentConfig cfg = config({"qla-phase", "qla"}, 6);
  cfg.measure = MeasureMode::Shots;
  cfg.keep_history = true;
  const ExperimentResult straight = run_experiment(cfg);
  const fs::path dir = fresh_dir("shots");
  int stops = 0;
  expect_same(straight, run_in_slices(cfg, dir, 2, 100, stops));
  EXPECT_EQ(stops, 2);
  fs::remove_all(dir);
}

TEST(Checkpoint, StopFlagSavesAndReportsTheSignal) {
  const ExperimentConfig cfg = config({"qla-parallel", "sarsa"}, 8);
  const ExperimentResult straight = run_experiment(cfg);
  const fs::path dir = fresh_dir("signal");
  std::atomic<int> stop{15};  // raised before the start: every run saves its empty state
  CheckpointOptions ck;
  ck.dir = dir.string();
  ck.stop = &stop;
  try {
    run_experiment(cfg, {}, {}, ck);
    ADD_FAILURE() << "no Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), 15);
    EXPECT_EQ(e.exit_code(), 143);
    EXPECT_NE(std::string(e.what()).find("SIGTERM"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  stop.store(0);
  ck.resume = true;
  expect_same(straight, run_experiment(cfg, {}, {}, ck));
  fs::remove_all(dir);
}

TEST(Checkpoint, AllAgentsTogetherOverTwoThreads) {
  // All agents in one run over two threads, checkpointing as it goes, equal the plain run.
  ExperimentConfig cfg = config(kAgents, 10);
  const ExperimentResult straight = run_experiment(cfg);
  const fs::path dir = fresh_dir("all");
  CheckpointOptions ck;
  ck.dir = dir.string();
  ck.every = 2;
  const ExperimentResult checkpointed = run_experiment(cfg, {}, {}, ck);
  expect_same(straight, checkpointed);
  // Resuming a finished run: every run loads its final state; same results again.
  ck.resume = true;
  expect_same(straight, run_experiment(cfg, {}, {}, ck));
  fs::remove_all(dir);
}

namespace {

fs::path finished_checkpoint(const std::string& name, const ExperimentConfig& cfg) {
  const fs::path dir = fresh_dir(name);
  CheckpointOptions ck;
  ck.dir = dir.string();
  ck.every = 2;
  run_experiment(cfg, {}, {}, ck);
  return dir;
}

std::string refusal(const ExperimentConfig& cfg, const fs::path& dir) {
  CheckpointOptions ck;
  ck.dir = dir.string();
  ck.resume = true;
  try {
    run_experiment(cfg, {}, {}, ck);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

void flip_byte(const fs::path& f, std::size_t from_end) {
  std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(0, std::ios::end);
  const auto size = static_cast<std::streamoff>(io.tellg());
  const std::streamoff pos = size - static_cast<std::streamoff>(from_end);
  io.seekg(pos);
  char c = 0;
  io.get(c);
  io.seekp(pos);
  io.put(static_cast<char>(c ^ 0x01));
}

}  // namespace

TEST(Checkpoint, DamagedByteIsRefused) {
  const ExperimentConfig cfg = config({"qla-phase"}, 6);
  const fs::path dir = finished_checkpoint("damaged", cfg);
  for (std::size_t from_end : {std::size_t{1}, std::size_t{100}}) {
    const fs::path f = dir / "qla-phase-seed-12.ckpt";
    flip_byte(f, from_end);
    const std::string msg = refusal(cfg, dir);
    EXPECT_NE(msg.find("checksum mismatch"), std::string::npos) << msg;
    EXPECT_NE(msg.find("qla-phase-seed-12.ckpt"), std::string::npos) << msg;
    flip_byte(f, from_end);  // restored: accepted again
    EXPECT_EQ(refusal(cfg, dir), "");
  }
  // A truncated file (a write cut short without the atomic rename) is refused too.
  const fs::path f = dir / "qla-phase-seed-11.ckpt";
  fs::resize_file(f, fs::file_size(f) - 8);
  EXPECT_NE(refusal(cfg, dir).find("truncated"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Checkpoint, OtherFormatVersionIsRefused) {
  const ExperimentConfig cfg = config({"td"}, 6);
  const fs::path dir = finished_checkpoint("version", cfg);
  const fs::path f = dir / "td-seed-11.ckpt";
  const std::string payload = unseal_checkpoint(read_file_bytes(f.string()), f.string());
  write_file_atomic(f.string(), seal_checkpoint(payload, kCheckpointVersion + 1));
  const std::string msg = refusal(cfg, dir);
  EXPECT_NE(msg.find("format version " + std::to_string(kCheckpointVersion + 1)), std::string::npos) << msg;
  fs::remove_all(dir);
}

TEST(Checkpoint, OtherMapOrOptionsAreRefusedNamingTheDifference) {
  const ExperimentConfig cfg = config({"qla", "td"}, 6);
  const fs::path dir = finished_checkpoint("config", cfg);
  ExperimentConfig other_map = cfg;
  other_map.map = "paper13";
  EXPECT_NE(refusal(other_map, dir).find("map is open13 there, paper13 in this run"), std::string::npos);
  // Same name, other contents: a map file called like the checkpointed map is caught by the hash.
  const fs::path mapfile = dir / "open13";
  {
    std::ofstream m(mapfile);
    m << "S..\n...\n..G\n";
  }
  ExperimentConfig same_name = cfg;
  same_name.map = mapfile.string();
  EXPECT_NE(refusal(same_name, dir).find("belongs to a different run"), std::string::npos);
  ExperimentConfig more = cfg;
  more.episodes = 7;
  EXPECT_NE(refusal(more, dir).find("episodes is 6 there, 7 in this run"), std::string::npos);
  ExperimentConfig alpha = cfg;
  alpha.alpha = 0.5;
  EXPECT_NE(refusal(alpha, dir).find("qla alpha is"), std::string::npos);
  ExperimentConfig agents = cfg;
  agents.agents = {"td", "qla"};
  EXPECT_NE(refusal(agents, dir).find("agents is qla,td there, td,qla in this run"), std::string::npos);
  // The thread count is not part of the run: resuming with another one is fine.
  ExperimentConfig threads = cfg;
  threads.threads = 1;
  EXPECT_EQ(refusal(threads, dir), "");
  fs::remove_all(dir);
}

// The noise model is part of the run by its contents, as the map: the same file name with other
// contents is refused naming the model, a copy under another name (or the same model written
// otherwise) resumes, and a run without a model and one with it are told apart by name.
TEST(Checkpoint, NoiseModelIsCheckedByItsContentsNotItsFileName) {
  const auto model = [](const std::string& text, const std::string& file) {
    return std::make_shared<const noise::NoiseModel>(noise::read_noise_model(text, file));
  };
  const std::string dep = R"({"errors": [{"type": "qerror", "operations": ["*"],
                               "channel": {"name": "depolarizing", "p": 0.01}}]})";
  ExperimentConfig cfg = config({"qla-phase"}, 2);
  cfg.seeds = 1;
  cfg.noise = model(dep, "mod.json");
  cfg.noise_source = "mod.json";
  const fs::path dir = finished_checkpoint("noise", cfg);
  ExperimentConfig edited = cfg;
  edited.noise = model(R"({"errors": [{"type": "qerror", "operations": ["*"],
                           "channel": {"name": "depolarizing", "p": 0.2}}]})", "mod.json");
  const std::string msg = refusal(edited, dir);
  EXPECT_NE(msg.find("noise model (FNV-1a 64 of the parsed model) is "), std::string::npos) << msg;
  EXPECT_NE(msg.find("(file mod.json) there"), std::string::npos) << msg;
  ExperimentConfig copy = cfg;
  copy.noise = model(" {\"errors\":[{\"channel\":{\"p\":0.01,\"name\":\"depolarizing\"},\"operations\":[\"*\"],"
                     "\"type\":\"qerror\"}]}", "copy.json");
  copy.noise_source = "copy.json";
  EXPECT_EQ(refusal(copy, dir), "");
  EXPECT_EQ(noise_model_hash(*copy.noise), noise_model_hash(*cfg.noise));
  ExperimentConfig readout = cfg;
  readout.noise = model(R"({"errors": [{"type": "qerror", "operations": ["*"],
                            "channel": {"name": "depolarizing", "p": 0.01}},
                           {"type": "roerror", "operations": ["measure"], "probabilities": [[0.9, 0.1], [0, 1]]}]})",
                        "mod.json");
  EXPECT_NE(noise_model_hash(*readout.noise), noise_model_hash(*cfg.noise));
  EXPECT_NE(refusal(readout, dir), "");
  ExperimentConfig noiseless = cfg;
  noiseless.noise.reset();
  EXPECT_NE(refusal(noiseless, dir).find("(file mod.json) there, none in this run"), std::string::npos)
      << refusal(noiseless, dir);
  fs::remove_all(dir);
}

TEST(Checkpoint, FreshCheckpointIntoAnOccupiedFolderAndResumeFromNothingAreRefused) {
  const ExperimentConfig cfg = config({"td"}, 4);
  const fs::path dir = finished_checkpoint("occupied", cfg);
  CheckpointOptions ck;
  ck.dir = dir.string();
  EXPECT_THROW(run_experiment(cfg, {}, {}, ck), InvalidArgument);
  const fs::path empty = fresh_dir("empty");
  EXPECT_NE(refusal(cfg, empty).find("holds no checkpoint"), std::string::npos);
  ck.every = 0;
  ck.dir = (dir / "x").string();
  EXPECT_THROW(run_experiment(cfg, {}, {}, ck), InvalidArgument);
  fs::remove_all(dir);
}

TEST(Checkpoint, SealRoundTripsAndChecksTheHeader) {
  const std::string payload("abc\0def", 7);
  EXPECT_EQ(unseal_checkpoint(seal_checkpoint(payload), "x"), payload);
  EXPECT_THROW(unseal_checkpoint("not a checkpoint", "x"), InvalidArgument);
  std::string sealed = seal_checkpoint(payload);
  sealed[sealed.size() - 8 - 7] ^= 1;  // a header byte: the header checksum catches it
  EXPECT_THROW(unseal_checkpoint(sealed, "x"), InvalidArgument);
  // FNV-1a 64 reference values (the published test vectors of the algorithm).
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
}
