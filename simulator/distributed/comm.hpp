#pragma once
// Comm: a thin RAII wrapper over MPI_COMM_WORLD for the distributed state (docs/distributed.md).
// mpi.h stays inside comm.cpp, so no other header of qlasim depends on MPI.
//
// Every call is collective or pairwise as documented; an MPI error is turned into
// qlasim::Error naming the call. Failure policy: a rank that throws calls Comm::abort (via
// tools/), which ends every rank with MPI_Abort, never a hang.
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace qlasim::distributed {

class Comm {
 public:
  // Initialises MPI if it is not yet (MPI_THREAD_FUNNELED: only the calling thread talks to MPI;
  // OpenMP threads work on the slices in between). Finalises on destruction if it initialised.
  // Collective: with more than one rank, all on one node, allocates the exchanges' shared chunks.
  Comm(int* argc = nullptr, char*** argv = nullptr);
  ~Comm();
  Comm(const Comm&) = delete;
  Comm& operator=(const Comm&) = delete;

  // True if MPI has been initialised in this process (by any Comm).
  static bool initialized() noexcept;
  // True if the process was started by mpirun (OpenMPI's or PMIx's environment variables).
  static bool launched_by_mpirun() noexcept;

  // The largest message of one MPI call, in elements (MPI counts are int): 2^26 amplitudes = 1 GiB.
  static constexpr std::size_t kMaxMessage = std::size_t{1} << 26;
  // The largest chunk exchange_chunks moves through shared memory: 2^14 amplitudes = 256 KiB, so
  // that a chunk stays in cache between the rank that writes it and the partner that reads it.
  static constexpr std::size_t kSharedChunk = std::size_t{1} << 14;

  int rank() const noexcept { return rank_; }
  int size() const noexcept { return size_; }
  // The MPI library's version string.
  static std::string library_version();

  // How many ranks share this rank's node (its shared-memory group; collective).
  int node_size() const;
  void barrier() const;
  // Sums over all ranks, in rank order on every rank (the result is the same on every rank).
  void allreduce_sum(std::span<double> values) const;
  std::uint64_t allreduce_sum(std::uint64_t value) const;
  std::uint64_t allreduce_max(std::uint64_t value) const;
  std::uint64_t allreduce_min(std::uint64_t value) const;
  // Element-wise maximum over all ranks, waiting at most `seconds` (< 0: forever); false if some
  // rank did not take part in time (the values are then unchanged).
  bool allreduce_max_within(std::span<std::uint64_t> values, double seconds) const;
  // Every rank's `value`, indexed by rank.
  std::vector<double> allgather(double value) const;
  // Swaps `chunks` chunks of `chunk` amplitudes with `partner` (pairwise: both ranks call it with
  // the same counts and the same `shared`). source(k, scratch) gives chunk k to send: a pointer into
  // the caller's data, or `scratch` (room for `chunk` amplitudes) filled with it; the data must stay
  // unchanged until sink(k) is called. sink(k, received) stores chunk k of the partner. Chunk k is
  // sent and received before sink(k), and sink(k) comes before source(k + 2).
  // Through shared memory when `shared` and shares_memory() (then chunk must be at most
  // kSharedChunk, else InvalidArgument): chunk k is written to this rank's shared chunk k % 2 (or
  // built there: it is the scratch), then, once both ranks have written theirs (a pairwise sync),
  // stored from the partner's; a last sync before returning; `recv` and `scratch` are not used.
  // Otherwise by messages, double-buffered so that chunk k + 1 is in flight (MPI_Isend/MPI_Irecv)
  // while chunk k is stored and chunk k + 2 is prepared: `recv` holds two chunks, `scratch` two
  // chunks too, or none if source never uses it.
  using ChunkSource = std::function<const std::complex<double>*(std::uint64_t, std::complex<double>*)>;
  using ChunkSink = std::function<void(std::uint64_t, const std::complex<double>*)>;
  void exchange_chunks(std::uint64_t chunks, std::size_t chunk, int partner, std::span<std::complex<double>> recv,
                       std::span<std::complex<double>> scratch, const ChunkSource& source, const ChunkSink& sink,
                       bool shared) const;
  // Whether every rank runs on this node and the shared window could be made there, so that
  // exchange_chunks can go through shared memory.
  bool shares_memory() const noexcept { return shared_ != nullptr; }
  // Broadcasts bytes from `root` (the size is broadcast first).
  void bcast(std::string& bytes, int root) const;
  // Gathers every rank's bytes at `root` (indexed by rank there, empty elsewhere).
  std::vector<std::string> gather(const std::string& bytes, int root) const;
  // Gathers every rank's amplitudes at `root`, concatenated in rank order (empty elsewhere); the
  // counts may differ. Sent in bounded messages.
  std::vector<std::complex<double>> gather(std::span<const std::complex<double>> values, int root) const;
  std::vector<std::uint64_t> gather(std::span<const std::uint64_t> values, int root) const;

  // Ends every rank (MPI_Abort) with `code`; never returns.
  [[noreturn]] static void abort(int code) noexcept;

 private:
  // Memory every rank of the node reads and writes (MPI_Win_allocate_shared): two chunks of
  // kSharedChunk per rank. Null with one rank or ranks on several nodes.
  struct Shared;
  void exchange_shared(std::uint64_t chunks, std::size_t chunk, int partner, const ChunkSource& source,
                       const ChunkSink& sink) const;

  bool owns_ = false;
  int rank_ = 0, size_ = 1;
  std::unique_ptr<Shared> shared_;
};

}  // namespace qlasim::distributed
