#pragma once
// Shared pieces of the qlasim._core extension. The bindings only convert: every computation is a
// call into circuit/, simulator/ or qla/.
#include <pybind11/pybind11.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>

#include "circuit/error.hpp"
#include "simulator/executor.hpp"

namespace qlasim::py_bind {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_circuit(py::module_& m);
void bind_simulator(py::module_& m);
void bind_qla(py::module_& m);

// An integer argument in [lo, hi], else ValueError "<what> is <value>, allowed lo..hi".
std::uint64_t to_u64(py::handle value, const char* what, std::uint64_t lo, std::uint64_t hi);
int to_int(py::handle value, const char* what, long long lo, long long hi);

// A cancel check for library calls that run with the GIL released: at most every 20 ms it takes
// the GIL and runs Python's signal handlers (PyErr_CheckSignals); once one raised (Ctrl-C:
// KeyboardInterrupt), it returns true and the Python error stays pending.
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
