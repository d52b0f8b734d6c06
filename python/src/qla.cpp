// qlasim.qla: register circuits, update counts, gridworlds and learning runs.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <atomic>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "qla/compiler.hpp"
#include "qla/experiment.hpp"
#include "qla/gridworld.hpp"

namespace qlasim::py_bind {
namespace {

// An angle given as a number (radians) or as text ("pi/2", "2pi/3", "0.3").
std::optional<double> angle_from(const py::object& v, const char* what) {
  if (v.is_none()) return std::nullopt;
  if (py::isinstance<py::str>(v)) return qla::parse_angle(v.cast<std::string>());
  PyObject* o = v.ptr();
  if (PyBool_Check(o) || !(PyFloat_Check(o) || PyLong_Check(o) || PyIndex_Check(o) || py::hasattr(v, "__float__")))
    throw py::type_error(std::string(what) + " must be a number (radians), text such as 'pi/2' or None, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  const double a = PyFloat_AsDouble(o);
  if (a == -1.0 && PyErr_Occurred()) throw py::error_already_set();
  return a;
}

qla::OracleForm form_from(const std::string& form) {
  if (form == "x") return qla::OracleForm::ExplicitX;
  if (form == "negctrl") return qla::OracleForm::NegatedControls;
  throw InvalidArgument("form is '" + form + "', allowed x or negctrl");
}

// The register's arguments; values past the integer types the library takes are refused here with
// the library's own ranges (register_spec checks the rest).
qla::IterationSpec spec_from(py::handle actions, py::handle mark, py::handle iterations, const py::object& phase,
                             const py::object& varphi, const std::string& form) {
  const std::uint64_t a = to_u64(actions, "actions", 2, std::uint64_t{1} << qla::kMaxRegisterQubits);
  const std::optional<long long> m = index_value(mark, "mark");
  if (!m || *m < 0)
    throw InvalidArgument("mark is " + int_text(to_index(mark, "mark")) + ", allowed 0.." +
                          std::to_string(a - 1) + " for " + std::to_string(a) + " actions");
  const std::optional<long long> it = index_value(iterations, "iterations");
  if (!it || *it < INT_MIN || *it > INT_MAX)
    throw InvalidArgument("iterations is " + int_text(to_index(iterations, "iterations")) + ", allowed 0.." +
                          std::to_string(INT_MAX));
  return qla::register_spec(a, static_cast<std::uint64_t>(*m), static_cast<int>(*it), angle_from(phase, "phase"),
                            angle_from(varphi, "varphi"), form_from(form));
}

// A map's action count: the library checks 4 or 8 (its message); a value past int's range, which
// cannot reach it, is refused here alike.
int actions_from(py::handle actions) {
  const std::optional<long long> a = index_value(actions, "actions");
  if (!a || *a < INT_MIN || *a > INT_MAX)
    throw InvalidArgument("gridworld: actions = " + int_text(to_index(actions, "actions")) + ", allowed 4 or 8");
  return static_cast<int>(*a);
}

// The dict `qlasim stats --json` prints for one basis.
py::dict counts_dict(const qla::BasisCounts& c) {
  py::dict d;
  d["basis"] = std::string(basis_name(c.basis));
  d["gates"] = py::cast(c.gates);
  d["total"] = c.total;
  d["two_qubit"] = c.two_qubit;
  d["depth"] = c.depth;
  d["t_count"] = c.t_count ? py::object(py::int_(*c.t_count)) : py::object(py::none());
  d["ancillas"] = c.ancillas;
  d["method"] = c.method;
  return d;
}

template <class T>
py::array_t<T> column(const qla::ExperimentResult& res, T (*get)(const qla::RunResult&, const qla::EpisodeRecord&, std::size_t)) {
  std::size_t n = 0;
  for (const auto& r : res.runs) n += r.episodes.size();
  py::array_t<T> out(static_cast<py::ssize_t>(n));
  T* p = out.mutable_data();
  for (const auto& r : res.runs)
    for (std::size_t e = 0; e < r.episodes.size(); ++e) *p++ = get(r, r.episodes[e], e);
  return out;
}

}  // namespace

void bind_qla(py::module_& root) {
  py::module_ m = root.def_submodule("qla", "The QLA compiler backend and learner");

  m.def("compile_register", [](IntArg actions, IntArg mark, IntArg iterations, py::object phase,
                               py::object varphi, const std::string& form, const std::string& basis) {
    return qla::compile_register(spec_from(actions, mark, iterations, phase, varphi, form),
                                 to_int(iterations, "iterations", 0, INT_MAX), basis_from_name(basis)).circuit;
  }, py::arg("actions"), py::arg("mark"), py::arg("iterations"), py::arg("phase") = py::none(),
     py::arg("varphi") = py::none(), py::arg("form") = "x", py::arg("basis") = "native",
     "The register circuit `qlasim compile` prints: H on every qubit, then `iterations` Grover iterations\n"
     "marking `mark` (phase-generalised with phase = phi, varphi; radians or text like 'pi/2').");

  m.def("update_stats", [](IntArg actions, IntArg mark, IntArg iterations, py::object phase,
                           py::object varphi, const std::string& form, std::optional<std::string> basis) -> py::object {
    const qla::IterationSpec spec = spec_from(actions, mark, iterations, phase, varphi, form);
    const int count = to_int(iterations, "iterations", 0, INT_MAX);
    if (basis) return counts_dict(qla::update_counts(spec, count, basis_from_name(*basis)));
    py::list all;
    for (Basis b : {Basis::Native, Basis::CxU, Basis::CliffordT}) all.append(counts_dict(qla::update_counts(spec, count, b)));
    return all;
  }, py::arg("actions"), py::arg("mark"), py::arg("iterations") = 1, py::arg("phase") = py::none(),
     py::arg("varphi") = py::none(), py::arg("form") = "x", py::arg("basis") = py::none(),
     "The counts of one update (no preparation), the dict `qlasim stats --json` prints; a list of three dicts\n"
     "(native, cx-u, clifford-t) when basis is None.");

  py::class_<qla::Gridworld>(m, "Gridworld", "A gridworld map (docs/qla.md): walls, start, goal, the step rule.")
      .def(py::init([](py::handle name_or_path, IntArg actions) {
             return qla::Gridworld::load(to_path(name_or_path, "map"), actions_from(actions));
           }),
           py::arg("map"), py::arg("actions") = 4, "A built-in map (paper13, paper20, open13) or a map file")
      .def_static("parse", [](const std::string& text, const std::string& source, IntArg actions) {
        return qla::Gridworld::parse(text, source, actions_from(actions));
      }, py::arg("text"), py::arg("source") = "<map>", py::arg("actions") = 4)
      .def_static("builtin_names", &qla::Gridworld::builtin_names)
      .def_property_readonly("name", [](const qla::Gridworld& g) { return fs_text(g.name()); })
      .def_property_readonly("rows", &qla::Gridworld::rows)
      .def_property_readonly("cols", &qla::Gridworld::cols)
      .def_property_readonly("num_states", &qla::Gridworld::num_states)
      .def_property_readonly("num_actions", &qla::Gridworld::num_actions)
      .def_property_readonly("start", [](const qla::Gridworld& w) { return py::make_tuple(w.row(w.start()), w.col(w.start())); })
      .def_property_readonly("goal", [](const qla::Gridworld& w) { return py::make_tuple(w.row(w.goal()), w.col(w.goal())); })
      .def_property_readonly("shortest_path", &qla::Gridworld::shortest_path)
      .def_property_readonly("free_cells", &qla::Gridworld::free_cells)
      .def_property_readonly("walls", [](const qla::Gridworld& w) {
        py::array_t<bool> out({w.rows(), w.cols()});
        bool* p = out.mutable_data();
        for (int s = 0; s < w.num_states(); ++s) p[s] = w.is_wall(s);
        return out;
      }, "rows x cols bool array, True on walls")
      .def("distances_to_goal", [](const qla::Gridworld& w) {
        const std::vector<int> d = w.distances_to_goal();
        py::array_t<int> out({w.rows(), w.cols()});
        std::copy(d.begin(), d.end(), out.mutable_data());
        return out;
      }, "rows x cols BFS steps to the goal, -1 on walls and cut-off cells")
      .def("to_text", &qla::Gridworld::to_text);

  m.def("agent_names", &qla::agent_names);

  // learn(): the records as columns and the summary as summary.json's text; qlasim/qla.py makes
  // them a structured array and a dict.
  // `map` is a name or path (str), or a Gridworld: that map itself, its cells and its action count.
  m.def("_learn", [](py::object map, const std::vector<std::string>& agents, IntArg episodes, IntArg seeds,
                     IntArg seed, std::optional<double> k, std::optional<double> alpha, std::optional<double> epsilon,
                     std::optional<double> max_phase, double gamma, py::object actions, const std::string& measure,
                     const std::string& reading, IntArg max_steps,
                     IntArg threads, py::object progress) {
    qla::ExperimentConfig cfg;
    if (py::isinstance<qla::Gridworld>(map)) {
      const auto& world = map.cast<const qla::Gridworld&>();
      const std::optional<long long> want = actions.is_none() ? std::nullopt : index_value(actions, "actions");
      if (!actions.is_none() && (!want || *want != world.num_actions()))
        throw InvalidArgument("learn: actions is " + std::string(py::str(actions)) + " but the Gridworld has " +
                              std::to_string(world.num_actions()) +
                              " actions; leave actions unset (the map's count is used) or make the Gridworld with actions=" +
                              std::string(py::str(actions)));
      cfg.world = std::make_shared<const qla::Gridworld>(world);
      cfg.map = world.name();
      cfg.actions = world.num_actions();
    } else {
      cfg.map = to_path(map, "map");
      cfg.actions = actions.is_none() ? 4 : actions_from(actions);
    }
    cfg.agents = agents;
    // The library's ranges (qla/experiment.cpp, with its messages), checked here too because a
    // value past int's range cannot reach it.
    cfg.episodes = to_int(episodes, "learn: episodes", 1, 10000000);
    cfg.seeds = to_int(seeds, "learn: seeds", 1, 100000);
    cfg.seed = to_u64(seed, "seed", 0, UINT64_MAX);
    cfg.k = k;
    cfg.alpha = alpha;
    cfg.epsilon = epsilon;
    cfg.max_phase = max_phase;
    cfg.gamma = gamma;
    if (measure != "probabilities" && measure != "shots")
      throw InvalidArgument("measure is '" + measure + "', allowed probabilities or shots");
    cfg.measure = measure == "shots" ? qla::MeasureMode::Shots : qla::MeasureMode::Probabilities;
    cfg.reading = qla::parse_reading(reading);
    cfg.max_steps = to_int(max_steps, "learn: max-steps", 1, 100000000);
    cfg.threads = to_int(threads, "learn: threads", 0, 1024);

    // The library calls report() from this thread about ten times a second while its workers run;
    // it takes the GIL, runs signal handlers and the user's callback, and stops the run at the next
    // episode boundary if either raised.
    std::atomic<int> stop{0};
    std::optional<py::error_already_set> pending;
    auto report = [&](std::uint64_t done, std::uint64_t total) {
      if (stop.load() != 0) return;
      py::gil_scoped_acquire gil;
      try {
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!progress.is_none()) progress(done, total);
      } catch (py::error_already_set& e) {
        pending = std::move(e);
        stop.store(SIGINT);
      }
    };
    qla::CheckpointOptions ck;
    ck.stop = &stop;
    std::optional<qla::ExperimentResult> res;
    try {
      py::gil_scoped_release nogil;
      res = qla::run_experiment(cfg, report, {}, ck);
    } catch (const qla::Interrupted&) {
      if (pending) throw std::move(*pending);
      throw;
    }
    if (pending) throw std::move(*pending);  // the callback raised after the last episode
    py::dict cols;
    cols["agent"] = py::cast([&] {
      std::vector<std::string> names;
      for (const auto& r : res->runs) names.insert(names.end(), r.episodes.size(), r.agent);
      return names;
    }());
    cols["seed"] = column<std::uint64_t>(*res, [](const qla::RunResult& r, const qla::EpisodeRecord&, std::size_t) { return r.seed; });
    cols["episode"] = column<std::int32_t>(*res, [](const qla::RunResult&, const qla::EpisodeRecord&, std::size_t e) {
      return static_cast<std::int32_t>(e + 1);
    });
    cols["steps"] = column<std::int32_t>(*res, [](const qla::RunResult&, const qla::EpisodeRecord& x, std::size_t) {
      return static_cast<std::int32_t>(x.steps);
    });
    cols["return"] = column<double>(*res, [](const qla::RunResult&, const qla::EpisodeRecord& x, std::size_t) { return x.ret; });
    cols["grover_iterations"] = column<std::uint64_t>(*res, [](const qla::RunResult&, const qla::EpisodeRecord& x, std::size_t) {
      return x.iterations;
    });
    cols["gates_executed"] = column<std::uint64_t>(*res, [](const qla::RunResult&, const qla::EpisodeRecord& x, std::size_t) {
      return x.gates;
    });
    return py::make_tuple(cols, qla::to_json(*res));
  }, py::arg("map"), py::arg("agents"), py::arg("episodes"), py::arg("seeds"), py::arg("seed"), py::arg("k"),
     py::arg("alpha"), py::arg("epsilon"), py::arg("max_phase"), py::arg("gamma"), py::arg("actions"),
     py::arg("measure"), py::arg("reading"), py::arg("max_steps"), py::arg("threads"), py::arg("progress"));
}

}  // namespace qlasim::py_bind
