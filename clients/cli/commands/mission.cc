#include "clients/cli/commands/mission.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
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
  fmt::print(
      "mission of job {} uav {}/{}: {} waypoints, {:.1f} m{}, {} sortie{}, "
      "CRS {}\n",
      m.job_id(), m.uav_index(), m.uav_count(), m.waypoints_size(),
      m.length_m(), m.closed() ? " (closed)" : "", m.sortie_count(),
      m.sortie_count() == 1 ? "" : "s", m.crs());
  if (m.has_home()) {
    const auto& h = m.home();
    fmt::print("home ({}): {:.3f} {:.3f} {:.3f}", Choice(h.source()),
               h.position().x(), h.position().y(), h.position().z());
    if (h.has_geodetic())
      fmt::print(", lat {:.7f} lon {:.7f}", h.latitude_deg(),
                 h.longitude_deg());
    fmt::print("\n");
  }
  fmt::print("heights: relative to home; AMSL: {}\n",
             m.amsl_datum().empty() ? "unavailable" : m.amsl_datum());
  if (m.flight_time_s() > 0)
    fmt::print("flight time: {:.0f} s\n", m.flight_time_s());
  fmt::print(
      "{:>5} {:<8} {:>6} {:>3} {:>14} {:>14} {:>9} {:>9} {:>12} {:>12} "
      "{:>8} {:>8} {:>7}\n",
      "#", "role", "src", "s", "x", "y", "z", "rel", "lat", "lon", "true hdg",
      "grid hdg", "pitch");
  for (const auto& w : m.waypoints()) {
    fmt::print(
        "{:>5} {:<8} {:>6} {:>3} {:>14.3f} {:>14.3f} {:>9.3f} {:>9.3f} "
        "{:>12.7f} {:>12.7f} {:>8.1f} {:>8.1f} {:>7.1f}\n",
        w.index(), Choice(w.role()), w.source_index(), w.sortie(),
        w.position().x(), w.position().y(), w.position().z(),
        w.heights().relative_to_home_m(), w.latitude_deg(), w.longitude_deg(),
        w.true_heading_deg(), w.heading_deg(), w.gimbal_pitch_deg());
  }
}

// A choice list with the API's spelling of mission formats ("qgc-plan").
std::string Dashed(std::string s) {
  for (char& c : s)
    if (c == '_') c = '-';
  return s;
}

int MissionGet(Context& ctx, const std::string& job, int uav) {
  auto stub = v1::MissionService::NewStub(ctx.channel());
  v1::GetMissionRequest req;
  req.set_job_id(job);
  req.set_uav_index(uav);
  v1::Mission mission;
  const grpc::Status status = CallUnary(
      ctx, *stub, &v1::MissionService::Stub::GetMission, req, &mission);
  if (!status.ok()) return ctx.Fail(status);
  if (ctx.json()) {
    PrintJsonAllFields(mission);
  } else {
    PrintMission(mission);
  }
  return kExitOk;
}

struct ExportOptions {
  std::string job;
  std::string uav = "0";
  std::string format = "json";
  std::string output;
  std::string out_dir = ".";
  std::string firmware = "px4";
  std::string gimbal_command = "mount";
  std::string dji_height_mode = "relative";
};

// "dir/JOB.uav0.csv" -> "dir/JOB.uav0.part2.csv" for part 1 (0-based) of
// several: how a -o FILE names the parts of a Litchi export.
std::filesystem::path PartPath(const std::filesystem::path& p, int part) {
  std::filesystem::path out = p.parent_path();
  out /= fmt::format("{}.part{}{}", p.stem().string(), part + 1,
                     p.extension().string());
  return out;
}

// Streams one file (part `part`) of a mission export to `output` ("-":
// stdout) or, without it, to the server's file name (sanitised) in
// `out_dir`. Appends {uav_index, part, path, bytes} to `written`; sets
// `part_count` from the first chunk.
int ExportOne(Context& ctx, v1::MissionService::Stub& stub,
              const ExportOptions& o, int uav, int part,
              const v1::ExportMissionRequest& base, int* part_count,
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
  bool first = true;
  v1::ExportMissionRequest req = base;
  req.set_job_id(o.job);
  req.set_uav_index(uav);
  req.set_part(part);
  const int rc = ReadStream<v1::ExportMissionChunk>(
      ctx,
      [&](grpc::ClientContext* call) { return stub.ExportMission(call, req); },
      [&](const v1::ExportMissionChunk& c) {
        if (first) {
          suggested = c.filename();
          *part_count = std::max(1, c.part_count());
          first = false;
        }
        auto st = sink.Write(c.data());
        progress.Update(sink.bytes());
        return st;
      });
  progress.Done();
  if (rc != kExitOk) return rc;
  std::filesystem::path path = o.output;
  if (!o.output.empty() && !to_stdout && *part_count > 1) {
    path = PartPath(path, part);
  }
  if (o.output.empty()) {
    const std::string fallback =
        *part_count > 1 ? fmt::format("{}.uav{}.part{}.{}", o.job, uav,
                                      part + 1, Dashed(Choice(req.format())))
                        : fmt::format("{}.uav{}.{}", o.job, uav,
                                      Dashed(Choice(req.format())));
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
  written->push_back({{"uav_index", uav},
                      {"part", part},
                      {"path", path.string()},
                      {"bytes", sink.bytes()}});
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
                                 Dashed(Choices<v1::MissionFormat>()),
                                 o.format));
  }
  const auto firmware = ParseChoice<v1::MissionFirmware>(o.firmware);
  if (!firmware) {
    return ctx.Usage(fmt::format("--firmware must be one of {}, got '{}'",
                                 Choices<v1::MissionFirmware>(), o.firmware));
  }
  const auto gimbal = ParseChoice<v1::GimbalCommand>(o.gimbal_command);
  if (!gimbal) {
    return ctx.Usage(fmt::format("--gimbal-command must be one of {}, got '{}'",
                                 Choices<v1::GimbalCommand>(),
                                 o.gimbal_command));
  }
  const auto dji = ParseChoice<v1::DjiHeightMode>(o.dji_height_mode);
  if (!dji) {
    return ctx.Usage(
        fmt::format("--dji-height-mode must be one of {}, got '{}'",
                    Choices<v1::DjiHeightMode>(), o.dji_height_mode));
  }
  v1::ExportMissionRequest base;
  base.set_format(*format);
  base.set_firmware(*firmware);
  base.set_gimbal_command(*gimbal);
  base.set_dji_height_mode(*dji);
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
    int part_count = 1;
    for (int part = 0; part < part_count; ++part) {
      if (part > 0 && o.output == "-") {
        return ctx.FailLocal(absl::FailedPreconditionError(fmt::format(
            "the export has {} parts; write them to files (-o FILE or "
            "--out-dir)",
            part_count)));
      }
      if (const int rc =
              ExportOne(ctx, *stub, o, uav, part, base, &part_count, &written);
          rc != kExitOk) {
        return rc;
      }
    }
  }
  if (ctx.json() && o.output != "-") PrintJson(written);
  return kExitOk;
}

struct PreviewOptions {
  std::string job;
  std::string output;
  int width = 0;   // 0: the server's default (1600)
  int height = 0;  // 0: the server's default (1200)
};

// One unary call (the PNG is below the 4 MiB response limit); written like
// every download: to a temp file that takes its name only when complete,
// replacing a file of that name.
int MissionPreview(Context& ctx, const PreviewOptions& o) {
  auto stub = v1::MissionService::NewStub(ctx.channel());
  v1::GetMissionPreviewRequest req;
  req.set_job_id(o.job);
  req.set_width_px(o.width);
  req.set_height_px(o.height);
  v1::MissionPreview preview;
  const grpc::Status status = CallUnary(
      ctx, *stub, &v1::MissionService::Stub::GetMissionPreview, req, &preview);
  if (!status.ok()) return ctx.Fail(status);
  const std::string fallback = o.job + ".preview.png";
  std::filesystem::path path = o.output;
  if (o.output.empty()) path = SafeFileName(preview.filename(), fallback);
  if (o.output == "-") {
    auto out = DownloadSink::ToStdout();
    if (auto st = out.Write(preview.png()); !st.ok()) return ctx.FailLocal(st);
    if (auto st = out.Commit({}); !st.ok()) return ctx.FailLocal(st);
    return kExitOk;
  }
  const std::filesystem::path dir = path.parent_path();
  auto file = DownloadSink::ToDirectory(dir.empty() ? "." : dir);
  if (!file.ok()) return ctx.FailLocal(file.status());
  if (auto st = file->Write(preview.png()); !st.ok()) return ctx.FailLocal(st);
  if (auto st = file->Commit(path); !st.ok()) return ctx.FailLocal(st);
  if (ctx.json()) {
    PrintJson(Json{{"path", path.string()},
                   {"bytes", file->bytes()},
                   {"media_type", preview.media_type()},
                   {"width_px", preview.width_px()},
                   {"height_px", preview.height_px()}});
  } else {
    fmt::print("wrote {} ({} x {} px, {})\n", path.string(), preview.width_px(),
               preview.height_px(),
               HumanBytes(static_cast<double>(file->bytes())));
  }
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
                  "file format: " + Dashed(Choices<v1::MissionFormat>()))
      ->capture_default_str();
  exp->add_option("-o,--out,--output", eo->output,
                  "file to write, '-' for stdout (default: the server's "
                  "file name JOB.uavK[.partN].EXT in --out-dir); a "
                  "several-part export (litchi-csv over 99 waypoints) "
                  "writes FILE's name with .partN inserted");
  exp->add_option(
         "--firmware", eo->firmware,
         "qgc-plan / mavlink-wpl autopilot: " + Choices<v1::MissionFirmware>())
      ->capture_default_str();
  exp->add_option("--gimbal-command", eo->gimbal_command,
                  "qgc-plan / mavlink-wpl gimbal command: " +
                      Choices<v1::GimbalCommand>())
      ->capture_default_str();
  exp->add_option("--dji-height-mode", eo->dji_height_mode,
                  "dji-wpml heights: " + Choices<v1::DjiHeightMode>())
      ->capture_default_str();
  exp->add_option("--out-dir", eo->out_dir,
                  "directory for server-named files (created if missing)")
      ->capture_default_str();
  exp->callback([&ctx, command, eo] {
    *command = [&ctx, eo] { return MissionExport(ctx, *eo); };
  });

  auto po = std::make_shared<PreviewOptions>();
  auto* prev = mission->add_subcommand(
      "preview",
      "write a PNG plan of the job for a work order: footprints, ROIs, "
      "viewpoints, each drone's route, scale bar, north arrow, legend");
  prev->add_option("JOB", po->job, "id of a succeeded job (job-...)")
      ->required();
  prev->add_option("-o,--out,--output", po->output,
                   "file to write, '-' for stdout (default: JOB.preview.png; "
                   "an existing file is replaced, like every download)");
  prev->add_option("--width", po->width,
                   "image width in pixels, 32..4096 (default 1600)");
  prev->add_option("--height", po->height,
                   "image height in pixels, 32..4096 (default 1200)");
  prev->callback([&ctx, command, po] {
    *command = [&ctx, po] { return MissionPreview(ctx, *po); };
  });
}

}  // namespace vantage::cli
