#include "simulator/kernels_internal.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#include "circuit/error.hpp"

// The one-qubit, diagonal, basis-phase, X, SWAP and dense kernels. Register sequences are in
// kernels_sequence.cpp, phase runs in kernels_phase.cpp.
namespace qlasim::kernels {
namespace {

using detail::bit;
using detail::mul;
using detail::use_simd;

// ---- scalar kernels (the portable path, also used for small or awkward cases) ----

void scalar_1q(Amp* a, int n, int t, const Amp m[4], ControlSet cs, const Parallel& par) {
  const std::uint64_t tb = bit(t);
  const Amp m00 = m[0], m01 = m[1], m10 = m[2], m11 = m[3];
  for_runs(n, cs.mask | tb, cs.values, par, [=](std::uint64_t s, std::uint64_t len) {
    for (std::uint64_t j = s; j < s + len; ++j) {
      const Amp x0 = a[j], x1 = a[j | tb];
      a[j] = mul(m00, x0) + mul(m01, x1);
      a[j | tb] = mul(m10, x0) + mul(m11, x1);
    }
  });
}

void scalar_diagonal(Amp* a, int n, int t, Amp d0, Amp d1, ControlSet cs, const Parallel& par) {
  const std::uint64_t tb = bit(t);
  for_runs(n, cs.mask | tb, cs.values, par, [=](std::uint64_t s, std::uint64_t len) {
    for (std::uint64_t j = s; j < s + len; ++j) {
      a[j] = mul(a[j], d0);
      a[j | tb] = mul(a[j | tb], d1);
    }
  });
}

void scalar_phase(Amp* a, int n, std::uint64_t mask, std::uint64_t values, Amp phase, const Parallel& par) {
  for_runs(n, mask, values, par, [=](std::uint64_t s, std::uint64_t len) {
    for (std::uint64_t j = s; j < s + len; ++j) a[j] = mul(a[j], phase);
  });
}

void scalar_x(Amp* a, int n, int t, ControlSet cs, const Parallel& par) {
  const std::uint64_t tb = bit(t);
  for_runs(n, cs.mask | tb, cs.values, par, [=](std::uint64_t s, std::uint64_t len) {
    for (std::uint64_t j = s; j < s + len; ++j) std::swap(a[j], a[j | tb]);
  });
}

void scalar_swap(Amp* a, int n, int q0, int q1, ControlSet cs, const Parallel& par) {
  const std::uint64_t b0 = bit(q0), b1 = bit(q1);
  for_runs(n, cs.mask | b0 | b1, cs.values, par, [=](std::uint64_t s, std::uint64_t len) {
    for (std::uint64_t j = s; j < s + len; ++j) std::swap(a[j | b0], a[j | b1]);
  });
}

#if defined(QLASIM_AVX512)
// ---- AVX-512 kernels: one __m512d holds 4 interleaved complex amplitudes (re, im, re, im, ...).
//
// Targets >= 2: the two members of a pair are in different vectors, a plain vertical update.
// Targets 0 and 1: both members sit in the same vector; the partner comes from an in-register
// permute and each lane gets its own matrix entries. Controls on qubits 0 and 1 become a lane
// mask (lanes that fail keep their old value); controls on qubits >= 2 shape the runs.

using namespace avx512;

// Pair blocks of targets 5..11 sit 512 B..32 KiB apart: the hardware prefetchers lose track of the
// two interleaved streams and a gate there ran at 60-75% of the sweep bandwidth. Prefetching the
// next block in memory order (two lines per pair of lines processed) keeps the stream sequential.
// Only for vectors far larger than L2, where the gate is bandwidth-bound.
bool prefetch_pays(int n, int t, std::uint64_t hmask) noexcept {
  return n >= 18 && t >= 5 && t <= 11 && (hmask & (bit(t + 2) - 1)) == 0;
}
// The address is computed as an integer: the next block may lie past the end of the vector (a
// prefetch there is a no-op, a pointer there would not be valid C++).
inline std::uintptr_t address_of(const Amp* base, std::uint64_t offset) noexcept {
  return reinterpret_cast<std::uintptr_t>(base) + offset * sizeof(Amp);
}
inline void prefetch_lines(std::uintptr_t next, std::uint64_t j) noexcept {
  _mm_prefetch(reinterpret_cast<const char*>(next + 2 * j * sizeof(Amp)), _MM_HINT_T0);
  _mm_prefetch(reinterpret_cast<const char*>(next + (2 * j + 4) * sizeof(Amp)), _MM_HINT_T0);
}

// Calls body(p0, p1, len, next) over every pair block of target t >= 2 under the high controls
// (hmask, hvals): p0[j] and p1[j] for j < len are the |0> and |1> members. When no control sits
// at or below t + 1, runs hold whole blocks [2^t clear][2^t set] and are walked directly (no index
// computation per block), prefetching ahead when prefetch_pays. `next` is the address to prefetch
// from (0: none); a body prefetches two lines of it per pair of lines it processes.
template <class Body>
inline void for_pairs(Amp* a, int n, int t, std::uint64_t hmask, std::uint64_t hvals, const Parallel& par,
                      Body body) {
  const std::uint64_t tb = bit(t);
  // Blocks up to 4096 amplitudes: for_runs never splits them between threads.
  if (t <= 11 && n > t + 1 && (hmask & (bit(t + 2) - 1)) == 0) {
    const bool ahead = prefetch_pays(n, t, hmask);
    const std::uint64_t lead = 2 * tb > 256 ? 2 * tb : 256;  // at least 4 KiB ahead
    for_runs(n, hmask, hvals, par, [=](std::uint64_t s, std::uint64_t len) {
      Amp* p = a + s;
      // Within the run only: past its end lie amplitudes the controls skip (or another thread's).
      for (std::uint64_t j = 0; j < len; j += 2 * tb)
        body(p + j, p + j + tb, tb, ahead && j + lead < len ? address_of(p, j + lead) : 0);
    });
    return;
  }
  for_runs(n, hmask | tb, hvals, par, [=](std::uint64_t s, std::uint64_t len) { body(a + s, a + (s | tb), len, 0); });
}

// The loops take their coefficients as by-value arguments: locals the compiler keeps in
// registers (read through the closure they would be reloaded after every store). Mode 0: complex
// matrix; 1: real; 2: real diagonal, imaginary off-diagonal (c01.im, c10.im hold isplat forms).
template <int Mode>
inline void pairs_1q(Amp* p0, Amp* p1, std::uint64_t len, std::uintptr_t next, __mmask8 k, CV c00, CV c01, CV c10,
                     CV c11) noexcept {
  for (std::uint64_t j = 0; j < len; j += 4) {
    if (next) prefetch_lines(next, j);
    const V x0 = load(p0 + j), x1 = load(p1 + j);
    if constexpr (Mode == 1) {
      // x0' = m00 x0 + m01 x1 and x1' = m11 x1 + m10 x0 in the lanes of k, merged by the FMA.
      store(p0 + j, _mm512_mask_fmadd_pd(x0, k, c00.re, _mm512_mul_pd(c01.re, x1)));
      store(p1 + j, _mm512_mask_fmadd_pd(x1, k, c11.re, _mm512_mul_pd(c10.re, x0)));
    } else if constexpr (Mode == 2) {
      store(p0 + j, _mm512_mask_fmadd_pd(x0, k, c00.re, _mm512_mul_pd(c01.im, swap_ri(x1))));
      store(p1 + j, _mm512_mask_fmadd_pd(x1, k, c11.re, _mm512_mul_pd(c10.im, swap_ri(x0))));
    } else {
      store(p0 + j, _mm512_mask_blend_pd(k, x0, cmul2(c00, x0, c01, x1)));
      store(p1 + j, _mm512_mask_blend_pd(k, x1, cmul2(c10, x0, c11, x1)));
    }
  }
}

template <int Mode, int T>
inline void lanes_1q(Amp* p, std::uint64_t len, __mmask8 k, CV self, CV other) noexcept {
  for (std::uint64_t j = 0; j < len; j += 4) {
    const V x = load(p + j);
    if constexpr (Mode == 1)
      store(p + j, _mm512_mask_blend_pd(k, x, rmul2(self.re, x, other.re, partner(x, T))));
    else if constexpr (Mode == 2)
      store(p + j, _mm512_mask_blend_pd(k, x, ri2(self.re, x, other.im, partner(x, T))));
    else
      store(p + j, _mm512_mask_blend_pd(k, x, cmul2(self, x, other, partner(x, T))));
  }
}

template <int Mode>
void avx_1q_impl(Amp* a, int n, int t, const Amp m[4], ControlSet cs, const Parallel& par) {
  const std::uint64_t hmask = cs.mask & ~std::uint64_t{3}, hvals = cs.values & ~std::uint64_t{3};
  const __mmask8 k = lane_mask(cs.mask & 3, cs.values & 3);
  if (t >= 2) {
    CV c00 = splat(m[0]), c01 = splat(m[1]), c10 = splat(m[2]), c11 = splat(m[3]);
    if constexpr (Mode == 2) c01.im = isplat(m[1].imag()), c10.im = isplat(m[2].imag());
    for_pairs(a, n, t, hmask, hvals, par, [=](Amp* p0, Amp* p1, std::uint64_t len, std::uintptr_t next) {
      pairs_1q<Mode>(p0, p1, len, next, k, c00, c01, c10, c11);
    });
    return;
  }
  // Lane l is the |0> member when its bit t is clear: self entry m00 / m11, partner entry m01 / m10.
  Amp self[4], other[4];
  for (unsigned l = 0; l < 4; ++l) {
    const bool one = (l >> t) & 1U;
    self[l] = one ? m[3] : m[0];
    other[l] = one ? m[2] : m[1];
  }
  CV cself = lanes(self), cother = lanes(other);
  if constexpr (Mode == 2) cother.im = _mm512_mul_pd(cother.im, imag_sign());
  if (t == 0)
    for_runs(n, hmask, hvals, par,
             [=](std::uint64_t s, std::uint64_t len) { lanes_1q<Mode, 0>(a + s, len, k, cself, cother); });
  else
    for_runs(n, hmask, hvals, par,
             [=](std::uint64_t s, std::uint64_t len) { lanes_1q<Mode, 1>(a + s, len, k, cself, cother); });
}

void avx_1q(Amp* a, int n, int t, const Amp m[4], ControlSet cs, const Parallel& par) {
  if (is_real(m))
    avx_1q_impl<1>(a, n, t, m, cs, par);
  else if (is_real_imag(m))
    avx_1q_impl<2>(a, n, t, m, cs, par);
  else
    avx_1q_impl<0>(a, n, t, m, cs, par);
}

// The loops below, like pairs_1q, take their mask and coefficients as by-value arguments: read
// through a lambda's closure they were reloaded (and the mask moved to a mask register) after
// every store, which made a scale pass 2.4 times slower in cache.
inline void scale_run(Amp* p, std::uint64_t len, __mmask8 k, CV c) noexcept {
  for (std::uint64_t j = 0; j < len; j += 4) store(p + j, cmul_masked(k, c, load(p + j)));
}
inline void diagonal_pairs(Amp* p0, Amp* p1, std::uint64_t len, std::uintptr_t next, __mmask8 k, CV c0, CV c1) noexcept {
  for (std::uint64_t j = 0; j < len; j += 4) {
    if (next) prefetch_lines(next, j);
    const V x0 = load(p0 + j), x1 = load(p1 + j);
    store(p0 + j, cmul_masked(k, c0, x0));
    store(p1 + j, cmul_masked(k, c1, x1));
  }
}
// Exchanges p0[j] and p1[j] on the lanes of k0 (p0's side) and k1 (p1's side); with Lane >= 0 the
// partner lanes of the other vector come in (a SWAP of qubit Lane with a qubit >= 2).
template <int Lane>
inline void exchange_pairs(Amp* p0, Amp* p1, std::uint64_t len, std::uintptr_t next, __mmask8 k0, __mmask8 k1) noexcept {
  for (std::uint64_t j = 0; j < len; j += 4) {
    if (next) prefetch_lines(next, j);
    const V x0 = load(p0 + j), x1 = load(p1 + j);
    if constexpr (Lane < 0) {
      store(p0 + j, _mm512_mask_blend_pd(k0, x0, x1));
      store(p1 + j, _mm512_mask_blend_pd(k1, x1, x0));
    } else {
      store(p0 + j, _mm512_mask_blend_pd(k0, x0, partner(x1, Lane)));
      store(p1 + j, _mm512_mask_blend_pd(k1, x1, partner(x0, Lane)));
    }
  }
}
template <int T>
inline void x_lanes(Amp* p, std::uint64_t len, __mmask8 k) noexcept {
  for (std::uint64_t j = 0; j < len; j += 4) {
    const V x = load(p + j);
    store(p + j, _mm512_mask_blend_pd(k, x, partner(x, T)));
  }
}

// Every vector of four amplitudes on the runs whose bits in hmask read hvals times the lane
// factors c, on the lanes k selects.
void avx_scale_runs(Amp* a, int n, std::uint64_t hmask, std::uint64_t hvals, __mmask8 k, CV c, const Parallel& par) {
  for_runs(n, hmask, hvals, par, [=](std::uint64_t s, std::uint64_t len) { scale_run(a + s, len, k, c); });
}

void avx_diagonal(Amp* a, int n, int t, Amp d0, Amp d1, ControlSet cs, const Parallel& par) {
  const std::uint64_t hmask = cs.mask & ~std::uint64_t{3}, hvals = cs.values & ~std::uint64_t{3};
  const __mmask8 k = lane_mask(cs.mask & 3, cs.values & 3);
  if (t >= 2) {
    const CV c0 = splat(d0), c1 = splat(d1);
    for_pairs(a, n, t, hmask, hvals, par, [=](Amp* p0, Amp* p1, std::uint64_t len, std::uintptr_t next) {
      diagonal_pairs(p0, p1, len, next, k, c0, c1);
    });
    return;
  }
  Amp d[4];
  for (unsigned l = 0; l < 4; ++l) d[l] = ((l >> t) & 1U) ? d1 : d0;
  avx_scale_runs(a, n, hmask, hvals, k, lanes(d), par);
}

void avx_phase(Amp* a, int n, std::uint64_t mask, std::uint64_t values, Amp phase, const Parallel& par) {
  avx_scale_runs(a, n, mask & ~std::uint64_t{3}, values & ~std::uint64_t{3}, lane_mask(mask & 3, values & 3), splat(phase),
                 par);
}

void avx_x(Amp* a, int n, int t, ControlSet cs, const Parallel& par) {
  const std::uint64_t hmask = cs.mask & ~std::uint64_t{3}, hvals = cs.values & ~std::uint64_t{3};
  const __mmask8 k = lane_mask(cs.mask & 3, cs.values & 3);
  if (t >= 2) {
    for_pairs(a, n, t, hmask, hvals, par, [=](Amp* p0, Amp* p1, std::uint64_t len, std::uintptr_t next) {
      exchange_pairs<-1>(p0, p1, len, next, k, k);
    });
    return;
  }
  if (t == 0)
    for_runs(n, hmask, hvals, par, [=](std::uint64_t s, std::uint64_t len) { x_lanes<0>(a + s, len, k); });
  else
    for_runs(n, hmask, hvals, par, [=](std::uint64_t s, std::uint64_t len) { x_lanes<1>(a + s, len, k); });
}

// SWAP with q0 < q1 (q1 >= 2 or both low).
void avx_swap(Amp* a, int n, int q0, int q1, ControlSet cs, const Parallel& par) {
  const std::uint64_t hmask = cs.mask & ~std::uint64_t{3}, hvals = cs.values & ~std::uint64_t{3};
  const std::uint64_t lmask = cs.mask & 3, lvals = cs.values & 3;
  const std::uint64_t b0 = bit(q0), b1 = bit(q1);
  if (q0 >= 2) {
    const __mmask8 k = lane_mask(lmask, lvals);
    // Runs as short as 2^q0 amplitudes; the loop stays here (through exchange_pairs a swap of
    // qubits 3 and 9 took 1.5 instead of 1.3 ms per 2^24 amplitudes in cache).
    for_runs(n, hmask | b0 | b1, hvals, par, [=](std::uint64_t s, std::uint64_t len) {
      Amp* p0 = a + (s | b0);
      Amp* p1 = a + (s | b1);
      for (std::uint64_t j = 0; j < len; j += 4) {
        const V x0 = load(p0 + j), x1 = load(p1 + j);
        store(p0 + j, _mm512_mask_blend_pd(k, x0, x1));
        store(p1 + j, _mm512_mask_blend_pd(k, x1, x0));
      }
    });
  } else if (q1 >= 2) {
    // Lanes with bit q0 set in the q1 = 0 vector trade with lanes with bit q0 clear in the q1 = 1 vector.
    const __mmask8 k0 = lane_mask(lmask | b0, lvals | b0), k1 = lane_mask(lmask | b0, lvals);
    if (q0 == 0)
      for_runs(n, hmask | b1, hvals, par, [=](std::uint64_t s, std::uint64_t len) {
        exchange_pairs<0>(a + s, a + (s | b1), len, 0, k0, k1);
      });
    else
      for_runs(n, hmask | b1, hvals, par, [=](std::uint64_t s, std::uint64_t len) {
        exchange_pairs<1>(a + s, a + (s | b1), len, 0, k0, k1);
      });
  } else {
    // Qubits 0 and 1: lanes 1 and 2 trade places.
    for_runs(n, hmask, hvals, par, [=](std::uint64_t s, std::uint64_t len) {
      Amp* p = a + s;
      for (std::uint64_t j = 0; j < len; j += 4) store(p + j, swap_lanes12(load(p + j)));
    });
  }
}

// Dense k-qubit matrix with every target and control >= 2: four neighbouring groups at a time.
void avx_dense(Amp* a, int n, const std::uint64_t* off, int k, const Amp* m, ControlSet cs, std::uint64_t tmask,
               const Parallel& par) {
  const std::uint64_t dim = std::uint64_t{1} << k;
  for_runs(n, cs.mask | tmask, cs.values, par, [=](std::uint64_t s, std::uint64_t len) {
    V in[64];
    for (std::uint64_t j = 0; j < len; j += 4) {
      Amp* base = a + s + j;
      for (std::uint64_t r = 0; r < dim; ++r) in[r] = load(base + off[r]);
      for (std::uint64_t r = 0; r < dim; ++r) {
        const Amp* row = m + r * dim;
        V re = _mm512_setzero_pd(), im = _mm512_setzero_pd();
        for (std::uint64_t c = 0; c < dim; ++c) {
          re = _mm512_fmadd_pd(_mm512_set1_pd(row[c].real()), in[c], re);
          im = _mm512_fmadd_pd(_mm512_set1_pd(row[c].imag()), swap_ri(in[c]), im);
        }
        store(base + off[r], _mm512_fmaddsub_pd(_mm512_set1_pd(1.0), re, im));
      }
    }
  });
}

// Dense k-qubit matrix (k <= kMaxRegisterDense) on any targets, the group's 2^H vectors (H =
// targets >= 2) loaded once and kept in registers. Targets 0 and 1 live inside the vectors: output
// lane l of vector i is the sum over input vectors j and lane permutations p (flips of the target
// lane bits) of C[i][j][p][l] * perm_p(in[j])[l], with lane-wise coefficients built per call. With
// no lane target (TL = 0) the coefficients are the matrix entries themselves, broadcast. Controls
// on qubits 0 and 1 become a lane mask: failing lanes keep their old value.
// Mode 0: general complex matrix; 1: real matrix (no imaginary products); 2: every entry (r, c)
// is real when popcount(r ^ c) is even and imaginary when it is odd (products of rx gates with
// diagonal +-1 gates between, such as a brickwork block): one FMA per entry instead of two. The
// parity of an entry is known at compile time here: the row and column loops are fully unrolled.
template <int H, int TL, int Mode>
void dense_groups(Amp* p, std::uint64_t len, const std::uint64_t* off, const V* cre, const V* cim, const Amp* m,
                  __mmask8 k) noexcept {
  constexpr int R = 1 << H;
  constexpr int NP = TL == 0 ? 1 : (TL == 3 ? 4 : 2);
  constexpr int C = R * NP;
  for (std::uint64_t j = 0; j < len; j += 4) {
    Amp* base = p + j;
    V x[C], xs[C];
#pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      const V v = load(base + off[r]);
      x[r * NP] = v;
      if constexpr (TL == 1) x[r * NP + 1] = partner(v, 0);
      if constexpr (TL == 2) x[r * NP + 1] = partner(v, 1);
      if constexpr (TL == 3) {
        const V p0 = partner(v, 0);
        x[r * NP + 1] = p0;
        x[r * NP + 2] = partner(v, 1);
        x[r * NP + 3] = partner(p0, 1);
      }
    }
    if constexpr (Mode != 1) {
#pragma GCC unroll 32
      for (int c = 0; c < C; ++c) xs[c] = swap_ri(x[c]);
    }
    V out[R];
#pragma GCC unroll 32
    for (int i = 0; i < R; ++i) {
      V re = _mm512_setzero_pd(), im = _mm512_setzero_pd();
#pragma GCC unroll 32
      for (int c = 0; c < C; ++c) {
        // Parity of the entry: the flipped vector bits plus the flipped lane bits of permutation c % NP.
        const int pl = NP == 1 ? 0 : (NP == 2 ? c % NP : ((c % NP == 1 || c % NP == 2) ? 1 : 0));
        const bool odd = ((std::popcount(static_cast<unsigned>(i ^ (c / NP))) + pl) & 1) != 0;
        const V cr = TL == 0 ? _mm512_set1_pd(m[i * R + c].real()) : cre[i * C + c];
        const V ci = TL == 0 ? _mm512_set1_pd(m[i * R + c].imag()) : cim[i * C + c];
        if (Mode != 2 || !odd) re = _mm512_fmadd_pd(cr, x[c], re);
        if (Mode == 0 || (Mode == 2 && odd)) im = _mm512_fmadd_pd(ci, xs[c], im);
      }
      out[i] = Mode == 1 ? re : _mm512_fmaddsub_pd(_mm512_set1_pd(1.0), re, im);
    }
#pragma GCC unroll 32
    for (int i = 0; i < R; ++i) store(base + off[i], k == 0xFF ? out[i] : _mm512_mask_blend_pd(k, x[i * NP], out[i]));
  }
}

void avx_dense_lanes(Amp* a, int n, std::span<const int> targets, const Amp* m, ControlSet cs, const Parallel& par) {
  const int k = static_cast<int>(targets.size());
  const std::uint64_t dim = std::uint64_t{1} << k;
  int tl = 0, h = 0;
  int high_pos[kMaxRegisterDense] = {};
  int mbit_of_lane[2] = {-1, -1};
  int mbit_of_high[kMaxRegisterDense] = {};
  std::uint64_t hmask = cs.mask & ~std::uint64_t{3};
  for (int t = 0; t < k; ++t) {
    const int q = targets[static_cast<std::size_t>(t)];
    if (q < 2) {
      tl |= 1 << q;
      mbit_of_lane[q] = t;
    } else {
      high_pos[h] = q;
      mbit_of_high[h] = t;
      ++h;
      hmask |= bit(q);
    }
  }
  std::uint64_t off[32] = {};
  const int R = 1 << h;
  for (int r = 0; r < R; ++r)
    for (int j = 0; j < h; ++j)
      if ((r >> j) & 1) off[r] |= bit(high_pos[j]);
  const int np = tl == 0 ? 1 : (tl == 3 ? 4 : 2);
  const int plist[4] = {0, tl == 2 ? 2 : 1, 2, 3};
  // Matrix index of (vector r, lane l).
  auto index = [&](int r, unsigned l) {
    std::uint64_t idx = 0;
    for (int j = 0; j < h; ++j)
      if ((r >> j) & 1) idx |= bit(mbit_of_high[j]);
    for (int b = 0; b < 2; ++b)
      if (mbit_of_lane[b] >= 0 && ((l >> b) & 1U)) idx |= bit(mbit_of_lane[b]);
    return idx;
  };
  struct alignas(64) Slot {
    double d[8];
  };
  thread_local std::vector<Slot> table;
  const V* cre = nullptr;
  const V* cim = nullptr;
  if (tl != 0) {
    const std::size_t entries = static_cast<std::size_t>(R) * static_cast<std::size_t>(R * np);
    if (table.size() < 2 * entries) table.resize(2 * entries);
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < R; ++j)
        for (int pi = 0; pi < np; ++pi) {
          double re[8], im[8];
          for (unsigned l = 0; l < 4; ++l) {
            const Amp c = m[index(i, l) * dim + index(j, l ^ static_cast<unsigned>(plist[pi]))];
            re[2 * l] = re[2 * l + 1] = c.real();
            im[2 * l] = im[2 * l + 1] = c.imag();
          }
          const std::size_t e = static_cast<std::size_t>((i * R + j) * np + pi);
          std::memcpy(table[e].d, re, sizeof re);
          std::memcpy(table[entries + e].d, im, sizeof im);
        }
    cre = reinterpret_cast<const V*>(table.data());
    cim = reinterpret_cast<const V*>(table.data() + entries);
  }
  // With TL = 0 the kernel reads the matrix rows directly: the matrix index is the vector index.
  const __mmask8 lk = lane_mask(cs.mask & 3, cs.values & 3);
  const std::uint64_t hvals = cs.values & ~std::uint64_t{3};
  // The matrix's structure (dense_groups' Mode).
  bool real = true, parity = true;
  for (std::uint64_t r = 0; r < dim; ++r)
    for (std::uint64_t c = 0; c < dim; ++c) {
      const Amp e = m[r * dim + c];
      if (e.imag() != 0.0) real = false;
      if ((std::popcount(r ^ c) & 1) ? e.real() != 0.0 : e.imag() != 0.0) parity = false;
    }
  const int mode = real ? 1 : (parity ? 2 : 0);
  auto run = [&](auto hc, auto tc) {
    constexpr int HH = decltype(hc)::value, TT = decltype(tc)::value;
    if constexpr (HH + (TT == 0 ? 0 : (TT == 3 ? 2 : 1)) <= kMaxRegisterDense) {
      const std::uint64_t* o = off;
      auto go = [&](auto mc) {
        constexpr int MM = decltype(mc)::value;
        for_runs(n, hmask, hvals, par, [=](std::uint64_t s, std::uint64_t len) {
          dense_groups<HH, TT, MM>(a + s, len, o, cre, cim, m, lk);
        });
      };
      if (mode == 1)
        go(std::integral_constant<int, 1>{});
      else if (mode == 2)
        go(std::integral_constant<int, 2>{});
      else
        go(std::integral_constant<int, 0>{});
    }
  };
  auto by_h = [&](auto tc) {
    switch (h) {
      case 0: run(std::integral_constant<int, 0>{}, tc); break;
      case 1: run(std::integral_constant<int, 1>{}, tc); break;
      case 2: run(std::integral_constant<int, 2>{}, tc); break;
      case 3: run(std::integral_constant<int, 3>{}, tc); break;
      case 4: run(std::integral_constant<int, 4>{}, tc); break;
      default: run(std::integral_constant<int, 5>{}, tc); break;
    }
  };
  switch (tl) {
    case 0: by_h(std::integral_constant<int, 0>{}); break;
    case 1: by_h(std::integral_constant<int, 1>{}); break;
    case 2: by_h(std::integral_constant<int, 2>{}); break;
    default: by_h(std::integral_constant<int, 3>{}); break;
  }
}

#endif

}  // namespace

const char* simd_name() noexcept {
#if defined(QLASIM_AVX512)
  return "avx512";
#else
  return "scalar";
#endif
}

bool simd_compiled() noexcept {
#if defined(QLASIM_AVX512)
  return true;
#else
  return false;
#endif
}

ControlSet ControlSet::from(const std::vector<Control>& controls) noexcept {
  ControlSet cs;
  for (const auto& c : controls) {
    cs.mask |= bit(c.qubit);
    if (c.value) cs.values |= bit(c.qubit);
  }
  return cs;
}

BitPositions BitPositions::from_mask(std::uint64_t mask) noexcept {
  BitPositions b;
  b.mask = mask;
  while (mask) {
    b.pos[b.count++] = std::countr_zero(mask);
    mask &= mask - 1;
  }
  return b;
}

void apply_1q(Amp* a, int n, int t, const Amp m[4], ControlSet cs, const Parallel& parallel) {
  const Parallel par = parallel.for_work(cs.mask ? Work::Controlled : Work::OneQubit, n);
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) return avx_1q(a, n, t, m, cs, par);
#endif
  scalar_1q(a, n, t, m, cs, par);
}

void apply_basis_phase(Amp* a, int n, std::uint64_t mask, std::uint64_t values, Amp phase, const Parallel& parallel) {
  const Parallel par = parallel.for_work(Work::Diagonal, n);
  if (std::popcount(mask) == n) {  // one amplitude: constant time
    a[values] = mul(a[values], phase);
    return;
  }
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) return avx_phase(a, n, mask, values, phase, par);
#endif
  scalar_phase(a, n, mask, values, phase, par);
}

void apply_diagonal(Amp* a, int n, int t, Amp d0, Amp d1, ControlSet cs, const Parallel& parallel) {
  const Parallel par = parallel.for_work(Work::Diagonal, n);
  if (d0 == Amp(1.0, 0.0)) {
    apply_basis_phase(a, n, cs.mask | bit(t), cs.values | bit(t), d1, par);
    return;
  }
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) return avx_diagonal(a, n, t, d0, d1, cs, par);
#endif
  scalar_diagonal(a, n, t, d0, d1, cs, par);
}

void apply_x(Amp* a, int n, int t, ControlSet cs, const Parallel& parallel) {
  const Parallel par = parallel.for_work(cs.mask ? Work::Controlled : Work::OneQubit, n);
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) return avx_x(a, n, t, cs, par);
#endif
  scalar_x(a, n, t, cs, par);
}

void apply_swap(Amp* a, int n, int q0, int q1, ControlSet cs, const Parallel& parallel) {
  const Parallel par = parallel.for_work(Work::Swap, n);
  if (q0 > q1) std::swap(q0, q1);
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) return avx_swap(a, n, q0, q1, cs, par);
#endif
  scalar_swap(a, n, q0, q1, cs, par);
}

void apply_dense(Amp* a, int n, std::span<const int> targets, const Amp* m, ControlSet cs, const Parallel& parallel) {
  const Parallel par = parallel.for_work(Work::Dense, n);
  const int k = static_cast<int>(targets.size());
  const std::uint64_t dim = std::uint64_t{1} << k;
  std::uint64_t tmask = 0;
  std::vector<std::uint64_t> offsets(dim, 0);
  for (int j = 0; j < k; ++j) tmask |= bit(targets[static_cast<std::size_t>(j)]);
  for (std::uint64_t r = 0; r < dim; ++r)
    for (int j = 0; j < k; ++j)
      if ((r >> j) & 1U) offsets[r] |= bit(targets[static_cast<std::size_t>(j)]);
  const std::uint64_t* off = offsets.data();
#if defined(QLASIM_AVX512)
  if (use_simd(n, par) && k <= kMaxRegisterDense && k >= 1) return avx_dense_lanes(a, n, targets, m, cs, par);
  if (use_simd(n, par) && k <= 6 && ((cs.mask | tmask) & 3) == 0)
    return avx_dense(a, n, off, k, m, cs, tmask, par);
#endif
  for_each_chunk(std::uint64_t{1} << (n - std::popcount(cs.mask | tmask)), par,
                 [=](std::uint64_t begin, std::uint64_t end) {
                   const BitPositions fixed = BitPositions::from_mask(cs.mask | tmask);
                   std::vector<Amp> in(dim);
                   for (std::uint64_t i = begin; i < end; ++i) {
                     const std::uint64_t b = fixed.insert_zeros(i) | cs.values;
                     for (std::uint64_t r = 0; r < dim; ++r) in[r] = a[b | off[r]];
                     for (std::uint64_t r = 0; r < dim; ++r) {
                       Amp acc = 0.0;
                       const Amp* row = m + r * dim;
                       for (std::uint64_t c = 0; c < dim; ++c) acc += mul(row[c], in[c]);
                       a[b | off[r]] = acc;
                     }
                   }
                 });
}
void scale(Amp* a, int n, Amp factor, const Parallel& par) {
  apply_basis_phase(a, n, 0, 0, factor, par);
}

}  // namespace qlasim::kernels
