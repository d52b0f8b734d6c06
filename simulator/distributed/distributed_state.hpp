#pragma once
// DistributedState: a state vector of n qubits split over 2^g MPI ranks (docs/distributed.md).
//
// The top g physical qubits are global: rank r holds the 2^(n-g) amplitudes whose global bits
// read r, as an ordinary StateVector of l = n - g qubits that the existing kernels and Plan run on.
// Logical qubits map to physical positions lazily (layout()): a gate whose non-diagonal target
// sits on a global position first swaps that position with a local one by a pairwise exchange
// (half the slice in bounded chunks, double-buffered MPI_Isend/MPI_Irecv), and the qubit stays
// local afterwards, so a run of gates on the same qubits costs one exchange. The local position
// given up is chosen by a look-ahead over the coming gates (the one needed furthest in the
// future). Diagonal gates and
// controls on global qubits need no communication (a rank knows its global bits); an uncontrolled
// SWAP only relabels, and so does an uncontrolled X on a global qubit (the ranks' global bits are
// read inverted there: rank r holds the logical block r ^ flips). A state still at |0...0> starts from the layout that keeps global the qubits
// needed local last. Results (probabilities, sampling, gathered amplitudes) are in logical order.
//
// Every member function is collective: all ranks call it with the same arguments, the same
// generator state and the same circuit.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/executor.hpp"
#include "simulator/measure.hpp"
#include "simulator/parallel.hpp"
#include "simulator/random.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim::distributed {

class Comm;

struct DistributedOptions {
  bool lookahead = true;            // choose the evicted local qubit by the coming gates (else the highest free one)
  std::size_t lookahead_ops = 4096; // how far ahead the look-ahead reads
  std::size_t chunk_amplitudes = std::size_t{1} << 18;  // per MPI message (4 MiB); an exchange buffers 2 or 4 of them
  // run_circuit_distributed takes these two from its ExecutionOptions (fusion, parallel).
  bool use_plan = true;             // run local gates through Plan (fused, cache-blocked), else gate by gate
  Parallel parallel{};              // the kernels' thread policy on each rank's slice
  // With every rank on one node, exchange through the memory the ranks share (Comm::kSharedChunk
  // at a time, at most chunk_amplitudes) instead of by messages.
  bool shared_memory = true;
};

struct ExchangeStats {
  std::uint64_t exchanges = 0;      // pairwise half-slice exchanges (a global/local qubit swap)
  std::uint64_t through_shared_memory = 0;  // of them, through the node's shared memory
  std::uint64_t bytes_sent = 0;     // by this rank
  double seconds = 0.0;             // in exchanges, this rank
};

// The number of global qubits g for `ranks` ranks and an n-qubit state whose gates have at most
// `max_targets` non-diagonal targets. Throws InvalidArgument, before anything is allocated, if
// `ranks` is not a power of two or leaves fewer than max(1, max_targets) local qubits.
int global_qubits_for(int num_qubits, int ranks, int max_targets = 1);
// The largest number of non-diagonal targets of one gate of `circuit` (what must be local at once).
int max_local_targets(const Circuit& circuit);
// The memory check of a state of n qubits over comm.size() ranks, g of them global (the
// constructor's, before anything is allocated): the ranks sharing a node (Comm::node_size()) hold
// one slice of 2^(n-g) amplitudes each, so together they must fit in that node's available memory
// (MemAvailable, or `available` bytes if given: for tests). Collective; every rank throws the same
// ResourceLimit, naming the whole state's qubits and bytes, if some node falls short. Without
// `available`, states under 64 MiB in all are not checked (as StateVector).
void check_state_memory(const Comm& comm, int num_qubits, int global_qubits,
                        std::optional<std::uint64_t> available = std::nullopt);

// Where a few logical qubits sit on one rank (DistributedState::local_part): the matrix index of
// an operator on them splits into the bits of the local ones and the bits the rank's global bits fix.
struct LocalPart {
  std::vector<int> positions;  // physical positions of the local qubits, in the order given
  std::vector<int> which;      // their places in the list (bit which[b] of the matrix index)
  std::uint64_t fixed = 0;     // the index bits of the global qubits, as this rank reads them
  // The matrix index of local index j (bit b of j is bit which[b]).
  std::uint64_t index(std::uint64_t j) const noexcept {
    std::uint64_t i = fixed;
    for (std::size_t b = 0; b < which.size(); ++b)
      if ((j >> b) & 1U) i |= std::uint64_t{1} << which[b];
    return i;
  }
};

class DistributedState {
 public:
  // |0...0> on n qubits over comm.size() ranks. Throws as global_qubits_for, and ResourceLimit if
  // the slices of the ranks on one node do not fit in its memory (check_state_memory).
  DistributedState(const Comm& comm, int num_qubits, DistributedOptions options = {}, int max_targets = 1);

  int num_qubits() const noexcept { return n_; }
  int num_global() const noexcept { return g_; }
  int num_local() const noexcept { return l_; }
  const Comm& comm() const noexcept { return *comm_; }
  const DistributedOptions& options() const noexcept { return opt_; }
  // logical qubit -> physical position (< num_local() is local).
  const std::vector<int>& layout() const noexcept { return perm_; }
  // Where `qubits` sit on this rank now.
  LocalPart local_part(const std::vector<Qubit>& qubits) const;
  // This rank's slice (pending local gates are applied first).
  const StateVector& slice();
  // The exchanges of this state and of every state copied from it (the branches of a dynamic
  // circuit): a copy shares the counts of the state it was copied from, so a branch that ends by
  // an exception or a one-shot run still counts. reset_stats() clears them for all of them.
  const ExchangeStats& stats() const noexcept { return *stats_; }
  void reset_stats() noexcept { *stats_ = {}; }
  // The counts above, still readable once this state has been moved into a run that copies it.
  std::shared_ptr<const ExchangeStats> shared_stats() const noexcept { return stats_; }

  // Sets the state to `amplitudes` (2^n entries in logical order, the same on every rank); the
  // layout becomes the identity.
  void assign(std::span<const Amp> amplitudes);
  void set_basis_state(std::uint64_t index);

  // `count` new logical qubits num_qubits()..num_qubits()+count-1 in |0>, on new local positions
  // below the global ones: every rank's slice grows by 2^count, its amplitudes keep their logical
  // indices (an OpenQASM 3 program declaring qubits as it runs).
  // Throws InvalidArgument if a slice would pass StateVector::kMaxQubits (as the constructor).
  void add_qubits(int count);
  // Multiplies the state by e^{i angle} (pending with the local gates; no communication).
  void add_global_phase(double angle);
  // One unitary gate of a circuit on at most num_qubits() qubits (no look-ahead).
  void apply(const Gate& gate);
  // The same, an exchange choosing its evicted local qubit by `ahead` (the ops that follow gate).
  void apply(const Gate& gate, std::span<const Gate> ahead);
  // For a state still at |0...0> (after set_basis_state(0)): takes the layout that keeps global the
  // qubits `ops` need local last, as run() does; otherwise nothing.
  void choose_layout(std::span<const Gate> ops);
  // Makes qubits[i] local for every bit i set in `which` (an exchange for each global one, the
  // evicted local qubits chosen by `ahead`, never one of `qubits`).
  void make_local(const std::vector<Qubit>& qubits, std::span<const Gate> ahead = {}, unsigned which = ~0U);
  // Any 2^k x 2^k matrix (not necessarily unitary: a Kraus operator) on k = 1 or 2 logical qubits,
  // qubits[0] the least significant bit of its index. A global qubit on which the matrix never
  // changes the bit (block-diagonal there) stays global: each rank applies its block; the others
  // are made local first (make_local).
  void apply_matrix(const std::vector<Qubit>& qubits, const Eigen::MatrixXcd& m, std::span<const Gate> ahead = {});
  // A whole circuit, as Executor::run: measurements write `clbits` (resized, zeroed), conditions
  // read them, `rng` (the same on every rank) drives measurement and reset; the global phase is
  // applied. The look-ahead reads the circuit's coming ops. `cancel` is checked before each op on
  // each rank: it must give the same answer on every rank at every check (a flag agreed over the
  // ranks), or a rank that stops leaves the others waiting in a collective.
  void run(const Circuit& circuit, Rng& rng, std::vector<std::uint8_t>& clbits, const CancelCheck& cancel = {});
  // A unitary circuit (throws InvalidArgument otherwise). The look-ahead reads the circuit's
  // coming ops and then `later`, the gates that come after the circuit (a dynamic circuit's
  // segment: the rest of the body, measures and conditioned gates included); they are not applied.
  void run(const Circuit& circuit, std::span<const Gate> later = {});

  // As measure.hpp, by one reduction over the ranks (outcome_probabilities(), then collapse()):
  // outcome 1 when uniform01 * (p0 + p1) < p1, the single-process draws up to rounding (p0 and
  // p1 are summed per slice, then over the ranks).
  bool measure(int qubit, Rng& rng);
  void reset(int qubit, Rng& rng);
  double norm_squared();
  double probability_one(int qubit);
  // The unnormalised {p0, p1} of `qubit` (their sum is the squared norm), by one reduction.
  std::pair<double, double> outcome_probabilities(int qubit);
  // Projects `qubit` onto `outcome` and divides by sqrt(kept) (the unnormalised probability of
  // that outcome, the same on every rank), as measure.hpp's collapse(); with `reset`, then brings
  // the qubit to |0> (collapse_to_zero(): a local X, or a relabel if the qubit is global). Local
  // to each rank: no communication.
  void collapse(int qubit, bool outcome, double kept, bool reset = false);
  // <Z_q> = 1 - 2 P(q = 1) for a normalised state.
  double expectation_z(int qubit);

  // The logical block this rank's slice holds: its rank with the global bits an X relabelled
  // inverted. After canonicalize() the slice holds logical indices [b 2^l, (b+1) 2^l), b = block().
  std::uint64_t block() const noexcept;
  // Brings the layout of positions back to the identity (the relabelled blocks stay: see block()).
  void canonicalize();
  // The whole state in logical order at `root` (empty on the other ranks).
  std::vector<Amp> gather(int root = 0);
  // The basis states with probability above `threshold`, merged at `root` as measure.hpp's
  // select_states(state, threshold, top) gives them for the whole state: all in index order
  // (top == 0) or the `top` most probable. Every rank gets `above`, how many states are above the
  // threshold. Nothing larger than `top` entries per rank is gathered (all above it if top == 0).
  std::vector<BasisEntry> select_states(double threshold, std::size_t top, std::uint64_t& above, int root = 0);
  // `shots` basis indices (logical) drawn as measure.hpp's sample() draws them: the same indices
  // for the same generator state whatever the rank count, up to draws within rounding of a
  // boundary between two indices. At `root`, in draw order; empty elsewhere.
  std::vector<std::uint64_t> sample(std::uint64_t shots, Rng& rng, int root = 0);
  // One index drawn as sample(1, rng), given to every rank.
  std::uint64_t sample_one(Rng& rng);

 private:
  struct Literal {
    int pos;
    bool value;
  };
  // The gates the look-ahead reads: the rest of the current circuit, then the gates after it.
  struct Ahead {
    Ahead(std::span<const Gate> rest = {}, std::span<const Gate> after = {}) : now(rest), later(after) {}
    std::span<const Gate> now, later;
    std::size_t size() const noexcept { return now.size() + later.size(); }
    const Gate& operator[](std::size_t j) const { return j < now.size() ? now[j] : later[j - now.size()]; }
  };
  void run_ops(const Circuit& circuit, std::span<const Gate> later, Rng& rng, std::vector<std::uint8_t>& clbits,
               const CancelCheck& cancel);
  bool measure_or_reset(int qubit, Rng& rng, bool reset);
  void apply_at(const Gate& gate, const Ahead& ahead);
  std::pair<std::size_t, std::size_t> run_reflection(std::span<const Gate> ops, std::size_t i,
                                                     std::span<const Gate> later);
  void place_initial(const Ahead& ops);
  void apply_diagonal(const Gate& gate);
  void push_phase(std::vector<Literal> locals, double angle);
  void ensure_local(const std::vector<Qubit>& targets, const Ahead& ahead, unsigned which = ~0U);
  int choose_victim(const std::vector<int>& keep, const Ahead& ahead) const;
  bool global_bit(int pos) const noexcept;
  void flush();
  void exchange(int local_pos, int global_pos);
  void check_qubit(int q, const char* what) const;

  const Comm* comm_;
  DistributedOptions opt_;
  int n_, g_, l_;
  std::vector<int> perm_, inv_;  // logical -> physical, physical -> logical
  std::uint64_t flips_ = 0;      // bit G - l set: global position G reads inverted (an X relabelled it)
  StateVector slice_;
  Circuit pending_;              // local gates on physical positions, not yet applied
  // Shared by the state and its copies: exchanges run one at a time on a rank (every call is
  // collective), so one pair of exchange buffers (two chunks each) serves them all, and the
  // counts are those of the whole run.
  struct Buffers {
    std::vector<Amp> send, recv;
  };
  std::shared_ptr<Buffers> buf_ = std::make_shared<Buffers>();
  std::shared_ptr<ExchangeStats> stats_ = std::make_shared<ExchangeStats>();
  bool fresh_ = true;            // still |0...0> (any layout is then free to choose)
};

}  // namespace qlasim::distributed
