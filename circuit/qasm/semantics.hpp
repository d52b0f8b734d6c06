#pragma once
// OpenQASM 3 semantics (internal to circuit/qasm): a parsed program with its includes, lowered
// to a Circuit at load when it can be, and run shot by shot otherwise.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "circuit/qasm/ast.hpp"
#include "circuit/qasm/program.hpp"

namespace qlasim::qasm::detail {

struct Loaded {
  Limits limits;
  Inputs inputs;
  std::vector<std::string> file_names;      // by ast::Pos::file
  std::vector<ast::File> files;             // files[0] is the main file
  std::map<const ast::Stmt*, int> includes; // include statement -> file index
  std::optional<Circuit> circuit;           // the lowered program, if it has no run-time control
  std::optional<ParseError> why_dynamic;    // otherwise, the construct that needs run time
  std::string reason;                       // its message, "file:line:col: ..." 
  int num_clbits = 0;
};

// Parses, reads includes, checks and lowers. Throws ParseErrors / ResourceLimit / InvalidArgument.
std::shared_ptr<Loaded> load_program(std::string_view text, const std::string& filename, const Limits& limits,
                                     const Inputs& inputs);
// OpenQASM 3 text of the program as written (loops, subroutines, conditions kept; includes inlined).
std::string print_program(const Loaded& program);
// One shot against `machine`.
void run_program(const Loaded& program, Machine& machine, std::vector<std::uint8_t>& clbits);

}  // namespace qlasim::qasm::detail
