// The service probed as an untrusted client would: broken uploads, tiny
// hostile files, stalled streams, too many streams, a wiped database file,
// a job cancelled while its worker was dead. Each test failed on the code
// before issue 6. Plus the API v1 additions (labels, DeleteJob,
// DescribeJobTypes, GetServerInfo, artifact lists, small jobs).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "storage/sqlite/sqlite_store.h"
#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

class HostileTest : public DaemonTest {
 protected:
  int SceneCount() {
    grpc::ClientContext ctx;
    v1::ListScenesResponse resp;
    EXPECT_TRUE(client_->scenes()
                    .ListScenes(&ctx, v1::ListScenesRequest(), &resp)
                    .ok());
    return resp.scenes_size();
  }
  std::string UploadCsv(const std::string& csv, const std::string& key = "") {
    v1::Scene s;
    const auto st =
        client_->Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "w.csv",
                        &s, 64 * 1024, "", UploadEnd::kFinish, key);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s.id();
  }
  size_t BlobCount() {
    size_t n = 0;
    std::error_code ec;
    for (const auto& e :
         std::filesystem::directory_iterator(dir_.File("data") + "/blobs", ec))
      n += e.is_regular_file();
    return n;
  }
};

// Before: every OnReadDone(false) meant "all chunks in", so a client killed
// mid-stream left a truncated scene (a CSV cut at a line end parses fine).
TEST_F(HostileTest, AnUploadThatEndsWithoutItsFinishMessageStoresNothing) {
  StartDaemon();
  const std::string csv =
      RandomWaypointsCsv(20000, 1);  // ~ 600 kB, many chunks
  v1::Scene s;
  for (int i = 0; i < 5; ++i) {
    const auto st =
        client_->Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "cut.csv",
                        &s, 16 * 1024, "", UploadEnd::kCancelMidway);
    EXPECT_FALSE(st.ok());
  }
  const auto no_finish =
      client_->Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "cut.csv",
                      &s, 16 * 1024, "", UploadEnd::kNoFinish);
  EXPECT_EQ(no_finish.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(DetailsOf(no_finish).reason, "UPLOAD_INCOMPLETE");
  const auto wrong_sha =
      client_->Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "x.csv", &s,
                      16 * 1024, "", UploadEnd::kWrongSha);
  EXPECT_EQ(wrong_sha.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(DetailsOf(wrong_sha).reason, "CHECKSUM_MISMATCH");
  const auto wrong_size =
      client_->Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "x.csv", &s,
                      16 * 1024, "", UploadEnd::kWrongSize);
  EXPECT_EQ(wrong_size.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(SceneCount(), 0);
  EXPECT_EQ(BlobCount(), 0u);
  // The same bytes with the finish message are a scene.
  EXPECT_FALSE(UploadCsv(csv).empty());
  EXPECT_EQ(SceneCount(), 1);
}

TEST_F(HostileTest, AnUploadRetriedWithItsIdempotencyKeyIsStoredOnce) {
  StartDaemon();
  const std::string csv = RandomWaypointsCsv(10, 2);
  const std::string a = UploadCsv(csv, "upload-7");
  const std::string b = UploadCsv(csv, "upload-7");
  EXPECT_EQ(a, b);
  EXPECT_EQ(SceneCount(), 1);
  EXPECT_NE(UploadCsv(csv, "upload-8"), a);
  // The same key with other bytes is refused, naming the first scene.
  v1::Scene other;
  const auto st = client_->Upload(
      RandomWaypointsCsv(11, 2), v1::SCENE_KIND_WAYPOINTS, "EPSG:28992",
      "w.csv", &other, 64 * 1024, "", UploadEnd::kFinish, "upload-7");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_THAT(st.error_message(), HasSubstr(a));
  EXPECT_EQ(DetailsOf(st).reason, "IDEMPOTENCY_KEY_REUSED");
  EXPECT_EQ(SceneCount(), 2);
}

// Before: nlohmann's type_error escaped the reader, gRPC swallowed it, the
// RPC never finished and SIGTERM then hung in Server::Shutdown.
TEST_F(HostileTest,
       ElevenBytesOfWrongTypedJsonGetAnAnswerAndTheServerStillStops) {
  StartDaemon();
  struct Case {
    v1::SceneKind kind;
    std::string name;
    std::string data;
  };
  const std::vector<Case> cases = {
      {v1::SCENE_KIND_CITY_MODEL, "a.city.json", R"({"type": 5})"},
      {v1::SCENE_KIND_WAYPOINTS, "a.geojson",
       R"({"type":"FeatureCollection","features":[{"type":7,"geometry":{"type":"Point","coordinates":[1,2,3]}}]})"},
      {v1::SCENE_KIND_CITY_MODEL, "a.city.jsonl",
       "{\"type\":\"CityJSON\",\"version\":\"2.0\",\"transform\":{\"scale\":[1,"
       "1,1],\"translate\":[0,0,0]},\"CityObjects\":{},\"vertices\":[]}\n[1,2,"
       "3]\n"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    v1::Scene s;
    const auto t0 = Clock::now();
    const auto st = client_->Upload(c.data, c.kind, "EPSG:7415", c.name, &s);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << st.error_message();
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 10.0);
  }
  EXPECT_TRUE(daemon_->Healthy());
  EXPECT_EQ(daemon_->Terminate(), 0);
}

TEST_F(HostileTest, TinyFilesDeclaringHugeContentsAreRefusedAtOnce) {
  StartDaemon();
  // LAS 1.4 header: point count x record length wraps 2^64.
  std::string las(375, '\0');
  las.replace(0, 4, "LASF");
  las[24] = 1;
  las[25] = 4;
  auto put16 = [&](size_t at, uint16_t v) { std::memcpy(&las[at], &v, 2); };
  auto put32 = [&](size_t at, uint32_t v) { std::memcpy(&las[at], &v, 4); };
  auto put64 = [&](size_t at, uint64_t v) { std::memcpy(&las[at], &v, 8); };
  auto putd = [&](size_t at, double v) { std::memcpy(&las[at], &v, 8); };
  put16(94, 375);
  put32(96, 375);
  las[104] = 6;
  put16(105, 30);
  for (int i = 0; i < 3; ++i) putd(131 + 8 * i, 0.001);
  put64(247, (uint64_t{1} << 63) / 15 + 1);
  las += std::string(64, '\0');
  v1::Scene s;
  const auto t0 = Clock::now();
  auto st = client_->Upload(las, v1::SCENE_KIND_POINT_CLOUD, "EPSG:7415",
                            "tiny.las", &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << st.error_message();
  const std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex "
      "200000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n" +
      std::string(100, '\1');
  st = client_->Upload(ply, v1::SCENE_KIND_POINT_CLOUD, "EPSG:7415", "tiny.ply",
                       &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << st.error_message();
  const std::string pcd =
      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
      "200000000\nHEIGHT 1\n"
      "POINTS 200000000\nDATA binary\n" +
      std::string(20, '\1');
  st = client_->Upload(pcd, v1::SCENE_KIND_POINT_CLOUD, "EPSG:7415", "tiny.pcd",
                       &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << st.error_message();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 10.0);
  EXPECT_EQ(SceneCount(), 0);
  EXPECT_TRUE(daemon_->Healthy());
}

TEST_F(HostileTest, StalledAndSurplusUploadsAreCutOff) {
  StartDaemon(
      {"--max-concurrent-uploads", "2", "--upload-idle-seconds", "0.5"});
  // Two clients that send metadata and stall.
  std::vector<std::unique_ptr<grpc::ClientContext>> ctxs;
  std::vector<std::unique_ptr<grpc::ClientWriter<v1::UploadSceneRequest>>>
      writers;
  std::vector<v1::Scene> scenes(3);
  for (int i = 0; i < 3; ++i) {
    ctxs.push_back(std::make_unique<grpc::ClientContext>());
    writers.push_back(
        client_->scenes().UploadScene(ctxs.back().get(), &scenes[i]));
    v1::UploadSceneRequest md;
    md.mutable_metadata()->set_kind(v1::SCENE_KIND_WAYPOINTS);
    md.mutable_metadata()->set_crs("EPSG:28992");
    writers.back()->Write(md);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The third is refused at once; the stalled two end by the idle limit.
  const auto third = writers[2]->Finish();
  EXPECT_EQ(third.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(DetailsOf(third).reason, "TOO_MANY_UPLOADS");
  for (int i = 0; i < 2; ++i) {
    const auto st = writers[i]->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << st.error_message();
  }
  // Their slots are free again.
  EXPECT_FALSE(UploadCsv(RandomWaypointsCsv(5, 3)).empty());
  EXPECT_EQ(BlobCount(), 1u);
}

TEST_F(HostileTest, UploadsBeyondTheIngestBudgetOrTheFreeDiskAreRefused) {
  StartDaemon({"--ingest-memory-mb", "64"});
  // 8 MB of CityJSON would need ~100 MB to validate: more than the budget.
  std::string city =
      R"({"type":"CityJSON","version":"2.0","transform":{"scale":[1,1,1],"translate":[0,0,0]},)"
      R"("CityObjects":{},"vertices":[)";
  while (city.size() < (8u << 20)) city += "[1,2,3],";
  city += "[1,2,3]]}";
  v1::Scene s;
  const auto big = client_->Upload(city, v1::SCENE_KIND_CITY_MODEL, "EPSG:7415",
                                   "big.city.json", &s, 1 << 20);
  EXPECT_EQ(big.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << big.error_message();
  EXPECT_THAT(big.error_message(), HasSubstr("ingest budget"));
  EXPECT_FALSE(
      UploadCsv(RandomWaypointsCsv(5, 9)).empty());  // small ones still go
  ASSERT_EQ(daemon_->Terminate(), 0);
  // A data dir whose disk would fall below the reserve refuses uploads.
  StartDaemon({"--min-free-disk-mb", "1000000000"});
  const auto full =
      client_->Upload(RandomWaypointsCsv(5, 10), v1::SCENE_KIND_WAYPOINTS,
                      "EPSG:28992", "w.csv", &s);
  EXPECT_EQ(full.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(DetailsOf(full).reason, "DISK_FULL");
  EXPECT_EQ(SceneCount(), 1);
}

class WatchCapTest
    : public DaemonTest,
      public ::testing::WithParamInterface<std::vector<std::string>> {};

INSTANTIATE_TEST_SUITE_P(
    PerClientAndTotal, WatchCapTest,
    ::testing::Values(std::vector<std::string>{"--max-watch-streams-per-client",
                                               "2"},
                      std::vector<std::string>{"--max-watch-streams", "2"}));

TEST_P(WatchCapTest, TheThirdStreamIsRefused) {
  std::vector<std::string> args = {"--workers", "0"};
  args.insert(args.end(), GetParam().begin(), GetParam().end());
  StartDaemon(args);
  v1::Scene scene_out;
  ASSERT_TRUE(client_
                  ->Upload(RandomWaypointsCsv(5, 4), v1::SCENE_KIND_WAYPOINTS,
                           "EPSG:28992", "w.csv", &scene_out)
                  .ok());
  const std::string scene = scene_out.id();
  const std::string id = client_->SubmitRoute(scene, v1::RouteParams());
  ASSERT_FALSE(id.empty());
  std::vector<std::unique_ptr<grpc::ClientContext>> ctxs;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::JobEvent>>> readers;
  for (int i = 0; i < 3; ++i) {
    ctxs.push_back(std::make_unique<grpc::ClientContext>());
    ctxs.back()->set_deadline(std::chrono::system_clock::now() +
                              std::chrono::seconds(20));
    v1::WatchJobRequest req;
    req.set_job_id(id);
    readers.push_back(client_->jobs().WatchJob(ctxs.back().get(), req));
    v1::JobEvent e;
    if (i < 2) {
      EXPECT_TRUE(readers.back()->Read(&e));  // the QUEUED event
    }
  }
  v1::JobEvent e;
  EXPECT_FALSE(readers[2]->Read(&e));
  const auto st = readers[2]->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(DetailsOf(st).reason, "TOO_MANY_STREAMS");
  for (int i = 0; i < 2; ++i) ctxs[i]->TryCancel();
  for (int i = 0; i < 2; ++i) readers[i]->Finish();
}

// Before: an event the server could not convert was re-read forever and
// the stream never ended.
TEST_F(HostileTest, AnUnreadableEventIsSkippedNotReReadForever) {
  StartDaemon();
  v1::RouteParams p;
  p.set_max_iterations(50);
  const std::string id =
      client_->SubmitRoute(UploadCsv(RandomWaypointsCsv(10, 11)), p);
  v1::Job job;
  ASSERT_TRUE(client_->WaitFor(
      id, [](const v1::Job& j) { return j.state() == v1::JOB_STATE_SUCCEEDED; },
      std::chrono::seconds(30), &job));
  ASSERT_EQ(daemon_->Terminate(), 0);
  {
    // Another version (or a bit flip) left an event this build cannot read.
    auto store = storage::OpenSqliteStore(dir_.File("data") + "/vantage.db");
    ASSERT_TRUE(store.ok()) << store.status();
    ASSERT_TRUE((*store)->AppendEvent(id, {}, "from-the-future", "{}", 1).ok());
    ASSERT_TRUE(
        (*store)
            ->AppendEvent(id, {}, storage::kEventProgress, "not json", 2)
            .ok());
  }
  ASSERT_TRUE(daemon_->Start());
  client_ = std::make_unique<Client>(daemon_->Channel());
  std::vector<v1::JobEvent> events;
  const auto st =
      client_->Watch(id, 0, &events, SIZE_MAX, std::chrono::seconds(15));
  EXPECT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(events.back().seq(), job.last_event_seq());
}

// Before: a zero-length vantage.db was taken as a fresh database and the
// orphan clean-up deleted every payload.
TEST_F(HostileTest, AWipedDatabaseFileNeverCostsThePayloads) {
  StartDaemon();
  UploadCsv(RandomWaypointsCsv(5, 5));
  ASSERT_EQ(daemon_->Terminate(), 0);
  ASSERT_EQ(BlobCount(), 1u);
  for (const bool remove : {false, true}) {
    const std::string db = dir_.File("data") + "/vantage.db";
    if (remove) {
      std::filesystem::remove(db);
    } else {
      std::ofstream(db, std::ios::trunc).flush();
    }
    Daemon again(dir_.File("data"));
    EXPECT_FALSE(again.Start());
    EXPECT_THAT(again.Log(), HasSubstr("payload"));
    EXPECT_EQ(BlobCount(), 1u);
  }
}

// Before: the reaper re-queued a job whose cancel was requested while its
// worker was dead, and it ran again.
TEST_F(HostileTest, AJobCancelledWhileItsWorkerWasDeadStaysCancelled) {
  // The restart (with its quick_check after the kill) and the cancel must
  // come before the dead worker's lease expires: 6 s leaves room on a
  // loaded machine or under sanitizers.
  StartDaemon({"--lease-seconds", "6"});
  const std::string scene = UploadCsv(RandomWaypointsCsv(2000, 6));
  v1::RouteParams p;
  p.set_time_budget_s(60);
  p.set_max_iterations(1'000'000'000);
  const std::string id = client_->SubmitRoute(scene, p);
  v1::Job job;
  ASSERT_TRUE(client_->WaitFor(
      id, [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; },
      std::chrono::seconds(20), &job));
  daemon_->Kill();
  ASSERT_TRUE(daemon_->Start());
  client_ = std::make_unique<Client>(daemon_->Channel());
  ASSERT_TRUE(client_->Cancel(id, &job).ok());
  ASSERT_TRUE(client_->WaitFor(
      id, [](const v1::Job& j) { return j.state() >= v1::JOB_STATE_SUCCEEDED; },
      std::chrono::seconds(20), &job));
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED) << job.error();
  EXPECT_EQ(job.attempt(), 1);
}

TEST_F(HostileTest, LabelsDeleteDescribeAndServerInfo) {
  StartDaemon();
  const std::string scene = UploadCsv(RandomWaypointsCsv(30, 7));
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_ROUTE);
  req.add_scene_ids(scene);
  req.mutable_route()->set_max_iterations(100);
  (*req.mutable_labels())["work_order"] = "wo-1";
  v1::SubmitJobResponse a, b;
  ASSERT_TRUE(client_->Submit(req, &a).ok());
  (*req.mutable_labels())["work_order"] = "wo-2";
  ASSERT_TRUE(client_->Submit(req, &b).ok());
  (*req.mutable_labels())["Bad Key"] = "x";
  v1::SubmitJobResponse bad;
  const auto st = client_->Submit(req, &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(DetailsOf(st).field_violations.at(0).first, HasSubstr("labels"));

  v1::Job done;
  ASSERT_TRUE(client_->WaitFor(
      a.job().id(),
      [](const v1::Job& j) { return j.state() == v1::JOB_STATE_SUCCEEDED; },
      std::chrono::seconds(60), &done));
  EXPECT_EQ(done.labels().at("work_order"), "wo-1");
  ASSERT_EQ(done.artifacts_size(), 1);
  EXPECT_EQ(done.artifacts(0).name(), "mission/0");
  EXPECT_EQ(done.artifacts(0).media_type(), "application/json");
  EXPECT_TRUE(done.result().has_route());

  // ListJobs: filtered by labels and type, summaries without results.
  grpc::ClientContext lctx;
  v1::ListJobsRequest list;
  (*list.mutable_labels())["work_order"] = "wo-1";
  list.set_type(v1::JOB_TYPE_ROUTE);
  v1::ListJobsResponse page;
  ASSERT_TRUE(client_->jobs().ListJobs(&lctx, list, &page).ok());
  ASSERT_EQ(page.jobs_size(), 1);
  EXPECT_EQ(page.jobs(0).id(), a.job().id());
  EXPECT_FALSE(page.jobs(0).has_result());

  // DeleteJob: refused while running, then everything of the job is gone.
  ASSERT_TRUE(client_->WaitFor(
      b.job().id(),
      [](const v1::Job& j) { return j.state() == v1::JOB_STATE_SUCCEEDED; },
      std::chrono::seconds(60), &done));
  ASSERT_TRUE(client_->Delete(a.job().id()).ok());
  v1::Job gone;
  EXPECT_EQ(client_->GetJob(a.job().id(), &gone).error_code(),
            grpc::StatusCode::NOT_FOUND);
  std::string data;
  EXPECT_EQ(client_->Artifact(a.job().id(), "mission/0", &data).error_code(),
            grpc::StatusCode::NOT_FOUND);
  const auto again = client_->Delete(a.job().id());
  EXPECT_EQ(again.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(DetailsOf(again).reason, "JOB_NOT_FOUND");
  v1::RouteParams slow;
  slow.set_time_budget_s(30);
  slow.set_max_iterations(1'000'000'000);
  const std::string running =
      client_->SubmitRoute(UploadCsv(RandomWaypointsCsv(2000, 8)), slow);
  ASSERT_TRUE(client_->WaitFor(
      running,
      [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; },
      std::chrono::seconds(20), &done));
  const auto refused = client_->Delete(running);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(DetailsOf(refused).reason, "JOB_RUNNING");
  v1::Job cancelled;
  client_->Cancel(running, &cancelled);

  // DescribeJobTypes and GetServerInfo.
  grpc::ClientContext dctx;
  v1::DescribeJobTypesResponse types;
  ASSERT_TRUE(
      client_->jobs()
          .DescribeJobTypes(&dctx, v1::DescribeJobTypesRequest(), &types)
          .ok());
  ASSERT_EQ(types.job_types_size(), 3);
  EXPECT_EQ(types.job_types(0).name(), "route");
  EXPECT_EQ(types.job_types(1).name(), "repair");
  EXPECT_EQ(types.job_types(2).name(), "reconstruct");
  EXPECT_GT(types.job_types(1).params_size(), 20);
  // The reconstruct roles: the target, then the optional prior flight.
  ASSERT_EQ(types.job_types(2).scene_roles_size(), 3);
  EXPECT_EQ(types.job_types(2).scene_roles(0).name(), "target");
  v1::ServerInfo info;
  ASSERT_TRUE(client_->ServerInfo(&info).ok());
  EXPECT_FALSE(info.version().empty());
  EXPECT_EQ(info.api_version(), "vantage.v1");
  EXPECT_EQ(info.job_types_size(), 3);
  EXPECT_EQ(info.limits().max_upload_bytes(), int64_t{1024} << 20);
  EXPECT_EQ(info.limits().max_attempts(), 3);
}

}  // namespace
}  // namespace vantage::testing
