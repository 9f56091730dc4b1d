#include "clients/cli/commands/server.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include "clients/cli/call.h"
#include "clients/cli/output.h"
#include "clients/cli/params.h"
#include "vantage/v1/server.grpc.pb.h"

namespace vantage::cli {
namespace {

namespace v1 = ::vantage::v1;

void PrintServerInfo(const v1::ServerInfo& info) {
  fmt::print("vantaged {} ({}), API {}, {} workers\n", info.version(),
             info.build(), info.api_version(), info.workers());
  std::string types;
  for (const int t : info.job_types()) {
    if (!types.empty()) types += ", ";
    types += Choice(static_cast<v1::JobType>(t));
  }
  fmt::print("job types: {}\n", types);
  const auto& l = info.limits();
  fmt::print(
      "limits: upload {} (chunks {}, {} at once, idle {:.0f} s), watch "
      "streams {} ({} per client), {} attempts per job, responses {}\n",
      HumanBytes(static_cast<double>(l.max_upload_bytes())),
      HumanBytes(static_cast<double>(l.max_chunk_bytes())),
      l.max_concurrent_uploads(), l.upload_idle_timeout_s(),
      l.max_watch_streams(), l.max_watch_streams_per_peer(), l.max_attempts(),
      HumanBytes(static_cast<double>(l.max_response_bytes())));
}

int ServerInfo(Context& ctx) {
  auto stub = v1::ServerService::NewStub(ctx.channel());
  return RunUnary(ctx, *stub, &v1::ServerService::Stub::GetServerInfo,
                  v1::GetServerInfoRequest(), PrintServerInfo);
}

}  // namespace

void AddServerCommands(CLI::App& app, Context& ctx, Command* command) {
  auto* server = app.add_subcommand("server", "ask vantaged about itself");
  server->require_subcommand(1);
  auto* info = server->add_subcommand(
      "info", "version, build, job types, workers and limits of the server");
  info->callback(
      [&ctx, command] { *command = [&ctx] { return ServerInfo(ctx); }; });
}

}  // namespace vantage::cli
