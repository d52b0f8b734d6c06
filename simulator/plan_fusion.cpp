#include "simulator/plan_internal.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "circuit/error.hpp"
#include "simulator/kernels.hpp"

// Step 5 of simulator/plan.hpp: the cost model, dense blocks and diagonal (phase) runs.
namespace qlasim::plan_detail {

namespace {

// ---- dense fusion and diagonal runs (inside a stage, or on a whole untiled state) ----
//
// Cost model, per amplitude of the array an op runs on, in units of one AVX-512 FMA per vector of
// four amplitudes: a pass over the array (load and store, from L2 inside a tile) costs kPass; a
// one-qubit matrix in a sequence 1.25 (complex) or 0.5 (real) more, sharing its pass with the
// sequence's other gates; a diagonal factor 0.5; an op with c controls touches 2^-c of the array.
// Those figures are instruction counts of the kernels; dense blocks, lone one-qubit matrices and
// phase runs cost what their kernels were measured to take (kDenseCost, kDiagRunCost, op_cost).
constexpr double kPass = 1.0;
constexpr double kSequencePass = kPass / 3.0;
constexpr double kDiagRunCost = 1.6;  // a phase run after a one-qubit matrix, measured as kDenseCost
constexpr std::size_t kDiagWindow = 256;

// Matrix structure the vector kernels exploit (bit 0: real; bit 1: entry (r, c) real for even
// popcount(r ^ c) and imaginary for odd, as rx and its products with +-1 diagonals and swaps).
// Both are kept by products, so a block's dense matrix has the structure its ops share, and its
// kernel does one FMA per entry instead of two.
constexpr int kReal = 1, kParity = 2;
int structure_of(const Amp* m, std::size_t dim) noexcept {
  bool real = true, parity = true;
  for (std::size_t r = 0; r < dim; ++r)
    for (std::size_t c = 0; c < dim; ++c) {
      const Amp e = m[r * dim + c];
      if (e.imag() != 0.0) real = false;
      if ((std::popcount(r ^ c) & 1) ? e.real() != 0.0 : e.imag() != 0.0) parity = false;
    }
  return (real ? kReal : 0) | (parity ? kParity : 0);
}

int op_structure(const Op& op) {
  switch (op.kind) {
    case Kind::Matrix1: return structure_of(op.m, 2);
    case Kind::Diagonal1: return op.m[0].imag() == 0.0 && op.m[1].imag() == 0.0 ? kReal | kParity : 0;
    case Kind::X: return kReal;
    case Kind::Phase: return op.m[0].imag() == 0.0 ? kReal | kParity : 0;
    case Kind::Swap: return kReal | kParity;
    case Kind::Dense: return structure_of(op.matrix.data(), std::size_t{1} << op.targets.size());
    default: return 0;
  }
}

// Measured (bench_simulator's "in-cache" rows, each kernel on a 2^15-amplitude array in L2, one
// thread: `QLASIM_BENCH_THREADS=1 QLASIM_BENCH_QUBITS=24 tools/bench/run --benchmark_filter=in-cache`,
// scaled so that an rx inside a sequence costs the model's 0.83): [rx-like or real][k], targets from
// qubit 2 up; with a target on qubit 0 or 1 the register kernel also shuffles lanes, 1.4 to 2 times
// that.
constexpr double kDenseCost[2][6] = {{0.0, 1.56, 3.26, 5.5, 12.2, 31.5}, {0.0, 1.18, 2.25, 3.25, 6.0, 15.0}};
constexpr double kLaneDenseFactor = 1.5;
double dense_cost(int k, int structure = 0, bool lanes = false) {
  const double c = k <= 5 ? kDenseCost[structure ? 1 : 0][k] : std::ldexp(kDenseCost[structure ? 1 : 0][5], k - 5);
  return lanes ? c * kLaneDenseFactor : c;
}

double op_cost(const Op& op) {
  // Conditions on qubits 0 and 1 are lane masks: the op still visits every vector.
  const double frac = std::ldexp(1.0, -std::popcount(op.cmask & ~std::uint64_t{3}));
  const bool plain = op.cmask == 0 && op.gmask == 0;
  switch (op.kind) {
    case Kind::Matrix1:
      return frac * (plain ? kSequencePass + (structure_of(op.m, 2) ? 0.5 : 1.25) : dense_cost(1, structure_of(op.m, 2)));
    case Kind::Diagonal1: return frac * ((plain ? kSequencePass : kPass) + 0.5);
    case Kind::X: return frac * (plain ? kSequencePass + 0.5 : kPass);
    case Kind::Phase: {
      // Runs of 2^p amplitudes (p the lowest condition bit >= 2): short runs cost a loop step each.
      const std::uint64_t high = op.cmask & ~std::uint64_t{3};
      const double runs = high ? 1.0 + 4.0 * std::ldexp(1.0, 2 - std::countr_zero(high)) : 1.0;
      return frac * (kPass + 0.5) * runs;
    }
    case Kind::Swap: return frac * 0.5 * kPass;
    case Kind::Dense: {
      std::uint64_t q = 0;
      for (int t : op.targets) q |= bit(t);
      return frac * dense_cost(static_cast<int>(op.targets.size()), op_structure(op), (q & 3) != 0);
    }
    case Kind::Sequence: return kPass;
    case Kind::DiagRun: {
      // Measured as kDenseCost: with a one-qubit matrix first 1.45-1.65; alone 2.2 (a product
      // per vector), on the blocks of 256 amplitudes that meet the conditions all its terms share.
      if (!op.targets.empty() || op.terms.empty()) return kDiagRunCost;
      std::uint64_t common = ~std::uint64_t{0};
      for (std::size_t t = 0; t < op.terms.size(); t += 4)
        common &= op.terms[t] & ~(op.terms[t + 1] ^ op.terms[1]);
      return 2.2 * std::ldexp(1.0, -std::popcount(common & ~std::uint64_t{255}));
    }
    case Kind::Reflect: return 3 * kPass;
    case Kind::Permute: return 2 * kPass;
  }
  return kPass;
}

struct Block {
  std::uint64_t qubits = 0;
  std::vector<std::size_t> ops;
  std::size_t pos = 0;  // index of its last op: blocks run in this order
  bool open = false;
  bool dead = false;
  bool diagonal = true;
  int structure = kReal | kParity;  // what all its ops share (op_structure)
  double cost = 0.0;  // of its ops one by one
};

// Greedy blocks of at most kmax qubits (qsim's fuser in spirit): an op joins the union of the
// open blocks on its qubits when the union has at most kmax qubits; otherwise those blocks close
// and the op starts a new block. A block is open while it is the last block on each of its qubits,
// so moving it to the position of its newest op is always valid.
std::vector<Block> grow_blocks(const std::vector<Op>& ops, int n, int kmax) {
  std::vector<Block> blocks;
  blocks.reserve(ops.size());
  std::vector<int> last(static_cast<std::size_t>(std::max(n, 1)), -1);
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const Op& op = ops[i];
    const std::uint64_t q = qubit_mask(op);
    const bool fusable = op.gmask == 0 && q != 0 && std::popcount(q) <= kmax && op.kind != Kind::DiagRun &&
                         op.kind != Kind::Sequence;
    if (fusable) {
      std::uint64_t u = q;
      int cands[8];
      int nc = 0;
      bool ok = true;
      for (std::uint64_t m = q; m; m &= m - 1) {
        const int b = last[static_cast<std::size_t>(std::countr_zero(m))];
        if (b < 0 || !blocks[static_cast<std::size_t>(b)].open) continue;
        if (std::find(cands, cands + nc, b) != cands + nc) continue;
        if (nc == 8) {
          ok = false;
          break;
        }
        cands[nc++] = b;
        u |= blocks[static_cast<std::size_t>(b)].qubits;
      }
      if (ok && nc > 0 && std::popcount(u) <= kmax) {
        Block& into = blocks[static_cast<std::size_t>(cands[0])];
        for (int c = 1; c < nc; ++c) {
          Block& from = blocks[static_cast<std::size_t>(cands[c])];
          into.ops.insert(into.ops.end(), from.ops.begin(), from.ops.end());
          into.cost += from.cost;
          into.diagonal = into.diagonal && from.diagonal;
          into.structure &= from.structure;
          from.dead = true;
          from.ops.clear();
        }
        into.ops.push_back(i);
        into.qubits = u;
        into.pos = i;
        into.cost += op_cost(op);
        into.diagonal = into.diagonal && is_diagonal(op);
        into.structure &= op_structure(op);
        for (std::uint64_t m = u; m; m &= m - 1) last[static_cast<std::size_t>(std::countr_zero(m))] = cands[0];
        continue;
      }
    }
    for (std::uint64_t m = q; m; m &= m - 1) {
      const int b = last[static_cast<std::size_t>(std::countr_zero(m))];
      if (b >= 0) blocks[static_cast<std::size_t>(b)].open = false;
    }
    Block nb;
    nb.qubits = q;
    nb.ops = {i};
    nb.pos = i;
    nb.open = fusable;
    nb.diagonal = is_diagonal(op);
    nb.structure = op_structure(op);
    nb.cost = op_cost(op);
    blocks.push_back(std::move(nb));
    const int id = static_cast<int>(blocks.size()) - 1;
    for (std::uint64_t m = q; m; m &= m - 1) last[static_cast<std::size_t>(std::countr_zero(m))] = id;
  }
  return blocks;
}

double block_dense_cost(const Block& b) { return dense_cost(std::popcount(b.qubits), b.structure, (b.qubits & 3) != 0); }

// Whether a block runs as one dense matrix.
bool densify(const Block& b) { return !b.dead && b.ops.size() > 1 && !b.diagonal && block_dense_cost(b) < b.cost; }

double blocks_cost(const std::vector<Block>& blocks) {
  double c = 0.0;
  for (const Block& b : blocks)
    if (!b.dead) c += densify(b) ? block_dense_cost(b) : b.cost;
  return c;
}

// The block's unitary as a Dense op on its sorted qubits: the ops applied to every column of the
// identity (a 2k-qubit array whose high k bits are the column).
Op dense_of(const Block& b, const std::vector<Op>& ops, int n) {
  std::vector<int> Q;
  for (std::uint64_t m = b.qubits; m; m &= m - 1) Q.push_back(std::countr_zero(m));
  const int k = static_cast<int>(Q.size());
  const std::size_t dim = std::size_t{1} << k;
  std::vector<int> loc(static_cast<std::size_t>(n), -1), gmap(static_cast<std::size_t>(n), 0);
  for (int j = 0; j < k; ++j) loc[static_cast<std::size_t>(Q[static_cast<std::size_t>(j)])] = j;
  std::vector<Amp> cols(dim * dim, Amp(0.0, 0.0));
  for (std::size_t c = 0; c < dim; ++c) cols[c * dim + c] = 1.0;
  Parallel scalar = Parallel::serial();
  scalar.simd = false;
  std::vector<Op> local;
  std::vector<std::size_t> order = b.ops;
  std::sort(order.begin(), order.end());
  for (std::size_t i : order) {
    local.clear();
    localize(ops[i], Q, loc, gmap, local);
    for (const Op& l : local) apply_op(l, cols.data(), 2 * k, 0, scalar);
  }
  Op d;
  d.kind = Kind::Dense;
  d.targets = Q;
  d.matrix.resize(dim * dim);
  for (std::size_t r = 0; r < dim; ++r)
    for (std::size_t c = 0; c < dim; ++c) d.matrix[r * dim + c] = cols[c * dim + r];
  return d;
}

// Dense fusion of an op list on n positions: k = kmax if fixed, else the cheapest of 2..5.
std::vector<Op> fuse_dense(const std::vector<Op>& ops, int n, int kmax) {
  if (ops.size() < 2 || kmax == 1) return ops;
  std::vector<Block> blocks;
  if (kmax > 0) {
    blocks = grow_blocks(ops, n, std::min(kmax, n));
  } else {
    double best = 0.0;
    for (int k = 2; k <= std::min(kernels::kMaxRegisterDense, n); ++k) {
      std::vector<Block> bk = grow_blocks(ops, n, k);
      const double c = blocks_cost(bk);
      if (blocks.empty() || c < best - 1e-9) best = c, blocks = std::move(bk);
    }
    if (blocks.empty()) return ops;
  }
  std::vector<const Block*> live;
  for (const Block& b : blocks)
    if (!b.dead) live.push_back(&b);
  std::sort(live.begin(), live.end(), [](const Block* x, const Block* y) { return x->pos < y->pos; });
  std::vector<Op> out;
  out.reserve(ops.size());
  for (const Block* b : live) {
    if (densify(*b)) {
      out.push_back(dense_of(*b, ops, n));
      continue;
    }
    std::vector<std::size_t> order = b->ops;
    std::sort(order.begin(), order.end());
    for (std::size_t i : order) out.push_back(ops[i]);
  }
  return out;
}

void add_terms(const Op& op, Op& run) {
  auto term = [&](std::uint64_t mask, std::uint64_t values, Amp f) {
    if (f == Amp(1.0, 0.0)) return;
    run.terms.insert(run.terms.end(), {mask, values, op.gmask, op.gvals});
    run.matrix.push_back(f);
  };
  if (op.kind == Kind::Phase) {
    term(op.cmask, op.cvals, op.m[0]);
  } else {
    term(op.cmask | bit(op.t0), op.cvals, op.m[0]);
    term(op.cmask | bit(op.t0), op.cvals | bit(op.t0), op.m[1]);
  }
}

// The index mask of each phase term of a diagonal op (a Diagonal1's two share one).
template <class F>
void for_each_term_mask(const Op& op, F&& f) {
  if (op.kind == Kind::DiagRun)
    for (std::size_t t = 0; t < op.terms.size(); t += 4) f(op.terms[t]);
  else if (op.kind == Kind::Phase)
    f(op.cmask);
  else
    f(op.cmask | bit(op.t0));
}

// A phase run's table forms are at most 2^kMaxKeyBits: the kernel caches kPhaseTables tables per
// pass.
constexpr int kMaxKeyBits = 2;
static_assert((1 << kMaxKeyBits) == kernels::kPhaseTables, "a run's table forms fit the kernel's cache");

// Diagonal ops gathered into one DiagRun: from each diagonal op, later diagonal ops join it when
// they commute with every non-diagonal op between (no shared qubit), within kDiagWindow ops. The
// run takes the place of the first; it is kept when its pass costs less than its ops one by one.
std::vector<Op> gather_diagonal_runs(const std::vector<Op>& ops, int n) {
  const std::uint64_t all = n >= 64 ? ~std::uint64_t{0} : bit(n) - 1;
  std::vector<bool> used(ops.size(), false);
  std::vector<Op> out;
  out.reserve(ops.size());
  for (std::size_t i = 0; i < ops.size(); ++i) {
    if (used[i]) continue;
    if (!is_diagonal(ops[i])) {
      out.push_back(ops[i]);
      continue;
    }
    // An uncontrolled one-qubit matrix right before the run is applied in the run's pass: its own
    // pass is saved too.
    const bool fold = !out.empty() && out.back().kind == Kind::Matrix1 && out.back().cmask == 0 && out.back().gmask == 0;
    // The members' patterns (kernels.hpp: terms on low and high bits, other than those whose only
    // low bit is the folded target) and the high bits they depend on: a run whose tables take
    // more than 2^kMaxKeyBits forms (at most 2^patterns, at most 2^bits) would rebuild one per
    // block, so a member that would make it so is left for a later run.
    const std::uint64_t lomask = bit(std::min(n, kernels::kPhaseBlockBits)) - 1;
    const std::uint64_t tbit = fold && out.back().t0 < std::min(n, kernels::kPhaseBlockBits) ? bit(out.back().t0) : 0;
    auto patterns_of = [&](const Op& d, std::uint64_t& bits) {
      int count = 0;
      for_each_term_mask(d, [&](std::uint64_t m) {
        const std::uint64_t lo = m & lomask, hi = m & ~lomask;
        if (lo != 0 && lo != tbit && hi != 0) bits |= hi, ++count;
      });
      return count;
    };
    std::uint64_t keys = 0;
    int patterns = patterns_of(ops[i], keys);
    std::vector<std::size_t> members{i};
    double cost = op_cost(ops[i]);
    std::uint64_t blocked = 0;
    const std::size_t last = std::min(ops.size(), i + kDiagWindow);
    for (std::size_t j = i + 1; j < last; ++j) {
      if (used[j]) continue;
      const std::uint64_t q = qubit_mask(ops[j]);
      if (is_diagonal(ops[j])) {
        std::uint64_t k = keys;
        const int p = patterns + patterns_of(ops[j], k);
        if ((q & blocked) == 0 && std::min(p, std::popcount(k)) <= kMaxKeyBits) {
          members.push_back(j);
          cost += op_cost(ops[j]);
          keys = k;
          patterns = p;
        }
      } else {
        blocked |= q;
        if ((blocked & all) == all) break;
      }
    }
    // Blocks of the state failing a condition every member shares are skipped by the run.
    std::uint64_t common = ~std::uint64_t{0}, vals = 0;
    bool first_member = true;
    for (std::size_t j : members) {
      const Op& d = ops[j];
      const std::uint64_t m = d.cmask, v = d.cvals;  // a Diagonal1's target takes both values
      if (first_member) common = m, vals = v, first_member = false;
      else common &= m & ~(v ^ vals);
    }
    const double run_cost = kDiagRunCost * std::ldexp(1.0, -std::popcount(common & ~std::uint64_t{255}));
    const double saved = fold ? dense_cost(1, structure_of(out.back().m, 2)) : 0.0;
    if (members.size() + (fold ? 1 : 0) < 2 || cost + saved <= run_cost) {
      out.push_back(ops[i]);
      continue;
    }
    Op run;
    run.kind = Kind::DiagRun;
    for (std::size_t j : members) {
      add_terms(ops[j], run);
      used[j] = true;
    }
    if (fold) {
      run.targets = {out.back().t0};
      std::copy(out.back().m, out.back().m + 4, run.m);
      out.pop_back();
    }
    out.push_back(std::move(run));
  }
  return out;
}

// Every diagonal op moved as late as it may go: past each later non-diagonal op on other qubits,
// up to the first one sharing a qubit (diagonal ops commute with each other and with those). The
// diagonal ops between two non-diagonal ones then stand together, so one run takes them: a layer
// of H followed by a ladder of cp (an H layer before a QFT, where each H would otherwise be folded
// into a run of its one cp, a tile pass per H) becomes one-qubit gates in a row (sequences) and
// one run. At most kSinkWindow ops wait at a time (the oldest is placed when one more comes).
constexpr std::size_t kSinkWindow = 256;
std::vector<Op> sink_diagonals(std::vector<Op> ops) {
  std::vector<Op> out;
  out.reserve(ops.size());
  std::vector<Op> waiting;
  for (Op& op : ops) {
    if (is_diagonal(op)) {
      if (waiting.size() == kSinkWindow) {
        out.push_back(std::move(waiting.front()));
        waiting.erase(waiting.begin());
      }
      waiting.push_back(std::move(op));
      continue;
    }
    const std::uint64_t q = qubit_mask(op);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < waiting.size(); ++i) {
      if (qubit_mask(waiting[i]) & q) {
        out.push_back(std::move(waiting[i]));
      } else {
        if (kept != i) waiting[kept] = std::move(waiting[i]);
        ++kept;
      }
    }
    waiting.resize(kept);
    out.push_back(std::move(op));
  }
  for (Op& w : waiting) out.push_back(std::move(w));
  return out;
}

double total_cost(const std::vector<Op>& ops) {
  double c = 0.0;
  for (const Op& op : ops) c += op_cost(op);
  return c;
}

}  // namespace

// Fusion (dense blocks, then diagonal runs) of every run of plain ops in `steps`, recursively.
void fuse_steps(std::vector<Step>& steps, int n, const PlanOptions& o) {
  std::vector<Step> out;
  out.reserve(steps.size());
  std::size_t i = 0;
  while (i < steps.size()) {
    if (!steps[i].qubits.empty()) {
      fuse_steps(steps[i].inner, static_cast<int>(steps[i].qubits.size()), o);
      out.push_back(std::move(steps[i++]));
      continue;
    }
    std::vector<Op> ops;
    while (i < steps.size() && steps[i].qubits.empty()) ops.push_back(std::move(steps[i++].op));
    std::vector<Op> fused = fuse_dense(ops, n, o.max_fused_qubits);
    if (o.diagonal_runs) {
      // The dense blocks were chosen one by one against their gates' own costs, but a diagonal gate
      // left out of a block may join a phase run and cost far less: the whole run of ops is also
      // planned without dense blocks (cost-model k only), and the cheaper of the two is kept.
      fused = gather_diagonal_runs(sink_diagonals(std::move(fused)), n);
      if (o.max_fused_qubits == 0) {
        std::vector<Op> plain = gather_diagonal_runs(sink_diagonals(std::move(ops)), n);
        if (total_cost(plain) < total_cost(fused)) fused = std::move(plain);
      }
    }
    for (Op& op : fused) out.push_back(Step{std::move(op), {}, {}, 0, {}, {}, {}, {}});
  }
  steps = std::move(out);
}


}  // namespace qlasim::plan_detail
