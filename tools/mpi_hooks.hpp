#pragma once
// The seam between the commands and MPI (docs/distributed.md). The commands call these instead of
// the libraries' run_circuit / run_experiment; in one process (or a build without QLASIM_MPI) they
// are exactly those. Under mpirun, tools/cmd_run_mpi.cpp installs the distributed versions: `run`
// splits the state over the ranks, `learn` spreads the (agent, seed) runs over them, and only rank
// 0 writes output (is_output_rank()).
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <string>

#include "circuit/circuit.hpp"
#include "circuit/qasm/program.hpp"
#include "qla/experiment.hpp"
#include "simulator/measure.hpp"
#include "simulator/noise/trajectory.hpp"
#include "simulator/random.hpp"
#include "simulator/program_runner.hpp"
#include "simulator/run.hpp"

namespace qlasim::cli {

// What `run` prints of the final state: the whole state (small registers), or a listing of the
// basis states above `threshold` (the `top` most probable, or all of them when top == 0).
struct StateWanted {
  bool whole = true;
  double threshold = 0.0;
  std::size_t top = 0;
};
struct CliRun {
  CircuitRun run;
  std::optional<std::vector<BasisEntry>> listing;  // a distributed run's listing, when the whole state was not asked
  std::uint64_t above = 0;                         // with the listing: how many states are above the threshold
};

struct MpiHooks {
  std::function<CliRun(const Circuit&, std::uint64_t shots, Rng&, const StateWanted&, const ExecutionOptions&)>
      run_circuit;
  // An OpenQASM 3 program with run-time classical control, shot by shot (run_program_shots).
  std::function<std::map<std::string, std::uint64_t>(const qasm::Program&, std::uint64_t shots, Rng&, int* num_qubits,
                                                     int* num_clbits, const StateMachineOptions&, bool* by_bits)>
      run_program;
  // `run --noise` (noise::run_noisy), the trajectories on the split state.
  std::function<noise::NoisyRunResult(const Circuit&, const noise::NoiseModel&, noise::Method, std::uint64_t shots,
                                      bool want_probabilities, Rng&, std::uint64_t trajectories)>
      run_noisy;
  std::function<qla::ExperimentResult(const qla::ExperimentConfig&, const qla::Progress&, const std::string& dump_dir,
                                      const qla::CheckpointOptions&)>
      run_experiment;
  // Runs `make` on rank 0 only and gives every rank its result; an error there is rethrown on
  // rank 0 and becomes an Error naming it on the others (so every rank stops at the same point).
  std::function<std::string(const std::function<std::string()>& make)> from_rank0;
  std::function<void(std::ostream&)> info;  // `qlasim info`'s MPI lines
  bool output_rank = true;                  // false on ranks other than 0
};
MpiHooks& mpi_hooks();

// Under mpirun the distributed run (the state never gathered whole unless `wanted.whole`), else
// run_circuit with `options`.
CliRun cli_run_circuit(const Circuit& circuit, std::uint64_t shots, Rng& rng, const StateWanted& wanted,
                       const ExecutionOptions& options);
// Under mpirun on the split state (simulator/distributed/distributed_program.hpp), else
// run_program_shots on a StateMachine with `options`.
std::map<std::string, std::uint64_t> cli_run_program(const qasm::Program& program, std::uint64_t shots, Rng& rng,
                                                     int* num_qubits, int* num_clbits,
                                                     const StateMachineOptions& options, bool* by_bits);
// Under mpirun the trajectories on the split state (simulator/distributed/noisy_run.hpp; every rank
// gets the result), else noise::run_noisy.
noise::NoisyRunResult cli_run_noisy(const Circuit& circuit, const noise::NoiseModel& model, noise::Method method,
                                    std::uint64_t shots, bool want_probabilities, Rng& rng, std::uint64_t trajectories);
qla::ExperimentResult cli_run_experiment(const qla::ExperimentConfig& config, const qla::Progress& progress,
                                         const std::string& dump_dir, const qla::CheckpointOptions& checkpoint);
// The text of `run`'s input file (`-`: standard input, which only rank 0 of mpirun receives), read
// on rank 0 and shared under mpirun.
std::string cli_read_source(const std::string& path, const qasm::Limits& limits);
// A seed for a run without --seed: one draw of std::random_device, rank 0's under mpirun (every
// rank must hold the same generator: the ranks draw together, and a collective run whose ranks
// drew differently would take different branches and wait for each other for ever).
std::uint64_t cli_fresh_seed();
// False on MPI ranks other than 0: they compute but write neither output nor files.
bool is_output_rank();
void print_mpi_info(std::ostream& out);

// main's entry: runs `run` directly, or, started by mpirun in an MPI build, inside an MPI session
// (tools/cmd_run_mpi.cpp) that installs the hooks and agrees on the exit code: an error on one
// rank ends every rank with that rank's message (MPI_Abort), never a hang.
int run_maybe_distributed(int argc, char** argv, int (*run)(int, char**));

}  // namespace qlasim::cli
