#include "clients/cli/commands/health.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "clients/cli/call.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace vantage::cli {
namespace {

using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

int Health(Context& ctx, const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(ctx.channel());
  HealthCheckRequest req;
  req.set_service(service);
  HealthCheckResponse resp;
  const auto st =
      CallUnary(ctx, *stub, &grpc::health::v1::Health::Stub::Check, req, &resp);
  if (!st.ok()) return ctx.Fail(st);
  const std::string name =
      HealthCheckResponse::ServingStatus_Name(resp.status());
  if (ctx.json()) {
    fmt::print("{{\"status\": \"{}\"}}\n", name);
  } else {
    fmt::print("{}\n", name);
  }
  return resp.status() == HealthCheckResponse::SERVING ? kExitOk : kExitError;
}

}  // namespace

void AddHealthCommands(CLI::App& app, Context& ctx, Command* command) {
  auto service = std::make_shared<std::string>();
  auto* health = app.add_subcommand(
      "health", "check that vantaged is serving (exit 0 if SERVING)");
  health->add_option("--service", *service,
                     "service name, e.g. vantage.v1.JobService (default: the "
                     "whole server)");
  health->callback([&ctx, command, service] {
    *command = [&ctx, service] { return Health(ctx, *service); };
  });
}

}  // namespace vantage::cli
