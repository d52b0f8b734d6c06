// qlasim run / convert: OpenQASM in and out (issue 3).
//
// run: parse, simulate, print probabilities (of the state before the final measurements),
// counts (--shots), amplitudes (--statevector), as a table or as JSON.
// convert: parse and print as OpenQASM 2.0 or 3.0.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <queue>
#include <sstream>
#include <nlohmann/json.hpp>

#include "circuit/error.hpp"
#include "circuit/io.hpp"
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/qasm.hpp"
#include "simulator/classical.hpp"
#include "simulator/executor.hpp"
#include "simulator/run.hpp"
#include "simulator/measure.hpp"
#include "simulator/program_runner.hpp"
#include "simulator/state_vector.hpp"
#include "simulator/sweep_probe.hpp"
#include "tools/commands.hpp"
#include "tools/mpi_hooks.hpp"
#include "tools/noise_cli.hpp"

namespace qlasim::cli {
namespace {

// The bits of a bitstring, leftmost first: "q[2]..q[0]", or "q[0]" for one bit.
std::string bit_order(const std::string& reg, int bits) {
  if (bits <= 0) return reg == "c" ? "empty (no classical bits)" : "empty (no qubits)";
  const std::string last = reg + "[" + std::to_string(bits - 1) + "]";
  return bits == 1 ? last : last + ".." + reg + "[0]";
}

constexpr int kListAllUpTo = 20;  // registers above this size never list all 2^n states

struct RunOptions {
  std::string file;
  std::uint64_t shots = 0;
  std::uint64_t seed = 0;
  bool seed_given = false;
  bool statevector = false;
  bool json = false;
  std::size_t top = 0;  // 0 = default
  double threshold = 1e-10;
  qasm::Limits limits;
  std::vector<std::string> params;  // --param name=value (OpenQASM 3 inputs)
  NoiseRunOptions noise;  // --noise, --method (tools/cmd_noise.cpp)
  ExecutionOptions exec;  // --no-fusion, --shot-by-shot, --branch-memory-mib
};

// --param name=value, repeatable: values of the program's `input` declarations.
qasm::Inputs parse_params(const std::vector<std::string>& params) {
  qasm::Inputs inputs;
  for (const auto& p : params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InvalidArgument("--param '" + p + "': expected NAME=VALUE (the name of an 'input' declaration)");
    if (!inputs.emplace(p.substr(0, eq), p.substr(eq + 1)).second)
      throw InvalidArgument("--param '" + p + "': '" + p.substr(0, eq) + "' is given twice");
  }
  return inputs;
}

// --max-ops / --max-file-mib / --max-loop-iterations / --max-subroutine-calls: the reader's limits that a user may
// legitimately need to raise.
void add_limit_options(CLI::App* cmd, qasm::Limits& limits) {
  static const qasm::Limits defaults;
  cmd->add_option("--max-ops", limits.max_operations,
                  "Refuse circuits with more operations than N (default " + std::to_string(defaults.max_operations) + ")")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 32));
  cmd->add_option_function<std::size_t>(
         "--max-file-mib",
         [&limits](std::size_t mib) { limits.max_file_bytes_qasm2 = limits.max_file_bytes_qasm3 = mib << 20; },
         "Refuse input files larger than N MiB, OpenQASM 2.0 and 3 alike (default " +
             std::to_string(defaults.max_file_bytes_qasm2 >> 20) + " for 2.0, " +
             std::to_string(defaults.max_file_bytes_qasm3 >> 20) + " for 3 and files without a header)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 14));
  cmd->add_option("--max-loop-iterations", limits.max_loop_iterations,
                  "OpenQASM 3: refuse programs whose loops run more than N iterations in one run (all loops, per "
                  "shot; default " + std::to_string(defaults.max_loop_iterations) + ")")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 40));
  cmd->add_option("--max-subroutine-calls", limits.max_subroutine_calls,
                  "OpenQASM 3: refuse programs that make more than N subroutine calls in one run (all calls, per "
                  "shot; default " + std::to_string(defaults.max_subroutine_calls) + ")")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 40));
}

nlohmann::json amp_json(const Amp& a) { return nlohmann::json::array({a.real(), a.imag()}); }

// A program with run-time classical control: interpreted once per shot (counts only).
void run_dynamic(const RunOptions& o, const qasm::Program& program) {
  if (o.statevector)
    throw InvalidArgument("run: --statevector needs a program without run-time classical control ('" + o.file +
                          "' has it: " + program.dynamic_reason() + ")");
  std::uint64_t shots = o.shots;
  if (shots == 0) {
    shots = 1024;
    std::cerr << "qlasim: note: the program has run-time classical control; sampling " << shots
              << " shots (set the number with --shots)\n";
  }
  Rng rng(o.seed_given ? o.seed : cli_fresh_seed());
  int n = 0, m = 0;
  bool by_bits = false;
  StateMachineOptions machine;
  machine.plans = o.exec.fusion;  // --no-fusion: every gate applied as it comes, for comparison
  const auto counts = cli_run_program(program, shots, rng, &n, &m, machine, &by_bits);  // split over the ranks under mpirun
  if (o.json) {
    nlohmann::json j{{"num_qubits", n}, {"num_clbits", m}, {"shots", shots}, {"counts", counts}};
    std::cout << j.dump() << '\n';
    return;
  }
  std::vector<std::pair<std::string, std::uint64_t>> rows(counts.begin(), counts.end());
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  const std::size_t top = o.top != 0 ? o.top : 0;
  const std::size_t shown = top == 0 ? rows.size() : std::min(rows.size(), top);
  std::cout << "# " << shots << " shots (run-time classical control, one run per shot); bitstrings are "
            << (by_bits ? bit_order("c", m) : bit_order("q", n)) << '\n';
  const std::size_t width = std::max<std::size_t>(rows.empty() ? 0 : rows[0].first.size(), 9);
  std::cout << std::left << std::setw(static_cast<int>(width)) << "bitstring" << "  count\n";
  for (std::size_t i = 0; i < shown; ++i)
    std::cout << std::left << std::setw(static_cast<int>(width)) << rows[i].first << "  " << rows[i].second << '\n';
  if (shown < rows.size()) std::cout << "# " << rows.size() - shown << " more outcomes not shown (--top)\n";
}

// QLASIM_SWEEP_PROBE=1 (tools/bench/cli): the yardstick of the CLI speed figures, measured on the
// final state of this run (simulator/sweep_probe.hpp; the state is unchanged), on standard error.
void print_sweep_probe(StateVector& state) {
  if (!std::getenv("QLASIM_SWEEP_PROBE")) return;
  const int threads = parallel_threads(Parallel{});  // the team the run's kernels used
  std::cerr << "qlasim: sweep probe: " << median_sweep_seconds(state, threads) << " s (median of 9 in-place sweeps of "
            << state.size() << " amplitudes, " << threads << " thread" << (threads == 1 ? "" : "s") << ")\n";
}

void run_command(const RunOptions& o) {
  const qasm::Limits& limits = o.limits;
  const std::string text = cli_read_source(o.file, limits);
  const qasm::Program program =
      qasm::load(text, o.file == "-" ? std::string("<stdin>") : o.file, limits, parse_params(o.params));
  if (!program.is_static()) {
    if (!o.noise.model.empty())
      throw InvalidArgument("run: --noise needs a program that lowers to a circuit; '" + o.file +
                            "' needs run-time classical control (" + program.dynamic_reason() + ")");
    return run_dynamic(o, program);
  }
  const Circuit& c = program.circuit();
  const int n = c.num_qubits();
  const bool dynamic = is_dynamic(c);
  if (o.statevector && dynamic)
    throw InvalidArgument("run: --statevector needs a circuit without mid-circuit measurement, reset or if ('" + o.file +
                          "' has them); use --shots");
  if (dynamic && o.shots == 0)
    std::cerr << "qlasim: note: the circuit has mid-circuit measurement, reset or if; sampling " << kDefaultDynamicShots
              << " shots (set the number with --shots)\n";
  Rng rng(o.seed_given ? o.seed : cli_fresh_seed());
  if (!o.noise.model.empty() &&
      run_noise_command(c, o.noise, (dynamic && o.shots == 0) ? kDefaultDynamicShots : o.shots, o.statevector, o.json,
                        o.threshold, rng))
    return;
  const bool list_all = n <= kListAllUpTo;
  const std::size_t top = o.top != 0 ? o.top : (list_all ? 0 : 20);
  // Split over the ranks under mpirun (where a register too big to list whole is never gathered:
  // the ranks merge their listings), else the executor of simulator/run.hpp; both with this
  // command's --no-fusion / --shot-by-shot / --branch-memory-mib.
  CliRun cr = cli_run_circuit(c, o.shots, rng, {list_all, o.threshold, top}, o.exec);
  if (!is_output_rank()) return;
  if (cr.run.state) print_sweep_probe(*cr.run.state);
  const CircuitRun& r = cr.run;
  const std::optional<StateVector>& state = r.state;
  const std::uint64_t shots = r.shots;
  const std::map<std::string, std::uint64_t>& counts = r.counts;
  // The basis states to list (none for a dynamic circuit, which has no single final state), made
  // only where they are printed: JSON gives a small register's probabilities whole, and the text
  // output of a run with shots gives only the counts.
  std::uint64_t above = cr.above;
  std::optional<std::vector<BasisEntry>> entries = cr.listing;
  const bool lists = o.json ? !list_all : shots == 0;
  if (state && lists) entries = select_states(state->amplitudes(), o.threshold, top, above);

  if (o.json) {
    nlohmann::json j;
    j["num_qubits"] = n;
    j["num_clbits"] = c.num_clbits();
    if (!o.noise.model.empty()) j["method"] = "statevector";  // a noise model that does nothing here
    const ExecutionStats& x = r.execution;
    j["branches"] = x.branches;
    j["execution"] = {{"method", x.method},         {"fusion", x.fusion},
                      {"segments", x.segments},     {"deferred", x.deferred},
                      {"swaps_elided", x.swaps_elided},
                      {"branches", x.branches},     {"certain_outcomes", x.certain},
                      {"shot_by_shot", x.shot_by_shot}, {"max_live_states", x.max_live_states}};
    if (list_all && state) {
      std::vector<double> probs = probabilities(*state);
      j["probabilities"] = probs;
      if (o.statevector) {
        nlohmann::json amps = nlohmann::json::array();
        for (std::uint64_t i = 0; i < state->size(); ++i) amps.push_back(amp_json((*state)[i]));
        j["amplitudes"] = amps;
      }
    } else if (entries) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& e : *entries) {
        nlohmann::json item{{"index", e.index}, {"bitstring", bitstring(e.index, n)}, {"probability", e.probability}};
        if (o.statevector) item["amplitude"] = amp_json(e.amplitude);
        list.push_back(item);
      }
      j["top"] = list;
      j["omitted"] = above - entries->size();
      j["threshold"] = o.threshold;
    }
    if (shots > 0) {
      j["shots"] = shots;
      j["counts"] = counts;
    }
    std::cout << j.dump() << '\n';
    return;
  }

  if (shots > 0) {
    std::vector<std::pair<std::string, std::uint64_t>> rows(counts.begin(), counts.end());
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    const std::size_t shown = (top == 0) ? rows.size() : std::min(rows.size(), top);
    const bool clbits = r.measures;
    std::cout << "# " << shots << " shots; bitstrings are "
              << (clbits ? bit_order("c", c.num_clbits()) : bit_order("q", n)) << '\n';
    const std::size_t width = std::max<std::size_t>(rows.empty() ? 0 : rows[0].first.size(), 9);
    std::cout << std::left << std::setw(static_cast<int>(width)) << "bitstring" << "  count\n";
    for (std::size_t i = 0; i < shown; ++i)
      std::cout << std::left << std::setw(static_cast<int>(width)) << rows[i].first << "  " << rows[i].second << '\n';
    if (shown < rows.size()) std::cout << "# " << rows.size() - shown << " more outcomes not shown (--top)\n";
    return;
  }

  if (!entries) return;  // not reached: a run without shots has a final state
  std::cout << "# " << n << " qubit" << (n == 1 ? "" : "s");
  if (n > 0) std::cout << "; bitstrings are " << bit_order("q", n);
  if (r.has_final_measures) std::cout << "; probabilities before the final measurements";
  std::cout << '\n';
  const int width = std::max(n, 9);
  std::cout << std::left << std::setw(width) << "bitstring" << "  probability";
  if (o.statevector) std::cout << "  amplitude";
  std::cout << '\n';
  for (const auto& e : *entries) {
    std::cout << std::left << std::setw(width) << bitstring(e.index, n) << "  ";
    if (o.statevector) std::cout << std::setw(11);
    std::cout << std::setprecision(6) << e.probability;
    if (o.statevector) {
      const Amp a = e.amplitude;
      std::ostringstream amp;
      amp << std::setprecision(6) << a.real() << (a.imag() < 0 ? "-" : "+") << std::abs(a.imag()) << "i";
      std::cout << "  " << amp.str();
    }
    std::cout << '\n';
  }
  if (above > entries->size())
    std::cout << "# " << above - entries->size() << " more states with probability > " << o.threshold
              << " not shown (--top K to list more)\n";
}

void convert_command(const std::string& in, const std::string& to, const std::string& out,
                     const qasm::Limits& limits, const std::vector<std::string>& params) {
  if (!out.empty() && out != "-") {
    // -o names a file in an existing folder: a missing folder is refused (not created), before
    // anything is read.
    namespace fs = std::filesystem;
    const fs::path parent = fs::path(out).has_parent_path() ? fs::path(out).parent_path() : fs::path(".");
    std::error_code ec;
    const fs::file_status st = fs::status(parent, ec);
    if (!fs::exists(st))  // (a parent that is not a folder is reported by write_file_atomic)
      throw IoError("cannot write '" + out + "': folder '" + parent.string() + "' does not exist; allowed: a file in an "
                    "existing folder (convert does not create folders)");
  }
  const qasm::Program program = qasm::load_file(in, limits, parse_params(params));
  // A program with run-time control has no Circuit: 2.0 cannot say it (circuit() refuses, naming
  // the construct); 3.0 is written as the program itself.
  const std::string text = to == "qasm2" ? qasm::to_qasm2(program.circuit()) : program.to_qasm3();
  if (out.empty() || out == "-") {
    std::cout << text;
    return;
  }
  write_file_atomic(out, text);
}

}  // namespace

void add_qasm_commands(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  auto* run = app.add_subcommand("run", "Simulate an OpenQASM 2.0 or 3.0 file and print its outcome probabilities");
  run->add_option("file", opts->file, "OpenQASM file ('-' reads standard input)")->required();
  run->add_option("--shots", opts->shots, "Sample N outcomes and print their counts instead of probabilities")
      ->check(CLI::Range(std::uint64_t{1}, kMaxShots));
  auto* seed = run->add_option("--seed", opts->seed, "Seed of the random generator (default: random)")
                   ->check(not_negative("0..18446744073709551615"))
                   ->check(fits_u64());
  run->add_flag("--statevector", opts->statevector, "Also print the amplitudes of the final state");
  run->add_flag("--json", opts->json,
                "Print JSON: num_qubits, probabilities (by basis index), counts (with --shots), amplitudes");
  run->add_option("--top", opts->top,
                  "List only the K most probable states (default: all for up to 20 qubits, 20 above)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20));
  run->add_option("--threshold", opts->threshold, "Hide states with probability at or below P (default 1e-10)")
      ->check(CLI::Range(0.0, 1.0));
  add_limit_options(run, opts->limits);
  run->add_option("--param", opts->params, "Value of an OpenQASM 3 'input' declaration: NAME=VALUE (repeatable)");
  add_noise_options(run, opts->noise);
  run->add_flag_function(
      "--no-fusion",
      [opts](std::int64_t) {
        opts->exec.fusion = false;
        opts->exec.elide_swaps = false;
      },
      "Run the unitary segments (of a run-time 3.0 program: the stretches between measurements) gate by gate "
      "instead of through fused, cache-blocked plans, every SWAP applied as written (for comparison)");
  run->add_flag_function(
      "--shot-by-shot",
      [opts](std::int64_t) {
        opts->exec.branch = false;
        opts->exec.defer_measurements = false;
      },
      "Run a dynamic circuit one shot at a time from its first mid-circuit operation: no deferral of "
      "measurements, no branching (for comparison)");
  run->add_option_function<std::uint64_t>(
         "--branch-memory-mib", [opts](std::uint64_t mib) { opts->exec.branch_memory_bytes = mib << 20; },
         "Memory for the states of live branches of a dynamic circuit, in MiB (default: half the available "
         "memory; under mpirun the same, for the whole state over the ranks); beyond it shots run one by one")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 30));
  run->footer(
      "Bitstrings are written q[n-1]..q[0] (qubit 0 is the least significant bit of a basis index).\n"
      "Probabilities are those of the state just before the final measurements. Measures and resets\n"
      "that nothing later depends on are moved to the end. A circuit with mid-circuit measure, reset or\n"
      "if is sampled with 1024 shots unless --shots is given: the shots branch at uncertain outcomes\n"
      "(one run of each branch; --json reports branches) and share certain ones. OpenQASM 3 programs\n"
      "with run-time classical control are interpreted once per shot.");
  run->callback([opts, seed] {
    opts->seed_given = seed->count() > 0;
    run_command(*opts);
  });

  auto in = std::make_shared<std::string>();
  auto to = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto* convert = app.add_subcommand("convert", "Read OpenQASM 2.0 or 3.0 and write it as OpenQASM 2.0 or 3.0");
  convert->add_option("input", *in, "OpenQASM file ('-' reads standard input)")->required();
  convert->add_option("--to", *to, "Output language: qasm2 or qasm3")->required()->check(CLI::IsMember({"qasm2", "qasm3"}));
  convert->add_option("-o,--output", *out, "Output file (default: standard output)");
  auto limits = std::make_shared<qasm::Limits>();
  add_limit_options(convert, *limits);
  convert->footer(
      "OpenQASM 3 input is written as its lowered circuit: loops unrolled, subroutines inlined,\n"
      "constants folded. A program with run-time classical control (while on a measured bit, ...)\n"
      "is written to 3.0 as the program itself (loops, subroutines and conditions kept), and refused\n"
      "for 2.0 with the position of the construct 2.0 cannot express.");
  auto params = std::make_shared<std::vector<std::string>>();
  convert->add_option("--param", *params, "Value of an OpenQASM 3 'input' declaration: NAME=VALUE (repeatable)");
  convert->callback([in, to, out, limits, params] { convert_command(*in, *to, *out, *limits, *params); });
}

}  // namespace qlasim::cli
