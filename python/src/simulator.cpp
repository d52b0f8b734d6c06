// StateVector (a NumPy view of its amplitudes) and simulate(): the run of `qlasim run`.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <climits>
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include "bindings.hpp"
#include "circuit/circuit.hpp"
#include "simulator/measure.hpp"
#include "simulator/run.hpp"

namespace qlasim::py_bind {
namespace {

using StatePtr = std::shared_ptr<StateVector>;

// Above this many amplitude updates (2^n times ops) a call releases the GIL and polls for Ctrl-C;
// below it the call is too short for either to matter, and skipping them keeps tiny calls cheap.
constexpr double kReleaseWork = double(1 << 18);

bool is_long(int num_qubits, std::size_t ops, std::uint64_t shots_rerun = 1) {
  return std::ldexp(static_cast<double>(ops + 1) * static_cast<double>(shots_rerun), num_qubits) >= kReleaseWork;
}

py::array_t<std::complex<double>> amplitudes_view(const StatePtr& s, py::handle owner) {
  return py::array_t<std::complex<double>>({static_cast<py::ssize_t>(s->size())}, {sizeof(Amp)}, s->data(), owner);
}

py::array_t<double> probabilities_of(const StateVector& s) {
  py::array_t<double> out(static_cast<py::ssize_t>(s.size()));
  const std::vector<double> p = probabilities(s);
  std::copy(p.begin(), p.end(), out.mutable_data());
  return out;
}

// shots: 1..kMaxShots; fewer is a bad argument (ValueError), more a resource bound (ResourceLimit,
// as the library's sample() refuses them; docs/python.md).
bool is_negative(const py::int_& i) { return PyObject_RichCompareBool(i.ptr(), py::int_(0).ptr(), Py_LT) == 1; }

std::uint64_t shots_from(py::handle shots) {
  const py::int_ i = to_index(shots, "shots");
  const std::string text = "shots is " + int_text(i) + ", allowed 1.." + std::to_string(kMaxShots);
  const std::optional<long long> v = index_value(i, "shots");
  if (is_negative(i) || (v && *v == 0)) throw InvalidArgument(text);
  if (!v || static_cast<std::uint64_t>(*v) > kMaxShots) throw ResourceLimit(text);
  return static_cast<std::uint64_t>(*v);
}

// num_qubits of StateVector(n): the library refuses n < 0 (InvalidArgument) and n > kMaxQubits
// (ResourceLimit) itself; a value past int's range gets the same answer here.
int state_qubits_from(py::handle n) {
  const py::int_ i = to_index(n, "num_qubits");
  const std::optional<long long> v = index_value(i, "num_qubits");
  if (v && *v >= INT_MIN && *v <= INT_MAX) return static_cast<int>(*v);
  const std::string text = "StateVector: num_qubits is " + int_text(i) + ", allowed 0.." +
                           std::to_string(StateVector::kMaxQubits);
  if (is_negative(i)) throw InvalidArgument(text);
  throw ResourceLimit(text);
}

// A vector's values as a NumPy array that owns them (no copy: sampling's memory is bounded by the
// library's check alone).
py::array_t<std::uint64_t> to_array(std::vector<std::uint64_t>&& values) {
  auto* owned = new std::vector<std::uint64_t>(std::move(values));
  py::capsule free(owned, [](void* p) { delete static_cast<std::vector<std::uint64_t>*>(p); });
  return py::array_t<std::uint64_t>({static_cast<py::ssize_t>(owned->size())}, {sizeof(std::uint64_t)}, owned->data(), free);
}

std::uint64_t seed_from(const py::object& seed) {
  if (seed.is_none()) return (static_cast<std::uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}();
  return to_u64(seed, "seed", 0, UINT64_MAX);
}

// The outcome of simulate(): as `qlasim run --json` reports it.
struct SimResult {
  int num_qubits = 0, num_clbits = 0;
  bool dynamic = false, measures = false;
  std::uint64_t shots = 0;
  StatePtr state;
  std::map<std::string, std::uint64_t> counts;
};

}  // namespace

void bind_simulator(py::module_& m) {
  py::class_<StateVector, StatePtr>(m, "StateVector",
                                    "2^n complex amplitudes; qubit 0 is the least significant bit of a basis index.")
      .def(py::init([](IntArg n) { return std::make_shared<StateVector>(state_qubits_from(n)); }),
           py::arg("num_qubits"), "|0...0> on n qubits; ResourceLimit if it does not fit in memory")
      .def_property_readonly("num_qubits", &StateVector::num_qubits)
      .def("__len__", &StateVector::size)
      .def("amplitudes", [](py::object self, bool copy) -> py::array {
        const StatePtr& s = self.cast<const StatePtr&>();
        if (copy) return py::array_t<std::complex<double>>(static_cast<py::ssize_t>(s->size()), s->data());  // copies
        return amplitudes_view(s, self);
      }, py::arg("copy") = false,
           "complex128 array of the amplitudes: a writable view of the state's memory (no copy; it keeps the state\n"
           "alive), or a copy with copy=True")
      .def("probabilities", [](const StateVector& s) { return probabilities_of(s); }, "|a_i|^2 by basis index")
      .def("norm", [](const StateVector& s) { return std::sqrt(norm_squared(s)); })
      .def("set_basis_state", [](StateVector& s, IntArg i) { s.set_basis_state(to_u64(i, "index", 0, s.size() - 1)); },
           py::arg("index"))
      .def("sample", [](const StateVector& s, IntArg shots, py::object seed) {
        const std::uint64_t n = shots_from(shots);
        Rng rng(seed_from(seed));
        return to_array(sample(s, n, rng));
      }, py::arg("shots"), py::arg("seed") = py::none(), "Basis indices drawn from |a_i|^2 (one pass over the state)")
      .def("apply", [](StateVector& s, const Circuit& c) {
        if (!c.is_unitary())
          throw InvalidArgument("StateVector.apply: the circuit measures, resets or is classically conditioned; apply "
                                "runs unitary circuits only: use qlasim.simulate(circuit, shots=...) for measurements");
        call_interruptible(is_long(s.num_qubits(), c.size()), [&](const CancelCheck& cancel) {
          Executor({}, cancel).run(c, s);
          return 0;
        });
      }, py::arg("circuit"), "Runs a unitary circuit on this state in place (the GIL is released for long runs)")
      .def("copy", [](const StateVector& s) { return std::make_shared<StateVector>(s); });

  py::class_<SimResult>(m, "Result", "What simulate() returns; the fields of `qlasim run --json`.")
      .def_readonly("num_qubits", &SimResult::num_qubits)
      .def_readonly("num_clbits", &SimResult::num_clbits)
      .def_readonly("dynamic", &SimResult::dynamic, "True if the circuit has mid-circuit measure, reset or if (sampled with shots, no state)")
      .def_property_readonly("state", [](const SimResult& r) -> py::object {
        return r.state ? py::cast(r.state) : py::none();
      }, "The state before the final measurements (None for a dynamic circuit)")
      .def_property_readonly("probabilities", [](const SimResult& r) -> py::object {
        return r.state ? py::object(probabilities_of(*r.state)) : py::none();
      }, "|a_i|^2 of that state by basis index, qubit 0 the least significant bit (None for a dynamic circuit)")
      .def_property_readonly("shots", [](const SimResult& r) -> py::object {
        return r.shots ? py::int_(r.shots) : py::object(py::none());
      })
      .def_property_readonly("counts", [](const SimResult& r) -> py::object {
        return r.shots ? py::cast(r.counts) : py::none();
      }, "Outcome counts keyed by c[m-1]..c[0] (by q[n-1]..q[0] if the circuit never measures); None without shots")
      .def("__repr__", [](const SimResult& r) {
        return "Result(num_qubits=" + std::to_string(r.num_qubits) + ", shots=" + std::to_string(r.shots) + ")";
      });

  m.def("simulate", [](const Circuit& c, py::object shots, py::object seed) {
    const std::uint64_t n_shots = shots.is_none() ? 0 : shots_from(shots);
    const bool dynamic = is_dynamic(c);
    const std::uint64_t reruns = dynamic ? (n_shots ? n_shots : kDefaultDynamicShots) : 1;
    // A unitary run without shots draws nothing: skip seeding a generator (most of a tiny call's cost).
    const bool draws = dynamic || n_shots > 0;
    std::optional<Rng> rng;
    if (draws) rng.emplace(seed_from(seed));
    else if (!seed.is_none()) to_u64(seed, "seed", 0, UINT64_MAX);  // still validated
    static thread_local Rng unused(0);
    CircuitRun run = call_interruptible(is_long(c.num_qubits(), c.size(), reruns), [&](const CancelCheck& cancel) {
      return run_circuit(c, n_shots, draws ? *rng : unused, cancel);
    });
    SimResult r;
    r.num_qubits = run.num_qubits;
    r.num_clbits = run.num_clbits;
    r.dynamic = run.dynamic;
    r.measures = run.measures;
    r.shots = run.shots;
    r.counts = std::move(run.counts);
    if (run.state) r.state = std::make_shared<StateVector>(std::move(*run.state));
    return r;
  }, py::arg("circuit"), py::arg("shots") = py::none(), py::arg("seed") = py::none(),
     "Simulates a circuit as `qlasim run` does. Without shots: the state before the final measurements and its\n"
     "probabilities. With shots: counts too (final measurements sampled in one pass). A circuit with mid-circuit\n"
     "measure, reset or if gets 1024 shots if none are given, branches its shots at uncertain outcomes and has\n"
     "no state. The same seed\n"
     "gives the same counts as `qlasim run --seed`. Long runs release the GIL and stop on Ctrl-C.");
}

}  // namespace qlasim::py_bind
