#include "simulator/kernels_internal.hpp"

#include <algorithm>
#include <bit>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "circuit/error.hpp"

// Register sequences (kernels::apply_sequence): several one-qubit gates in one pass, the touched
// amplitudes of a group held in registers.
namespace qlasim::kernels {
namespace {

using detail::bit;
using detail::use_simd;

#if defined(QLASIM_AVX512)
using namespace avx512;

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

}  // namespace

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

}  // namespace qlasim::kernels
