// The REST / OGC API - Processes face (docs/rest.md) against a real vantaged
// with --http-listen on a free loopback port: every endpoint, statusInfo
// through a job's life, 201 + Location, problem details, Server-Sent Events
// resumed by Last-Event-ID against WatchJob's seq list, the same job through
// gRPC and REST, tokens and roles, and hostile clients.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "tests/integration/daemon.h"
#include "tests/support/http_client.h"
#include "tests/support/temp_dir.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/mission.grpc.pb.h"
#include "vantage/v1/scene.grpc.pb.h"

namespace vantage::testing {
namespace {

using Json = nlohmann::json;
namespace v1 = ::vantage::v1;

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int ReadPort(const std::string& file) {
  std::ifstream in(file);
  int port = 0;
  in >> port;
  return port;
}

Json J(const HttpResult& r) { return Json::parse(r.body, nullptr, false); }

const char kWaypoints[] = "data/demo/delft_roof_waypoints.csv";

// A route job's execute body over `scene` (1 s solver budget).
std::string RouteBody(const std::string& scene, double budget = 1.0) {
  return Json{{"inputs",
               {{"scenes", {scene}},
                {"takeoff.x", 84900},
                {"takeoff.y", 447500},
                {"takeoff.z", 0},
                {"time_budget_s", budget},
                {"labels", {{"work_order", "wo-17"}}}}}}
      .dump();
}

class RestTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    daemon_ = new Daemon(
        dir_->File("data"),
        {"--http-listen", "127.0.0.1:0", "--http-port-file",
         dir_->File("http.port"), "--workers", "1", "--http-static-dir",
         dir_->File("static"), "--http-cors-origin", "https://gis.example"});
    std::filesystem::create_directories(dir_->File("static/assets"));
    std::ofstream(dir_->File("static/index.html")) << "<!doctype html><p>hi";
    std::ofstream(dir_->File("static/assets/app.js")) << "console.log(1)";
    std::ofstream(dir_->File("secret.txt")) << "outside";
    ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
    port_ = ReadPort(dir_->File("http.port"));
    ASSERT_GT(port_, 0);
  }
  static void TearDownTestSuite() {
    delete daemon_;
    delete dir_;
  }

  HttpClient Client() const { return HttpClient(port_); }

  // Uploads the demo waypoints; returns the scene id.
  std::string UploadWaypoints(const std::string& key = "") {
    std::map<std::string, std::string> h = {{"Content-Type", "text/csv"}};
    if (!key.empty()) h["Idempotency-Key"] = key;
    auto r = Client().Request(
        "POST", "/scenes?kind=waypoints&crs=EPSG:7415&name=roof.csv",
        ReadText(RepoFile(kWaypoints)), h);
    EXPECT_EQ(r.status, 201) << r.body << r.error;
    return J(r).value("id", "");
  }

  Json WaitJob(const std::string& id, const std::string& status) {
    Json last;
    for (int i = 0; i < 600; ++i) {
      auto r = Client().Get("/jobs/" + id);
      last = J(r);
      if (last.value("status", "") == status) return last;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ADD_FAILURE() << "job " << id << " never " << status << ": " << last;
    return last;
  }

  static TempDir* dir_;
  static Daemon* daemon_;
  static int port_;
};

TempDir* RestTest::dir_ = nullptr;
Daemon* RestTest::daemon_ = nullptr;
int RestTest::port_ = 0;

TEST_F(RestTest, LandingConformanceAndOpenApi) {
  auto landing = Client().Get("/", {{"Accept", "application/json"}});
  ASSERT_EQ(landing.status, 200) << landing.body;
  std::set<std::string> rels;
  const Json landing_doc = J(landing);
  for (const auto& l : landing_doc["links"]) rels.insert(l["rel"]);
  EXPECT_TRUE(rels.count("service-desc"));
  EXPECT_TRUE(rels.count("http://www.opengis.net/def/rel/ogc/1.0/conformance"));
  EXPECT_TRUE(rels.count("http://www.opengis.net/def/rel/ogc/1.0/processes"));
  EXPECT_TRUE(rels.count("http://www.opengis.net/def/rel/ogc/1.0/job-list"));

  auto conf = Client().Get("/conformance");
  ASSERT_EQ(conf.status, 200);
  const auto classes = J(conf)["conformsTo"];
  EXPECT_NE(std::find(classes.begin(), classes.end(),
                      "http://www.opengis.net/spec/ogcapi-processes-1/1.0/"
                      "conf/core"),
            classes.end());

  auto api = Client().Get("/openapi.json");
  ASSERT_EQ(api.status, 200);
  const Json doc = J(api);
  EXPECT_EQ(doc["openapi"], "3.0.3");
  for (const char* path :
       {"/", "/conformance", "/processes", "/processes/{processID}", "/jobs",
        "/jobs/{jobID}", "/jobs/{jobID}/results", "/jobs/{jobID}/events",
        "/jobs/{jobID}/missions/{uav}", "/jobs/{jobID}/artifacts/{name}",
        "/jobs/{jobID}/preview.png", "/scenes", "/scenes/{sceneID}",
        "/scenes/{sceneID}/footprints", "/processes/route/execution",
        "/processes/repair/execution"}) {
    EXPECT_TRUE(doc["paths"].contains(path)) << path;
  }
  // The route execute schema carries the registry's param table.
  const Json props = doc["components"]["schemas"]["execute-route"]["properties"]
                        ["inputs"]["properties"];
  EXPECT_EQ(props["uav_count"]["type"], "integer");
  EXPECT_EQ(props["uav_count"]["default"], 1);
  EXPECT_EQ(props["uav_count"]["maximum"], 64);
}

TEST_F(RestTest, ProcessesFromTheRegistry) {
  auto list = Client().Get("/processes");
  ASSERT_EQ(list.status, 200) << list.body;
  std::set<std::string> ids;
  const Json list_doc = J(list);
  for (const auto& p : list_doc["processes"]) ids.insert(p["id"]);
  EXPECT_EQ(ids, (std::set<std::string>{"route", "repair", "reconstruct"}));

  auto route = Client().Get("/processes/route");
  ASSERT_EQ(route.status, 200);
  const Json d = J(route);
  EXPECT_EQ(d["id"], "route");
  EXPECT_EQ(d["jobControlOptions"], Json({"async-execute", "dismiss"}));
  const Json& in = d["inputs"];
  EXPECT_EQ(in["scenes"]["schema"]["minItems"], 1);
  EXPECT_EQ(in["scenes"]["schema"]["maxItems"], 2);
  EXPECT_EQ(in["time_budget_s"]["schema"]["type"], "number");
  EXPECT_EQ(in["time_budget_s"]["schema"]["default"], 5.0);
  EXPECT_EQ(in["time_budget_s"]["schema"]["exclusiveMinimum"], 0.0);
  EXPECT_EQ(in["time_budget_s"]["schema"]["maximum"], 3600.0);
  EXPECT_EQ(in["time_budget_s"]["schema"]["x-unit"], "s");
  EXPECT_EQ(in["objective"]["schema"]["enum"], Json({"min_sum", "min_max"}));
  EXPECT_EQ(in["objective"]["schema"]["default"], "min_max");
  EXPECT_EQ(in["return_to_takeoff"]["schema"]["default"], true);
  // x-order is the registry's order of the params (DescribeJobTypes).
  {
    auto stub = v1::JobService::NewStub(daemon_->Channel());
    grpc::ClientContext ctx;
    v1::DescribeJobTypesResponse types;
    ASSERT_TRUE(stub->DescribeJobTypes(&ctx, {}, &types).ok());
    int checked = 0;
    for (const auto& t : types.job_types()) {
      if (t.name() != "route") continue;
      for (int i = 0; i < t.params_size(); ++i) {
        EXPECT_EQ(in[t.params(i).name()]["x-order"], i) << t.params(i).name();
        ++checked;
      }
    }
    EXPECT_GT(checked, 10);
  }

  auto none = Client().Get("/processes/repair_tile");
  EXPECT_EQ(none.status, 404);
  EXPECT_EQ(J(none)["type"],
            "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"
            "no-such-process");
  EXPECT_EQ(none.Header("content-type"), "application/problem+json");
}

TEST_F(RestTest, JobLifeThroughRestAndGrpc) {
  const std::string scene = UploadWaypoints();
  ASSERT_FALSE(scene.empty());
  auto ex = Client().Request("POST", "/processes/route/execution",
                             RouteBody(scene), {{"Prefer", "respond-async"}});
  ASSERT_EQ(ex.status, 201) << ex.body;
  const Json created = J(ex);
  const std::string id = created["jobID"];
  EXPECT_EQ(ex.Header("location"), "/jobs/" + id);
  EXPECT_EQ(ex.Header("preference-applied"), "respond-async");
  EXPECT_EQ(created["processID"], "route");
  EXPECT_EQ(created["type"], "process");
  EXPECT_TRUE(created["status"] == "accepted" ||
              created["status"] == "running");
  EXPECT_TRUE(created.contains("created"));
  EXPECT_EQ(created["labels"]["work_order"], "wo-17");

  const Json done = WaitJob(id, "successful");
  EXPECT_EQ(done["progress"], 100);
  for (const char* f : {"created", "started", "finished", "updated"}) {
    EXPECT_TRUE(done.contains(f)) << f;
  }
  EXPECT_EQ(done["updated"], done["finished"]);
  bool results_link = false;
  for (const auto& l : done["links"]) {
    results_link |= l["href"] == "/jobs/" + id + "/results";
  }
  EXPECT_TRUE(results_link);

  // The same job through gRPC.
  auto stub = v1::JobService::NewStub(daemon_->Channel());
  grpc::ClientContext ctx;
  v1::GetJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  ASSERT_TRUE(stub->GetJob(&ctx, req, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(done["lastEventSeq"], job.last_event_seq());
  EXPECT_EQ(done["scenes"], Json({scene}));
  EXPECT_EQ(done["attempt"], job.attempt());
  EXPECT_EQ(job.labels().at("work_order"), "wo-17");
  EXPECT_DOUBLE_EQ(job.route().time_budget_s(), 1.0);
  EXPECT_DOUBLE_EQ(job.route().takeoff(0).x(), 84900);

  auto results = Client().Get("/jobs/" + id + "/results");
  ASSERT_EQ(results.status, 200) << results.body;
  const Json res = J(results);
  EXPECT_EQ(res["summary"]["value"]["mission_count"],
            job.result().mission_count());
  EXPECT_TRUE(res.contains("mission/0"));

  // Listing and filters.
  auto list = Client().Get("/jobs?status=successful&label=work_order%3Dwo-17");
  ASSERT_EQ(list.status, 200) << list.body;
  bool listed = false;
  const Json list_doc = J(list);
  for (const auto& j : list_doc["jobs"]) listed |= j["jobID"] == id;
  EXPECT_TRUE(listed);
  auto other = Client().Get("/jobs?status=failed");
  const Json other_doc = J(other);
  for (const auto& j : other_doc["jobs"]) EXPECT_NE(j["jobID"], id);
  auto paged = Client().Get("/jobs?limit=1");
  ASSERT_EQ(paged.status, 200);
  EXPECT_LE(J(paged)["jobs"].size(), 1u);

  // Missions in every format, with media type and file name.
  auto plan = Client().Get("/jobs/" + id + "/missions/0?f=qgc-plan");
  ASSERT_EQ(plan.status, 200) << plan.body;
  EXPECT_NE(plan.Header("content-disposition").find(".plan"),
            std::string::npos);
  const Json pj = J(plan);
  EXPECT_EQ(pj["fileType"], "Plan");
  for (const char* f : {"json", "csv", "mavlink-wpl", "dji-wpml", "litchi-csv",
                        "geojson", "kml"}) {
    auto m = Client().Get("/jobs/" + id + "/missions/0?f=" + f);
    EXPECT_EQ(m.status, 200) << f << ": " << m.body;
    EXPECT_FALSE(m.body.empty()) << f;
    EXPECT_FALSE(m.Header("content-type").empty()) << f;
  }
  auto kmz = Client().Get("/jobs/" + id + "/missions/0?f=dji-wpml");
  EXPECT_EQ(kmz.body.substr(0, 2), "PK");  // a zip
  auto bad_format = Client().Get("/jobs/" + id + "/missions/0?f=gpx");
  EXPECT_EQ(bad_format.status, 400);
  auto no_uav = Client().Get("/jobs/" + id + "/missions/9");
  EXPECT_GE(no_uav.status, 400);
  EXPECT_EQ(no_uav.Header("content-type"), "application/problem+json");

  // The preview PNG: the same bytes as GetMissionPreview over gRPC.
  auto png = Client().Get("/jobs/" + id + "/preview.png?width=400&height=300");
  ASSERT_EQ(png.status, 200) << png.body;
  EXPECT_EQ(png.Header("content-type"), "image/png");
  EXPECT_EQ(png.body.substr(1, 3), "PNG");
  {
    auto mstub = v1::MissionService::NewStub(daemon_->Channel());
    grpc::ClientContext pctx;
    v1::GetMissionPreviewRequest preq;
    preq.set_job_id(id);
    preq.set_width_px(400);
    preq.set_height_px(300);
    v1::MissionPreview grpc_png;
    ASSERT_TRUE(mstub->GetMissionPreview(&pctx, preq, &grpc_png).ok());
    EXPECT_EQ(png.body, grpc_png.png());
  }
  EXPECT_EQ(Client().Get("/jobs/" + id + "/preview.png?width=100000").status,
            400);
  EXPECT_EQ(Client().Get("/jobs/" + id + "/preview.png?width=big").status, 400);
  EXPECT_EQ(Client().Get("/jobs/nope/preview.png").status, 404);

  // Artifacts by name.
  ASSERT_GT(job.artifacts_size(), 0);
  const std::string name = job.artifacts(0).name();
  auto art = Client().Get("/jobs/" + id + "/artifacts/" + name);
  EXPECT_EQ(art.status, 200) << art.body;
  EXPECT_EQ(static_cast<int64_t>(art.body.size()),
            job.artifacts(0).size_bytes());
  EXPECT_EQ(Client().Get("/jobs/" + id + "/artifacts/nope.json").status, 404);

  // Dismiss a finished job: deleted.
  auto del = Client().Request("DELETE", "/jobs/" + id);
  EXPECT_EQ(del.status, 200) << del.body;
  EXPECT_EQ(J(del)["status"], "dismissed");
  auto gone = Client().Get("/jobs/" + id);
  EXPECT_EQ(gone.status, 404);
  EXPECT_EQ(J(gone)["type"],
            "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"
            "no-such-job");
}

// statusInfo.progress is the server's Progress.overall: 0-100 over the
// whole job, never going back while it runs, 100 at success.
TEST_F(RestTest, ProgressOfAWatchedJobIsMonotoneAnd100AtSuccess) {
  const std::string scene = UploadWaypoints();
  auto ex = Client().Request(
      "POST", "/processes/route/execution",
      Json{{"inputs",
            {{"scenes", {scene}}, {"uav_count", 3}, {"time_budget_s", 2}}}}
          .dump());
  ASSERT_EQ(ex.status, 201) << ex.body;
  const std::string id = J(ex)["jobID"];
  std::vector<int> seen;
  std::string status;
  for (int i = 0; i < 3000 && status != "successful"; ++i) {
    const Json s = J(Client().Get("/jobs/" + id));
    status = s.value("status", "");
    ASSERT_TRUE(s["progress"].is_number_integer()) << s;
    const int p = s["progress"];
    if (seen.empty() || seen.back() != p) seen.push_back(p);
    ASSERT_NE(status, "failed") << s;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(status, "successful");
  std::string trail;
  for (const int p : seen) trail += std::to_string(p) + " ";
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_GE(seen[i], 0) << trail;
    EXPECT_LE(seen[i], 100) << trail;
    if (i > 0) {
      EXPECT_GT(seen[i], seen[i - 1]) << trail;
    }
  }
  EXPECT_EQ(seen.back(), 100) << trail;
  // Values in between, not just 0 and 100.
  EXPECT_TRUE(std::any_of(seen.begin(), seen.end(), [](int p) {
    return p > 0 && p < 100;
  })) << trail;
  // The event stream carries the same overall, also never going back.
  double last = 0;
  for (const auto& ev : Client().Events("/jobs/" + id + "/events", {},
                                        std::chrono::seconds(30))) {
    if (ev.event != "progress") continue;
    const double overall =
        Json::parse(ev.data)["progress"].value("overall", 0.0);
    EXPECT_GE(overall, last) << ev.data;
    EXPECT_LT(overall, 1.0) << ev.data;
    last = overall;
  }
  EXPECT_GT(last, 0.5);
}

// GET /jobs/{id} has the submitted inputs in the execute request's shape:
// POSTing them back submits a job with exactly the same params.
TEST_F(RestTest, InputsOfAJobPostedBackRunItAgainWithTheSameParams) {
  const std::string scene = UploadWaypoints();
  const Json body = {{"inputs",
                      {{"scenes", {scene}},
                       {"takeoff.x", 84900},
                       {"takeoff.y", 447500.5},
                       {"takeoff.z", 1.25},
                       {"uav_count", 2},
                       {"objective", "min_sum"},
                       {"solver", "default"},
                       {"return_to_takeoff", false},
                       {"max_iterations", 300},
                       {"seed", 7},
                       {"range_m", {3000, 2500}},
                       {"separation_m", 12.5},
                       {"deconfliction", "altitude"}}},
                     {"labels", {{"work_order", "wo-9"}}}};
  auto ex = Client().Request("POST", "/processes/route/execution", body.dump());
  ASSERT_EQ(ex.status, 201) << ex.body;
  const std::string first = J(ex)["jobID"];
  EXPECT_FALSE(J(ex).contains("inputs"));  // GET /jobs/{id} only
  const Json info = J(Client().Get("/jobs/" + first));
  ASSERT_TRUE(info.contains("inputs")) << info;
  const Json& inputs = info["inputs"];
  EXPECT_EQ(inputs["scenes"], Json({scene}));
  EXPECT_EQ(inputs["uav_count"], 2);
  EXPECT_EQ(inputs["objective"], "min_sum");
  EXPECT_EQ(inputs["seed"], 7);  // a number, not proto3 JSON's "7"
  EXPECT_EQ(inputs["takeoff"],
            Json::parse(R"([{"x": 84900, "y": 447500.5, "z": 1.25}])"));
  EXPECT_EQ(inputs["return_to_takeoff"], false);
  EXPECT_FALSE(inputs.contains("time_budget_s"));  // not set: the default
  EXPECT_FALSE(inputs.contains("labels"));

  auto again = Client().Request("POST", "/processes/route/execution",
                                Json{{"inputs", inputs}}.dump());
  ASSERT_EQ(again.status, 201) << again.body;
  const std::string second = J(again)["jobID"];
  ASSERT_NE(second, first);
  auto stub = v1::JobService::NewStub(daemon_->Channel());
  const auto get = [&](const std::string& id) {
    grpc::ClientContext ctx;
    v1::GetJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    EXPECT_TRUE(stub->GetJob(&ctx, req, &job).ok());
    return job;
  };
  const v1::Job a = get(first), b = get(second);
  ASSERT_TRUE(a.has_route());
  EXPECT_EQ(a.route().SerializeAsString(), b.route().SerializeAsString())
      << a.route().DebugString() << " vs " << b.route().DebugString();
  EXPECT_EQ(a.route().uav_count(), 2);
  EXPECT_FALSE(a.route().has_time_budget_s());
  EXPECT_EQ(
      std::vector<std::string>(a.scene_ids().begin(), a.scene_ids().end()),
      std::vector<std::string>(b.scene_ids().begin(), b.scene_ids().end()));
  // And the GET of the re-run gives the same inputs.
  EXPECT_EQ(J(Client().Get("/jobs/" + second))["inputs"], inputs);
  WaitJob(first, "successful");
  WaitJob(second, "successful");
}

// ?status= and ?processID= take several values (comma lists and/or the
// parameter repeated): the union of the single-value queries.
TEST_F(RestTest, JobsOfSeveralStatusesAndProcessesAreTheUnion) {
  const std::string scene = UploadWaypoints();
  auto ok = Client().Request("POST", "/processes/route/execution",
                             RouteBody(scene, 0.2));
  ASSERT_EQ(ok.status, 201) << ok.body;
  WaitJob(J(ok)["jobID"], "successful");
  auto slow = Client().Request("POST", "/processes/route/execution",
                               RouteBody(scene, 30));
  ASSERT_EQ(slow.status, 201) << slow.body;
  const std::string dismissed = J(slow)["jobID"];
  ASSERT_EQ(Client().Request("DELETE", "/jobs/" + dismissed).status, 200);
  WaitJob(dismissed, "dismissed");

  // Every page of a listing, as job ids.
  const auto ids = [&](const std::string& query) {
    std::vector<std::string> out;
    std::string target = "/jobs?limit=2&" + query;
    for (int page = 0; page < 100 && !target.empty(); ++page) {
      auto r = Client().Get(target);
      EXPECT_EQ(r.status, 200) << query << ": " << r.body;
      const Json doc = J(r);
      for (const auto& j : doc["jobs"]) out.push_back(j["jobID"]);
      target.clear();
      for (const auto& l : doc["links"])
        if (l["rel"] == "next") target = l["href"];
    }
    return out;
  };
  const auto union_of = [&](const std::vector<std::string>& queries) {
    std::set<std::string> in;
    for (const auto& q : queries)
      for (const auto& id : ids(q)) in.insert(id);
    return in;
  };
  const auto set_of = [](const std::vector<std::string>& v) {
    return std::set<std::string>(v.begin(), v.end());
  };
  const auto both = ids("status=successful,dismissed");
  EXPECT_EQ(set_of(both), union_of({"status=successful", "status=dismissed"}));
  EXPECT_EQ(set_of(both).size(), both.size());  // no job twice
  EXPECT_TRUE(set_of(both).count(dismissed));
  EXPECT_EQ(ids("status=successful&status=dismissed"), both);
  EXPECT_EQ(ids("status=dismissed&status=successful,successful"), both);
  const auto three = ids("status=accepted,running&status=successful");
  EXPECT_EQ(set_of(three), union_of({"status=accepted", "status=running",
                                     "status=successful"}));
  EXPECT_FALSE(set_of(three).count(dismissed));
  // processID likewise; with status both must hold.
  EXPECT_EQ(set_of(ids("processID=route,repair")),
            union_of({"processID=route", "processID=repair"}));
  EXPECT_EQ(set_of(ids("processID=repair&processID=route&status=dismissed")),
            set_of(ids("status=dismissed")));
  EXPECT_TRUE(ids("processID=repair,reconstruct").empty());

  for (const char* bad :
       {"status=running,", "status=,", "status=running,nap",
        "processID=route,nope", "processID=", "processID=repair_tile"}) {
    auto r = Client().Get(std::string("/jobs?") + bad);
    EXPECT_EQ(r.status, 400) << bad << ": " << r.body;
    EXPECT_EQ(J(r).value("reason", ""), "BAD_QUERY") << bad;
  }
  // More values than ListJobs takes: the gRPC error as a problem.
  std::string many = "/jobs?status=accepted";
  for (int i = 0; i < 20; ++i) many += ",accepted";
  auto r = Client().Get(many);
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_EQ(J(r).value("grpc_code", ""), "INVALID_ARGUMENT");
}

TEST_F(RestTest, DismissCancelsARunningJob) {
  const std::string scene = UploadWaypoints();
  auto ex = Client().Request("POST", "/processes/route/execution",
                             RouteBody(scene, 30));
  ASSERT_EQ(ex.status, 201) << ex.body;
  const std::string id = J(ex)["jobID"];
  auto del = Client().Request("DELETE", "/jobs/" + id);
  ASSERT_EQ(del.status, 200) << del.body;
  WaitJob(id, "dismissed");
  auto results = Client().Get("/jobs/" + id + "/results");
  EXPECT_EQ(results.status, 409);
}

TEST_F(RestTest, EventsResumeByLastEventIdLikeWatchJob) {
  const std::string scene = UploadWaypoints();
  auto ex =
      Client().Request("POST", "/processes/route/execution", RouteBody(scene));
  ASSERT_EQ(ex.status, 201) << ex.body;
  const std::string id = J(ex)["jobID"];
  int status = 0;
  bool ended = false;
  auto all =
      Client().Events("/jobs/" + id + "/events", {}, std::chrono::seconds(60),
                      0, &status, nullptr, &ended);
  ASSERT_EQ(status, 200);
  EXPECT_TRUE(ended);
  ASSERT_GE(all.size(), 3u);
  // WatchJob's seq list.
  auto stub = v1::JobService::NewStub(daemon_->Channel());
  grpc::ClientContext ctx;
  v1::WatchJobRequest wr;
  wr.set_job_id(id);
  auto reader = stub->WatchJob(&ctx, wr);
  std::vector<std::string> grpc_seqs;
  v1::JobEvent e;
  while (reader->Read(&e)) grpc_seqs.push_back(std::to_string(e.seq()));
  ASSERT_TRUE(reader->Finish().ok());
  std::vector<std::string> sse_seqs;
  for (const auto& ev : all) {
    sse_seqs.push_back(ev.id);
    EXPECT_EQ(Json::parse(ev.data)["seq"], ev.id);  // int64: a JSON string
  }
  EXPECT_EQ(sse_seqs, grpc_seqs);
  // The result, then the final state.
  bool result_seen = false;
  for (const auto& ev : all) result_seen |= ev.event == "result";
  EXPECT_TRUE(result_seen);
  EXPECT_EQ(all.back().event, "state");
  EXPECT_EQ(Json::parse(all.back().data)["state"]["state"],
            "JOB_STATE_SUCCEEDED");

  // Resume after every k by header and by ?after=: exactly the rest.
  for (size_t k : {size_t{1}, all.size() / 2, all.size() - 1}) {
    auto rest = Client().Events("/jobs/" + id + "/events",
                                {{"Last-Event-ID", all[k - 1].id}},
                                std::chrono::seconds(30));
    std::vector<std::string> got;
    for (const auto& ev : rest) got.push_back(ev.id);
    EXPECT_EQ(got,
              std::vector<std::string>(sse_seqs.begin() + k, sse_seqs.end()))
        << "after " << all[k - 1].id;
  }
  auto after = Client().Events("/jobs/" + id + "/events?after=" + all[0].id, {},
                               std::chrono::seconds(30));
  EXPECT_EQ(after.size(), all.size() - 1);
  auto bad = Client().Get("/jobs/" + id + "/events?after=x");
  EXPECT_EQ(bad.status, 400);
  auto missing = Client().Get("/jobs/job-nope/events");
  EXPECT_EQ(missing.status, 404);
}

TEST_F(RestTest, ProblemDetails) {
  const std::string scene = UploadWaypoints();
  auto post = [&](const std::string& body) {
    return Client().Request("POST", "/processes/route/execution", body);
  };
  auto check = [](const HttpResult& r, int status, const std::string& what) {
    EXPECT_EQ(r.status, status) << what << ": " << r.body;
    EXPECT_EQ(r.Header("content-type"), "application/problem+json") << what;
    const Json p = Json::parse(r.body, nullptr, false);
    EXPECT_EQ(p.value("status", 0), status) << what;
    EXPECT_FALSE(p.value("detail", "").empty()) << what;
    return p;
  };
  check(post("{not json"), 400, "bad json");
  check(post("[1,2]"), 400, "not an object");
  auto wrong =
      check(post(Json{{"inputs", {{"scenes", {scene}}, {"uav_count", "three"}}}}
                     .dump()),
            400, "wrong type");
  EXPECT_NE(wrong["detail"].get<std::string>().find("uav_count"),
            std::string::npos);
  auto unknown = check(
      post(
          Json{{"inputs", {{"scenes", {scene}}, {"no_such_param", 1}}}}.dump()),
      400, "unknown param");
  EXPECT_NE(unknown["detail"].get<std::string>().find("no_such_param"),
            std::string::npos);
  check(post(Json{{"inputs", {{"uav_count", 2}}}}.dump()), 400,
        "missing scenes");
  // Validation by the server's own checks (range): the gRPC reason and
  // field violations come through.
  auto range = check(
      post(Json{{"inputs", {{"scenes", {scene}}, {"uav_count", 1000}}}}.dump()),
      400, "out of range");
  EXPECT_TRUE(range.contains("reason"));
  check(post(Json{{"inputs", {{"scenes", {"scn-nope"}}}}}.dump()), 404,
        "unknown scene");
  check(Client().Request("POST", "/processes/nope/execution", "{}"), 404,
        "unknown process");
  check(Client().Request("PUT", "/jobs"), 405, "method");
  check(Client().Get("/scenes/scn-nope"), 404, "unknown scene id");
  // A body larger than the limit: 413 from its Content-Length.
  check(post(std::string(2 << 20, ' ')), 413, "oversized body");
  check(Client().Request("POST", "/scenes?kind=teapot", "x"), 400, "bad kind");
  check(Client().Get("/jobs?status=sleeping"), 400, "bad status");
}

TEST_F(RestTest, ScenesUploadListGetDeleteIdempotent) {
  const std::string a = UploadWaypoints("key-1");
  const std::string b = UploadWaypoints("key-1");  // a restarted upload
  EXPECT_EQ(a, b);
  auto get = Client().Get("/scenes/" + a);
  ASSERT_EQ(get.status, 200);
  EXPECT_EQ(J(get)["kind"], "SCENE_KIND_WAYPOINTS");
  EXPECT_EQ(J(get)["crs"], "EPSG:7415");
  // int64 fields are JSON strings in proto3's mapping.
  EXPECT_GT(std::stoll(J(get)["stats"]["element_count"].get<std::string>()), 0);
  auto list = Client().Get("/scenes");
  ASSERT_EQ(list.status, 200);
  bool found = false;
  const Json list_doc = J(list);
  for (const auto& s : list_doc["scenes"]) found |= s["id"] == a;
  EXPECT_TRUE(found);
  // An unparsable payload: the server's validation message.
  auto bad = Client().Request("POST", "/scenes?kind=waypoints&crs=EPSG:7415",
                              "x,y\nfoo,bar\n", {{"Content-Type", "text/csv"}});
  EXPECT_EQ(bad.status, 400) << bad.body;
  // A checksum that does not match what came: refused.
  auto sum = Client().Request("POST", "/scenes?kind=waypoints&crs=EPSG:7415",
                              ReadText(RepoFile(kWaypoints)),
                              {{"Content-Type", "text/csv"},
                               {"X-Content-SHA256", std::string(64, '0')}});
  EXPECT_EQ(sum.status, 400) << sum.body;
  auto del = Client().Request("DELETE", "/scenes/" + a);
  EXPECT_EQ(del.status, 204) << del.body;
  EXPECT_EQ(Client().Get("/scenes/" + a).status, 404);
}

// GET /scenes/{id}/footprints: GetSceneFootprints as GeoJSON in the scene
// CRS, the same features as the gRPC answer.
TEST_F(RestTest, SceneFootprintsAsGeoJsonLikeGrpc) {
  auto up = Client().Request(
      "POST",
      "/scenes?kind=city_model&crs=EPSG:7415&name=delft&file_name=delft.city."
      "json",
      ReadText(SharedData("ahn3-delft/delft_lod1.city.json")),
      {{"Content-Type", "application/json"}});
  ASSERT_EQ(up.status, 201) << up.body;
  const std::string id = J(up)["id"];
  const std::string href = "/scenes/" + id + "/footprints";
  auto scene = Client().Get("/scenes/" + id);
  ASSERT_EQ(scene.status, 200);
  bool linked = false;
  const Json scene_doc = J(scene);
  for (const auto& l : scene_doc["links"]) {
    linked |= l["rel"] == "footprints" && l["href"] == href &&
              l["type"] == "application/geo+json";
  }
  EXPECT_TRUE(linked) << scene.body;

  auto r = Client().Get(href);
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.Header("content-type"), "application/geo+json");
  const Json fc = J(r);
  EXPECT_EQ(fc["type"], "FeatureCollection");
  EXPECT_EQ(fc["crs"]["type"], "name");
  EXPECT_EQ(fc["crs"]["properties"]["name"], "urn:ogc:def:crs:EPSG::7415");
  EXPECT_EQ(fc["source"], "buildings");
  EXPECT_EQ(fc["truncated"], false);

  v1::GetSceneFootprintsRequest req;
  req.set_scene_id(id);
  v1::GetSceneFootprintsResponse grpc_answer;
  grpc::ClientContext ctx;
  ASSERT_TRUE(v1::SceneService::NewStub(daemon_->Channel())
                  ->GetSceneFootprints(&ctx, req, &grpc_answer)
                  .ok());
  ASSERT_GT(grpc_answer.feature_count(), 0);
  ASSERT_EQ(fc["features"].size(),
            static_cast<size_t>(grpc_answer.feature_count()));
  EXPECT_EQ(fc["numberReturned"], grpc_answer.feature_count());
  EXPECT_EQ(fc["numberMatched"], grpc_answer.total_feature_count());
  for (size_t i = 0; i < fc["features"].size(); ++i) {
    const Json& f = fc["features"][i];
    const auto& g = grpc_answer.footprints(static_cast<int>(i));
    EXPECT_EQ(f["type"], "Feature");
    EXPECT_EQ(f["properties"]["id"], g.id());
    EXPECT_EQ(f["properties"]["scene"], id);
    const Json& geom = f["geometry"];
    const Json& rings = geom["type"] == "Polygon" ? geom["coordinates"]
                                                  : geom["coordinates"][0];
    ASSERT_EQ(geom["type"],
              g.polygons_size() == 1 ? "Polygon" : "MultiPolygon");
    // Closed rings with the API's vertices.
    const Json& outer = rings[0];
    const auto& ring = g.polygons(0).rings(0);
    ASSERT_EQ(outer.size(), static_cast<size_t>(ring.x_size() + 1));
    EXPECT_EQ(outer.front(), outer.back());
    EXPECT_DOUBLE_EQ(outer[1][0].get<double>(), ring.x(1));
    EXPECT_DOUBLE_EQ(outer[1][1].get<double>(), ring.y(1));
  }

  auto five = Client().Get(href + "?limit=5&simplify=0.5");
  ASSERT_EQ(five.status, 200) << five.body;
  EXPECT_EQ(J(five)["features"].size(), 5u);
  EXPECT_EQ(J(five)["truncated"], true);
  EXPECT_EQ(J(five)["numberMatched"], grpc_answer.total_feature_count());

  const auto problem = [&](const std::string& path, int status) {
    auto p = Client().Request(path == href ? "POST" : "GET", path);
    EXPECT_EQ(p.status, status) << path << ": " << p.body;
    EXPECT_EQ(p.Header("content-type"), "application/problem+json") << path;
    return J(p);
  };
  EXPECT_EQ(problem("/scenes/scn-nope/footprints", 404)["reason"],
            "SCENE_NOT_FOUND");
  EXPECT_EQ(problem(href + "?limit=0", 400)["reason"], "BAD_QUERY");
  EXPECT_EQ(problem(href + "?limit=x", 400)["reason"], "BAD_QUERY");
  EXPECT_EQ(problem(href + "?simplify=far", 400)["reason"], "BAD_QUERY");
  // Past the server's cap: its field violation comes through.
  const Json cap = problem(href + "?limit=20001", 400);
  EXPECT_EQ(cap["violations"][0]["field"], "max_features") << cap;
  problem(href, 405);  // POST
}

TEST_F(RestTest, StaticFilesCorsAndTraversal) {
  auto html = Client().Get("/", {{"Accept", "text/html,*/*"}});
  ASSERT_EQ(html.status, 200);
  EXPECT_EQ(html.body, "<!doctype html><p>hi");
  EXPECT_EQ(html.Header("content-type"), "text/html; charset=utf-8");
  auto json = Client().Get("/?f=json", {{"Accept", "text/html"}});
  EXPECT_EQ(json.Header("content-type"), "application/json");
  auto js = Client().Get("/assets/app.js");
  EXPECT_EQ(js.status, 200);
  EXPECT_EQ(js.Header("content-type"), "text/javascript; charset=utf-8");
  for (const char* bad : {"/../secret.txt", "/%2e%2e/secret.txt",
                          "/assets/..%2f..%2fsecret.txt", "/.hidden"}) {
    auto r = Client().Get(bad);
    EXPECT_EQ(r.status, 404) << bad;
    EXPECT_EQ(r.body.find("outside"), std::string::npos) << bad;
  }
  auto cors = Client().Get("/conformance", {{"Origin", "https://gis.example"}});
  EXPECT_EQ(cors.Header("access-control-allow-origin"), "https://gis.example");
  auto other =
      Client().Get("/conformance", {{"Origin", "https://evil.example"}});
  EXPECT_EQ(other.Header("access-control-allow-origin"), "");
  auto pre = Client().Request("OPTIONS", "/jobs", "",
                              {{"Origin", "https://gis.example"},
                               {"Access-Control-Request-Method", "POST"}});
  EXPECT_EQ(pre.status, 204);
  EXPECT_NE(pre.Header("access-control-allow-headers").find("Authorization"),
            std::string::npos);
}

// Tokens and roles: the gateway forwards the bearer token, so the gRPC
// role table decides.
TEST(RestAuthTest, UnauthenticatedAndForbidden) {
  TempDir dir;
  const std::string tokens = dir.File("tokens");
  for (const auto& [who, secret] :
       {std::pair{"viewer-user viewer", "secret-of-the-viewer-0123"},
        std::pair{"op-user operator", "secret-of-the-operator-0123"}}) {
    ASSERT_EQ(std::system((std::string("printf '%s' '") + secret + "' | " +
                           VANTAGED_PATH + " hash-token --secret-stdin " + who +
                           " >> " + tokens + " 2>/dev/null")
                              .c_str()),
              0);
  }
  Daemon d(dir.File("data"),
           {"--tokens-file", tokens, "--http-listen", "127.0.0.1:0",
            "--http-port-file", dir.File("http.port")});
  d.set_credentials(grpc::InsecureChannelCredentials());
  // Health needs no token, so Start() works as is.
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  auto none = HttpClient(port).Get("/jobs");
  EXPECT_EQ(none.status, 401) << none.body;
  EXPECT_EQ(none.Header("content-type"), "application/problem+json");
  EXPECT_NE(none.Header("www-authenticate").find("Bearer"), std::string::npos);
  auto wrong = HttpClient(port, "not-a-token").Get("/jobs");
  EXPECT_EQ(wrong.status, 401);
  HttpClient viewer(port, "secret-of-the-viewer-0123");
  EXPECT_EQ(viewer.Get("/jobs").status, 200);
  EXPECT_EQ(viewer.Get("/processes").status, 200);
  auto up = viewer.Request("POST", "/scenes?kind=waypoints&crs=EPSG:7415",
                           ReadText(RepoFile(kWaypoints)),
                           {{"Content-Type", "text/csv"}});
  EXPECT_EQ(up.status, 403) << up.body;
  HttpClient op(port, "secret-of-the-operator-0123");
  auto ok = op.Request("POST", "/scenes?kind=waypoints&crs=EPSG:7415",
                       ReadText(RepoFile(kWaypoints)),
                       {{"Content-Type", "text/csv"}});
  EXPECT_EQ(ok.status, 201) << ok.body;
  // The audit log names the HTTP client, not the in-process channel.
  const std::string log = d.Log();
  EXPECT_NE(log.find("audit: peer=http:ipv4:127.0.0.1:"), std::string::npos);
  // Landing, conformance and the OpenAPI document need no token.
  EXPECT_EQ(HttpClient(port).Get("/conformance").status, 200);
  EXPECT_EQ(HttpClient(port).Get("/openapi.json").status, 200);
}

// The dashboard at / without --http-static-dir (server/http/static_dir.h):
// the build tree's dist/ for the built vantaged, an installed dashboard
// next to an installed copy, nothing with --http-static-dir ''.
TEST(RestDashboardTest, BuiltDashboardIsServedAtRootWithoutTheFlag) {
  if (!VANTAGE_DASHBOARD_BUILT) {
    GTEST_SKIP() << "the dashboard is not part of this build "
                    "(-DVANTAGE_DASHBOARD=OFF, or no Node.js >= 20.19: see "
                    "the configure warning, docs/dashboard.md)";
  }
  const std::string index = RepoFile("clients/dashboard/dist/index.html");
  ASSERT_TRUE(std::filesystem::is_regular_file(index))
      << "the dashboard target is built, but " << index << " is missing";
  TempDir dir;
  Daemon d(dir.File("data"), {"--http-listen", "127.0.0.1:0",
                              "--http-port-file", dir.File("http.port")});
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  auto html = HttpClient(port).Get("/", {{"Accept", "text/html"}});
  ASSERT_EQ(html.status, 200) << html.body;
  EXPECT_EQ(html.Header("content-type"), "text/html; charset=utf-8");
  EXPECT_EQ(html.body, ReadText(index));
  // The API stays JSON on the same port.
  EXPECT_EQ(HttpClient(port).Get("/").Header("content-type"),
            "application/json");
  EXPECT_NE(d.Log().find("dashboard from " +
                         std::filesystem::path(index).parent_path().string() +
                         " (build tree)"),
            std::string::npos)
      << d.Log();
}

TEST(RestDashboardTest, InstalledCopyFindsItsShareDirAndEmptyFlagServesNone) {
  // An install layout: PREFIX/bin/vantaged (a hard link, else a copy, so
  // that /proc/self/exe is the installed path) and
  // PREFIX/share/vantage/dashboard with an index.html of its own.
  TempDir dir;
  namespace fs = std::filesystem;
  const fs::path prefix = fs::path(dir.path()) / "prefix";
  fs::create_directories(prefix / "bin");
  fs::create_directories(prefix / "share/vantage/dashboard");
  std::ofstream(prefix / "share/vantage/dashboard/index.html")
      << "<!doctype html><title>installed</title>";
  const fs::path exe = prefix / "bin/vantaged";
  std::error_code ec;
  fs::create_hard_link(VANTAGED_PATH, exe, ec);
  if (ec) fs::copy_file(VANTAGED_PATH, exe, ec);
  ASSERT_FALSE(ec) << ec.message();
  {
    Daemon d(dir.File("data"), {"--http-listen", "127.0.0.1:0",
                                "--http-port-file", dir.File("http.port")});
    d.set_binary(exe.string());
    ASSERT_TRUE(d.Start()) << d.Log();
    auto html = HttpClient(ReadPort(dir.File("http.port")))
                    .Get("/", {{"Accept", "text/html"}});
    EXPECT_EQ(html.status, 200);
    EXPECT_EQ(html.body, "<!doctype html><title>installed</title>");
    EXPECT_NE(d.Log().find("(installed)"), std::string::npos) << d.Log();
  }
  // --http-static-dir '': no files at all, even with one installed.
  fs::remove(dir.File("http.port"));
  Daemon d(dir.File("data2"),
           {"--http-listen", "127.0.0.1:0", "--http-port-file",
            dir.File("http.port"), "--http-static-dir", ""});
  d.set_binary(exe.string());
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  auto landing = HttpClient(port).Get("/", {{"Accept", "text/html"}});
  EXPECT_EQ(landing.status, 200);
  EXPECT_EQ(landing.Header("content-type"), "application/json");
  EXPECT_EQ(HttpClient(port).Get("/index.html").status, 404);
  EXPECT_NE(d.Log().find("no dashboard (--http-static-dir '')"),
            std::string::npos)
      << d.Log();
}

// Hostile clients: nothing they do holds a thread, memory or the server.
TEST(RestHostileTest, StalledHugeAndCutRequestsEnd) {
  TempDir dir;
  Daemon d(dir.File("data"),
           {"--http-listen", "127.0.0.1:0", "--http-port-file",
            dir.File("http.port"), "--http-header-timeout-seconds", "1",
            "--upload-idle-seconds", "1"});
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  const auto t0 = std::chrono::steady_clock::now();
  // Slowloris: many connections trickling a header never finished.
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < 50; ++i) {
    slow.push_back(std::make_unique<RawConnection>(port));
    ASSERT_TRUE(slow.back()->connected());
    slow.back()->Send("GET /jobs HTTP/1.1\r\nHost: x\r\n");
  }
  // Meanwhile the server answers others.
  EXPECT_EQ(HttpClient(port).Get("/conformance").status, 200);
  for (auto& c : slow) {
    c->Send("X-Slow: 1\r\n");
  }
  for (auto& c : slow) {
    bool closed = false;
    c->ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_TRUE(closed);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(8));

  // A huge Content-Length on a JSON route: 413 at once, nothing read.
  {
    RawConnection c(port);
    c.Send(
        "POST /processes/route/execution HTTP/1.1\r\nHost: x\r\n"
        "Content-Type: application/json\r\nContent-Length: "
        "99999999999999\r\n\r\n{");
    bool closed = false;
    const std::string got = c.ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_NE(got.find("413"), std::string::npos) << got;
    EXPECT_TRUE(closed);
  }
  // A body over the limit sent whole, as most clients do before they read:
  // the server answers 413 from the Content-Length and then drains what
  // comes (lingering close), so the send never meets an RST and the answer
  // is there to read. Without the drain some rounds failed their send
  // (2 of 20 here), and a client that stops at a failed send (CI's did)
  // saw no answer at all.
  for (int round = 0; round < 20; ++round) {
    RawConnection c(port);
    const std::string body(2 << 20, ' ');
    EXPECT_TRUE(
        c.Send("POST /processes/route/execution HTTP/1.1\r\nHost: x\r\n"
               "Content-Type: application/json\r\nContent-Length: " +
               std::to_string(body.size()) + "\r\n\r\n" + body))
        << "round " << round;
    bool closed = false;
    const std::string got = c.ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_EQ(got.rfind("HTTP/1.1 413", 0), 0u) << "round " << round;
    EXPECT_TRUE(closed);
  }
  // A huge header: 431.
  {
    RawConnection c(port);
    c.Send("GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(64 << 10, 'a') +
           "\r\n\r\n");
    bool closed = false;
    const std::string got = c.ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_NE(got.find("431"), std::string::npos) << got.substr(0, 200);
  }
  // An upload announcing more than the server accepts: 413.
  {
    RawConnection c(port);
    c.Send(
        "POST /scenes?kind=waypoints&crs=EPSG:7415 HTTP/1.1\r\nHost: x\r\n"
        "Content-Length: 99999999999999\r\n\r\n0,0,0\n");
    bool closed = false;
    const std::string got = c.ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_NE(got.find("413"), std::string::npos) << got;
  }
  // An upload cut off mid-body, and one that stalls: nothing stored.
  {
    RawConnection c(port);
    c.Send(
        "POST /scenes?kind=waypoints&crs=EPSG:7415 HTTP/1.1\r\nHost: x\r\n"
        "Content-Length: 1000\r\n\r\n84900,447500,10\n");
    c.Close();
    RawConnection s(port);
    s.Send(
        "POST /scenes?kind=waypoints&crs=EPSG:7415 HTTP/1.1\r\nHost: x\r\n"
        "Content-Length: 1000\r\n\r\n84900,447500,10\n");
    bool closed = false;
    const std::string got = s.ReadAll(std::chrono::seconds(8), &closed);
    EXPECT_TRUE(closed);
    EXPECT_EQ(got.find("201"), std::string::npos) << got;
  }
  // An SSE stream whose client vanishes mid-stream and a malformed
  // request line.
  {
    RawConnection c(port);
    c.Send("BLAH\r\n\r\n");
    bool closed = false;
    const std::string got = c.ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_NE(got.find("400"), std::string::npos) << got;
  }
  auto scenes = HttpClient(port).Get("/scenes");
  ASSERT_EQ(scenes.status, 200);
  EXPECT_TRUE(J(scenes)["scenes"].empty()) << scenes.body;
  EXPECT_TRUE(d.Healthy());
  EXPECT_EQ(d.Terminate(), 0) << d.Log();
}

// How many responses (status lines) `raw` holds.
size_t StatusLines(const std::string& raw) {
  size_t n = 0;
  for (size_t at = raw.find("HTTP/1.1 "); at != std::string::npos;
       at = raw.find("HTTP/1.1 ", at + 1)) {
    ++n;
  }
  return n;
}

// vantaged's resident memory, KiB (/proc/PID/status VmRSS).
int64_t RssKib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

// Request smuggling and malformed framing (RFC 9112 sections 6.1 and 6.3):
// every message whose body length two parsers could read differently is
// refused with 400 (501 for a coding we do not implement) before any
// handler runs, and the connection closes, so no byte of its body is ever
// taken for a second request.
TEST(RestHostileTest, AmbiguousFramingIsRefusedBeforeAnyHandler) {
  TempDir dir;
  Daemon d(dir.File("data"),
           {"--http-listen", "127.0.0.1:0", "--http-port-file",
            dir.File("http.port"), "--workers", "0"});
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  const std::string exec =
      "POST /processes/route/execution HTTP/1.1\r\nHost: x\r\n"
      "Content-Type: application/json\r\n";
  const std::string upload =
      "POST /scenes?kind=waypoints&crs=EPSG:7415 HTTP/1.1\r\nHost: x\r\n";
  // Each would smuggle this request if its body were misread.
  const std::string smuggled = "GET /jobs HTTP/1.1\r\nHost: x\r\n\r\n";
  const struct {
    const char* what;
    std::string request;
    const char* status;
  } cases[] = {
      {"Content-Length then Transfer-Encoding",
       exec +
           "Content-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n" +
           smuggled,
       "400"},
      {"Transfer-Encoding then Content-Length",
       exec +
           "Transfer-Encoding: chunked\r\nContent-Length: 5\r\n\r\n0\r\n\r\n" +
           smuggled,
       "400"},
      {"two different Content-Lengths",
       exec + "Content-Length: 2\r\nContent-Length: 40\r\n\r\n{}" + smuggled,
       "400"},
      {"two Transfer-Encodings",
       exec +
           "Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n\r\n"
           "0\r\n\r\n" +
           smuggled,
       "400"},
      {"final coding not chunked",
       exec + "Transfer-Encoding: gzip\r\n\r\n" + smuggled, "400"},
      {"chunked, then gzip",
       exec + "Transfer-Encoding: chunked, gzip\r\n\r\n" + smuggled, "400"},
      {"gzip, then chunked",
       exec + "Transfer-Encoding: gzip, chunked\r\n\r\n0\r\n\r\n" + smuggled,
       "501"},
      {"Transfer-Encoding in HTTP/1.0",
       "POST /processes/route/execution HTTP/1.0\r\nHost: x\r\n"
       "Transfer-Encoding: chunked\r\n\r\n0\r\n\r\n" +
           smuggled,
       "400"},
      {"on an upload route",
       upload + "Transfer-Encoding: gzip\r\n\r\n" + smuggled, "400"},
      // Chunk sizes past 64 bits: 2^64 + 1, and 21 hex digits.
      {"chunk size 2^64+1",
       exec + "Transfer-Encoding: chunked\r\n\r\n10000000000000001\r\nx",
       "400"},
      {"chunk size of 21 digits",
       exec + "Transfer-Encoding: chunked\r\n\r\n" + std::string(21, 'f') +
           "\r\nx",
       "400"},
      {"upload chunk size 2^64+1",
       upload + "Transfer-Encoding: chunked\r\n\r\n10000000000000001\r\nx",
       "400"},
      {"a chunk longer than its size",
       exec + "Transfer-Encoding: chunked\r\n\r\n2\r\n{}}}\r\n0\r\n\r\n",
       "400"},
  };
  for (const auto& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    RawConnection conn(port);
    ASSERT_TRUE(conn.connected());
    conn.Send(c.request);
    bool closed = false;
    const std::string got = conn.ReadAll(std::chrono::seconds(5), &closed);
    EXPECT_EQ(got.substr(0, 12), std::string("HTTP/1.1 ") + c.status)
        << c.what << ": " << got.substr(0, 300);
    EXPECT_NE(got.find("application/problem+json"), std::string::npos)
        << c.what;
    EXPECT_EQ(StatusLines(got), 1u) << c.what << ": a second response\n" << got;
    EXPECT_TRUE(closed) << c.what;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(4))
        << c.what;
  }
  // Nothing reached a handler: no job, no scene, and the server serves.
  EXPECT_TRUE(J(HttpClient(port).Get("/jobs"))["jobs"].empty());
  EXPECT_TRUE(J(HttpClient(port).Get("/scenes"))["scenes"].empty());
  EXPECT_TRUE(d.Healthy());
  EXPECT_EQ(d.Terminate(), 0) << d.Log();
}

// The header limit to the byte, an endless body, and 10,000 pipelined
// requests on one connection.
TEST(RestHostileTest, HeaderLimitEndlessBodyAndTenThousandPipelined) {
  TempDir dir;
  Daemon d(dir.File("data"),
           {"--http-listen", "127.0.0.1:0", "--http-port-file",
            dir.File("http.port"), "--workers", "0"});
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  // A 16 KiB header limit (HttpLimits::max_header_bytes): a header of
  // 16,384 bytes passes, one of 17 KiB is 431 (Beast counts the request
  // line and the fields a little apart: a few dozen bytes of slack).
  const auto with_header_of = [&](size_t total) {
    const std::string head =
        "GET /conformance HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
        "X-Pad: ";
    const std::string tail = "\r\n\r\n";
    RawConnection c(port);
    c.Send(head + std::string(total - head.size() - tail.size(), 'a') + tail);
    bool closed = false;
    return c.ReadAll(std::chrono::seconds(5), &closed).substr(0, 12);
  };
  EXPECT_EQ(with_header_of(16 << 10), "HTTP/1.1 200");
  EXPECT_EQ(with_header_of(17 << 10), "HTTP/1.1 431");

  // A chunked body that never ends, on a JSON route: 413 once 1 MiB came,
  // then the server stops taking bytes (at most its lingering close), so
  // the sender fails within seconds.
  {
    RawConnection c(port);
    c.Send(
        "POST /processes/route/execution HTTP/1.1\r\nHost: x\r\n"
        "Content-Type: application/json\r\n"
        "Transfer-Encoding: chunked\r\n\r\n");
    std::atomic<bool> stop{false};
    std::chrono::steady_clock::duration sent_for{};
    std::thread sender([&] {
      const std::string chunk = "1000\r\n" + std::string(4096, 'a') + "\r\n";
      const auto t0 = std::chrono::steady_clock::now();
      while (!stop.load() && c.Send(chunk)) {
        if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(20)) {
          break;
        }
      }
      sent_for = std::chrono::steady_clock::now() - t0;
    });
    bool closed = false;
    const std::string got = c.ReadAll(std::chrono::seconds(10), &closed);
    stop = true;
    sender.join();
    EXPECT_EQ(got.substr(0, 12), "HTTP/1.1 413") << got.substr(0, 300);
    EXPECT_TRUE(closed);
    EXPECT_LT(sent_for, std::chrono::seconds(10));
  }

  // 10,000 tiny requests pipelined on one connection: all answered, in
  // order, one at a time (the next is read once the previous answer is
  // written), while another client is served.
  {
    constexpr int kRequests = 10'000;
    RawConnection c(port);
    std::thread sender([&] {
      std::string all;
      for (int i = 0; i < kRequests; ++i) {
        all += "GET /conformance HTTP/1.1\r\nHost: x\r\n\r\n";
      }
      c.Send(all);
    });
    const auto t0 = std::chrono::steady_clock::now();
    size_t answered = 0;
    std::string tail;
    bool other_served = false;
    while (answered < kRequests &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      bool closed = false;
      std::string got =
          tail + c.ReadAll(std::chrono::milliseconds(200), &closed);
      answered += StatusLines(got);
      tail = got.size() > 8 ? got.substr(got.size() - 8) : got;
      if (!other_served) {
        other_served = HttpClient(port).Get("/conformance").status == 200;
      }
      if (closed) break;
    }
    sender.join();
    EXPECT_EQ(answered, static_cast<size_t>(kRequests));
    EXPECT_TRUE(other_served);
    std::cout << "10,000 pipelined requests answered in "
              << std::chrono::duration<double>(
                     std::chrono::steady_clock::now() - t0)
                     .count()
              << " s\n";
  }
  EXPECT_TRUE(d.Healthy());
  EXPECT_EQ(d.Terminate(), 0) << d.Log();
}

// Clients that never read what they asked for: replies, downloads and an
// event stream. Each holds one piece of a response at most and is dropped
// once a piece waits longer than --http-write-timeout-seconds; others are
// served meanwhile, and memory does not grow with what was asked for.
TEST(RestHostileTest, ClientsThatNeverReadAreDropped) {
  TempDir dir;
  Daemon d(dir.File("data"),
           {"--http-listen", "127.0.0.1:0", "--http-port-file",
            dir.File("http.port"), "--http-write-timeout-seconds", "1",
            "--upload-idle-seconds", "1", "--workers", "1"});
  ASSERT_TRUE(d.Start()) << d.Log();
  const int port = ReadPort(dir.File("http.port"));
  HttpClient client(port);
  auto up = client.Request(
      "POST", "/scenes?kind=waypoints&crs=EPSG:7415&name=roof.csv",
      ReadText(RepoFile(kWaypoints)), {{"Content-Type", "text/csv"}});
  ASSERT_EQ(up.status, 201) << up.body;
  const std::string scene = J(up)["id"];
  auto ex = client.Request("POST", "/processes/route/execution",
                           RouteBody(scene, 0.5));
  ASSERT_EQ(ex.status, 201) << ex.body;
  const std::string job = J(ex)["jobID"];
  for (int i = 0;
       i < 600 && J(client.Get("/jobs/" + job))["status"] != "successful";
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const size_t plan_bytes =
      client.Get("/jobs/" + job + "/missions/0?f=qgc-plan").body.size();
  const size_t api_bytes = client.Get("/openapi.json").body.size();
  ASSERT_GT(plan_bytes, 100'000u);
  ASSERT_GT(api_bytes, 10'000u);
  const int64_t rss_before = RssKib(d.pid());

  // Far more than the socket buffers hold (a 4 KiB receive buffer, the
  // server's send buffer at most 4 MiB): 16 MiB of downloads and of
  // replies, pipelined and never read.
  const auto pipelined = [](const std::string& target, size_t n) {
    std::string all;
    for (size_t i = 0; i < n; ++i) {
      all += "GET " + target + " HTTP/1.1\r\nHost: x\r\n\r\n";
    }
    return all;
  };
  const size_t n_plans = (16u << 20) / plan_bytes + 1;
  const size_t n_apis = (16u << 20) / api_bytes + 1;
  RawConnection downloads(port, 4096);
  RawConnection replies(port, 4096);
  RawConnection events(port, 4096);
  downloads.Send(pipelined("/jobs/" + job + "/missions/0?f=qgc-plan", n_plans));
  replies.Send(pipelined("/openapi.json", n_apis));
  // And an event stream of a running job, never read.
  auto ex2 = client.Request("POST", "/processes/route/execution",
                            RouteBody(scene, 1.0));
  ASSERT_EQ(ex2.status, 201) << ex2.body;
  const std::string job2 = J(ex2)["jobID"];
  events.Send(
      "GET /jobs/" + job2 +
      "/events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n");
  // Others are served at once meanwhile.
  for (int i = 0; i < 10; ++i) {
    auto r =
        client.Request("GET", "/conformance", "", {}, std::chrono::seconds(2));
    EXPECT_EQ(r.status, 200) << r.error;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const int64_t rss_during = RssKib(d.pid());
  // Past the write timeout: both stalled connections were dropped; what
  // the kernel had buffered is all they get.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  for (auto* c : {&downloads, &replies}) {
    bool closed = false;
    const std::string got = c->ReadAll(std::chrono::seconds(10), &closed);
    EXPECT_TRUE(closed);
    EXPECT_LT(got.size(), size_t{12} << 20);
    EXPECT_GT(got.size(), 0u);
  }
  // The event stream ends with its job, and the idle connection is closed
  // after --upload-idle-seconds; its events were all written.
  for (int i = 0;
       i < 600 && J(client.Get("/jobs/" + job2))["status"] != "successful";
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  {
    bool closed = false;
    const std::string got = events.ReadAll(std::chrono::seconds(3), &closed);
    EXPECT_TRUE(closed);
    EXPECT_NE(got.find("JOB_STATE_SUCCEEDED"), std::string::npos) << got;
  }
  // 16 MiB asked for twice over did not come to sit in the server.
  EXPECT_LT(rss_during - rss_before, 16 << 10)
      << "RSS " << rss_before << " -> " << rss_during << " KiB";
  std::cout << "vantaged RSS " << rss_before << " KiB before, " << rss_during
            << " KiB with 32 MiB of unread responses asked for\n";
  EXPECT_TRUE(d.Healthy());
  EXPECT_EQ(d.Terminate(), 0) << d.Log();
}

}  // namespace
}  // namespace vantage::testing
