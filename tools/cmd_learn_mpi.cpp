// `qlasim learn` under mpirun (docs/distributed.md): every rank runs its share of the (agent, seed)
// runs (qla::RunShare), rank 0 gathers them, summarises and writes exactly the files one process
// writes. Checkpoints are per run, so a run resumes on whichever rank owns it now: --resume works
// with another rank count. qla knows nothing of MPI; this file is the only place they meet.
#include <chrono>
#include <exception>
#include <optional>
#include <string>

#include "circuit/error.hpp"
#include "qla/experiment.hpp"
#include "simulator/distributed/comm.hpp"

namespace qlasim::cli {

qla::ExperimentResult learn_under_mpi(const distributed::Comm& comm, const qla::ExperimentConfig& cfg,
                                      const qla::Progress& progress, const std::string& dump_dir,
                                      const qla::CheckpointOptions& ck) {
  const auto t0 = std::chrono::steady_clock::now();
  const int rank = comm.rank();
  const qla::RunShare share{static_cast<std::size_t>(rank), static_cast<std::size_t>(comm.size()), true};
  // Rank 0 creates (or checks) the checkpoint folder before any rank writes into it.
  std::string error;
  std::exception_ptr mine;
  if (rank == 0) {
    try {
      qla::prepare_checkpoint(cfg, dump_dir, ck);
    } catch (const Error& e) {
      error = e.what();
      mine = std::current_exception();
    }
  }
  comm.bcast(error, 0);
  if (mine) std::rethrow_exception(mine);
  if (!error.empty()) throw InvalidArgument(error);

  qla::ExperimentResult part;
  std::optional<qla::Interrupted> stopped;
  try {
    part = qla::run_experiment(cfg, rank == 0 ? progress : qla::Progress{}, dump_dir, ck, share);
  } catch (const qla::Interrupted& e) {
    stopped.emplace(e);
  }
  // Stopped anywhere (SIGINT/SIGTERM reach every rank through mpirun): every rank stops, each has
  // saved its runs' checkpoints; the runs that finished have theirs too.
  const std::uint64_t code = stopped ? static_cast<std::uint64_t>(stopped->signal()) + 1 : 0;
  const std::uint64_t any = comm.allreduce_max(code);
  if (any != 0) {
    if (stopped) throw *stopped;
    const int sig = static_cast<int>(any - 1);
    throw qla::Interrupted(sig, "learn: stopped on another rank (signal " + std::to_string(sig) + "); checkpoint saved in '" +
                                    ck.dir + "'; continue with the same options and --resume " + ck.dir);
  }
  const std::vector<std::string> parts = comm.gather(qla::serialize_runs(part, share), 0);
  if (rank != 0) return part;  // rank 0 writes the files
  for (std::size_t r = 1; r < parts.size(); ++r) qla::merge_runs(part, parts[r], "the runs of rank " + std::to_string(r));
  qla::summarise_experiment(cfg, part, dump_dir);
  part.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return part;
}

}  // namespace qlasim::cli
