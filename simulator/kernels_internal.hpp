#pragma once
// Internal to the kernel files: kernels.cpp (one-qubit, diagonal, X, SWAP and dense kernels),
// kernels_sequence.cpp (register sequences) and kernels_phase.cpp (phase runs). Include it first
// in those files only: it turns on the AVX-512 helpers (simulator/avx512.hpp, QLASIM_AVX512) when
// the translation unit is built with AVX-512.
#include <complex>
#include <cstdint>

#include "simulator/kernels.hpp"

#if defined(__AVX512F__)
// GCC 12 reports the intrinsics' own _mm512_undefined_pd() placeholders as "may be used
// uninitialized" (a known false positive inside immintrin.h, not about these files).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#define QLASIM_AVX512 1
#include "simulator/avx512.hpp"
#endif

namespace qlasim::kernels::detail {

constexpr std::uint64_t bit(int q) noexcept { return std::uint64_t{1} << q; }

// Complex product without the NaN/Inf recovery call of std::complex's operator* (the kernels
// never see infinities: amplitudes and matrix entries are bounded).
inline Amp mul(Amp x, Amp y) noexcept {
  return {x.real() * y.real() - x.imag() * y.imag(), x.real() * y.imag() + x.imag() * y.real()};
}

// Whether the vector kernels run: built in, not switched off by Parallel::simd, and n >= 2 (one
// vector holds four amplitudes).
inline bool use_simd(int n, const Parallel& par) noexcept {
#if defined(QLASIM_AVX512)
  return par.simd && n >= 2;
#else
  (void)n;
  (void)par;
  return false;
#endif
}

}  // namespace qlasim::kernels::detail
