// End-to-end tests against a real vantaged on 127.0.0.1 with a real SQLite
// file in a temp dir.

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "core/geo/crs_transformer.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "storage/sqlite/sqlite_store.h"
#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

class ServiceTest : public DaemonTest {
 protected:
  std::string UploadDemo() {
    v1::Scene scene;
    const auto st = client_->Upload(
        ReadFile(RepoFile("data/demo/delft_roof_waypoints.csv")),
        v1::SCENE_KIND_WAYPOINTS, "EPSG:7415", "delft.csv", &scene);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return scene.id();
  }
  std::string UploadRandom(int n, uint64_t seed) {
    v1::Scene scene;
    const auto st =
        client_->Upload(RandomWaypointsCsv(n, seed), v1::SCENE_KIND_WAYPOINTS,
                        "EPSG:28992", "random.csv", &scene);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return scene.id();
  }
  // A route job that keeps running for `seconds` (time budget, no
  // iteration limit).
  static v1::RouteParams Long(double seconds) {
    v1::RouteParams p;
    p.set_time_budget_s(seconds);
    p.set_max_iterations(1'000'000'000);
    p.set_seed(11);
    return p;
  }
  v1::Job WaitRunning(const std::string& id) {
    v1::Job job;
    EXPECT_TRUE(client_->WaitFor(
        id,
        [](const v1::Job& j) {
          return j.state() == v1::JOB_STATE_RUNNING && j.has_progress();
        },
        std::chrono::seconds(20), &job));
    return job;
  }
  v1::Job WaitDone(const std::string& id,
                   std::chrono::seconds timeout = std::chrono::seconds(60)) {
    v1::Job job;
    EXPECT_TRUE(client_->WaitFor(
        id,
        [](const v1::Job& j) { return j.state() >= v1::JOB_STATE_SUCCEEDED; },
        timeout, &job))
        << "job " << id << " state " << v1::JobState_Name(job.state());
    return job;
  }
};

TEST_F(ServiceTest, UploadSubmitWatchExport) {
  StartDaemon();
  const std::string scene = UploadDemo();
  ASSERT_FALSE(scene.empty());
  v1::RouteParams p;
  v1::Vec3* t = p.add_takeoff();
  t->set_x(84900);
  t->set_y(447500);
  t->set_z(0);
  p.set_max_iterations(2000);
  const std::string id = client_->SubmitRoute(scene, p);
  ASSERT_FALSE(id.empty());

  std::vector<v1::JobEvent> events;
  ASSERT_TRUE(client_->Watch(id, 0, &events).ok());
  ASSERT_GE(events.size(), 4u);
  for (size_t i = 0; i < events.size(); ++i)
    EXPECT_EQ(events[i].seq(), static_cast<int64_t>(i + 1));
  EXPECT_EQ(events.front().state().state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(events.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  bool saw_progress = false, saw_result = false, saw_intermediate = false;
  for (const auto& e : events) {
    saw_progress |= e.has_progress();
    saw_result |= e.has_result();
    saw_intermediate |= e.has_intermediate();
  }
  EXPECT_TRUE(saw_progress && saw_result && saw_intermediate);

  v1::Mission m;
  ASSERT_TRUE(client_->GetMission(id, 0, &m).ok());
  // Takeoff, the climb above it, 160 photos, back above takeoff, landing.
  ASSERT_EQ(m.waypoints_size(), 164);
  EXPECT_EQ(m.waypoints(0).role(), v1::WAYPOINT_ROLE_TAKEOFF);
  EXPECT_EQ(m.waypoints(1).role(), v1::WAYPOINT_ROLE_TRANSIT);
  EXPECT_EQ(m.waypoints(162).role(), v1::WAYPOINT_ROLE_TRANSIT);
  EXPECT_EQ(m.waypoints(163).role(), v1::WAYPOINT_ROLE_RETURN);
  std::set<int> seen;
  for (int i = 2; i <= 161; ++i) {
    EXPECT_EQ(m.waypoints(i).role(), v1::WAYPOINT_ROLE_SURVEY);
    EXPECT_TRUE(seen.insert(m.waypoints(i).source_index()).second);
    EXPECT_TRUE(m.waypoints(i).has_geodetic());
    EXPECT_NEAR(m.waypoints(i).latitude_deg(), 52.01, 0.02);  // Delft
  }
  EXPECT_EQ(seen.size(), 160u);
  // Independent length check from the mission's own coordinates.
  double len = 0;
  for (int i = 1; i < m.waypoints_size(); ++i) {
    const auto& a = m.waypoints(i - 1).position();
    const auto& b = m.waypoints(i).position();
    len += std::sqrt((a.x() - b.x()) * (a.x() - b.x()) +
                     (a.y() - b.y()) * (a.y() - b.y()) +
                     (a.z() - b.z()) * (a.z() - b.z()));
  }
  EXPECT_NEAR(len, m.length_m(), 1e-6);

  std::string json, csv, filename;
  ASSERT_TRUE(
      client_->Export(id, v1::MISSION_FORMAT_UNSPECIFIED, &json, &filename)
          .ok());
  EXPECT_THAT(json, HasSubstr("\"format\": \"vantage.mission.v1\""));
  // Issue 8 names files JOB.uavK[.partN].ext (was JOB-uavK.ext).
  EXPECT_EQ(filename, id + ".uav0.json");
  ASSERT_TRUE(client_->Export(id, v1::MISSION_FORMAT_CSV, &csv).ok());
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 165);
  std::string bad;
  EXPECT_EQ(client_->Export(id, static_cast<v1::MissionFormat>(77), &bad)
                .error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::Mission none;
  EXPECT_EQ(client_->GetMission(id, 1, &none).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(client_->GetMission("job-nope", 0, &none).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceTest,
       KillNineWhileRunningThenRestartCompletesTheJobAndLosesNothing) {
  StartDaemon({"--lease-seconds", "1"});
  const std::string scene = UploadDemo();
  const std::string other = UploadRandom(1500, 3);
  // One job that finished before the crash...
  const std::string done_id = client_->SubmitRoute(scene, v1::RouteParams());
  WaitDone(done_id);
  // ...and one that is running when it happens.
  v1::RouteParams p = Long(6);
  v1::Vec3* t = p.add_takeoff();
  t->set_x(84950);
  t->set_y(447400);
  t->set_z(1.25);
  p.set_return_to_takeoff(false);
  p.set_seed(1234567);
  const std::string id = client_->SubmitRoute(other, p);
  ASSERT_FALSE(id.empty());
  v1::Job submitted;
  ASSERT_TRUE(client_->GetJob(id, &submitted).ok());
  const std::string params_at_submit = submitted.route().SerializeAsString();
  const v1::Job running = WaitRunning(id);
  ASSERT_EQ(running.state(), v1::JOB_STATE_RUNNING);
  std::vector<v1::JobEvent> before;
  ASSERT_TRUE(client_->Watch(id, 0, &before, running.last_event_seq()).ok());

  daemon_->Kill();
  ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
  client_ = std::make_unique<Client>(daemon_->Channel());

  const v1::Job job = WaitDone(id);
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error();
  EXPECT_EQ(job.attempt(), 2);
  // The re-run read the params exactly as they were submitted.
  EXPECT_EQ(job.route().SerializeAsString(), params_at_submit);
  EXPECT_EQ(job.route().seed(), 1234567u);
  EXPECT_FALSE(job.result().route().closed());

  // Every event from before the crash is still there, unchanged.
  std::vector<v1::JobEvent> after;
  ASSERT_TRUE(client_->Watch(id, 0, &after).ok());
  ASSERT_GT(after.size(), before.size());
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(after[i].SerializeAsString(), before[i].SerializeAsString())
        << "event " << i + 1;
  }
  bool requeued = false;
  for (const auto& e : after) {
    requeued |= e.has_state() && e.state().state() == v1::JOB_STATE_QUEUED &&
                e.state().attempt() == 1;
  }
  EXPECT_TRUE(requeued);
  // Scenes and the other job survived.
  v1::Scene s;
  grpc::ClientContext ctx;
  v1::GetSceneRequest req;
  req.set_scene_id(scene);
  EXPECT_TRUE(client_->scenes().GetScene(&ctx, req, &s).ok());
  v1::Job done;
  ASSERT_TRUE(client_->GetJob(done_id, &done).ok());
  EXPECT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED);
  v1::Mission m;
  EXPECT_TRUE(client_->GetMission(done_id, 0, &m).ok());
}

TEST_F(ServiceTest, CancelARunningJobEndsItWithinASecond) {
  StartDaemon();
  const std::string scene = UploadRandom(3000, 5);
  const std::string id = client_->SubmitRoute(scene, Long(60));
  WaitRunning(id);
  const auto t0 = Clock::now();
  v1::Job job;
  ASSERT_TRUE(client_->Cancel(id, &job).ok());
  ASSERT_TRUE(client_->WaitFor(
      id, [](const v1::Job& j) { return j.state() == v1::JOB_STATE_CANCELLED; },
      std::chrono::seconds(5), &job));
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_LT(secs, 1.0);
  EXPECT_EQ(job.error(), "cancelled by request");
  EXPECT_EQ(client_->Cancel(id, &job).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  v1::Mission m;
  EXPECT_EQ(client_->GetMission(id, 0, &m).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

TEST_F(ServiceTest, CancelAQueuedJobAtOnce) {
  StartDaemon({"--workers", "0"});
  const std::string id = client_->SubmitRoute(UploadDemo(), v1::RouteParams());
  v1::Job job;
  ASSERT_TRUE(client_->Cancel(id, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
}

TEST_F(ServiceTest, IdempotentSubmitReturnsTheSameJob) {
  StartDaemon({"--workers", "0"});
  const std::string scene = UploadDemo();
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_ROUTE);
  req.add_scene_ids(scene);
  req.set_idempotency_key("gis-batch-42");
  v1::SubmitJobResponse a, b;
  ASSERT_TRUE(client_->Submit(req, &a).ok());
  ASSERT_TRUE(client_->Submit(req, &b).ok());
  EXPECT_TRUE(a.created());
  EXPECT_FALSE(b.created());
  EXPECT_EQ(a.job().id(), b.job().id());
  // The same key with a different request is refused, naming the first job.
  req.mutable_route()->set_seed(99);
  v1::SubmitJobResponse c;
  const grpc::Status st = client_->Submit(req, &c);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_THAT(st.error_message(), HasSubstr(a.job().id()));
  EXPECT_EQ(DetailsOf(st).reason, "IDEMPOTENCY_KEY_REUSED");
}

TEST_F(ServiceTest, SubmitValidatesItsRequest) {
  StartDaemon({"--workers", "0"});
  const std::string scene = UploadDemo();
  v1::SubmitJobRequest req;
  v1::SubmitJobResponse resp;
  EXPECT_EQ(client_->Submit(req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  req.set_type(v1::JOB_TYPE_ROUTE);
  EXPECT_EQ(client_->Submit(req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  req.add_scene_ids("scn-missing");
  EXPECT_EQ(client_->Submit(req, &resp).error_code(),
            grpc::StatusCode::NOT_FOUND);
  req.set_scene_ids(0, scene);
  req.mutable_route()->set_time_budget_s(-1);
  req.mutable_route()->add_takeoff()->set_z(
      std::numeric_limits<double>::infinity());
  const auto st = client_->Submit(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("time_budget_s"));
  // Every bad field as a google.rpc.BadRequest field violation.
  const ErrorDetails d = DetailsOf(st);
  ASSERT_EQ(d.field_violations.size(), 2u);
  EXPECT_EQ(d.field_violations[0].first, "takeoff[0]");
  EXPECT_EQ(d.field_violations[1].first, "time_budget_s");
  // A repair job's params on a route job.
  req.clear_route();
  req.mutable_repair()->set_gsd_m(0.01);
  EXPECT_EQ(client_->Submit(req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  // An unknown job type.
  req.set_type(static_cast<v1::JobType>(42));
  const auto unknown = client_->Submit(req, &resp);
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(unknown.error_message(), HasSubstr("JOB_TYPE_REPAIR"));
}

TEST_F(ServiceTest, WatchResumedFromASequenceNumberReplaysTheMissedEvents) {
  StartDaemon();
  const std::string id = client_->SubmitRoute(UploadDemo(), v1::RouteParams());
  std::vector<v1::JobEvent> first;
  ASSERT_TRUE(client_->Watch(id, 0, &first, 3).ok());  // then "disconnect"
  ASSERT_EQ(first.size(), 3u);
  std::vector<v1::JobEvent> rest;
  ASSERT_TRUE(client_->Watch(id, first.back().seq(), &rest).ok());
  std::vector<v1::JobEvent> all;
  ASSERT_TRUE(client_->Watch(id, 0, &all).ok());
  ASSERT_EQ(first.size() + rest.size(), all.size());
  for (size_t i = 0; i < rest.size(); ++i) {
    EXPECT_EQ(rest[i].SerializeAsString(), all[i + 3].SerializeAsString());
  }
  EXPECT_EQ(all.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  std::vector<v1::JobEvent> none;
  EXPECT_EQ(client_->Watch("job-unknown", 0, &none).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceTest, BadUploadsAreRejectedAndTheServerStaysHealthy) {
  StartDaemon({"--max-upload-mb", "1"});
  v1::Scene scene;
  // Unparsable CSV: INVALID_ARGUMENT that says where.
  auto st =
      client_->Upload("x,y,z\n1,2,3\n4,five,6\n", v1::SCENE_KIND_WAYPOINTS,
                      "EPSG:28992", "bad.csv", &scene);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("line 3"));
  // Binary garbage with a CSV name.
  st = client_->Upload(std::string("\x00\x01\x02\xff", 4),
                       v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "g.csv", &scene);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // Unknown CRS and missing kind.
  st = client_->Upload("x,y,z\n1,2,3\n", v1::SCENE_KIND_WAYPOINTS,
                       "EPSG:999999", "a.csv", &scene);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  st = client_->Upload("x,y,z\n1,2,3\n", v1::SCENE_KIND_UNSPECIFIED,
                       "EPSG:28992", "a.csv", &scene);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // Wrong format for the kind.
  st = client_->Upload("x,y,z\n1,2,3\n", v1::SCENE_KIND_WAYPOINTS, "EPSG:28992",
                       "a.las", &scene);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // Empty payload.
  st = client_->Upload("", v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "a.csv",
                       &scene);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // Over the scene limit (1 MiB here) in legal chunks.
  st = client_->Upload(std::string(1536 * 1024, '1'), v1::SCENE_KIND_WAYPOINTS,
                       "EPSG:28992", "big.csv", &scene, 256 * 1024);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  {
    // Chunk before metadata; out-of-order chunk; oversized chunk.
    grpc::ClientContext ctx;
    auto w = client_->scenes().UploadScene(&ctx, &scene);
    v1::UploadSceneRequest c;
    c.mutable_chunk()->set_offset(0);
    c.mutable_chunk()->set_data("x,y,z\n");
    w->Write(c);
    w->WritesDone();
    EXPECT_EQ(w->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  {
    grpc::ClientContext ctx;
    auto w = client_->scenes().UploadScene(&ctx, &scene);
    v1::UploadSceneRequest md;
    md.mutable_metadata()->set_kind(v1::SCENE_KIND_WAYPOINTS);
    md.mutable_metadata()->set_crs("EPSG:28992");
    w->Write(md);
    v1::UploadSceneRequest c;
    c.mutable_chunk()->set_offset(10);
    c.mutable_chunk()->set_data("x,y,z\n");
    w->Write(c);
    w->WritesDone();
    const auto s = w->Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(s.error_message(), HasSubstr("out of order"));
  }
  {
    grpc::ClientContext ctx;
    auto w = client_->scenes().UploadScene(&ctx, &scene);
    v1::UploadSceneRequest md;
    md.mutable_metadata()->set_kind(v1::SCENE_KIND_WAYPOINTS);
    md.mutable_metadata()->set_crs("EPSG:28992");
    w->Write(md);
    v1::UploadSceneRequest c;
    c.mutable_chunk()->set_offset(0);
    c.mutable_chunk()->set_data(std::string(2 << 20, 'x'));
    w->Write(c);
    w->WritesDone();
    EXPECT_EQ(w->Finish().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  }
  EXPECT_TRUE(daemon_->Healthy());
  // Nothing half-written was kept, and a good upload still works.
  v1::ListScenesResponse list;
  {
    grpc::ClientContext ctx;
    ASSERT_TRUE(client_->scenes()
                    .ListScenes(&ctx, v1::ListScenesRequest(), &list)
                    .ok());
  }
  EXPECT_EQ(list.scenes_size(), 0);
  EXPECT_TRUE(std::filesystem::is_empty(dir_.File("data") + "/tmp"));
  EXPECT_TRUE(std::filesystem::is_empty(dir_.File("data") + "/blobs"));
  ASSERT_FALSE(UploadDemo().empty());
}

TEST_F(ServiceTest, UploadsAndDescribesRealLidarCityModelsAndMeshes) {
  StartDaemon({"--workers", "0"});
  v1::Scene las, city, seq, mesh;
  auto st = client_->Upload(
      ReadFile(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las")),
      v1::SCENE_KIND_POINT_CLOUD, "EPSG:7415", "ahn3.las", &las, 1 << 20);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(las.format(), "las");
  EXPECT_EQ(las.stats().element_count(), 99005);
  EXPECT_EQ(las.stats().counts().at("class_6"), 33932);
  EXPECT_NEAR(las.stats().bbox().min().x(), 84880, 1);
  st = client_->Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                       v1::SCENE_KIND_CITY_MODEL, "EPSG:7415",
                       "delft.city.json", &city);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(city.format(), "cityjson");
  EXPECT_EQ(city.stats().element_count(), 160);
  EXPECT_EQ(city.stats().counts().at("file_epsg"), 7415);
  st = client_->Upload(
      ReadFile(SharedData("lod2/3dbag_delft_small.city.jsonl")),
      v1::SCENE_KIND_CITY_MODEL, "EPSG:7415", "bag.city.jsonl", &seq);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(seq.format(), "cityjsonseq");
  st = client_->Upload(ReadFile(SharedData("ahn3-delft/testarea_lod1.obj")),
                       v1::SCENE_KIND_MESH, "EPSG:28992", "delft.obj", &mesh);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(mesh.stats().counts().at("triangles"), 28619);

  // Broken or unsupported payloads say what is wrong.
  std::string las_bytes = ReadFile(SharedData("las-formats/sample_c.las"));
  v1::Scene bad;
  st = client_->Upload(las_bytes.substr(0, las_bytes.size() / 2),
                       v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "cut.las",
                       &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("truncated"));
  // The LAZ bit on a file without a laszip VLR (LAZ itself is read:
  // laz_test.cc).
  las_bytes[104] = static_cast<char>(las_bytes[104] | 0x80);
  st = client_->Upload(las_bytes, v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992",
                       "x.laz", &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("laszip"));
  st = client_->Upload(
      "{\"type\":\"CityJSON\",\"version\":\"2.0\",\"vertices\":[],"
      "\"CityObjects\":{}}",
      v1::SCENE_KIND_CITY_MODEL, "EPSG:28992", "empty.city.json", &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // A route job refuses a scene of the wrong kind.
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_ROUTE);
  req.add_scene_ids(las.id());
  v1::SubmitJobResponse resp;
  EXPECT_EQ(client_->Submit(req, &resp).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_TRUE(daemon_->Healthy());
}

TEST_F(ServiceTest, SceneRpcs) {
  StartDaemon({"--workers", "0"});
  const std::string a = UploadDemo();
  const std::string b = UploadRandom(10, 1);
  v1::Scene s;
  {
    grpc::ClientContext ctx;
    v1::GetSceneRequest req;
    req.set_scene_id(a);
    ASSERT_TRUE(client_->scenes().GetScene(&ctx, req, &s).ok());
  }
  EXPECT_EQ(s.kind(), v1::SCENE_KIND_WAYPOINTS);
  EXPECT_EQ(s.format(), "csv");
  EXPECT_EQ(s.crs(), "EPSG:7415");
  EXPECT_EQ(s.stats().element_count(), 160);
  EXPECT_EQ(s.sha256().size(), 64u);
  EXPECT_NEAR(s.stats().bbox().min().x(), 84837.48, 0.01);
  {
    grpc::ClientContext ctx;
    v1::ListScenesRequest req;
    req.set_page_size(1);
    v1::ListScenesResponse resp;
    ASSERT_TRUE(client_->scenes().ListScenes(&ctx, req, &resp).ok());
    ASSERT_EQ(resp.scenes_size(), 1);
    EXPECT_EQ(resp.scenes(0).id(), b);
    grpc::ClientContext ctx2;
    req.set_page_token(resp.next_page_token());
    v1::ListScenesResponse resp2;
    ASSERT_TRUE(client_->scenes().ListScenes(&ctx2, req, &resp2).ok());
    EXPECT_EQ(resp2.scenes(0).id(), a);
  }
  // A queued job holds its scene.
  const std::string job = client_->SubmitRoute(a, v1::RouteParams());
  {
    grpc::ClientContext ctx;
    v1::DeleteSceneRequest req;
    req.set_scene_id(a);
    v1::DeleteSceneResponse resp;
    EXPECT_EQ(client_->scenes().DeleteScene(&ctx, req, &resp).error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
  }
  v1::Job j;
  ASSERT_TRUE(client_->Cancel(job, &j).ok());
  for (int round = 0; round < 2; ++round) {
    grpc::ClientContext ctx;
    v1::DeleteSceneRequest req;
    req.set_scene_id(a);
    v1::DeleteSceneResponse resp;
    EXPECT_EQ(client_->scenes().DeleteScene(&ctx, req, &resp).error_code(),
              round == 0 ? grpc::StatusCode::OK : grpc::StatusCode::NOT_FOUND);
  }
  grpc::ClientContext ctx;
  v1::GetSceneRequest req;
  req.set_scene_id(a);
  EXPECT_EQ(client_->scenes().GetScene(&ctx, req, &s).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceTest, ListJobsFiltersByState) {
  StartDaemon({"--workers", "0"});
  const std::string scene = UploadDemo();
  const std::string a = client_->SubmitRoute(scene, v1::RouteParams());
  const std::string b = client_->SubmitRoute(scene, v1::RouteParams());
  v1::Job j;
  ASSERT_TRUE(client_->Cancel(a, &j).ok());
  grpc::ClientContext ctx;
  v1::ListJobsRequest req;
  req.set_state(v1::JOB_STATE_QUEUED);
  v1::ListJobsResponse resp;
  ASSERT_TRUE(client_->jobs().ListJobs(&ctx, req, &resp).ok());
  ASSERT_EQ(resp.jobs_size(), 1);
  EXPECT_EQ(resp.jobs(0).id(), b);
}

// ListJobsRequest.states / .types: the union of the single-value queries;
// `state` adds to `states`; bad values are INVALID_ARGUMENT naming the
// field.
TEST_F(ServiceTest, ListJobsByStatesAndTypesIsTheUnionOfSingleQueries) {
  StartDaemon({"--workers", "1"});
  const std::string scene = UploadDemo();
  v1::RouteParams quick;
  quick.set_max_iterations(50);
  const std::string done = client_->SubmitRoute(scene, quick);
  ASSERT_EQ(WaitDone(done).state(), v1::JOB_STATE_SUCCEEDED);
  const std::string running =
      client_->SubmitRoute(UploadRandom(3000, 5), Long(60));
  WaitRunning(running);
  const std::string queued = client_->SubmitRoute(scene, quick);
  const std::string cancelled = client_->SubmitRoute(scene, quick);
  v1::Job j;
  ASSERT_TRUE(client_->Cancel(cancelled, &j).ok());
  ASSERT_EQ(j.state(), v1::JOB_STATE_CANCELLED);

  const auto list = [&](const v1::ListJobsRequest& req) {
    std::vector<std::string> ids;
    grpc::ClientContext ctx;
    v1::ListJobsResponse resp;
    const grpc::Status st = client_->jobs().ListJobs(&ctx, req, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    for (const auto& job : resp.jobs()) ids.push_back(job.id());
    return ids;
  };
  const auto one = [&](v1::JobState s) {
    v1::ListJobsRequest req;
    req.set_state(s);
    return list(req);
  };
  const auto union_of = [&](std::vector<v1::JobState> states) {
    std::set<std::string> in;
    for (const auto s : states)
      for (const auto& id : one(s)) in.insert(id);
    // Newest first, as ListJobs orders them.
    std::vector<std::string> out;
    for (const auto& id : {cancelled, queued, running, done})
      if (in.count(id)) out.push_back(id);
    return out;
  };
  v1::ListJobsRequest two;
  two.add_states(v1::JOB_STATE_QUEUED);
  two.add_states(v1::JOB_STATE_RUNNING);
  EXPECT_EQ(list(two), union_of({v1::JOB_STATE_QUEUED, v1::JOB_STATE_RUNNING}));
  EXPECT_EQ(list(two), (std::vector<std::string>{queued, running}));
  // `state` is one more entry; a state twice counts once.
  v1::ListJobsRequest legacy;
  legacy.set_state(v1::JOB_STATE_SUCCEEDED);
  legacy.add_states(v1::JOB_STATE_CANCELLED);
  legacy.add_states(v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(list(legacy), (std::vector<std::string>{cancelled, done}));
  EXPECT_EQ(list(legacy),
            union_of({v1::JOB_STATE_SUCCEEDED, v1::JOB_STATE_CANCELLED}));
  // Types likewise (all four are routes).
  v1::ListJobsRequest types;
  types.add_types(v1::JOB_TYPE_REPAIR);
  types.add_types(v1::JOB_TYPE_ROUTE);
  types.add_states(v1::JOB_STATE_RUNNING);
  EXPECT_EQ(list(types), (std::vector<std::string>{running}));
  v1::ListJobsRequest repair_only;
  repair_only.add_types(v1::JOB_TYPE_REPAIR);
  repair_only.add_types(v1::JOB_TYPE_RECONSTRUCT);
  EXPECT_TRUE(list(repair_only).empty());

  const auto refused = [&](const v1::ListJobsRequest& req,
                           const std::string& field) {
    grpc::ClientContext ctx;
    v1::ListJobsResponse resp;
    const grpc::Status st = client_->jobs().ListJobs(&ctx, req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
    const auto d = DetailsOf(st);
    ASSERT_FALSE(d.field_violations.empty()) << st.error_message();
    EXPECT_EQ(d.field_violations[0].first, field) << st.error_message();
  };
  v1::ListJobsRequest unspecified;
  unspecified.add_states(v1::JOB_STATE_QUEUED);
  unspecified.add_states(v1::JOB_STATE_UNSPECIFIED);
  refused(unspecified, "states[1]");
  v1::ListJobsRequest unknown;
  unknown.add_states(static_cast<v1::JobState>(99));
  refused(unknown, "states[0]");
  v1::ListJobsRequest many;
  for (int i = 0; i < 17; ++i) many.add_states(v1::JOB_STATE_QUEUED);
  refused(many, "states");
  v1::ListJobsRequest no_type;
  no_type.add_types(v1::JOB_TYPE_UNSPECIFIED);
  refused(no_type, "type");
  ASSERT_TRUE(client_->Cancel(running, &j).ok());
}

// DescribeJobTypes lists each type's stages; a job's Progress.overall moves
// forward over them, below 1 while it runs, 1 once it succeeded.
TEST_F(ServiceTest, StagesInTheDescriptionAndOverallProgressOfAJob) {
  StartDaemon({"--workers", "1"});
  grpc::ClientContext ctx;
  v1::DescribeJobTypesResponse types;
  ASSERT_TRUE(client_->jobs()
                  .DescribeJobTypes(&ctx, v1::DescribeJobTypesRequest(), &types)
                  .ok());
  std::vector<std::string> route_stages;
  for (const auto& t : types.job_types()) {
    ASSERT_GT(t.stages_size(), 0) << t.name();
    ASSERT_EQ(t.stage_weights_size(), t.stages_size()) << t.name();
    double sum = 0;
    for (const double w : t.stage_weights()) sum += w;
    EXPECT_NEAR(sum, 1.0, 1e-9) << t.name();
    if (t.type() == v1::JOB_TYPE_ROUTE)
      route_stages.assign(t.stages().begin(), t.stages().end());
  }
  EXPECT_EQ(route_stages.front(), "load");

  v1::RouteParams p;
  p.set_uav_count(2);
  p.set_time_budget_s(1.5);
  const std::string id = client_->SubmitRoute(UploadRandom(400, 3), p);
  const v1::Job running = WaitRunning(id);
  EXPECT_LT(running.progress().overall(), 1.0);
  std::vector<v1::JobEvent> events;
  ASSERT_TRUE(client_->Watch(id, 0, &events).ok());
  double last = 0;
  size_t stage_at = 0;
  int moving = 0;
  for (const auto& e : events) {
    if (!e.has_progress()) continue;
    const auto& pr = e.progress();
    EXPECT_GE(pr.overall(), last) << pr.stage() << " " << pr.message();
    EXPECT_LE(pr.overall(), 0.99);
    moving += pr.overall() > last;
    last = pr.overall();
    const auto it =
        std::find(route_stages.begin(), route_stages.end(), pr.stage());
    ASSERT_NE(it, route_stages.end()) << pr.stage();
    EXPECT_GE(static_cast<size_t>(it - route_stages.begin()), stage_at)
        << pr.stage();
    stage_at = static_cast<size_t>(it - route_stages.begin());
  }
  EXPECT_GE(moving, 3);
  v1::Job job;
  ASSERT_TRUE(client_->GetJob(id, &job).ok());
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(job.progress().overall(), 1.0);
}

TEST_F(ServiceTest, FiftyConcurrentClientsAllComplete) {
  StartDaemon({"--workers", "2"});
  const std::string scene = UploadRandom(40, 9);
  std::vector<std::thread> threads;
  std::vector<std::string> ids(50);
  std::atomic<int> failures{0};
  for (int i = 0; i < 50; ++i) {
    threads.emplace_back([&, i] {
      Client c(daemon_->Channel());  // one channel per client
      v1::RouteParams p;
      p.set_seed(static_cast<uint64_t>(i));
      p.set_max_iterations(200);
      ids[static_cast<size_t>(i)] =
          c.SubmitRoute(scene, p, "client-" + std::to_string(i));
      std::vector<v1::JobEvent> events;
      if (ids[static_cast<size_t>(i)].empty() ||
          !c.Watch(ids[static_cast<size_t>(i)], 0, &events).ok() ||
          events.empty() ||
          events.back().state().state() != v1::JOB_STATE_SUCCEEDED) {
        ++failures;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  std::set<std::string> unique(ids.begin(), ids.end());
  EXPECT_EQ(unique.size(), 50u);
  grpc::ClientContext ctx;
  v1::ListJobsRequest req;
  req.set_state(v1::JOB_STATE_SUCCEEDED);
  v1::ListJobsResponse resp;
  ASSERT_TRUE(client_->jobs().ListJobs(&ctx, req, &resp).ok());
  EXPECT_EQ(resp.jobs_size(), 50);
}

TEST_F(ServiceTest, SigtermRequeuesTheRunningJobAndExitsCleanly) {
  StartDaemon();
  const std::string id = client_->SubmitRoute(UploadRandom(2000, 4), Long(60));
  WaitRunning(id);
  EXPECT_EQ(daemon_->Terminate(), 0) << daemon_->Log();
  EXPECT_THAT(daemon_->Log(), HasSubstr("stopped cleanly"));
  auto store = storage::OpenSqliteStore(dir_.File("data") + "/vantage.db");
  ASSERT_TRUE(store.ok()) << store.status();
  auto job = (*store)->GetJob(id);
  ASSERT_TRUE(job.ok());
  EXPECT_EQ(job->state, storage::JobState::kQueued);
  EXPECT_EQ(job->attempt, 0);  // a shutdown does not use up an attempt
}

TEST_F(ServiceTest, ReflectionListsTheApiAndDescribesHealth) {
  StartDaemon({"--workers", "0", "--reflection"});
  namespace rv = ::grpc::reflection::v1alpha;
  auto stub = rv::ServerReflection::NewStub(daemon_->Channel());
  grpc::ClientContext ctx;
  auto stream = stub->ServerReflectionInfo(&ctx);
  rv::ServerReflectionRequest list;
  list.set_list_services("");
  ASSERT_TRUE(stream->Write(list));
  rv::ServerReflectionResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::set<std::string> names;
  for (const auto& s : resp.list_services_response().service())
    names.insert(s.name());
  for (const char* want :
       {"vantage.v1.SceneService", "vantage.v1.JobService",
        "vantage.v1.MissionService", "grpc.health.v1.Health"}) {
    EXPECT_TRUE(names.count(want)) << want;
  }
  // The health service's schema is known too (health.proto is linked in).
  rv::ServerReflectionRequest sym;
  sym.set_file_containing_symbol("grpc.health.v1.Health");
  ASSERT_TRUE(stream->Write(sym));
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_TRUE(resp.has_file_descriptor_response())
      << resp.error_response().error_message();
  sym.set_file_containing_symbol("vantage.v1.JobService");
  ASSERT_TRUE(stream->Write(sym));
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_TRUE(resp.has_file_descriptor_response());
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(ServiceTest, HealthOfEachServiceAndNotServingOnShutdown) {
  StartDaemon();
  auto health = grpc::health::v1::Health::NewStub(daemon_->Channel());
  for (const char* name :
       {"", "vantage.v1.JobService", "vantage.v1.SceneService",
        "vantage.v1.MissionService"}) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(name);
    grpc::health::v1::HealthCheckResponse resp;
    ASSERT_TRUE(health->Check(&ctx, req, &resp).ok()) << name;
    EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING)
        << name;
  }
  // Watch the health stream, then SIGTERM: it reports NOT_SERVING before
  // the server goes away.
  grpc::ClientContext ctx;
  grpc::health::v1::HealthCheckRequest req;
  auto watch = health->Watch(&ctx, req);
  grpc::health::v1::HealthCheckResponse resp;
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  std::thread stopper([&] { daemon_->Terminate(); });
  bool saw_not_serving = false;
  while (watch->Read(&resp)) {
    saw_not_serving |=
        resp.status() == grpc::health::v1::HealthCheckResponse::NOT_SERVING;
  }
  stopper.join();
  EXPECT_TRUE(saw_not_serving);
}

TEST(DatabaseGuard, CorruptOrForeignDatabaseMakesVantagedRefuseToStart) {
  TempDir dir;
  std::filesystem::create_directories(dir.File("data"));
  std::ofstream(dir.File("data") + "/vantage.db") << std::string(10000, 'q');
  Daemon d(dir.File("data"));
  EXPECT_FALSE(d.Start());
  EXPECT_TRUE(WIFEXITED(d.exit_status()) && WEXITSTATUS(d.exit_status()) == 1);
  EXPECT_THAT(d.Log(), HasSubstr("refusing to start"));
  EXPECT_EQ(ReadFile(dir.File("data") + "/vantage.db"),
            std::string(10000, 'q'));
}

}  // namespace
}  // namespace vantage::testing

namespace vantage::testing {
namespace {

// Every ring of an ROI's rois.json outline appears, vertex for vertex, in
// its scene-CRS GeoJSON feature (Polygon or MultiPolygon, rings closed).
void ExpectSameOutline(const v1::RepairRoi& roi, const nlohmann::json& geom) {
  std::vector<nlohmann::json> rings;
  if (geom["type"] == "Polygon") {
    for (const auto& r : geom["coordinates"]) rings.push_back(r);
  } else {
    ASSERT_EQ(geom["type"], "MultiPolygon");
    for (const auto& p : geom["coordinates"])
      for (const auto& r : p) rings.push_back(r);
  }
  ASSERT_EQ(rings.size(), static_cast<size_t>(roi.polygon_size()));
  for (const auto& ring : roi.polygon()) {
    nlohmann::json want = nlohmann::json::array();
    for (int k = 0; k < ring.x_size(); ++k)
      want.push_back({ring.x(k), ring.y(k)});
    want.push_back({ring.x(0), ring.y(0)});
    EXPECT_NE(std::find(rings.begin(), rings.end(), want), rings.end())
        << "ROI " << roi.index() << " ring not found";
  }
}

// The repair job on the real Delft sample: the LoD1 model against the AHN3
// LiDAR it was built from, as the municipality has them (AHN in RD New,
// 3D BAG in RD New + NAP).
TEST(RepairJob, FindsRoisAndPlansACollisionFreeMissionOnTheDelftSample) {
  TempDir dir;
  Daemon d(dir.File("data"));
  ASSERT_TRUE(d.Start()) << d.Log();
  Client c(d.Channel());
  v1::Scene city, cloud;
  ASSERT_TRUE(c.Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                       v1::SCENE_KIND_CITY_MODEL, "EPSG:7415",
                       "delft.city.json", &city)
                  .ok());
  ASSERT_TRUE(c.Upload(ReadFile(SharedData(
                           "ahn3-delft/ahn3_crop_84880_447480_100m.las")),
                       v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "ahn3.las",
                       &cloud, 1 << 20)
                  .ok());
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_REPAIR);
  req.add_scene_ids(cloud.id());  // either order
  req.add_scene_ids(city.id());
  req.mutable_repair()->set_poisson_depth(7);
  req.mutable_repair()->set_seed(3);
  v1::SubmitJobResponse resp;
  ASSERT_TRUE(c.Submit(req, &resp).ok());
  std::vector<v1::JobEvent> events;
  ASSERT_TRUE(
      c.Watch(resp.job().id(), 0, &events, SIZE_MAX, std::chrono::seconds(1200))
          .ok());
  ASSERT_FALSE(events.empty());
  ASSERT_EQ(events.back().state().state(), v1::JOB_STATE_SUCCEEDED)
      << events.back().state().message() << d.Log();
  std::vector<std::string> intermediates;
  for (const auto& e : events) {
    if (e.has_intermediate()) intermediates.push_back(e.intermediate().name());
  }
  EXPECT_THAT(intermediates,
              ::testing::ElementsAre("rois", "viewpoints", "initial_tour"));

  v1::Job job;
  ASSERT_TRUE(c.GetJob(resp.job().id(), &job).ok());
  const v1::RepairResult& r = job.result().repair();
  EXPECT_LT(job.ByteSizeLong(),
            16u << 10);  // a summary; the detail is in artifacts
  // A stock client (gRPC's default 4 MiB receive limit) reads every answer.
  Client stock(
      grpc::CreateChannel(d.address(), grpc::InsecureChannelCredentials()));
  v1::Job small;
  ASSERT_TRUE(stock.GetJob(resp.job().id(), &small).ok());
  std::vector<v1::JobEvent> all_events;
  ASSERT_TRUE(stock.Watch(resp.job().id(), 0, &all_events).ok());
  EXPECT_EQ(all_events.size(), events.size());
  EXPECT_GT(r.roi_count(), 10);
  EXPECT_EQ(r.roi_count(), r.no_data_roi_count() + r.outlier_roi_count());
  EXPECT_GE(r.cluster_count(), 1);
  EXPECT_GT(r.viewpoint_count(), 10);
  // ROIs and the per-cluster table are artifacts, listed on the job.
  std::set<std::string> names;
  for (const auto& a : job.artifacts()) {
    names.insert(a.name());
    EXPECT_GT(a.size_bytes(), 0);
  }
  EXPECT_EQ(names,
            (std::set<std::string>{"clusters.json", "mission/0", "rois.geojson",
                                   "rois.json", "rois.scene-crs.geojson"}));
  std::string rois_json, clusters_json;
  ASSERT_TRUE(c.Artifact(resp.job().id(), "rois.json", &rois_json).ok());
  ASSERT_TRUE(
      c.Artifact(resp.job().id(), "clusters.json", &clusters_json).ok());
  v1::RepairRois rois;
  v1::RepairClusters clusters;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(rois_json, &rois).ok());
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(clusters_json, &clusters)
          .ok());
  EXPECT_EQ(rois.rois_size(), r.roi_count());
  EXPECT_EQ(clusters.clusters_size(), r.cluster_count());
  for (const auto& roi : rois.rois()) {
    EXPECT_FALSE(roi.building_id().empty());
    EXPECT_TRUE(roi.kind() == v1::ROI_KIND_NO_DATA ||
                roi.kind() == v1::ROI_KIND_OUTLIER);
    EXPECT_GE(roi.area_m2(), 2.0);
    EXPECT_GE(roi.polygon_size(), 1);
  }
  for (const auto& cl : clusters.clusters()) {
    EXPECT_GE(cl.overlap(), 0.7 - 1e-9);
    EXPECT_LE(cl.overlap(), 0.9 + 1e-9);
    EXPECT_GT(cl.visibility_rate(), 0.5);
    EXPECT_LE(cl.relative_height_m(),
              0.02 * 8.8e-3 / 2.41e-6 + 1e-9);  // eq. (1)
  }
  ASSERT_EQ(r.fleet().drones_size(), 1);
  EXPECT_GT(r.fleet().drones(0).length_m(), 0);
  EXPECT_GT(r.fleet().drones(0).flight_time_s(), 0);
  EXPECT_NEAR(r.fleet().total_length_m(), r.flight_length_m(), 1e-6);
  v1::Mission m;
  ASSERT_TRUE(c.GetMission(resp.job().id(), 0, &m).ok());
  int photos = 0;
  for (const auto& w : m.waypoints()) photos += w.actions_size();
  EXPECT_EQ(photos, r.viewpoint_count());
  EXPECT_EQ(m.waypoints(0).role(), v1::WAYPOINT_ROLE_TAKEOFF);
  EXPECT_EQ(m.waypoints(m.waypoints_size() - 1).role(),
            v1::WAYPOINT_ROLE_RETURN);
  EXPECT_NEAR(m.waypoints(0).latitude_deg(), 52.01, 0.02);
  // The ROI GeoJSON artifact.
  grpc::ClientContext ctx;
  v1::GetJobArtifactRequest areq;
  areq.set_job_id(resp.job().id());
  areq.set_name("rois.geojson");
  auto reader = c.jobs().GetJobArtifact(&ctx, areq);
  v1::ArtifactChunk chunk;
  std::string geojson, media;
  while (reader->Read(&chunk)) {
    if (!chunk.media_type().empty()) media = chunk.media_type();
    geojson += chunk.data();
  }
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_EQ(media, "application/geo+json");
  const auto doc = nlohmann::json::parse(geojson);
  EXPECT_EQ(doc["features"].size(), static_cast<size_t>(r.roi_count()));
  // RFC 7946: no crs member, every coordinate a lon/lat inside the WGS84
  // bounds of the scene (the corners of both scenes' bbox converted; a
  // no-data ROI on a roof at the tile edge may reach past the last point).
  EXPECT_FALSE(doc.contains("crs"));
  auto to_wgs84 = geo::CrsTransformer::ToWgs84("EPSG:28992");
  ASSERT_TRUE(to_wgs84.ok());
  double lon0 = 1e9, lon1 = -1e9, lat0 = 1e9, lat1 = -1e9;
  const auto& cb = cloud.stats().bbox();
  const auto& mb = city.stats().bbox();
  const double min_x = std::min(cb.min().x(), mb.min().x()),
               max_x = std::max(cb.max().x(), mb.max().x()),
               min_y = std::min(cb.min().y(), mb.min().y()),
               max_y = std::max(cb.max().y(), mb.max().y());
  for (const double x : {min_x, max_x}) {
    for (const double y : {min_y, max_y}) {
      auto g = (*to_wgs84)->Forward({x, y, 0});
      ASSERT_TRUE(g.ok());
      lon0 = std::min(lon0, g->longitude_rad * 180 / M_PI);
      lon1 = std::max(lon1, g->longitude_rad * 180 / M_PI);
      lat0 = std::min(lat0, g->latitude_rad * 180 / M_PI);
      lat1 = std::max(lat1, g->latitude_rad * 180 / M_PI);
    }
  }
  size_t coords = 0;
  const auto check_ring = [&](const nlohmann::json& ring) {
    for (const auto& p : ring) {
      ++coords;
      EXPECT_GE(p[0].get<double>(), lon0 - 1e-6);
      EXPECT_LE(p[0].get<double>(), lon1 + 1e-6);
      EXPECT_GE(p[1].get<double>(), lat0 - 1e-6);
      EXPECT_LE(p[1].get<double>(), lat1 + 1e-6);
    }
  };
  for (const auto& f : doc["features"]) {
    const auto& g = f["geometry"];
    if (g["type"] == "Polygon") {
      for (const auto& ring : g["coordinates"]) check_ring(ring);
    } else {
      for (const auto& poly : g["coordinates"])
        for (const auto& ring : poly) check_ring(ring);
    }
  }
  EXPECT_GT(coords, 4u * static_cast<size_t>(r.roi_count()));
  // The "rois" event carries the same WGS84 document.
  for (const auto& e : events) {
    if (e.has_intermediate() && e.intermediate().name() == "rois") {
      EXPECT_EQ(nlohmann::json::parse(e.intermediate().json()), doc);
    }
  }
  // rois.scene-crs.geojson: the outlines of rois.json in the city model's
  // CRS, declared with a named CRS.
  std::string scene_crs;
  ASSERT_TRUE(
      c.Artifact(resp.job().id(), "rois.scene-crs.geojson", &scene_crs).ok());
  const auto sdoc = nlohmann::json::parse(scene_crs);
  EXPECT_EQ(sdoc["crs"]["properties"]["name"], "urn:ogc:def:crs:EPSG::7415");
  ASSERT_EQ(sdoc["features"].size(), static_cast<size_t>(rois.rois_size()));
  for (int i = 0; i < rois.rois_size(); ++i)
    ExpectSameOutline(rois.rois(i), sdoc["features"][i]["geometry"]);
  grpc::ClientContext ctx2;
  areq.set_name("nope");
  auto missing = c.jobs().GetJobArtifact(&ctx2, areq);
  while (missing->Read(&chunk)) {
  }
  EXPECT_EQ(missing->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(RepairJob, RejectsWrongScenes) {
  TempDir dir;
  Daemon d(dir.File("data"), {"--workers", "0"});
  ASSERT_TRUE(d.Start()) << d.Log();
  Client c(d.Channel());
  v1::Scene city, wp;
  ASSERT_TRUE(c.Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                       v1::SCENE_KIND_CITY_MODEL, "EPSG:7415",
                       "delft.city.json", &city)
                  .ok());
  ASSERT_TRUE(c.Upload("x,y,z\n1,2,3\n", v1::SCENE_KIND_WAYPOINTS, "EPSG:7415",
                       "w.csv", &wp)
                  .ok());
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_REPAIR);
  req.add_scene_ids(city.id());
  v1::SubmitJobResponse resp;
  EXPECT_EQ(c.Submit(req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  req.add_scene_ids(wp.id());
  EXPECT_EQ(c.Submit(req, &resp).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  req.mutable_repair()->set_gsd_m(-1);
  const auto st = c.Submit(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("gsd_m"));
  EXPECT_EQ(DetailsOf(st).field_violations.at(0).first, "gsd_m");
}

}  // namespace
}  // namespace vantage::testing
