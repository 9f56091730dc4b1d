#pragma once

// `vantage server info`: what the server is (version, job types, limits).

#include "clients/cli/context.h"

namespace CLI {
class App;
}

namespace vantage::cli {

// Adds the subcommands to `app`; a parsed one stores itself in *command.
// `ctx` and `command` must outlive the parse and the run.
void AddServerCommands(CLI::App& app, Context& ctx, Command* command);

}  // namespace vantage::cli
