// qlasim simulator benchmarks (Google Benchmark). Run through tools/bench/run, which builds this
// binary, writes JSON and prints the table (tools/bench/table.py).
//
// Names: "<figure>/n:<qubits>/threads:<t>". Every big-register size and thread count has a
// "probe" entry: an in-place read-modify-write sweep over 16 * 2^n bytes (the traffic of a one-qubit
// gate). Besides, every big-register figure (except the constant-time mcz) runs that sweep right
// before each timed iteration and reports its time in the "probe_s" counter, so each repetition
// carries its own bandwidth reference measured within milliseconds of the figure: the machine is
// shared and its bandwidth drifts by 10-30% between benchmarks. The table reports each figure as
// sweeps = time / probe time and % of bandwidth = probe time / time (computed from the JSON).
//
// Tiny registers: "tiny/..." entries time one whole register update per iteration: set |0..0>,
// run H^n and one Grover iteration gate by gate, read the 2^n probabilities.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/families.hpp"
#include "qla/compiler.hpp"
#include "qla/experiment.hpp"
#include "qla/register.hpp"
#include "simulator/compiled.hpp"
#include "simulator/executor.hpp"
#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"
#include "simulator/plan.hpp"
#include "simulator/sweep_probe.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace qlasim;
using qlasim::families::brickwork;
using qlasim::families::qft;

namespace {

// One big state at a time (n = 28 is 4 GiB): reallocated only when n changes.
std::unique_ptr<StateVector> g_state;

StateVector& state(int n, int threads) {
  if (!g_state || g_state->num_qubits() != n) {
    g_state.reset();
    g_state = std::make_unique<StateVector>(n, Parallel{Parallel::kByWork, threads});
    const double a = std::pow(2.0, -n / 2.0);
    Amp* d = g_state->data();
    for_each_index(g_state->size(), Parallel{Parallel::kByWork, threads}.for_work(Work::Elementwise, n), [=](std::uint64_t i) {
      d[i] = Amp(a, 0.0);
    });
  }
  return *g_state;
}

Parallel par(int threads) { return Parallel{Parallel::kByWork, threads}; }

std::string name(const std::string& figure, int n, int threads) {
  return figure + "/n:" + std::to_string(n) + "/threads:" + std::to_string(threads);
}

// The in-place sweep (simulator/sweep_probe.hpp).
void sweep(StateVector& s, int threads) {
  sweep_in_place(s, threads);
  benchmark::ClobberMemory();
}

void probe(benchmark::State& st, int n, int threads) {
  StateVector& s = state(n, threads);
  for (auto _ : st) sweep(s, threads);
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations()) * 2 * 16 * static_cast<std::int64_t>(s.size()));
}

// Times work() (manual time) with a sweep right before every iteration; the sweep's mean time goes
// to the "probe_s" counter. Both see the same machine state, so their ratio is robust to drift.
template <class Work>
void against_probe(benchmark::State& st, StateVector& s, int threads, Work&& work) {
  using clock = std::chrono::steady_clock;
  double probe_total = 0.0;
  for (auto _ : st) {
    const auto t0 = clock::now();
    sweep(s, threads);
    const auto t1 = clock::now();
    work();
    benchmark::ClobberMemory();
    const auto t2 = clock::now();
    probe_total += std::chrono::duration<double>(t1 - t0).count();
    st.SetIterationTime(std::chrono::duration<double>(t2 - t1).count());
  }
  st.counters["probe_s"] = benchmark::Counter(probe_total, benchmark::Counter::kAvgIterations);
}

void gate(benchmark::State& st, int n, int threads, Gate g) {
  StateVector& s = state(n, threads);
  const Executor ex(par(threads));
  against_probe(st, s, threads, [&] { ex.apply(s, g); });
}

// The constant-time gates (a fraction of a microsecond): no sweep per iteration, the table uses
// the "probe" entry of the same n and threads.
void gate_alone(benchmark::State& st, int n, int threads, Gate g) {
  StateVector& s = state(n, threads);
  const Executor ex(par(threads));
  for (auto _ : st) {
    ex.apply(s, g);
    benchmark::ClobberMemory();
  }
}

// Arithmetic floors: `kernel` on a 2^15-amplitude array (512 KiB, in L2) per thread, repeated until
// 2^n amplitudes are done, timed against the same run's sweep of the 2^n state. No amplitude
// leaves the cache, so this is what the kernel's arithmetic costs over 2^n amplitudes: no plan
// that runs those gates through that kernel can be faster. `gates` is the gate count of one call.
constexpr int kInCacheQubits = 15;

template <class Kernel>
void in_cache(benchmark::State& st, int n, int threads, int gates, Kernel kernel) {
  StateVector& s = state(n, threads);
  const std::uint64_t reps = std::uint64_t{1} << (n - kInCacheQubits);
  // One 64-byte-aligned array per thread, as the plans' tile buffers (a std::vector is only
  // 16-byte aligned: every vector load would then straddle two cache lines).
  std::vector<StateVector> bufs;
  for (int t = 0; t < threads; ++t) bufs.emplace_back(kInCacheQubits, Parallel::serial());
  against_probe(st, s, threads, [&] {
#pragma omp parallel num_threads(threads)
    {
#ifdef _OPENMP
      const auto t = static_cast<std::uint64_t>(omp_get_thread_num()), nt = static_cast<std::uint64_t>(omp_get_num_threads());
#else
      const std::uint64_t t = 0, nt = 1;
#endif
      Amp* a = bufs[static_cast<std::size_t>(t)].data();
      for (std::uint64_t r = t; r < reps; r += nt) kernel(a, kInCacheQubits);
    }
  });
  st.counters["in_cache_gates"] = gates;
}

// One Grover iteration on n qubits as the QLA compiler emits it: oracle (X on the marked action's
// 0 bits, MCZ, the same X) then diffusion H^n X^n MCZ X^n H^n. qla::iterations builds registers
// of at most 16 qubits, so big registers get the same gate list from families::grover
// (tests/qla/test_compiler.cpp checks that the two agree).
Circuit grover(int n) {
  const std::uint64_t action = (std::uint64_t{0x5A5A5A5A5A5A5A5A} >> 3) & ((std::uint64_t{1} << n) - 1);
  if (n <= qla::kMaxRegisterQubits) {
    qla::IterationSpec spec;
    spec.num_qubits = n;
    spec.action = action;
    return qla::iterations(spec, 1);
  }
  return qlasim::families::grover(n, action, 1, false);
}

// Random circuit: 4n gates (or `count`), each a one-qubit gate (h, rx, rz, t) or a two-qubit gate (cx, cz,
// swap) on random qubits. Fixed seed.
Circuit random_circuit(int n, int count = 0) {
  std::mt19937_64 rng(1234);
  Circuit c(n);
  std::uniform_int_distribution<int> q(0, n - 1), kind(0, 6);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int i = 0; i < (count ? count : 4 * n); ++i) {
    const int a = q(rng);
    int b = q(rng);
    while (b == a) b = q(rng);
    switch (kind(rng)) {
      case 0: c.append(gates::h(a)); break;
      case 1: c.append(gates::rx(angle(rng), a)); break;
      case 2: c.append(gates::rz(angle(rng), a)); break;
      case 3: c.append(gates::t(a)); break;
      case 4: c.append(gates::cx(a, b)); break;
      case 5: c.append(gates::cz(a, b)); break;
      default: c.append(gates::swap(a, b)); break;
    }
  }
  return c;
}

constexpr int kBrickworkLayers = 12;


void circuit_gate_by_gate(benchmark::State& st, int n, int threads, Circuit c) {
  StateVector& s = state(n, threads);
  const Executor ex(par(threads));
  against_probe(st, s, threads, [&] { ex.run(c, s); });
  st.counters["gates"] = static_cast<double>(c.size());
}

// PlanOptions from QLASIM_BENCH_BLOCK="b,inner" (defaults otherwise), for tuning the block sizes.
PlanOptions plan_options() {
  PlanOptions o;
  if (const char* v = std::getenv("QLASIM_BENCH_BLOCK"); v && *v) {
    const std::string s(v);
    o.block_qubits = std::stoi(s);
    const auto comma = s.find(',');
    o.inner_block_qubits = comma == std::string::npos ? 0 : std::stoi(s.substr(comma + 1));
  }
  if (std::getenv("QLASIM_BENCH_NO_SEQUENCES")) o.sequences = false;
  // QLASIM_BENCH_FUSE_K=k fixes the dense fusion width (1 = none; default: the cost model's);
  // QLASIM_BENCH_NO_DIAG_RUNS=1 turns the one-pass diagonal runs off.
  if (const char* v = std::getenv("QLASIM_BENCH_FUSE_K"); v && *v) o.max_fused_qubits = std::stoi(v);
  if (std::getenv("QLASIM_BENCH_NO_DIAG_RUNS")) o.diagonal_runs = false;
  return o;
}

void circuit_plan(benchmark::State& st, int n, int threads, Circuit c, int layers = 0) {
  StateVector& s = state(n, threads);
  const Plan plan(c, n, plan_options());
  if (std::getenv("QLASIM_BENCH_DESCRIBE")) std::fprintf(stderr, "%s", plan.describe().c_str());
  against_probe(st, s, threads, [&] { plan.run(s, par(threads)); });
  st.counters["gates"] = static_cast<double>(c.size());
  st.counters["passes"] = static_cast<double>(plan.num_passes());
  if (layers) st.counters["layers"] = layers;
}

// Planning time alone (no state): a random circuit of 10^5 gates (the random circuit's gate mix)
// on n qubits.
void plan_build(benchmark::State& st, int n, const Circuit& c) {
  for (auto _ : st) {
    const Plan plan(c, n, plan_options());
    benchmark::DoNotOptimize(plan.num_passes());
  }
  st.counters["gates"] = static_cast<double>(c.size());
}

int env_int(const char* var, int fallback) {
  const char* v = std::getenv(var);
  return v && *v ? std::stoi(v) : fallback;
}

// Repetitions of every big-register figure (QLASIM_BENCH_REPS, default 3); the table reports the
// repetition with the median sweeps.
int big_reps() { return env_int("QLASIM_BENCH_REPS", 3); }

void register_big(int n, int threads, bool all_targets, bool floors) {
  auto reg = [&](const std::string& fig, auto fn) {
    benchmark::RegisterBenchmark(name(fig, n, threads).c_str(), fn)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(big_reps())
        ->MinTime(0.02);
  };
  // Gate-by-gate circuits cost ~100 sweeps: one repetition of one iteration from n = 26 up, none at 28.
  auto reg_slow = [&](const std::string& fig, auto fn) {
    if (n >= 28) return;
    benchmark::RegisterBenchmark(name(fig, n, threads).c_str(), fn)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(n >= 26 ? 1 : big_reps())
        ->Iterations(1);
  };
  benchmark::RegisterBenchmark(name("probe", n, threads).c_str(), [=](benchmark::State& st) { probe(st, n, threads); })
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond)
      ->Repetitions(big_reps())
      ->MinTime(0.02);
  std::vector<int> targets;
  if (all_targets) {
    for (int q = 0; q < n; ++q) targets.push_back(q);
  } else {
    targets = {0, 1, 2, 3, n / 2, n - 1};
  }
  for (int q : targets) reg("h q" + std::to_string(q), [=](benchmark::State& st) { gate(st, n, threads, gates::h(q)); });
  reg("rz q0", [=](benchmark::State& st) { gate(st, n, threads, gates::rz(0.3, 0)); });
  reg("rz q" + std::to_string(n - 1), [=](benchmark::State& st) { gate(st, n, threads, gates::rz(0.3, n - 1)); });
  reg("t q0", [=](benchmark::State& st) { gate(st, n, threads, gates::t(0)); });
  reg("t q" + std::to_string(n - 1), [=](benchmark::State& st) { gate(st, n, threads, gates::t(n - 1)); });
  reg("x q0", [=](benchmark::State& st) { gate(st, n, threads, gates::x(0)); });
  reg("x q" + std::to_string(n - 1), [=](benchmark::State& st) { gate(st, n, threads, gates::x(n - 1)); });
  reg("cx 0,1", [=](benchmark::State& st) { gate(st, n, threads, gates::cx(0, 1)); });
  reg("cx 1,0", [=](benchmark::State& st) { gate(st, n, threads, gates::cx(1, 0)); });
  reg("cx " + std::to_string(n - 2) + "," + std::to_string(n - 1),
      [=](benchmark::State& st) { gate(st, n, threads, gates::cx(n - 2, n - 1)); });
  reg("cx 0," + std::to_string(n - 1), [=](benchmark::State& st) { gate(st, n, threads, gates::cx(0, n - 1)); });
  reg("cz 0," + std::to_string(n - 1), [=](benchmark::State& st) { gate(st, n, threads, gates::cz(0, n - 1)); });
  reg("swap 0,1", [=](benchmark::State& st) { gate(st, n, threads, gates::swap(0, 1)); });
  reg("swap 0," + std::to_string(n - 1), [=](benchmark::State& st) { gate(st, n, threads, gates::swap(0, n - 1)); });
  reg("swap " + std::to_string(n - 2) + "," + std::to_string(n - 1),
      [=](benchmark::State& st) { gate(st, n, threads, gates::swap(n - 2, n - 1)); });
  {
    std::vector<Qubit> controls;
    for (int q = 0; q < n - 1; ++q) controls.push_back(q);
    const Gate mcz = gates::mcz(controls, n - 1);
    benchmark::RegisterBenchmark(name("mcz all", n, threads).c_str(),
                                 [=](benchmark::State& st) { gate_alone(st, n, threads, mcz); })
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond)
        ->Repetitions(big_reps());
  }
  const Circuit g = grover(n), r = random_circuit(n);
  reg_slow("grover gate-by-gate", [=](benchmark::State& st) { circuit_gate_by_gate(st, n, threads, g); });
  reg("grover plan", [=](benchmark::State& st) { circuit_plan(st, n, threads, g); });
  reg_slow("random gate-by-gate", [=](benchmark::State& st) { circuit_gate_by_gate(st, n, threads, r); });
  reg("random plan", [=](benchmark::State& st) { circuit_plan(st, n, threads, r); });
  const Circuit bw = brickwork(n, kBrickworkLayers), f = qft(n);
  reg("brickwork plan", [=](benchmark::State& st) { circuit_plan(st, n, threads, bw, kBrickworkLayers); });
  reg("qft plan", [=](benchmark::State& st) { circuit_plan(st, n, threads, f); });
  // The floors of the kernels the brickwork and QFT plans spend their time in (docs/performance.md,
  // "Where the missed targets stand"): five rx gates in one register sequence (qubits 0-4, as a
  // brickwork stage runs them), an H followed by the QFT's controlled phases on the top qubit of
  // the array in one phase-run pass, and a general complex 2x2 on qubit 6 alone.
  if (floors && n > kInCacheQubits) {
    const double c = std::cos(0.15), sn = std::sin(0.15);
    const std::vector<Amp> rx5 = [&] {
      std::vector<Amp> m;
      for (int i = 0; i < 5; ++i) m.insert(m.end(), {Amp(c, 0), Amp(0, -sn), Amp(0, -sn), Amp(c, 0)});
      return m;
    }();
    const std::vector<int> rows = {0, 1, 2, 3, 4};
    reg("in-cache rx sequence", [=](benchmark::State& st) {
      in_cache(st, n, threads, 5, [&](Amp* a, int m) { kernels::apply_sequence(a, m, rows, rx5.data(), Parallel::serial()); });
    });
    const int top = kInCacheQubits - 1;
    std::vector<kernels::PhaseTerm> cps;
    for (int j = 0; j < top; ++j)
      cps.push_back({(std::uint64_t{1} << top) | (std::uint64_t{1} << j), (std::uint64_t{1} << top) | (std::uint64_t{1} << j),
                     std::polar(1.0, std::numbers::pi / std::ldexp(1.0, top - j))});
    const double s2 = std::sqrt(0.5);
    const std::array<Amp, 4> h = {s2, s2, s2, -s2};
    reg("in-cache h+phase run", [=](benchmark::State& st) {
      in_cache(st, n, threads, 1 + top, [&](Amp* a, int m) { kernels::apply_phase_terms(a, m, cps, Parallel::serial(), top, h.data()); });
    });
    // u3(0.7, 0.3, 0.5): unitary, so repeated calls keep the array's norm.
    const double ct = std::cos(0.35), sn35 = std::sin(0.35);
    const std::array<Amp, 4> m2 = {Amp(ct, 0), -std::polar(sn35, 0.5), std::polar(sn35, 0.3), std::polar(ct, 0.8)};
    reg("in-cache 2x2 complex", [=](benchmark::State& st) {
      in_cache(st, n, threads, 1, [&](Amp* a, int m) { kernels::apply_1q(a, m, 6, m2.data(), {}, Parallel::serial()); });
    });
    // The kernels behind Plan's cost model (simulator/plan_fusion.cpp, kDenseCost and the phase runs'
    // costs), one thread only: a real 2x2, dense k-qubit unitaries (complex, and rx-like with a
    // real even and imaginary odd part) on qubits 0..k-1 and 6..6+k-1, and phase runs without a
    // matrix whose terms lie on the low 8 bits or above them.
    if (threads == 1) {
      const std::array<Amp, 4> ry = {Amp(ct, 0), Amp(-sn35, 0), Amp(sn35, 0), Amp(ct, 0)};
      reg("in-cache 2x2 real", [=](benchmark::State& st) {
        in_cache(st, n, threads, 1, [&](Amp* a, int m) { kernels::apply_1q(a, m, 6, ry.data(), {}, Parallel::serial()); });
      });
      for (int k = 2; k <= kernels::kMaxRegisterDense; ++k) {
        const auto dim = std::size_t{1} << k;
        std::vector<Amp> complex_u(dim * dim), parity_u(dim * dim);
        for (std::size_t row = 0; row < dim; ++row)  // a DFT (unitary); rx-like: the kron of k rx
          for (std::size_t col = 0; col < dim; ++col) {
            complex_u[row * dim + col] =
                std::polar(std::pow(2.0, -k / 2.0), 2.0 * std::numbers::pi * double(row * col) / double(dim));
            const int odd = std::popcount(row ^ col);
            Amp e = std::pow(ct, k - odd) * std::pow(sn35, odd);
            for (int j = 0; j < odd; ++j) e *= Amp(0, -1);
            parity_u[row * dim + col] = e;
          }
        for (int base : {0, 6}) {
          std::vector<int> qs;
          for (int j = 0; j < k; ++j) qs.push_back(base + j);
          const std::string where = base == 0 ? " low" : " high";
          reg("in-cache dense k=" + std::to_string(k) + where, [=](benchmark::State& st) {
            in_cache(st, n, threads, 1, [&](Amp* a, int m) { kernels::apply_dense(a, m, qs, complex_u.data(), {}, Parallel::serial()); });
          });
          reg("in-cache dense rx-like k=" + std::to_string(k) + where, [=](benchmark::State& st) {
            in_cache(st, n, threads, 1, [&](Amp* a, int m) { kernels::apply_dense(a, m, qs, parity_u.data(), {}, Parallel::serial()); });
          });
        }
      }
      for (int base : {0, 8}) {
        std::vector<kernels::PhaseTerm> czs;  // cz on neighbour pairs of 5 qubits from `base`
        for (int j = base; j < base + 4; ++j)
          czs.push_back({std::uint64_t{3} << j, std::uint64_t{3} << j, Amp(-1.0, 0.0)});
        reg(std::string("in-cache phase run") + (base == 0 ? " low" : " high"), [=](benchmark::State& st) {
          in_cache(st, n, threads, 4, [&](Amp* a, int m) { kernels::apply_phase_terms(a, m, czs, Parallel::serial()); });
        });
      }
    }
  }
  if (threads == 1) {
    const Circuit big = random_circuit(n, 100000);
    benchmark::RegisterBenchmark(name("plan build 1e5 gates", n, threads).c_str(),
                                 [=](benchmark::State& st) { plan_build(st, n, big); })
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(big_reps())
        ->Iterations(1);
  }
}

// ---- tiny registers ----

Circuit tiny_update(int n) {
  qla::IterationSpec spec;
  spec.num_qubits = n;
  spec.action = (std::uint64_t{1} << n) - 2;
  return qla::register_circuit(spec, 1);  // H^n then one Grover iteration
}

// Compiled program, gate by gate (no fusion): |0..0>, H^n, one iteration, probabilities.
void tiny_compiled(benchmark::State& st, int n, bool fuse) {
  const CompiledCircuit cc(tiny_update(n), fuse);
  alignas(64) Amp a[32];
  double p[32];
  for (auto _ : st) {
    set_zero_state(a, n);
    cc.run(a);
    probabilities(a, n, p);
    benchmark::DoNotOptimize(p);
    benchmark::ClobberMemory();
  }
  st.counters["gates"] = static_cast<double>(cc.num_ops());
}

// The same through the general Executor on a StateVector (what a caller without the fast path pays).
void tiny_executor(benchmark::State& st, int n) {
  const Circuit c = tiny_update(n);
  StateVector s(n, Parallel::serial());
  const Executor ex(Parallel::serial());
  std::vector<double> p;
  for (auto _ : st) {
    s.set_basis_state(0);
    ex.run(c, s);
    p = probabilities(s, Parallel::serial());
    benchmark::DoNotOptimize(p.data());
  }
}

// A bank of 1024 registers all updated by one compiled iteration: time per register.
void tiny_bank(benchmark::State& st, int n) {
  qla::IterationSpec spec;
  spec.num_qubits = n;
  spec.action = 1;
  const CompiledCircuit cc(qla::iterations(spec, 1));
  AmplitudeBank bank(n, 1024);
  for (auto _ : st) {
    bank.apply_all(cc);
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * 1024);
}

// The QLA update path as the learner calls it today: qla::RegisterBank::apply (copies the
// register into a StateVector, Executor::run, copies back), one Grover iteration on a 2..5 qubit
// register of a bank of 169 states (paper13 has 13 x 13 cells).
void qla_update_executor(benchmark::State& st, int n) {
  qla::RegisterBank bank(169, 1 << n, false);
  const std::uint32_t id = bank.update_id(qla::UpdateKey{1, 1, false, 0, 0});
  int s = 0;
  for (auto _ : st) {
    bank.apply(s, id);
    s = (s + 1) % 169;
  }
}

// The same update through the fast path: the compiled update circuit run in place on the bank slot.
void qla_update_compiled(benchmark::State& st, int n) {
  qla::IterationSpec spec;
  spec.num_qubits = n;
  spec.action = 1;
  const CompiledCircuit cc(qla::iterations(spec, 1));
  AmplitudeBank bank(n, 169);
  std::size_t s = 0;
  for (auto _ : st) {
    cc.run(bank.data(s));
    s = s + 1 == 169 ? 0 : s + 1;
    benchmark::ClobberMemory();
  }
}

// Where a register update should leave CompiledCircuit for Plan (qla/register.cpp,
// kPlanRegisterQubits): one Grover iteration (the QLA compiler's gates) on an n-qubit register of a
// bank, serially, through either executor. Banks of 169 registers up to 10 qubits (paper13's
// cells), 4 above (the bank stays a few MiB).
void register_update(benchmark::State& st, int n, bool plan) {
  qla::IterationSpec spec;
  spec.num_qubits = n;
  spec.action = 1;
  const Circuit c = qla::iterations(spec, 1);
  const CompiledCircuit cc(c);
  const Plan p(c, n);
  const std::size_t count = n <= 10 ? 169 : 4;
  AmplitudeBank bank(n, count);
  std::size_t s = 0;
  for (auto _ : st) {
    if (plan)
      p.run(bank.data(s), Parallel::serial());
    else
      cc.run(bank.data(s));
    s = s + 1 == count ? 0 : s + 1;
    benchmark::ClobberMemory();
  }
  st.counters["gates"] = static_cast<double>(c.size());
  st.counters["passes"] = static_cast<double>(p.num_passes());
}

void register_tiny() {
  for (int n = 2; n <= qla::kMaxRegisterQubits; ++n)
    for (bool plan : {false, true})
      benchmark::RegisterBenchmark(
          ((plan ? "register update plan" : "register update compiled") + ("/n:" + std::to_string(n)) + "/threads:1")
              .c_str(),
          [=](benchmark::State& st) { register_update(st, n, plan); })
          ->Unit(benchmark::kNanosecond)
          ->Repetitions(env_int("QLASIM_BENCH_TINY_REPS", 10))
          ->MinTime(0.05);
  for (int n = 2; n <= 5; ++n) {
    const std::string sn = "/n:" + std::to_string(n) + "/threads:1";
    auto reg = [&](const std::string& fig, auto fn) {
      benchmark::RegisterBenchmark((fig + sn).c_str(), fn)
          ->Unit(benchmark::kNanosecond)
          ->Repetitions(env_int("QLASIM_BENCH_TINY_REPS", 10))
          ->MinTime(0.05);
    };
    reg("tiny compiled", [=](benchmark::State& st) { tiny_compiled(st, n, false); });
    reg("tiny compiled+fused", [=](benchmark::State& st) { tiny_compiled(st, n, true); });
    reg("tiny executor", [=](benchmark::State& st) { tiny_executor(st, n); });
    reg("tiny bank per register", [=](benchmark::State& st) {
      tiny_bank(st, n);
    });
    reg("qla update executor", [=](benchmark::State& st) { qla_update_executor(st, n); });
    reg("qla update compiled", [=](benchmark::State& st) { qla_update_compiled(st, n); });
  }
}

// Learning throughput: `agent` on paper13 through the gate path, as `qlasim learn` runs it.
// 4 seeds (so 2 threads have work each), QLASIM_BENCH_LEARN_EPISODES episodes (default 300).
// Reported: env_steps_per_s (all threads together) and per_thread (divided by the thread count).
void learn_throughput(benchmark::State& st, const std::string& agent, int threads) {
  qla::ExperimentConfig cfg;
  cfg.map = "paper13";
  cfg.agents = {agent};
  cfg.episodes = env_int("QLASIM_BENCH_LEARN_EPISODES", 300);
  cfg.seeds = 4;
  cfg.threads = threads;
  std::uint64_t steps = 0;
  for (auto _ : st) {
    const qla::ExperimentResult r = qla::run_experiment(cfg);
    for (const auto& a : r.agents) steps += a.env_steps;
    benchmark::DoNotOptimize(steps);
  }
  const auto total = static_cast<double>(steps);
  st.counters["env_steps_per_s"] = benchmark::Counter(total, benchmark::Counter::kIsRate);
  st.counters["per_thread"] = benchmark::Counter(total / threads, benchmark::Counter::kIsRate);
}

void register_learning() {
  for (const char* agent : {"qla", "qla-phase"})
    for (int t : {1, 2}) {
      const std::string name = std::string("learn ") + agent + " paper13/n:2/threads:" + std::to_string(t);
      benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& st) { learn_throughput(st, agent, t); })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1)
          ->Repetitions(env_int("QLASIM_BENCH_LEARN_REPS", 3))
          ->UseRealTime();
    }
}

std::vector<int> env_list(const char* var, std::vector<int> fallback) {
  const char* v = std::getenv(var);
  if (!v || !*v) return fallback;
  std::vector<int> out;
  std::string s(v);
  std::size_t pos = 0;
  while (pos < s.size()) {
    const std::size_t comma = s.find(',', pos);
    out.push_back(std::stoi(s.substr(pos, comma - pos)));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  // QLASIM_BENCH_QUBITS (default 20,24,26,28) and QLASIM_BENCH_THREADS (default 1,2).
  const auto sizes = env_list("QLASIM_BENCH_QUBITS", {20, 24, 26, 28});
  for (int n : sizes)
    if (n < 8 || n > 30) {
      std::fprintf(stderr, "bench_simulator: QLASIM_BENCH_QUBITS has %d, allowed 8..30\n", n);
      return 2;
    }
  const auto threads = env_list("QLASIM_BENCH_THREADS", {1, 2});
  register_tiny();
  register_learning();
  // The in-cache floors do not depend on n (only their yardstick does): once, at n = 24, or at the
  // largest size asked for when 24 is not among them (from 16 qubits, more than the arrays' 15).
  const int floors_n = std::find(sizes.begin(), sizes.end(), 24) != sizes.end() ? 24 : *std::max_element(sizes.begin(), sizes.end());
  for (int n : sizes)
    for (int t : threads) register_big(n, t, n == 24, n == floors_n);
  benchmark::AddCustomContext("simd", kernels::simd_name());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  g_state.reset();
  return 0;
}
