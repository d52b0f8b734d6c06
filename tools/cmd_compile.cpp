// qlasim compile / stats: one action register's circuit and its gate counts. Registered here by issue 4.
#include "tools/commands.hpp"

namespace qlasim::cli {

void add_compile_commands(CLI::App& /*app*/) {}

}  // namespace qlasim::cli
