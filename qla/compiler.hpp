#pragma once
// The QLA compiler backend: builds the circuits of one state's action register.
//
// A register has n = ceil(log2(actions)) qubits; action a's bit i sits on qubit i.
//   preparation:       H on every qubit
//   oracle(a):         X on each qubit where a has a 0 bit, a multi-controlled Z over the n qubits
//                      (CZ for n = 2, CCZ for n = 3), the same X again        (= I - 2|a><a|)
//   diffusion:         H^n X^n MCZ X^n H^n                                     (= 2|a0><a0| - I up to phase)
//   phase oracle(a,phi):   the same with a multi-controlled phase p(phi) in place of the MCZ
//   phase diffusion(vphi): the same with p(varphi)
// With OracleForm::NegatedControls the X conjugation of the oracle is replaced by controls on |0>.
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "circuit/circuit.hpp"
#include "circuit/passes/decompose.hpp"

namespace qlasim::qla {

enum class OracleForm { ExplicitX, NegatedControls };

struct IterationSpec {
  int num_qubits = 2;          // register size n (1..kMaxRegisterQubits)
  std::uint64_t action = 0;    // marked action, < 2^n
  bool phase = false;          // phase-generalised iteration
  double phi = 0.0;            // oracle phase (phase = true)
  double varphi = 0.0;         // diffusion phase (phase = true)
  OracleForm form = OracleForm::ExplicitX;
};

inline constexpr int kMaxRegisterQubits = 16;
// Bound on the native ops that iterations() / register_circuit() build (ResourceLimit past it).
inline constexpr std::size_t kMaxCompiledOps = std::size_t{1} << 22;

// Qubits needed for `actions` actions: ceil(log2(actions)), at least 1. Throws InvalidArgument for
// actions < 2 or more than 2^kMaxRegisterQubits.
int register_qubits(std::uint64_t actions);
// The spec of an update of an `actions`-action register marking `mark` (plain Grover without phi;
// varphi defaults to phi), as `qlasim compile`/`stats` and the Python module take it. Throws
// InvalidArgument naming the bad value for actions outside 2..2^kMaxRegisterQubits, mark >= actions
// and iterations < 0.
IterationSpec register_spec(std::uint64_t actions, std::uint64_t mark, int iterations, std::optional<double> phi = {},
                            std::optional<double> varphi = {}, OracleForm form = OracleForm::ExplicitX);
// H on every qubit of an n-qubit register.
Circuit preparation(int num_qubits);
// Appends one Grover iteration (oracle then diffusion) to `out` on qubits 0..n-1.
void append_iteration(Circuit& out, const IterationSpec& spec);
// L iterations as a circuit on spec.num_qubits qubits (no preparation).
Circuit iterations(const IterationSpec& spec, int count);
// Preparation followed by L iterations: the register circuit of `qlasim compile`.
Circuit register_circuit(const IterationSpec& spec, int count);

// ---- Compiling to a basis and counting (qlasim compile / stats) ----------------------------------

// One register circuit in a gate basis: the preparation and the update are decomposed separately
// (nothing is merged across the boundary), so the ops after the first `preparation_ops` are exactly
// the update that update_counts counts. Ancillas (clifford-t) are qubits num_qubits.. and return to |0>.
struct CompiledRegister {
  Circuit circuit;
  std::size_t preparation_ops = 0;
  int ancillas = 0;
  std::string method;
};
CompiledRegister compile_register(const IterationSpec& spec, int count, Basis basis);

// Gate counts of a circuit after decomposition into `basis`.
struct BasisCounts {
  Basis basis = Basis::Native;
  std::map<std::string, std::size_t> gates;  // by Gate::name(); barriers not counted
  std::size_t total = 0;                     // unitary gates
  std::size_t two_qubit = 0;                 // gates on exactly two qubits (targets plus controls)
  std::size_t depth = 0;                     // ASAP layers (circuit/stats.hpp)
  std::optional<std::size_t> t_count;        // t plus tdg, for clifford-t only
  int ancillas = 0;
  std::string method;                        // how multi-controlled gates were decomposed
};
BasisCounts count_in_basis(const Circuit& circuit, Basis basis);
// The counts of one update: `count` iterations (no preparation), as `qlasim stats` reports them.
BasisCounts update_counts(const IterationSpec& spec, int count, Basis basis);

// An angle in radians from text: a decimal ("1.5708", "-0.3", "1e-3") or a multiple of pi
// ("pi", "-pi/2", "2pi/3", "2*pi/3", "3*pi"). Throws InvalidArgument naming the text otherwise.
double parse_angle(std::string_view text);

}  // namespace qlasim::qla
