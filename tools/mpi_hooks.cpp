#include "tools/mpi_hooks.hpp"

#include <random>

#include "circuit/qasm/qasm.hpp"

namespace qlasim::cli {

#if defined(QLASIM_WITH_MPI)
int run_under_mpi(int argc, char** argv, int (*run)(int, char**));  // tools/cmd_run_mpi.cpp
#endif

MpiHooks& mpi_hooks() {
  static MpiHooks hooks;
  return hooks;
}

CliRun cli_run_circuit(const Circuit& c, std::uint64_t shots, Rng& rng, const StateWanted& wanted,
                       const ExecutionOptions& options) {
  if (mpi_hooks().run_circuit) return mpi_hooks().run_circuit(c, shots, rng, wanted, options);
  return CliRun{run_circuit(c, shots, rng, {}, options), std::nullopt, 0};
}

std::map<std::string, std::uint64_t> cli_run_program(const qasm::Program& program, std::uint64_t shots, Rng& rng,
                                                     int* num_qubits, int* num_clbits,
                                                     const StateMachineOptions& options, bool* by_bits) {
  if (mpi_hooks().run_program)
    return mpi_hooks().run_program(program, shots, rng, num_qubits, num_clbits, options, by_bits);
  return run_program_shots(program, shots, rng, num_qubits, num_clbits, options, by_bits);
}

noise::NoisyRunResult cli_run_noisy(const Circuit& c, const noise::NoiseModel& model, noise::Method method,
                                    std::uint64_t shots, bool want_probabilities, Rng& rng, std::uint64_t trajectories) {
  if (mpi_hooks().run_noisy) return mpi_hooks().run_noisy(c, model, method, shots, want_probabilities, rng, trajectories);
  return noise::run_noisy(c, model, method, shots, want_probabilities, rng, trajectories);
}

qla::ExperimentResult cli_run_experiment(const qla::ExperimentConfig& cfg, const qla::Progress& progress,
                                         const std::string& dump_dir, const qla::CheckpointOptions& ck) {
  if (mpi_hooks().run_experiment) return mpi_hooks().run_experiment(cfg, progress, dump_dir, ck);
  return qla::run_experiment(cfg, progress, dump_dir, ck);
}

namespace {
std::string on_rank0(const std::function<std::string()>& make) {
  return mpi_hooks().from_rank0 ? mpi_hooks().from_rank0(make) : make();
}
}  // namespace

std::string cli_read_source(const std::string& path, const qasm::Limits& limits) {
  return on_rank0([&] { return qasm::read_program(path, limits); });
}

std::uint64_t cli_fresh_seed() {
  const std::string s = on_rank0([] {
    std::random_device device;
    const std::uint64_t seed = (static_cast<std::uint64_t>(device()) << 32) ^ device();
    return std::to_string(seed);
  });
  return std::stoull(s);
}

bool is_output_rank() { return mpi_hooks().output_rank; }

void print_mpi_info(std::ostream& out) {
  if (mpi_hooks().info) {
    mpi_hooks().info(out);
    return;
  }
#if defined(QLASIM_WITH_MPI)
  out << "mpi: built in; not started by mpirun (1 rank)\n";
#else
  out << "mpi: not built in (configure with -DQLASIM_MPI=ON and libopenmpi-dev)\n";
#endif
}

int run_maybe_distributed(int argc, char** argv, int (*run)(int, char**)) {
#if defined(QLASIM_WITH_MPI)
  return run_under_mpi(argc, argv, run);
#else
  return run(argc, argv);
#endif
}

}  // namespace qlasim::cli
