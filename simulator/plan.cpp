#include "simulator/plan.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "circuit/error.hpp"
#include "simulator/kernels.hpp"

namespace qlasim {
namespace {

using plan_detail::Op;
using plan_detail::Step;
using Kind = plan_detail::Op::Kind;

constexpr std::uint64_t bit(int q) noexcept { return std::uint64_t{1} << q; }
// Tiles of a non-low stage keep at least this many low qubits, so runs are 2^4 amplitudes (256 B).
constexpr int kMinLowQubits = 4;
// How far past the first unscheduled op a stage looks for ops that can join it.
constexpr std::size_t kWindow = 4096;

using M2 = std::array<Amp, 4>;

M2 mat_mul(const M2& a, const M2& b) {  // a * b
  return {a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3], a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3]};
}

// ---- decoding ----

void decode(const Gate& g, std::vector<Op>& out) {
  Op op;
  for (const auto& c : g.controls) {
    op.cmask |= bit(c.qubit);
    if (c.value) op.cvals |= bit(c.qubit);
  }
  switch (g.kind) {
    case GateKind::I:
    case GateKind::Barrier:
      return;
    case GateKind::X:
      op.kind = Kind::X;
      op.t0 = g.targets[0];
      break;
    case GateKind::Z: case GateKind::S: case GateKind::Sdg: case GateKind::T: case GateKind::Tdg:
    case GateKind::P: {
      const auto m = one_qubit_matrix(g.kind, g.params);
      op.kind = Kind::Phase;
      op.cmask |= bit(g.targets[0]);
      op.cvals |= bit(g.targets[0]);
      op.m[0] = m(1, 1);
      break;
    }
    case GateKind::RZ: {
      const auto m = one_qubit_matrix(g.kind, g.params);
      op.kind = Kind::Diagonal1;
      op.t0 = g.targets[0];
      op.m[0] = m(0, 0);
      op.m[1] = m(1, 1);
      break;
    }
    case GateKind::Swap:
      op.kind = Kind::Swap;
      op.t0 = g.targets[0];
      op.t1 = g.targets[1];
      break;
    case GateKind::Unitary:
      if (g.targets.size() == 1) {
        const Eigen::MatrixXcd& m = *g.matrix;
        op.kind = Kind::Matrix1;
        op.t0 = g.targets[0];
        op.m[0] = m(0, 0), op.m[1] = m(0, 1), op.m[2] = m(1, 0), op.m[3] = m(1, 1);
      } else {
        const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = *g.matrix;
        op.kind = Kind::Dense;
        op.targets = g.targets;
        op.matrix.assign(rm.data(), rm.data() + rm.size());
      }
      break;
    case GateKind::Measure:
    case GateKind::Reset:
      throw InvalidArgument("Plan: gate '" + g.name() + "' is not unitary; plans take unitary circuits only");
    default: {
      const auto m = one_qubit_matrix(g.kind, g.params);
      op.kind = Kind::Matrix1;
      op.t0 = g.targets[0];
      op.m[0] = m(0, 0), op.m[1] = m(0, 1), op.m[2] = m(1, 0), op.m[3] = m(1, 1);
      break;
    }
  }
  out.push_back(std::move(op));
}

bool is_diagonal(const Op& op) noexcept { return op.kind == Kind::Phase || op.kind == Kind::Diagonal1; }

std::uint64_t qubit_mask(const Op& op) noexcept {
  switch (op.kind) {
    case Kind::Phase: return op.cmask;
    case Kind::Swap: return op.cmask | bit(op.t0) | bit(op.t1);
    case Kind::Dense:
    case Kind::Sequence: {
      std::uint64_t m = op.cmask;
      for (int t : op.targets) m |= bit(t);
      return m;
    }
    default: return op.cmask | bit(op.t0);
  }
}

// Qubits that must be inside a tile for the op to run there.
std::uint64_t target_mask(const Op& op) noexcept {
  return is_diagonal(op) ? 0 : qubit_mask(op) & ~op.cmask;
}

// ---- fusion of one-qubit runs ----

// An uncontrolled one-qubit op as its qubit and 2x2 matrix.
bool as_one_qubit(const Op& op, int& q, M2& m) {
  switch (op.kind) {
    case Kind::Matrix1:
      if (op.cmask) return false;
      q = op.t0, m = {op.m[0], op.m[1], op.m[2], op.m[3]};
      return true;
    case Kind::Diagonal1:
      if (op.cmask) return false;
      q = op.t0, m = {op.m[0], 0.0, 0.0, op.m[1]};
      return true;
    case Kind::X:
      if (op.cmask) return false;
      q = op.t0, m = {0.0, 1.0, 1.0, 0.0};
      return true;
    case Kind::Phase:
      if (std::popcount(op.cmask) != 1) return false;
      q = std::countr_zero(op.cmask);
      m = op.cvals ? M2{1.0, 0.0, 0.0, op.m[0]} : M2{op.m[0], 0.0, 0.0, 1.0};
      return true;
    default:
      return false;
  }
}

Op one_qubit_op(int q, const M2& m) {
  Op op;
  op.t0 = q;
  if (m[1] == 0.0 && m[2] == 0.0) {
    if (m[0] == 1.0) {
      op.kind = Kind::Phase;
      op.cmask = op.cvals = bit(q);
      op.m[0] = m[3];
    } else {
      op.kind = Kind::Diagonal1;
      op.m[0] = m[0], op.m[1] = m[3];
    }
  } else if (m[0] == 0.0 && m[3] == 0.0 && m[1] == 1.0 && m[2] == 1.0) {
    op.kind = Kind::X;
  } else {
    op.kind = Kind::Matrix1;
    op.m[0] = m[0], op.m[1] = m[1], op.m[2] = m[2], op.m[3] = m[3];
  }
  return op;
}

bool is_diagonal_matrix(const M2& m) noexcept { return m[1] == 0.0 && m[2] == 0.0; }

// Per qubit, the pending one-qubit gates are kept as X^flip * m (m applied first). A trailing X
// commutes with a basis phase once the phase's value on that qubit is flipped
// (P(mask, v) X_q = X_q P(mask, v ^ q)), and a diagonal m commutes with it as it is, so Grover's
// X conjugations around its multi-controlled Z fold into the phase instead of costing passes.
std::vector<Op> fuse_one_qubit_runs(const std::vector<Op>& ops, int n, double global_phase) {
  std::vector<Op> out;
  out.reserve(ops.size());
  const std::size_t nq = static_cast<std::size_t>(std::max(n, 1));
  const M2 identity{1.0, 0.0, 0.0, 1.0}, pauli_x{0.0, 1.0, 1.0, 0.0};
  std::vector<M2> pending(nq, identity);
  std::vector<bool> flip(nq, false);
  auto emit = [&](int q, const M2& m) {
    if (!(m[0] == 1.0 && m[1] == 0.0 && m[2] == 0.0 && m[3] == 1.0)) out.push_back(one_qubit_op(q, m));
  };
  auto flush = [&](int q) {
    const auto i = static_cast<std::size_t>(q);
    emit(q, flip[i] ? mat_mul(pauli_x, pending[i]) : pending[i]);
    pending[i] = identity;
    flip[i] = false;
  };
  if (global_phase != 0.0) {
    const Amp ph = std::polar(1.0, global_phase);
    if (n == 0) {
      Op op;
      op.kind = Kind::Phase;
      op.m[0] = ph;
      out.push_back(op);
    } else {
      pending[0] = {ph, 0.0, 0.0, ph};
    }
  }
  for (const Op& in : ops) {
    int q = 0;
    M2 m;
    if (as_one_qubit(in, q, m)) {
      const auto i = static_cast<std::size_t>(q);
      if (in.kind == Kind::X) {
        flip[i] = !flip[i];
      } else {
        pending[i] = mat_mul(m, flip[i] ? mat_mul(pauli_x, pending[i]) : pending[i]);
        flip[i] = false;
      }
      continue;
    }
    if (in.kind == Kind::Phase) {
      Op op = in;
      for (std::uint64_t qm = in.cmask; qm; qm &= qm - 1) {
        const int p = std::countr_zero(qm);
        const auto i = static_cast<std::size_t>(p);
        if (!is_diagonal_matrix(pending[i])) {
          emit(p, pending[i]);
          pending[i] = identity;
        }
        if (flip[i]) op.cvals ^= bit(p);
      }
      out.push_back(op);
      continue;
    }
    for (std::uint64_t qm = qubit_mask(in); qm; qm &= qm - 1) flush(std::countr_zero(qm));
    out.push_back(in);
  }
  for (int q = 0; q < n; ++q) flush(q);
  return out;
}

// ---- grouping into cache-blocked stages ----

// Which ops, in order, can run in a stage on `S`: each must have its targets in S and commute
// with every op it is moved past.
std::vector<std::size_t> scan(const std::vector<Op>& ops, const std::vector<bool>& done, std::size_t first,
                              std::uint64_t S, std::uint64_t all) {
  std::vector<std::size_t> take;
  std::uint64_t blocked_nd = 0, blocked_d = 0;
  const std::size_t last = std::min(ops.size(), first + kWindow);
  for (std::size_t i = first; i < last; ++i) {
    if (done[i]) continue;
    const Op& op = ops[i];
    const std::uint64_t q = qubit_mask(op);
    const bool diag = is_diagonal(op);
    const bool conflict = diag ? (q & blocked_nd) != 0 : (q & (blocked_nd | blocked_d)) != 0;
    if (!conflict && (target_mask(op) & ~S) == 0) {
      take.push_back(i);
    } else {
      (diag ? blocked_d : blocked_nd) |= q;
      if (blocked_nd == all) break;
    }
  }
  return take;
}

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

Step make_stage(const std::vector<int>& S, int n, const std::vector<int>& gmap) {
  Step st;
  st.qubits = S;
  while (st.low < static_cast<int>(S.size()) && S[static_cast<std::size_t>(st.low)] == st.low) ++st.low;
  const std::size_t runs = std::size_t{1} << (S.size() - static_cast<std::size_t>(st.low));
  st.run_offsets.resize(runs);
  for (std::size_t r = 0; r < runs; ++r) {
    std::uint64_t off = 0;
    for (std::size_t j = static_cast<std::size_t>(st.low); j < S.size(); ++j)
      if ((r >> (j - static_cast<std::size_t>(st.low))) & 1U) off |= bit(S[j]);
    st.run_offsets[r] = off;
  }
  for (int p = 0; p < n; ++p)
    if (!std::binary_search(S.begin(), S.end(), p)) {
      st.outer_bits.push_back(bit(p));
      st.outer_global.push_back(bit(gmap[static_cast<std::size_t>(p)]));
    }
  return st;
}

std::vector<Step> schedule(const std::vector<Op>& ops, int n, const std::vector<int>& levels, std::size_t level,
                           const std::vector<int>& gmap) {
  std::vector<Step> steps;
  while (level < levels.size() && n <= levels[level]) ++level;
  if (level >= levels.size()) {
    for (const Op& op : ops) steps.push_back(Step{op, {}, {}, 0, {}, {}, {}});
    return steps;
  }
  const int b = levels[level];
  // Candidate qubit sets: the low qubits, and for each chunk of the high qubits the chunk plus as
  // many low qubits as fit.
  std::vector<std::vector<int>> candidates;
  {
    std::vector<int> low(static_cast<std::size_t>(b));
    for (int q = 0; q < b; ++q) low[static_cast<std::size_t>(q)] = q;
    candidates.push_back(low);
    const int high = n - b, width = b - kMinLowQubits;
    const int chunks = (high + width - 1) / width;
    for (int c = 0; c < chunks; ++c) {
      const int from = b + high * c / chunks, to = b + high * (c + 1) / chunks;
      std::vector<int> s;
      for (int q = 0; q < b - (to - from); ++q) s.push_back(q);
      for (int q = from; q < to; ++q) s.push_back(q);
      candidates.push_back(s);
    }
  }
  const std::uint64_t all = n >= 64 ? ~std::uint64_t{0} : bit(n) - 1;
  std::vector<bool> done(ops.size(), false);
  std::size_t first = 0;
  while (true) {
    while (first < ops.size() && done[first]) ++first;
    if (first >= ops.size()) break;
    std::vector<std::size_t> best;
    std::size_t best_c = 0;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      std::uint64_t S = 0;
      for (int q : candidates[c]) S |= bit(q);
      auto take = scan(ops, done, first, S, all);
      if (take.size() > best.size()) best = std::move(take), best_c = c;
    }
    if (best.size() < 2) {
      steps.push_back(Step{ops[first], {}, {}, 0, {}, {}, {}});
      done[first] = true;
      continue;
    }
    const std::vector<int>& S = candidates[best_c];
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

// Replaces each run of two or more consecutive uncontrolled, unconditioned one-qubit ops touching
// at most PlanOptions::sequence_rows qubits >= 2 by one Sequence op (one pass instead of one per gate).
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
    std::uint64_t high = 0;
    Op seq;
    seq.kind = Kind::Sequence;
    while (j < steps.size() && steps[j].qubits.empty() && steps[j].op.gmask == 0 && as_one_qubit(steps[j].op, q, m)) {
      const std::uint64_t h = q >= 2 ? high | bit(q) : high;
      if (std::popcount(h) > max_rows) break;
      high = h;
      seq.targets.push_back(q);
      seq.matrix.insert(seq.matrix.end(), m.begin(), m.end());
      ++j;
    }
    if (j - i >= 2) {
      out.push_back(Step{std::move(seq), {}, {}, 0, {}, {}, {}});
      i = j;
    } else {
      out.push_back(std::move(steps[i++]));
    }
  }
  steps = std::move(out);
}

std::size_t count_ops(const std::vector<Step>& steps) {
  std::size_t c = 0;
  for (const auto& s : steps) c += s.qubits.empty() ? 1 : count_ops(s.inner);
  return c;
}

// ---- execution ----

void apply_op(const Op& op, Amp* a, int n, std::uint64_t gbase, const Parallel& par) {
  if ((gbase & op.gmask) != op.gvals) return;
  const kernels::ControlSet cs{op.cmask, op.cvals};
  switch (op.kind) {
    case Kind::Matrix1: kernels::apply_1q(a, n, op.t0, op.m, cs, par); return;
    case Kind::Diagonal1: kernels::apply_diagonal(a, n, op.t0, op.m[0], op.m[1], cs, par); return;
    case Kind::X: kernels::apply_x(a, n, op.t0, cs, par); return;
    case Kind::Phase: kernels::apply_basis_phase(a, n, op.cmask, op.cvals, op.m[0], par); return;
    case Kind::Swap: kernels::apply_swap(a, n, op.t0, op.t1, cs, par); return;
    case Kind::Dense: kernels::apply_dense(a, n, op.targets, op.matrix.data(), cs, par); return;
    case Kind::Sequence: kernels::apply_sequence(a, n, op.targets, op.matrix.data(), par); return;
  }
}

struct FreeBuffer {
  void operator()(Amp* p) const noexcept { std::free(p); }
};
using Buffer = std::unique_ptr<Amp[], FreeBuffer>;

// Tile buffers are kept per thread and per nesting level and reused across runs (allocating them
// per stage would fault fresh pages in on every pass).
Amp* tile_buffer(int depth, std::size_t amps) {
  struct Slot {
    Buffer buf;
    std::size_t size = 0;
  };
  thread_local Slot slots[4];
  Slot& s = slots[depth & 3];
  if (s.size < amps) {
    void* p = std::aligned_alloc(64, std::max<std::size_t>(64, amps * sizeof(Amp)));
    if (!p) throw ResourceLimit("Plan: could not allocate a tile buffer of " + std::to_string(amps) + " amplitudes");
    s.buf.reset(static_cast<Amp*>(p));
    s.size = amps;
  }
  return s.buf.get();
}

void exec_steps(const std::vector<Step>& steps, Amp* a, int n, std::uint64_t gbase, const Parallel& par, int depth);

void exec_stage(const Step& st, Amp* a, int n, std::uint64_t gbase, const Parallel& par, int depth) {
  const int b = static_cast<int>(st.qubits.size());
  const std::uint64_t tiles = std::uint64_t{1} << (n - b);
  const bool in_place = st.low == b;
  const std::size_t run = std::size_t{1} << st.low;
  Parallel tile_par = par;
  tile_par.threshold = par.threshold >> b;
  if (tile_par.threshold == 0 && par.threshold != 0) tile_par.threshold = 1;
  Parallel inner_par = Parallel::serial();
  inner_par.simd = par.simd;
  for_each_chunk(tiles, tile_par, [&](std::uint64_t begin, std::uint64_t end) {
    Amp* tile = in_place ? nullptr : tile_buffer(depth, std::size_t{1} << b);
    for (std::uint64_t t = begin; t < end; ++t) {
      std::uint64_t off = 0, g = gbase;
      for (std::size_t k = 0; k < st.outer_bits.size(); ++k)
        if ((t >> k) & 1U) off |= st.outer_bits[k], g |= st.outer_global[k];
      if (in_place) {
        exec_steps(st.inner, a + off, b, g, inner_par, depth + 1);
        continue;
      }
      for (std::size_t r = 0; r < st.run_offsets.size(); ++r)
        std::memcpy(static_cast<void*>(tile + r * run), a + (off | st.run_offsets[r]), run * sizeof(Amp));
      exec_steps(st.inner, tile, b, g, inner_par, depth + 1);
      for (std::size_t r = 0; r < st.run_offsets.size(); ++r)
        std::memcpy(static_cast<void*>(a + (off | st.run_offsets[r])), tile + r * run, run * sizeof(Amp));
    }
  });
}

void exec_steps(const std::vector<Step>& steps, Amp* a, int n, std::uint64_t gbase, const Parallel& par, int depth) {
  for (const Step& s : steps) {
    if (s.qubits.empty())
      apply_op(s.op, a, n, gbase, par);
    else
      exec_stage(s, a, n, gbase, par, depth);
  }
}

void describe_steps(const std::vector<Step>& steps, int depth, std::string& out) {
  static const char* names[] = {"matrix1", "diagonal1", "x", "phase", "swap", "dense", "sequence"};
  for (const Step& s : steps) {
    out.append(static_cast<std::size_t>(2 * depth), ' ');
    if (s.qubits.empty()) {
      out += names[static_cast<int>(s.op.kind)];
      out += '\n';
      continue;
    }
    out += "stage {";
    for (std::size_t j = 0; j < s.qubits.size(); ++j) {
      if (j) out += ',';
      out += std::to_string(s.qubits[j]);
    }
    out += "}: " + std::to_string(count_ops(s.inner)) + " ops\n";
    if (depth == 0) describe_steps(s.inner, depth + 1, out);
  }
}

}  // namespace

std::vector<Op> plan_detail::decode_circuit(const Circuit& circuit, int num_qubits, bool fuse) {
  if (!circuit.is_unitary())
    throw InvalidArgument("decode: the circuit measures, resets or is conditioned; only unitary circuits compile");
  std::vector<Op> ops;
  ops.reserve(circuit.size());
  for (const Gate& g : circuit.ops()) decode(g, ops);
  if (fuse) return fuse_one_qubit_runs(ops, num_qubits, circuit.global_phase());
  if (circuit.global_phase() != 0.0) {
    Op op;
    op.kind = Kind::Phase;
    op.m[0] = std::polar(1.0, circuit.global_phase());
    ops.push_back(op);
  }
  return ops;
}

Plan::Plan(const Circuit& circuit, int num_qubits, PlanOptions options) : num_qubits_(num_qubits) {
  if (!circuit.is_unitary())
    throw InvalidArgument("Plan: the circuit measures, resets or is conditioned; plans take unitary circuits only");
  if (num_qubits < circuit.num_qubits() || num_qubits > StateVector::kMaxQubits)
    throw InvalidArgument("Plan: num_qubits is " + std::to_string(num_qubits) + ", allowed " +
                          std::to_string(circuit.num_qubits()) + ".." + std::to_string(StateVector::kMaxQubits));
  if (options.sequence_rows < 1 || options.sequence_rows > kernels::kMaxSequenceRows)
    throw InvalidArgument("Plan: sequence_rows is " + std::to_string(options.sequence_rows) + ", allowed 1.." +
                          std::to_string(kernels::kMaxSequenceRows));
  if (options.block && (options.block_qubits < kMinLowQubits + 1 || options.block_qubits > 30))
    throw InvalidArgument("Plan: block_qubits is " + std::to_string(options.block_qubits) + ", allowed " +
                          std::to_string(kMinLowQubits + 1) + "..30");
  const std::vector<Op> ops = plan_detail::decode_circuit(circuit, num_qubits, options.fuse);
  std::vector<int> levels;
  if (options.block) {
    levels.push_back(options.block_qubits);
    if (options.inner_block_qubits > kMinLowQubits && options.inner_block_qubits < options.block_qubits)
      levels.push_back(options.inner_block_qubits);
  }
  std::vector<int> gmap(static_cast<std::size_t>(num_qubits));
  for (int q = 0; q < num_qubits; ++q) gmap[static_cast<std::size_t>(q)] = q;
  steps_ = schedule(ops, num_qubits, levels, 0, gmap);
  if (options.fuse && options.sequences) merge_sequences(steps_, options.sequence_rows);
  num_ops_ = count_ops(steps_);
}

std::string Plan::describe() const {
  std::string out;
  describe_steps(steps_, 0, out);
  return out;
}

void Plan::run(StateVector& state, const Parallel& parallel) const {
  if (state.num_qubits() != num_qubits_)
    throw InvalidArgument("Plan::run: the plan is for " + std::to_string(num_qubits_) + " qubits, the state has " +
                          std::to_string(state.num_qubits()));
  exec_steps(steps_, state.data(), num_qubits_, 0, parallel, 0);
}

}  // namespace qlasim
