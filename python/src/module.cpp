// qlasim._core: the extension module behind the `qlasim` package (docs/python.md).
#include <climits>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "qla/experiment.hpp"
#include "qlasim_version.hpp"

namespace qlasim::py_bind {

namespace {

// The name of value's type, for TypeError messages.
std::string type_name(py::handle value) { return py::str(py::type::of(value).attr("__name__")); }

// Python bools (and NumPy's) are integers to Python, but never a count, an index or a seed here.
bool is_bool(py::handle value) {
  if (PyBool_Check(value.ptr())) return true;
  const py::handle t = py::type::of(value);
  return type_name(value).rfind("bool", 0) == 0 && py::hasattr(t, "__module__") &&
         py::str(t.attr("__module__")).cast<std::string>() == "numpy";
}

}  // namespace

py::int_ to_index(py::handle value, const char* what) {
  if (is_bool(value) || !PyIndex_Check(value.ptr()))
    throw py::type_error(std::string(what) + " must be an int, got " + type_name(value));
  PyObject* i = PyNumber_Index(value.ptr());
  if (!i) throw py::error_already_set();
  return py::reinterpret_steal<py::int_>(i);
}

std::optional<long long> index_value(py::handle value, const char* what) {
  const py::int_ i = to_index(value, what);
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow != 0) return std::nullopt;
  return v;
}

std::uint64_t to_u64(py::handle value, const char* what, std::uint64_t lo, std::uint64_t hi) {
  const py::int_ i = to_index(value, what);
  std::uint64_t u = 0;
  bool ok = false;
  if (PyObject_RichCompareBool(i.ptr(), py::int_(0).ptr(), Py_GE) == 1) {
    u = PyLong_AsUnsignedLongLong(i.ptr());
    if (PyErr_Occurred()) {
      PyErr_Clear();  // past 2^64 - 1
    } else {
      ok = true;
    }
  }
  if (!ok || u < lo || u > hi)
    throw py::value_error(std::string(what) + " is " + int_text(i) + ", allowed " + std::to_string(lo) +
                          ".." + std::to_string(hi));
  return u;
}

int to_int(py::handle value, const char* what, long long lo, long long hi) {
  const std::optional<long long> v = index_value(value, what);
  if (!v || *v < lo || *v > hi)
    throw py::value_error(std::string(what) + " is " + int_text(to_index(value, what)) + ", allowed " +
                          std::to_string(lo) + ".." + std::to_string(hi));
  return static_cast<int>(*v);
}

std::string to_path(py::handle value, const char* what) {
  if (!py::isinstance<py::str>(value) && !py::isinstance<py::bytes>(value) && !py::hasattr(value, "__fspath__"))
    throw py::type_error(std::string(what) + " must be a str, bytes or an os.PathLike, got " + type_name(value));
  // The file system's bytes, unchanged: a name need not be UTF-8 (b'\xff.qasm'), and os.fsencode
  // turns the surrogate escapes of a str made by os.fsdecode back into its bytes.
  const std::string path = py::bytes(py::module_::import("os").attr("fsencode")(value));
  if (path.find('\0') != std::string::npos)
    throw py::value_error(std::string(what) + " contains a null byte: " + std::string(py::repr(value)));
  return path;
}

py::str fs_text(const std::string& text) {
  return py::reinterpret_steal<py::str>(PyUnicode_DecodeFSDefaultAndSize(text.data(), static_cast<Py_ssize_t>(text.size())));
}

void bind_errors(py::module_& m) {
  // ParseError(ValueError) with file/line/column; ResourceLimit(MemoryError); InvalidArgument is
  // ValueError; IoError OSError; any other qlasim error RuntimeError. The message is the library's, as the CLI prints it.
  static py::exception<ParseError> parse_error(m, "ParseError", PyExc_ValueError);
  static py::exception<ResourceLimit> resource_limit(m, "ResourceLimit", PyExc_MemoryError);
  parse_error.doc() = "Malformed OpenQASM or map text; carries file, line and column of the first error.";
  resource_limit.doc() = "A request past a resource bound (memory, qubits, shots, ...), refused before spending it.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      py::object exc = py::handle(parse_error.ptr())(fs_text(e.what()));
      exc.attr("file") = fs_text(e.file());
      exc.attr("line") = e.line();
      exc.attr("column") = e.column();
      PyErr_SetObject(parse_error.ptr(), exc.ptr());
    } catch (const ResourceLimit& e) {
      PyErr_SetObject(resource_limit.ptr(), fs_text(e.what()).ptr());
    } catch (const InvalidArgument& e) {
      PyErr_SetObject(PyExc_ValueError, fs_text(e.what()).ptr());
    } catch (const IoError& e) {
      // OSError(errno, ...) picks the subclass (FileNotFoundError, IsADirectoryError, ...); the
      // exception raised is that subclass with the library's message alone and errno set.
      py::object type = py::reinterpret_borrow<py::object>(PyExc_OSError);
      if (e.error_number() != 0) type = py::type::of(type(e.error_number(), ""));
      py::object exc = type(fs_text(e.what()));
      if (e.error_number() != 0) exc.attr("errno") = e.error_number();
      PyErr_SetObject(type.ptr(), exc.ptr());
    } catch (const Error& e) {
      PyErr_SetObject(PyExc_RuntimeError, fs_text(e.what()).ptr());
    } catch (const py::cast_error& e) {
      // A value pybind11 could not convert is an argument of the wrong type (docs/python.md).
      PyErr_SetString(PyExc_TypeError, e.what());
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
