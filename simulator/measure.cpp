#include "simulator/measure.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "circuit/error.hpp"
#include "simulator/kernels.hpp"

namespace qlasim {
namespace {

// Refuses "<what> need <need> (<how>), only <available> available" when `need` bytes are more than
// the memory available now. Like the state's own check (state_vector.cpp), a request is refused
// before anything is allocated; below 64 MiB the check is skipped (reading /proc/meminfo costs more).
void check_memory(const std::string& what, std::uint64_t need, const std::string& how) {
  if (need < (std::uint64_t{1} << 26)) return;
  const std::uint64_t avail = StateVector::bytes_available();
  if (avail != 0 && need > avail)
    throw ResourceLimit(what + " need " + StateVector::bytes_text(need) + " (" + how + "), only " +
                        StateVector::bytes_text(avail) + " available");
}

// sample() holds three words per shot at once (the uniforms, their order, the draws).
constexpr std::uint64_t kSampleBytesPerShot = sizeof(double) + 2 * sizeof(std::uint64_t);

// The bytes glibc's malloc takes for a request of `bytes`: 8 bytes of header, rounded up to 16, 32 at least.
constexpr std::uint64_t malloc_chunk(std::uint64_t bytes) { return std::max<std::uint64_t>(32, (bytes + 8 + 15) / 16 * 16); }

}  // namespace

std::vector<double> probabilities(const StateVector& s, const Parallel& par) {
  std::vector<double> p(s.size());
  const Amp* a = s.data();
  double* out = p.data();
  for_each_index(s.size(), par.for_work(Work::Reduction, s.num_qubits()), [=](std::uint64_t i) { out[i] = std::norm(a[i]); });
  return p;
}

double norm_squared(const StateVector& s, const Parallel& par) {
  const Amp* a = s.data();
  return sum_over(s.size(), par.for_work(Work::Reduction, s.num_qubits()), [=](std::uint64_t i) { return std::norm(a[i]); });
}

double probability_one(const StateVector& s, int q, const Parallel& par) {
  if (q < 0 || q >= s.num_qubits())
    throw InvalidArgument("probability_one: qubit " + std::to_string(q) + " is out of range, allowed 0.." +
                          std::to_string(s.num_qubits() - 1));
  const Amp* a = s.data();
  const auto fixed = kernels::BitPositions::from_mask(std::uint64_t{1} << q);
  const std::uint64_t b = std::uint64_t{1} << q;
  return sum_over(s.size() / 2, par.for_work(Work::Reduction, s.num_qubits()),
                  [=](std::uint64_t i) { return std::norm(a[fixed.insert_zeros(i) | b]); });
}

std::vector<std::uint64_t> sample(const StateVector& s, std::uint64_t shots, Rng& rng) {
  if (shots > kMaxShots)
    throw ResourceLimit("sample: " + std::to_string(shots) + " shots requested, allowed at most " +
                        std::to_string(kMaxShots));
  // shots <= kMaxShots: no overflow
  check_memory("sample: " + std::to_string(shots) + " shots", shots * kSampleBytesPerShot,
               std::to_string(kSampleBytesPerShot) + " bytes per shot");
  const double total = norm_squared(s);
  if (!std::isfinite(total))
    throw InvalidArgument(std::string("sample: the state is not finite (the sum of |a_i|^2 is ") +
                          (std::isnan(total) ? "nan" : "inf") +
                          "); sampling needs finite amplitudes of non-zero norm");
  if (!(total > 0.0)) throw InvalidArgument("sample: the state has zero norm");
  std::vector<double> u(shots);
  for (auto& x : u) x = uniform01(rng) * total;
  std::vector<std::uint64_t> order(shots);
  for (std::uint64_t i = 0; i < shots; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::uint64_t x, std::uint64_t y) { return u[x] < u[y]; });
  std::vector<std::uint64_t> out(shots);
  double cumulative = 0.0;
  std::uint64_t index = 0, last_nonzero = 0;
  const Amp* a = s.data();
  for (std::uint64_t k = 0; k < shots; ++k) {
    const double target = u[order[k]];
    while (index < s.size()) {
      const double p = std::norm(a[index]);
      if (p > 0.0) last_nonzero = index;
      if (cumulative + p > target) break;
      cumulative += p;
      ++index;
    }
    // Rounding can leave the last draws past the end: they belong to the last non-zero amplitude.
    out[order[k]] = index < s.size() ? index : last_nonzero;
  }
  return out;
}

std::uint64_t counts_entry_bytes(std::size_t key_chars) noexcept {
  // A red-black tree node: colour and three links (the size of std::_Rb_tree_node_base), then the
  // pair; a key longer than the string's own buffer (15 characters in libstdc++) is a second block
  // of its characters and a null.
  using Entry = std::pair<const std::string, std::uint64_t>;
  const std::uint64_t node = malloc_chunk(4 * sizeof(void*) + sizeof(Entry));
  static const std::size_t inline_chars = std::string().capacity();
  return node + (key_chars > inline_chars ? malloc_chunk(key_chars + 1) : 0);
}

void add_count(Counts& counts, std::string key, std::uint64_t shots) {
  const auto [it, added] = counts.try_emplace(std::move(key), 0);
  ++it->second;
  const std::uint64_t entries = counts.size();
  if (!added || entries < (std::uint64_t{1} << 16) || !std::has_single_bit(entries)) return;
  const std::uint64_t each = counts_entry_bytes(it->first.size());
  check_memory("counts: " + std::to_string(entries) + " distinct outcomes so far (of " + std::to_string(shots) +
                   " shots); as many more",
               entries * each,
               std::to_string(each) + " bytes per outcome: a map node and a " + std::to_string(it->first.size()) +
                   "-character key");
}

std::pair<double, double> outcome_probabilities(const StateVector& s, int q, const Parallel& par) {
  if (q < 0 || q >= s.num_qubits())
    throw InvalidArgument("outcome_probabilities: qubit " + std::to_string(q) + " is out of range, allowed 0.." +
                          std::to_string(s.num_qubits() - 1));
  const Amp* a = s.data();
  const std::uint64_t b = std::uint64_t{1} << q;
  const auto fixed = kernels::BitPositions::from_mask(b);
  return sum2_over(s.size() / 2, par.for_work(Work::Reduction, s.num_qubits()), [=](std::uint64_t i, double& p0, double& p1) {
    const std::uint64_t i0 = fixed.insert_zeros(i);
    p0 += std::norm(a[i0]);
    p1 += std::norm(a[i0 | b]);
  });
}

bool measure(StateVector& s, int q, Rng& rng, const Parallel& par) {
  const double p1 = probability_one(s, q, par);
  const double total = norm_squared(s, par);
  const bool one = uniform01(rng) * total < p1;
  collapse(s, q, one, one ? p1 : total - p1, par);
  return one;
}

std::vector<std::uint8_t> measure_qubits(StateVector& s, std::span<const int> qubits, Rng& rng, const Parallel& par) {
  std::uint64_t m = 0;
  for (int q : qubits) {
    if (q < 0 || q >= s.num_qubits())
      throw InvalidArgument("measure_qubits: qubit " + std::to_string(q) + " is out of range, allowed 0.." +
                            std::to_string(s.num_qubits() - 1));
    m |= std::uint64_t{1} << q;
  }
  const std::uint64_t drawn = sample(s, 1, rng).front(), v = drawn & m;
  Amp* a = s.data();
  const double kept = sum_over(s.size(), par.for_work(Work::Reduction, s.num_qubits()),
                               [=](std::uint64_t i) { return (i & m) == v ? std::norm(a[i]) : 0.0; });
  const Amp factor = kept > 0.0 ? 1.0 / std::sqrt(kept) : 0.0;
  for_each_index(s.size(), par.for_work(Work::Elementwise, s.num_qubits()), [=](std::uint64_t i) { a[i] = (i & m) == v ? a[i] * factor : Amp(0.0); });
  std::vector<std::uint8_t> out;
  out.reserve(qubits.size());
  for (int q : qubits) out.push_back(static_cast<std::uint8_t>((drawn >> q) & 1U));
  return out;
}

namespace {

// Keeps the half of the state where qubit q reads `one`, divided by sqrt(kept); with `to_zero`,
// moves it to where q reads 0 (a reset). `what` names the caller in the range error.
void collapse_qubit(StateVector& s, int q, bool one, double kept, const Parallel& par, bool to_zero, const char* what) {
  if (q < 0 || q >= s.num_qubits())
    throw InvalidArgument(std::string(what) + ": qubit " + std::to_string(q) + " is out of range, allowed 0.." +
                          std::to_string(s.num_qubits() - 1));
  const Amp factor = kept > 0.0 ? 1.0 / std::sqrt(kept) : 0.0;
  const std::uint64_t b = std::uint64_t{1} << q;
  const auto fixed = kernels::BitPositions::from_mask(b);
  Amp* a = s.data();
  for_each_index(s.size() / 2, par.for_work(Work::Elementwise, s.num_qubits()), [=](std::uint64_t i) {
    const std::uint64_t i0 = fixed.insert_zeros(i);
    if (to_zero) {
      a[i0] = (one ? a[i0 | b] : a[i0]) * factor;
      a[i0 | b] = Amp(0.0);
    } else {
      a[i0] = one ? Amp(0.0) : a[i0] * factor;
      a[i0 | b] = one ? a[i0 | b] * factor : Amp(0.0);
    }
  });
}

}  // namespace

void collapse(StateVector& s, int q, bool one, double kept, const Parallel& par) {
  collapse_qubit(s, q, one, kept, par, false, "collapse");
}

void collapse_to_zero(StateVector& s, int q, bool one, double kept, const Parallel& par) {
  collapse_qubit(s, q, one, kept, par, true, "collapse_to_zero");
}

void reset(StateVector& s, int q, Rng& rng, const Parallel& par) {
  if (measure(s, q, rng, par)) kernels::apply_x(s.data(), s.num_qubits(), q, {}, par);
}

void normalize(StateVector& s, const Parallel& par) {
  const double n2 = norm_squared(s, par);
  if (n2 > 0.0) kernels::scale(s.data(), s.num_qubits(), 1.0 / std::sqrt(n2), par);
}

double norm_error(const StateVector& s, const Parallel& par) { return std::abs(std::sqrt(norm_squared(s, par)) - 1.0); }

double norm_error(std::span<const Amp> amplitudes) noexcept {
  double total = 0.0;
  for (const Amp& a : amplitudes) total += std::norm(a);
  return std::abs(std::sqrt(total) - 1.0);
}

bool more_probable(const BasisEntry& a, const BasisEntry& b) noexcept {
  return a.probability > b.probability || (a.probability == b.probability && a.index < b.index);
}

std::vector<BasisEntry> select_states(std::span<const Amp> amps, double threshold, std::size_t top,
                                      std::uint64_t& above, std::uint64_t base) {
  above = 0;
  std::vector<BasisEntry> out;
  // A heap whose front is the least probable entry kept.
  for (std::uint64_t i = 0; i < amps.size(); ++i) {
    const double p = std::norm(amps[i]);
    if (p <= threshold) continue;
    ++above;
    const BasisEntry e{base + i, amps[i], p};
    if (top == 0) {
      out.push_back(e);
    } else if (out.size() < top) {
      out.push_back(e);
      std::push_heap(out.begin(), out.end(), more_probable);
    } else if (more_probable(e, out.front())) {
      std::pop_heap(out.begin(), out.end(), more_probable);
      out.back() = e;
      std::push_heap(out.begin(), out.end(), more_probable);
    }
  }
  if (top != 0) std::sort_heap(out.begin(), out.end(), more_probable);
  return out;
}

}  // namespace qlasim
