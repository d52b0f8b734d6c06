#pragma once
// Shared pieces of the qlasim._core extension. The bindings only convert: every computation is a
// call into circuit/, simulator/ or qla/.
#include <pybind11/pybind11.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "circuit/error.hpp"
#include "simulator/executor.hpp"

namespace qlasim::py_bind {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_circuit(py::module_& m);
void bind_simulator(py::module_& m);
void bind_qla(py::module_& m);

// Integer arguments: any integral object (int, NumPy integers, anything with __index__; not bool),
// else TypeError "<what> must be an int, got <type>".
py::int_ to_index(py::handle value, const char* what);
// Its decimal text.
inline std::string int_text(const py::int_& i) { return py::str(static_cast<py::handle>(i)).cast<std::string>(); }
// Its value, nullopt if it does not fit in a long long.
std::optional<long long> index_value(py::handle value, const char* what);
// An integer argument in [lo, hi], else ValueError "<what> is <value>, allowed lo..hi".
std::uint64_t to_u64(py::handle value, const char* what, std::uint64_t lo, std::uint64_t hi);
int to_int(py::handle value, const char* what, long long lo, long long hi);
// A path argument: str, bytes or os.PathLike, as the file system's bytes (os.fsencode; ValueError
// for a null byte), else TypeError.
std::string to_path(py::handle value, const char* what);
// Library text that may hold such a path (messages, file names) as a str, as os.fsdecode makes it:
// bytes that are not UTF-8 become surrogate escapes (os.fsencode gives them back).
py::str fs_text(const std::string& text);

// A cancel check for library calls that run with the GIL released: at most every 20 ms it takes
// the GIL and runs Python's signal handlers (PyErr_CheckSignals); once one raised (Ctrl-C:
// KeyboardInterrupt), it returns true and the Python error stays pending.
// An integer argument as the caller gave it, converted by to_int / to_u64 / index_value (which take
// any integral and name the argument in their errors); `int` in signatures.
struct IntArg {
  py::object value;
  operator py::handle() const { return value; }
};

class SignalPoll {
 public:
  CancelCheck check() const {
    auto s = state_;
    return [s] { return s->poll(); };
  }
  bool raised() const noexcept { return state_->raised; }

 private:
  struct State {
    std::chrono::steady_clock::time_point next{};
    bool raised = false;
    bool poll() {
      if (raised) return true;
      const auto now = std::chrono::steady_clock::now();
      if (now < next) return false;
      next = now + std::chrono::milliseconds(20);
      py::gil_scoped_acquire gil;
      raised = PyErr_CheckSignals() != 0;
      return raised;
    }
  };
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

// Runs f() with the GIL released when `release` is true, checking for Ctrl-C through the check it
// gets; a Cancelled run becomes the pending Python exception (KeyboardInterrupt).
template <class F>
auto call_interruptible(bool release, F&& f) {
  SignalPoll poll;
  std::optional<py::gil_scoped_release> nogil;
  if (release) nogil.emplace();
  try {
    return f(release ? poll.check() : CancelCheck{});
  } catch (const Cancelled&) {
    nogil.reset();
    if (poll.raised()) throw py::error_already_set();
    throw;
  }
}

}  // namespace qlasim::py_bind

namespace pybind11::detail {
template <>
struct type_caster<qlasim::py_bind::IntArg> {
  PYBIND11_TYPE_CASTER(qlasim::py_bind::IntArg, const_name("int"));
  bool load(handle src, bool) {
    if (!src) return false;
    value.value = reinterpret_borrow<object>(src);
    return true;
  }
  static handle cast(const qlasim::py_bind::IntArg& v, return_value_policy, handle) { return v.value.inc_ref(); }
};
}  // namespace pybind11::detail
