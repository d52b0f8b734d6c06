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

// Steps 3 and 4 of simulator/plan.hpp: cache-blocked stages, swaps relabelled inside gathered
// tiles, register sequences.
namespace qlasim::plan_detail {

namespace {

// ---- grouping into cache-blocked stages ----

// Which ops, in order, can run in a stage whose qubit set S starts as given and grows by the
// targets of each op that can move to the front (commuting with every op it passes) while S has
// at most b qubits.
std::vector<std::size_t> grow(const std::vector<Op>& ops, const std::vector<bool>& done, std::size_t first,
                              std::uint64_t& S, int b, std::uint64_t all) {
  std::vector<std::size_t> take;
  std::uint64_t blocked_nd = 0, blocked_d = 0;
  const std::size_t last = std::min(ops.size(), first + kWindow);
  for (std::size_t i = first; i < last; ++i) {
    if (done[i]) continue;
    const Op& op = ops[i];
    const std::uint64_t q = qubit_mask(op);
    const bool diag = is_diagonal(op);
    const bool conflict = diag ? (q & blocked_nd) != 0 : (q & (blocked_nd | blocked_d)) != 0;
    if (!conflict) {
      const std::uint64_t grown = S | target_mask(op);
      if (std::popcount(grown) <= b) {
        S = grown;
        take.push_back(i);
        continue;
      }
    }
    (diag ? blocked_d : blocked_nd) |= q;
    if (blocked_nd == all) break;
  }
  return take;
}

}  // namespace

// The op moved into a stage on positions `S` (sorted): positions renumbered, conditions on
// positions outside S turned into conditions on global bits. May produce two ops (a diagonal whose
// target is outside S becomes one phase per value of that bit) or none.
void localize(const Op& op, const std::vector<int>& S, const std::vector<int>& loc, const std::vector<int>& gmap,
              std::vector<Op>& out) {
  Op r = op;
  r.cmask = r.cvals = 0;
  for (std::uint64_t m = op.cmask; m; m &= m - 1) {
    const int p = std::countr_zero(m);
    const bool v = (op.cvals >> p) & 1U;
    const int j = loc[static_cast<std::size_t>(p)];
    if (j >= 0) {
      r.cmask |= bit(j);
      if (v) r.cvals |= bit(j);
    } else {
      const int g = gmap[static_cast<std::size_t>(p)];
      r.gmask |= bit(g);
      if (v) r.gvals |= bit(g);
    }
  }
  (void)S;
  switch (op.kind) {
    case Kind::Phase:
      out.push_back(std::move(r));
      return;
    case Kind::Diagonal1: {
      const int j = loc[static_cast<std::size_t>(op.t0)];
      if (j >= 0) {
        r.t0 = j;
        out.push_back(std::move(r));
        return;
      }
      const int g = gmap[static_cast<std::size_t>(op.t0)];
      for (int v = 0; v < 2; ++v) {
        if (op.m[v] == 1.0) continue;
        Op ph = r;
        ph.kind = Kind::Phase;
        ph.gmask |= bit(g);
        if (v) ph.gvals |= bit(g);
        ph.m[0] = op.m[v];
        out.push_back(std::move(ph));
      }
      return;
    }
    case Kind::Swap:
      r.t0 = loc[static_cast<std::size_t>(op.t0)];
      r.t1 = loc[static_cast<std::size_t>(op.t1)];
      out.push_back(std::move(r));
      return;
    case Kind::Dense:
      for (auto& t : r.targets) t = loc[static_cast<std::size_t>(t)];
      out.push_back(std::move(r));
      return;
    default:
      r.t0 = loc[static_cast<std::size_t>(op.t0)];
      out.push_back(std::move(r));
      return;
  }
}

namespace {

// The parent offset of each run of a tile on positions S whose runs are 2^low amplitudes.
std::vector<std::uint64_t> run_offsets_of(const std::vector<int>& S, int low) {
  const std::size_t runs = std::size_t{1} << (S.size() - static_cast<std::size_t>(low));
  std::vector<std::uint64_t> offsets(runs);
  for (std::size_t r = 0; r < runs; ++r) {
    std::uint64_t off = 0;
    for (std::size_t j = static_cast<std::size_t>(low); j < S.size(); ++j)
      if ((r >> (j - static_cast<std::size_t>(low))) & 1U) off |= bit(S[j]);
    offsets[r] = off;
  }
  return offsets;
}

Step make_stage(const std::vector<int>& S, int n, const std::vector<int>& gmap) {
  Step st;
  st.qubits = S;
  while (st.low < static_cast<int>(S.size()) && S[static_cast<std::size_t>(st.low)] == st.low) ++st.low;
  st.run_offsets = run_offsets_of(S, st.low);
  for (int p = 0; p < n; ++p)
    if (!std::binary_search(S.begin(), S.end(), p)) {
      st.outer_bits.push_back(bit(p));
      st.outer_global.push_back(bit(gmap[static_cast<std::size_t>(p)]));
    }
  return st;
}

}  // namespace

std::vector<Step> schedule(const std::vector<Op>& ops, int n, const std::vector<int>& levels, std::size_t level,
                           const std::vector<int>& gmap) {
  std::vector<Step> steps;
  while (level < levels.size() && n <= levels[level]) ++level;
  if (level >= levels.size()) {
    for (const Op& op : ops) steps.push_back(Step{op, {}, {}, 0, {}, {}, {}, {}});
    return steps;
  }
  const int b = levels[level];
  const std::uint64_t all = n >= 64 ? ~std::uint64_t{0} : bit(n) - 1;
  const std::uint64_t low_reserve = bit(std::min(kMinLowQubits, b)) - 1;
  std::vector<bool> done(ops.size(), false);
  std::size_t first = 0;
  while (true) {
    while (first < ops.size() && done[first]) ++first;
    if (first >= ops.size()) break;
    // The stage's qubit set grows greedily from the targets of the next operations that can move
    // to the front (commuting with every operation they pass), until it holds b qubits.
    std::uint64_t S_mask = low_reserve;
    std::vector<std::size_t> best = grow(ops, done, first, S_mask, b, all);
    if (best.size() < 2) {
      steps.push_back(Step{ops[first], {}, {}, 0, {}, {}, {}, {}});
      done[first] = true;
      continue;
    }
    for (int q = 0; q < n && std::popcount(S_mask) < b; ++q) S_mask |= bit(q);
    std::vector<int> S;
    for (std::uint64_t m = S_mask; m; m &= m - 1) S.push_back(std::countr_zero(m));
    std::vector<int> loc(static_cast<std::size_t>(n), -1), inner_gmap(S.size());
    for (std::size_t j = 0; j < S.size(); ++j) {
      loc[static_cast<std::size_t>(S[j])] = static_cast<int>(j);
      inner_gmap[j] = gmap[static_cast<std::size_t>(S[j])];
    }
    std::vector<Op> inner_ops;
    for (std::size_t i : best) {
      localize(ops[i], S, loc, gmap, inner_ops);
      done[i] = true;
    }
    Step st = make_stage(S, n, gmap);
    st.inner = schedule(inner_ops, static_cast<int>(S.size()), levels, level + 1, inner_gmap);
    steps.push_back(std::move(st));
  }
  return steps;
}

namespace {

// An op as a gate of a sequence: a one-qubit matrix m on q with at most one control (cmask, cvals
// as ControlSet's; a two-qubit phase, cz or cp, is a diagonal on its higher qubit controlled by the
// lower one), or a SWAP (cvals = kernels::kSequenceSwap, the other qubit in cmask).
bool as_sequence_gate(const Op& op, int& q, M2& m, std::uint64_t& cmask, std::uint64_t& cvals) {
  cmask = cvals = 0;
  if (op.kind == Kind::Swap) {
    // An uncontrolled SWAP of two qubits >= 2: a relabelling of the sequence's rows.
    if (op.cmask || op.t0 < 2 || op.t1 < 2) return false;
    q = op.t0;
    m = {0.0, 0.0, 0.0, 0.0};
    cmask = bit(op.t1);
    cvals = kernels::kSequenceSwap;
    return true;
  }
  if (op.kind == Kind::Phase && std::popcount(op.cmask) == 2) {
    const std::uint64_t hi = bit(63 - std::countl_zero(op.cmask));
    q = std::countr_zero(hi);
    cmask = op.cmask & ~hi;
    cvals = op.cvals & cmask;
    m = (op.cvals & hi) ? M2{1.0, 0.0, 0.0, op.m[0]} : M2{op.m[0], 0.0, 0.0, 1.0};
    return true;
  }
  if (op.kind == Kind::Matrix1 || op.kind == Kind::Diagonal1 || op.kind == Kind::X) {
    if (std::popcount(op.cmask) > 1) return false;
    Op plain = op;
    plain.cmask = plain.cvals = 0;
    if (!as_one_qubit(plain, q, m)) return false;
    cmask = op.cmask;
    cvals = op.cvals;
    return true;
  }
  return as_one_qubit(op, q, m);
}

// Rows of a sequence at positions >= 8 lie 4 KiB or more apart, so the vectors of a group map to
// one set of the 8-way L1 cache: with four such rows (16 vectors) the group no longer fits its set
// and a sequence on rows 9-12 ran 2.2-2.4 times slower per gate than one on rows 5-8 (in cache,
// one thread). At most three far rows.
constexpr std::uint64_t kNearRows = 0xFF;
constexpr int kMaxFarRows = 3;

}  // namespace

// Replaces each run of two or more consecutive unconditioned one-qubit ops, each uncontrolled or
// with one control (cx, cz, cp, ch, crx, ...), and SWAPs of qubits >= 2, whose qubits touch at most
// PlanOptions::sequence_rows qubits >= 2 by one Sequence op (one pass instead of one per gate).
void merge_sequences(std::vector<Step>& steps, int max_rows) {
  std::vector<Step> out;
  out.reserve(steps.size());
  std::size_t i = 0;
  while (i < steps.size()) {
    int q = 0;
    M2 m;
    if (!steps[i].qubits.empty()) {
      merge_sequences(steps[i].inner, max_rows);
      out.push_back(std::move(steps[i++]));
      continue;
    }
    std::size_t j = i;
    std::uint64_t high = 0, cmask = 0, cvals = 0;
    bool controlled = false;
    Op seq;
    seq.kind = Kind::Sequence;
    while (j < steps.size() && steps[j].qubits.empty() && steps[j].op.gmask == 0 &&
           as_sequence_gate(steps[j].op, q, m, cmask, cvals)) {
      const std::uint64_t h = (high | bit(q) | cmask) & ~std::uint64_t{3};
      if (std::popcount(h) > max_rows || std::popcount(h & ~kNearRows) > kMaxFarRows) break;
      high = h;
      seq.targets.push_back(q);
      seq.matrix.insert(seq.matrix.end(), m.begin(), m.end());
      seq.terms.insert(seq.terms.end(), {cmask, cvals});
      controlled = controlled || cmask != 0;
      ++j;
    }
    if (!controlled) seq.terms.clear();
    if (j - i >= 2) {
      out.push_back(Step{std::move(seq), {}, {}, 0, {}, {}, {}, {}});
      i = j;
    } else {
      out.push_back(std::move(steps[i++]));
    }
  }
  steps = std::move(out);
}


// Swaps inside a gathered tile cost no pass: a swap of two positions >= low (the run-level
// positions, both inside the tile) is dropped and the positions' roles exchanged for the stage's
// later ops; the scatter then writes each position's runs to the state bit of the qubit it holds
// (Step::scatter_offsets), so the state comes out in logical order. Positions below low are inside
// the runs and keep their swaps.
void relabel_swaps(std::vector<Step>& steps) {
  for (Step& st : steps) {
    const int b = static_cast<int>(st.qubits.size());
    if (b == 0 || st.low == b) continue;
    bool flat = true;
    for (const Step& s : st.inner)
      if (!s.qubits.empty() || s.op.kind == Kind::Sequence || s.op.kind == Kind::DiagRun) flat = false;
    if (!flat) continue;
    std::vector<int> phys(static_cast<std::size_t>(b));  // logical tile position -> physical position
    for (int j = 0; j < b; ++j) phys[static_cast<std::size_t>(j)] = j;
    auto at = [&](int q) { return phys[static_cast<std::size_t>(q)]; };
    auto remap_mask = [&](std::uint64_t m) {
      std::uint64_t r = 0;
      for (; m; m &= m - 1) r |= bit(at(std::countr_zero(m)));
      return r;
    };
    std::vector<Step> kept;
    kept.reserve(st.inner.size());
    bool moved = false;
    for (Step& s : st.inner) {
      Op& op = s.op;
      if (op.kind == Kind::Swap && op.cmask == 0 && op.gmask == 0 && at(op.t0) >= st.low && at(op.t1) >= st.low) {
        std::swap(phys[static_cast<std::size_t>(op.t0)], phys[static_cast<std::size_t>(op.t1)]);
        moved = true;
        continue;
      }
      op.cvals = remap_mask(op.cvals & op.cmask);
      op.cmask = remap_mask(op.cmask);
      if (op.kind == Kind::Dense) {
        for (int& t : op.targets) t = at(t);
      } else if (op.kind != Kind::Phase) {
        op.t0 = at(op.t0);
        if (op.kind == Kind::Swap) op.t1 = at(op.t1);
      }
      kept.push_back(std::move(s));
    }
    st.inner = std::move(kept);
    if (!moved) continue;
    std::vector<int> logical(static_cast<std::size_t>(b));
    for (int j = 0; j < b; ++j) logical[static_cast<std::size_t>(at(j))] = j;
    st.scatter_offsets.assign(st.run_offsets.size(), 0);
    for (std::size_t r = 0; r < st.run_offsets.size(); ++r)
      for (int x = st.low; x < b; ++x)
        if ((r >> (x - st.low)) & 1U)
          st.scatter_offsets[r] |= bit(st.qubits[static_cast<std::size_t>(logical[static_cast<std::size_t>(x)])]);
  }
}


}  // namespace qlasim::plan_detail
