// Disk-full injection (issue 10): vantaged runs with RLIMIT_FSIZE (SIGXFSZ
// ignored), so every write past the limit fails with EFBIG as on a full
// disk, without a tmpfs or loop mount (which need CAP_SYS_ADMIN, absent in
// unprivileged containers). The limit applies to each file vantaged
// writes: the upload's temp file, the database and its WAL.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kLimit = 1 << 20;  // bytes per file

size_t FilesIn(const std::string& dir) {
  size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    (void)e;
    ++n;
  }
  return n;
}

int ScenesListed(Client& c) {
  v1::ListScenesRequest req;
  req.set_page_size(1000);
  v1::ListScenesResponse resp;
  grpc::ClientContext ctx;
  EXPECT_TRUE(c.scenes().ListScenes(&ctx, req, &resp).ok());
  return resp.scenes_size();
}

class DiskFullTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One attempt and a short lease: a job whose completion cannot be
    // written ends (FAILED) within seconds instead of re-running.
    daemon_ = std::make_unique<Daemon>(
        dir_.File("data"), std::vector<std::string>{"--lease-seconds", "1",
                                                    "--max-attempts", "1"});
    daemon_->set_file_size_limit(kLimit);
    ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
    client_ = std::make_unique<Client>(daemon_->Channel());
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "--- vantaged log ---\n" << daemon_->Log();
  }

  TempDir dir_;
  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<Client> client_;
};

TEST_F(DiskFullTest, UploadThatDoesNotFitIsRefusedCleanlyAndServingGoesOn) {
  v1::Scene small;
  ASSERT_TRUE(client_
                  ->Upload(RandomWaypointsCsv(10, 1), v1::SCENE_KIND_WAYPOINTS,
                           "EPSG:28992", "small.csv", &small)
                  .ok());
  const std::string data = dir_.File("data");
  const size_t blobs_before = FilesIn(data + "/blobs");

  // 2 MiB of waypoints: the temp file hits the 1 MiB limit mid-stream.
  const std::string big = RandomWaypointsCsv(60000, 2);
  ASSERT_GT(static_cast<int64_t>(big.size()), 2 * kLimit);
  v1::Scene scene;
  const grpc::Status s =
      client_->Upload(big, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "big.csv",
                      &scene, 256 * 1024);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << s.error_message();
  EXPECT_THAT(s.error_message(), ::testing::HasSubstr("nothing stored"));
  EXPECT_EQ(DetailsOf(s).reason, "DISK_FULL");

  // No half-written payload, no scene row.
  EXPECT_EQ(FilesIn(data + "/tmp"), 0u);
  EXPECT_EQ(FilesIn(data + "/blobs"), blobs_before);
  EXPECT_EQ(ScenesListed(*client_), 1);

  // Still serving: health, and an upload that fits.
  EXPECT_TRUE(daemon_->Healthy());
  v1::Scene again;
  const grpc::Status ok =
      client_->Upload(RandomWaypointsCsv(10, 3), v1::SCENE_KIND_WAYPOINTS,
                      "EPSG:28992", "again.csv", &again);
  EXPECT_TRUE(ok.ok()) << ok.error_message();
  EXPECT_EQ(ScenesListed(*client_), 2);
}

TEST_F(DiskFullTest, CompletionThatCannotBeWrittenIsNotReportedSucceeded) {
  // 2,000 waypoints: a ~70 KB scene whose mission artifact (~1.4 MB JSON)
  // does not fit the database's WAL under the limit.
  v1::Scene scene;
  ASSERT_TRUE(client_
                  ->Upload(RandomWaypointsCsv(2000, 4),
                           v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "wp.csv",
                           &scene)
                  .ok());
  v1::RouteParams params;
  params.set_max_iterations(10);
  params.set_time_budget_s(1);
  const std::string id = client_->SubmitRoute(scene.id(), params);
  ASSERT_FALSE(id.empty());
  v1::Job job;
  ASSERT_TRUE(client_->WaitFor(
      id,
      [](const v1::Job& j) {
        return j.state() != v1::JOB_STATE_QUEUED &&
               j.state() != v1::JOB_STATE_RUNNING;
      },
      std::chrono::seconds(120), &job))
      << "job " << id << " never ended: " << job.ShortDebugString();
  EXPECT_EQ(job.state(), v1::JOB_STATE_FAILED) << job.ShortDebugString();
  EXPECT_FALSE(job.error().empty());
  EXPECT_TRUE(job.artifacts().empty());
  std::string artifact;
  EXPECT_FALSE(client_->Artifact(id, "mission/0", &artifact).ok());
  EXPECT_NE(daemon_->Log().find("cannot record"), std::string::npos);

  // Still serving, and a job whose result fits succeeds.
  v1::Scene tiny;
  ASSERT_TRUE(client_
                  ->Upload(RandomWaypointsCsv(6, 5), v1::SCENE_KIND_WAYPOINTS,
                           "EPSG:28992", "tiny.csv", &tiny)
                  .ok());
  const std::string ok_id = client_->SubmitRoute(tiny.id(), params);
  ASSERT_FALSE(ok_id.empty());
  ASSERT_TRUE(client_->WaitFor(
      ok_id,
      [](const v1::Job& j) { return j.state() == v1::JOB_STATE_SUCCEEDED; },
      std::chrono::seconds(60), &job))
      << job.ShortDebugString();
}

}  // namespace
}  // namespace vantage::testing
