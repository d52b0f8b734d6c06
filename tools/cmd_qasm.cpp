// qlasim run / convert: OpenQASM in and out. Registered here by the OpenQASM work (issue 3).
#include "tools/commands.hpp"

namespace qlasim::cli {

void add_qasm_commands(CLI::App& /*app*/) {}

}  // namespace qlasim::cli
