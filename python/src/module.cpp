// qlasim._core: the extension module behind the `qlasim` package (docs/python.md).
#include <climits>
#include <string>

#include "bindings.hpp"
#include "qla/experiment.hpp"
#include "qlasim_version.hpp"

namespace qlasim::py_bind {

std::uint64_t to_u64(py::handle value, const char* what, std::uint64_t lo, std::uint64_t hi) {
  if (!PyLong_Check(value.ptr()) || PyBool_Check(value.ptr()))
    throw py::type_error(std::string(what) + " must be an int, got " + std::string(py::str(py::type::of(value).attr("__name__"))));
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  std::uint64_t u = 0;
  bool ok = overflow == 0 && v >= 0;
  if (ok) {
    u = static_cast<std::uint64_t>(v);
  } else if (overflow > 0) {
    u = PyLong_AsUnsignedLongLong(value.ptr());
    if (PyErr_Occurred()) {
      PyErr_Clear();
    } else {
      ok = true;
    }
  }
  if (!ok || u < lo || u > hi)
    throw py::value_error(std::string(what) + " is " + std::string(py::str(value)) + ", allowed " + std::to_string(lo) +
                          ".." + std::to_string(hi));
  return u;
}

int to_int(py::handle value, const char* what, long long lo, long long hi) {
  if (!PyLong_Check(value.ptr()) || PyBool_Check(value.ptr()))
    throw py::type_error(std::string(what) + " must be an int, got " + std::string(py::str(py::type::of(value).attr("__name__"))));
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  if (overflow != 0 || v < lo || v > hi)
    throw py::value_error(std::string(what) + " is " + std::string(py::str(value)) + ", allowed " + std::to_string(lo) +
                          ".." + std::to_string(hi));
  return static_cast<int>(v);
}

void bind_errors(py::module_& m) {
  // ParseError(ValueError) with file/line/column; ResourceLimit(MemoryError); InvalidArgument is
  // ValueError; any other qlasim error RuntimeError. The message is the library's, as the CLI prints it.
  static py::exception<ParseError> parse_error(m, "ParseError", PyExc_ValueError);
  static py::exception<ResourceLimit> resource_limit(m, "ResourceLimit", PyExc_MemoryError);
  parse_error.doc() = "Malformed OpenQASM or map text; carries file, line and column of the first error.";
  resource_limit.doc() = "A request past a resource bound (memory, qubits, shots, ...), refused before spending it.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      py::object exc = py::handle(parse_error.ptr())(e.what());
      exc.attr("file") = e.file();
      exc.attr("line") = e.line();
      exc.attr("column") = e.column();
      PyErr_SetObject(parse_error.ptr(), exc.ptr());
    } catch (const ResourceLimit& e) {
      resource_limit(e.what());
    } catch (const InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
}

}  // namespace qlasim::py_bind

PYBIND11_MODULE(_core, m) {
  using namespace qlasim::py_bind;
  m.doc() = "qlasim's compiled core; import the `qlasim` package instead.";
  m.attr("__version__") = QLASIM_VERSION;
  bind_errors(m);
  bind_circuit(m);
  bind_simulator(m);
  bind_qla(m);
}
