#include "simulator/distributed/comm.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "circuit/error.hpp"

namespace qlasim::distributed {
namespace {

constexpr std::size_t kMaxMessage = Comm::kMaxMessage;

void check(int rc, const char* call) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(rc, text, &len);
  throw Error(std::string("MPI: ") + call + " failed: " + std::string(text, static_cast<std::size_t>(len)));
}

int to_int(std::size_t n) { return static_cast<int>(n); }

}  // namespace

// Two chunks per rank of memory every rank of the node maps (MPI_Win_allocate_shared), for
// Comm::exchange_chunks: a rank writes its chunk, the partner reads it, with the pairwise sync of
// MPI's shared-memory model in between.
struct Comm::Shared {
  MPI_Comm node = MPI_COMM_NULL;
  MPI_Win win = MPI_WIN_NULL;
  std::vector<std::complex<double>*> bases;  // rank r's two chunks, page-aligned

  // Collective: null unless every rank of the job is on this node (then every node sees fewer
  // ranks than the job, so the ranks agree).
  static std::unique_ptr<Shared> allocate(int rank, int size) {
    auto s = std::make_unique<Shared>();
    check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &s->node),
          "MPI_Comm_split_type");
    int node_ranks = 0;
    check(MPI_Comm_size(s->node, &node_ranks), "MPI_Comm_size");
    if (node_ranks != size) {
      MPI_Comm_free(&s->node);
      return nullptr;
    }
    // One page more than the chunks, the base rounded up to a page: Open MPI 4.1 puts a header
    // before the first rank's segment and packs the others after it. The segments map at the
    // same page offset in every process, so every rank rounds every base alike.
    constexpr std::size_t kPage = 4096;
    const std::size_t bytes = 2 * kSharedChunk * sizeof(std::complex<double>);
    // Errors come back as codes; a rank that cannot take part (no shared window component, no
    // unified memory model, too small a segment) makes every rank exchange by messages instead.
    MPI_Comm_set_errhandler(s->node, MPI_ERRORS_RETURN);
    void* mine = nullptr;
    bool ok = MPI_Win_allocate_shared(static_cast<MPI_Aint>(bytes + kPage), 1, MPI_INFO_NULL, s->node, &mine,
                                      &s->win) == MPI_SUCCESS;
    if (ok) {
      MPI_Win_set_errhandler(s->win, MPI_ERRORS_RETURN);
      int* model = nullptr;
      int has = 0;
      ok = MPI_Win_get_attr(s->win, MPI_WIN_MODEL, &model, &has) == MPI_SUCCESS && has && *model == MPI_WIN_UNIFIED;
    }
    s->bases.resize(static_cast<std::size_t>(size));
    for (int r = 0; ok && r < size; ++r) {  // node rank r is world rank r (split with key = world rank)
      MPI_Aint got = 0;
      int unit = 0;
      void* base = nullptr;
      ok = MPI_Win_shared_query(s->win, r, &got, &unit, &base) == MPI_SUCCESS;
      const std::uintptr_t at = reinterpret_cast<std::uintptr_t>(base), aligned = (at + kPage - 1) / kPage * kPage;
      ok = ok && static_cast<std::size_t>(got) >= bytes + (aligned - at);
      s->bases[static_cast<std::size_t>(r)] = reinterpret_cast<std::complex<double>*>(aligned);
    }
    int all = ok ? 1 : 0;
    check(MPI_Allreduce(MPI_IN_PLACE, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
    // Freeing is collective over the window, which the failed ranks may not have: left as it is.
    if (all == 0) return nullptr;
    check(MPI_Win_lock_all(MPI_MODE_NOCHECK, s->win), "MPI_Win_lock_all");
    return s;
  }

  // Collective over the node; skipped after MPI_Finalize.
  void release() noexcept {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (finalized) return;
    MPI_Win_unlock_all(win);
    MPI_Win_free(&win);
    MPI_Comm_free(&node);
  }

  // Pairwise: every store this rank or `partner` made before is visible to the other after.
  void sync(int partner) const {
    check(MPI_Win_sync(win), "MPI_Win_sync");
    char none = 0;
    check(MPI_Sendrecv(&none, 0, MPI_CHAR, partner, 29, &none, 0, MPI_CHAR, partner, 29, MPI_COMM_WORLD,
                       MPI_STATUS_IGNORE),
          "MPI_Sendrecv");
    check(MPI_Win_sync(win), "MPI_Win_sync");
  }
};

Comm::Comm(int* argc, char*** argv) {
  if (!initialized()) {
    int provided = 0;
    check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    owns_ = true;
    // Errors come back as return codes (turned into exceptions) instead of aborting silently.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  }
  check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
  if (size_ > 1) shared_ = Shared::allocate(rank_, size_);
}

Comm::~Comm() {
  // An exception unwinding past the Comm on one rank: end every rank (the failure policy), since
  // the collective calls below would wait for ranks that went on.
  if (size_ > 1 && std::uncaught_exceptions() > 0) abort(1);
  if (shared_) shared_->release();
  if (!owns_) return;
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

bool Comm::initialized() noexcept {
  int flag = 0;
  MPI_Initialized(&flag);
  return flag != 0;
}

bool Comm::launched_by_mpirun() noexcept {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr ||
         std::getenv("PMI_SIZE") != nullptr;
}

std::string Comm::library_version() {
  char text[MPI_MAX_LIBRARY_VERSION_STRING];
  int len = 0;
  MPI_Get_library_version(text, &len);
  std::string s(text, static_cast<std::size_t>(len));
  const auto nl = s.find_first_of("\n,");
  return nl == std::string::npos ? s : s.substr(0, nl);
}

int Comm::node_size() const {
  MPI_Comm node;
  check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node),
        "MPI_Comm_split_type");
  int n = 1;
  const int rc = MPI_Comm_size(node, &n);
  MPI_Comm_free(&node);
  check(rc, "MPI_Comm_size");
  return n;
}

void Comm::barrier() const { check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }

void Comm::allreduce_sum(std::span<double> values) const {
  // Gathered and summed in rank order on every rank: MPI_Allreduce may associate differently per
  // rank, and every rank must take the same branch on the result (a measurement outcome).
  const std::size_t k = values.size();
  std::vector<double> all(k * static_cast<std::size_t>(size_));
  check(MPI_Allgather(values.data(), to_int(k), MPI_DOUBLE, all.data(), to_int(k), MPI_DOUBLE, MPI_COMM_WORLD),
        "MPI_Allgather");
  for (std::size_t i = 0; i < k; ++i) {
    double s = 0.0;
    for (std::size_t r = 0; r < static_cast<std::size_t>(size_); ++r) s += all[r * k + i];
    values[i] = s;
  }
}

std::uint64_t Comm::allreduce_sum(std::uint64_t value) const {
  std::uint64_t out = 0;
  check(MPI_Allreduce(&value, &out, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
  return out;
}

std::uint64_t Comm::allreduce_max(std::uint64_t value) const {
  std::uint64_t out = 0;
  check(MPI_Allreduce(&value, &out, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  return out;
}

std::uint64_t Comm::allreduce_min(std::uint64_t value) const {
  std::uint64_t out = 0;
  check(MPI_Allreduce(&value, &out, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
  return out;
}

bool Comm::allreduce_max_within(std::span<std::uint64_t> values, double seconds) const {
  std::vector<std::uint64_t> out(values.size());
  MPI_Request req;
  check(MPI_Iallreduce(values.data(), out.data(), to_int(values.size()), MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD, &req),
        "MPI_Iallreduce");
  const double start = MPI_Wtime();
  for (;;) {
    int done = 0;
    check(MPI_Test(&req, &done, MPI_STATUS_IGNORE), "MPI_Test");
    if (done) break;
    if (seconds >= 0 && MPI_Wtime() - start > seconds) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::copy(out.begin(), out.end(), values.begin());
  return true;
}

std::vector<double> Comm::allgather(double value) const {
  std::vector<double> out(static_cast<std::size_t>(size_));
  check(MPI_Allgather(&value, 1, MPI_DOUBLE, out.data(), 1, MPI_DOUBLE, MPI_COMM_WORLD), "MPI_Allgather");
  return out;
}

void Comm::exchange_chunks(std::uint64_t chunks, std::size_t chunk, int partner, std::span<std::complex<double>> recv,
                           std::span<std::complex<double>> scratch, const ChunkSource& source,
                           const ChunkSink& sink, bool shared) const {
  if (shared && shared_) {
    if (chunk > kSharedChunk)
      throw InvalidArgument("Comm::exchange_chunks: chunks of " + std::to_string(chunk) +
                            " amplitudes through shared memory, allowed at most " + std::to_string(kSharedChunk));
    return exchange_shared(chunks, chunk, partner, source, sink);
  }
  if (chunk > kMaxMessage || recv.size() < 2 * chunk || (!scratch.empty() && scratch.size() < 2 * chunk))
    throw InvalidArgument("Comm::exchange_chunks: chunks of " + std::to_string(chunk) + " amplitudes need two of " +
                          "them in the receive buffer (and the scratch buffer, if any), at most " +
                          std::to_string(kMaxMessage) + " each");
  MPI_Request req[2][2];  // [chunk parity][receive, send]
  for (std::uint64_t k = 0; k <= chunks; ++k) {
    if (k < chunks) {  // chunk k goes in flight
      const std::size_t at = (k & 1) * chunk;
      const std::complex<double>* send = source(k, scratch.empty() ? nullptr : scratch.data() + at);
      check(MPI_Irecv(recv.data() + at, to_int(chunk), MPI_CXX_DOUBLE_COMPLEX, partner, 17, MPI_COMM_WORLD,
                      &req[k & 1][0]),
            "MPI_Irecv");
      check(MPI_Isend(send, to_int(chunk), MPI_CXX_DOUBLE_COMPLEX, partner, 17, MPI_COMM_WORLD, &req[k & 1][1]),
            "MPI_Isend");
    }
    if (k > 0) {  // chunk k - 1 arrives and is stored while chunk k moves
      const std::uint64_t j = k - 1;
      check(MPI_Waitall(2, req[j & 1], MPI_STATUSES_IGNORE), "MPI_Waitall");
      sink(j, recv.data() + (j & 1) * chunk);
    }
  }
}

// Chunk k is written to this rank's shared chunk k % 2 and read from the partner's once both have
// written: one sync per chunk. Before this rank writes chunk k % 2 again (chunk k + 2), the sync
// of chunk k + 1 has shown that the partner has stored chunk k; the last sync does the same for
// the next call.
void Comm::exchange_shared(std::uint64_t chunks, std::size_t chunk, int partner, const ChunkSource& source,
                           const ChunkSink& sink) const {
  std::complex<double>* const mine = shared_->bases[static_cast<std::size_t>(rank_)];
  const std::complex<double>* const theirs = shared_->bases[static_cast<std::size_t>(partner)];
  for (std::uint64_t k = 0; k < chunks; ++k) {
    std::complex<double>* slot = mine + (k & 1) * chunk;
    const std::complex<double>* out = source(k, slot);
    if (out != slot) std::memcpy(static_cast<void*>(slot), out, chunk * sizeof(std::complex<double>));
    shared_->sync(partner);
    sink(k, theirs + (k & 1) * chunk);
  }
  shared_->sync(partner);
}

void Comm::bcast(std::string& bytes, int root) const {
  std::uint64_t n = bytes.size();
  check(MPI_Bcast(&n, 1, MPI_UINT64_T, root, MPI_COMM_WORLD), "MPI_Bcast");
  bytes.resize(n);
  for (std::size_t off = 0; off < n; off += kMaxMessage) {
    const std::size_t len = std::min<std::size_t>(kMaxMessage, n - off);
    check(MPI_Bcast(bytes.data() + off, to_int(len), MPI_CHAR, root, MPI_COMM_WORLD), "MPI_Bcast");
  }
}

namespace {

// Rank-ordered gather of variable-length arrays of `T` at `root`, one message per rank and piece.
template <class T>
std::vector<T> gather_impl(std::span<const T> values, int root, int rank, int size, MPI_Datatype type) {
  std::uint64_t n = values.size();
  std::vector<std::uint64_t> counts(static_cast<std::size_t>(size));
  check(MPI_Gather(&n, 1, MPI_UINT64_T, counts.data(), 1, MPI_UINT64_T, root, MPI_COMM_WORLD), "MPI_Gather");
  if (rank != root) {
    for (std::size_t off = 0; off < values.size(); off += kMaxMessage) {
      const std::size_t len = std::min(kMaxMessage, values.size() - off);
      check(MPI_Send(values.data() + off, to_int(len), type, root, 23, MPI_COMM_WORLD), "MPI_Send");
    }
    return {};
  }
  std::uint64_t total = 0;
  for (auto c : counts) total += c;
  std::vector<T> out(total);
  std::size_t at = 0;
  for (int r = 0; r < size; ++r) {
    const std::size_t cnt = counts[static_cast<std::size_t>(r)];
    if (r == root) {
      std::copy(values.begin(), values.end(), out.begin() + static_cast<std::ptrdiff_t>(at));
    } else {
      for (std::size_t off = 0; off < cnt; off += kMaxMessage) {
        const std::size_t len = std::min<std::size_t>(kMaxMessage, cnt - off);
        check(MPI_Recv(out.data() + at + off, to_int(len), type, r, 23, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      }
    }
    at += cnt;
  }
  return out;
}

}  // namespace

std::vector<std::string> Comm::gather(const std::string& bytes, int root) const {
  const std::span<const char> in(bytes.data(), bytes.size());
  std::uint64_t n = bytes.size();
  std::vector<std::uint64_t> counts(static_cast<std::size_t>(size_));
  check(MPI_Gather(&n, 1, MPI_UINT64_T, counts.data(), 1, MPI_UINT64_T, root, MPI_COMM_WORLD), "MPI_Gather");
  const std::vector<char> all = gather_impl<char>(in, root, rank_, size_, MPI_CHAR);
  if (rank_ != root) return {};
  std::vector<std::string> out;
  std::size_t at = 0;
  for (auto c : counts) {
    out.emplace_back(all.data() + at, c);
    at += c;
  }
  return out;
}

std::vector<std::complex<double>> Comm::gather(std::span<const std::complex<double>> values, int root) const {
  return gather_impl<std::complex<double>>(values, root, rank_, size_, MPI_CXX_DOUBLE_COMPLEX);
}

std::vector<std::uint64_t> Comm::gather(std::span<const std::uint64_t> values, int root) const {
  return gather_impl<std::uint64_t>(values, root, rank_, size_, MPI_UINT64_T);
}

void Comm::abort(int code) noexcept {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

}  // namespace qlasim::distributed
