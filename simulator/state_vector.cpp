#include "simulator/state_vector.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <string>

#include <sys/mman.h>
#include <unistd.h>

#include "circuit/error.hpp"

namespace qlasim {
namespace {

// The bytes n qubits need, also past what a 64-bit count can hold (2^(n+4) from 59 qubits on).
std::string state_bytes_text(int n) {
  if (n < 59) return StateVector::bytes_text(StateVector::bytes_needed(n));
  return "2^" + std::to_string(n + 4) + " bytes";
}

Amp* allocate(int n, const Parallel& parallel) {
  if (n < 0) throw InvalidArgument("StateVector: num_qubits is " + std::to_string(n) + ", allowed 0.." +
                                   std::to_string(StateVector::kMaxQubits));
  const std::uint64_t need = StateVector::bytes_needed(n);
  // Reading /proc/meminfo costs more than a small register's whole run: below 64 MiB the check is
  // skipped (a failed allocation is still reported below).
  constexpr std::uint64_t kCheckFrom = std::uint64_t{1} << 26;
  const std::uint64_t avail = (need >= kCheckFrom || n > StateVector::kMaxQubits) ? StateVector::bytes_available() : 0;
  if (n > StateVector::kMaxQubits)
    throw ResourceLimit("StateVector: " + std::to_string(n) + " qubits need " + state_bytes_text(n) + ", " +
                        (avail != 0 ? StateVector::bytes_text(avail) : std::string("an unknown amount")) +
                        " available; allowed at most " + std::to_string(StateVector::kMaxQubits) + " qubits");
  if (avail != 0 && need > avail)
    throw ResourceLimit("StateVector: " + std::to_string(n) + " qubits need " + StateVector::bytes_text(need) + ", only " +
                        StateVector::bytes_text(avail) + " available");
  // Vectors of 2 MiB and more are aligned to (and padded to) 2 MiB, so that the kernel can back
  // them with transparent huge pages (madvise needs page-aligned ranges; a 64-byte aligned block
  // got none). Kernels on high qubits and the tiled stages of Plan touch runs far apart; with 4 KiB
  // pages each run is a TLB miss.
  constexpr std::size_t kHuge = std::size_t{1} << 21;
  const bool huge = need >= kHuge;
  const std::size_t align = huge ? kHuge : StateVector::kAlignment;
  const std::size_t bytes = huge ? (need + kHuge - 1) / kHuge * kHuge : std::max<std::size_t>(need, align);
  void* p = std::aligned_alloc(align, bytes);
  if (!p)
    throw ResourceLimit("StateVector: allocating " + StateVector::bytes_text(need) + " for " + std::to_string(n) +
                        " qubits failed");
  if (huge) madvise(p, bytes, MADV_HUGEPAGE);
  auto* amps = static_cast<Amp*>(p);
  // First touch with the kernels' schedule, so pages land near the threads that use them.
  for_each_index(std::uint64_t{1} << n, parallel.for_work(Work::Elementwise, n), [amps](std::uint64_t i) { new (amps + i) Amp(0.0, 0.0); });
  return amps;
}

}  // namespace

void StateVector::Free::operator()(Amp* p) const noexcept { std::free(p); }

std::string StateVector::bytes_text(std::uint64_t b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(b);
  int u = 0;
  while (v >= 1024.0 && u < 6) {
    v /= 1024.0;
    ++u;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f %s", v, units[u]);
  return std::to_string(b) + " bytes (" + buf + ")";
}

std::uint64_t StateVector::bytes_needed(int n) noexcept {
  if (n < 0) return 0;
  if (n >= 59) return UINT64_MAX;
  return sizeof(Amp) << n;
}

std::uint64_t StateVector::bytes_available() noexcept {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) : 0;
}

StateVector::StateVector(int n, const Parallel& parallel) : num_qubits_(n), amps_(allocate(n, parallel)) {
  amps_[0] = 1.0;
}

StateVector::StateVector(const StateVector& o) : num_qubits_(o.num_qubits_), amps_(allocate(o.num_qubits_, Parallel{})) {
  std::memcpy(static_cast<void*>(amps_.get()), o.amps_.get(), sizeof(Amp) * size());
}

StateVector& StateVector::operator=(const StateVector& o) {
  if (this != &o) {
    StateVector copy(o);
    *this = std::move(copy);
  }
  return *this;
}

void StateVector::set_basis_state(std::uint64_t index) {
  if (index >= size())
    throw InvalidArgument("set_basis_state: index " + std::to_string(index) + " is out of range, allowed 0.." +
                          std::to_string(size() - 1));
  std::memset(static_cast<void*>(amps_.get()), 0, sizeof(Amp) * size());
  amps_[index] = 1.0;
}

void StateVector::assign(std::span<const Amp> a) {
  if (a.size() != size())
    throw InvalidArgument("assign: got " + std::to_string(a.size()) + " amplitudes, the state has " +
                          std::to_string(size()));
  std::memcpy(static_cast<void*>(amps_.get()), a.data(), sizeof(Amp) * size());
}

}  // namespace qlasim
