// Noisy action registers (issue 13): the cached transfer matrices against the gate path, readout
// in action selection, checkpoints, and a learning run under noise.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "qla/checkpoint.hpp"
#include "qla/experiment.hpp"
#include "qla/noisy_registers.hpp"

namespace qlasim::qla {
namespace {

std::shared_ptr<const noise::NoiseModel> model(const std::string& json) {
  return std::make_shared<const noise::NoiseModel>(noise::read_noise_model(json, "test"));
}

const char* kNoisy = R"({"basis": "cx-u", "errors": [
  {"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": 0.02}},
  {"type": "qerror", "operations": ["cx"], "channel": {"name": "amplitude_damping", "gamma": 0.03}}]})";

TEST(NoisyRegisters, TransferEqualsTheGatePath) {
  const char* native = R"({"errors": [
    {"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": 0.02}},
    {"type": "qerror", "operations": ["cz", "ccz"], "channel": {"name": "amplitude_damping", "gamma": 0.03}}]})";
  for (const char* text : {kNoisy, native})
    for (int actions : {4, 8}) {
      const auto m = model(text);
      RegisterBank bank(6, actions, true, m);
      ASSERT_NE(bank.noisy(), nullptr);
      std::mt19937 rng(1313);
      std::vector<std::vector<std::uint32_t>> applied(6);
      for (int step = 0; step < 40; ++step) {
        UpdateKey key{static_cast<std::uint32_t>(rng() % actions), 1, step % 3 != 0, static_cast<int>(rng() % 64),
                      static_cast<int>(rng() % 64)};
        const int s = static_cast<int>(rng() % 6);
        const std::uint32_t id = bank.update_id(key);
        bank.apply(s, id);
        applied[static_cast<std::size_t>(s)].push_back(id);
      }
      for (int s = 0; s < 6; ++s) {
        // the gate path: the preparation, then each update in the model's basis, channels after every gate
        noise::DensityMatrix rho(bank.num_qubits());
        noise::NoisyCircuit(bank.preparation_circuit(), *m).run_density(rho);
        for (std::uint32_t id : applied[static_cast<std::size_t>(s)])
          noise::NoisyCircuit(bank.update(id).circuit, *m).run_density(rho);
        const auto d2 = bank.dim() * bank.dim();
        double worst = 0.0;
        for (std::uint64_t i = 0; i < d2; ++i) worst = std::max(worst, std::abs(rho.vector()[i] - bank.noisy()->rho(s)[i]));
        EXPECT_LT(worst, 1e-12) << actions << " actions, register " << s;
        if (bank.info(s).updates > 0) {
          EXPECT_LT(bank.noisy()->purity(s), 0.999);
        }
        if (text == native) {  // in the native basis the accumulated circuit is exactly those gates
          noise::DensityMatrix whole(bank.num_qubits());
          noise::NoisyCircuit(bank.accumulated_circuit(s), *m).run_density(whole);
          for (std::uint64_t i = 0; i < d2; ++i) EXPECT_NEAR(std::abs(whole.vector()[i] - rho.vector()[i]), 0.0, 1e-12);
        }
      }
    }
}

TEST(NoisyRegisters, NoiselessModelMatchesTheNoiselessBank) {
  RegisterBank plain(3, 4, false), noisy(3, 4, false, model(R"({"errors": []})"));
  for (int s = 0; s < 3; ++s)
    for (std::uint32_t a = 0; a < 4; ++a) {
      const UpdateKey key{a, 1, true, 10 + static_cast<int>(a), 5};
      plain.apply(s, plain.update_id(key));
      noisy.apply(s, noisy.update_id(key));
    }
  for (int s = 0; s < 3; ++s) {
    for (int a = 0; a < 4; ++a) EXPECT_NEAR(plain.probability(s, a), noisy.probability(s, a), 1e-12);
    EXPECT_NEAR(noisy.noisy()->purity(s), 1.0, 1e-12);
    EXPECT_EQ(plain.most_probable(s), noisy.most_probable(s));
  }
}

TEST(NoisyRegisters, SelectionReadsThroughTheReadoutError) {
  // One plain Grover iteration on action 3 of 4 makes it certain; each bit then reads wrong with 0.1.
  const auto m = model(R"({"errors": [{"type": "roerror", "operations": ["measure"], "probabilities": [[0.9, 0.1], [0.1, 0.9]]}]})");
  RegisterBank bank(1, 4, true, m);
  bank.apply(0, bank.update_id(UpdateKey{3, 1, false, 0, 0}));
  EXPECT_NEAR(bank.probability(0, 3), 1.0, 1e-12);
  const double expected[4] = {0.01, 0.09, 0.09, 0.81};
  for (bool shots : {false, true}) {
    Rng rng(1314);
    const int n = shots ? 4000 : 20000;
    int counts[4] = {};
    std::uint64_t gates = 0;
    for (int i = 0; i < n; ++i) ++counts[shots ? bank.sample_shot(0, rng, gates) : bank.sample(0, rng)];
    double chi = 0.0;
    for (int a = 0; a < 4; ++a) chi += std::pow(counts[a] - expected[a] * n, 2) / (expected[a] * n);
    EXPECT_LT(chi, 16.27) << (shots ? "shots" : "probabilities");  // chi-square, df 3, 0.1%
    if (shots) {
      EXPECT_GT(gates, 0u);
    }
  }
}

TEST(NoisyRegisters, CheckpointRoundTrip) {
  const auto m = model(kNoisy);
  RegisterBank a(4, 4, false, m), b(4, 4, false, m);
  a.apply(2, a.update_id(UpdateKey{1, 1, true, 20, 20}));
  StateWriter w;
  a.save_state(w);
  StateReader r(w.bytes(), "mem");
  b.load_state(r);
  for (std::uint64_t i = 0; i < 16; ++i) EXPECT_EQ(a.noisy()->rho(2)[i], b.noisy()->rho(2)[i]);
}

// Every register agent learns on noisy registers (docs/noise.md lists them): each run's registers
// lose purity and the JSON reports it.
TEST(NoisyLearning, RunsAndReportsPurity) {
  ExperimentConfig cfg;
  cfg.agents = {"qla", "qla-phase", "qla-parallel", "qla-q"};
  cfg.episodes = 15;
  cfg.seeds = 1;
  cfg.max_steps = 3000;
  cfg.threads = 2;
  cfg.noise = model(R"({"errors": [{"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": 0.01}}]})");
  cfg.noise_source = "test";
  const ExperimentResult res = run_experiment(cfg);
  ASSERT_EQ(res.runs.size(), cfg.agents.size());
  const auto json = nlohmann::json::parse(to_json(res));
  for (const RunResult& run : res.runs) {
    ASSERT_FALSE(run.purity.empty()) << run.agent;
    double lowest = 1.0;
    for (const auto& [updates, p] : run.purity) {
      if (updates == 0) {
        EXPECT_NEAR(p, 1.0 - 0.0, 0.05) << run.agent;  // only the noisy preparation
      }
      lowest = std::min(lowest, p);
    }
    EXPECT_LT(lowest, 0.9) << run.agent;
    EXPECT_TRUE(json["agents"][run.agent].contains("register_purity")) << run.agent;
  }
}

}  // namespace
}  // namespace qlasim::qla
