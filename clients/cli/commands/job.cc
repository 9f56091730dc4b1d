#include "clients/cli/commands/job.h"

#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/cli/call.h"
#include "clients/cli/commands/job_types.h"
#include "clients/cli/download.h"
#include "clients/cli/output.h"
#include "clients/cli/paging.h"
#include "clients/cli/params.h"
#include "clients/cli/progress.h"
#include "vantage/v1/job.grpc.pb.h"

namespace vantage::cli {
namespace {

namespace v1 = ::vantage::v1;
using Json = nlohmann::json;

bool IsFinal(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED ||
         s == v1::JOB_STATE_CANCELLED;
}

int ExitCodeForJob(v1::JobState s) {
  switch (s) {
    case v1::JOB_STATE_SUCCEEDED:
      return kExitOk;
    case v1::JOB_STATE_CANCELLED:
      return kExitCancelled;
    default:
      return kExitError;
  }
}

std::string Labels(const google::protobuf::Map<std::string, std::string>& m) {
  // Map order is unspecified; sorted reads the same every time.
  std::map<std::string, std::string> sorted(m.begin(), m.end());
  std::string out;
  for (const auto& [k, v] : sorted) {
    if (!out.empty()) out += ",";
    out += k + "=" + v;
  }
  return out;
}

// The result summary every human view of a job shows.
std::string ResultSummary(const v1::JobResult& r) {
  if (r.has_repair()) {
    const auto& p = r.repair();
    return fmt::format(
        "{} ROIs ({} no-data, {} outlier), {} clusters, {} viewpoints, "
        "flight {:.1f} m",
        p.roi_count(), p.no_data_roi_count(), p.outlier_roi_count(),
        p.cluster_count(), p.viewpoint_count(), p.flight_length_m());
  }
  if (r.has_reconstruct()) {
    const auto& p = r.reconstruct();
    return fmt::format(
        "{} views, {:.1f}% of {} target samples covered, flight {:.1f} m",
        p.view_count(), 100 * p.ours().coverage(), p.target_samples(),
        p.ours().path_length_m());
  }
  if (r.has_route()) {
    const auto& p = r.route();
    const int drones = std::max(1, p.fleet().uav_count());
    return fmt::format(
        "route {:.1f} m over {} waypoints, {} drone{}, {:.0f} s "
        "makespan ({})",
        p.length_m(), p.waypoint_count(), drones, drones == 1 ? "" : "s",
        p.fleet().makespan_s(), Choice(p.outcome()));
  }
  return "";
}

void PrintJobLine(const v1::Job& j) {
  std::string extra;
  if (j.state() == v1::JOB_STATE_RUNNING && j.has_progress()) {
    extra = fmt::format("  {:.0f}% ({} {:.0f}%)", 100 * j.progress().overall(),
                        j.progress().stage(), 100 * j.progress().fraction());
  }
  if (!j.labels().empty()) extra += "  " + Labels(j.labels());
  if (!j.error().empty()) extra += "  " + j.error();
  const std::string summary = ResultSummary(j.result());
  if (!summary.empty()) extra += "  " + summary;
  fmt::print("{}  {:<6} {:<9} attempt {}/{}{}\n", j.id(), Choice(j.type()),
             Choice(j.state()), j.attempt(), j.max_attempts(), extra);
}

std::string Time(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  return google::protobuf::util::TimeUtil::ToString(t);
}

// One line per drone: length, time, sorties, and the nearest other drone.
void PrintFleet(const v1::FleetSummary& f) {
  if (f.drones().empty()) return;
  fmt::print("  fleet:     {} drone(s) in {}, {:.1f} m, makespan {:.0f} s",
             f.uav_count(), f.planning_crs(), f.total_length_m(),
             f.makespan_s());
  if (f.has_min_separation_m()) {
    fmt::print(", min separation {:.1f} m ({:.1f} m before deconfliction)",
               f.min_separation_m(), f.min_separation_before_m());
  }
  fmt::print("\n");
  for (const auto& d : f.drones()) {
    std::string nearest;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : d.separation()) {
      if (s.min_distance_m() < best) {
        best = s.min_distance_m();
        nearest = fmt::format(", nearest uav{} {:.1f} m at {:.0f} s",
                              s.other_uav(), s.min_distance_m(), s.at_time_s());
      }
    }
    fmt::print(
        "    uav{}  {} waypoints  {:.1f} m  {:.0f} s  {} sortie(s){}{}\n",
        d.uav_index(), d.waypoint_count(), d.length_m(), d.flight_time_s(),
        d.sortie_count(),
        d.has_range_m() ? fmt::format("  range {:.0f} m", d.range_m())
                        : std::string(),
        nearest);
  }
  for (const auto& n : f.notes()) fmt::print("    note: {}\n", n);
}

void PrintJobDetail(const v1::Job& j) {
  fmt::print("{}  {}  {}  attempt {}/{}\n", j.id(), Choice(j.type()),
             Choice(j.state()), j.attempt(), j.max_attempts());
  std::string scenes;
  for (const auto& s : j.scene_ids())
    scenes += (scenes.empty() ? "" : ", ") + s;
  fmt::print("  scenes:    {}\n", scenes);
  if (!j.labels().empty()) fmt::print("  labels:    {}\n", Labels(j.labels()));
  fmt::print("  created:   {}\n  started:   {}\n  finished:  {}\n",
             Time(j.created_at()), Time(j.started_at()), Time(j.finished_at()));
  if (j.state() == v1::JOB_STATE_RUNNING && j.has_progress()) {
    fmt::print("  progress:  {:.0f}% of the job; {} {:.0f}% {}\n",
               100 * j.progress().overall(), j.progress().stage(),
               100 * j.progress().fraction(), j.progress().message());
  }
  if (!j.error().empty()) fmt::print("  error:     {}\n", j.error());
  if (j.result().has_repair()) {
    const auto& r = j.result().repair();
    fmt::print("  result:    {}\n", ResultSummary(j.result()));
    fmt::print(
        "  route:     {:.1f} m ({}), {} detoured legs, mean "
        "visibility {:.1f}%\n",
        r.flight_length_m(), Choice(r.solver()), r.detoured_legs(),
        100 * r.mean_visibility_rate());
    PrintFleet(r.fleet());
  } else if (j.result().has_reconstruct()) {
    const auto& r = j.result().reconstruct();
    fmt::print("  result:    {}\n", ResultSummary(j.result()));
    fmt::print(
        "  samples:   {} at {:.2f} m: {} targets, {} facing down, {} "
        "unreachable, {} complete in the prior flight\n",
        r.sample_count(), r.sample_spacing_m(), r.target_samples(),
        r.downward_samples(), r.unreachable_samples(), r.complete_samples());
    fmt::print(
        "  views:     {} of {} candidates kept; {} refined, {} for precision, "
        "{} redundant removed, {} supplemented; distance {:.1f} m\n",
        r.filters().kept(), r.candidate_count(), r.refined(),
        r.precision_added(), r.redundant_removed(), r.supplemented(),
        r.view_distance_m());
    fmt::print("  {:<22} {:>7} {:>9} {:>10} {:>12} {:>12}\n", "network",
               "images", "coverage", "path m", "median m95", "p95 m95");
    const auto row = [](const v1::NetworkScore& n) {
      fmt::print("  {:<22} {:>7} {:>8.1f}% {:>10.1f} {:>12.4f} {:>12.4f}\n",
                 n.name(), n.images(), 100 * n.coverage(), n.path_length_m(),
                 n.median_semi_major_m(), n.p95_semi_major_m());
    };
    row(r.ours());
    for (const auto& b : r.baselines()) row(b);
    for (const auto& n : r.notes()) fmt::print("  note:      {}\n", n);
    PrintFleet(r.fleet());
  } else if (j.result().has_route()) {
    const auto& r = j.result().route();
    fmt::print(
        "  result:    {} (construction {:.1f} s, {} rounds, {:.2f} s{})\n",
        ResultSummary(j.result()), r.initial_length_m(), r.iterations(),
        r.solve_time_s(), r.closed() ? ", closed" : "");
    PrintFleet(r.fleet());
  }
  if (j.result().mission_count() > 0) {
    fmt::print("  missions:  {}\n", j.result().mission_count());
  }
  if (!j.artifacts().empty()) {
    fmt::print("  artifacts:\n");
    for (const auto& a : j.artifacts()) {
      fmt::print("    {:<20} {:<24} {}\n", a.name(), a.media_type(),
                 HumanBytes(static_cast<double>(a.size_bytes())));
    }
  }
}

// --- watch ---

// The bar is the whole job (Progress.overall); the stage and its own
// percentage follow.
void DrawBar(const v1::Progress& p) {
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(p.overall() * kWidth + 0.5);
  std::string bar(static_cast<size_t>(std::clamp(filled, 0, kWidth)), '#');
  bar.resize(kWidth, '.');
  fmt::print("\r\033[K[{}] {:3.0f}% {:<10} {:3.0f}% {}", bar, 100 * p.overall(),
             p.stage(), 100 * p.fraction(), p.message().substr(0, 50));
  std::fflush(stdout);
}

std::string DescribeEvent(const v1::JobEvent& e) {
  switch (e.event_case()) {
    case v1::JobEvent::kState:
      return fmt::format(
          "state {} (attempt {}){}", Choice(e.state().state()),
          e.state().attempt(),
          e.state().message().empty() ? "" : ": " + e.state().message());
    case v1::JobEvent::kProgress:
      return fmt::format("progress {:.0f}% {} {:.0f}% {}",
                         100 * e.progress().overall(), e.progress().stage(),
                         100 * e.progress().fraction(), e.progress().message());
    case v1::JobEvent::kIntermediate: {
      // Intermediate documents can be large: --json has them whole.
      const std::string& j = e.intermediate().json();
      return fmt::format("intermediate {} {}", e.intermediate().name(),
                         j.size() <= 160
                             ? j
                             : fmt::format("{}... ({} bytes; --json for all)",
                                           j.substr(0, 120), j.size()));
    }
    case v1::JobEvent::kResult:
      return "result " + ResultSummary(e.result());
    default:
      return "event";
  }
}

int JobWatch(Context& ctx, const std::string& id, int64_t after_seq) {
  const bool tty = ::isatty(STDOUT_FILENO) == 1 && !ctx.json();
  auto stub = v1::JobService::NewStub(ctx.channel());
  auto last_contact = std::chrono::steady_clock::now();
  v1::JobState final_state = v1::JOB_STATE_UNSPECIFIED;
  bool bar_open = false;
  while (true) {
    grpc::Status st;
    {
      // No deadline: a job may run for hours, silent between stages.
      grpc::ClientContext call;
      v1::WatchJobRequest req;
      req.set_job_id(id);
      req.set_after_seq(after_seq);
      auto reader = stub->WatchJob(&call, req);
      v1::JobEvent e;
      while (reader->Read(&e)) {
        last_contact = std::chrono::steady_clock::now();
        after_seq = e.seq();
        if (e.has_state()) final_state = e.state().state();
        if (ctx.json()) {
          fmt::print("{}\n", ToJsonLine(e));
        } else if (tty && e.has_progress()) {
          DrawBar(e.progress());
          bar_open = true;
        } else {
          if (bar_open) fmt::print("\n");
          bar_open = false;
          fmt::print("[{}] {}\n", e.seq(), DescribeEvent(e));
        }
        std::fflush(stdout);
      }
      st = reader->Finish();
    }
    if (bar_open) fmt::print("\n");
    bar_open = false;
    if (st.ok()) {
      if (IsFinal(final_state)) break;
      // The stream ends after the job's final event, but that event was not
      // among those after --after-seq (the job had ended before), or the
      // server ended the stream early (shutdown): the job itself says how
      // it stands.
      v1::GetJobRequest req;
      req.set_job_id(id);
      v1::Job job;
      st = CallUnary(ctx, *stub, &v1::JobService::Stub::GetJob, req, &job);
      if (st.ok() && IsFinal(job.state())) {
        final_state = job.state();
        if (!ctx.json()) {
          fmt::print("job {} {}{}\n", id, Choice(job.state()),
                     job.error().empty() ? "" : ": " + job.error());
        }
        break;
      }
      if (st.ok()) {
        last_contact = std::chrono::steady_clock::now();
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        continue;
      }
    }
    if (st.error_code() != grpc::StatusCode::UNAVAILABLE &&
        st.error_code() != grpc::StatusCode::CANCELLED) {
      return ctx.Fail(st);
    }
    // The server went away (restart, rolling update): resume after the last
    // event once it is back, for up to --timeout.
    if (std::chrono::steady_clock::now() - last_contact > ctx.timeout()) {
      return ctx.Fail(st);
    }
    ctx.Note(fmt::format("connection lost ({}); resuming after event {}",
                         st.error_message(), after_seq));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  std::fflush(stdout);
  return ExitCodeForJob(final_state);
}

// --- submit, get, list, cancel, delete ---

struct SubmitOptions {
  std::string type;
  std::vector<std::string> scenes;
  std::string params_file;
  std::vector<std::string> sets;
  std::vector<std::string> labels;
  std::string idempotency_key;
  bool watch = false;
};

int JobSubmit(Context& ctx, const SubmitOptions& o) {
  const auto type = ParseChoice<v1::JobType>(o.type);
  if (!type) {
    return ctx.Usage(fmt::format("unknown job type '{}' (known: {})", o.type,
                                 Choices<v1::JobType>()));
  }
  v1::SubmitJobRequest req;
  req.set_type(*type);
  for (const auto& s : o.scenes) req.add_scene_ids(s);
  req.set_idempotency_key(o.idempotency_key);
  std::map<std::string, std::string> labels;
  if (auto st = ParseLabels(o.labels, &labels); !st.ok()) {
    return ctx.Usage(std::string(st.message()));
  }
  req.mutable_labels()->insert(labels.begin(), labels.end());
  // The params field of a job type has the type's name ("route"), as the
  // API promises; a type without one takes no params.
  const auto* field = req.GetDescriptor()->FindFieldByName(Choice(*type));
  if (field != nullptr &&
      field->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) {
    auto* params = req.GetReflection()->MutableMessage(&req, field);
    if (auto st = BuildParams(o.params_file, o.sets, params); !st.ok()) {
      if (st.code() == absl::StatusCode::kNotFound) return ctx.FailLocal(st);
      return ctx.Usage(std::string(st.message()));
    }
  } else if (!o.sets.empty() || !o.params_file.empty()) {
    return ctx.Usage(fmt::format("job type {} takes no params", o.type));
  }
  auto stub = v1::JobService::NewStub(ctx.channel());
  v1::SubmitJobResponse resp;
  const auto st =
      CallUnary(ctx, *stub, &v1::JobService::Stub::SubmitJob, req, &resp);
  if (!st.ok()) return ctx.Fail(st);
  if (ctx.json()) {
    PrintJson(resp);
  } else {
    fmt::print("{} {} job\n",
               resp.created() ? "submitted"
                              : "already submitted (same idempotency key):",
               Choice(resp.job().type()));
    fmt::print("{}\n", resp.job().id());
  }
  std::fflush(stdout);
  if (o.watch) return JobWatch(ctx, resp.job().id(), 0);
  return kExitOk;
}

int JobGet(Context& ctx, const std::string& id) {
  auto stub = v1::JobService::NewStub(ctx.channel());
  v1::GetJobRequest req;
  req.set_job_id(id);
  return RunUnary(ctx, *stub, &v1::JobService::Stub::GetJob, req,
                  PrintJobDetail);
}

struct ListOptions {
  std::vector<std::string> states;  // any of them
  std::vector<std::string> types;
  std::vector<std::string> labels;
  int page_size = 100;
};

int JobList(Context& ctx, const ListOptions& o) {
  v1::ListJobsRequest req;
  for (const std::string& s : o.states) {
    const auto state = ParseChoice<v1::JobState>(s);
    if (!state) {
      return ctx.Usage(fmt::format("unknown state '{}' (known: {})", s,
                                   Choices<v1::JobState>()));
    }
    req.add_states(*state);
  }
  for (const std::string& t : o.types) {
    const auto type = ParseChoice<v1::JobType>(t);
    if (!type) {
      return ctx.Usage(fmt::format("unknown job type '{}' (known: {})", t,
                                   Choices<v1::JobType>()));
    }
    req.add_types(*type);
  }
  std::map<std::string, std::string> labels;
  if (auto st = ParseLabels(o.labels, &labels); !st.ok()) {
    return ctx.Usage(std::string(st.message()));
  }
  req.mutable_labels()->insert(labels.begin(), labels.end());
  req.set_page_size(o.page_size);
  auto stub = v1::JobService::NewStub(ctx.channel());
  Json all = Json::array();
  const auto st = ForEachPage<v1::ListJobsResponse>(
      [&](const std::string& token, v1::ListJobsResponse* resp) {
        req.set_page_token(token);
        return CallUnary(ctx, *stub, &v1::JobService::Stub::ListJobs, req,
                         resp);
      },
      [&](const v1::ListJobsResponse& resp) {
        for (const auto& j : resp.jobs()) {
          if (ctx.json()) {
            all.push_back(ToJsonValue(j));
          } else {
            PrintJobLine(j);
          }
        }
      });
  if (!st.ok()) return ctx.Fail(st);
  if (ctx.json()) PrintJson(all);
  return kExitOk;
}

int JobCancel(Context& ctx, const std::string& id) {
  auto stub = v1::JobService::NewStub(ctx.channel());
  v1::CancelJobRequest req;
  req.set_job_id(id);
  return RunUnary(ctx, *stub, &v1::JobService::Stub::CancelJob, req,
                  PrintJobLine);
}

int JobDelete(Context& ctx, const std::string& id) {
  auto stub = v1::JobService::NewStub(ctx.channel());
  v1::DeleteJobRequest req;
  req.set_job_id(id);
  v1::DeleteJobResponse resp;
  const auto st =
      CallUnary(ctx, *stub, &v1::JobService::Stub::DeleteJob, req, &resp);
  if (!st.ok()) return ctx.Fail(st);
  if (ctx.json()) {
    PrintJson(Json{{"job_id", id}, {"deleted", true}});
  } else {
    fmt::print("deleted {}\n", id);
  }
  return kExitOk;
}

// --- artifact ---

int JobArtifact(Context& ctx, const std::string& id, const std::string& name,
                const std::string& output) {
  const bool to_stdout = output.empty() || output == "-";
  const bool bar = StderrIsTerminal() && !ctx.json();
  auto stub = v1::JobService::NewStub(ctx.channel());
  int64_t total = 0;
  if (bar) {
    // Only for the bar's percentage: without it the bar counts bytes.
    v1::GetJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    if (CallUnary(ctx, *stub, &v1::JobService::Stub::GetJob, req, &job).ok()) {
      for (const auto& a : job.artifacts()) {
        if (a.name() == name) total = a.size_bytes();
      }
    }
  }
  auto sink = DownloadSink::ToStdout();
  if (!to_stdout) {
    std::filesystem::path dir = std::filesystem::path(output).parent_path();
    auto file = DownloadSink::ToDirectory(dir.empty() ? "." : dir);
    if (!file.ok()) return ctx.FailLocal(file.status());
    sink = *std::move(file);
  }
  TransferProgress progress("download " + name, total, bar);
  v1::GetJobArtifactRequest req;
  req.set_job_id(id);
  req.set_name(name);
  const int rc = ReadStream<v1::ArtifactChunk>(
      ctx,
      [&](grpc::ClientContext* call) {
        return stub->GetJobArtifact(call, req);
      },
      [&](const v1::ArtifactChunk& c) {
        auto st = sink.Write(c.data());
        progress.Update(sink.bytes());
        return st;
      });
  progress.Done();
  if (rc != kExitOk) return rc;
  if (auto st = sink.Commit(output); !st.ok()) return ctx.FailLocal(st);
  if (to_stdout) return kExitOk;
  if (ctx.json()) {
    PrintJson(
        Json{{"artifact", name}, {"path", output}, {"bytes", sink.bytes()}});
  } else {
    fmt::print("wrote {} ({})\n", output,
               HumanBytes(static_cast<double>(sink.bytes())));
  }
  return kExitOk;
}

}  // namespace

void AddJobCommands(CLI::App& app, Context& ctx, Command* command) {
  auto* job = app.add_subcommand("job", "submit, follow and manage jobs");
  job->require_subcommand(1);
  const std::string types = Choices<v1::JobType>();

  auto so = std::make_shared<SubmitOptions>();
  auto* submit = job->add_subcommand(
      "submit",
      "submit a job; prints its id last (`job types` lists the "
      "scene roles and params of each type)");
  submit->add_option("--type", so->type, "job type: " + types)->required();
  submit
      ->add_option("--scene", so->scenes,
                   "scene id, one per scene role of the type (repeat)")
      ->required();
  submit->add_option("--params", so->params_file,
                     "JSON file of params, e.g. {\"gsd_m\": 0.02}");
  submit->add_option("--set", so->sets,
                     "param NAME=VALUE (repeat; overrides --params; dotted "
                     "names nest: takeoff.x=1; enums by name: solver=ga)");
  submit->add_option("--label", so->labels,
                     "label KEY=VALUE for your own bookkeeping (repeat)");
  submit->add_option("--idempotency-key", so->idempotency_key,
                     "the same key and request return the job created first");
  submit->add_flag("--watch", so->watch,
                   "follow the job until it ends; exit code as `job watch`");
  submit->callback([&ctx, command, so] {
    *command = [&ctx, so] { return JobSubmit(ctx, *so); };
  });

  auto id = std::make_shared<std::string>();
  auto* get = job->add_subcommand(
      "get", "show a job: state, result summary, artifacts");
  get->add_option("ID", *id, "job id (job-...)")->required();
  get->callback([&ctx, command, id] {
    *command = [&ctx, id] { return JobGet(ctx, *id); };
  });

  auto lo = std::make_shared<ListOptions>();
  auto* list = job->add_subcommand("list", "list jobs, newest first");
  // Comma lists or repeated: --state queued,running.
  list->add_option("--state", lo->states,
                   "only jobs in one of these states (comma list): " +
                       Choices<v1::JobState>())
      ->delimiter(',');
  list->add_option("--type", lo->types,
                   "only jobs of one of these types (comma list): " + types)
      ->delimiter(',');
  list->add_option("--label", lo->labels,
                   "only jobs with label KEY=VALUE (repeat: all must match)");
  list->add_option("--page-size", lo->page_size,
                   "jobs per request (all pages are read)")
      ->capture_default_str();
  list->callback([&ctx, command, lo] {
    *command = [&ctx, lo] { return JobList(ctx, *lo); };
  });

  auto after_seq = std::make_shared<int64_t>(0);
  auto* watch = job->add_subcommand(
      "watch",
      "follow a job's events until it ends (progress bar on a terminal, JSON "
      "Lines with --json); exit 0 succeeded, 1 failed, 2 cancelled");
  watch->add_option("ID", *id, "job id (job-...)")->required();
  watch->add_option("--after-seq", *after_seq,
                    "replay only events after this sequence number");
  watch->callback([&ctx, command, id, after_seq] {
    *command = [&ctx, id, after_seq] { return JobWatch(ctx, *id, *after_seq); };
  });

  auto* cancel =
      job->add_subcommand("cancel", "cancel a queued or running job");
  cancel->add_option("ID", *id, "job id (job-...)")->required();
  cancel->callback([&ctx, command, id] {
    *command = [&ctx, id] { return JobCancel(ctx, *id); };
  });

  auto* del = job->add_subcommand(
      "delete",
      "delete a job that is not running, with its events and artifacts");
  del->add_option("ID", *id, "job id (job-...)")->required();
  del->callback([&ctx, command, id] {
    *command = [&ctx, id] { return JobDelete(ctx, *id); };
  });

  auto artifact = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  auto* art = job->add_subcommand(
      "artifact",
      "download a file a job produced (`job get` lists them), streamed as it "
      "arrives");
  art->add_option("ID", *id, "job id (job-...)")->required();
  art->add_option("NAME", *artifact,
                  "artifact name, e.g. rois.geojson (WGS84), "
                  "rois.scene-crs.geojson, clusters.json, mission/0")
      ->required();
  art->add_option("-o,--output", *output,
                  "file to write (appears only when complete; default: "
                  "stdout)");
  art->callback([&ctx, command, id, artifact, output] {
    *command = [&ctx, id, artifact, output] {
      return JobArtifact(ctx, *id, *artifact, *output);
    };
  });

  auto only = std::make_shared<std::string>();
  auto* types_cmd = job->add_subcommand(
      "types",
      "the job types the server runs: scene roles and every param (name, "
      "type, unit, default, range, meaning)");
  types_cmd->add_option("TYPE", *only, "only this job type, e.g. repair");
  types_cmd->callback([&ctx, command, only] {
    *command = [&ctx, only] { return JobTypes(ctx, *only); };
  });
}

}  // namespace vantage::cli
