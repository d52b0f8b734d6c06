// qlasim: the command-line front end. Thin: parses options, calls the libraries, prints.
// Exit codes: 0 success, 1 bad input or failed run (qlasim::Error), 2 usage error,
// 3 resource limit, 4 internal error; 128 + signal (130 SIGINT, 143 SIGTERM) when a checkpointed
// `learn` run was stopped by a signal after saving its checkpoint. A failed write to standard
// output is an error (exit 1) like any other.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <exception>
#include <functional>
#include <iostream>
#include <string>
#include <utility>

#include "circuit/error.hpp"
#include "circuit/io.hpp"
#include "qla/experiment.hpp"
#include "qlasim_version.hpp"
#include "tools/commands.hpp"
#include "tools/mpi_hooks.hpp"

namespace {

int run(int argc, char** argv) {
  CLI::App app{"qlasim: a gate-level quantum circuit simulator with a QLA compiler backend"};
  app.set_version_flag("--version", std::string("qlasim ") + QLASIM_VERSION);
  app.require_subcommand(1);
  qlasim::cli::add_info_command(app);
  qlasim::cli::add_qasm_commands(app);
  qlasim::cli::add_compile_commands(app);
  qlasim::cli::add_qla_commands(app);
  // CLI11 says only "A subcommand is required" both without a command and for an unknown one
  // (`qlasim noise`); name the word and list the commands instead.
  std::string names;
  bool known = false;
  for (const CLI::App* sub : std::as_const(app).get_subcommands(std::function<bool(const CLI::App*)>{})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    known = known || (argc >= 2 && sub->get_name() == argv[1]);
  }
  if (argc < 2 || (argv[1][0] != '-' && !known)) {
    if (argc < 2)
      std::cerr << "qlasim: a command is required; commands: " << names << "\nRun with --help for more information.\n";
    else
      std::cerr << "qlasim: '" << argv[1] << "' is not a command; commands: " << names
                << (std::string(argv[1]) == "noise" ? " (noise models are read by run --noise and learn --noise)" : "")
                << "\nRun with --help for more information.\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const qlasim::qla::Interrupted& e) {
    std::cerr << "qlasim: " << e.what() << '\n';
    return e.exit_code();
  } catch (const qlasim::ResourceLimit& e) {
    std::cerr << "qlasim: error: " << e.what() << '\n';
    return 3;
  } catch (const qlasim::Error& e) {
    std::cerr << "qlasim: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "qlasim: internal error: " << e.what() << '\n';
    return 4;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Idle OpenMP threads must not burn a core: libgomp spins by default, and on a busy machine a
  // spinning team made runs 40 times slower than one thread. libgomp reads OMP_WAIT_POLICY only
  // when it is loaded, before main, so when the user has not chosen a policy (OMP_WAIT_POLICY or
  // GOMP_SPINCOUNT) we set it to passive and start this program again, once. If that exec fails
  // we simply go on with libgomp's default. `qlasim info` shows the policy in force.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && std::getenv("GOMP_SPINCOUNT") == nullptr) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    setenv("QLASIM_SET_WAIT_POLICY", "1", 1);
    execv("/proc/self/exe", argv);
  }
  // Everything written to std::cout goes through a checked buffer: a failed write (a full disk,
  // /dev/full, a closed descriptor) is an error with exit code 1, never a silent loss.
  qlasim::CheckedFdBuf out(STDOUT_FILENO);
  std::streambuf* const old = std::cout.rdbuf(&out);
  int code = qlasim::cli::run_maybe_distributed(argc, argv, run);  // under mpirun: tools/cmd_run_mpi.cpp
  try {
    std::cout.flush();
    out.finish("standard output");
  } catch (const qlasim::IoError& e) {
    std::cerr << "qlasim: error: " << e.what() << '\n';
    if (code == 0) code = 1;
  }
  std::cout.rdbuf(old);
  return code;
}
