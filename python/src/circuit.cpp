// Circuit and Gate: building, OpenQASM in and out, counts, decomposition.
#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <climits>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "circuit/circuit.hpp"
#include "circuit/passes/decompose.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/stats.hpp"

namespace qlasim::py_bind {
namespace {

using Cls = py::class_<Circuit>;
constexpr auto kSelf = py::return_value_policy::reference_internal;

std::string range_of(int n) { return n == 0 ? std::string("none (the circuit has none)") : "0.." + std::to_string(n - 1); }

// A qubit (or classical bit) argument of gate `gate`: any integral (NumPy integers too). A value
// that fits an int goes on to the circuit's own check (its message); one past int's range, which
// that check cannot see, is refused here the same way, naming the argument and the allowed range.
int bit_arg(int count, py::handle v, const char* gate, const char* arg, const char* noun = "qubit") {
  const std::optional<long long> q = index_value(v, arg);
  if (q && *q >= INT_MIN && *q <= INT_MAX) return static_cast<int>(*q);
  throw InvalidArgument(std::string("append: gate '") + gate + "' " + arg + ": " + noun + " " +
                        int_text(to_index(v, arg)) + " is out of range, allowed " + range_of(count));
}
Qubit qubit_arg(const Circuit& c, py::handle v, const char* gate, const char* arg) {
  return bit_arg(c.num_qubits(), v, gate, arg);
}
std::vector<Qubit> qubits_arg(const Circuit& c, const std::vector<py::object>& vs, const char* gate, const char* arg) {
  std::vector<Qubit> out;
  out.reserve(vs.size());
  for (const py::object& v : vs) out.push_back(qubit_arg(c, v, gate, arg));
  return out;
}

// c.name(q), c.name(theta, q), ... appending one gate and returning the circuit (for chaining).

void q1(Cls& cls, const char* name, Gate (*make)(Qubit), const char* doc) {
  cls.def(name, [make, name](Circuit& c, IntArg q) -> Circuit& { return c.append(make(qubit_arg(c, q, name, "qubit"))); },
          py::arg("qubit"), doc, kSelf);
}
void q1p(Cls& cls, const char* name, Gate (*make)(double, Qubit), const char* param, const char* doc) {
  cls.def(name, [make, name](Circuit& c, double a, IntArg q) -> Circuit& {
    return c.append(make(a, qubit_arg(c, q, name, "qubit")));
  }, py::arg(param), py::arg("qubit"), doc, kSelf);
}
void q2(Cls& cls, const char* name, Gate (*make)(Qubit, Qubit), const char* a, const char* b, const char* doc) {
  cls.def(name, [make, name, a, b](Circuit& c, IntArg x, IntArg y) -> Circuit& {
    return c.append(make(qubit_arg(c, x, name, a), qubit_arg(c, y, name, b)));
  }, py::arg(a), py::arg(b), doc, kSelf);
}
void q2p(Cls& cls, const char* name, Gate (*make)(double, Qubit, Qubit), const char* param, const char* doc) {
  cls.def(name, [make, name](Circuit& c, double v, IntArg x, IntArg y) -> Circuit& {
    return c.append(make(v, qubit_arg(c, x, name, "control"), qubit_arg(c, y, name, "target")));
  }, py::arg(param), py::arg("control"), py::arg("target"), doc, kSelf);
}
void q3(Cls& cls, const char* name, Gate (*make)(Qubit, Qubit, Qubit), const char* a, const char* b, const char* c3,
        const char* doc) {
  cls.def(name, [make, name, a, b, c3](Circuit& c, IntArg x, IntArg y, IntArg z) -> Circuit& {
    return c.append(make(qubit_arg(c, x, name, a), qubit_arg(c, y, name, b), qubit_arg(c, z, name, c3)));
  }, py::arg(a), py::arg(b), py::arg(c3), doc, kSelf);
}

py::object matrix_of(const Gate& g) {
  if (!g.matrix) return py::none();
  const Eigen::MatrixXcd& m = *g.matrix;
  py::array_t<std::complex<double>> out({m.rows(), m.cols()});
  auto w = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) w(i, j) = m(i, j);
  return out;
}

std::string gate_repr(const Gate& g) {
  std::string s = "Gate(" + g.name();
  if (!g.params.empty()) {
    s += "(";
    for (std::size_t i = 0; i < g.params.size(); ++i) s += (i ? ", " : "") + qasm::format_angle(g.params[i]);
    s += ")";
  }
  for (const auto& c : g.controls) s += std::string(" ") + (c.value ? "" : "~") + "q[" + std::to_string(c.qubit) + "]";
  for (Qubit q : g.targets) s += " q[" + std::to_string(q) + "]";
  for (int b : g.clbits) s += " -> c[" + std::to_string(b) + "]";
  return s + ")";
}

Eigen::MatrixXcd to_matrix(const py::array_t<std::complex<double>, py::array::forcecast>& a) {
  if (a.ndim() != 2) throw InvalidArgument("unitary: matrix has " + std::to_string(a.ndim()) + " dimensions, allowed 2");
  Eigen::MatrixXcd m(a.shape(0), a.shape(1));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t j = 0; j < a.shape(1); ++j) m(i, j) = r(i, j);
  return m;
}

}  // namespace

void bind_circuit(py::module_& m) {
  py::class_<Gate>(m, "Gate", "One operation of a circuit, read only (a copy: changing the circuit later does not change it).")
      .def_property_readonly("name", &Gate::name, "OpenQASM-style name including controls: 'h', 'cx', 'ccx', 'mcz', 'measure'")
      .def_property_readonly("kind", [](const Gate& g) { return std::string(kind_name(g.kind)); },
                             "Base kind without controls: 'x', 'z', 'rz', 'swap', 'unitary', 'measure', ...")
      .def_property_readonly("targets", [](const Gate& g) { return g.targets; })
      .def_property_readonly("controls", [](const Gate& g) {
        std::vector<std::pair<Qubit, bool>> out;
        for (const auto& c : g.controls) out.emplace_back(c.qubit, c.value);
        return out;
      }, "List of (qubit, value): value True is a control on |1>, False on |0>")
      .def_property_readonly("qubits", &Gate::qubits, "Targets then controls")
      .def_property_readonly("params", [](const Gate& g) { return g.params; }, "Angles in radians (OpenQASM order)")
      .def_property_readonly("clbits", [](const Gate& g) { return g.clbits; }, "Classical bits written (measure only)")
      .def_property_readonly("condition", [](const Gate& g) -> py::object {
        if (!g.condition) return py::none();
        return py::make_tuple(g.condition->first, g.condition->size, g.condition->value);
      }, "None, or (first, size, value): runs only if clbits [first, first+size) read value")
      .def_property_readonly("matrix", &matrix_of, "The dense matrix of a 'unitary' gate (a copy), else None")
      .def_property_readonly("is_unitary", &Gate::is_unitary)
      .def("__eq__", [](const Gate& a, const Gate& b) { return a == b; }, py::is_operator())
      .def("__repr__", &gate_repr);

  Cls c(m, "Circuit",
        "A quantum circuit: a qubit count, a classical bit count, a global phase and ordered operations.\n"
        "Gate methods are named as in OpenQASM, validate their arguments (ValueError) and return the\n"
        "circuit, so calls chain: Circuit(2).h(0).cx(0, 1). Qubit 0 is the least significant bit.");
  c.def(py::init([](IntArg nq, IntArg nc) {
          return Circuit(to_int(nq, "num_qubits", 0, Circuit::kMaxQubits),
                         to_int(nc, "num_clbits", 0, Circuit::kMaxClbits));
        }),
        py::arg("num_qubits") = 0, py::arg("num_clbits") = 0)
      .def_property_readonly("num_qubits", &Circuit::num_qubits)
      .def_property_readonly("num_clbits", &Circuit::num_clbits)
      .def_property_readonly("global_phase", &Circuit::global_phase)
      .def("add_global_phase", [](Circuit& self, double phase) -> Circuit& { self.add_global_phase(phase); return self; },
           py::arg("phase"), kSelf)
      .def("__len__", &Circuit::size)
      .def("__iter__", [](const Circuit& self) { return py::iter(py::cast(self.ops(), py::return_value_policy::copy)); },
           "Iterates over copies of the gates as they are now (a snapshot)")
      .def("__getitem__", [](const Circuit& self, IntArg index) {
        const auto n = static_cast<long long>(self.size());
        const std::optional<long long> at = index_value(index, "index");
        long long i = at.value_or(LLONG_MAX);
        if (i < 0) i += n;
        if (i < 0 || i >= n) throw py::index_error("gate index out of range");
        return self.ops()[static_cast<std::size_t>(i)];
      })
      .def("__eq__", [](const Circuit& a, const Circuit& b) { return a == b; }, py::is_operator())
      .def("__copy__", [](const Circuit& self) { return Circuit(self); })
      .def("__deepcopy__", [](const Circuit& self, py::dict) { return Circuit(self); }, py::arg("memo"))
      .def("copy", [](const Circuit& self) { return Circuit(self); })
      .def("__repr__", [](const Circuit& self) {
        return "Circuit(num_qubits=" + std::to_string(self.num_qubits()) + ", num_clbits=" +
               std::to_string(self.num_clbits()) + ", ops=" + std::to_string(self.size()) + ")";
      })
      .def("append", [](Circuit& self, const Gate& g) -> Circuit& { return self.append(g); }, py::arg("gate"), kSelf)
      .def("compose", [](Circuit& self, const Circuit& other, std::optional<std::vector<py::object>> qubits) -> Circuit& {
        return qubits ? self.compose(other, qubits_arg(self, *qubits, "compose", "qubits")) : self.compose(other);
      }, py::arg("other"), py::arg("qubits") = py::none(), "Appends other's ops, its qubit i on qubits[i] (default i)", kSelf)
      .def_static("from_qasm", [](const std::string& text, py::handle filename) {
        return qasm::parse(text, to_path(filename, "filename"));
      }, py::arg("text"), py::arg("filename") = "<input>",
         "Parses OpenQASM 2.0 or 3.0 text (chosen by its header; includes relative to filename's folder); "
         "ParseError on bad text")
      .def_static("from_qasm_file", [](py::handle path) { return qasm::parse_file(to_path(path, "path")); }, py::arg("path"),
                  "Parses an OpenQASM file (a str, bytes or os.PathLike path); ParseError on bad text")
      .def("to_qasm2", [](const Circuit& self) { return qasm::to_qasm2(self); },
           "OpenQASM 2.0 with qelib1.inc only (global phase dropped)")
      .def("to_qasm3", [](const Circuit& self) { return qasm::to_qasm3(self); })
      .def("counts", [](const Circuit& self) { return count_ops(self); }, "Ops by name, barriers not counted")
      .def("depth", [](const Circuit& self) { return depth(self); }, "ASAP layers, barriers align")
      .def("decompose", [](const Circuit& self, const std::string& basis) {
        return decompose(self, basis_from_name(basis)).circuit;
      }, py::arg("basis"), "The circuit in 'native', 'cx-u' or 'clifford-t' (ancillas, if any, are the last qubits)")
      .def("inverse", &Circuit::inverse, "Reversed, each gate inverted; ValueError if it measures or resets")
      .def("is_unitary", &Circuit::is_unitary);

  q1(c, "id", gates::id, "Identity");
  q1(c, "x", gates::x, "Pauli X");
  q1(c, "y", gates::y, "Pauli Y");
  q1(c, "z", gates::z, "Pauli Z");
  q1(c, "h", gates::h, "Hadamard");
  q1(c, "s", gates::s, "S = p(pi/2)");
  q1(c, "sdg", gates::sdg, "S dagger");
  q1(c, "t", gates::t, "T = p(pi/4)");
  q1(c, "tdg", gates::tdg, "T dagger");
  q1(c, "sx", gates::sx, "sqrt(X)");
  q1(c, "sxdg", gates::sxdg, "sqrt(X) dagger");
  q1p(c, "rx", gates::rx, "theta", "exp(-i theta X / 2)");
  q1p(c, "ry", gates::ry, "theta", "exp(-i theta Y / 2)");
  q1p(c, "rz", gates::rz, "theta", "exp(-i theta Z / 2)");
  q1p(c, "p", gates::p, "lam", "diag(1, e^{i lam})");
  q1p(c, "u1", gates::u1, "lam", "Alias of p");
  c.def("u", [](Circuit& self, double t, double p, double l, IntArg q) -> Circuit& {
    return self.append(gates::u(t, p, l, qubit_arg(self, q, "u", "qubit")));
  },
        py::arg("theta"), py::arg("phi"), py::arg("lam"), py::arg("qubit"), "OpenQASM U(theta, phi, lambda)", kSelf);
  c.def("u3", [](Circuit& self, double t, double p, double l, IntArg q) -> Circuit& {
    return self.append(gates::u3(t, p, l, qubit_arg(self, q, "u3", "qubit")));
  },
        py::arg("theta"), py::arg("phi"), py::arg("lam"), py::arg("qubit"), "Alias of u", kSelf);
  c.def("u2", [](Circuit& self, double p, double l, IntArg q) -> Circuit& {
    return self.append(gates::u2(p, l, qubit_arg(self, q, "u2", "qubit")));
  },
        py::arg("phi"), py::arg("lam"), py::arg("qubit"), "u(pi/2, phi, lambda)", kSelf);
  q2(c, "cx", gates::cx, "control", "target", "Controlled X");
  q2(c, "cy", gates::cy, "control", "target", "Controlled Y");
  q2(c, "cz", gates::cz, "control", "target", "Controlled Z");
  q2(c, "ch", gates::ch, "control", "target", "Controlled H");
  q2(c, "swap", gates::swap, "a", "b", "Swap two qubits");
  q2p(c, "cp", gates::cp, "lam", "Controlled phase");
  q2p(c, "crx", gates::crx, "theta", "Controlled rx");
  q2p(c, "cry", gates::cry, "theta", "Controlled ry");
  q2p(c, "crz", gates::crz, "theta", "Controlled rz");
  c.def("cu3", [](Circuit& self, double t, double p, double l, IntArg ctl, IntArg tgt) -> Circuit& {
    return self.append(gates::cu3(t, p, l, qubit_arg(self, ctl, "cu3", "control"), qubit_arg(self, tgt, "cu3", "target")));
  }, py::arg("theta"), py::arg("phi"), py::arg("lam"), py::arg("control"), py::arg("target"), "Controlled u3", kSelf);
  q3(c, "ccx", gates::ccx, "control0", "control1", "target", "Toffoli");
  q3(c, "ccz", gates::ccz, "control0", "control1", "target", "Doubly controlled Z");
  q3(c, "cswap", gates::cswap, "control", "a", "b", "Fredkin");
  c.def("mcx", [](Circuit& self, const std::vector<py::object>& ctl, IntArg t) -> Circuit& {
    return self.append(gates::mcx(qubits_arg(self, ctl, "mcx", "controls"), qubit_arg(self, t, "mcx", "target")));
  },
        py::arg("controls"), py::arg("target"), "X controlled on every qubit of controls", kSelf);
  c.def("mcz", [](Circuit& self, const std::vector<py::object>& qs, py::object target) -> Circuit& {
    std::vector<Qubit> qubits = qubits_arg(self, qs, "mcz", "qubits");
    std::optional<Qubit> t;
    if (!target.is_none()) t = qubit_arg(self, target, "mcz", "target");
    if (!t) {
      if (qubits.empty()) throw InvalidArgument("mcz: no qubits given; allowed one or more");
      t = qubits.back();
      qubits.pop_back();
    }
    return self.append(gates::mcz(std::move(qubits), *t));
  }, py::arg("qubits"), py::arg("target") = py::none(),
        "Z controlled on the others: mcz([0, 1, 2]) (symmetric: the last is the target) or mcz(controls, target)", kSelf);
  c.def("mcp", [](Circuit& self, double lam, const std::vector<py::object>& ctl, IntArg t) -> Circuit& {
    return self.append(gates::mcp(lam, qubits_arg(self, ctl, "mcp", "controls"), qubit_arg(self, t, "mcp", "target")));
  }, py::arg("lam"), py::arg("controls"), py::arg("target"), "Multi-controlled phase", kSelf);
  c.def("unitary", [](Circuit& self, const py::array_t<std::complex<double>, py::array::forcecast>& mat,
                      const std::vector<py::object>& targets) -> Circuit& {
    return self.append(gates::unitary(to_matrix(mat), qubits_arg(self, targets, "unitary", "targets")));
  }, py::arg("matrix"), py::arg("targets"), "Dense 2^k x 2^k unitary on k targets (targets[0] is the matrix index's low bit)",
        kSelf);
  c.def("measure", [](Circuit& self, IntArg q, IntArg b) -> Circuit& {
    return self.append(gates::measure(qubit_arg(self, q, "measure", "qubit"),
                                      bit_arg(self.num_clbits(), b, "measure", "clbit", "classical bit")));
  },
        py::arg("qubit"), py::arg("clbit"), kSelf);
  c.def("reset", [](Circuit& self, IntArg q) -> Circuit& {
    return self.append(gates::reset(qubit_arg(self, q, "reset", "qubit")));
  }, py::arg("qubit"), kSelf);
  c.def("barrier", [](Circuit& self, const std::vector<py::object>& qubits) -> Circuit& {
    return self.append(gates::barrier(qubits_arg(self, qubits, "barrier", "qubits")));
  }, py::arg("qubits") = std::vector<py::object>{}, "Scheduling fence; no qubits means all", kSelf);
}

}  // namespace qlasim::py_bind
