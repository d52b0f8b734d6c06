// qlasim run --noise: option parsing and printing only; the engines are in simulator/noise/.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "circuit/error.hpp"
#include "simulator/classical.hpp"
#include "simulator/noise/trajectory.hpp"
#include "tools/mpi_hooks.hpp"
#include "tools/noise_cli.hpp"

namespace qlasim::cli {

void add_noise_options(CLI::App* run, NoiseRunOptions& o) {
  run->add_option("--noise", o.model, "Noise model (JSON, docs/noise.md): channels after gates, readout errors");
  run->add_option("--method", o.method,
                  "With --noise: statevector (trajectories), density-matrix (exact, up to 14 qubits) or auto "
                  "(density matrix up to 10 qubits without mid-circuit measurement)")
      ->capture_default_str()
      ->check(CLI::IsMember({"statevector", "density-matrix", "auto"}));
  run->add_option("--trajectories", o.trajectories,
                  "With --noise --method statevector and no --shots: trajectories averaged for the probabilities "
                  "(default 1024)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 30));
}

bool run_noise_command(const Circuit& c, const NoiseRunOptions& o, std::uint64_t shots, bool statevector, bool json,
                       double threshold, Rng& rng) {
  const noise::NoiseModel model = noise::read_noise_model_file(o.model);
  const noise::Method asked = noise::method_from_name(o.method);
  if (asked != noise::Method::DensityMatrix && model.is_noiseless_for(c)) return false;
  if (statevector)
    throw InvalidArgument("run: --statevector has no meaning under noise (a noisy state is a mixture); drop it, or use "
                          "--method density-matrix for the exact probabilities");
  const int n = c.num_qubits();
  constexpr int kListAllUpTo = 20;
  const bool want_probabilities = shots == 0;
  if (want_probabilities && n > kListAllUpTo)
    throw InvalidArgument("run: with --noise above " + std::to_string(kListAllUpTo) + " qubits only counts are printed; "
                          "give --shots N");
  const std::uint64_t trajectories = o.trajectories ? o.trajectories : noise::kDefaultTrajectories;
  // Split over the ranks under mpirun (every rank gets the result; only rank 0's output is shown).
  const noise::NoisyRunResult r = cli_run_noisy(c, model, asked, shots, want_probabilities, rng, trajectories);
  if (json) {
    nlohmann::json j;
    j["num_qubits"] = n;
    j["num_clbits"] = c.num_clbits();
    j["method"] = noise::method_name(r.method);
    if (r.method == noise::Method::StateVector) j["trajectories"] = r.trajectories;
    if (want_probabilities) j["probabilities"] = r.probabilities;
    if (shots > 0) {
      j["shots"] = shots;
      j["counts"] = r.counts;
    }
    std::cout << j.dump() << '\n';
    return true;
  }
  std::cout << "# " << n << " qubit" << (n == 1 ? "" : "s") << "; noise model " << o.model << "; method "
            << noise::method_name(r.method);
  if (r.method == noise::Method::StateVector) std::cout << " (" << r.trajectories << " trajectories)";
  std::cout << '\n';
  if (!want_probabilities) {
    std::vector<std::pair<std::string, std::uint64_t>> rows(r.counts.begin(), r.counts.end());
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    const std::size_t width = std::max<std::size_t>(rows.empty() ? 0 : rows[0].first.size(), 9);
    std::cout << std::left << std::setw(static_cast<int>(width)) << "bitstring" << "  count\n";
    for (const auto& [key, count] : rows)
      std::cout << std::left << std::setw(static_cast<int>(width)) << key << "  " << count << '\n';
    return true;
  }
  const int width = std::max(n, 9);
  std::cout << std::left << std::setw(width) << "bitstring" << "  probability\n";
  for (std::uint64_t i = 0; i < r.probabilities.size(); ++i) {
    if (r.probabilities[i] <= threshold) continue;
    std::cout << std::left << std::setw(width) << bitstring(i, n) << "  " << std::setprecision(6) << r.probabilities[i] << '\n';
  }
  return true;
}

}  // namespace qlasim::cli
