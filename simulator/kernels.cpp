#include "simulator/kernels.hpp"

#include <bit>
#include <utility>

namespace qlasim::kernels {
namespace {

constexpr std::uint64_t bit(int q) noexcept { return std::uint64_t{1} << q; }

}  // namespace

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
  while (mask) {
    b.pos[b.count++] = std::countr_zero(mask);
    mask &= mask - 1;
  }
  return b;
}

void apply_1q(Amp* a, int n, int t, const Amp m[4], ControlSet cs, const Parallel& par) {
  const BitPositions fixed = BitPositions::from_mask(cs.mask | bit(t));
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  const std::uint64_t tb = bit(t), base = cs.values;
  const Amp m00 = m[0], m01 = m[1], m10 = m[2], m11 = m[3];
  for_each_index(count, par, [=](std::uint64_t i) {
    const std::uint64_t i0 = fixed.insert_zeros(i) | base, i1 = i0 | tb;
    const Amp x0 = a[i0], x1 = a[i1];
    a[i0] = m00 * x0 + m01 * x1;
    a[i1] = m10 * x0 + m11 * x1;
  });
}

void apply_basis_phase(Amp* a, int n, std::uint64_t mask, std::uint64_t values, Amp phase, const Parallel& par) {
  const BitPositions fixed = BitPositions::from_mask(mask);
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  for_each_index(count, par, [=](std::uint64_t i) { a[fixed.insert_zeros(i) | values] *= phase; });
}

void apply_diagonal(Amp* a, int n, int t, Amp d0, Amp d1, ControlSet cs, const Parallel& par) {
  if (d0 == Amp(1.0, 0.0)) {
    apply_basis_phase(a, n, cs.mask | bit(t), cs.values | bit(t), d1, par);
    return;
  }
  const BitPositions fixed = BitPositions::from_mask(cs.mask | bit(t));
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  const std::uint64_t tb = bit(t), base = cs.values;
  for_each_index(count, par, [=](std::uint64_t i) {
    const std::uint64_t i0 = fixed.insert_zeros(i) | base;
    a[i0] *= d0;
    a[i0 | tb] *= d1;
  });
}

void apply_x(Amp* a, int n, int t, ControlSet cs, const Parallel& par) {
  const BitPositions fixed = BitPositions::from_mask(cs.mask | bit(t));
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  const std::uint64_t tb = bit(t), base = cs.values;
  for_each_index(count, par, [=](std::uint64_t i) {
    const std::uint64_t i0 = fixed.insert_zeros(i) | base;
    std::swap(a[i0], a[i0 | tb]);
  });
}

void apply_swap(Amp* a, int n, int q0, int q1, ControlSet cs, const Parallel& par) {
  const BitPositions fixed = BitPositions::from_mask(cs.mask | bit(q0) | bit(q1));
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  const std::uint64_t b0 = bit(q0), b1 = bit(q1), base = cs.values;
  for_each_index(count, par, [=](std::uint64_t i) {
    const std::uint64_t i00 = fixed.insert_zeros(i) | base;
    std::swap(a[i00 | b0], a[i00 | b1]);
  });
}

void apply_dense(Amp* a, int n, std::span<const int> targets, const Amp* m, ControlSet cs, const Parallel& par) {
  const int k = static_cast<int>(targets.size());
  const std::uint64_t dim = std::uint64_t{1} << k;
  std::uint64_t tmask = 0;
  std::vector<std::uint64_t> offsets(dim, 0);
  for (int j = 0; j < k; ++j) tmask |= bit(targets[static_cast<std::size_t>(j)]);
  for (std::uint64_t r = 0; r < dim; ++r)
    for (int j = 0; j < k; ++j)
      if ((r >> j) & 1U) offsets[r] |= bit(targets[static_cast<std::size_t>(j)]);
  const BitPositions fixed = BitPositions::from_mask(cs.mask | tmask);
  const std::uint64_t count = std::uint64_t{1} << (n - fixed.count);
  const std::uint64_t base = cs.values;
  const std::uint64_t* off = offsets.data();
  for_each_chunk(count, par, [=](std::uint64_t begin, std::uint64_t end) {
    std::vector<Amp> in(dim);
    for (std::uint64_t i = begin; i < end; ++i) {
      const std::uint64_t b = fixed.insert_zeros(i) | base;
      for (std::uint64_t r = 0; r < dim; ++r) in[r] = a[b | off[r]];
      for (std::uint64_t r = 0; r < dim; ++r) {
        Amp acc = 0.0;
        const Amp* row = m + r * dim;
        for (std::uint64_t c = 0; c < dim; ++c) acc += row[c] * in[c];
        a[b | off[r]] = acc;
      }
    }
  });
}

void scale(Amp* a, int n, Amp factor, const Parallel& par) {
  for_each_index(std::uint64_t{1} << n, par, [=](std::uint64_t i) { a[i] *= factor; });
}

}  // namespace qlasim::kernels
