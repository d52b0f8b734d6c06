#pragma once
// Each subcommand family registers itself on the CLI11 app; qlasim.cpp only wires them together.
// A command's callback throws qlasim::Error on bad input; main() turns it into a message and an
// exit code.
#include <CLI/CLI.hpp>

namespace qlasim::cli {

void add_info_command(CLI::App& app);
void add_qasm_commands(CLI::App& app);  // run, convert (tools/cmd_qasm.cpp)
void add_compile_commands(CLI::App& app);  // compile, stats (tools/cmd_compile.cpp)
void add_qla_commands(CLI::App& app);      // learn (tools/cmd_qla.cpp)

}  // namespace qlasim::cli
