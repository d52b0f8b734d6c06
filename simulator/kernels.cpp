#include "simulator/kernels.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#include "circuit/error.hpp"

#if defined(__AVX512F__)
// GCC 12 reports the intrinsics' own _mm512_undefined_pd() placeholders as "may be used
// uninitialized" (a known false positive inside immintrin.h, not about this file).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#define QLASIM_AVX512 1
#include "simulator/avx512.hpp"
#endif

namespace qlasim::kernels {
namespace {

constexpr std::uint64_t bit(int q) noexcept { return std::uint64_t{1} << q; }

// Complex product without the NaN/Inf recovery call of std::complex's operator* (the kernels
// never see infinities: amplitudes and matrix entries are bounded).
inline Amp mul(Amp x, Amp y) noexcept {
  return {x.real() * y.real() - x.imag() * y.imag(), x.real() * y.imag() + x.imag() * y.real()};
}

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

bool is_real(const Amp m[4]) noexcept {
  return m[0].imag() == 0.0 && m[1].imag() == 0.0 && m[2].imag() == 0.0 && m[3].imag() == 0.0;
}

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

// A 2x2 matrix with real diagonal and imaginary off-diagonal entries (rx, and rx fused with
// other rotations about x): x0' = a x0 + i b x1 costs a multiply and an FMA per vector.
bool is_real_imag(const Amp m[4]) noexcept {
  return m[0].imag() == 0.0 && m[3].imag() == 0.0 && m[1].real() == 0.0 && m[2].real() == 0.0;
}
// i b x as b * (-x.im, x.re): the vector (-b, b, -b, b, ...) times swap_ri(x).
inline V isplat(double b) noexcept { return _mm512_set_pd(b, -b, b, -b, b, -b, b, -b); }
inline V imag_sign() noexcept { return _mm512_set_pd(1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0); }
// a x + i b y, with a as a real broadcast and ib as isplat(b) (or per lane, times imag_sign()).
inline V ri2(V a, V x, V ib, V y) noexcept { return _mm512_fmadd_pd(a, x, _mm512_mul_pd(ib, swap_ri(y))); }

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

// A sequence of one-qubit gates, each uncontrolled or with one control, on qubits 0, 1 and at most
// kMaxSequenceRows qubits >= 2 (targets and controls), in one pass: the 2^K vectors of a group
// (K = number of qubits >= 2) are loaded once, every gate is applied in registers, and they are
// stored once. An uncontrolled exact Hadamard is applied as the butterfly (a + b, a - b) and the
// 2^(-1/2) factors are applied once at the end. A control acts through a lane mask per vector of
// the group (kr): empty in the vectors where a control on a row fails, the lanes where it holds for
// a control on qubit 0 or 1; elsewhere the old value is kept. X (type 6) only moves amplitudes, a
// diagonal diag(1, d) (type 7, d = -1: type 8) touches only the |1> member, and a SWAP of two rows
// relabels them (avx_sequence).
//
// An x rotation, a [[c, -is], [-is, c]] (rx, and products of rx), is applied with its larger
// entry factored out into the same end-of-pass scale: as x + i t y (t = -s / c, type 4) when
// |c| >= |s|, else as u x + i y (u = c / -s, type 5). Each member then costs one FMA and one
// permute instead of a multiply, an FMA and a permute, and no factor exceeds 1 in magnitude.
struct SeqGate {
  int where;  // 0, 1: lane gate on qubit 0 / 1; 2 + h: gate on the h-th qubit >= 2
  int type;   // 0 complex, 1 real, 2 butterfly, 3 real diagonal and imaginary off-diagonal (c[1], c[2].im
              // as isplat), 4 x rotation as x + i t y (c[1].im = isplat(t)), 5 as u x + i y (c[0].re = u),
              // 6 X, 7 diag(1, d) (row gates: c[3] = d; lane gates: c[0] = the lane factors), 8 diag(1, -1)
  int crow = 0, cval = 0;  // a control on a row: the group index bit, and its required value (0 or crow)
  int mode = 0;            // 0: types 0-5 uncontrolled (seq_row, seq_lane); 1: types 6-8 uncontrolled; 2: controlled
  __mmask8 kr[16] = {};    // controlled: the lanes where the gate acts in vector r of the group (lanes, or none)
  __mmask8 lanes = 0xFF;   // a control on qubit 0 or 1: the double lanes where it holds
  CV c[4];                 // lane gates: self, other; row gates: m00, m01, m10, m11
};
// x + i t y with it as isplat(t) (or per lane, times imag_sign()); u x + i y. Both take ys, the
// partner y with real and imaginary parts swapped.
inline V x_rot_t(V x, V it, V ys) noexcept { return _mm512_fmadd_pd(it, ys, x); }
inline V x_rot_u(V u, V x, V ys) noexcept { return _mm512_fmaddsub_pd(u, x, ys); }

// Ty is the gate's type, Ctl whether the gate has a control: both compile-time, and a control acts
// through the per-vector lane mask kr[r] (empty where a row control fails), so the unrolled loop
// is straight-line code (with a run-time test per vector in it the compiler no longer kept the
// group in registers: a sequence ran up to 1.6 times slower).
template <int R, int H, int Ty, bool Ctl>
[[gnu::always_inline]] inline void seq_row_kind(V* v, const SeqGate& q) noexcept {
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    if (r & H) continue;
    const __mmask8 k = Ctl ? q.kr[r] : q.lanes;
    const V x = v[r], y = v[r | H];
    if constexpr (Ty == 6 && !Ctl) {
      v[r] = y;  // register moves only
      v[r | H] = x;
    } else if constexpr (Ty == 6) {
      v[r] = _mm512_mask_blend_pd(k, x, y);
      v[r | H] = _mm512_mask_blend_pd(k, y, x);
    } else if constexpr (Ty == 7) {
      v[r | H] = cmul_masked(k, q.c[3], y);
    } else if constexpr (Ty == 8) {
      v[r | H] = _mm512_mask_sub_pd(y, k, _mm512_setzero_pd(), y);
    } else {
      V nx, ny;
      if constexpr (Ty == 2) {
        nx = _mm512_add_pd(x, y);
        ny = _mm512_sub_pd(x, y);
      } else if constexpr (Ty == 4) {
        nx = x_rot_t(x, q.c[1].im, swap_ri(y));
        ny = x_rot_t(y, q.c[1].im, swap_ri(x));
      } else if constexpr (Ty == 5) {
        nx = x_rot_u(q.c[0].re, x, swap_ri(y));
        ny = x_rot_u(q.c[0].re, y, swap_ri(x));
      } else if constexpr (Ty == 1) {
        nx = rmul2(q.c[0].re, x, q.c[1].re, y);
        ny = rmul2(q.c[2].re, x, q.c[3].re, y);
      } else if constexpr (Ty == 3) {
        nx = ri2(q.c[0].re, x, q.c[1].im, y);
        ny = ri2(q.c[3].re, y, q.c[2].im, x);
      } else {
        nx = cmul2(q.c[0], x, q.c[1], y);
        ny = cmul2(q.c[2], x, q.c[3], y);
      }
      v[r] = Ctl ? _mm512_mask_blend_pd(k, x, nx) : nx;
      v[r | H] = Ctl ? _mm512_mask_blend_pd(k, y, ny) : ny;
    }
  }
}

template <int R, int T, int Ty, bool Ctl>
[[gnu::always_inline]] inline void seq_lane_kind(V* v, const SeqGate& q) noexcept {
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    const __mmask8 k = Ctl ? q.kr[r] : q.lanes;
    const V x = v[r];
    if constexpr (Ty == 4 || Ty == 5) {
      const V ys = partner_swapped(x, T);
      v[r] = Ty == 4 ? x_rot_t(x, q.c[1].im, ys) : x_rot_u(q.c[0].re, x, ys);
    } else if constexpr (Ty == 7) {
      v[r] = cmul_masked(k, q.c[0], x);
    } else if constexpr (Ty == 8) {
      v[r] = _mm512_mask_mul_pd(x, k, q.c[0].re, x);
    } else {
      const V y = partner(x, T);
      const V nx = Ty == 6   ? y
                   : Ty == 0 ? cmul2(q.c[0], x, q.c[1], y)
                   : Ty == 3 ? ri2(q.c[0].re, x, q.c[1].im, y)
                             : rmul2(q.c[0].re, x, q.c[1].re, y);
      v[r] = Ctl ? _mm512_mask_blend_pd(k, x, nx) : nx;
    }
  }
}

// One gate of a sequence with a control, an X or a diag(1, d) on the register group, H (a row's
// group bit) or T (a lane qubit) compile-time so every v[] index is a constant and the group stays
// in registers. The two switches are written out: one dispatcher calling a generic lambda per type
// made these sequences 1.15-1.2 times slower in cache.
template <int R, int H, bool Ctl>
[[gnu::always_inline]] inline void seq_row_typed(V* v, const SeqGate& q) noexcept {
  switch (q.type) {
    case 1: return seq_row_kind<R, H, 1, Ctl>(v, q);
    case 2: return seq_row_kind<R, H, 2, Ctl>(v, q);
    case 3: return seq_row_kind<R, H, 3, Ctl>(v, q);
    case 4: return seq_row_kind<R, H, 4, Ctl>(v, q);
    case 5: return seq_row_kind<R, H, 5, Ctl>(v, q);
    case 6: return seq_row_kind<R, H, 6, Ctl>(v, q);
    case 7: return seq_row_kind<R, H, 7, Ctl>(v, q);
    case 8: return seq_row_kind<R, H, 8, Ctl>(v, q);
    default: return seq_row_kind<R, H, 0, Ctl>(v, q);
  }
}

template <int R, int T, bool Ctl>
[[gnu::always_inline]] inline void seq_lane_typed(V* v, const SeqGate& q) noexcept {
  switch (q.type) {
    case 1: return seq_lane_kind<R, T, 1, Ctl>(v, q);
    case 3: return seq_lane_kind<R, T, 3, Ctl>(v, q);
    case 4: return seq_lane_kind<R, T, 4, Ctl>(v, q);
    case 5: return seq_lane_kind<R, T, 5, Ctl>(v, q);
    case 6: return seq_lane_kind<R, T, 6, Ctl>(v, q);
    case 7: return seq_lane_kind<R, T, 7, Ctl>(v, q);
    case 8: return seq_lane_kind<R, T, 8, Ctl>(v, q);
    default: return seq_lane_kind<R, T, 0, Ctl>(v, q);
  }
}

// One gate of a sequence of types 0-5 only, none controlled: the loops as they were before the
// other types came (the same gates through seq_row_typed ran 1.15-1.2 times slower). R and H are
// compile-time so every v[] index is a constant and the group stays in registers.
template <int R, int H>
inline void seq_row(V* v, const SeqGate& q) noexcept {
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    if (r & H) continue;
    const V x = v[r], y = v[r | H];
    if (q.type == 2) {
      v[r] = _mm512_add_pd(x, y);
      v[r | H] = _mm512_sub_pd(x, y);
    } else if (q.type == 4) {
      v[r] = x_rot_t(x, q.c[1].im, swap_ri(y));
      v[r | H] = x_rot_t(y, q.c[1].im, swap_ri(x));
    } else if (q.type == 5) {
      v[r] = x_rot_u(q.c[0].re, x, swap_ri(y));
      v[r | H] = x_rot_u(q.c[0].re, y, swap_ri(x));
    } else if (q.type == 1) {
      v[r] = rmul2(q.c[0].re, x, q.c[1].re, y);
      v[r | H] = rmul2(q.c[2].re, x, q.c[3].re, y);
    } else if (q.type == 3) {
      v[r] = ri2(q.c[0].re, x, q.c[1].im, y);
      v[r | H] = ri2(q.c[3].re, y, q.c[2].im, x);
    } else {
      v[r] = cmul2(q.c[0], x, q.c[1], y);
      v[r | H] = cmul2(q.c[2], x, q.c[3], y);
    }
  }
}

template <int R, int T>
inline void seq_lane(V* v, const SeqGate& q) noexcept {
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    const V x = v[r];
    if (q.type == 4 || q.type == 5) {
      const V ys = partner_swapped(x, T);
      v[r] = q.type == 4 ? x_rot_t(x, q.c[1].im, ys) : x_rot_u(q.c[0].re, x, ys);
      continue;
    }
    const V y = partner(x, T);
    v[r] = q.type == 0   ? cmul2(q.c[0], x, q.c[1], y)
           : q.type == 3 ? ri2(q.c[0].re, x, q.c[1].im, y)
                         : rmul2(q.c[0].re, x, q.c[1].re, y);
  }
}

// A gate of a sequence that has controlled gates or gates of types 6-8: each gate through the loop
// its mode needs (uncontrolled gates of types 0-5 keep the plain loops, with no control tests).
template <int R, int H>
[[gnu::always_inline]] inline void seq_row_ext(V* v, const SeqGate& q) noexcept {
  if (q.mode == 0) seq_row<R, H>(v, q);
  else if (q.mode == 1) seq_row_typed<R, H, false>(v, q);
  else seq_row_typed<R, H, true>(v, q);
}
template <int R, int T>
[[gnu::always_inline]] inline void seq_lane_ext(V* v, const SeqGate& q) noexcept {
  if (q.mode == 0) seq_lane<R, T>(v, q);
  else if (q.mode == 1) seq_lane_typed<R, T, false>(v, q);
  else seq_lane_typed<R, T, true>(v, q);
}

// The groups (2^K vectors each, the row bits varying) with amplitude indices [begin, end) of the
// space without the row bits, U neighbouring groups at a time: the gates' dispatch is shared by
// U * 2^K vectors (a sequence with one or two rows would otherwise pay it per two or four vectors),
// and each group's base is found by inserting the row bits, so rows on qubits 2 and 3 cost no
// loop step per group either. Loads go through off, stores through out (the rows' map after the
// sequence's SWAPs). Ext: some gate has a control or is of type 6-8.
template <int K, int U, bool Ext>
void seq_groups(Amp* a, std::uint64_t begin, std::uint64_t end, const BitPositions& row_bits, const std::uint64_t* off,
                const std::uint64_t* out, const SeqGate* g, int ng, V scale, bool scaled) noexcept {
  constexpr int R = 1 << K, N = R * U;
  const BitPositions rb = row_bits;
  for (std::uint64_t i = begin; i < end; i += 4 * U) {
    Amp* base[U];
#pragma GCC unroll 16
    for (int u = 0; u < U; ++u) base[u] = a + rb.insert_zeros(i + 4 * static_cast<std::uint64_t>(u));
    V v[N];
#pragma GCC unroll 16
    for (int x = 0; x < N; ++x) v[x] = load(base[x / R] + off[x % R]);
    for (int gi = 0; gi < ng; ++gi) {
      const SeqGate& q = g[gi];
      switch (q.where) {
        case 0: Ext ? seq_lane_ext<N, 0>(v, q) : seq_lane<N, 0>(v, q); break;
        case 1: Ext ? seq_lane_ext<N, 1>(v, q) : seq_lane<N, 1>(v, q); break;
        case 2: if constexpr (K >= 1) Ext ? seq_row_ext<N, 1>(v, q) : seq_row<N, 1>(v, q); break;
        case 3: if constexpr (K >= 2) Ext ? seq_row_ext<N, 2>(v, q) : seq_row<N, 2>(v, q); break;
        case 4: if constexpr (K >= 3) Ext ? seq_row_ext<N, 4>(v, q) : seq_row<N, 4>(v, q); break;
        default: if constexpr (K >= 4) Ext ? seq_row_ext<N, 8>(v, q) : seq_row<N, 8>(v, q); break;
      }
    }
#pragma GCC unroll 16
    for (int x = 0; x < N; ++x) store(base[x / R] + out[x % R], scaled ? _mm512_mul_pd(v[x], scale) : v[x]);
  }
}

void avx_sequence(Amp* a, int n, std::span<const int> qubits, const Amp* m, const std::uint64_t* controls,
                  const Parallel& par) {
  // rows[h]: the qubit row h of a group holds when loaded; row_now[q]: the row that holds qubit q
  // now. A SWAP of two rows only exchanges their row_now (the gates after it address the other
  // row) and the group is stored through the final map: no instruction at all.
  std::vector<int> rows;
  int row_now[64];
  std::fill(std::begin(row_now), std::end(row_now), -1);
  auto row_of = [&rows, &row_now](int q) {
    if (row_now[q] < 0) row_now[q] = static_cast<int>(rows.size()), rows.push_back(q);
    return row_now[q];
  };
  std::vector<SeqGate> g;
  g.reserve(qubits.size());
  const double r2 = 0.70710678118654752440;
  double scale = 1.0;
  for (std::size_t i = 0; i < qubits.size(); ++i) {
    const int q = qubits[i];
    const Amp* mm = m + 4 * i;
    const std::uint64_t cmask = controls ? controls[2 * i] : 0, cvals = controls ? controls[2 * i + 1] : 0;
    if (cvals == kSequenceSwap) {
      const int other = std::countr_zero(cmask);
      row_of(q);
      row_of(other);
      std::swap(row_now[q], row_now[other]);
      continue;
    }
    SeqGate& sg = g.emplace_back();
    if (cmask) {
      const int cq = std::countr_zero(cmask);
      if (cq < 2) {
        sg.lanes = lane_mask(cmask, cvals);
      } else {
        sg.crow = 1 << row_of(cq);
        sg.cval = cvals ? sg.crow : 0;
      }
    }
    const bool real = is_real(mm);
    const bool ri = !real && is_real_imag(mm);
    sg.type = real ? 1 : (ri ? 3 : 0);
    const bool is_x = mm[0] == 0.0 && mm[1] == 1.0 && mm[2] == 1.0 && mm[3] == 0.0;
    const bool one_diag = mm[0] == 1.0 && mm[1] == 0.0 && mm[2] == 0.0;
    // An x rotation: the factor out (c or -s) joins the scale, the gate keeps t = -s / c or u = c / -s.
    // Only uncontrolled: the scale applies to every amplitude.
    const bool x_rotation = !cmask && ri && mm[0] == mm[3] && mm[1] == mm[2];
    const double cr = mm[0].real(), si = mm[1].imag();
    const bool by_c = std::abs(cr) >= std::abs(si);
    if (is_x) {
      sg.type = 6;
    } else if (one_diag) {
      sg.type = mm[3] == -1.0 ? 8 : 7;
    } else if (x_rotation) {
      sg.type = by_c ? 4 : 5;
      scale *= by_c ? cr : si;
    }
    if (q < 2) {
      sg.where = q;
      Amp self[4], other[4];
      for (unsigned l = 0; l < 4; ++l) {
        const bool one = (l >> q) & 1U;
        self[l] = one ? mm[3] : mm[0];
        other[l] = one ? mm[2] : mm[1];
      }
      sg.c[0] = lanes(self);
      sg.c[1] = lanes(other);
      if (ri) sg.c[1].im = _mm512_mul_pd(sg.c[1].im, imag_sign());
      if (sg.type == 4) sg.c[1].im = isplat(si / cr);
      if (sg.type == 5) sg.c[0].re = _mm512_set1_pd(cr / si);
      continue;
    }
    sg.where = 2 + row_of(q);
    auto near = [](Amp x, double y) { return std::abs(x.real() - y) < 4e-16 && x.imag() == 0.0; };
    if (!cmask && near(mm[0], r2) && near(mm[1], r2) && near(mm[2], r2) && near(mm[3], -r2)) {
      sg.type = 2;
      scale *= r2;
    }
    for (int e = 0; e < 4; ++e) sg.c[e] = splat(mm[e]);
    if (ri) sg.c[1].im = isplat(mm[1].imag()), sg.c[2].im = isplat(mm[2].imag());
    if (sg.type == 4) sg.c[1].im = isplat(si / cr);
    if (sg.type == 5) sg.c[0].re = _mm512_set1_pd(cr / si);
  }
  // The butterflies' and x rotations' factors: folded into the coefficients of an uncontrolled
  // gate that multiplies anyway (the sequence is linear, a scalar commutes with every gate), else
  // one multiply per vector at the store.
  for (SeqGate& sg : g) {
    if (scale == 1.0) break;
    if (sg.type == 2 || sg.type >= 4 || sg.crow || sg.lanes != 0xFF) continue;
    for (auto& c : sg.c) c = {_mm512_mul_pd(c.re, _mm512_set1_pd(scale)), _mm512_mul_pd(c.im, _mm512_set1_pd(scale))};
    scale = 1.0;
  }
  const int K = static_cast<int>(rows.size());
  const int ng = static_cast<int>(g.size());
  std::uint64_t rowmask = 0, off[16] = {}, out[16] = {}, held[4] = {};
  for (int q : rows) rowmask |= bit(q), held[row_now[q]] = bit(q);
  for (int r = 0; r < (1 << K); ++r)
    for (int h = 0; h < K; ++h)
      if ((r >> h) & 1) off[r] |= bit(rows[static_cast<std::size_t>(h)]), out[r] |= held[h];
  const V sv = _mm512_set1_pd(scale);
  const bool scaled = scale != 1.0;
  const SeqGate* gp = g.data();
  for (SeqGate& sg : g) {
    sg.mode = (sg.crow || sg.lanes != 0xFF) ? 2 : (sg.type >= 6 ? 1 : 0);
    for (int x = 0; x < 16; ++x) sg.kr[x] = (x & sg.crow) == sg.cval ? sg.lanes : __mmask8{0};
  }
  const bool ext = std::any_of(g.begin(), g.end(), [](const SeqGate& sg) { return sg.mode != 0; });
  const BitPositions row_bits = BitPositions::from_mask(rowmask);
  const std::uint64_t count = std::uint64_t{1} << (n - K);
  auto run = [&](auto kc) {
    constexpr int KK = decltype(kc)::value;
    constexpr int UU = KK >= 3 ? 1 : 16 >> KK;
    auto go = [&](auto uc, auto ec) {
      constexpr int U = decltype(uc)::value;
      constexpr bool E = decltype(ec)::value;
      for_each_chunk_aligned(count, 4 * U, par, [=, &off, &out, &row_bits](std::uint64_t begin, std::uint64_t end) {
        seq_groups<KK, U, E>(a, begin, end, row_bits, off, out, gp, ng, sv, scaled);
      });
    };
    // U groups at a time need 4 U amplitudes outside the rows (n >= 6 has them).
    const bool wide = count >= 4 * static_cast<std::uint64_t>(UU);
    if (wide && ext) go(std::integral_constant<int, UU>{}, std::true_type{});
    else if (wide) go(std::integral_constant<int, UU>{}, std::false_type{});
    else if (ext) go(std::integral_constant<int, 1>{}, std::true_type{});
    else go(std::integral_constant<int, 1>{}, std::false_type{});
  };
  switch (K) {
    case 0: run(std::integral_constant<int, 0>{}); break;
    case 1: run(std::integral_constant<int, 1>{}); break;
    case 2: run(std::integral_constant<int, 2>{}); break;
    case 3: run(std::integral_constant<int, 3>{}); break;
    default: run(std::integral_constant<int, 4>{}); break;
  }
}
#endif

bool use_simd(int n, const Parallel& par) noexcept {
#if defined(QLASIM_AVX512)
  return par.simd && n >= 2;
#else
  (void)n;
  (void)par;
  return false;
#endif
}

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

void apply_sequence(Amp* a, int n, std::span<const int> qubits, const Amp* matrices, const Parallel& parallel,
                    std::span<const std::uint64_t> controls) {
  if (!controls.empty() && controls.size() != 2 * qubits.size())
    throw InvalidArgument("apply_sequence: controls has " + std::to_string(controls.size()) +
                          " entries; allowed: none or 2 per gate (" + std::to_string(2 * qubits.size()) + ")");
  for (std::size_t i = 0; i < controls.size(); i += 2)
    if (controls[i + 1] == kSequenceSwap && (std::popcount(controls[i]) != 1 || controls[i] == bit(qubits[i / 2])))
      throw InvalidArgument("apply_sequence: gate " + std::to_string(i / 2) +
                            " is a SWAP whose mask does not name one other qubit");
  const std::uint64_t* cs = controls.empty() ? nullptr : controls.data();
  const Parallel par = parallel.for_work(Work::Dense, n);
#if defined(QLASIM_AVX512)
  if (use_simd(n, par)) {
    std::uint64_t high = 0;
    bool fits = true;  // one control at most; swaps between qubits >= 2 only
    for (std::size_t i = 0; i < qubits.size(); ++i) {
      if (qubits[i] >= 2) high |= bit(qubits[i]);
      if (!cs) continue;
      high |= cs[2 * i] & ~std::uint64_t{3};
      fits = fits && std::popcount(cs[2 * i]) <= 1 &&
             (cs[2 * i + 1] != kSequenceSwap || (qubits[i] >= 2 && (cs[2 * i] & 3) == 0));
    }
    if (std::popcount(high) <= kMaxSequenceRows && fits) return avx_sequence(a, n, qubits, matrices, cs, par);
  }
#endif
  for (std::size_t i = 0; i < qubits.size(); ++i) {
    if (cs && cs[2 * i + 1] == kSequenceSwap)
      apply_swap(a, n, qubits[i], std::countr_zero(cs[2 * i]), ControlSet{}, par);
    else
      apply_1q(a, n, qubits[i], matrices + 4 * i, cs ? ControlSet{cs[2 * i], cs[2 * i + 1]} : ControlSet{}, par);
  }
}

namespace {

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

void scale(Amp* a, int n, Amp factor, const Parallel& par) {
  apply_basis_phase(a, n, 0, 0, factor, par);
}

}  // namespace qlasim::kernels
