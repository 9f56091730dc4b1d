// vantage: the command-line client of vantaged. Thin: it only talks gRPC.
// The commands live in commands/; this file wires the global flags, the
// exit codes of a bad command line, and runs the one command parsed.

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "clients/cli/commands/health.h"
#include "clients/cli/commands/job.h"
#include "clients/cli/commands/mission.h"
#include "clients/cli/commands/scene.h"
#include "clients/cli/commands/server.h"
#include "clients/cli/context.h"

namespace {

constexpr char kFooter[] = R"(
Examples:
  export VANTAGE_SERVER=127.0.0.1:50051
  vantage health
  SCENE=$(vantage scene upload --kind waypoints --crs EPSG:7415 roof.csv | tail -1)
  JOB=$(vantage job submit --type route --scene $SCENE --set takeoff.x=84900 \
          --set takeoff.y=447500 --set takeoff.z=0 --label order=wo-17 | tail -1)
  vantage job watch $JOB
  vantage mission export $JOB --uav all --format csv --out-dir out
  vantage job types repair            # scene roles and params of a job type
  vantage job list --type repair --label order=wo-17 --json

Environment:
  VANTAGE_SERVER  vantaged address HOST:PORT (default 127.0.0.1:50051);
                  --server overrides it
  VANTAGE_TOKEN   bearer token when neither --token nor --token-file is
                  given

Exit codes:
  0   success (job watch: the job SUCCEEDED)
  1   the job FAILED, or any other error
  2   the job was CANCELLED
  3   deadline exceeded or server unavailable (retry later)
  64  usage error (bad command line, params or labels)

With --json every command prints JSON on stdout and an error as one JSON
object on stderr: {"code": "NOT_FOUND", "message": ..., "reason": ...,
"field_violations": [{"field": ..., "description": ...}]}.
)";

// Whether --json was on a command line that failed to parse: its error
// should still be JSON.
bool HasJsonFlag(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0) return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  using vantage::cli::Command;
  using vantage::cli::Context;
  Context ctx;
  auto& flags = ctx.mutable_flags();
  const char* env = std::getenv("VANTAGE_SERVER");
  flags.server = env != nullptr && *env != '\0' ? env : "127.0.0.1:50051";

  CLI::App app{"vantage - client of vantaged, the UAV planning service"};
  app.set_version_flag("--version", "vantage " VANTAGE_VERSION);
  app.require_subcommand(1);
  app.name("vantage");
  app.fallthrough();
  app.add_option("--server", flags.server,
                 "vantaged address HOST:PORT (env VANTAGE_SERVER)")
      ->capture_default_str();
  app.add_flag("--json", flags.json,
               "print whole objects as JSON on stdout, errors as JSON on "
               "stderr (for scripts)");
  app.add_option("--timeout", flags.timeout_s,
                 "seconds per call; for uploads, downloads and waiting for a "
                 "lost server in `job watch`, the longest silence")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--tls", flags.tls, "connect with TLS");
  app.add_option("--ca", flags.ca_file,
                 "PEM CA of the server's certificate (implies --tls; "
                 "default: the system's roots)");
  app.add_option("--cert", flags.cert_file,
                 "PEM client certificate for mutual TLS (with --key)");
  app.add_option("--key", flags.key_file, "PEM private key of --cert");
  app.add_option("--token", flags.token,
                 "bearer token (visible in ps: prefer --token-file or "
                 "VANTAGE_TOKEN)");
  app.add_option("--token-file", flags.token_file,
                 "file holding the bearer token");

  Command command;
  vantage::cli::AddHealthCommands(app, ctx, &command);
  vantage::cli::AddServerCommands(app, ctx, &command);
  vantage::cli::AddSceneCommands(app, ctx, &command);
  vantage::cli::AddJobCommands(app, ctx, &command);
  vantage::cli::AddMissionCommands(app, ctx, &command);
  // After the subcommands, which would otherwise inherit it.
  app.footer(kFooter);

  if (argc <= 1) {
    std::cerr << app.help();
    return vantage::cli::kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with exit code 0.
    if (e.get_exit_code() == 0) return app.exit(e);
    flags.json = flags.json || HasJsonFlag(argc, argv);
    return ctx.Usage(e.what());
  }
  if (!command) return ctx.Usage("no command given");
  if (absl::Status s = ctx.Prepare(); !s.ok()) return ctx.FailLocal(s);
  return command();
}
