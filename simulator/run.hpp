#pragma once
// Running a whole circuit the way `qlasim run` does, for every front end (the CLI, the Python
// module): the unitary body is simulated once, final measurements are sampled from that state in
// one pass, and circuits with mid-circuit measurement, reset or `if` are run shot by shot.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "circuit/circuit.hpp"
#include "simulator/classical.hpp"
#include "simulator/executor.hpp"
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
// has no single final state and runs shot by shot.
bool is_dynamic(const Circuit& circuit);

struct CircuitRun {
  int num_qubits = 0;
  int num_clbits = 0;
  bool dynamic = false;               // shot by shot (mid-circuit measure, reset or if)
  bool measures = false;              // counts are keyed by clbits c[m-1]..c[0], else by qubits
  bool has_final_measures = false;
  std::optional<StateVector> state;   // the state before the final measurements (not for dynamic circuits)
  std::uint64_t shots = 0;
  std::map<std::string, std::uint64_t> counts;
};

// Shots for a dynamic circuit when none are asked for.
inline constexpr std::uint64_t kDefaultDynamicShots = 1024;

// Simulates `circuit`; with shots > 0 samples that many outcomes (a dynamic circuit with shots == 0
// gets kDefaultDynamicShots). Throws Cancelled if `cancel` returns true.
CircuitRun run_circuit(const Circuit& circuit, std::uint64_t shots, Rng& rng, const CancelCheck& cancel = {});

}  // namespace qlasim
