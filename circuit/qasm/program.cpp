#include "circuit/qasm/program.hpp"

#include "circuit/qasm/parser3.hpp"
#include "circuit/qasm/semantics.hpp"

namespace qlasim::qasm {

bool Program::is_static() const noexcept { return impl_->circuit.has_value(); }

const Circuit& Program::circuit() const {
  if (!impl_->circuit) throw ParseErrors({*impl_->why_dynamic});
  return *impl_->circuit;
}

const std::string& Program::dynamic_reason() const noexcept { return impl_->reason; }

int Program::num_clbits() const noexcept { return impl_->num_clbits; }

std::string Program::to_qasm3() const {
  return impl_->circuit ? qasm::to_qasm3(*impl_->circuit) : detail::print_program(*impl_);
}

void Program::run_shot(Machine& machine, std::vector<std::uint8_t>& clbits) const {
  detail::run_program(*impl_, machine, clbits);
}

Program load(std::string_view text, const std::string& filename, const Limits& limits, const Inputs& inputs) {
  Program p;
  if (detail::reader_version(text) == 2) {
    if (!inputs.empty())
      throw InvalidArgument("--param " + inputs.begin()->first + ": '" + filename + "' is OpenQASM 2.0, which has no inputs");
    auto loaded = std::make_shared<detail::Loaded>();
    loaded->circuit = parse(text, filename, limits);
    loaded->num_clbits = loaded->circuit->num_clbits();
    p.impl_ = std::move(loaded);
    return p;
  }
  p.impl_ = detail::load_program(text, filename, limits, inputs);
  return p;
}

Program load_file(const std::string& path, const Limits& limits, const Inputs& inputs) {
  const std::string text = read_program(path, limits);
  return load(text, path == "-" ? std::string("<stdin>") : path, limits, inputs);
}

}  // namespace qlasim::qasm
