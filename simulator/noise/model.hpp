#pragma once
// A noise model: channels attached after gates (by gate name, on every placement or on given
// qubits), readout errors on measured qubits, and the gate basis the circuit is run in.
//
// The JSON form (read_noise_model) follows Qiskit Aer's noise-model dictionaries where it fits;
// docs/noise.md gives the format and the departures. Every error names its JSON path.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/passes/decompose.hpp"
#include "simulator/noise/channel.hpp"

namespace qlasim::noise {

// A channel after the gates named in `operations` ("*" = every unitary gate). With `gate_qubits`,
// only placements whose qubits (controls first, then targets, as Qiskit orders cx) equal one of the
// lists; otherwise every placement. A k-qubit channel acts on the gate's qubits in that order when
// the gate has k qubits; a 1-qubit channel after a wider gate acts on each of its qubits.
struct QuantumError {
  std::vector<std::string> operations;
  std::vector<std::vector<Qubit>> gate_qubits;   // empty: all placements
  Channel channel;
  std::string where;                              // "errors[2]", for messages
};

// A readout error on the qubits of `qubits` (empty: every qubit).
struct ReadoutAttachment {
  std::vector<Qubit> qubits;
  ReadoutError error;
  std::string where;
};

// One channel to apply after a gate, on these circuit qubits.
struct Placement {
  const Channel* channel;
  std::vector<Qubit> qubits;
};

class NoiseModel {
 public:
  NoiseModel() = default;
  Basis basis() const noexcept { return basis_; }
  void set_basis(Basis b);  // Native or CxU (InvalidArgument otherwise)
  void add(QuantumError e) { errors_.push_back(std::move(e)); }
  void add(ReadoutAttachment r) { readout_.push_back(std::move(r)); }
  const std::vector<QuantumError>& errors() const noexcept { return errors_; }
  const std::vector<ReadoutAttachment>& readout_errors() const noexcept { return readout_; }
  // The input the model was read from ("model.json"), named by the errors found when a circuit
  // meets the model; empty for a model built in code.
  const std::string& source() const noexcept { return source_; }
  void set_source(std::string source) { source_ = std::move(source); }

  // The channels to apply after `gate`, in model order. Throws InvalidArgument (naming the error's
  // JSON path) when a channel of 2 qubits is attached to a gate of another width.
  std::vector<Placement> after(const Gate& gate) const;
  // The readout error of `qubit`: the last one naming it, else the last one on every qubit;
  // nullopt if it reads perfectly. (The JSON reader refuses a second one for the same qubits.)
  std::optional<ReadoutError> readout(Qubit qubit) const;
  // True if the model does nothing to this circuit: no channel after any of its gates and no
  // readout error on any of its qubits (the noiseless path is then taken unchanged).
  bool is_noiseless_for(const Circuit& circuit) const;
  // The circuit in the model's basis (decompose to cx-u, or unchanged for native).
  Circuit prepare(const Circuit& circuit) const;

 private:
  Basis basis_ = Basis::Native;
  std::vector<QuantumError> errors_;
  std::vector<ReadoutAttachment> readout_;
  std::string source_;
};

// Reads the JSON text of a noise model. `source` names the input in messages ("model.json").
// Throws InvalidArgument "noise model 'SOURCE': PATH: problem" for every bad model: unknown or
// repeated keys, gate names that are no gate, a second readout error on a qubit, ...
NoiseModel read_noise_model(const std::string& text, const std::string& source);
// Reads a noise-model file (at most 64 MiB): a regular file, a FIFO (--noise <(gen)), a character
// device or "-" (standard input); a directory, a block device or a socket is refused by name.
NoiseModel read_noise_model_file(const std::string& path);

}  // namespace qlasim::noise
