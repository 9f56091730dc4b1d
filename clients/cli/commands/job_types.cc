#include "clients/cli/commands/job_types.h"

#include <fmt/format.h>

#include <algorithm>
#include <string>

#include "clients/cli/call.h"
#include "clients/cli/output.h"
#include "clients/cli/params.h"
#include "vantage/v1/job.grpc.pb.h"

namespace vantage::cli {

namespace v1 = ::vantage::v1;

namespace {

void PrintJobType(const v1::JobTypeDescription& t) {
  fmt::print("{} - {}\n", t.name(), t.title());
  if (!t.description().empty()) fmt::print("  {}\n", t.description());
  fmt::print("  scenes (--scene, one per role):\n");
  for (const auto& r : t.scene_roles()) {
    std::string formats;
    for (const auto& f : r.formats())
      formats += (formats.empty() ? "" : ", ") + f;
    fmt::print("    {:<12} {} ({})  {}\n", r.name(), Choice(r.kind()), formats,
               r.description());
  }
  fmt::print("  params ({}; --set NAME=VALUE):\n", t.params_message());
  size_t w_name = 4, w_type = 4, w_unit = 4, w_default = 7, w_range = 5;
  auto range_of = [](const v1::ParamDescription& p) {
    if (!p.range().empty() || p.choices().empty()) return p.range();
    std::string choices;
    for (const auto& c : p.choices())
      choices += (choices.empty() ? "" : "|") + c;
    return choices;
  };
  for (const auto& p : t.params()) {
    w_name = std::max(w_name, p.name().size());
    w_type = std::max(w_type, p.type().size());
    w_unit = std::max(w_unit, p.unit().size());
    w_default = std::max(w_default, p.default_value().size());
    w_range = std::max(w_range, range_of(p).size());
  }
  fmt::print("    {:<{}}  {:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", "NAME", w_name,
             "TYPE", w_type, "UNIT", w_unit, "DEFAULT", w_default, "RANGE",
             w_range, "MEANING");
  for (const auto& p : t.params()) {
    fmt::print("    {:<{}}  {:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", p.name(),
               w_name, p.type(), w_type, p.unit(), w_unit, p.default_value(),
               w_default, range_of(p), w_range, p.description());
  }
}

}  // namespace

int JobTypes(Context& ctx, const std::string& only) {
  auto stub = v1::JobService::NewStub(ctx.channel());
  v1::DescribeJobTypesResponse resp;
  const auto st = CallUnary(ctx, *stub, &v1::JobService::Stub::DescribeJobTypes,
                            v1::DescribeJobTypesRequest(), &resp);
  if (!st.ok()) return ctx.Fail(st);
  if (!only.empty()) {
    auto* types = resp.mutable_job_types();
    types->erase(
        std::remove_if(types->begin(), types->end(),
                       [&](const auto& t) { return t.name() != only; }),
        types->end());
    if (types->empty()) {
      return ctx.Usage(fmt::format("the server has no job type '{}'", only));
    }
  }
  if (ctx.json()) {
    PrintJson(resp);
    return kExitOk;
  }
  for (int i = 0; i < resp.job_types_size(); ++i) {
    if (i > 0) fmt::print("\n");
    PrintJobType(resp.job_types(i));
  }
  return kExitOk;
}

}  // namespace vantage::cli
