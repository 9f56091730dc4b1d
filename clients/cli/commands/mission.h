#pragma once

// `vantage mission get|export|preview`.

#include "clients/cli/context.h"

namespace CLI {
class App;
}

namespace vantage::cli {

// Adds the subcommands to `app`; a parsed one stores itself in *command.
// `ctx` and `command` must outlive the parse and the run.
void AddMissionCommands(CLI::App& app, Context& ctx, Command* command);

}  // namespace vantage::cli
