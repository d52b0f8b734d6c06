// qlasim learn: the QLA learner on gridworlds. Registered here by issue 4.
#include "tools/commands.hpp"

namespace qlasim::cli {

void add_qla_commands(CLI::App& /*app*/) {}

}  // namespace qlasim::cli
