#pragma once
// Reading a state: probabilities, sampling, measure-and-collapse, reset, norm.
#include <cstdint>
#include <cstddef>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "simulator/parallel.hpp"
#include "simulator/random.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

// |a_i|^2 for every basis index i.
std::vector<double> probabilities(const StateVector& state, const Parallel& par = {});
// Sum of |a_i|^2.
double norm_squared(const StateVector& state, const Parallel& par = {});
// Probability that `qubit` reads 1.
double probability_one(const StateVector& state, int qubit, const Parallel& par = {});
// `shots` basis indices drawn from |a_i|^2 (normalised by the state's own norm), in random order.
// One pass over the state whatever the number of shots. Throws ResourceLimit past kMaxShots or when
// the draws (24 bytes per shot) do not fit in the memory available now (checked before allocating),
// InvalidArgument for a state of zero or non-finite norm.
inline constexpr std::uint64_t kMaxShots = std::uint64_t{1} << 30;
std::vector<std::uint64_t> sample(const StateVector& state, std::uint64_t shots, Rng& rng);

// The table of counts of a run with shots (one entry per distinct outcome) is bounded like the
// draws, by what it really holds: add_count does ++counts[key] and, when the table reaches 2^k
// distinct outcomes (from 2^16 on), throws ResourceLimit if as many entries again would not fit in
// the memory available now (from 64 MiB on, as sample). So a run of many shots and few outcomes is
// never refused, and one whose outcomes outgrow memory stops before it does. An entry takes
// counts_entry_bytes(key chars): a map node with its string and count, and the string's characters
// on the heap when they do not fit in the string itself, in malloc's chunks.
using Counts = std::map<std::string, std::uint64_t>;
std::uint64_t counts_entry_bytes(std::size_t key_chars) noexcept;
void add_count(Counts& counts, std::string key, std::uint64_t shots);
// The unnormalised probabilities {p0, p1} that `qubit` reads 0 and 1 (their sum is the squared
// norm), in one pass.
std::pair<double, double> outcome_probabilities(const StateVector& state, int qubit, const Parallel& par = {});
// Projects `qubit` onto `outcome` and divides by sqrt(kept) (the unnormalised probability of that
// outcome; a zero `kept` leaves the zero vector). One pass.
void collapse(StateVector& state, int qubit, bool outcome, double kept, const Parallel& par = {});
// collapse() followed by an X on `qubit` when `outcome` is 1 (a reset that read `outcome`), in one pass.
void collapse_to_zero(StateVector& state, int qubit, bool outcome, double kept, const Parallel& par = {});
// Measures `qubit`, collapses and renormalises the state, returns the outcome.
bool measure(StateVector& state, int qubit, Rng& rng, const Parallel& par = {});
// Measures several qubits at once (the joint outcome drawn from one basis index sampled from the
// state, then one projection): a few passes over the state however many qubits, the same
// distribution as measuring them one by one. outcomes[k] is the outcome of qubits[k] (a qubit
// listed twice reads the same twice).
std::vector<std::uint8_t> measure_qubits(StateVector& state, std::span<const int> qubits, Rng& rng,
                                         const Parallel& par = {});
// Measures `qubit` and flips it to |0> if it read 1.
void reset(StateVector& state, int qubit, Rng& rng, const Parallel& par = {});
// Divides by the norm (no-op on a zero vector).
void normalize(StateVector& state, const Parallel& par = {});
// |norm - 1|, the norm being sqrt(sum |a_i|^2): how far rounding has moved a state off the unit
// sphere (0 for an exactly normalised state). The span form serves raw register amplitudes
// (simulator/compiled.hpp). docs/hardening.md gives the drift measured over long runs.
double norm_error(const StateVector& state, const Parallel& par = {});
double norm_error(std::span<const Amp> amplitudes) noexcept;

// A basis state of a listing: its index, amplitude and probability |amplitude|^2.
struct BasisEntry {
  std::uint64_t index = 0;
  Amp amplitude{};
  double probability = 0.0;
};
// Listing order: more probable first, ties by lower index.
bool more_probable(const BasisEntry& a, const BasisEntry& b) noexcept;
// The basis states of `amplitudes` (index i reported as base + i) with probability above
// `threshold`: all of them in index order if top == 0, else the `top` most probable in listing
// order. Sets `above` to how many states are above the threshold.
std::vector<BasisEntry> select_states(std::span<const Amp> amplitudes, double threshold, std::size_t top,
                                      std::uint64_t& above, std::uint64_t base = 0);

}  // namespace qlasim
