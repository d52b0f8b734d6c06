#include "simulator/product_state.hpp"

#include <algorithm>
#include <string>

#include "circuit/error.hpp"

namespace qlasim {

namespace {

// The loops below are unit-stride; GCC vectorises the reduction under `omp simd` (it may then
// reassociate the sum). Clang is not asked: its -Wpass-failed turns a loop it does not vectorise
// at -O2 into an error under -Werror (the fuzz build).
#if defined(__GNUC__) && !defined(__clang__)
#define QLASIM_SIMD_REDUCTION _Pragma("omp simd reduction(+ : a, b)")
#define QLASIM_SIMD _Pragma("omp simd")
#else
#define QLASIM_SIMD_REDUCTION
#define QLASIM_SIMD
#endif

// sum t[k] v[k] and sum r[k] v[k] over k < len.
void dot_two(const double* __restrict t, const double* __restrict r, const double* __restrict v, std::size_t len,
             double& st, double& sr) {
  double a = 0.0, b = 0.0;
  QLASIM_SIMD_REDUCTION
  for (std::size_t k = 0; k < len; ++k) {
    a += t[k] * v[k];
    b += r[k] * v[k];
  }
  st = a, sr = b;
}

// v[k] += x t[k] + y r[k] over k < len.
void add_two(double* __restrict v, const double* __restrict t, const double* __restrict r, double x, double y,
             std::size_t len) {
  QLASIM_SIMD
  for (std::size_t k = 0; k < len; ++k) v[k] += x * t[k] + y * r[k];
}

#undef QLASIM_SIMD_REDUCTION
#undef QLASIM_SIMD

// The loops run over blocks of 2^L amplitudes: a fixed threshold in indices is scaled to blocks.
Parallel block_policy(const Parallel& par, Work w, int n, int L) {
  Parallel bp = par.for_work(w, n);
  if (bp.threshold != 0 && bp.threshold != UINT64_MAX) bp.threshold = std::max<std::uint64_t>(bp.threshold >> L, 1);
  return bp;
}

}  // namespace

ProductState::ProductState(int num_qubits, std::span<const Amp> u) : n_(num_qubits), L_((num_qubits + 1) / 2) {
  if (n_ < 1 || n_ > StateVector::kMaxQubits || u.size() != 2 * static_cast<std::size_t>(n_))
    throw InvalidArgument("ProductState: " + std::to_string(u.size()) + " factors for " + std::to_string(n_) +
                          " qubits; allowed 2 per qubit, 1.." + std::to_string(StateVector::kMaxQubits) + " qubits");
  const auto table = [&](int from, int to) {
    std::vector<Amp> t{Amp(1.0, 0.0)};
    for (int q = from; q < to; ++q) {
      const Amp u0 = u[static_cast<std::size_t>(2 * q)], u1 = u[static_cast<std::size_t>(2 * q + 1)];
      const std::size_t half = t.size();
      t.resize(2 * half);
      for (std::size_t x = 0; x < half; ++x) {
        t[half + x] = t[x] * u1;
        t[x] *= u0;
      }
    }
    return t;
  };
  const std::vector<Amp> lo = table(0, L_);
  hi_ = table(L_, n_);
  t_.resize(2 * lo.size());
  r_.resize(2 * lo.size());
  for (std::size_t x = 0; x < lo.size(); ++x) {
    t_[2 * x] = lo[x].real(), t_[2 * x + 1] = lo[x].imag();
    r_[2 * x] = -lo[x].imag(), r_[2 * x + 1] = lo[x].real();
  }
}

Amp ProductState::overlap(const Amp* a, const Parallel& par) const {
  const std::uint64_t blocks = hi_.size();
  const std::size_t len = t_.size();
  std::vector<Amp> part(blocks);
  for_each_chunk(blocks, block_policy(par, Work::Reduction, n_, L_), [&](std::uint64_t begin, std::uint64_t end) {
    for (std::uint64_t y = begin; y < end; ++y) {
      double st = 0.0, sr = 0.0;
      dot_two(t_.data(), r_.data(), reinterpret_cast<const double*>(a + (y << L_)), len, st, sr);
      part[y] = std::conj(hi_[y]) * Amp(st, sr);
    }
  });
  Amp s(0.0, 0.0);
  for (const Amp& x : part) s += x;
  return s;
}

void ProductState::add_to(Amp* a, Amp w, const Parallel& par) const {
  const std::uint64_t blocks = hi_.size();
  const std::size_t len = t_.size();
  for_each_chunk(blocks, block_policy(par, Work::Elementwise, n_, L_), [&](std::uint64_t begin, std::uint64_t end) {
    for (std::uint64_t y = begin; y < end; ++y) {
      const Amp c = w * hi_[y];
      add_two(reinterpret_cast<double*>(a + (y << L_)), t_.data(), r_.data(), c.real(), c.imag(), len);
    }
  });
}

}  // namespace qlasim
