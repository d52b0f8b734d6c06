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
#include "simulator/product_state.hpp"

// Steps 1, 2, 2b and 4a of simulator/plan.hpp: gates decoded into kernel ops, runs of one-qubit
// gates fused, rank-one reflections, swap layers as one permutation.
namespace qlasim::plan_detail {

namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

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

namespace {

// ---- swap layers as one permutation pass ----

bool plain_swap(const Op& op) noexcept { return op.kind == Kind::Swap && op.cmask == 0 && op.gmask == 0; }

}  // namespace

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



std::vector<Op> decode_circuit(const Circuit& circuit, int num_qubits, bool fuse) {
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

}  // namespace qlasim::plan_detail
