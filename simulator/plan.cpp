#include "simulator/plan.hpp"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "circuit/error.hpp"
#include "simulator/kernels.hpp"
#include "simulator/plan_internal.hpp"

// Plan: building (the steps are in plan_ops.cpp, plan_stages.cpp and plan_fusion.cpp) and running.
namespace qlasim {

namespace plan_detail {
namespace {

std::size_t count_ops(const std::vector<Step>& steps) {
  std::size_t c = 0;
  for (const auto& s : steps) c += s.qubits.empty() ? 1 : count_ops(s.inner);
  return c;
}

}  // namespace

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

namespace {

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
}  // namespace plan_detail

using namespace plan_detail;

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
