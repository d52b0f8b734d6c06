#include "simulator/compiled.hpp"

#include <bit>
#include <cstring>
#include <string>

#include "circuit/error.hpp"
#include "simulator/plan.hpp"
#if defined(__AVX512F__)
#include "simulator/avx512.hpp"
#endif
#include "simulator/state_vector.hpp"

namespace qlasim {
namespace {

using Op = CompiledCircuit::Op;
using PKind = plan_detail::Op::Kind;

enum : std::uint8_t { kMatrix, kReal, kDiagonal, kPhase, kPhaseOne, kNegateOne, kX, kSwap, kDense };

// Insert a zero bit at position t of j.
constexpr std::uint32_t insert_zero(std::uint32_t j, std::uint32_t tb) noexcept {
  return ((j & ~(tb - 1)) << 1) | (j & (tb - 1));
}

// Swaps amplitudes i and j of the interleaved (re, im) array a.
inline void swap_amplitudes(double* a, std::uint32_t i, std::uint32_t j) noexcept {
  const double xr = a[2 * i], xi = a[2 * i + 1];
  a[2 * i] = a[2 * j];
  a[2 * i + 1] = a[2 * j + 1];
  a[2 * j] = xr;
  a[2 * j + 1] = xi;
}

// One-qubit kernels with the qubit count and the target fixed at compile time: every index is a
// constant, the loops unroll, and only the control test remains at run time.
template <int N, int T>
inline void real_1q(const Op& op, double* a) noexcept {
  constexpr std::uint32_t D = 1U << N, tb = 1U << T;
  const double m0 = op.m[0], m1 = op.m[1], m2 = op.m[2], m3 = op.m[3];
  for (std::uint32_t j = 0; j < D / 2; ++j) {
    const std::uint32_t i0 = insert_zero(j, tb), i1 = i0 | tb;
    if ((i0 & op.cmask) != op.cvals) continue;
    const double xr = a[2 * i0], xi = a[2 * i0 + 1], yr = a[2 * i1], yi = a[2 * i1 + 1];
    a[2 * i0] = m0 * xr + m1 * yr;
    a[2 * i0 + 1] = m0 * xi + m1 * yi;
    a[2 * i1] = m2 * xr + m3 * yr;
    a[2 * i1 + 1] = m2 * xi + m3 * yi;
  }
}

template <int N, int T>
inline void x_1q(const Op& op, double* a) noexcept {
  constexpr std::uint32_t D = 1U << N, tb = 1U << T;
  for (std::uint32_t j = 0; j < D / 2; ++j) {
    const std::uint32_t i0 = insert_zero(j, tb), i1 = i0 | tb;
    if ((i0 & op.cmask) != op.cvals) continue;
    const double xr = a[2 * i0], xi = a[2 * i0 + 1];
    a[2 * i0] = a[2 * i1];
    a[2 * i0 + 1] = a[2 * i1 + 1];
    a[2 * i1] = xr;
    a[2 * i1 + 1] = xi;
  }
}

// Calls F<N, t>(op, a) for the op's target t (N <= 5).
#define QLASIM_BY_TARGET(F)                        \
  switch (op.t0) {                                 \
    case 0: F<N, 0>(op, a); break;                 \
    case 1: if constexpr (N > 1) F<N, 1>(op, a); break; \
    case 2: if constexpr (N > 2) F<N, 2>(op, a); break; \
    case 3: if constexpr (N > 3) F<N, 3>(op, a); break; \
    default: if constexpr (N > 4) F<N, 4>(op, a); break; \
  }

// One op of the program on the 2^N amplitudes at `amps` (the portable path).
template <int N>
inline void apply_one(const Op& op, const std::complex<double>* dense, std::complex<double>* amps) noexcept {
  constexpr std::uint32_t D = 1U << N;
  double* a = reinterpret_cast<double*>(amps);
  {
    const std::uint32_t cm = op.cmask, cv = op.cvals;
    if constexpr (N >= 1 && N <= 5) {
      if (op.kind == kReal) {
        QLASIM_BY_TARGET(real_1q)
        return;
      }
      if (op.kind == kX) {
        QLASIM_BY_TARGET(x_1q)
        return;
      }
    }
    switch (op.kind) {
      case kReal: {
        const std::uint32_t tb = 1U << op.t0;
        const double m0 = op.m[0], m1 = op.m[1], m2 = op.m[2], m3 = op.m[3];
        for (std::uint32_t j = 0; j < D / 2; ++j) {
          const std::uint32_t i0 = insert_zero(j, tb), i1 = i0 | tb;
          if ((i0 & cm) != cv) continue;
          const double xr = a[2 * i0], xi = a[2 * i0 + 1], yr = a[2 * i1], yi = a[2 * i1 + 1];
          a[2 * i0] = m0 * xr + m1 * yr;
          a[2 * i0 + 1] = m0 * xi + m1 * yi;
          a[2 * i1] = m2 * xr + m3 * yr;
          a[2 * i1 + 1] = m2 * xi + m3 * yi;
        }
        break;
      }
      case kMatrix: {
        const std::uint32_t tb = 1U << op.t0;
        const double* m = op.m;
        for (std::uint32_t j = 0; j < D / 2; ++j) {
          const std::uint32_t i0 = insert_zero(j, tb), i1 = i0 | tb;
          if ((i0 & cm) != cv) continue;
          const double xr = a[2 * i0], xi = a[2 * i0 + 1], yr = a[2 * i1], yi = a[2 * i1 + 1];
          a[2 * i0] = m[0] * xr - m[1] * xi + m[2] * yr - m[3] * yi;
          a[2 * i0 + 1] = m[0] * xi + m[1] * xr + m[2] * yi + m[3] * yr;
          a[2 * i1] = m[4] * xr - m[5] * xi + m[6] * yr - m[7] * yi;
          a[2 * i1 + 1] = m[4] * xi + m[5] * xr + m[6] * yi + m[7] * yr;
        }
        break;
      }
      case kDiagonal: {
        const std::uint32_t tb = 1U << op.t0;
        for (std::uint32_t i = 0; i < D; ++i) {
          if ((i & cm) != cv) continue;
          const double* d = (i & tb) ? op.m + 2 : op.m;
          const double xr = a[2 * i], xi = a[2 * i + 1];
          a[2 * i] = d[0] * xr - d[1] * xi;
          a[2 * i + 1] = d[0] * xi + d[1] * xr;
        }
        break;
      }
      case kPhase: {
        for (std::uint32_t i = 0; i < D; ++i) {
          if ((i & cm) != cv) continue;
          const double xr = a[2 * i], xi = a[2 * i + 1];
          a[2 * i] = op.m[0] * xr - op.m[1] * xi;
          a[2 * i + 1] = op.m[0] * xi + op.m[1] * xr;
        }
        break;
      }
      case kPhaseOne: {
        const double xr = a[2 * cv], xi = a[2 * cv + 1];
        a[2 * cv] = op.m[0] * xr - op.m[1] * xi;
        a[2 * cv + 1] = op.m[0] * xi + op.m[1] * xr;
        break;
      }
      case kNegateOne:
        a[2 * cv] = -a[2 * cv];
        a[2 * cv + 1] = -a[2 * cv + 1];
        break;
      case kX: {
        const std::uint32_t tb = 1U << op.t0;
        for (std::uint32_t j = 0; j < D / 2; ++j) {
          const std::uint32_t i0 = insert_zero(j, tb), i1 = i0 | tb;
          if ((i0 & cm) != cv) continue;
          swap_amplitudes(a, i0, i1);
        }
        break;
      }
      case kSwap: {
        const std::uint32_t b0 = 1U << op.t0, b1 = 1U << op.t1;
        for (std::uint32_t i = 0; i < D; ++i) {
          if ((i & (cm | b0 | b1)) != (cv | b0)) continue;
          swap_amplitudes(a, i, i ^ b0 ^ b1);
        }
        break;
      }
      case kDense: {
        const int kq = op.dense_k;
        const std::uint32_t dim = 1U << kq;
        const std::complex<double>* mat = dense + op.dense_offset;
        // The row offsets (row r's bit j set -> qubit targets[j] set) are stored right after the matrix.
        const auto* offs = reinterpret_cast<const std::uint32_t*>(mat + dim * dim);
        std::uint32_t tmask = 0;
        for (std::uint32_t r = 0; r < dim; ++r) tmask |= offs[r];
        std::complex<double> in[1U << Circuit::kMaxUnitaryQubits];
        for (std::uint32_t base = 0; base < D; ++base) {
          if ((base & (tmask | cm)) != cv) continue;
          for (std::uint32_t r = 0; r < dim; ++r) in[r] = amps[base | offs[r]];
          for (std::uint32_t r = 0; r < dim; ++r) {
            double sr = 0.0, si = 0.0;
            for (std::uint32_t c = 0; c < dim; ++c) {
              const std::complex<double> e = mat[r * dim + c];
              sr += e.real() * in[c].real() - e.imag() * in[c].imag();
              si += e.real() * in[c].imag() + e.imag() * in[c].real();
            }
            amps[base | offs[r]] = {sr, si};
          }
        }
        break;
      }
      default:
        break;
    }
  }
}

template <int N>
void run_program(const Op* ops, std::size_t count, const std::complex<double>* dense, std::complex<double>* amps) {
  for (std::size_t k = 0; k < count; ++k) apply_one<N>(ops[k], dense, amps);
}

#if defined(__AVX512F__)
// Two to five qubits: the register is R = 2^(N-2) vectors of 4 complex lanes (row r holds the
// amplitudes whose index bits >= 2 equal r), kept in vector registers from the first gate to the
// last. A gate on qubit 0 or 1 is an in-lane permute with per-lane coefficients; a gate on qubit
// t >= 2 combines rows r and r | 2^(t-2). Controls on qubits 0 and 1 are a lane mask merged into
// the last FMA, controls on qubits >= 2 select rows. A dense gate goes through memory and the
// portable code.
template <int N>
void run_registers(const Op* ops, std::size_t count, const std::complex<double>* dense, std::complex<double>* amps) {
  using namespace avx512;
  constexpr int R = 1 << (N - 2);
  // Double-lane masks: of the lanes where (l & cm) == cv, indexed [cm][cv]; of the lanes with bit t set.
  static constexpr __mmask8 kControl[4][4] = {
      {0xFF, 0, 0, 0}, {0x33, 0xCC, 0, 0}, {0x0F, 0, 0xF0, 0}, {0x03, 0x0C, 0x30, 0xC0}};
  static constexpr __mmask8 kBitSet[2] = {0xCC, 0xF0};
  V v[R];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) v[r] = load(amps + 4 * r);
  for (std::size_t k = 0; k < count; ++k) {
    const Op& op = ops[k];
    const __mmask8 lmask = kControl[op.cmask & 3][op.cvals & 3];
    const std::uint32_t hm = op.cmask >> 2, hv = op.cvals >> 2;  // row conditions
    const int t = op.t0;
    const __mmask8 one = kBitSet[t & 1];
    // Per lane: a where bit t (0 or 1) is clear, b where it is set.
    auto by_bit = [one](double a, double b) { return _mm512_mask_blend_pd(one, _mm512_set1_pd(a), _mm512_set1_pd(b)); };
    // body(r) for the rows r that pass the row conditions (and, with pairs, have bit H clear).
    auto rows = [&](std::uint32_t H, auto&& body) {
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r)
        if (!(static_cast<std::uint32_t>(r) & H) && (static_cast<std::uint32_t>(r) & hm) == hv) body(r);
    };
    switch (op.kind) {
      case kReal:
        if (t < 2) {
          const V self = by_bit(op.m[0], op.m[3]), other = by_bit(op.m[1], op.m[2]);
          rows(0, [&](int r) { v[r] = _mm512_mask_fmadd_pd(v[r], lmask, self, _mm512_mul_pd(other, partner(v[r], t))); });
        } else if constexpr (N > 2) {
          const std::uint32_t H = 1U << (t - 2);
          const V m0 = _mm512_set1_pd(op.m[0]), m1 = _mm512_set1_pd(op.m[1]), m2 = _mm512_set1_pd(op.m[2]),
                  m3 = _mm512_set1_pd(op.m[3]);
          rows(H, [&](int r) {
            const V x = v[r], y = v[r | H];
            v[r] = _mm512_mask_fmadd_pd(x, lmask, m0, _mm512_mul_pd(m1, y));
            v[r | H] = _mm512_mask_fmadd_pd(y, lmask, m3, _mm512_mul_pd(m2, x));
          });
        }
        break;
      case kMatrix:
        if (t < 2) {
          const CV self{by_bit(op.m[0], op.m[6]), by_bit(op.m[1], op.m[7])};
          const CV other{by_bit(op.m[2], op.m[4]), by_bit(op.m[3], op.m[5])};
          rows(0, [&](int r) { v[r] = _mm512_mask_blend_pd(lmask, v[r], cmul2(self, v[r], other, partner(v[r], t))); });
        } else if constexpr (N > 2) {
          const std::uint32_t H = 1U << (t - 2);
          const CV m0{_mm512_set1_pd(op.m[0]), _mm512_set1_pd(op.m[1])}, m1{_mm512_set1_pd(op.m[2]), _mm512_set1_pd(op.m[3])};
          const CV m2{_mm512_set1_pd(op.m[4]), _mm512_set1_pd(op.m[5])}, m3{_mm512_set1_pd(op.m[6]), _mm512_set1_pd(op.m[7])};
          rows(H, [&](int r) {
            const V x = v[r], y = v[r | H];
            v[r] = _mm512_mask_blend_pd(lmask, x, cmul2(m0, x, m1, y));
            v[r | H] = _mm512_mask_blend_pd(lmask, y, cmul2(m2, x, m3, y));
          });
        }
        break;
      case kDiagonal:
        if (t < 2) {
          const CV d{by_bit(op.m[0], op.m[2]), by_bit(op.m[1], op.m[3])};
          rows(0, [&](int r) { v[r] = cmul_masked(lmask, d, v[r]); });
        } else {
          const CV d0{_mm512_set1_pd(op.m[0]), _mm512_set1_pd(op.m[1])}, d1{_mm512_set1_pd(op.m[2]), _mm512_set1_pd(op.m[3])};
          const std::uint32_t H = 1U << (t - 2);
          rows(0, [&](int r) { v[r] = cmul_masked(lmask, (static_cast<std::uint32_t>(r) & H) ? d1 : d0, v[r]); });
        }
        break;
      case kPhase:
      case kPhaseOne: {
        const CV ph{_mm512_set1_pd(op.m[0]), _mm512_set1_pd(op.m[1])};
        rows(0, [&](int r) { v[r] = cmul_masked(lmask, ph, v[r]); });
        break;
      }
      case kNegateOne:
        rows(0, [&](int r) { v[r] = _mm512_mask_sub_pd(v[r], lmask, _mm512_setzero_pd(), v[r]); });
        break;
      case kX:
        if (t < 2) {
          rows(0, [&](int r) { v[r] = _mm512_mask_blend_pd(lmask, v[r], partner(v[r], t)); });
        } else if constexpr (N > 2) {
          const std::uint32_t H = 1U << (t - 2);
          rows(H, [&](int r) {
            const V x = v[r], y = v[r | H];
            v[r] = _mm512_mask_blend_pd(lmask, x, y);
            v[r | H] = _mm512_mask_blend_pd(lmask, y, x);
          });
        }
        break;
      case kSwap: {
        const int q0 = t < op.t1 ? t : op.t1, q1 = t < op.t1 ? op.t1 : t;
        if (q1 < 2) {  // qubits 0 and 1: lanes 1 and 2 trade places
          rows(0, [&](int r) { v[r] = swap_lanes12(v[r]); });
        } else if (q0 < 2) {
          if constexpr (N > 2) {
            // Lanes with bit q0 set in the row with q1 clear trade with lanes with bit q0 clear in the
            // row with q1 set.
            const std::uint32_t H = 1U << (q1 - 2);
            const std::uint32_t b0 = 1U << q0;
            const __mmask8 k0 = kControl[(op.cmask & 3) | b0][(op.cvals & 3) | b0];
            const __mmask8 k1 = kControl[(op.cmask & 3) | b0][op.cvals & 3];
            rows(H, [&](int r) {
              const V x = v[r], y = v[r | H];
              v[r] = _mm512_mask_blend_pd(k0, x, partner(y, q0));
              v[r | H] = _mm512_mask_blend_pd(k1, y, partner(x, q0));
            });
          }
        } else if constexpr (N > 3) {
          const std::uint32_t H0 = 1U << (q0 - 2), H1 = 1U << (q1 - 2);
          rows(H0 | H1, [&](int r) {
            const V x = v[r | H0], y = v[r | H1];
            v[r | H0] = _mm512_mask_blend_pd(lmask, x, y);
            v[r | H1] = _mm512_mask_blend_pd(lmask, y, x);
          });
        }
        break;
      }
      default:
#pragma GCC unroll 8
        for (int r = 0; r < R; ++r) store(amps + 4 * r, v[r]);
        apply_one<N>(op, dense, amps);
#pragma GCC unroll 8
        for (int r = 0; r < R; ++r) v[r] = load(amps + 4 * r);
        break;
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) store(amps + 4 * r, v[r]);
}
#endif

template <int N>
constexpr CompiledCircuit::Runner runner_for() {
#if defined(__AVX512F__)
  if constexpr (N >= 2 && N <= 5) return &run_registers<N>;
#endif
  return &run_program<N>;
}

template <int N>
constexpr CompiledCircuit::Runner portable_runner_for() {
  return &run_program<N>;
}

void set_complex(double* m, std::complex<double> c) {
  m[0] = c.real();
  m[1] = c.imag();
}

}  // namespace

CompiledCircuit::CompiledCircuit(const Circuit& circuit, bool fuse) : num_qubits_(circuit.num_qubits()) {
  if (num_qubits_ > kMaxQubits)
    throw InvalidArgument("CompiledCircuit: the circuit has " + std::to_string(num_qubits_) +
                          " qubits, allowed at most " + std::to_string(kMaxQubits) + " (use Plan or Executor)");
  const auto decoded = plan_detail::decode_circuit(circuit, num_qubits_, fuse);
  ops_.reserve(decoded.size());
  for (const auto& d : decoded) {
    Op op;
    op.t0 = static_cast<std::uint8_t>(d.t0);
    op.t1 = static_cast<std::uint8_t>(d.t1);
    op.cmask = static_cast<std::uint32_t>(d.cmask);
    op.cvals = static_cast<std::uint32_t>(d.cvals);
    switch (d.kind) {
      case PKind::Matrix1: {
        const bool real = d.m[0].imag() == 0.0 && d.m[1].imag() == 0.0 && d.m[2].imag() == 0.0 && d.m[3].imag() == 0.0;
        if (real) {
          op.kind = kReal;
          for (int j = 0; j < 4; ++j) op.m[j] = d.m[j].real();
        } else {
          op.kind = kMatrix;
          for (int j = 0; j < 4; ++j) set_complex(op.m + 2 * j, d.m[j]);
        }
        break;
      }
      case PKind::Diagonal1:
        op.kind = kDiagonal;
        set_complex(op.m, d.m[0]);
        set_complex(op.m + 2, d.m[1]);
        break;
      case PKind::Phase:
        op.kind = std::popcount(d.cmask) == num_qubits_ ? (d.m[0] == -1.0 ? kNegateOne : kPhaseOne) : kPhase;
        set_complex(op.m, d.m[0]);
        break;
      case PKind::X:
        op.kind = kX;
        break;
      case PKind::Swap:
        op.kind = kSwap;
        break;
      case PKind::Dense: {
        op.kind = kDense;
        op.dense_k = static_cast<std::uint8_t>(d.targets.size());
        op.dense_offset = static_cast<std::uint32_t>(dense_.size());
        std::uint32_t tmask = 0;
        for (int t : d.targets) tmask |= 1U << t;
        op.cmask &= ~tmask;
        dense_.insert(dense_.end(), d.matrix.begin(), d.matrix.end());
        // Row offsets, packed into complex slots after the matrix (two 32-bit offsets per slot).
        const std::size_t dim = std::size_t{1} << d.targets.size();
        std::vector<std::uint32_t> offs(dim + (dim & 1U), 0);
        for (std::size_t r = 0; r < dim; ++r)
          for (std::size_t j = 0; j < d.targets.size(); ++j)
            if ((r >> j) & 1U) offs[r] |= 1U << d.targets[j];
        const std::size_t slots = (offs.size() + 3) / 4;
        const std::size_t at = dense_.size();
        dense_.resize(at + slots);
        std::memcpy(static_cast<void*>(dense_.data() + at), offs.data(), offs.size() * sizeof(std::uint32_t));
        break;
      }
      case PKind::Sequence:  // only plans merge sequences and runs and find reflections; decode_circuit
      case PKind::DiagRun:   // never returns one
      case PKind::Reflect:
      case PKind::Permute:
        break;
    }
    ops_.push_back(op);
  }
  static constexpr Runner runners[] = {runner_for<0>(),  runner_for<1>(),  runner_for<2>(),  runner_for<3>(),
                                       runner_for<4>(),  runner_for<5>(),  runner_for<6>(),  runner_for<7>(),
                                       runner_for<8>(),  runner_for<9>(),  runner_for<10>(), runner_for<11>(),
                                       runner_for<12>(), runner_for<13>(), runner_for<14>(), runner_for<15>(),
                                       runner_for<16>()};
  static_assert(sizeof(runners) / sizeof(runners[0]) == kMaxQubits + 1);
  runner_ = runners[num_qubits_];
  static constexpr Runner portable[] = {
      portable_runner_for<0>(),  portable_runner_for<1>(),  portable_runner_for<2>(),  portable_runner_for<3>(),
      portable_runner_for<4>(),  portable_runner_for<5>(),  portable_runner_for<6>(),  portable_runner_for<7>(),
      portable_runner_for<8>(),  portable_runner_for<9>(),  portable_runner_for<10>(), portable_runner_for<11>(),
      portable_runner_for<12>(), portable_runner_for<13>(), portable_runner_for<14>(), portable_runner_for<15>(),
      portable_runner_for<16>()};
  portable_runner_ = portable[num_qubits_];
}

void CompiledCircuit::run(std::span<std::complex<double>> amps) const {
  if (amps.size() != dimension())
    throw InvalidArgument("CompiledCircuit::run: got " + std::to_string(amps.size()) + " amplitudes, the circuit needs " +
                          std::to_string(dimension()));
  run(amps.data());
}

void CompiledCircuit::run_many(std::complex<double>* amps, std::size_t count) const noexcept {
  const std::size_t d = dimension();
  for (std::size_t r = 0; r < count; ++r) runner_(ops_.data(), ops_.size(), dense_.data(), amps + r * d);
}

AmplitudeBank::AmplitudeBank(int num_qubits, std::size_t count) : num_qubits_(num_qubits), count_(count) {
  if (num_qubits < 1 || num_qubits > CompiledCircuit::kMaxQubits)
    throw InvalidArgument("AmplitudeBank: num_qubits is " + std::to_string(num_qubits) + ", allowed 1.." +
                          std::to_string(CompiledCircuit::kMaxQubits));
  const std::uint64_t need = static_cast<std::uint64_t>(count) * (std::uint64_t{16} << num_qubits);
  const std::uint64_t avail = StateVector::bytes_available();
  if (avail != 0 && need > avail)
    throw ResourceLimit("AmplitudeBank: " + std::to_string(count) + " registers of " + std::to_string(num_qubits) +
                        " qubits need " + std::to_string(need) + " bytes, only " + std::to_string(avail) +
                        " available");
  amps_.assign(count * dimension(), 0.0);
  for (std::size_t r = 0; r < count; ++r) amps_[r * dimension()] = 1.0;
}

void AmplitudeBank::check(const CompiledCircuit& c) const {
  if (c.num_qubits() != num_qubits_)
    throw InvalidArgument("AmplitudeBank: the circuit has " + std::to_string(c.num_qubits()) +
                          " qubits, the bank's registers " + std::to_string(num_qubits_));
}

void AmplitudeBank::apply(const CompiledCircuit& c, std::size_t r) {
  check(c);
  if (r >= count_)
    throw InvalidArgument("AmplitudeBank::apply: register " + std::to_string(r) + " is out of range, allowed 0.." +
                          std::to_string(count_ - 1));
  c.run(data(r));
}

void AmplitudeBank::apply_all(const CompiledCircuit& c) {
  check(c);
  c.run_many(amps_.data(), count_);
}

}  // namespace qlasim
