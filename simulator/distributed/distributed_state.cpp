#include "simulator/distributed/distributed_state.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

#include "circuit/error.hpp"
#include "simulator/classical.hpp"
#include "simulator/distributed/comm.hpp"
#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"
#include "simulator/plan.hpp"
#include "simulator/product_state.hpp"

namespace qlasim::distributed {
namespace {

using Clock = std::chrono::steady_clock;

bool is_power_of_two(int x) { return x > 0 && (x & (x - 1)) == 0; }

// Does `gate` need its targets local (a non-diagonal action on them)?
bool needs_local_targets(const Gate& g) {
  if (!g.is_unitary() || g.kind == GateKind::Barrier || g.kind == GateKind::I) return false;
  if (kind_is_diagonal(g.kind)) return false;
  if (g.kind == GateKind::Swap && g.controls.empty()) return false;  // a relabelling
  if (g.kind == GateKind::X && g.controls.empty()) return false;     // a relabelling where it is global
  return true;
}

// The uncontrolled X gates of a unitary circuit carried forward, as Plan's fuse_one_qubit_runs does
// on its ops, so that Grover's X conjugations cost nothing on the split state either: an X passes
// every gate that has its qubit as a control (the control's value flips: C_v(U) X_c = X_c C_!v(U)),
// cancels with the next X on its qubit, and is placed just before the first gate that has its
// qubit as a target (or at the end). The oracle X_m MCZ X_m becomes one MCZ on other values, and
// the diffusion's X layers fold into its MCZ, where run_reflection then finds the reflection.
Circuit carry_x_gates(const Circuit& c) {
  Circuit out(c.num_qubits(), c.num_clbits());
  out.reserve(c.size());
  std::vector<bool> flip(static_cast<std::size_t>(c.num_qubits()), false);
  const auto place = [&](Qubit q) {
    if (!flip[static_cast<std::size_t>(q)]) return;
    out.append(gates::x(q));
    flip[static_cast<std::size_t>(q)] = false;
  };
  for (const Gate& g : c.ops()) {
    if (g.kind == GateKind::X && g.controls.empty() && !g.condition) {
      flip[static_cast<std::size_t>(g.targets[0])] = !flip[static_cast<std::size_t>(g.targets[0])];
      continue;
    }
    for (Qubit t : g.targets) place(t);
    Gate moved = g;
    for (Control& k : moved.controls) k.value = k.value != flip[static_cast<std::size_t>(k.qubit)];
    out.append(std::move(moved));
  }
  for (Qubit q = 0; q < c.num_qubits(); ++q) place(q);
  out.add_global_phase(c.global_phase());
  return out;
}

std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
  return b != 0 && a > std::numeric_limits<std::uint64_t>::max() / b ? std::numeric_limits<std::uint64_t>::max() : a * b;
}

// What the ranks of one node need together (`per_rank` bytes each, plus `extra` once), against the
// memory available there. Collective: every rank gets the same answer, the values of the node (or
// nodes) that fall short.
struct NodeMemory {
  bool short_of = false;
  std::uint64_t ranks = 1, need = 0, available = 0;
};

NodeMemory node_memory(const Comm& comm, std::uint64_t per_rank, std::uint64_t extra,
                       std::optional<std::uint64_t> available) {
  NodeMemory m;
  const auto ranks = static_cast<std::uint64_t>(comm.node_size());
  const std::uint64_t avail = available ? *available : StateVector::bytes_available();
  const std::uint64_t need = saturating_mul(per_rank, ranks) + extra;
  const bool bad = avail != 0 && need > avail;
  if (comm.allreduce_max(bad ? 1 : 0) == 0) return m;
  m.short_of = true;
  m.ranks = comm.allreduce_max(bad ? ranks : 0);
  m.need = comm.allreduce_max(bad ? need : 0);
  m.available = comm.allreduce_min(bad ? avail : std::numeric_limits<std::uint64_t>::max());
  return m;
}

constexpr std::uint64_t kCheckFrom = std::uint64_t{1} << 26;  // as StateVector: smaller states are not checked

std::uint64_t insert_zero(std::uint64_t i, int pos) {
  const std::uint64_t low = (std::uint64_t{1} << pos) - 1;
  return (i & low) | ((i & ~low) << 1);
}

}  // namespace

int max_local_targets(const Circuit& c) {
  int k = 1;
  for (const Gate& g : c.ops())
    if (needs_local_targets(g)) k = std::max(k, static_cast<int>(g.targets.size()));
  return k;
}

int global_qubits_for(int n, int ranks, int max_targets) {
  if (!is_power_of_two(ranks))
    throw InvalidArgument("distributed: " + std::to_string(ranks) +
                          " ranks; the state vector splits over a power of two of ranks (1, 2, 4, 8, ...)");
  const int g = std::countr_zero(static_cast<unsigned>(ranks));
  if (g == 0) return 0;  // one rank: the whole state is local, as in one process
  const int need = std::max(1, max_targets);
  if (n - g < need) {
    // One rank always works (it holds the whole state).
    const int most = n - need >= 0 ? (1 << (n - need)) : 1;
    const auto counted = [](int k, const char* noun) {
      return std::to_string(k) + " " + noun + (k == 1 ? "" : "s");
    };
    throw InvalidArgument("distributed: " + std::to_string(ranks) + " ranks for " + counted(n, "qubit") + " leave " +
                          counted(std::max(0, n - g), "local qubit") + " per rank; " +
                          (need > 1 ? "a gate of the circuit needs " : "each rank needs at least ") +
                          std::to_string(need) + " local, so at most " + counted(most, "rank") +
                          (most == 1 ? " is allowed" : " are allowed"));
  }
  return g;
}

void check_state_memory(const Comm& comm, int n, int g, std::optional<std::uint64_t> available) {
  const int l = n - g;
  if (l < 0 || l > StateVector::kMaxQubits) return;  // refused by StateVector itself
  const std::uint64_t slice = StateVector::bytes_needed(l);
  const std::uint64_t ranks = std::uint64_t{1} << g;
  const std::uint64_t whole = saturating_mul(slice, ranks);
  if (!available && whole < kCheckFrom) return;  // the same decision on every rank
  const NodeMemory m = node_memory(comm, slice, 0, available);
  if (!m.short_of) return;
  throw ResourceLimit("distributed: " + std::to_string(n) + " qubits need " + StateVector::bytes_text(whole) + " over " +
                      std::to_string(ranks) + " ranks, " + StateVector::bytes_text(slice) + " per rank; the " +
                      std::to_string(m.ranks) + (m.ranks == 1 ? " rank" : " ranks") + " on one node need " +
                      StateVector::bytes_text(m.need) + ", only " + StateVector::bytes_text(m.available) + " available there");
}

namespace {
int checked_local(const Comm& comm, int n, int g) {
  check_state_memory(comm, n, g);
  return n - g;
}
}  // namespace

DistributedState::DistributedState(const Comm& comm, int n, DistributedOptions options, int max_targets)
    : comm_(&comm),
      opt_(options),
      n_(n),
      g_(global_qubits_for(n, comm.size(), max_targets)),
      l_(checked_local(comm, n, g_)),
      slice_(l_, opt_.parallel),
      pending_(l_) {
  if (!std::has_single_bit(opt_.chunk_amplitudes) || opt_.chunk_amplitudes > Comm::kMaxMessage)
    throw InvalidArgument("distributed: chunk_amplitudes is " + std::to_string(opt_.chunk_amplitudes) +
                          ", allowed a power of two up to 2^26 (one MPI message)");
  perm_.resize(static_cast<std::size_t>(n));
  std::iota(perm_.begin(), perm_.end(), 0);
  inv_ = perm_;
  if (comm.rank() != 0) slice_[0] = 0.0;
}

std::uint64_t DistributedState::block() const noexcept { return static_cast<std::uint64_t>(comm_->rank()) ^ flips_; }

bool DistributedState::global_bit(int pos) const noexcept { return ((block() >> (pos - l_)) & 1) != 0; }

void DistributedState::check_qubit(int q, const char* what) const {
  if (q < 0 || q >= n_)
    throw InvalidArgument(std::string(what) + ": qubit " + std::to_string(q) + " is out of range, allowed 0.." +
                          std::to_string(n_ - 1));
}

const StateVector& DistributedState::slice() {
  flush();
  return slice_;
}

void DistributedState::flush() {
  if (pending_.empty() && pending_.global_phase() == 0.0) return;
  if (opt_.use_plan) {
    Plan(pending_, l_).run(slice_, opt_.parallel);
  } else {
    Executor(opt_.parallel).run(pending_, slice_);
  }
  pending_.clear();
}

void DistributedState::assign(std::span<const Amp> amps) {
  if (amps.size() != (std::uint64_t{1} << n_))
    throw InvalidArgument("distributed assign: " + std::to_string(amps.size()) + " amplitudes for " +
                          std::to_string(n_) + " qubits, expected 2^" + std::to_string(n_));
  pending_.clear();
  std::iota(perm_.begin(), perm_.end(), 0);
  inv_ = perm_;
  flips_ = 0;
  const std::uint64_t base = static_cast<std::uint64_t>(comm_->rank()) << l_;
  slice_.assign(amps.subspan(base, slice_.size()));
  fresh_ = false;
}

void DistributedState::set_basis_state(std::uint64_t index) {
  if (n_ < 64 && index >> n_)
    throw InvalidArgument("distributed set_basis_state: index " + std::to_string(index) + " has more than " +
                          std::to_string(n_) + " bits");
  pending_.clear();
  std::iota(perm_.begin(), perm_.end(), 0);
  inv_ = perm_;
  flips_ = 0;
  std::fill(slice_.data(), slice_.data() + slice_.size(), Amp(0.0));
  if ((index >> l_) == static_cast<std::uint64_t>(comm_->rank())) slice_[index & (slice_.size() - 1)] = 1.0;
  fresh_ = index == 0;
}

void DistributedState::add_qubits(int count) {
  if (count < 0 || l_ + count > StateVector::kMaxQubits)
    throw InvalidArgument("distributed add_qubits: " + std::to_string(count) + " qubits more than " +
                          std::to_string(n_) + " (" + std::to_string(l_) + " local per rank), allowed up to " +
                          std::to_string(StateVector::kMaxQubits) + " local per rank");
  if (count == 0) return;
  check_state_memory(*comm_, n_ + count, g_);
  flush();
  StateVector bigger(l_ + count, opt_.parallel);  // the new local bits read 0: indices kept
  std::copy_n(slice_.data(), slice_.size(), bigger.data());
  slice_ = std::move(bigger);
  for (int& pos : perm_)
    if (pos >= l_) pos += count;
  for (int k = 0; k < count; ++k) perm_.push_back(l_ + k);
  n_ += count;
  l_ += count;
  inv_.assign(static_cast<std::size_t>(n_), 0);
  for (int q = 0; q < n_; ++q) inv_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(q)])] = q;
  pending_ = Circuit(l_);
}

void DistributedState::add_global_phase(double angle) { pending_.add_global_phase(angle); }

// ---- the exchanges ----------------------------------------------------------------------------

// Swaps local position p with global position G. Rank r (bit b at G) keeps its amplitudes whose bit
// p reads b and exchanges those whose bit p reads !b with partner r ^ (1 << (G - l)): the partner's
// have bit p == b there, and both sides store what they receive at the positions they sent from.
void DistributedState::exchange(int p, int G) {
  flush();
  const auto t0 = Clock::now();
  const int partner = comm_->rank() ^ (1 << (G - l_));
  const bool b = global_bit(G);
  const std::uint64_t half = slice_.size() / 2;
  // Through the node's shared memory in chunks that stay in cache, else by messages.
  const bool shared = opt_.shared_memory && comm_->shares_memory();
  const std::uint64_t chunk =
      std::min<std::uint64_t>({half, opt_.chunk_amplitudes, shared ? Comm::kSharedChunk : Comm::kMaxMessage});
  const std::uint64_t run = std::uint64_t{1} << p;  // contiguous amplitudes with bit p fixed
  const std::uint64_t flip = b ? 0 : run;           // the half that leaves: bit p == !b
  const std::uint64_t chunks = half / chunk;
  Amp* a = slice_.data();
  // The slice positions of amplitude i of the leaving half (in order: runs of `run` amplitudes).
  const auto at = [=](std::uint64_t i) { return a + (insert_zero(i, p) | flip); };
  if (!shared && buf_->recv.size() < 2 * chunk) buf_->recv.resize(2 * chunk);
  if (run >= chunk) {
    // Every chunk is contiguous in the slice: sent from there, received into a buffer, copied back.
    comm_->exchange_chunks(
        chunks, chunk, partner, buf_->recv, {}, [&](std::uint64_t k, Amp*) -> const Amp* { return at(k * chunk); },
        [&](std::uint64_t k, const Amp* in) {
          std::memcpy(static_cast<void*>(at(k * chunk)), in, chunk * sizeof(Amp));
        },
        shared);
  } else {
    // Runs shorter than a chunk: packed into a send buffer, unpacked from the receive buffer.
    if (!shared && buf_->send.size() < 2 * chunk) buf_->send.resize(2 * chunk);
    comm_->exchange_chunks(
        chunks, chunk, partner, buf_->recv, buf_->send,
        [&](std::uint64_t k, Amp* out) -> const Amp* {
          for (std::uint64_t i = 0; i < chunk; i += run)
            std::memcpy(static_cast<void*>(out + i), at(k * chunk + i), run * sizeof(Amp));
          return out;
        },
        [&](std::uint64_t k, const Amp* in) {
          for (std::uint64_t i = 0; i < chunk; i += run)
            std::memcpy(static_cast<void*>(at(k * chunk + i)), in + i, run * sizeof(Amp));
        },
        shared);
  }
  const int qa = inv_[static_cast<std::size_t>(p)], qb = inv_[static_cast<std::size_t>(G)];
  perm_[static_cast<std::size_t>(qa)] = G;
  perm_[static_cast<std::size_t>(qb)] = p;
  inv_[static_cast<std::size_t>(p)] = qb;
  inv_[static_cast<std::size_t>(G)] = qa;
  ++stats_->exchanges;
  if (shared) ++stats_->through_shared_memory;
  stats_->bytes_sent += half * sizeof(Amp);
  stats_->seconds += std::chrono::duration<double>(Clock::now() - t0).count();
}

// The local position to give up, not one of `keep`: the one whose logical qubit is next needed
// local furthest ahead (never needed: at once), ties to the highest position (longest runs to
// exchange). Without look-ahead, the highest position not kept.
int DistributedState::choose_victim(const std::vector<int>& keep, const Ahead& ahead) const {
  std::vector<std::size_t> next(static_cast<std::size_t>(l_), std::numeric_limits<std::size_t>::max());
  if (opt_.lookahead) {
    std::vector<bool> seen(static_cast<std::size_t>(l_), false);
    int unseen = l_;
    const std::size_t horizon = std::min(ahead.size(), opt_.lookahead_ops);
    for (std::size_t j = 0; j < horizon && unseen > 0; ++j) {
      const Gate& g = ahead[j];
      if (!needs_local_targets(g)) continue;
      for (Qubit q : g.targets) {
        const int pos = perm_[static_cast<std::size_t>(q)];
        if (pos < l_ && !seen[static_cast<std::size_t>(pos)]) {
          seen[static_cast<std::size_t>(pos)] = true;
          next[static_cast<std::size_t>(pos)] = j;
          --unseen;
        }
      }
    }
  }
  int best = -1;
  for (int p = l_ - 1; p >= 0; --p) {
    if (std::find(keep.begin(), keep.end(), p) != keep.end()) continue;
    if (best < 0 || next[static_cast<std::size_t>(p)] > next[static_cast<std::size_t>(best)]) best = p;
  }
  return best;
}

void DistributedState::ensure_local(const std::vector<Qubit>& targets, const Ahead& ahead, unsigned which) {
  if (static_cast<int>(targets.size()) > l_)
    throw InvalidArgument("distributed: a gate on " + std::to_string(targets.size()) + " targets needs them local; " +
                          std::to_string(comm_->size()) + " ranks leave " + std::to_string(l_) +
                          " local qubits; run with at most 2^" + std::to_string(n_ - static_cast<int>(targets.size())) +
                          " ranks");
  std::vector<int> keep;
  for (Qubit q : targets) keep.push_back(perm_[static_cast<std::size_t>(q)]);
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const int G = perm_[static_cast<std::size_t>(targets[i])];
    if (G < l_ || ((which >> i) & 1U) == 0) continue;
    const int p = choose_victim(keep, ahead);
    exchange(p, G);
    keep[i] = p;
  }
}

// ---- gates -------------------------------------------------------------------------------------

// Multiplies by e^{i angle} the amplitudes whose local bits match `locals` (on physical positions).
void DistributedState::push_phase(std::vector<Literal> locals, double angle) {
  if (locals.empty()) {
    pending_.add_global_phase(angle);
    return;
  }
  auto one = std::find_if(locals.begin(), locals.end(), [](const Literal& x) { return x.value; });
  bool sandwich = false;
  if (one == locals.end()) {  // only |0> conditions: flip one to |1>, phase it, flip it back
    sandwich = true;
    one = locals.begin();
  }
  const int target = one->pos;
  Gate p = gates::p(angle, target);
  for (const Literal& x : locals)
    if (x.pos != target) p.controls.push_back({x.pos, x.value});
  if (sandwich) pending_.append(gates::x(target));
  pending_.append(std::move(p));
  if (sandwich) pending_.append(gates::x(target));
}

void DistributedState::apply_diagonal(const Gate& g) {
  const int tq = g.targets[0];
  const int tpos = perm_[static_cast<std::size_t>(tq)];
  std::vector<Literal> locals;
  for (const Control& c : g.controls) {
    const int pos = perm_[static_cast<std::size_t>(c.qubit)];
    if (pos >= l_) {
      if (global_bit(pos) != c.value) return;  // the control fails on this whole rank
    } else {
      locals.push_back({pos, c.value});
    }
  }
  if (g.kind == GateKind::I) return;
  const Eigen::Matrix2cd m = one_qubit_matrix(g.kind, g.params);
  if (tpos < l_) {
    Gate local = g;
    local.condition.reset();
    local.targets = {tpos};
    local.controls.clear();
    for (const Literal& x : locals) local.controls.push_back({x.pos, x.value});
    pending_.append(std::move(local));
    return;
  }
  // Target global: this rank sees one diagonal entry, a phase on the amplitudes its local controls select.
  const Amp d = global_bit(tpos) ? m(1, 1) : m(0, 0);
  if (d == Amp(1.0)) return;
  push_phase(std::move(locals), std::arg(d));
}

void DistributedState::apply_at(const Gate& g, const Ahead& ahead) {
  fresh_ = false;
  switch (g.kind) {
    case GateKind::Barrier:
    case GateKind::I:
      return;
    case GateKind::Measure:
    case GateKind::Reset:
      throw InvalidArgument("apply: '" + g.name() + "' needs a random generator; run the circuit instead");
    default:
      break;
  }
  for (Qubit q : g.qubits()) check_qubit(q, "apply");
  if (g.kind == GateKind::Swap && g.controls.empty()) {  // relabel: no data moves
    const int a = g.targets[0], b = g.targets[1];
    std::swap(perm_[static_cast<std::size_t>(a)], perm_[static_cast<std::size_t>(b)]);
    inv_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(a)])] = a;
    inv_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(b)])] = b;
    return;
  }
  if (kind_is_diagonal(g.kind)) {
    apply_diagonal(g);
    return;
  }
  if (g.kind == GateKind::X && g.controls.empty()) {
    const int pos = perm_[static_cast<std::size_t>(g.targets[0])];
    if (pos >= l_) {  // relabel: the ranks read this global bit inverted from now on; no data moves
      flips_ ^= std::uint64_t{1} << (pos - l_);
      return;
    }
  }
  // Every rank makes the same exchanges (the layout stays the same everywhere); then controls on
  // global positions decide for the whole rank.
  ensure_local(g.targets, ahead);
  Gate local = g;
  local.condition.reset();
  for (Qubit& t : local.targets) t = perm_[static_cast<std::size_t>(t)];
  local.controls.clear();
  for (const Control& c : g.controls) {
    const int pos = perm_[static_cast<std::size_t>(c.qubit)];
    if (pos >= l_) {
      if (global_bit(pos) != c.value) return;
    } else {
      local.controls.push_back({pos, c.value});
    }
  }
  pending_.append(std::move(local));
}

void DistributedState::apply(const Gate& g) { apply_at(g, {}); }

void DistributedState::apply(const Gate& g, std::span<const Gate> ahead) { apply_at(g, ahead); }

void DistributedState::choose_layout(std::span<const Gate> ops) {
  if (fresh_ && g_ > 0 && opt_.lookahead) place_initial(ops);
}

LocalPart DistributedState::local_part(const std::vector<Qubit>& qubits) const {
  LocalPart part;
  for (std::size_t t = 0; t < qubits.size(); ++t) {
    const int pos = perm_[static_cast<std::size_t>(qubits[t])];
    if (pos < l_) {
      part.positions.push_back(pos);
      part.which.push_back(static_cast<int>(t));
    } else if (global_bit(pos)) {
      part.fixed |= std::uint64_t{1} << t;
    }
  }
  return part;
}

void DistributedState::make_local(const std::vector<Qubit>& qubits, std::span<const Gate> ahead, unsigned which) {
  for (Qubit q : qubits) check_qubit(q, "make_local");
  fresh_ = false;
  ensure_local(qubits, ahead, which);
}

void DistributedState::apply_matrix(const std::vector<Qubit>& qubits, const Eigen::MatrixXcd& m,
                                    std::span<const Gate> ahead) {
  const int k = static_cast<int>(qubits.size());
  if (k < 1 || k > 2 || m.rows() != (1 << k) || m.cols() != (1 << k))
    throw InvalidArgument("apply_matrix: a " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()) +
                          " matrix on " + std::to_string(k) + " qubits, allowed 2x2 on 1 or 4x4 on 2");
  // Global qubits whose bit the matrix changes (an entry between indices that differ there) move local.
  unsigned changes = 0;
  for (Eigen::Index j = 0; j < m.rows(); ++j)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      if (m(j, c) != Amp(0.0)) changes |= static_cast<unsigned>(j ^ c);
  make_local(qubits, ahead, changes);
  flush();
  // This rank's block: the matrix indices whose global bits read this rank's, on the local targets.
  const LocalPart part = local_part(qubits);
  const std::vector<int>& local_pos = part.positions;
  const Eigen::Index d = Eigen::Index{1} << local_pos.size();
  Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> block(d, d);
  for (Eigen::Index j = 0; j < d; ++j)
    for (Eigen::Index c = 0; c < d; ++c)
      block(j, c) = m(static_cast<Eigen::Index>(part.index(static_cast<std::uint64_t>(j))),
                      static_cast<Eigen::Index>(part.index(static_cast<std::uint64_t>(c))));
  Amp* a = slice_.data();
  if (local_pos.empty()) {
    const Amp factor = block(0, 0);
    for_each_index(slice_.size(), opt_.parallel.for_work(Work::Elementwise, l_), [=](std::uint64_t i) { a[i] *= factor; });
  } else if (local_pos.size() == 1) {
    kernels::apply_1q(a, l_, local_pos[0], block.data(), {}, opt_.parallel);
  } else {
    kernels::apply_dense(a, l_, local_pos, block.data(), {}, opt_.parallel);
  }
}

// |0...0> is the same state under any layout: put on the global positions the qubits that are
// needed local last (or never), so the first exchanges can evict qubits already done with.
void DistributedState::place_initial(const Ahead& ops) {
  const auto never = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> first(static_cast<std::size_t>(n_), never);
  const std::size_t horizon = std::min(ops.size(), opt_.lookahead_ops);
  for (std::size_t j = 0; j < horizon; ++j) {
    // The layout is free now whatever comes later: the gates past a measure, a reset or inside a
    // condition count too (the look-ahead of an exchange reads them alike), measures and resets
    // themselves need nothing local.
    const Gate& g = ops[j];
    if (!needs_local_targets(g)) continue;
    for (Qubit q : g.targets) first[static_cast<std::size_t>(q)] = std::min(first[static_cast<std::size_t>(q)], j);
  }
  std::vector<int> order(static_cast<std::size_t>(n_));
  std::iota(order.begin(), order.end(), 0);
  // The g qubits needed last go global (ties: the highest ones); every other qubit stays local in
  // its logical order, and the global ones keep theirs too, so the slice's Plan sees the circuit's
  // own structure (a layout sorted by need reversed the QFT's qubits, and Plan's tiles for the
  // reversed ladders took 1.4 times as long).
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return first[static_cast<std::size_t>(a)] < first[static_cast<std::size_t>(b)];
  });
  std::vector<bool> global(static_cast<std::size_t>(n_), false);
  for (int k = l_; k < n_; ++k) global[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])] = true;
  int pos = 0;
  for (bool pass_global : {false, true})
    for (int q = 0; q < n_; ++q)
      if (global[static_cast<std::size_t>(q)] == pass_global) {
        perm_[static_cast<std::size_t>(q)] = pos;
        inv_[static_cast<std::size_t>(pos)] = q;
        ++pos;
      }
  fresh_ = false;
}

// Grover's diffusion and its oracle without an exchange, as Plan runs them in one process
// (simulator/plan.hpp, PlanOptions::reflections): from ops[i], one-qubit gates A on at least half
// the qubits, a phase e^{i phi} on one basis state |b> of all n qubits, then the run of one-qubit
// gates B after it, cut where B A is the identity on the most qubits (at least half; the longest
// such cut). B P A = C R, R = I + (e^{i phi} - 1)|u><u|, u = A^dagger |b> a product state: the
// overlap <u|psi> of each slice (a global qubit's factor is the one of the rank's bit), one
// reduction, one local update; then C = B A as gates. A u that is a basis state is left to the
// plain path (one amplitude). With one rank the slice's Plan does it (and folds the X's first). Returns {the index after the gates it ran, or i when ops[i] starts
// no such run; the index before which no run can start}.
std::pair<std::size_t, std::size_t> DistributedState::run_reflection(std::span<const Gate> ops, std::size_t i,
                                                                     std::span<const Gate> later) {
  // Without global qubits the slice's Plan finds the same reflections, after folding the X's.
  if (!opt_.use_plan || g_ == 0 || n_ < kMinReflectQubits) return {i, ops.size()};
  const auto one_qubit = [](const Gate& g) {
    return g.controls.empty() && !g.condition && g.targets.size() == 1 && g.is_unitary() &&
           (g.kind != GateKind::Unitary || (g.matrix && g.matrix->rows() == 2));
  };
  std::size_t p = i;
  while (p < ops.size() && one_qubit(ops[p])) ++p;
  if (p == ops.size()) return {i, p};
  const Gate& ph = ops[p];
  if (p == i || ph.condition || ph.targets.size() != 1 || static_cast<int>(ph.controls.size()) != n_ - 1 ||
      !kind_is_diagonal(ph.kind) || ph.kind == GateKind::RZ || ph.kind == GateKind::I)
    return {i, p + 1};
  const Amp phase = one_qubit_matrix(ph.kind, ph.params)(1, 1);
  std::uint64_t b = std::uint64_t{1} << ph.targets[0], seen = b;
  for (const Control& c : ph.controls) {
    seen |= std::uint64_t{1} << c.qubit;
    if (c.value) b |= std::uint64_t{1} << c.qubit;
  }
  if (seen != (std::uint64_t{1} << n_) - 1) return {i, p + 1};
  const auto matrix = [](const Gate& g) -> Eigen::Matrix2cd {
    return g.kind == GateKind::Unitary ? Eigen::Matrix2cd(*g.matrix) : one_qubit_matrix(g.kind, g.params);
  };
  const auto n = static_cast<std::size_t>(n_);
  std::vector<Eigen::Matrix2cd> A(n, Eigen::Matrix2cd::Identity()), B = A, C(n);
  std::vector<bool> hasA(n, false), hasB(n, false);
  for (std::size_t k = i; k < p; ++k) {
    const auto q = static_cast<std::size_t>(ops[k].targets[0]);
    A[q] = matrix(ops[k]) * A[q];
    hasA[q] = true;
  }
  const auto count = [](const std::vector<bool>& v) { return static_cast<int>(std::count(v.begin(), v.end(), true)); };
  if (2 * count(hasA) < n_) return {i, i + 1};
  const auto is_identity = [](const Eigen::Matrix2cd& m) {
    return (m - Eigen::Matrix2cd::Identity()).cwiseAbs().maxCoeff() < 1e-13;
  };
  // A leftover X costs what the X's before the phase would: they all go in one pass, or are
  // relabels on global qubits. So the cut counts only other leftovers, and the window starts
  // where the phase's X conjugation starts (Grover's oracle X's then cancel with it, for free).
  const Eigen::Matrix2cd pauli_x = one_qubit_matrix(GateKind::X, {});
  const auto costs_pass = [&](const Eigen::Matrix2cd& m) {
    return !is_identity(m) && (m - pauli_x).cwiseAbs().maxCoeff() >= 1e-13;
  };
  // B grows gate by gate; leftover(B A) is updated on the one qubit each gate changes.
  int leftover = 0;
  std::vector<bool> off(n);
  for (std::size_t q = 0; q < n; ++q) leftover += (off[q] = costs_pass(A[q])) ? 1 : 0;
  std::size_t end = 0;
  int best = n_ + 1;
  for (std::size_t k = p + 1; k < ops.size() && one_qubit(ops[k]); ++k) {
    const auto q = static_cast<std::size_t>(ops[k].targets[0]);
    B[q] = matrix(ops[k]) * B[q];
    hasB[q] = true;
    const bool now = costs_pass(B[q] * A[q]);
    leftover += (now ? 1 : 0) - (off[q] ? 1 : 0);
    off[q] = now;
    if (2 * count(hasB) >= n_ && 2 * leftover <= n_ && leftover <= best) best = leftover, end = k + 1;
  }
  if (end == 0) return {i, i + 1};
  // B and C for the cut at `end`.
  std::fill(B.begin(), B.end(), Eigen::Matrix2cd::Identity());
  for (std::size_t k = p + 1; k < end; ++k) {
    const auto q = static_cast<std::size_t>(ops[k].targets[0]);
    B[q] = matrix(ops[k]) * B[q];
  }
  std::vector<Amp> local(2 * static_cast<std::size_t>(l_));
  Amp global(1.0, 0.0);  // u's factor of this rank's global bits
  bool basis = true;     // u a basis state: one amplitude, the plain path's
  for (int q = 0; q < n_; ++q) {
    const auto bq = static_cast<Eigen::Index>((b >> q) & 1U);
    const Eigen::Matrix2cd& a = A[static_cast<std::size_t>(q)];
    const Amp u0 = std::conj(a(bq, 0)), u1 = std::conj(a(bq, 1));
    basis = basis && (std::abs(u0) < 1e-15 || std::abs(u1) < 1e-15);
    const int pos = perm_[static_cast<std::size_t>(q)];
    if (pos < l_) {
      local[2 * static_cast<std::size_t>(pos)] = u0;
      local[2 * static_cast<std::size_t>(pos) + 1] = u1;
    } else {
      global *= global_bit(pos) ? u1 : u0;
    }
  }
  if (basis) return {i, i + 1};

  flush();
  fresh_ = false;
  const ProductState u(l_, local);
  const Amp mine = std::conj(global) * u.overlap(slice_.data(), opt_.parallel);
  double v[2] = {mine.real(), mine.imag()};
  comm_->allreduce_sum(v);
  const Amp c = (phase - 1.0) * Amp(v[0], v[1]) * global;
  if (c != Amp(0.0, 0.0)) u.add_to(slice_.data(), c, opt_.parallel);
  for (int q = 0; q < n_; ++q) {
    const Eigen::Matrix2cd m = B[static_cast<std::size_t>(q)] * A[static_cast<std::size_t>(q)];
    if (is_identity(m)) continue;
    // An X as an X: a relabel where the qubit is global.
    apply_at(costs_pass(m) ? gates::unitary(m, {q}) : gates::x(q), Ahead(ops.subspan(end), later));
  }
  return {end, end};
}

void DistributedState::run(const Circuit& c, Rng& rng, std::vector<std::uint8_t>& clbits, const CancelCheck& cancel) {
  run_ops(c, {}, rng, clbits, cancel);
}

void DistributedState::run_ops(const Circuit& c, std::span<const Gate> later, Rng& rng,
                               std::vector<std::uint8_t>& clbits, const CancelCheck& cancel) {
  if (c.num_qubits() > n_)
    throw InvalidArgument("run: circuit has " + std::to_string(c.num_qubits()) + " qubits, the state only " +
                          std::to_string(n_));
  clbits.assign(static_cast<std::size_t>(c.num_clbits()), 0);
  const std::span<const Gate> ops(c.ops());
  if (fresh_ && g_ > 0 && opt_.lookahead) place_initial({ops, later});
  std::size_t no_window_before = 0;  // run_reflection's hint
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const Gate& g = ops[i];
    if (cancel && cancel()) throw Cancelled("run: cancelled");
    if (!condition_holds(g, clbits)) continue;
    if (g.kind == GateKind::Measure) {
      for (std::size_t k = 0; k < g.targets.size(); ++k)
        clbits[static_cast<std::size_t>(g.clbits[k])] = measure(g.targets[k], rng) ? 1 : 0;
    } else if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) reset(q, rng);
    } else {
      if (i >= no_window_before) {
        const auto [next, hint] = run_reflection(ops, i, later);
        no_window_before = hint;
        if (next > i) {
          i = next - 1;
          continue;
        }
      }
      apply_at(g, {ops.subspan(i + 1), later});
    }
  }
  if (c.global_phase() != 0.0) pending_.add_global_phase(c.global_phase());
  flush();
}

void DistributedState::run(const Circuit& c, std::span<const Gate> later) {
  if (!c.is_unitary())
    throw InvalidArgument("run: the circuit measures, resets or is conditioned; pass a generator and classical bits");
  Rng unused(0);
  std::vector<std::uint8_t> bits;
  // With global qubits, X conjugations folded first (one rank: the slice's Plan folds them).
  if (g_ > 0 && opt_.use_plan) {
    run_ops(carry_x_gates(c), later, unused, bits, {});
  } else {
    run_ops(c, later, unused, bits, {});
  }
}

// ---- reading -----------------------------------------------------------------------------------

double DistributedState::norm_squared() {
  flush();
  double v[1] = {qlasim::norm_squared(slice_, opt_.parallel)};
  comm_->allreduce_sum(v);
  return v[0];
}

double DistributedState::probability_one(int q) {
  check_qubit(q, "probability_one");
  flush();
  const int pos = perm_[static_cast<std::size_t>(q)];
  double v[1] = {pos < l_ ? qlasim::probability_one(slice_, pos, opt_.parallel)
                          : (global_bit(pos) ? qlasim::norm_squared(slice_, opt_.parallel) : 0.0)};
  comm_->allreduce_sum(v);
  return v[0];
}

double DistributedState::expectation_z(int q) { return 1.0 - 2.0 * probability_one(q); }

std::pair<double, double> DistributedState::outcome_probabilities(int q) {
  check_qubit(q, "outcome_probabilities");
  flush();
  const int pos = perm_[static_cast<std::size_t>(q)];
  double v[2] = {0.0, 0.0};
  if (pos < l_) {
    const auto [p0, p1] = qlasim::outcome_probabilities(slice_, pos, opt_.parallel);
    v[0] = p0;
    v[1] = p1;
  } else {
    v[global_bit(pos) ? 1 : 0] = qlasim::norm_squared(slice_, opt_.parallel);
  }
  comm_->allreduce_sum(v);
  return {v[0], v[1]};
}

void DistributedState::collapse(int q, bool one, double kept, bool reset) {
  check_qubit(q, "collapse");
  fresh_ = false;
  flush();
  const int pos = perm_[static_cast<std::size_t>(q)];
  if (pos < l_) {
    if (reset) {
      qlasim::collapse_to_zero(slice_, pos, one, kept, opt_.parallel);
    } else {
      qlasim::collapse(slice_, pos, one, kept, opt_.parallel);
    }
    return;
  }
  // A global qubit: the ranks on the kept side scale their slices, the others zero theirs; a reset
  // that read 1 then relabels the qubit (every rank reads its bit inverted from now on).
  const Amp factor = kept > 0.0 && global_bit(pos) == one ? Amp(1.0 / std::sqrt(kept)) : Amp(0.0);
  Amp* a = slice_.data();
  for_each_index(slice_.size(), opt_.parallel.for_work(Work::Elementwise, l_), [=](std::uint64_t i) { a[i] *= factor; });
  if (reset && one) flips_ ^= std::uint64_t{1} << (pos - l_);
}

// One reduction for p0 and p1, the draw, then the collapse; a reset brings the qubit to |0> after
// it, as measure.hpp's reset().
bool DistributedState::measure_or_reset(int q, Rng& rng, bool reset) {
  check_qubit(q, reset ? "reset" : "measure");
  const auto [p0, p1] = outcome_probabilities(q);
  const bool one = uniform01(rng) * (p0 + p1) < p1;
  collapse(q, one, one ? p1 : p0, reset);
  return one;
}

bool DistributedState::measure(int q, Rng& rng) { return measure_or_reset(q, rng, false); }

void DistributedState::reset(int q, Rng& rng) { measure_or_reset(q, rng, true); }

void DistributedState::canonicalize() {
  // Global positions first: logical qubit G belongs at position G.
  for (int G = l_; G < n_; ++G) {
    const int at = perm_[static_cast<std::size_t>(G)];
    if (at == G) continue;
    if (at < l_) {
      exchange(at, G);
    } else {  // on another global position: through a local one
      const int v = l_ - 1;
      exchange(v, at);
      exchange(v, G);
    }
  }
  // Then the local positions, by local swaps.
  for (int p = 0; p < l_; ++p) {
    const int at = perm_[static_cast<std::size_t>(p)];
    if (at == p) continue;
    pending_.append(gates::swap(p, at));
    const int other = inv_[static_cast<std::size_t>(p)];
    perm_[static_cast<std::size_t>(p)] = p;
    perm_[static_cast<std::size_t>(other)] = at;
    inv_[static_cast<std::size_t>(p)] = p;
    inv_[static_cast<std::size_t>(at)] = other;
  }
  flush();
}

std::vector<Amp> DistributedState::gather(int root) {
  canonicalize();
  std::vector<Amp> all = comm_->gather(std::span<const Amp>(slice_.data(), slice_.size()), root);
  if (flips_ == 0 || all.empty()) return all;
  // Rank r sent the logical block r ^ flips_: put the blocks in logical order.
  std::vector<Amp> out(all.size());
  const std::uint64_t size = slice_.size();
  for (std::uint64_t r = 0; r < static_cast<std::uint64_t>(comm_->size()); ++r)
    std::copy_n(all.begin() + static_cast<std::ptrdiff_t>(r * size), size,
                out.begin() + static_cast<std::ptrdiff_t>((r ^ flips_) * size));
  return out;
}

std::vector<BasisEntry> DistributedState::select_states(double threshold, std::size_t top, std::uint64_t& above,
                                                        int root) {
  canonicalize();
  const std::vector<BasisEntry> mine = qlasim::select_states(std::span<const Amp>(slice_.data(), slice_.size()),
                                                             threshold, top, above, block() << l_);
  above = comm_->allreduce_sum(above);
  std::vector<std::uint64_t> index(mine.size());
  std::vector<Amp> amp(mine.size());
  for (std::size_t i = 0; i < mine.size(); ++i) {
    index[i] = mine[i].index;
    amp[i] = mine[i].amplitude;
  }
  const std::vector<std::uint64_t> all_index = comm_->gather(std::span<const std::uint64_t>(index), root);
  const std::vector<Amp> all_amp = comm_->gather(std::span<const Amp>(amp), root);
  if (comm_->rank() != root) return {};
  std::vector<BasisEntry> out(all_index.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {all_index[i], all_amp[i], std::norm(all_amp[i])};
  if (top == 0) {
    std::sort(out.begin(), out.end(), [](const BasisEntry& a, const BasisEntry& b) { return a.index < b.index; });
  } else {
    std::sort(out.begin(), out.end(), more_probable);
    if (out.size() > top) out.resize(top);
  }
  return out;
}

std::vector<std::uint64_t> DistributedState::sample(std::uint64_t shots, Rng& rng, int root) {
  if (shots > kMaxShots)
    throw ResourceLimit("sample: " + std::to_string(shots) + " shots requested, allowed at most " +
                        std::to_string(kMaxShots));
  // Every rank holds the uniforms and their order (16 bytes per shot) and its own (draw, index)
  // pairs (up to 16); the root gathers all pairs (16) and the draws (8). Refused alike on every
  // rank before anything is allocated (shots is the same on every rank).
  if (shots * 56 >= kCheckFrom) {
    const NodeMemory m = node_memory(*comm_, shots * 32, shots * 24, std::nullopt);
    if (m.short_of)
      throw ResourceLimit("sample: " + std::to_string(shots) + " shots need " + StateVector::bytes_text(m.need) + " on the " +
                          std::to_string(m.ranks) + (m.ranks == 1 ? " rank" : " ranks") + " of one node, only " +
                          StateVector::bytes_text(m.available) + " available there");
  }
  canonicalize();
  const Amp* a = slice_.data();
  const std::uint64_t size = slice_.size();
  double mine = 0.0;
  for (std::uint64_t i = 0; i < size; ++i) mine += std::norm(a[i]);
  const std::vector<double> sums = comm_->allgather(mine);  // by rank; rank k holds the block k ^ flips_
  const auto r = static_cast<std::size_t>(comm_->rank());
  const std::uint64_t me = block();
  double total = 0.0, lo = 0.0;
  std::uint64_t last = std::numeric_limits<std::uint64_t>::max();
  for (std::uint64_t k = 0; k < sums.size(); ++k) {  // blocks in logical order
    const double s = sums[k ^ flips_];
    if (k == me) lo = total;
    total += s;
    if (s > 0.0) last = k;
  }
  if (!std::isfinite(total))
    throw InvalidArgument(std::string("sample: the state is not finite (the sum of |a_i|^2 is ") +
                          (std::isnan(total) ? "nan" : "inf") +
                          "); sampling needs finite amplitudes of non-zero norm");
  if (!(total > 0.0)) throw InvalidArgument("sample: the state has zero norm");
  // The draws of measure.hpp's sample(): the same generator calls on every rank.
  std::vector<double> u(shots);
  for (auto& x : u) x = uniform01(rng) * total;
  std::vector<std::uint64_t> order(shots);
  std::iota(order.begin(), order.end(), std::uint64_t{0});
  std::sort(order.begin(), order.end(), [&](std::uint64_t x, std::uint64_t y) { return u[x] < u[y]; });
  // This rank owns the draws in [lo, lo + sums[r]) (the last non-empty rank everything above).
  const double hi = me == last ? std::numeric_limits<double>::infinity() : lo + sums[r];
  std::vector<std::uint64_t> mine_pairs;  // (draw, logical index)
  if (sums[r] > 0.0) {
    const std::uint64_t base = me << l_;
    auto first = std::lower_bound(order.begin(), order.end(), lo, [&](std::uint64_t k, double v) { return u[k] < v; });
    double cumulative = lo;
    std::uint64_t index = 0, last_nonzero = 0;
    for (auto it = first; it != order.end() && u[*it] < hi; ++it) {
      const double target = u[*it];
      while (index < size) {
        const double p = std::norm(a[index]);
        if (p > 0.0) last_nonzero = index;
        if (cumulative + p > target) break;
        cumulative += p;
        ++index;
      }
      mine_pairs.push_back(*it);
      mine_pairs.push_back(base + (index < size ? index : last_nonzero));
    }
  }
  const std::vector<std::uint64_t> all = comm_->gather(std::span<const std::uint64_t>(mine_pairs), root);
  if (comm_->rank() != root) return {};
  std::vector<std::uint64_t> out(shots);
  for (std::size_t i = 0; i + 1 < all.size(); i += 2) out[all[i]] = all[i + 1];
  return out;
}

std::uint64_t DistributedState::sample_one(Rng& rng) {
  const std::vector<std::uint64_t> at_root = sample(1, rng, 0);
  std::string bytes(sizeof(std::uint64_t), '\0');
  if (comm_->rank() == 0) std::memcpy(bytes.data(), at_root.data(), sizeof(std::uint64_t));
  comm_->bcast(bytes, 0);
  std::uint64_t index = 0;
  std::memcpy(&index, bytes.data(), sizeof index);
  return index;
}

}  // namespace qlasim::distributed
