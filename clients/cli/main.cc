// vantage: the command-line client of vantaged. Thin: it only talks gRPC.

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "grpc/health/v1/health.grpc.pb.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/mission.grpc.pb.h"
#include "vantage/v1/scene.grpc.pb.h"

namespace v1 = vantage::v1;
using Json = nlohmann::json;

namespace {

constexpr size_t kUploadChunk = 256 * 1024;

struct Globals {
  std::string server;
  bool json = false;
  double timeout_s = 60;
};

// Exit codes: 0 ok; 1 error or job FAILED; 2 job CANCELLED; 3 server
// unreachable.
int Fail(const grpc::Status& s) {
  fmt::print(stderr, "error: {}: {}\n", static_cast<int>(s.error_code()), s.error_message());
  return s.error_code() == grpc::StatusCode::UNAVAILABLE ? 3 : 1;
}
int Fail(const std::string& msg) {
  fmt::print(stderr, "error: {}\n", msg);
  return 1;
}

std::string ToJson(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

std::shared_ptr<grpc::Channel> Connect(const Globals& g) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  return grpc::CreateCustomChannel(g.server, grpc::InsecureChannelCredentials(), args);
}

void SetDeadline(grpc::ClientContext* ctx, const Globals& g) {
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<int64_t>(g.timeout_s * 1000)));
}

std::string KindName(v1::SceneKind k) {
  switch (k) {
    case v1::CITY_MODEL: return "city-model";
    case v1::POINT_CLOUD: return "point-cloud";
    case v1::MESH: return "mesh";
    case v1::WAYPOINTS: return "waypoints";
    default: return "unknown";
  }
}

void PrintScene(const v1::Scene& s) {
  fmt::print("{}  {:<12} {:<8} {:<11} {:>10} B  {}\n", s.id(), KindName(s.kind()), s.format(),
             s.crs(), s.size_bytes(), s.name());
}

void PrintJob(const v1::Job& j) {
  std::string extra;
  if (j.has_progress() && j.state() == v1::RUNNING) {
    extra = fmt::format("  {} {:.0f}%", j.progress().stage(), 100 * j.progress().fraction());
  }
  if (!j.error().empty()) extra += "  " + j.error();
  if (j.result().has_route()) {
    extra += fmt::format("  route {:.1f} m over {} waypoints", j.result().route().length_m(),
                         j.result().route().waypoint_count());
  }
  if (j.result().has_repair()) {
    const auto& r = j.result().repair();
    extra += fmt::format("  {} ROIs, {} clusters, {} viewpoints, flight {:.1f} m", r.rois_size(), r.clusters_size(),
                         r.viewpoint_count(), r.flight_length_m());
  }
  fmt::print("{}  {:<6} {:<9} attempt {}/{}{}\n", j.id(), v1::JobType_Name(j.type()),
             v1::JobState_Name(j.state()), j.attempt(), j.max_attempts(), extra);
}

// --- scene ---

int SceneUpload(const Globals& g, const std::string& kind_name, const std::string& crs,
                std::string name, const std::string& format, const std::string& file) {
  v1::SceneKind kind;
  if (kind_name == "city-model") kind = v1::CITY_MODEL;
  else if (kind_name == "point-cloud") kind = v1::POINT_CLOUD;
  else if (kind_name == "mesh") kind = v1::MESH;
  else if (kind_name == "waypoints") kind = v1::WAYPOINTS;
  else return Fail("--kind must be city-model, point-cloud, mesh or waypoints");
  std::ifstream in(file, std::ios::binary);
  if (!in) return Fail("cannot open " + file);
  if (name.empty()) name = std::filesystem::path(file).filename().string();

  auto stub = v1::SceneService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  v1::Scene scene;
  auto writer = stub->UploadScene(&ctx, &scene);
  v1::UploadSceneRequest req;
  auto* md = req.mutable_metadata();
  md->set_name(name);
  md->set_kind(kind);
  md->set_format(format);
  md->set_crs(crs);
  md->set_file_name(std::filesystem::path(file).filename().string());
  bool ok = writer->Write(req);
  std::string buf(kUploadChunk, '\0');
  int64_t offset = 0;
  while (ok && (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0)) {
    v1::UploadSceneRequest c;
    c.mutable_chunk()->set_offset(offset);
    c.mutable_chunk()->set_data(buf.data(), static_cast<size_t>(in.gcount()));
    offset += in.gcount();
    ok = writer->Write(c);
  }
  writer->WritesDone();
  const grpc::Status st = writer->Finish();
  if (!st.ok()) return Fail(st);
  if (g.json) {
    fmt::print("{}\n", ToJson(scene));
    return 0;
  }
  const auto& b = scene.stats().bbox();
  fmt::print("uploaded {} '{}': {} {}, {} bytes, {} elements, bbox [{:.2f} {:.2f} {:.2f}] - "
             "[{:.2f} {:.2f} {:.2f}] {}\n",
             KindName(scene.kind()), scene.name(), scene.format(), scene.crs(), scene.size_bytes(),
             scene.stats().element_count(), b.min().x(), b.min().y(), b.min().z(), b.max().x(),
             b.max().y(), b.max().z(), scene.crs());
  fmt::print("{}\n", scene.id());
  return 0;
}

int SceneGet(const Globals& g, const std::string& id) {
  auto stub = v1::SceneService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::GetSceneRequest req;
  req.set_scene_id(id);
  v1::Scene s;
  const auto st = stub->GetScene(&ctx, req, &s);
  if (!st.ok()) return Fail(st);
  if (g.json) fmt::print("{}\n", ToJson(s)); else PrintScene(s);
  return 0;
}

int SceneList(const Globals& g, int page_size) {
  auto stub = v1::SceneService::NewStub(Connect(g));
  v1::ListScenesRequest req;
  req.set_page_size(page_size);
  Json all = Json::array();
  while (true) {
    grpc::ClientContext ctx;
    SetDeadline(&ctx, g);
    v1::ListScenesResponse resp;
    const auto st = stub->ListScenes(&ctx, req, &resp);
    if (!st.ok()) return Fail(st);
    for (const auto& s : resp.scenes()) {
      if (g.json) all.push_back(Json::parse(ToJson(s))); else PrintScene(s);
    }
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  if (g.json) fmt::print("{}\n", all.dump(2));
  return 0;
}

int SceneDelete(const Globals& g, const std::string& id) {
  auto stub = v1::SceneService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::DeleteSceneRequest req;
  req.set_scene_id(id);
  v1::DeleteSceneResponse resp;
  const auto st = stub->DeleteScene(&ctx, req, &resp);
  if (!st.ok()) return Fail(st);
  fmt::print("deleted {}\n", id);
  return 0;
}

// --- job ---

// "a.b=3" -> {"a": {"b": 3}}; values that parse as JSON keep their type.
bool ApplySet(Json& params, const std::string& kv, std::string* err) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) {
    *err = "--set takes key=value, got '" + kv + "'";
    return false;
  }
  const std::string key = kv.substr(0, eq);
  const std::string raw = kv.substr(eq + 1);
  Json value = Json::parse(raw, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = raw;
  Json* node = &params;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (dot == std::string::npos) {
      (*node)[part] = value;
      return true;
    }
    if (!(*node)[part].is_object()) (*node)[part] = Json::object();
    node = &(*node)[part];
    start = dot + 1;
  }
}

int JobWatch(const Globals& g, const std::string& id, int64_t after_seq);

int JobSubmit(const Globals& g, const std::string& type, const std::vector<std::string>& scenes,
              const std::string& params_file, const std::vector<std::string>& sets,
              const std::string& key, bool watch) {
  v1::SubmitJobRequest req;
  v1::JobType t;
  std::string upper = type;
  for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!v1::JobType_Parse(upper, &t) || t == v1::JOB_TYPE_UNSPECIFIED) {
    return Fail("unknown job type '" + type + "' (known: route, repair)");
  }
  req.set_type(t);
  for (const auto& s : scenes) req.add_scene_ids(s);
  req.set_idempotency_key(key);
  Json params = Json::object();
  if (!params_file.empty()) {
    std::ifstream in(params_file);
    if (!in) return Fail("cannot open " + params_file);
    params = Json::parse(in, nullptr, false);
    if (params.is_discarded() || !params.is_object()) {
      return Fail(params_file + " is not a JSON object");
    }
  }
  for (const auto& kv : sets) {
    std::string err;
    if (!ApplySet(params, kv, &err)) return Fail(err);
  }
  google::protobuf::Message* typed = nullptr;
  if (t == v1::ROUTE) typed = req.mutable_route();
  if (t == v1::REPAIR) typed = req.mutable_repair();
  if (typed != nullptr) {
    const auto st = google::protobuf::util::JsonStringToMessage(params.dump(), typed);
    if (!st.ok()) return Fail("bad params for " + type + ": " + std::string(st.message()));
  }
  auto stub = v1::JobService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::SubmitJobResponse resp;
  const auto st = stub->SubmitJob(&ctx, req, &resp);
  if (!st.ok()) return Fail(st);
  if (g.json) {
    fmt::print("{}\n", ToJson(resp));
  } else {
    fmt::print("{} job {}\n", resp.created() ? "submitted" : "already submitted (idempotency key):",
               v1::JobType_Name(resp.job().type()));
    fmt::print("{}\n", resp.job().id());
  }
  std::fflush(stdout);
  if (watch) return JobWatch(g, resp.job().id(), 0);
  return 0;
}

int JobGet(const Globals& g, const std::string& id) {
  auto stub = v1::JobService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::GetJobRequest req;
  req.set_job_id(id);
  v1::Job j;
  const auto st = stub->GetJob(&ctx, req, &j);
  if (!st.ok()) return Fail(st);
  if (g.json) fmt::print("{}\n", ToJson(j)); else PrintJob(j);
  return 0;
}

int JobList(const Globals& g, const std::string& state, int page_size) {
  v1::ListJobsRequest req;
  if (!state.empty()) {
    std::string upper = state;
    for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    v1::JobState s;
    if (!v1::JobState_Parse(upper, &s)) return Fail("unknown state '" + state + "'");
    req.set_state(s);
  }
  req.set_page_size(page_size);
  auto stub = v1::JobService::NewStub(Connect(g));
  Json all = Json::array();
  while (true) {
    grpc::ClientContext ctx;
    SetDeadline(&ctx, g);
    v1::ListJobsResponse resp;
    const auto st = stub->ListJobs(&ctx, req, &resp);
    if (!st.ok()) return Fail(st);
    for (const auto& j : resp.jobs()) {
      if (g.json) all.push_back(Json::parse(ToJson(j))); else PrintJob(j);
    }
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  if (g.json) fmt::print("{}\n", all.dump(2));
  return 0;
}

int JobCancel(const Globals& g, const std::string& id) {
  auto stub = v1::JobService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::Job j;
  const auto st = stub->CancelJob(&ctx, req, &j);
  if (!st.ok()) return Fail(st);
  if (g.json) fmt::print("{}\n", ToJson(j)); else PrintJob(j);
  return 0;
}

void DrawBar(const v1::Progress& p) {
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(p.fraction() * kWidth + 0.5);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::string msg = p.message().substr(0, 50);
  fmt::print("\r\033[K[{}] {:3.0f}% {:<10} {}", bar, 100 * p.fraction(), p.stage(), msg);
  std::fflush(stdout);
}

std::string DescribeEvent(const v1::JobEvent& e) {
  switch (e.event_case()) {
    case v1::JobEvent::kState:
      return fmt::format("state {} (attempt {}){}", v1::JobState_Name(e.state().state()),
                         e.state().attempt(),
                         e.state().message().empty() ? "" : ": " + e.state().message());
    case v1::JobEvent::kProgress:
      return fmt::format("progress {} {:.0f}% {}", e.progress().stage(),
                         100 * e.progress().fraction(), e.progress().message());
    case v1::JobEvent::kIntermediate: {
      // Intermediate documents can be large (ROI GeoJSON): --json has them
      // whole.
      const std::string& j = e.intermediate().json();
      return fmt::format("intermediate {} {}", e.intermediate().name(),
                         j.size() <= 160 ? j : fmt::format("{}... ({} bytes; --json for all)", j.substr(0, 120), j.size()));
    }
    case v1::JobEvent::kResult: {
      if (e.result().has_repair()) {
        const auto& r = e.result().repair();
        std::string rows;
        for (const auto& c : r.clusters()) {
          rows += fmt::format("\n    cluster {}: {} ROIs, H {:.1f} m, overlap {:.0f}%, {} viewpoints, visibility {:.1f}%",
                              c.cluster(), c.rois_size(), c.relative_height_m(), 100 * c.overlap(),
                              c.viewpoint_count(), 100 * c.visibility_rate());
        }
        return fmt::format("result repair: {} ROIs, {} clusters, {} viewpoints; route {:.1f} m ({}; local search "
                           "{:.1f} m, GA {:.1f} m), flight {:.1f} m with {} detoured legs{}",
                           r.rois_size(), r.clusters_size(), r.viewpoint_count(), r.route_length_m(), r.solver(),
                           r.local_search_length_m(), r.ga_length_m(), r.flight_length_m(), r.detoured_legs(), rows);
      }
      if (e.result().has_route()) {
        const auto& r = e.result().route();
        return fmt::format("result route {:.2f} m over {} waypoints (construction {:.2f} m, {} "
                           "rounds, {:.2f} s)",
                           r.length_m(), r.waypoint_count(), r.initial_length_m(), r.iterations(),
                           r.solve_time_s());
      }
      return "result";
    }
    default:
      return "event";
  }
}

int JobWatch(const Globals& g, const std::string& id, int64_t after_seq) {
  const bool tty = ::isatty(STDOUT_FILENO) && !g.json;
  auto stub = v1::JobService::NewStub(Connect(g));
  auto last_contact = std::chrono::steady_clock::now();
  v1::JobState final_state = v1::JOB_STATE_UNSPECIFIED;
  bool bar_open = false;
  while (true) {
    grpc::ClientContext ctx;
    v1::WatchJobRequest req;
    req.set_job_id(id);
    req.set_after_seq(after_seq);
    auto reader = stub->WatchJob(&ctx, req);
    v1::JobEvent e;
    while (reader->Read(&e)) {
      last_contact = std::chrono::steady_clock::now();
      after_seq = e.seq();
      if (e.has_state()) final_state = e.state().state();
      if (g.json) {
        google::protobuf::util::JsonPrintOptions o;
        o.preserve_proto_field_names = true;
        std::string line;
        (void)google::protobuf::util::MessageToJsonString(e, &line, o);
        fmt::print("{}\n", line);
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
    const grpc::Status st = reader->Finish();
    if (bar_open) fmt::print("\n");
    bar_open = false;
    if (st.ok()) break;
    if (st.error_code() != grpc::StatusCode::UNAVAILABLE &&
        st.error_code() != grpc::StatusCode::CANCELLED) {
      return Fail(st);
    }
    // The server went away (restart, rolling update): resume from the last
    // event once it is back, for up to the timeout.
    if (std::chrono::steady_clock::now() - last_contact >
        std::chrono::milliseconds(static_cast<int64_t>(g.timeout_s * 1000))) {
      return Fail(st);
    }
    if (!g.json) fmt::print(stderr, "connection lost ({}); resuming after event {}\n",
                            st.error_message(), after_seq);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  switch (final_state) {
    case v1::SUCCEEDED: return 0;
    case v1::CANCELLED: return 2;
    default: return 1;
  }
}

int JobArtifact(const Globals& g, const std::string& id, const std::string& name, const std::string& output) {
  auto stub = v1::JobService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::GetJobArtifactRequest req;
  req.set_job_id(id);
  req.set_name(name);
  auto reader = stub->GetJobArtifact(&ctx, req);
  v1::ArtifactChunk c;
  std::string data;
  while (reader->Read(&c)) data += c.data();
  const auto st = reader->Finish();
  if (!st.ok()) return Fail(st);
  if (output.empty() || output == "-") {
    std::cout << data;
    return 0;
  }
  std::ofstream out(output, std::ios::binary);
  out << data;
  if (!out) return Fail("cannot write " + output);
  fmt::print("wrote {} ({} bytes)\n", output, data.size());
  return 0;
}

// --- mission ---

int MissionGet(const Globals& g, const std::string& job, int uav) {
  auto stub = v1::MissionService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::GetMissionRequest req;
  req.set_job_id(job);
  req.set_uav_index(uav);
  v1::Mission m;
  const auto st = stub->GetMission(&ctx, req, &m);
  if (!st.ok()) return Fail(st);
  if (g.json) {
    fmt::print("{}\n", ToJson(m));
    return 0;
  }
  fmt::print("mission of job {} uav {}/{}: {} waypoints, {:.1f} m{}, CRS {}\n", m.job_id(),
             m.uav_index(), m.uav_count(), m.waypoints_size(), m.length_m(),
             m.closed() ? " (closed)" : "", m.crs());
  fmt::print("{:>5} {:<8} {:>6} {:>14} {:>14} {:>9} {:>12} {:>12} {:>8} {:>7}\n", "#", "role",
             "src", "x", "y", "z", "lat", "lon", "heading", "pitch");
  for (const auto& w : m.waypoints()) {
    std::string role = v1::WaypointRole_Name(w.role());
    for (auto& c : role) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    fmt::print("{:>5} {:<8} {:>6} {:>14.3f} {:>14.3f} {:>9.3f} {:>12.7f} {:>12.7f} {:>8.1f} {:>7.1f}\n",
               w.index(), role, w.source_index(), w.position().x(), w.position().y(),
               w.position().z(), w.latitude_deg(), w.longitude_deg(), w.heading_deg(),
               w.gimbal_pitch_deg());
  }
  return 0;
}

int MissionExport(const Globals& g, const std::string& job, int uav, const std::string& format,
                  std::string output, const std::string& out_dir) {
  auto stub = v1::MissionService::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  v1::ExportMissionRequest req;
  req.set_job_id(job);
  req.set_uav_index(uav);
  req.set_format(format);
  auto reader = stub->ExportMission(&ctx, req);
  v1::ExportMissionChunk c;
  std::string data;
  std::string filename;
  while (reader->Read(&c)) {
    if (!c.filename().empty()) filename = c.filename();
    data += c.data();
  }
  const auto st = reader->Finish();
  if (!st.ok()) return Fail(st);
  if (output == "-") {
    std::cout << data;
    return 0;
  }
  if (output.empty()) {
    std::filesystem::create_directories(out_dir);
    output = (std::filesystem::path(out_dir) / filename).string();
  }
  std::ofstream out(output, std::ios::binary);
  out << data;
  if (!out) return Fail("cannot write " + output);
  fmt::print("wrote {} ({} bytes)\n", output, data.size());
  return 0;
}

int Health(const Globals& g, const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(Connect(g));
  grpc::ClientContext ctx;
  SetDeadline(&ctx, g);
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse resp;
  const auto st = stub->Check(&ctx, req, &resp);
  if (!st.ok()) return Fail(st);
  const std::string name = grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status());
  if (g.json) fmt::print("{{\"status\": \"{}\"}}\n", name); else fmt::print("{}\n", name);
  return resp.status() == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Globals g;
  const char* env = std::getenv("VANTAGE_SERVER");
  g.server = env != nullptr && *env != '\0' ? env : "127.0.0.1:50051";

  CLI::App app{"vantage - client of the vantage planning service"};
  app.require_subcommand(1);
  app.fallthrough();
  app.add_option("--server", g.server, "vantaged address HOST:PORT (env VANTAGE_SERVER)")
      ->capture_default_str();
  app.add_flag("--json", g.json, "print full objects as JSON (for scripts)");
  app.add_option("--timeout", g.timeout_s, "seconds per call (and to wait for a lost server "
                                           "in watch)")
      ->capture_default_str();
  int rc = 0;

  std::string service;
  auto* health = app.add_subcommand("health", "check that vantaged is serving (exit 0 if so)");
  health->add_option("--service", service, "service name (default: the whole server)");
  health->callback([&] { rc = Health(g, service); });

  auto* scene = app.add_subcommand("scene", "upload and manage scenes");
  scene->require_subcommand(1);
  std::string kind, crs, name, format, file, id;
  int page_size = 100;
  auto* up = scene->add_subcommand("upload", "upload a scene file; prints its id last");
  up->add_option("--kind", kind, "city-model | point-cloud | mesh | waypoints")->required();
  up->add_option("--crs", crs, "EPSG:CODE of the coordinates, or LOCAL")->required();
  up->add_option("--name", name, "scene name (default: the file name)");
  up->add_option("--format", format, "csv, geojson, cityjson, las, ... (default: inferred)");
  up->add_option("FILE", file, "file to upload")->required();
  up->callback([&] { rc = SceneUpload(g, kind, crs, name, format, file); });
  auto* sl = scene->add_subcommand("list", "list scenes, newest first");
  sl->add_option("--page-size", page_size, "scenes per request")->capture_default_str();
  sl->callback([&] { rc = SceneList(g, page_size); });
  auto* sg = scene->add_subcommand("get", "show a scene");
  sg->add_option("ID", id)->required();
  sg->callback([&] { rc = SceneGet(g, id); });
  auto* sd = scene->add_subcommand("delete", "delete a scene no active job uses");
  sd->add_option("ID", id)->required();
  sd->callback([&] { rc = SceneDelete(g, id); });

  auto* job = app.add_subcommand("job", "submit and follow jobs");
  job->require_subcommand(1);
  std::string type, params_file, key, state;
  std::vector<std::string> scenes, sets;
  bool watch = false;
  int64_t after_seq = 0;
  auto* js = job->add_subcommand("submit", "submit a job; prints its id last");
  js->add_option("--type", type, "job type: route | repair")->required();
  js->add_option("--scene", scenes, "scene id (repeat in the order the type expects)")->required();
  js->add_option("--params", params_file, "JSON file with the job's params");
  js->add_option("--set", sets, "param key=value (repeatable, dotted keys nest: takeoff.x=1)");
  js->add_option("--idempotency-key", key, "same key, same job");
  js->add_flag("--watch", watch, "follow the job until it ends");
  js->callback([&] { rc = JobSubmit(g, type, scenes, params_file, sets, key, watch); });
  auto* jg = job->add_subcommand("get", "show a job");
  jg->add_option("ID", id)->required();
  jg->callback([&] { rc = JobGet(g, id); });
  auto* jl = job->add_subcommand("list", "list jobs, newest first");
  jl->add_option("--state", state, "queued | running | succeeded | failed | cancelled");
  jl->add_option("--page-size", page_size, "jobs per request")->capture_default_str();
  jl->callback([&] { rc = JobList(g, state, page_size); });
  auto* jc = job->add_subcommand("cancel", "cancel a queued or running job");
  jc->add_option("ID", id)->required();
  jc->callback([&] { rc = JobCancel(g, id); });
  auto* jw = job->add_subcommand(
      "watch", "follow a job's events; exit 0 SUCCEEDED, 1 FAILED, 2 CANCELLED");
  jw->add_option("ID", id)->required();
  jw->add_option("--after-seq", after_seq, "replay events after this sequence number");
  jw->callback([&] { rc = JobWatch(g, id, after_seq); });

  std::string artifact, artifact_out;
  auto* ja = job->add_subcommand("artifact", "download a file a job produced (e.g. rois.geojson)");
  ja->add_option("ID", id)->required();
  ja->add_option("NAME", artifact, "artifact name, e.g. rois.geojson or mission/0")->required();
  ja->add_option("-o,--output", artifact_out, "output file (default: stdout)");
  ja->callback([&] { rc = JobArtifact(g, id, artifact, artifact_out); });

  auto* mission = app.add_subcommand("mission", "read the missions of a succeeded job");
  mission->require_subcommand(1);
  int uav = 0;
  std::string output, out_dir = ".";
  auto* mg = mission->add_subcommand("get", "list a mission's waypoints in flying order");
  mg->add_option("JOB", id)->required();
  mg->add_option("--uav", uav, "UAV index")->capture_default_str();
  mg->callback([&] { rc = MissionGet(g, id, uav); });
  auto* me = mission->add_subcommand("export", "write a mission file");
  me->add_option("JOB", id)->required();
  me->add_option("--uav", uav, "UAV index")->capture_default_str();
  me->add_option("--format", format, "json | csv")->required();
  me->add_option("-o,--output", output, "output file ('-' for stdout)");
  me->add_option("--out-dir", out_dir, "directory for the server-named file")->capture_default_str();
  me->callback([&] { rc = MissionExport(g, id, uav, format, output, out_dir); });

  CLI11_PARSE(app, argc, argv);
  return rc;
}
