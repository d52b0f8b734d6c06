#pragma once
// The Gate value type: one operation of a circuit (unitary gate, measure, reset or barrier).
//
// Conventions (the whole project follows them):
//  - qubit 0 is the least significant bit of a basis index;
//  - for a gate on several targets, targets[0] is the least significant bit of the gate's
//    matrix index (so a 4x4 matrix on targets {a, b} has row index bit0 = qubit a, bit1 = qubit b);
//  - angles are in radians, parameters follow the OpenQASM definitions of each gate.
#include <Eigen/Dense>
#include <complex>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qlasim {

using cplx = std::complex<double>;
using Qubit = int;

// Base kinds. A controlled gate is a base kind plus a list of controls: cx is X with one control,
// ccx is X with two, mcp is P with any number, cswap is Swap with one.
enum class GateKind : std::uint8_t {
  I, X, Y, Z, H, S, Sdg, T, Tdg, SX, SXdg,
  RX, RY, RZ,  // one parameter: theta
  P,           // one parameter: lambda (alias u1)
  U,           // three parameters: theta, phi, lambda (u3)
  U2,          // two parameters: phi, lambda
  Swap,        // two targets
  Unitary,     // dense 2^k x 2^k matrix on k targets
  Measure,     // targets[i] -> clbits[i]
  Reset,       // targets
  Barrier,     // targets (scheduling fence, no effect on the state)
};

// A control qubit, conditioned on |1> (value = true) or on |0> (value = false).
struct Control {
  Qubit qubit;
  bool value = true;
  friend bool operator==(const Control&, const Control&) = default;
};

// Classical condition: the op runs only if the classical bits [first, first+size) read as
// `value` (bit first = least significant), as in OpenQASM 2.0 `if(c==n)`.
struct Condition {
  int first = 0;
  int size = 0;
  std::uint64_t value = 0;
  friend bool operator==(const Condition&, const Condition&) = default;
};

struct Gate {
  GateKind kind = GateKind::I;
  std::vector<Qubit> targets;
  std::vector<Control> controls;
  std::vector<double> params;
  std::vector<int> clbits;                          // Measure only
  std::shared_ptr<const Eigen::MatrixXcd> matrix;   // Unitary only
  std::optional<Condition> condition;

  bool is_unitary() const noexcept {
    return kind != GateKind::Measure && kind != GateKind::Reset && kind != GateKind::Barrier;
  }
  // All qubits the op touches: targets then controls.
  std::vector<Qubit> qubits() const;
  std::size_t num_qubits() const noexcept { return targets.size() + controls.size(); }
  // OpenQASM-style name including controls: "x", "cx", "ccx", "mcx", "cswap", "mcp", "unitary".
  // Controls on |0> are part of the name's prefix only by count (a negated control is still a control).
  std::string name() const;
  // Same gate with every control forced to |1> is "plain"; true if any control is on |0>.
  bool has_negated_controls() const noexcept;
  bool operator==(const Gate& other) const;
};

// Facts about the base kinds.
std::string_view kind_name(GateKind kind) noexcept;          // "x", "rz", "swap", "unitary", ...
std::size_t kind_num_params(GateKind kind) noexcept;         // 0, 1, 2 or 3 (Unitary: 0)
std::size_t kind_num_targets(GateKind kind) noexcept;        // 1, 2 (Swap), 0 = any (Unitary, Measure, ...)
bool kind_is_diagonal(GateKind kind) noexcept;               // I, Z, S, Sdg, T, Tdg, RZ, P
std::optional<GateKind> kind_from_name(std::string_view name) noexcept;  // base names only ("u1" -> P, "u3" -> U)

// The matrix a gate applies to its targets (controls excluded): 2x2 for one-qubit kinds, 4x4 for
// Swap, the given matrix for Unitary. Throws InvalidArgument for Measure/Reset/Barrier.
Eigen::MatrixXcd target_matrix(const Gate& gate);
// 2x2 matrix of a one-qubit kind with parameters (kind must have one target).
Eigen::Matrix2cd one_qubit_matrix(GateKind kind, const std::vector<double>& params);

// Angles modulo 2 pi, for phases that accumulate. reduce_angle(x): an angle in [-pi, pi] equal to
// x modulo 2 pi (x itself when |x| <= pi; std::remainder by 2 pi up to |x| = 1024; beyond, from
// sin and cos, whose argument reduction is exact for any double, so 1e308 reduces correctly).
// add_angles(a, b): a + b when both are at most 1024 in magnitude, else the reduced sum of the
// reduced angles; finite inputs never overflow to infinity.
double reduce_angle(double radians) noexcept;
double add_angles(double a, double b) noexcept;

// The inverse of a unitary gate (same targets and controls). Throws for non-unitary ops.
Gate inverse(const Gate& gate);

// Factories, named as OpenQASM names the gates. None of them validates against a circuit:
// Circuit::append does that.
namespace gates {
Gate id(Qubit q);
Gate x(Qubit q);
Gate y(Qubit q);
Gate z(Qubit q);
Gate h(Qubit q);
Gate s(Qubit q);
Gate sdg(Qubit q);
Gate t(Qubit q);
Gate tdg(Qubit q);
Gate sx(Qubit q);
Gate sxdg(Qubit q);
Gate rx(double theta, Qubit q);
Gate ry(double theta, Qubit q);
Gate rz(double theta, Qubit q);
Gate p(double lambda, Qubit q);
Gate u1(double lambda, Qubit q);
Gate u(double theta, double phi, double lambda, Qubit q);
Gate u3(double theta, double phi, double lambda, Qubit q);
Gate u2(double phi, double lambda, Qubit q);
Gate cx(Qubit c, Qubit t);
Gate cy(Qubit c, Qubit t);
Gate cz(Qubit c, Qubit t);
Gate ch(Qubit c, Qubit t);
Gate cp(double lambda, Qubit c, Qubit t);
Gate crx(double theta, Qubit c, Qubit t);
Gate cry(double theta, Qubit c, Qubit t);
Gate crz(double theta, Qubit c, Qubit t);
Gate cu3(double theta, double phi, double lambda, Qubit c, Qubit t);
Gate swap(Qubit a, Qubit b);
Gate ccx(Qubit c0, Qubit c1, Qubit t);
Gate ccz(Qubit c0, Qubit c1, Qubit t);
Gate cswap(Qubit c, Qubit a, Qubit b);
Gate mcx(std::vector<Qubit> controls, Qubit t);
Gate mcz(std::vector<Qubit> controls, Qubit t);
Gate mcp(double lambda, std::vector<Qubit> controls, Qubit t);
// Any base gate with extra controls added (each on |1> unless given as Control{q, false}).
Gate controlled(Gate base, std::vector<Control> controls);
Gate unitary(Eigen::MatrixXcd matrix, std::vector<Qubit> targets);
Gate measure(Qubit q, int clbit);
Gate reset(Qubit q);
Gate barrier(std::vector<Qubit> qubits);
}  // namespace gates

}  // namespace qlasim
