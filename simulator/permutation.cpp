// kernels::permute_qubits: a qubit permutation that is its own inverse (a layer of disjoint swaps,
// the QFT's final reversal) in one pass over the state.
//
// The pass works on tiles closed under the permutation: T = the low kLowBits qubits and their
// images. A tile (the bits outside T fixed to o) goes to the tile at pi(o), its bits inside T
// permuted by pi; a pair of tiles is gathered into two buffers (runs of 2^kLowBits amplitudes,
// 1 KiB), then each buffer is written, permuted through a table, to the other's addresses. Every
// amplitude is read once and written once, in runs of 1 KiB: the memory traffic of one gate pass,
// where the swaps one by one cost one pass each and tiled stages cannot hold swaps whose qubits
// number more than a tile's.
#include <algorithm>
#include <bit>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "circuit/error.hpp"
#include "simulator/kernels.hpp"

namespace qlasim::kernels {
namespace {

constexpr std::uint64_t bit(int q) noexcept { return std::uint64_t{1} << q; }
// Amplitudes per run of a tile: 2^6 = 1 KiB, long enough for the prefetcher, and a tile (at most
// 2^12 amplitudes, 64 KiB) twice over stays in L2.
constexpr int kLowBits = 6;
constexpr std::size_t kRun = std::size_t{1} << kLowBits;

// x with bit q moved to bit image[q].
std::uint64_t permute_bits(std::uint64_t x, std::span<const int> image) noexcept {
  std::uint64_t y = 0;
  for (; x; x &= x - 1) y |= bit(image[static_cast<std::size_t>(std::countr_zero(x))]);
  return y;
}

// The bits of x at `positions`, packed (bit positions[j] of x becomes bit j): the inverse of
// BitPositions::insert_zeros over the other positions.
std::uint64_t extract(std::uint64_t x, const std::vector<int>& positions) noexcept {
  std::uint64_t i = 0;
  for (std::size_t j = 0; j < positions.size(); ++j)
    if ((x >> positions[j]) & 1U) i |= std::uint64_t{1} << j;
  return i;
}

// `count` amplitudes; a whole run of kRun in 64-byte moves the compiler keeps inline (a memcpy
// call per 1 KiB run read memory at about half the speed here).
inline void copy_run(Amp* __restrict dst, const Amp* __restrict src, std::size_t count) noexcept {
  if (count != kRun) {
    std::memcpy(static_cast<void*>(dst), src, count * sizeof(Amp));
    return;
  }
  constexpr std::size_t bytes = sizeof(Amp) * kRun;
  auto* d = reinterpret_cast<char*>(dst);
  const auto* s = reinterpret_cast<const char*>(src);
#pragma GCC unroll 16
  for (std::size_t b = 0; b < bytes; b += 64) std::memcpy(d + b, s + b, 64);
}

struct FreeAmps {
  void operator()(Amp* p) const noexcept { std::free(p); }
};

}  // namespace

void check_involution(int n, std::span<const int> image) {
  if (static_cast<int>(image.size()) != n)
    throw InvalidArgument("permute_qubits: the image has " + std::to_string(image.size()) + " entries, the state " +
                          std::to_string(n) + " qubits");
  for (int q = 0; q < n; ++q) {
    const int p = image[static_cast<std::size_t>(q)];
    if (p < 0 || p >= n)
      throw InvalidArgument("permute_qubits: qubit " + std::to_string(q) + " maps to " + std::to_string(p) +
                            ", allowed 0.." + std::to_string(n - 1));
    if (image[static_cast<std::size_t>(p)] != q)
      throw InvalidArgument("permute_qubits: the permutation is not its own inverse (qubit " + std::to_string(q) +
                            " maps to " + std::to_string(p) + ", which maps to " +
                            std::to_string(image[static_cast<std::size_t>(p)]) + ")");
  }
}

void permute_qubits(Amp* a, int n, std::span<const int> image, const Parallel& parallel) {
  check_involution(n, image);
  std::uint64_t moved = 0;
  for (int q = 0; q < n; ++q)
    if (image[static_cast<std::size_t>(q)] != q) moved |= bit(q);
  if (moved == 0) return;
  const int low = std::min(n, kLowBits);
  std::uint64_t tmask = bit(low) - 1;
  for (int q = 0; q < low; ++q) tmask |= bit(image[static_cast<std::size_t>(q)]);
  std::vector<int> tq, oq;  // the tile's qubits and the others, ascending
  for (int q = 0; q < n; ++q) (((tmask >> q) & 1U) ? tq : oq).push_back(q);
  // A tile-local index spread onto the tile's qubits, and a tile number onto the others.
  const BitPositions outside_tile = BitPositions::from_mask((bit(n) - 1) & ~tmask), in_tile = BitPositions::from_mask(tmask);
  auto tile_index = [&](std::uint64_t k) { return outside_tile.insert_zeros(k); };
  auto tile_offset = [&](std::uint64_t o) { return in_tile.insert_zeros(o); };
  const int tb = static_cast<int>(tq.size());
  const std::size_t tile = std::size_t{1} << tb, run = std::size_t{1} << low;
  const std::size_t runs = tile / run;
  // Tile-local index k of a written amplitude -> tile-local index of the amplitude it receives
  // (pi is its own inverse, so the source of address d is pi(d)); and where each run lies.
  std::vector<std::uint32_t> from(tile);
  for (std::size_t k = 0; k < tile; ++k) from[k] = static_cast<std::uint32_t>(extract(permute_bits(tile_index(k), image), tq));
  std::vector<std::uint64_t> run_off(runs);
  std::vector<char> run_plain(runs);  // the run receives one contiguous source run in order
  for (std::size_t r = 0; r < runs; ++r) {
    run_off[r] = tile_index(r << low);
    bool plain = from[r * run] % run == 0;
    for (std::size_t j = 1; j < run && plain; ++j) plain = from[r * run + j] == from[r * run] + j;
    run_plain[r] = plain;
  }
  // The tiles that lead their pair (or map to themselves), listed so that the threads share the
  // pairs evenly: a range of tile numbers can hold mostly pairs led from elsewhere.
  const std::uint64_t tiles = std::uint64_t{1} << (n - tb);
  std::vector<std::uint64_t> leads;
  leads.reserve(static_cast<std::size_t>(tiles / 2 + 1));
  for (std::uint64_t o = 0; o < tiles; ++o)
    if (extract(permute_bits(tile_offset(o), image), oq) >= o) leads.push_back(o);
  Parallel par = parallel.for_work(Work::Swap, n);
  if (par.threshold != 0 && par.threshold != UINT64_MAX) par.threshold = std::max<std::uint64_t>(1, par.threshold >> tb);
  for_each_chunk(leads.size(), par, [&](std::uint64_t begin, std::uint64_t end) {
    std::unique_ptr<Amp[], FreeAmps> buf(static_cast<Amp*>(std::aligned_alloc(64, 2 * tile * sizeof(Amp))));
    if (!buf) throw ResourceLimit("permute_qubits: could not allocate two tiles of " + std::to_string(tile) + " amplitudes");
    Amp* b0 = buf.get();
    Amp* b1 = b0 + tile;
    auto gather = [&](Amp* dst, std::uint64_t off) {
      for (std::size_t r = 0; r < runs; ++r) copy_run(dst + r * run, a + (off | run_off[r]), run);
    };
    auto scatter = [&](const Amp* src, std::uint64_t off) {
      for (std::size_t r = 0; r < runs; ++r) {
        Amp* d = a + (off | run_off[r]);
        const std::uint32_t* f = from.data() + r * run;
        if (run_plain[r]) {
          copy_run(d, src + f[0], run);
          continue;
        }
        // Permuted into a run in L1 first, then copied out whole: stores straight to the state
        // (16 B at a time into lines not in cache) took 1.1-1.25 times as long.
        alignas(64) Amp staged[kRun];
        for (std::size_t j = 0; j < run; ++j) std::memcpy(static_cast<void*>(staged + j), src + f[j], sizeof(Amp));
        copy_run(d, staged, run);
      }
    };
    for (std::uint64_t i = begin; i < end; ++i) {
      const std::uint64_t o = leads[static_cast<std::size_t>(i)];
      const std::uint64_t off = tile_offset(o), partner_off = permute_bits(off, image);
      const std::uint64_t partner = extract(partner_off, oq);
      gather(b0, off);
      if (partner == o) {
        scatter(b0, off);
        continue;
      }
      gather(b1, partner_off);
      scatter(b0, partner_off);
      scatter(b1, off);
    }
  });
}

}  // namespace qlasim::kernels
