#pragma once
// qlasim run --noise MODEL.json --method ...: the options and the noisy run (tools/cmd_noise.cpp).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "circuit/circuit.hpp"
#include "simulator/random.hpp"

namespace qlasim::cli {

struct NoiseRunOptions {
  std::string model;             // empty: no noise
  std::string method = "auto";
  std::uint64_t trajectories = 0;  // 0: the default (statevector without --shots)
};

void add_noise_options(CLI::App* run, NoiseRunOptions& o);

// Runs `circuit` under the noise model and prints the result (table, or JSON with `json`).
// Returns false, printing nothing, when the model does nothing to this circuit and the method is
// not density-matrix: the caller then runs today's noiseless path (whose output gains "method").
bool run_noise_command(const Circuit& circuit, const NoiseRunOptions& o, std::uint64_t shots, bool statevector,
                       bool json, double threshold, Rng& rng);

}  // namespace qlasim::cli
