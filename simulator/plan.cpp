#include "simulator/plan.hpp"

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
#include "simulator/product_state.hpp"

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

void apply_op(const Op& op, Amp* a, int n, std::uint64_t gbase, const Parallel& par);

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

bool is_diagonal(const Op& op) noexcept {
  return op.kind == Kind::Phase || op.kind == Kind::Diagonal1 || (op.kind == Kind::DiagRun && op.targets.empty());
}

std::uint64_t qubit_mask(const Op& op) noexcept {
  switch (op.kind) {
    case Kind::Phase: return op.cmask;
    case Kind::DiagRun: {
      std::uint64_t m = op.targets.empty() ? 0 : bit(op.targets[0]);
      for (std::size_t t = 0; t < op.terms.size(); t += 4) m |= op.terms[t];
      return m;
    }
    case Kind::Swap: return op.cmask | bit(op.t0) | bit(op.t1);
    case Kind::Permute: {
      std::uint64_t m = 0;
      for (std::size_t q = 0; q < op.targets.size(); ++q)
        if (op.targets[q] != static_cast<int>(q)) m |= bit(static_cast<int>(q));
      return m;
    }
    case Kind::Sequence: {
      std::uint64_t m = 0;
      for (int t : op.targets) m |= bit(t);
      for (std::size_t i = 0; i < op.terms.size(); i += 2) m |= op.terms[i];
      return m;
    }
    case Kind::Dense:
    case Kind::Reflect: {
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

// ---- rank-one reflections ----

bool near_identity(const M2& m) noexcept {
  return std::abs(m[0] - 1.0) < 1e-13 && std::abs(m[1]) < 1e-13 && std::abs(m[2]) < 1e-13 && std::abs(m[3] - 1.0) < 1e-13;
}

// Rewrites, from kMinReflectQubits qubits on, each phase on one basis state |b> of all n qubits
// whose neighbours are one-qubit ops A (before it) and B (after it), each on at least half the
// qubits, with B A the identity on at least half the qubits (layers on both sides that mostly
// cancel, as in Grover's diffusion, so the rewrite saves their passes): B P A = C R with R = A^-1 P A = I + (e^{i phi} - 1)|u><u|,
// u = A^dagger |b> a product state (u_q[i] = conj(A_q(b_q, i))), and C = B A, kept where it is
// not the identity. The ops A and B are the uncontrolled one-qubit ops next to the phase (their
// products per qubit, as fuse_one_qubit_runs leaves them: one per qubit between other ops).
std::vector<Op> find_reflections(const std::vector<Op>& ops, int n) {
  if (n < kMinReflectQubits || n > 62) return ops;
  const std::uint64_t all = bit(n) - 1;
  const M2 identity{1.0, 0.0, 0.0, 1.0};
  std::vector<Op> out;
  out.reserve(ops.size());
  std::size_t i = 0;
  while (i < ops.size()) {
    // The next full-register basis phase at or after i, and the one-qubit ops around it.
    std::size_t p = i;
    while (p < ops.size() && !(ops[p].kind == Kind::Phase && ops[p].cmask == all && ops[p].gmask == 0)) ++p;
    if (p == ops.size()) break;
    std::vector<M2> A(static_cast<std::size_t>(n), identity), B = A;
    std::vector<bool> hasA(static_cast<std::size_t>(n), false), hasB = hasA;
    std::size_t first = p, last = p + 1;
    int q = 0;
    M2 m;
    while (first > i && as_one_qubit(ops[first - 1], q, m)) {  // earlier ops: A_q = A_q * m
      A[static_cast<std::size_t>(q)] = mat_mul(A[static_cast<std::size_t>(q)], m);
      hasA[static_cast<std::size_t>(q)] = true;
      --first;
    }
    while (last < ops.size() && as_one_qubit(ops[last], q, m)) {  // later ops: B_q = m * B_q
      B[static_cast<std::size_t>(q)] = mat_mul(m, B[static_cast<std::size_t>(q)]);
      hasB[static_cast<std::size_t>(q)] = true;
      ++last;
    }
    const auto count = [](const std::vector<bool>& v) { return std::count(v.begin(), v.end(), true); };
    std::vector<M2> C(static_cast<std::size_t>(n));
    int leftover = 0;  // qubits where C = B A is not the identity: a layer of gates after R
    for (int k = 0; k < n; ++k) {
      C[static_cast<std::size_t>(k)] = mat_mul(B[static_cast<std::size_t>(k)], A[static_cast<std::size_t>(k)]);
      leftover += near_identity(C[static_cast<std::size_t>(k)]) ? 0 : 1;
    }
    // Layers on each side, and most of them cancelling (B close to A^-1): otherwise R and the
    // layer C would cost more passes than A, P and B do.
    if (2 * count(hasA) < n || 2 * count(hasB) < n || 2 * leftover > n) {
      out.insert(out.end(), ops.begin() + static_cast<std::ptrdiff_t>(i), ops.begin() + static_cast<std::ptrdiff_t>(p + 1));
      i = p + 1;
      continue;
    }
    out.insert(out.end(), ops.begin() + static_cast<std::ptrdiff_t>(i), ops.begin() + static_cast<std::ptrdiff_t>(first));
    const Op& phase = ops[p];
    Op r;
    r.kind = Kind::Reflect;
    r.m[0] = phase.m[0] - 1.0;
    for (int k = 0; k < n; ++k) {
      const M2& a = A[static_cast<std::size_t>(k)];
      const int b = static_cast<int>((phase.cvals >> k) & 1U);
      r.targets.push_back(k);
      r.matrix.push_back(std::conj(a[static_cast<std::size_t>(2 * b)]));
      r.matrix.push_back(std::conj(a[static_cast<std::size_t>(2 * b + 1)]));
    }
    out.push_back(std::move(r));
    for (int k = 0; k < n; ++k)
      if (!near_identity(C[static_cast<std::size_t>(k)])) out.push_back(one_qubit_op(k, C[static_cast<std::size_t>(k)]));
    i = last;
  }
  out.insert(out.end(), ops.begin() + static_cast<std::ptrdiff_t>(i), ops.end());
  return out;
}

// R = I + f |u><u| on the whole state (f = op.m[0], u = op.matrix): simulator/product_state.hpp.
void apply_reflection(Amp* a, int n, const Op& op, const Parallel& par) {
  const ProductState u(n, op.matrix);
  const Amp c = op.m[0] * u.overlap(a, par);
  if (c != Amp(0.0, 0.0)) u.add_to(a, c, par);
}

// ---- swap layers as one permutation pass ----

bool plain_swap(const Op& op) noexcept { return op.kind == Kind::Swap && op.cmask == 0 && op.gmask == 0; }

// Each run of two or more consecutive uncontrolled swaps whose product is its own inverse and moves
// more than b qubits (more than a stage can hold, so staging it would cost two or more tiled passes
// plus a pass over the tile per swap inside a run) becomes one Permute op.
std::vector<Op> gather_permutations(const std::vector<Op>& ops, int n, int b) {
  std::vector<Op> out;
  out.reserve(ops.size());
  std::size_t i = 0;
  while (i < ops.size()) {
    if (!plain_swap(ops[i])) {
      out.push_back(ops[i++]);
      continue;
    }
    std::size_t j = i;
    std::vector<int> image(static_cast<std::size_t>(n));  // where the content of each qubit ends up
    for (int q = 0; q < n; ++q) image[static_cast<std::size_t>(q)] = q;
    for (; j < ops.size() && plain_swap(ops[j]); ++j)
      for (int& p : image) p = p == ops[j].t0 ? ops[j].t1 : p == ops[j].t1 ? ops[j].t0 : p;
    bool involution = true;
    int moved = 0;
    for (int q = 0; q < n; ++q) {
      const int p = image[static_cast<std::size_t>(q)];
      involution = involution && image[static_cast<std::size_t>(p)] == q;
      moved += p != q;
    }
    if (j - i >= 2 && involution && moved > b) {
      Op p;
      p.kind = Kind::Permute;
      p.targets = std::move(image);
      out.push_back(std::move(p));
    } else {
      out.insert(out.end(), ops.begin() + static_cast<std::ptrdiff_t>(i), ops.begin() + static_cast<std::ptrdiff_t>(j));
    }
    i = j;
  }
  return out;
}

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
    case Kind::Sequence: kernels::apply_sequence(a, n, op.targets, op.matrix.data(), par, op.terms); return;
    case Kind::Reflect: apply_reflection(a, n, op, par); return;
    case Kind::Permute: kernels::permute_qubits(a, n, op.targets, par); return;
    case Kind::DiagRun: {
      thread_local std::vector<kernels::PhaseTerm> active;
      active.clear();
      for (std::size_t t = 0; t < op.matrix.size(); ++t) {
        const std::uint64_t* tm = op.terms.data() + 4 * t;
        if ((gbase & tm[2]) == tm[3]) active.push_back({tm[0], tm[1], op.matrix[t]});
      }
      if (op.targets.empty())
        kernels::apply_phase_terms(a, n, active, par);
      else
        kernels::apply_phase_terms(a, n, active, par, op.targets[0], op.m);
      return;
    }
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

// How many runs ahead the gather and the scatter prefetch: the runs of a tile lie far apart (a
// stride of at least 2^low amplitudes), where the hardware prefetcher starts late on every run.
constexpr std::size_t kPrefetchRuns = 8;

// Copies the runs of 2^Low amplitudes of one tile between the state (`a + (off | offsets[r])`)
// and the tile buffer (`tile + r 2^Low`), Gather: state to tile. The size is a constant, so the
// copy of a short run is a few inlined vector moves instead of a memcpy call per run.
template <int Low, bool Gather>
void copy_runs_fixed(Amp* tile, Amp* a, std::uint64_t off, const std::uint64_t* offsets, std::size_t count) {
  constexpr std::size_t run = std::size_t{1} << Low;
  constexpr std::size_t lines = run * sizeof(Amp) / 64;
  for (std::size_t r = 0; r < count; ++r) {
    if (r + kPrefetchRuns < count) {
      const Amp* next = a + (off | offsets[r + kPrefetchRuns]);
      for (std::size_t l = 0; l < std::max<std::size_t>(lines, 1); ++l)
        __builtin_prefetch(reinterpret_cast<const char*>(next) + 64 * l, Gather ? 0 : 1);
    }
    Amp* s = a + (off | offsets[r]);
    if constexpr (Gather) std::memcpy(static_cast<void*>(tile + r * run), s, run * sizeof(Amp));
    else std::memcpy(static_cast<void*>(s), tile + r * run, run * sizeof(Amp));
  }
}

template <bool Gather>
void copy_runs(Amp* tile, Amp* a, std::uint64_t off, const std::vector<std::uint64_t>& offsets, int low) {
  const std::uint64_t* o = offsets.data();
  const std::size_t count = offsets.size();
  switch (low) {
    case 0: return copy_runs_fixed<0, Gather>(tile, a, off, o, count);
    case 1: return copy_runs_fixed<1, Gather>(tile, a, off, o, count);
    case 2: return copy_runs_fixed<2, Gather>(tile, a, off, o, count);
    case 3: return copy_runs_fixed<3, Gather>(tile, a, off, o, count);
    case 4: return copy_runs_fixed<4, Gather>(tile, a, off, o, count);
    case 5: return copy_runs_fixed<5, Gather>(tile, a, off, o, count);
    case 6: return copy_runs_fixed<6, Gather>(tile, a, off, o, count);
    default: {
      // Runs of at least 2 KiB: one memcpy each amortises its call; the next run's first lines
      // are prefetched.
      const std::size_t run = std::size_t{1} << low;
      for (std::size_t r = 0; r < count; ++r) {
        if (r + 1 < count)
          for (int l = 0; l < 4; ++l)
            __builtin_prefetch(reinterpret_cast<const char*>(a + (off | o[r + 1])) + 64 * l, Gather ? 0 : 1);
        Amp* s = a + (off | o[r]);
        if constexpr (Gather) std::memcpy(static_cast<void*>(tile + r * run), s, run * sizeof(Amp));
        else std::memcpy(static_cast<void*>(s), tile + r * run, run * sizeof(Amp));
      }
    }
  }
}

void exec_stage(const Step& st, Amp* a, int n, std::uint64_t gbase, const Parallel& par, int depth) {
  const int b = static_cast<int>(st.qubits.size());
  const std::uint64_t tiles = std::uint64_t{1} << (n - b);
  const bool in_place = st.low == b;
  // The loop runs over tiles of 2^b amplitudes: a fixed threshold in indices is scaled to tiles.
  Parallel tile_par = par.for_work(Work::Tiles, n);
  if (tile_par.threshold != 0 && tile_par.threshold != UINT64_MAX) {
    tile_par.threshold >>= b;
    if (tile_par.threshold == 0) tile_par.threshold = 1;
  }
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
      copy_runs<true>(tile, a, off, st.run_offsets, st.low);
      exec_steps(st.inner, tile, b, g, inner_par, depth + 1);
      copy_runs<false>(tile, a, off, st.scatter_offsets.empty() ? st.run_offsets : st.scatter_offsets, st.low);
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
  static const char* names[] = {"matrix1", "diagonal1", "x", "phase", "swap", "dense", "sequence", "diagrun", "reflect", "permute"};
  static_assert(std::size(names) == static_cast<std::size_t>(Kind::Permute) + 1, "a name for every kind");
  for (const Step& s : steps) {
    out.append(static_cast<std::size_t>(2 * depth), ' ');
    if (s.qubits.empty()) {
      const Op& op = s.op;
      out += names[static_cast<int>(op.kind)];
      // The op's positions (a diagonal run: the folded matrix's, then its factor count), and its
      // control and condition counts.
      std::vector<int> at;
      if (op.kind == Kind::Dense || op.kind == Kind::Sequence || op.kind == Kind::DiagRun || op.kind == Kind::Reflect ||
          op.kind == Kind::Permute)
        at = op.targets;
      else if (op.kind == Kind::Swap) at = {op.t0, op.t1};
      else if (op.kind != Kind::Phase) at = {op.t0};
      out += " [";
      for (std::size_t j = 0; j < at.size(); ++j) out += (j ? "," : "") + std::to_string(at[j]);
      out += "]";
      if (op.kind == Kind::DiagRun) out += " x" + std::to_string(op.matrix.size());
      if (op.kind == Kind::Sequence && !op.terms.empty()) {
        int controlled = 0, swaps = 0;
        for (std::size_t t = 0; t < op.terms.size(); t += 2)
          (op.terms[t + 1] == kernels::kSequenceSwap ? swaps : controlled) += op.terms[t] != 0;
        if (controlled) out += " c" + std::to_string(controlled);
        if (swaps) out += " s" + std::to_string(swaps);
      }
      if (op.cmask) out += " c" + std::to_string(std::popcount(op.cmask));
      if (op.gmask) out += " g" + std::to_string(std::popcount(op.gmask));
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
  std::vector<Op> ops = plan_detail::decode_circuit(circuit, num_qubits, options.fuse);
  if (options.fuse && options.reflections) ops = find_reflections(ops, num_qubits);
  if (options.fuse && options.block && num_qubits > options.block_qubits)
    ops = gather_permutations(ops, num_qubits, options.block_qubits);
  std::vector<int> levels;
  if (options.block) {
    levels.push_back(options.block_qubits);
    if (options.inner_block_qubits > kMinLowQubits && options.inner_block_qubits < options.block_qubits)
      levels.push_back(options.inner_block_qubits);
  }
  std::vector<int> gmap(static_cast<std::size_t>(num_qubits));
  for (int q = 0; q < num_qubits; ++q) gmap[static_cast<std::size_t>(q)] = q;
  steps_ = schedule(ops, num_qubits, levels, 0, gmap);
  if (options.max_fused_qubits < 0 || options.max_fused_qubits > kernels::kMaxRegisterDense)
    throw InvalidArgument("Plan: max_fused_qubits is " + std::to_string(options.max_fused_qubits) +
                          ", allowed 0 (cost model) or 1.." + std::to_string(kernels::kMaxRegisterDense));
  if (options.fuse) relabel_swaps(steps_);
  if (options.fuse) fuse_steps(steps_, num_qubits, options);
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

void Plan::run(Amp* amps, const Parallel& parallel) const { exec_steps(steps_, amps, num_qubits_, 0, parallel, 0); }

}  // namespace qlasim
