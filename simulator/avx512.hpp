#pragma once
// AVX-512 helpers shared by the kernels (kernels*.cpp) and the tiny-register programs
// (compiled.cpp). Internal: include only where __AVX512F__ is defined, after <immintrin.h>.
//
// One __m512d holds 4 interleaved complex amplitudes (re, im, re, im, ...): complex lane l is
// doubles 2l and 2l + 1, the amplitude whose low two index bits are l.
#include <immintrin.h>

#include <complex>
#include <cstdint>

namespace qlasim::avx512 {

using Amp = std::complex<double>;
using V = __m512d;

inline V load(const Amp* p) noexcept { return _mm512_loadu_pd(reinterpret_cast<const double*>(p)); }
inline void store(Amp* p, V v) noexcept { _mm512_storeu_pd(reinterpret_cast<double*>(p), v); }
inline V swap_ri(V v) noexcept { return _mm512_permute_pd(v, 0x55); }
// Partner of each lane for a target on qubit 0 (lanes 0<->1, 2<->3) or qubit 1 (0<->2, 1<->3).
inline V partner(V v, int t) noexcept {
  return t == 0 ? _mm512_permutex_pd(v, 0x4E) : _mm512_shuffle_f64x2(v, v, 0x4E);
}
// partner(v, t) with real and imaginary parts swapped, in one permute.
inline V partner_swapped(V v, int t) noexcept {
  return t == 0 ? _mm512_permutex_pd(v, 0x1B) : _mm512_permutexvar_pd(_mm512_set_epi64(2, 3, 0, 1, 6, 7, 4, 5), v);
}
// Lanes 1 and 2 trade places (SWAP of qubits 0 and 1).
inline V swap_lanes12(V v) noexcept { return _mm512_permutexvar_pd(_mm512_set_epi64(7, 6, 3, 2, 5, 4, 1, 0), v); }

// Complex coefficients per lane, as separate real and imaginary broadcasts.
struct CV {
  V re, im;
};
inline CV splat(Amp c) noexcept { return {_mm512_set1_pd(c.real()), _mm512_set1_pd(c.imag())}; }
// c[l] for lane l = 0..3.
inline CV lanes(const Amp c[4]) noexcept {
  return {_mm512_set_pd(c[3].real(), c[3].real(), c[2].real(), c[2].real(), c[1].real(), c[1].real(), c[0].real(),
                        c[0].real()),
          _mm512_set_pd(c[3].imag(), c[3].imag(), c[2].imag(), c[2].imag(), c[1].imag(), c[1].imag(), c[0].imag(),
                        c[0].imag())};
}
// c * x + d * y
inline V cmul2(CV c, V x, CV d, V y) noexcept {
  const V re = _mm512_fmadd_pd(c.re, x, _mm512_mul_pd(d.re, y));
  const V im = _mm512_fmadd_pd(c.im, swap_ri(x), _mm512_mul_pd(d.im, swap_ri(y)));
  return _mm512_fmaddsub_pd(_mm512_set1_pd(1.0), re, im);
}
// c * x in the lanes of k, x elsewhere (the merge is part of the last FMA, not a separate blend).
inline V cmul_masked(__mmask8 k, CV c, V x) noexcept {
  return _mm512_mask_fmaddsub_pd(x, k, c.re, _mm512_mul_pd(c.im, swap_ri(x)));
}
inline V rmul2(V c, V x, V d, V y) noexcept { return _mm512_fmadd_pd(c, x, _mm512_mul_pd(d, y)); }

// Double-lane mask (8 bits) of the complex lanes l = 0..3 with (l & mask) == values.
inline __mmask8 lane_mask(std::uint64_t mask, std::uint64_t values) noexcept {
  unsigned m = 0;
  for (unsigned l = 0; l < 4; ++l)
    if ((l & mask) == values) m |= 3U << (2 * l);
  return static_cast<__mmask8>(m);
}

// A 2x2 matrix (row-major) with real entries.
inline bool is_real(const Amp m[4]) noexcept {
  return m[0].imag() == 0.0 && m[1].imag() == 0.0 && m[2].imag() == 0.0 && m[3].imag() == 0.0;
}
// A 2x2 matrix with real diagonal and imaginary off-diagonal entries (rx, and rx fused with
// other rotations about x): x0' = a x0 + i b x1 costs a multiply and an FMA per vector.
inline bool is_real_imag(const Amp m[4]) noexcept {
  return m[0].imag() == 0.0 && m[3].imag() == 0.0 && m[1].real() == 0.0 && m[2].real() == 0.0;
}
// i b x as b * (-x.im, x.re): the vector (-b, b, -b, b, ...) times swap_ri(x).
inline V isplat(double b) noexcept { return _mm512_set_pd(b, -b, b, -b, b, -b, b, -b); }
inline V imag_sign() noexcept { return _mm512_set_pd(1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0); }
// a x + i b y, with a as a real broadcast and ib as isplat(b) (or per lane, times imag_sign()).
inline V ri2(V a, V x, V ib, V y) noexcept { return _mm512_fmadd_pd(a, x, _mm512_mul_pd(ib, swap_ri(y))); }

}  // namespace qlasim::avx512
