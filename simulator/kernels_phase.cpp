#include "simulator/kernels_internal.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <vector>

// Phase runs (kernels::apply_phase_terms): every term of a run of diagonal gates, and optionally one
// uncontrolled 2x2 before them, in one pass over the state.
namespace qlasim::kernels {
namespace {

using detail::bit;
using detail::mul;
using detail::use_simd;
#if defined(QLASIM_AVX512)
using namespace avx512;
#endif


// The terms of a phase run split for per-block evaluation over blocks of 2^L amplitudes: terms on
// the low L bits only (one table A[lo]), and per block, terms whose high bits match: a scalar
// (no low bits), a factor on one half of the block (the only low bit is the run's one-qubit
// target t: a QFT's cp(t, j) with j above the block; folded into the 2x2's rows, no table), or a
// pattern on low bits (one or, rarely, several; each combination a table).
static_assert(kPhaseBlockBits == 8, "the block tables below hold 256 amplitudes");
struct PhaseRun {
  int L = 0;
  std::size_t lo_n = 0;
  std::uint64_t lomask = 0;
  std::vector<Amp> low_table;
  bool any_low = false;
  struct HighTerm {
    std::uint64_t hmask, hvals, lmask, lvals;
    Amp factor;
    int lbits;  // popcount(lmask)
  };
  std::vector<HighTerm> scalars, patterns, halves;
  std::uint64_t tbit = 0;  // bit t when the run has a one-qubit target t inside the block
  std::uint64_t chigh = 0, chigh_vals = 0;
  std::uint64_t ccommon = 0, ccommon_vals = 0;  // bits every term conditions on with the same value

  PhaseRun(int n, std::span<const PhaseTerm> terms, int target = -1) {
    L = std::min(n, kPhaseBlockBits);
    lo_n = std::size_t{1} << L;
    lomask = lo_n - 1;
    if (target >= 0 && target < L) tbit = std::uint64_t{1} << target;
    low_table.assign(lo_n, Amp(1.0, 0.0));
    for (const PhaseTerm& t : terms) {
      if ((t.mask & ~lomask) == 0) {
        any_low = true;
        for (std::size_t lo = 0; lo < lo_n; ++lo)
          if ((lo & t.mask) == t.values) low_table[lo] = mul(low_table[lo], t.factor);
      } else {
        const HighTerm h{t.mask & ~lomask, t.values & ~lomask, t.mask & lomask, t.values & lomask, t.factor,
                         std::popcount(t.mask & lomask)};
        (h.lbits == 0 ? scalars : tbit != 0 && h.lmask == tbit ? halves : patterns).push_back(h);
      }
    }
    // Bits every term conditions on with the same value: blocks failing them are left alone (a
    // run of controlled phases on one qubit touches half the state).
    std::uint64_t common = terms.empty() ? 0 : ~std::uint64_t{0};
    for (const PhaseTerm& t : terms) common &= t.mask;
    for (const PhaseTerm& t : terms) common &= ~(t.values ^ terms[0].values);
    const std::uint64_t common_vals = terms.empty() ? 0 : terms[0].values & common;
    chigh = common & ~lomask;
    chigh_vals = common_vals & ~lomask;
    ccommon = common;
    ccommon_vals = common_vals;
  }

  // Whether every term needs bit q set: then no factor applies where it is 0.
  bool needs_one(int q) const noexcept { return ((ccommon & ccommon_vals) >> q) & 1U; }

  // Whether any term may apply to the block at `base`; s is the product of its scalar terms, key
  // has bit i set when patterns[i] applies (all bits when there are more than 64 patterns: then
  // tables are not reused).
  bool classify(std::uint64_t base, Amp& s, std::uint64_t& key) const {
    if ((base & chigh) != chigh_vals) return false;
    s = Amp(1.0, 0.0);
    for (const HighTerm& t : scalars)
      if ((base & t.hmask) == t.hvals) s = mul(s, t.factor);
    key = 0;
    if (patterns.size() > 64) {
      key = ~std::uint64_t{0};
      return true;
    }
    for (std::size_t i = 0; i < patterns.size(); ++i)
      if ((base & patterns[i].hmask) == patterns[i].hvals) key |= std::uint64_t{1} << i;
    return true;
  }

  // The factors of the block at `base` on its halves with bit t clear (h0) and set (h1).
  void half_factors(std::uint64_t base, Amp& h0, Amp& h1) const noexcept {
    h0 = h1 = Amp(1.0, 0.0);
    for (const HighTerm& t : halves)
      if ((base & t.hmask) == t.hvals) (t.lvals ? h1 : h0) = mul(t.lvals ? h1 : h0, t.factor);
  }

  // The block-index bits (index bits >= L, shifted down by L) the patterns depend on.
  std::uint64_t key_block_bits() const noexcept {
    std::uint64_t k = 0;
    for (const HighTerm& t : patterns) k |= t.hmask;
    return k >> L;
  }

  // Whether table() is 1 everywhere (nothing to multiply by but the scalars and halves).
  bool trivial_table() const noexcept { return !any_low && patterns.empty(); }

  // f[lo] = A[lo] times the factors of the patterns that apply at `base` (s and halves not included).
  void table(std::uint64_t base, Amp* f) const {
    Amp p0[8], p1[8];
    bool bits = false;
    for (int q = 0; q < L; ++q) p0[q] = p1[q] = Amp(1.0, 0.0);
    for (const HighTerm& t : patterns) {
      if (t.lbits != 1 || (base & t.hmask) != t.hvals) continue;
      const int q = std::countr_zero(t.lmask);
      Amp& slot = t.lvals ? p1[q] : p0[q];
      slot = mul(slot, t.factor);
      bits = true;
    }
    if (bits) {
      f[0] = Amp(1.0, 0.0);
      for (int q = 0; q < L; ++q) {
        const std::size_t w = std::size_t{1} << q;
        Amp* __restrict upper = f + w;
        const Amp* __restrict lower = f;
        const Amp c1 = p1[q], c0 = p0[q];
        for (std::size_t j = 0; j < w; ++j) upper[j] = mul(lower[j], c1);
        if (c0 != Amp(1.0, 0.0))
          for (std::size_t j = 0; j < w; ++j) f[j] = mul(f[j], c0);
      }
      if (any_low)
        for (std::size_t lo = 0; lo < lo_n; ++lo) f[lo] = mul(f[lo], low_table[lo]);
    } else {
      for (std::size_t lo = 0; lo < lo_n; ++lo) f[lo] = low_table[lo];
    }
    for (const HighTerm& t : patterns) {
      if (t.lbits < 2 || (base & t.hmask) != t.hvals) continue;
      for (std::size_t lo = 0; lo < lo_n; ++lo)
        if ((lo & t.lmask) == t.lvals) f[lo] = mul(f[lo], t.factor);
    }
  }

  // The full factor of every amplitude of the block at `base` into f; false when no term applies.
  bool factors(std::uint64_t base, Amp* f) const {
    Amp s;
    std::uint64_t key;
    if (!classify(base, s, key)) return false;
    table(base, f);
    Amp h0, h1;
    half_factors(base, h0, h1);
    h0 = mul(h0, s);
    h1 = mul(h1, s);
    if (h0 != Amp(1.0, 0.0) || h1 != Amp(1.0, 0.0))
      for (std::size_t lo = 0; lo < lo_n; ++lo) f[lo] = mul(f[lo], (lo & tbit) ? h1 : h0);
    return true;
  }
};

void scalar_phase_terms(Amp* a, int n, const PhaseRun& pr, const Parallel& bp, int pre_target, const Amp* pre) {
  const int L = pr.L;
  const std::size_t lo_n = pr.lo_n;
  const std::uint64_t blocks = std::uint64_t{1} << (n - L);
  const PhaseRun* run = &pr;
  if (pre_target < 0) {
    for_each_chunk(blocks, bp, [=](std::uint64_t begin, std::uint64_t end) {
      Amp f[256];
      for (std::uint64_t b = begin; b < end; ++b) {
        const std::uint64_t base = b << L;
        if (!run->factors(base, f)) continue;
        Amp* p = a + base;
        for (std::size_t lo = 0; lo < lo_n; ++lo) p[lo] = mul(p[lo], f[lo]);
      }
    });
    return;
  }
  const Amp m00 = pre[0], m01 = pre[1], m10 = pre[2], m11 = pre[3];
  if (pre_target < L) {
    const std::size_t tb = std::size_t{1} << pre_target;
    for_each_chunk(blocks, bp, [=](std::uint64_t begin, std::uint64_t end) {
      Amp f[256];
      for (std::uint64_t b = begin; b < end; ++b) {
        const std::uint64_t base = b << L;
        Amp* p = a + base;
        for (std::size_t lo = 0; lo < lo_n; ++lo) {
          if (lo & tb) continue;
          const Amp x0 = p[lo], x1 = p[lo | tb];
          p[lo] = mul(m00, x0) + mul(m01, x1);
          p[lo | tb] = mul(m10, x0) + mul(m11, x1);
        }
        if (run->factors(base, f))
          for (std::size_t lo = 0; lo < lo_n; ++lo) p[lo] = mul(p[lo], f[lo]);
      }
    });
    return;
  }
  // Target above the block: blocks b and b | 2^(t - L) pair up.
  const std::uint64_t tb = std::uint64_t{1} << (pre_target - L);
  for_each_chunk(blocks / 2, bp, [=](std::uint64_t begin, std::uint64_t end) {
    Amp f0[256], f1[256];
    for (std::uint64_t pb = begin; pb < end; ++pb) {
      const std::uint64_t b0 = ((pb & ~(tb - 1)) << 1) | (pb & (tb - 1));
      const std::uint64_t base0 = b0 << L, base1 = (b0 | tb) << L;
      Amp* __restrict q0 = a + base0;
      Amp* __restrict q1 = a + base1;
      for (std::size_t lo = 0; lo < lo_n; ++lo) {
        const Amp x0 = q0[lo], x1 = q1[lo];
        q0[lo] = mul(m00, x0) + mul(m01, x1);
        q1[lo] = mul(m10, x0) + mul(m11, x1);
      }
      if (run->factors(base0, f0))
        for (std::size_t lo = 0; lo < lo_n; ++lo) q0[lo] = mul(q0[lo], f0[lo]);
      if (run->factors(base1, f1))
        for (std::size_t lo = 0; lo < lo_n; ++lo) q1[lo] = mul(q1[lo], f1[lo]);
    }
  });
}

#if defined(QLASIM_AVX512)
// The vector path of a phase run: per block, the pattern table (without the block's scalar) is
// looked up in a small per-chunk cache keyed by which patterns apply (a QFT's run has one or two
// keys), stored as duplicated real and imaginary parts so a product is one multiply and one FMA;
// the block's scalar is folded into the one-qubit matrix when there is one.
class PhaseTables {
 public:
  explicit PhaseTables(const PhaseRun& pr) : pr_(pr) {}
  // The table for the block at `base` (key from classify), as 2 * lo_n / 4 vectors: re, im of
  // vector v at [2v], [2v + 1].
  const V* get(std::uint64_t base, std::uint64_t key) {
    const bool reuse = key != ~std::uint64_t{0};
    if (reuse)
      for (int e = 0; e < used_; ++e)
        if (valid_[e] && keys_[e] == key) return slot(e);
    const int e = used_ < kSlots ? used_++ : static_cast<int>(next_++ % kSlots);
    keys_[e] = key;
    valid_[e] = reuse;
    Amp f[256];
    pr_.table(base, f);
    double* d = data_ + static_cast<std::size_t>(e) * kSlotDoubles;
    for (std::size_t v = 0; v < pr_.lo_n / 4; ++v)
      for (std::size_t l = 0; l < 4; ++l) {
        const Amp c = f[4 * v + l];
        d[16 * v + 2 * l] = d[16 * v + 2 * l + 1] = c.real();
        d[16 * v + 8 + 2 * l] = d[16 * v + 8 + 2 * l + 1] = c.imag();
      }
    return slot(e);
  }

 private:
  static constexpr int kSlots = kPhaseTables;
  static constexpr std::size_t kSlotDoubles = 2 * 2 * (std::size_t{1} << kPhaseBlockBits);
  const V* slot(int e) const { return reinterpret_cast<const V*>(data_ + static_cast<std::size_t>(e) * kSlotDoubles); }
  const PhaseRun& pr_;
  std::uint64_t keys_[kSlots] = {};
  bool valid_[kSlots] = {};
  int used_ = 0;
  unsigned next_ = 0;
  alignas(64) double data_[kSlots * kSlotDoubles];
};

// f * x with f given as duplicated real and imaginary parts.
inline V cmul_split(V fr, V fi, V x) noexcept { return _mm512_fmaddsub_pd(fr, x, _mm512_mul_pd(fi, swap_ri(x))); }
inline V cmul_c(CV c, V x) noexcept { return cmul_split(c.re, c.im, x); }

inline CV scaled(Amp s, Amp m) noexcept { return splat(mul(s, m)); }

// x' = c0 x + c1 y, complex or (Real) real coefficients.
template <bool Real>
inline V lin2(CV c0, V x, CV c1, V y) noexcept {
  if constexpr (Real)
    return rmul2(c0.re, x, c1.re, y);
  else
    return cmul2(c0, x, c1, y);
}

template <class F>
inline void with_flag(bool b, F&& f) {
  if (b)
    f(std::true_type{});
  else
    f(std::false_type{});
}

struct RealRows {
  V m00, m01, m10, m11;
};

// Rows x0 (block q0) and x1 (block q1) of a real 2x2 matrix c, then each row times its block's
// table (A0, A1) and scalar (S0, S1) where it has one: 2 + 3 + 3 operations per vector at most, where
// a complex 2x2 with the scalars folded in took 7 + 3.
template <bool A0, bool A1, bool S0, bool S1>
inline void real_pair_rows(Amp* __restrict q0, Amp* __restrict q1, std::size_t nv, const RealRows& c,
                           const V* F0, const V* F1, CV s0, CV s1) noexcept {
  const V c00 = c.m00, c01 = c.m01, c10 = c.m10, c11 = c.m11;
  for (std::size_t v = 0; v < nv; ++v) {
    const V x0 = load(q0 + 4 * v), x1 = load(q1 + 4 * v);
    V y0 = rmul2(c00, x0, c01, x1), y1 = rmul2(c10, x0, c11, x1);
    if constexpr (A0) y0 = cmul_split(F0[2 * v], F0[2 * v + 1], y0);
    if constexpr (S0) y0 = cmul_c(s0, y0);
    if constexpr (A1) y1 = cmul_split(F1[2 * v], F1[2 * v + 1], y1);
    if constexpr (S1) y1 = cmul_c(s1, y1);
    store(q0 + 4 * v, y0);
    store(q1 + 4 * v, y1);
  }
}

// The i-th of `count` blocks (count a power of two) in an order whose bits `slow` vary slowest:
// consecutive blocks then share their pattern table, which a run over the blocks in index order
// would switch every block or few (its 4 tables of 8 KiB each filled L1 with the block's own data).
// Only on arrays that sit in L2 (a tile: n <= kReorderQubits); a whole state is read in order.
constexpr int kReorderQubits = 16;
struct SlowBits {
  std::uint64_t rest = 0, slow = 0;
  int nrest = 0;
  SlowBits(std::uint64_t bits, std::uint64_t count) noexcept
      : rest((count - 1) & ~bits), slow((count - 1) & bits), nrest(std::popcount(rest)) {}
  std::uint64_t operator()(std::uint64_t i) const noexcept {
    if (slow == 0) return i;
    return deposit(i, rest) | deposit(i >> nrest, slow);
  }
  // The low bits of x placed, in order, on the set bits of mask (pdep).
  static std::uint64_t deposit(std::uint64_t x, std::uint64_t mask) noexcept {
#if defined(__BMI2__)
    return _pdep_u64(x, mask);
#else
    std::uint64_t r = 0;
    for (; mask; mask &= mask - 1, x >>= 1)
      if (x & 1U) r |= mask & (~mask + 1);
    return r;
#endif
  }
};

void avx_phase_terms(Amp* a, int n, const PhaseRun& pr, const Parallel& bp, int pre_target, const Amp* pre) {
  const int L = pr.L;
  const std::size_t nv = pr.lo_n / 4;  // vectors per block
  const std::uint64_t blocks = std::uint64_t{1} << (n - L);
  const PhaseRun* run = &pr;
  const Amp one(1.0, 0.0);
  const std::uint64_t keys = n <= kReorderQubits ? pr.key_block_bits() : 0;
  if (pre_target < 0) {
    const SlowBits order(keys, blocks);
    for_each_chunk(blocks, bp, [=](std::uint64_t begin, std::uint64_t end) {
      PhaseTables tabs(*run);
      for (std::uint64_t i = begin; i < end; ++i) {
        const std::uint64_t base = order(i) << L;
        Amp s;
        std::uint64_t key;
        if (!run->classify(base, s, key)) continue;
        const V* F = tabs.get(base, key);
        Amp* p = a + base;
        if (s == one) {
          for (std::size_t v = 0; v < nv; ++v) store(p + 4 * v, cmul_split(F[2 * v], F[2 * v + 1], load(p + 4 * v)));
        } else {
          const CV sc = splat(s);
          for (std::size_t v = 0; v < nv; ++v)
            store(p + 4 * v, cmul_c(sc, cmul_split(F[2 * v], F[2 * v + 1], load(p + 4 * v))));
        }
      }
    });
    return;
  }
  const bool real = is_real(pre);
  if (pre_target < L) {
    const int t = pre_target;
    const bool zero_half = run->needs_one(t);  // the table is 1 wherever bit t is 0 (a QFT's run)
    const SlowBits order(keys, blocks);
    for_each_chunk(blocks, bp, [=](std::uint64_t begin, std::uint64_t end) {
      PhaseTables tabs(*run);
      for (std::uint64_t i = begin; i < end; ++i) {
        const std::uint64_t base = order(i) << L;
        Amp s;
        std::uint64_t key;
        const bool any = run->classify(base, s, key);
        const V* F = any && !run->trivial_table() ? tabs.get(base, key) : nullptr;
        if (!any) s = one;
        // The halves' factors scale the matrix's rows: s0 the row writing bit t = 0, s1 the other.
        Amp s0 = s, s1 = s;
        if (any) {
          run->half_factors(base, s0, s1);
          s0 = mul(s0, s);
          s1 = mul(s1, s);
        }
        Amp* p = a + base;
        auto body = [&](auto rc) {
          constexpr bool R = decltype(rc)::value;
          if (t >= 2) {
            const CV c00 = scaled(s0, pre[0]), c01 = scaled(s0, pre[1]), c10 = scaled(s1, pre[2]), c11 = scaled(s1, pre[3]);
            const std::size_t h = std::size_t{1} << (t - 2);
            // Pairs (v, v + h) for v with bit h clear, as runs of h: no test per vector.
            auto pairs = [&](auto table0, auto table1) {
              for (std::size_t v0 = 0; v0 < nv; v0 += 2 * h)
                for (std::size_t v = v0; v < v0 + h; ++v) {
                  const V x0 = load(p + 4 * v), x1 = load(p + 4 * (v + h));
                  V y0 = lin2<R>(c00, x0, c01, x1), y1 = lin2<R>(c10, x0, c11, x1);
                  if constexpr (decltype(table0)::value) y0 = cmul_split(F[2 * v], F[2 * v + 1], y0);
                  if constexpr (decltype(table1)::value) y1 = cmul_split(F[2 * (v + h)], F[2 * (v + h) + 1], y1);
                  store(p + 4 * v, y0);
                  store(p + 4 * (v + h), y1);
                }
            };
            if (!F)
              pairs(std::false_type{}, std::false_type{});
            else if (zero_half)
              pairs(std::false_type{}, std::true_type{});
            else
              pairs(std::true_type{}, std::true_type{});
            return;
          }
          Amp self[4], other[4];
          for (unsigned l = 0; l < 4; ++l) {
            const bool o = (l >> t) & 1U;
            self[l] = mul(o ? s1 : s0, o ? pre[3] : pre[0]);
            other[l] = mul(o ? s1 : s0, o ? pre[2] : pre[1]);
          }
          const CV cs = lanes(self), co = lanes(other);
          for (std::size_t v = 0; v < nv; ++v) {
            const V x = load(p + 4 * v);
            V y = lin2<R>(cs, x, co, partner(x, t));
            if (F) y = cmul_split(F[2 * v], F[2 * v + 1], y);
            store(p + 4 * v, y);
          }
        };
        if (real && s0 == one && s1 == one)
          body(std::true_type{});
        else
          body(std::false_type{});
      }
    });
    return;
  }
  // Target above the block: blocks b and b | 2^(t - L) pair up; each block's scalar scales its row.
  const std::uint64_t tb = std::uint64_t{1} << (pre_target - L);
  const RealRows rows = {_mm512_set1_pd(pre[0].real()), _mm512_set1_pd(pre[1].real()), _mm512_set1_pd(pre[2].real()),
                         _mm512_set1_pd(pre[3].real())};
  // The key bits in pair-index space (the pair's own bit tb taken out).
  const std::uint64_t pair_keys = (keys & (tb - 1)) | ((keys >> 1) & ~(tb - 1));
  const SlowBits order(pair_keys, blocks / 2);
  for_each_chunk(blocks / 2, bp, [=](std::uint64_t begin, std::uint64_t end) {
    PhaseTables tabs0(*run), tabs1(*run);
    for (std::uint64_t i = begin; i < end; ++i) {
      const std::uint64_t pb = order(i);
      const std::uint64_t b0 = ((pb & ~(tb - 1)) << 1) | (pb & (tb - 1));
      const std::uint64_t base0 = b0 << L, base1 = (b0 | tb) << L;
      Amp s0, s1;
      std::uint64_t k0, k1;
      const bool any0 = run->classify(base0, s0, k0), any1 = run->classify(base1, s1, k1);
      if (!any0) s0 = one;
      if (!any1) s1 = one;
      const V* F0 = any0 ? tabs0.get(base0, k0) : nullptr;
      const V* F1 = any1 ? tabs1.get(base1, k1) : nullptr;
      Amp* q0 = a + base0;
      Amp* q1 = a + base1;
      if (real) {
        // A real matrix stays real (two multiplies per row, not a complex 2x2): the blocks'
        // scalars are applied after the tables, only where they are not 1.
        with_flag(F0 != nullptr, [&](auto a0) {
          with_flag(F1 != nullptr, [&](auto a1) {
            with_flag(s0 != one, [&](auto z0) {
              with_flag(s1 != one, [&](auto z1) {
                real_pair_rows<decltype(a0)::value, decltype(a1)::value, decltype(z0)::value, decltype(z1)::value>(
                    q0, q1, nv, rows, F0, F1, splat(s0), splat(s1));
              });
            });
          });
        });
        continue;
      }
      // A complex matrix: each block's scalar is folded into its row.
      const CV c00 = scaled(s0, pre[0]), c01 = scaled(s0, pre[1]), c10 = scaled(s1, pre[2]), c11 = scaled(s1, pre[3]);
      for (std::size_t v = 0; v < nv; ++v) {
        const V x0 = load(q0 + 4 * v), x1 = load(q1 + 4 * v);
        V y0 = cmul2(c00, x0, c01, x1), y1 = cmul2(c10, x0, c11, x1);
        if (F0) y0 = cmul_split(F0[2 * v], F0[2 * v + 1], y0);
        if (F1) y1 = cmul_split(F1[2 * v], F1[2 * v + 1], y1);
        store(q0 + 4 * v, y0);
        store(q1 + 4 * v, y1);
      }
    }
  });
}
#endif

}  // namespace

void apply_phase_terms(Amp* a, int n, std::span<const PhaseTerm> terms, const Parallel& par, int pre_target,
                       const Amp* pre) {
  const PhaseRun pr(n, terms, pre_target);
  // The loops run over blocks of 2^L amplitudes: a fixed threshold in indices is scaled to blocks.
  Parallel bp = par.for_work(Work::Diagonal, n);
  if (bp.threshold != 0 && bp.threshold != UINT64_MAX) {
    bp.threshold >>= pr.L;
    if (bp.threshold == 0) bp.threshold = 1;
  }
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) return avx_phase_terms(a, n, pr, bp, pre_target, pre);
#endif
  scalar_phase_terms(a, n, pr, bp, pre_target, pre);
}


}  // namespace qlasim::kernels
