// The MPI session of the command line (QLASIM_MPI builds, docs/distributed.md): started by mpirun,
// `qlasim` initialises MPI, runs `run` on a state split over the ranks (simulator/distributed/),
// spreads `learn`'s runs over them (tools/cmd_learn_mpi.cpp), prints only on rank 0, and agrees on
// the exit code. Option parsing and printing stay in cmd_qasm.cpp / cmd_qla.cpp.
#include <unistd.h>

#include <cstdlib>
#include <exception>
#include <functional>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <string>

#include "circuit/error.hpp"
#include "simulator/distributed/comm.hpp"
#include "simulator/distributed/distributed_program.hpp"
#include "simulator/distributed/distributed_run.hpp"
#include "simulator/distributed/noisy_run.hpp"
#include "simulator/state_vector.hpp"
#include "tools/mpi_hooks.hpp"

namespace qlasim::cli {

qla::ExperimentResult learn_under_mpi(const distributed::Comm& comm, const qla::ExperimentConfig& cfg,
                                      const qla::Progress& progress, const std::string& dump_dir,
                                      const qla::CheckpointOptions& ck);  // tools/cmd_learn_mpi.cpp

namespace {

// Seconds a failed rank waits for the others to reach the end before it ends them all.
constexpr double kAgreeSeconds = 3.0;

class NullBuf : public std::streambuf {
 protected:
  int overflow(int c) override { return c == traits_type::eof() ? 0 : c; }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

// Ranks on this node (OpenMPI sets it), for the memory each rank can count on.
int local_ranks(int fallback) {
  if (const char* v = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE")) {
    const int n = std::atoi(v);
    if (n > 0) return n;
  }
  return fallback;
}

void print_info(const distributed::Comm& comm, std::ostream& out) {
  const std::uint64_t avail = StateVector::bytes_available();
  const int here = local_ranks(comm.size());
  const std::uint64_t per_rank = avail / static_cast<std::uint64_t>(here);
  out << "mpi: built in, " << distributed::Comm::library_version() << '\n';
  out << "mpi ranks: " << comm.size() << " (" << here << " on this node)\n";
  out << "memory per rank: " << (per_rank >> 20) << " MiB (available on this node / its ranks)\n";
  if (comm.size() > 1)
    out << "exchanges: " << (comm.shares_memory() ? "through shared memory (every rank on this node)" : "by messages")
        << '\n';
  int g = 0;
  while ((1 << (g + 1)) <= comm.size()) ++g;
  int local = 0;
  while (local < StateVector::kMaxQubits && StateVector::bytes_needed(local + 1) <= per_rank) ++local;
  const bool power = (comm.size() & (comm.size() - 1)) == 0;
  if (power) {
    out << "largest distributed state: " << std::min(StateVector::kMaxQubits, local + g) << " qubits ("
        << local << " local per rank, " << g << " global)\n";
  } else {
    out << "largest distributed state: none (" << comm.size()
        << " ranks; `run` needs a power of two of ranks, `learn` takes any count)\n";
  }
}

// QLASIM_MPI_STATS=1: the split and the exchanges, on standard error (rank 0).
void print_stats(const distributed::Comm& comm, int global_qubits, const distributed::ExchangeStats& stats) {
  if (!std::getenv("QLASIM_MPI_STATS") || comm.rank() != 0) return;
  std::cerr << "qlasim: mpi: " << comm.size() << " ranks, " << global_qubits << " global qubits, " << stats.exchanges
            << " exchanges (" << stats.through_shared_memory << " through shared memory), " << (stats.bytes_sent >> 20)
            << " MiB sent by rank 0 in " << stats.seconds << " s\n";
}

// Every rank must hold the same generator: the ranks draw the same outcomes and so make the same
// collective calls. Each rank compares one draw of a copy with every other rank's (a rank whose draw
// is not the maximum, or whose complement is not, differs from some rank), so all of them throw.
void check_same_generator(const distributed::Comm& comm, const Rng& rng) {
  Rng probe = rng;
  const std::uint64_t v = probe();
  if (comm.allreduce_max(v) != v || comm.allreduce_max(~v) != ~v)
    throw std::logic_error("mpi: the ranks hold different random generators (a seed not shared by rank 0)");
}

}  // namespace

int run_under_mpi(int argc, char** argv, int (*run)(int, char**)) {
  if (!distributed::Comm::launched_by_mpirun()) return run(argc, argv);
  distributed::Comm comm(&argc, &argv);
  MpiHooks& hooks = mpi_hooks();
  hooks.output_rank = comm.rank() == 0;
  hooks.run_circuit = [&comm](const Circuit& c, std::uint64_t shots, Rng& rng, const StateWanted& wanted,
                              const ExecutionOptions& exec) {
    check_same_generator(comm, rng);
    distributed::StateRequest request;
    if (!wanted.whole) request = {distributed::StateRequest::Kind::Listing, wanted.threshold, wanted.top};
    distributed::DistributedRun d = distributed::run_circuit_distributed(comm, c, shots, rng, exec, request);
    print_stats(comm, d.global_qubits, d.stats);
    return CliRun{std::move(d.run), std::move(d.listing), d.above};
  };
  hooks.run_program = [&comm](const qasm::Program& program, std::uint64_t shots, Rng& rng, int* num_qubits,
                              int* num_clbits, const StateMachineOptions& machine, bool* by_bits) {
    check_same_generator(comm, rng);
    distributed::DistributedOptions opt;
    opt.use_plan = machine.plans;
    distributed::DistributedMachine m(comm, rng, opt);
    auto counts = run_program_shots(program, shots, m, num_qubits, num_clbits, by_bits);
    print_stats(comm, m.global_qubits(), m.stats());
    return counts;
  };
  hooks.run_noisy = [&comm](const Circuit& c, const noise::NoiseModel& model, noise::Method method,
                            std::uint64_t shots, bool want_probabilities, Rng& rng, std::uint64_t trajectories) {
    check_same_generator(comm, rng);
    distributed::DistributedNoisyRun d =
        distributed::run_noisy_distributed(comm, c, model, method, shots, want_probabilities, rng, trajectories);
    print_stats(comm, d.global_qubits, d.stats);
    return std::move(d.result);
  };
  hooks.run_experiment = [&comm](const qla::ExperimentConfig& cfg, const qla::Progress& progress,
                                 const std::string& dump_dir, const qla::CheckpointOptions& ck) {
    return learn_under_mpi(comm, cfg, progress, dump_dir, ck);
  };
  hooks.from_rank0 = [&comm](const std::function<std::string()>& make) {
    // One byte says whether rank 0 succeeded; the rest is the result or its error message.
    std::string message;
    std::exception_ptr failure;
    if (comm.rank() == 0) {
      try {
        message = '+' + make();
      } catch (const std::exception& e) {
        message = std::string("-") + e.what();
        failure = std::current_exception();
      }
    }
    comm.bcast(message, 0);
    if (failure) std::rethrow_exception(failure);
    if (message.empty() || message[0] != '+')
      throw Error("rank 0 failed: " + (message.empty() ? std::string("(no message)") : message.substr(1)));
    return message.substr(1);
  };
  hooks.info = [&comm](std::ostream& out) { print_info(comm, out); };

  // Only rank 0 prints; the others' standard error is kept until the ranks agree on the outcome.
  NullBuf null;
  std::ostringstream captured;
  std::streambuf* const old_out = std::cout.rdbuf();
  std::streambuf* const old_err = std::cerr.rdbuf();
  if (comm.rank() != 0) {
    std::cout.rdbuf(&null);
    std::cerr.rdbuf(captured.rdbuf());
  }
  const int code = run(argc, argv);
  std::cout.flush();
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  hooks = MpiHooks{};

  // [the largest exit code, rank 0's]: a rank that failed alone (the others wait in a collective
  // it left) does not get an answer in time and ends every rank with its message.
  std::uint64_t v[2] = {static_cast<std::uint64_t>(code), comm.rank() == 0 ? static_cast<std::uint64_t>(code) : 0};
  if (!comm.allreduce_max_within(v, code == 0 ? -1.0 : kAgreeSeconds)) {
    if (comm.rank() != 0) std::cerr << "qlasim: rank " << comm.rank() << " of " << comm.size() << ": " << captured.str();
    std::cerr.flush();
    distributed::Comm::abort(code);
  }
  // Every rank got here. Rank 0 printed its own errors; another rank's error shows when rank 0 had none.
  if (comm.rank() != 0 && code != 0 && v[1] == 0)
    std::cerr << "qlasim: rank " << comm.rank() << " of " << comm.size() << ": " << captured.str();
  return static_cast<int>(v[0]);
}

}  // namespace qlasim::cli
