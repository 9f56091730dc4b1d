#include "clients/cli/commands/mission.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cli/call.h"
#include "clients/cli/download.h"
#include "clients/cli/files.h"
#include "clients/cli/output.h"
#include "clients/cli/params.h"
#include "clients/cli/progress.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/mission.grpc.pb.h"

namespace vantage::cli {
namespace {

namespace v1 = ::vantage::v1;
using Json = nlohmann::json;

void PrintMission(const v1::Mission& m) {
  fmt::print("mission of job {} uav {}/{}: {} waypoints, {:.1f} m{}, CRS {}\n",
             m.job_id(), m.uav_index(), m.uav_count(), m.waypoints_size(),
             m.length_m(), m.closed() ? " (closed)" : "", m.crs());
  fmt::print(
      "{:>5} {:<8} {:>6} {:>14} {:>14} {:>9} {:>12} {:>12} {:>8} {:>7}\n", "#",
      "role", "src", "x", "y", "z", "lat", "lon", "heading", "pitch");
  for (const auto& w : m.waypoints()) {
    fmt::print(
        "{:>5} {:<8} {:>6} {:>14.3f} {:>14.3f} {:>9.3f} {:>12.7f} {:>12.7f} "
        "{:>8.1f} {:>7.1f}\n",
        w.index(), Choice(w.role()), w.source_index(), w.position().x(),
        w.position().y(), w.position().z(), w.latitude_deg(), w.longitude_deg(),
        w.heading_deg(), w.gimbal_pitch_deg());
  }
}

int MissionGet(Context& ctx, const std::string& job, int uav) {
  auto stub = v1::MissionService::NewStub(ctx.channel());
  v1::GetMissionRequest req;
  req.set_job_id(job);
  req.set_uav_index(uav);
  return RunUnary(ctx, *stub, &v1::MissionService::Stub::GetMission, req,
                  PrintMission);
}

struct ExportOptions {
  std::string job;
  std::string uav = "0";
  std::string format = "json";
  std::string output;
  std::string out_dir = ".";
};

// Streams one mission file to `output` ("-": stdout) or, without it, to the
// server's file name (sanitised) in `out_dir`. Appends {uav_index, path,
// bytes} to `written`.
int ExportOne(Context& ctx, v1::MissionService::Stub& stub,
              const ExportOptions& o, int uav, v1::MissionFormat format,
              Json* written) {
  const bool to_stdout = o.output == "-";
  const bool bar = StderrIsTerminal() && !ctx.json();
  auto sink = DownloadSink::ToStdout();
  if (!to_stdout) {
    const std::filesystem::path dir =
        o.output.empty() ? std::filesystem::path(o.out_dir)
                         : std::filesystem::path(o.output).parent_path();
    auto file = DownloadSink::ToDirectory(dir.empty() ? "." : dir);
    if (!file.ok()) return ctx.FailLocal(file.status());
    sink = *std::move(file);
  }
  TransferProgress progress(fmt::format("export uav {}", uav), 0, bar);
  std::string suggested;
  v1::ExportMissionRequest req;
  req.set_job_id(o.job);
  req.set_uav_index(uav);
  req.set_format(format);
  const int rc = ReadStream<v1::ExportMissionChunk>(
      ctx,
      [&](grpc::ClientContext* call) { return stub.ExportMission(call, req); },
      [&](const v1::ExportMissionChunk& c) {
        if (suggested.empty()) suggested = c.filename();
        auto st = sink.Write(c.data());
        progress.Update(sink.bytes());
        return st;
      });
  progress.Done();
  if (rc != kExitOk) return rc;
  std::filesystem::path path = o.output;
  if (o.output.empty()) {
    const std::string fallback =
        fmt::format("{}-uav{}.{}", o.job, uav, Choice(format));
    const std::string name = SafeFileName(suggested, fallback);
    if (name == fallback && !suggested.empty() && suggested != fallback) {
      ctx.Note(
          fmt::format("the server's file name '{}' is unusable; writing "
                      "{}",
                      suggested, fallback));
    }
    path = std::filesystem::path(o.out_dir) / name;
  }
  if (auto st = sink.Commit(path); !st.ok()) return ctx.FailLocal(st);
  if (to_stdout) return kExitOk;
  written->push_back(
      {{"uav_index", uav}, {"path", path.string()}, {"bytes", sink.bytes()}});
  if (!ctx.json()) {
    fmt::print("wrote {} ({})\n", path.string(),
               HumanBytes(static_cast<double>(sink.bytes())));
  }
  return kExitOk;
}

int MissionExport(Context& ctx, const ExportOptions& o) {
  const auto format = ParseChoice<v1::MissionFormat>(o.format);
  if (!format) {
    return ctx.Usage(fmt::format("--format must be one of {}, got '{}'",
                                 Choices<v1::MissionFormat>(), o.format));
  }
  std::vector<int> uavs;
  if (o.uav == "all") {
    auto jobs = v1::JobService::NewStub(ctx.channel());
    v1::GetJobRequest req;
    req.set_job_id(o.job);
    v1::Job job;
    const auto st =
        CallUnary(ctx, *jobs, &v1::JobService::Stub::GetJob, req, &job);
    if (!st.ok()) return ctx.Fail(st);
    if (job.result().mission_count() == 0) {
      return ctx.FailLocal(absl::FailedPreconditionError(fmt::format(
          "job {} has no missions (it is {})", o.job, Choice(job.state()))));
    }
    for (int i = 0; i < job.result().mission_count(); ++i) uavs.push_back(i);
  } else {
    int uav = -1;
    const char* end = o.uav.data() + o.uav.size();
    const auto [p, ec] = std::from_chars(o.uav.data(), end, uav);
    if (ec != std::errc() || p != end || uav < 0) {
      return ctx.Usage("--uav takes a UAV index (0, 1, ...) or 'all', got '" +
                       o.uav + "'");
    }
    uavs.push_back(uav);
  }
  if (uavs.size() > 1 && !o.output.empty()) {
    return ctx.Usage(
        "--output names one file; --uav all writes one file per UAV into "
        "--out-dir");
  }
  auto stub = v1::MissionService::NewStub(ctx.channel());
  Json written = Json::array();
  for (const int uav : uavs) {
    if (const int rc = ExportOne(ctx, *stub, o, uav, *format, &written);
        rc != kExitOk) {
      return rc;
    }
  }
  if (ctx.json() && o.output != "-") PrintJson(written);
  return kExitOk;
}

}  // namespace

void AddMissionCommands(CLI::App& app, Context& ctx, Command* command) {
  auto* mission =
      app.add_subcommand("mission", "read the missions of a succeeded job");
  mission->require_subcommand(1);

  auto job = std::make_shared<std::string>();
  auto uav = std::make_shared<int>(0);
  auto* get = mission->add_subcommand(
      "get", "print a mission's waypoints in flying order");
  get->add_option("JOB", *job, "id of a succeeded job (job-...)")->required();
  get->add_option("--uav", *uav, "UAV index")->capture_default_str();
  get->callback([&ctx, command, job, uav] {
    *command = [&ctx, job, uav] { return MissionGet(ctx, *job, *uav); };
  });

  auto eo = std::make_shared<ExportOptions>();
  auto* exp = mission->add_subcommand(
      "export",
      "write mission files, streamed as they arrive (a file appears only "
      "when complete)");
  exp->add_option("JOB", eo->job, "id of a succeeded job (job-...)")
      ->required();
  exp->add_option("--uav", eo->uav, "UAV index, or 'all' for one file per UAV")
      ->capture_default_str();
  exp->add_option("--format", eo->format,
                  "file format: " + Choices<v1::MissionFormat>())
      ->capture_default_str();
  exp->add_option("-o,--output", eo->output,
                  "file to write, '-' for stdout (default: the server's "
                  "file name in --out-dir)");
  exp->add_option("--out-dir", eo->out_dir,
                  "directory for server-named files (created if missing)")
      ->capture_default_str();
  exp->callback([&ctx, command, eo] {
    *command = [&ctx, eo] { return MissionExport(ctx, *eo); };
  });
}

}  // namespace vantage::cli
