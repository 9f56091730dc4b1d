#pragma once

// `vantage job submit|get|list|watch|cancel|delete|artifact|types`.

#include "clients/cli/context.h"

namespace CLI {
class App;
}

namespace vantage::cli {

// Adds the subcommands to `app`; a parsed one stores itself in *command.
// `ctx` and `command` must outlive the parse and the run.
void AddJobCommands(CLI::App& app, Context& ctx, Command* command);

}  // namespace vantage::cli
