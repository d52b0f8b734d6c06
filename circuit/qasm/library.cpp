#include "circuit/qasm/library.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>

#include "circuit/qasm/standard_gates.hpp"

namespace qlasim::qasm::detail {
namespace {

using std::numbers::pi;
using P = const std::vector<double>&;
using Q = const std::vector<Qubit>&;

void add(Sequence& s, Gate g) { s.gates.push_back(std::move(g)); }
Gate with_controls(Gate g, std::vector<Qubit> cs) {
  std::vector<Control> controls;
  for (Qubit c : cs) controls.push_back({c, true});
  return gates::controlled(std::move(g), std::move(controls));
}

// rzz(t) a,b = exp(-i t/2 Z(x)Z), exactly.
void rzz(double t, Qubit a, Qubit b, Sequence& s) {
  add(s, gates::cx(a, b));
  add(s, gates::rz(t, b));
  add(s, gates::cx(a, b));
}

// -(a + b) / 2, stdgates' u2/u3 phase, without overflowing: for large angles each half is
// reduced modulo 2 pi first (a/2 is exact, so this is the same angle modulo 2 pi).
double minus_half_sum(double a, double b) {
  if (std::abs(a) <= 1024 && std::abs(b) <= 1024) return -(a + b) / 2;
  return -reduce_angle(reduce_angle(a / 2) + reduce_angle(b / 2));
}

// Gates both libraries share with the same meaning.
#define QLASIM_SIMPLE(NAME, FACTORY) \
  {NAME, 0, 1, [](P, Q q, Sequence& s) { add(s, gates::FACTORY(q[0])); }}
#define QLASIM_ROT(NAME, FACTORY) \
  {NAME, 1, 1, [](P p, Q q, Sequence& s) { add(s, gates::FACTORY(p[0], q[0])); }}

// U is the exact matrix [[c, -e^{il} s], [e^{ip} s, e^{i(p+l)} c]] in both versions (in 2.0 only
// up to global phase, which 2.0 does not observe).
constexpr LibraryGate kU{"U", 3, 1, [](P p, Q q, Sequence& s) { add(s, gates::u(p[0], p[1], p[2], q[0])); }};

constexpr std::array<LibraryGate, 2> kBuiltin2All{{
    kU,
    {"CX", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::cx(q[0], q[1])); }},
}};
constexpr std::array<LibraryGate, 1> kBuiltin3{{kU}};

// Gates both libraries define with the same meaning.
constexpr std::array<LibraryGate, 27> kShared{{
    QLASIM_ROT("u1", p),
    QLASIM_ROT("p", p),
    {"cx", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::cx(q[0], q[1])); }},
    QLASIM_SIMPLE("id", id),
    QLASIM_SIMPLE("x", x),
    QLASIM_SIMPLE("y", y),
    QLASIM_SIMPLE("z", z),
    QLASIM_SIMPLE("h", h),
    QLASIM_SIMPLE("s", s),
    QLASIM_SIMPLE("sdg", sdg),
    QLASIM_SIMPLE("t", t),
    QLASIM_SIMPLE("tdg", tdg),
    QLASIM_SIMPLE("sx", sx),
    QLASIM_ROT("rx", rx),
    QLASIM_ROT("ry", ry),
    QLASIM_ROT("rz", rz),
    {"cz", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::cz(q[0], q[1])); }},
    {"cy", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::cy(q[0], q[1])); }},
    {"ch", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::ch(q[0], q[1])); }},
    {"swap", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::swap(q[0], q[1])); }},
    {"ccx", 0, 3, [](P, Q q, Sequence& s) { add(s, gates::ccx(q[0], q[1], q[2])); }},
    {"cswap", 0, 3, [](P, Q q, Sequence& s) { add(s, gates::cswap(q[0], q[1], q[2])); }},
    {"crx", 1, 2, [](P p, Q q, Sequence& s) { add(s, gates::crx(p[0], q[0], q[1])); }},
    {"cry", 1, 2, [](P p, Q q, Sequence& s) { add(s, gates::cry(p[0], q[0], q[1])); }},
    {"crz", 1, 2, [](P p, Q q, Sequence& s) { add(s, gates::crz(p[0], q[0], q[1])); }},
    {"cp", 1, 2, [](P p, Q q, Sequence& s) { add(s, gates::cp(p[0], q[0], q[1])); }},
    {"cu", 4, 2, [](P p, Q q, Sequence& s) {
       add(s, gates::p(p[3], q[0]));
       add(s, gates::cu3(p[0], p[1], p[2], q[0], q[1]));
     }},
}};

// qelib1.inc beyond the shared gates.
constexpr std::array<LibraryGate, 16> kQelib1Only{{
    {"u3", 3, 1, [](P p, Q q, Sequence& s) { add(s, gates::u(p[0], p[1], p[2], q[0])); }},
    {"u2", 2, 1, [](P p, Q q, Sequence& s) { add(s, gates::u2(p[0], p[1], q[0])); }},
    {"u0", 1, 1, [](P, Q q, Sequence& s) { add(s, gates::id(q[0])); }},
    {"u", 3, 1, [](P p, Q q, Sequence& s) { add(s, gates::u(p[0], p[1], p[2], q[0])); }},
    QLASIM_SIMPLE("sxdg", sxdg),
    {"csx", 0, 2, [](P, Q q, Sequence& s) { add(s, with_controls(gates::sx(q[1]), {q[0]})); }},
    {"cu1", 1, 2, [](P p, Q q, Sequence& s) { add(s, gates::cp(p[0], q[0], q[1])); }},
    // cu3 is read as the controlled u3 matrix (Qiskit's meaning; see docs/openqasm.md).
    {"cu3", 3, 2, [](P p, Q q, Sequence& s) { add(s, gates::cu3(p[0], p[1], p[2], q[0], q[1])); }},
    {"rzz", 1, 2, [](P p, Q q, Sequence& s) { rzz(p[0], q[0], q[1], s); }},
    {"rxx", 1, 2, [](P p, Q q, Sequence& s) {
       add(s, gates::h(q[0]));
       add(s, gates::h(q[1]));
       rzz(p[0], q[0], q[1], s);
       add(s, gates::h(q[0]));
       add(s, gates::h(q[1]));
     }},
    // Toffoli up to a relative phase, the standard 3-cx circuit.
    {"rccx", 0, 3, [](P, Q q, Sequence& s) {
       add(s, gates::u2(0, pi, q[2]));
       add(s, gates::p(pi / 4, q[2]));
       add(s, gates::cx(q[1], q[2]));
       add(s, gates::p(-pi / 4, q[2]));
       add(s, gates::cx(q[0], q[2]));
       add(s, gates::p(pi / 4, q[2]));
       add(s, gates::cx(q[1], q[2]));
       add(s, gates::p(-pi / 4, q[2]));
       add(s, gates::u2(0, pi, q[2]));
     }},
    // Three-control Toffoli up to a relative phase (qelib1.inc's rc3x: 6 cx with H and pi/4
    // phases on the target).
    {"rc3x", 0, 4, [](P, Q q, Sequence& s) {
       const Qubit a = q[0], b = q[1], c = q[2], t = q[3];
       auto h = [&] { add(s, gates::u2(0, pi, t)); };
       auto phase = [&](double angle) { add(s, gates::p(angle, t)); };
       auto cx = [&](Qubit control) { add(s, gates::cx(control, t)); };
       h();
       phase(pi / 4);
       cx(c);
       phase(-pi / 4);
       h();
       cx(a);
       phase(pi / 4);
       cx(b);
       phase(-pi / 4);
       cx(a);
       phase(pi / 4);
       cx(b);
       phase(-pi / 4);
       h();
       phase(pi / 4);
       cx(c);
       phase(-pi / 4);
       h();
     }},
    {"c3x", 0, 4, [](P, Q q, Sequence& s) { add(s, gates::mcx({q[0], q[1], q[2]}, q[3])); }},
    {"c3sqrtx", 0, 4, [](P, Q q, Sequence& s) { add(s, with_controls(gates::sx(q[3]), {q[0], q[1], q[2]})); }},
    {"c4x", 0, 5, [](P, Q q, Sequence& s) { add(s, gates::mcx({q[0], q[1], q[2], q[3]}, q[4])); }},
    {"ccz", 0, 3, [](P, Q q, Sequence& s) { add(s, gates::ccz(q[0], q[1], q[2])); }},
}};

// stdgates.inc beyond the shared gates (and its aliases).
constexpr std::array<LibraryGate, 5> kStdgatesOnly{{
    {"CX", 0, 2, [](P, Q q, Sequence& s) { add(s, gates::cx(q[0], q[1])); }},
    QLASIM_ROT("phase", p),
    {"cphase", 1, 2, [](P p, Q q, Sequence& s) { add(s, gates::cp(p[0], q[0], q[1])); }},
    // In 3.0, u2 and u3 carry a global phase -(phi+lambda)/2 relative to U.
    {"u2", 2, 1, [](P p, Q q, Sequence& s) {
       add(s, gates::u2(p[0], p[1], q[0]));
       s.phase = add_angles(s.phase, minus_half_sum(p[0], p[1]));
     }},
    {"u3", 3, 1, [](P p, Q q, Sequence& s) {
       add(s, gates::u(p[0], p[1], p[2], q[0]));
       s.phase = add_angles(s.phase, minus_half_sum(p[1], p[2]));
     }},
}};

template <std::size_t A, std::size_t B>
constexpr std::array<LibraryGate, A + B> concat(const std::array<LibraryGate, A>& a, const std::array<LibraryGate, B>& b) {
  std::array<LibraryGate, A + B> r{};
  for (std::size_t i = 0; i < A; ++i) r[i] = a[i];
  for (std::size_t i = 0; i < B; ++i) r[A + i] = b[i];
  return r;
}

constexpr auto kQelib1 = concat(kShared, kQelib1Only);
constexpr auto kStdgates = concat(kShared, kStdgatesOnly);
static_assert(kQelib1.size() == 43 && kStdgates.size() == 32);

#undef QLASIM_SIMPLE
#undef QLASIM_ROT

}  // namespace

void invert(Sequence& seq) {
  std::reverse(seq.gates.begin(), seq.gates.end());
  for (auto& g : seq.gates)
    if (g.kind != GateKind::Barrier) g = inverse(g);
  seq.phase = -seq.phase;
}

void add_controls(Sequence& seq, const std::vector<Control>& cs) {
  for (auto& g : seq.gates) {
    if (g.kind != GateKind::Barrier) g.controls.insert(g.controls.begin(), cs.begin(), cs.end());  // outer first
    else
      for (const auto& c : cs) g.targets.push_back(c.qubit);
  }
  if (seq.phase != 0.0 && !cs.empty()) {
    // A global phase under control is a phase on the control qubits.
    const Control t = cs.back();
    std::vector<Control> rest(cs.begin(), cs.end() - 1);
    if (!t.value) seq.gates.push_back(gates::x(t.qubit));
    seq.gates.push_back(gates::controlled(gates::p(seq.phase, t.qubit), rest));
    if (!t.value) seq.gates.push_back(gates::x(t.qubit));
    seq.phase = 0.0;
  }
}

std::span<const LibraryGate> builtin_gates(int version) {
  if (version == 2) return kBuiltin2All;
  return kBuiltin3;
}

std::span<const LibraryGate> standard_library(int version) {
  if (version == 2) return kQelib1;
  return kStdgates;
}

}  // namespace qlasim::qasm::detail

namespace qlasim::qasm {
namespace {

// Gate::name() of the gates one call of `g` becomes, called on qubits 0, 1, ... with the angles
// 1, 2, ... (which gates a call becomes does not depend on its angles; tests/qasm checks each
// gate against a parsed call with other angles).
std::vector<std::string> gates_of(const detail::LibraryGate& g) {
  std::vector<Qubit> qubits(static_cast<std::size_t>(g.num_qubits));
  std::iota(qubits.begin(), qubits.end(), 0);
  std::vector<double> angles(static_cast<std::size_t>(g.num_params));
  std::iota(angles.begin(), angles.end(), 1.0);
  detail::Sequence seq;
  g.build(angles, qubits, seq);
  std::vector<std::string> names;
  for (const Gate& gate : seq.gates) names.push_back(gate.name());
  return names;
}

}  // namespace

std::span<const StandardGate> standard_gates() {
  static const std::vector<StandardGate> all = [] {
    std::map<std::string_view, StandardGate> by_name;  // sorted by name
    for (const int version : {2, 3})
      for (const auto library : {detail::builtin_gates(version), detail::standard_library(version)})
        for (const detail::LibraryGate& g : library) {
          StandardGate& s = by_name[g.name];
          if (s.name.empty()) s = {g.name, g.num_params, g.num_qubits, false, false, gates_of(g)};
          (version == 2 ? s.in_qasm2 : s.in_qasm3) = true;
        }
    std::vector<StandardGate> out;
    for (auto& [name, s] : by_name) out.push_back(std::move(s));
    return out;
  }();
  return all;
}

const StandardGate* find_standard_gate(std::string_view name) {
  const auto all = standard_gates();
  const auto it = std::lower_bound(all.begin(), all.end(), name,
                                   [](const StandardGate& s, std::string_view n) { return s.name < n; });
  return it != all.end() && it->name == name ? &*it : nullptr;
}

}  // namespace qlasim::qasm
