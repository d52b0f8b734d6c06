// Trajectories against the exact density matrix (fixed seeds, chi-square and z-tests at 0.1%),
// the noiseless model against today's results, readout errors against their confusion matrix, and
// `qlasim run --noise` as a program.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "reference/dense_reference.hpp"
#include "reference/program.hpp"
#include "simulator/measure.hpp"
#include "simulator/noise/trajectory.hpp"

namespace qlasim::noise {
namespace {

// Chi-square of observed counts against expected probabilities (cells with p > 0).
double chi_square(const std::map<std::string, std::uint64_t>& counts, const std::map<std::string, double>& p,
                  std::uint64_t shots) {
  double chi = 0.0;
  for (const auto& [key, q] : p) {
    if (q <= 0.0) continue;
    const double e = q * static_cast<double>(shots);
    const double o = counts.count(key) ? static_cast<double>(counts.at(key)) : 0.0;
    chi += (o - e) * (o - e) / e;
  }
  return chi;
}

// P(read = r) over n read bits, from the true-outcome probabilities and per-bit confusion matrices.
std::map<std::string, double> read_distribution(const std::vector<double>& p, int n, const NoiseModel& m) {
  std::map<std::string, double> out;
  for (std::uint64_t r = 0; r < (std::uint64_t{1} << n); ++r) {
    double total = 0.0;
    for (std::uint64_t t = 0; t < p.size(); ++t) {
      double w = p[t];
      for (int q = 0; q < n; ++q) {
        const int tb = (t >> q) & 1, rb = (r >> q) & 1;
        const auto e = m.readout(q);
        w *= e ? e->p[tb][rb] : (tb == rb ? 1.0 : 0.0);
      }
      total += w;
    }
    std::string key(static_cast<std::size_t>(n), '0');
    for (int q = 0; q < n; ++q)
      if ((r >> q) & 1) key[static_cast<std::size_t>(n - 1 - q)] = '1';
    out[key] = total;
  }
  return out;
}

// 0.1% critical values of chi-square with df = 3 and 7; the two-sided 0.1% normal quantile.
constexpr double kChi3 = 16.27, kChi7 = 24.32, kZ = 3.29;

const char* kMixedModel = R"({"errors": [
  {"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": 0.05}},
  {"type": "qerror", "operations": ["cx"], "channel": {"name": "depolarizing", "p": 0.08, "num_qubits": 2}},
  {"type": "qerror", "operations": ["cx"], "channel": {"name": "amplitude_damping", "gamma": 0.15}},
  {"type": "qerror", "operations": ["h", "ry"], "channel": {"name": "thermal_relaxation", "t1": 40, "t2": 30, "time": 6}},
  {"type": "qerror", "operations": ["rz"], "operators": [[[1, 0], [0, [0, 0.8]]], [[0, 0], [0, 0.6]]]},
  {"type": "roerror", "operations": ["measure"], "probabilities": [[0.95, 0.05], [0.1, 0.9]], "gate_qubits": [[0]]}]})";

Circuit mixed_circuit() {
  Circuit c(3);
  c.append(gates::h(0));
  c.append(gates::cx(0, 1));
  c.append(gates::ry(0.7, 2));
  c.append(gates::cx(1, 2));
  c.append(gates::rz(0.3, 1));
  c.append(gates::h(2));
  c.append(gates::cx(2, 0));
  return c;
}

TEST(Trajectories, CountsMatchTheDensityMatrixChiSquare) {
  const NoiseModel m = read_noise_model(kMixedModel, "mixed");
  const Circuit c = mixed_circuit();
  Rng rng(1303);
  const NoisyRunResult exact = run_noisy(c, m, Method::DensityMatrix, 0, true, rng);
  EXPECT_EQ(exact.method, Method::DensityMatrix);
  const std::uint64_t shots = 20000;
  const NoisyRunResult sv = run_noisy(c, m, Method::StateVector, shots, false, rng);
  const NoisyRunResult dm = run_noisy(c, m, Method::DensityMatrix, shots, false, rng);
  const auto expected = read_distribution(exact.probabilities, 3, m);
  EXPECT_LT(chi_square(sv.counts, expected, shots), kChi7);
  EXPECT_LT(chi_square(dm.counts, expected, shots), kChi7);
}

TEST(Trajectories, MeanObservableWithinTheStatedBoundOfTheDensityMatrix) {
  const NoiseModel m = read_noise_model(kMixedModel, "mixed");
  const Circuit c = mixed_circuit();
  Rng rng(1304);
  const NoisyRunResult exact = run_noisy(c, m, Method::DensityMatrix, 0, true, rng);
  const std::uint64_t runs = 20000;
  const NoisyRunResult sv = run_noisy(c, m, Method::StateVector, 0, true, rng, runs);
  EXPECT_EQ(sv.trajectories, runs);
  // <Z_q> per trajectory lies in [-1, 1], so its standard deviation is at most 1: the mean of
  // `runs` trajectories is within kZ / sqrt(runs) of the exact value but 0.1% of the time.
  for (int q = 0; q < 3; ++q) {
    double z_exact = 0.0, z_mean = 0.0;
    for (std::size_t i = 0; i < 8; ++i) {
      const double sign = (i >> q) & 1 ? -1.0 : 1.0;
      z_exact += sign * exact.probabilities[i];
      z_mean += sign * sv.probabilities[i];
    }
    EXPECT_LT(std::abs(z_mean - z_exact), kZ / std::sqrt(static_cast<double>(runs))) << "qubit " << q;
  }
  // and the noise did something: the state is far from the noiseless one
  StateVector pure(3);
  Executor().run(c, pure);
  EXPECT_GT(std::abs(std::norm(pure[0]) - exact.probabilities[0]), 0.01);
}

TEST(Trajectories, NoiselessModelReproducesTheNoiselessSimulatorExactly) {
  ref::RefRng gen(1305);
  const NoiseModel none;
  for (int trial = 0; trial < 10; ++trial) {
    const Circuit c = ref::random_circuit(4, 30, gen, 2);
    StateVector a(4), b(4);
    Executor().run(c, a);
    const NoisyCircuit nc(c, none);
    Rng rng(7);
    std::vector<std::uint8_t> bits(static_cast<std::size_t>(c.num_clbits()));
    nc.run_trajectory(b, rng, bits, Executor(), 0, nc.circuit().size());
    ASSERT_EQ(c.global_phase(), 0.0);  // trajectories drop the (unobservable) global phase
    for (std::uint64_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "trial " << trial;
    DensityMatrix rho(4);
    nc.run_density(rho);
    const std::vector<double> p = probabilities(a);
    for (std::uint64_t i = 0; i < a.size(); ++i) EXPECT_NEAR(rho.probabilities()[i], p[i], 1e-12);
  }
}

TEST(Readout, CountsFollowTheConfusionMatrix) {
  const NoiseModel m = read_noise_model(
      R"({"errors": [{"type": "roerror", "operations": ["measure"], "probabilities": [[0.9, 0.1], [0.25, 0.75]]}]})", "ro");
  Circuit c(2, 2);
  c.append(gates::x(1));
  c.append(gates::measure(0, 0));
  c.append(gates::measure(1, 1));
  // true outcome c = 10: c0 reads 1 with 0.1, c1 reads 0 with 0.25
  const std::map<std::string, double> expected = {
      {"10", 0.9 * 0.75}, {"11", 0.1 * 0.75}, {"00", 0.9 * 0.25}, {"01", 0.1 * 0.25}};
  const std::uint64_t shots = 20000;
  for (Method method : {Method::DensityMatrix, Method::StateVector}) {
    Rng rng(1306);
    const NoisyRunResult r = run_noisy(c, m, method, shots, false, rng);
    EXPECT_LT(chi_square(r.counts, expected, shots), kChi3) << method_name(method);
  }
}

// ---- the program ---------------------------------------------------------------------------

using test_support::Result;

Result qlasim(const std::string& args) { return test_support::run_program(QLASIM_EXE, args, true); }

std::string write(const std::string& name, const std::string& text) {
  return test_support::write_file(QLASIM_TEST_TMP, name, text);
}

const std::string kGhz =
    "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[3];\ncreg c[3];\nh q[0];\ncx q[0],q[1];\ncx q[1],q[2];\n"
    "measure q -> c;\n";

TEST(RunNoise, NoiselessModelGivesTodaysOutput) {
  const std::string qasm = write("ghz.qasm", kGhz);
  const std::string quiet = write("quiet.json", R"({"errors": [{"type": "qerror", "operations": ["swap"],
      "channel": {"name": "depolarizing", "p": 0.3}}]})");
  for (const std::string& extra : {std::string(""), std::string(" --shots 500 --seed 9")}) {
    const Result plain = qlasim("run " + qasm + extra + " --json");
    const Result noisy = qlasim("run " + qasm + extra + " --json --noise " + quiet);
    ASSERT_EQ(noisy.status, 0) << noisy.out;
    nlohmann::json a = nlohmann::json::parse(plain.out), b = nlohmann::json::parse(noisy.out);
    EXPECT_EQ(b["method"], "statevector");
    b.erase("method");
    EXPECT_EQ(a, b);
    EXPECT_EQ(qlasim("run " + qasm + extra).out, qlasim("run " + qasm + extra + " --noise " + quiet).out);
  }
}

TEST(RunNoise, MethodsAgreeAndBadModelsAreRefused) {
  const std::string qasm = write("ghz.qasm", kGhz);
  const std::string model = write("dep.json", R"({"errors": [{"type": "qerror", "operations": ["h", "cx"],
      "channel": {"name": "depolarizing", "p": 0.1}}]})");
  const Result dm = qlasim("run " + qasm + " --json --noise " + model);
  ASSERT_EQ(dm.status, 0) << dm.out;
  const nlohmann::json j = nlohmann::json::parse(dm.out);
  EXPECT_EQ(j["method"], "density-matrix");  // auto, 3 qubits
  const std::vector<double> p = j["probabilities"].get<std::vector<double>>();
  EXPECT_GT(p[1], 0.0);
  EXPECT_NEAR(p[0] + p[7], 1.0 - 0.0, 0.2);
  const Result sv = qlasim("run " + qasm + " --json --method statevector --shots 4000 --seed 3 --noise " + model);
  ASSERT_EQ(sv.status, 0) << sv.out;
  const nlohmann::json k = nlohmann::json::parse(sv.out);
  EXPECT_EQ(k["method"], "statevector");
  EXPECT_EQ(k["trajectories"], 4000);
  std::uint64_t total = 0;
  for (const auto& [key, v] : k["counts"].items()) total += v.get<std::uint64_t>();
  EXPECT_EQ(total, 4000u);
  const double p000 = k["counts"].value("000", 0) / 4000.0;
  EXPECT_LT(std::abs(p000 - p[0]), kZ * std::sqrt(p[0] * (1 - p[0]) / 4000.0));

  const std::string bad = write("bad.json", R"({"errors": [{"type": "qerror", "operations": ["h"],
      "operators": [[[1, 0], [0, 1]], [[0, 1], [0, 0]]]}]})");
  const Result r = qlasim("run " + qasm + " --noise " + bad);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("noise model '" + bad + "': errors[0]: channel 'kraus': sum of K^dagger K differs from I by 1"),
            std::string::npos)
      << r.out;
  const Result missing = qlasim("run " + qasm + " --noise /nonexistent/model.json");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.out.find("/nonexistent/model.json"), std::string::npos) << missing.out;
  const std::string dyn = write("dyn.qasm", "OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[1];\ncreg c[1];\nh q[0];\n"
                                            "measure q[0] -> c[0];\nif(c==1) x q[0];\nmeasure q[0] -> c[0];\n");
  const Result d = qlasim("run " + dyn + " --method density-matrix --noise " + model);
  EXPECT_EQ(d.status, 1);
  EXPECT_NE(d.out.find("use --method statevector"), std::string::npos) << d.out;
  const Result a = qlasim("run " + dyn + " --json --shots 100 --seed 1 --noise " + model);
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_EQ(nlohmann::json::parse(a.out)["method"], "statevector");  // auto falls back for dynamic circuits
}

}  // namespace
}  // namespace qlasim::noise
