#pragma once
// Running a whole circuit the way `qlasim run` does, for every front end (the CLI, the Python
// module).
//
//  1. Deferral: measures and resets that no later operation depends on (no later gate, measure
//     or condition on that qubit, no later condition reading or measure writing that bit) move to
//     the end, in their order. Interleaved `h q[i]; measure q[i]` is then sampled once.
//  1b. Swap elision (before the deferral, which it can help): ops followed by a SWAP equal the
//     SWAP followed by the same ops with its two qubits exchanged; at the start the SWAP acts on
//     |0...0> and changes nothing. So every uncontrolled, unconditioned SWAP is dropped and the
//     earlier ops relabelled (circuit/passes/swaps.hpp); the final state and the outcomes are
//     exactly the circuit's. A QFT's closing reversal is free. Not in run-time OpenQASM 3
//     programs (program_runner.hpp) or noisy runs (simulator/noise), which run ops as written.
//  2. The trailing measures and resets are classical post-processing of one basis index drawn
//     from the state (a reset clears the bit), so a circuit without mid-circuit operations is
//     simulated once and sampled in one pass whatever the number of shots.
//  3. The rest is cut at its non-unitary operations (measure, reset, conditioned gates); every
//     unitary segment is planned once (simulator/plan.hpp: fused, cache-blocked) and reused by
//     every shot and branch; on 2 to kPlanFromQubits - 1 qubits it is a CompiledCircuit instead
//     (simulator/compiled.hpp: measured faster there). ExecutionOptions::fusion = false runs the
//     segments gate by gate.
//  4. Dynamic circuits branch: all shots run the prefix once. At a measure or reset whose outcome
//     is certain (one outcome has probability >= 1 - 1e-12) the state collapses once and all shots
//     go on together. Otherwise the branch's shot count splits binomially between the outcomes;
//     the state is copied only when both keep shots. Branches run depth first; when a copy would
//     pass the memory budget, the branch's shots go on one by one from there (one scratch state).
//     The counts have exactly the distribution of shot-by-shot runs and reproduce with the seed.
//     (simulator/branching.hpp; the distributed executor runs the same code on its split state.)
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/classical.hpp"
#include "simulator/compiled.hpp"
#include "simulator/executor.hpp"
#include "simulator/plan.hpp"
#include "simulator/random.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

// The circuit split into the part that runs before its final measurements and those measurements.
struct FinalMeasureSplit {
  Circuit body;
  std::vector<std::pair<Qubit, int>> final_measures;  // qubit -> clbit, in order
  bool dynamic = false;                               // body measures, resets or is conditioned
  bool measures = false;                              // the circuit measures anywhere
};
FinalMeasureSplit split_final_measurements(const Circuit& circuit);
// True if an op before the final measurements measures, resets or is conditioned: such a circuit
// has no single final state (before deferral), and `run` samples it with 1024 shots by default.
bool is_dynamic(const Circuit& circuit);

// Step 1 above: the same circuit with every deferrable measure and reset moved to the end (their
// relative order kept; barriers stay). `moved` (if given) receives how many ops changed place.
Circuit defer_measurements(const Circuit& circuit, std::size_t* moved = nullptr);

// An outcome is certain when the other one has probability at most this.
inline constexpr double kCertainOutcome = 1e-12;

struct ExecutionOptions {
  bool fusion = true;              // unitary segments through Plan; false: gate by gate (Executor)
  bool defer_measurements = true;  // step 1
  // Step 1b: SWAPs as relabellings of the qubits (the run starts from |0...0>, which absorbs them).
  bool elide_swaps = true;
  bool branch = true;              // step 4; false: shot by shot from the first non-unitary op
  // Memory for live branch states (the first one included); 0 = default_branch_memory(). At least
  // two states are always allowed (a branch and the scratch copy of shot-by-shot runs).
  std::uint64_t branch_memory_bytes = 0;
  Parallel parallel = {};
  PlanOptions plan = {};
};

// Half of the memory available now (MemAvailable), 1 GiB if unknown.
std::uint64_t default_branch_memory() noexcept;

// What a run did (`qlasim run --json` reports it as "execution").
struct ExecutionStats {
  std::string method;              // "single pass", "branching" or "shot by shot"
  bool fusion = true;
  std::size_t segments = 0;        // unitary segments (each planned once)
  std::size_t deferred = 0;        // measures and resets moved to the end
  std::size_t swaps_elided = 0;    // SWAPs dropped by relabelling (step 1b)
  std::uint64_t branches = 0;      // state copies made to split shots between outcomes
  std::uint64_t certain = 0;       // measures and resets with a certain outcome (no split)
  std::uint64_t shot_by_shot = 0;  // shots run one at a time (budget exhausted, or branch = false)
  std::uint64_t max_live_states = 0;
  std::uint64_t budget_states = 0;  // live states the memory budget allows
};

// Step 3: a circuit body cut at its non-unitary operations (measures, resets, conditioned gates)
// into unitary segments (at most 8192 gates each, barriers dropped) and those operations, in
// order. Shared by SegmentedCircuit and the distributed executor (simulator/branching.hpp).
struct BodySteps {
  struct Step {
    bool segment = false;
    std::size_t index = 0;  // into segments or ops
  };
  std::vector<Step> steps;
  std::vector<Circuit> segments;  // on the body's qubits, the body's global phase in the first
  std::vector<Gate> ops;
};
BodySteps cut_body(const Circuit& body);

// A circuit body (measures, resets and conditioned gates between unitary segments) prepared for
// repeated execution: the segments are planned once, here.
class SegmentedCircuit {
 public:
  // Throws InvalidArgument if num_qubits is below the circuit's qubit count.
  SegmentedCircuit(const Circuit& body, int num_qubits, ExecutionOptions options = {});

  int num_qubits() const noexcept { return num_qubits_; }
  int num_clbits() const noexcept { return num_clbits_; }
  std::size_t num_segments() const noexcept { return body_.segments.size(); }
  // Segments that run as CompiledCircuits (fusion on, 2..kPlanFromQubits - 1 qubits); the others
  // run through Plan (fusion on) or gate by gate.
  std::size_t num_compiled_segments() const noexcept;
  const ExecutionOptions& options() const noexcept { return options_; }

  // One shot on `state` (of num_qubits() qubits); clbits are set to the circuit's bit count, all
  // 0 at the start. An uncertain outcome takes one draw, outcome 1 when uniform01 < p1.
  void run_shot(StateVector& state, Rng& rng, std::vector<std::uint8_t>& clbits, ExecutionStats* stats = nullptr,
                const CancelCheck& cancel = {}) const;

  // `shots` shots from `start`, branching (step 4). leaf(state, clbits, k) is called once per
  // finished branch, k of the shots ending there (the shot counts of all leaves sum to `shots`).
  using Leaf = std::function<void(const StateVector&, const std::vector<std::uint8_t>&, std::uint64_t)>;
  void run_shots(StateVector start, std::uint64_t shots, Rng& rng, const Leaf& leaf, ExecutionStats& stats,
                 const CancelCheck& cancel = {}) const;

 private:
  struct Backend;  // simulator/branching.hpp's backend on a StateVector

  int num_qubits_ = 0;
  int num_clbits_ = 0;
  ExecutionOptions options_;
  BodySteps body_;
  std::vector<std::optional<Plan>> plans_;  // with fusion, from kPlanFromQubits qubits (or 1)
  std::vector<std::optional<CompiledCircuit>> compiled_;  // with fusion, on 2..kPlanFromQubits - 1 qubits
};

struct CircuitRun {
  int num_qubits = 0;
  int num_clbits = 0;
  bool dynamic = false;               // mid-circuit measure, reset or if (before deferral)
  bool measures = false;              // counts are keyed by clbits c[m-1]..c[0], else by qubits
  bool has_final_measures = false;
  std::optional<StateVector> state;   // the state before the final measurements (not for dynamic circuits)
  std::uint64_t shots = 0;
  std::map<std::string, std::uint64_t> counts;
  ExecutionStats execution;
};

// Shots for a dynamic circuit when none are asked for.
inline constexpr std::uint64_t kDefaultDynamicShots = 1024;

// Simulates `circuit`; with shots > 0 samples that many outcomes (a dynamic circuit with shots == 0
// gets kDefaultDynamicShots). Throws Cancelled if `cancel` returns true (asked between segments,
// operations and shots).
CircuitRun run_circuit(const Circuit& circuit, std::uint64_t shots, Rng& rng, const CancelCheck& cancel = {});
CircuitRun run_circuit(const Circuit& circuit, std::uint64_t shots, Rng& rng, const CancelCheck& cancel,
                       const ExecutionOptions& options);

// The steps run_circuit takes around the simulation, shared with the distributed executor
// (simulator/distributed/distributed_run.cpp) so that both give the same results.
// A trailing measure or reset, applied to a sampled basis index.
struct TailOp {
  bool reset = false;
  Qubit qubit = 0;
  int clbit = 0;
};
struct RunSplit {
  Circuit body;               // what is simulated: the circuit before its classical tail
  std::vector<TailOp> tail;   // the trailing measures and resets (after deferral)
  bool body_dynamic = false;  // the body still measures, resets or is conditioned
  std::size_t deferred = 0;   // measures and resets moved to the end
  std::size_t swaps_elided = 0;
};
// Steps 1b, 1 and 2 of the header: swap elision (if `elide_swaps`; for a run from |0...0> only:
// every uncontrolled, unconditioned SWAP dropped, the ops before it relabelled), deferral (if
// `defer`), then the body / classical-tail split.
RunSplit split_run(const Circuit& circuit, bool defer, bool elide_swaps);
// A CircuitRun describing `circuit` for `shots` (num_qubits, clbits, dynamic, shots, measures,
// has_final_measures); state, counts and execution stats left empty.
CircuitRun describe_run(const Circuit& circuit, std::uint64_t shots);
// The method run_circuit reports for a dynamic body after run_shots: "branching", or "shot by
// shot" when branching is off or every shot ran alone.
void name_branching_method(ExecutionStats& stats, bool branch, std::uint64_t shots);
// Counts one sampled basis index of the body's final state: the tail applied to it and to the
// body's classical bits, keyed as run.counts is.
void count_outcome(CircuitRun& run, std::uint64_t index, const std::vector<TailOp>& tail,
                   const std::vector<std::uint8_t>& clbits);

}  // namespace qlasim
