// A real vantaged with --store postgresql://... (a private cluster,
// tests/support/pg_cluster.h) runs a route job end to end: upload, submit,
// watch (gap-free events), export; the job's rows are in PostgreSQL, not in
// a vantage.db. Runs as ONE ctest test: one cluster per process.

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

::testing::Environment* const kPgEnv =
    ::testing::AddGlobalTestEnvironment(new PgClusterEnvironment);

class PostgresDaemonTest : public DaemonTest {};

TEST_F(PostgresDaemonTest, RunsARouteJobEndToEnd) {
  auto db = SharedPgCluster().CreateDatabase();
  ASSERT_TRUE(db.ok()) << db.status();
  StartDaemon({"--store", SharedPgCluster().Url(*db)});

  v1::Scene scene;
  const auto up = client_->Upload(
      ReadFile(RepoFile("data/demo/delft_roof_waypoints.csv")),
      v1::SCENE_KIND_WAYPOINTS, "EPSG:7415", "delft.csv", &scene);
  ASSERT_TRUE(up.ok()) << up.error_message();
  v1::RouteParams p;
  p.set_max_iterations(2000);
  const std::string id = client_->SubmitRoute(scene.id(), p);
  ASSERT_FALSE(id.empty());

  std::vector<v1::JobEvent> events;
  ASSERT_TRUE(client_->Watch(id, 0, &events).ok());
  ASSERT_GE(events.size(), 4u);
  for (size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i].seq(), static_cast<int64_t>(i + 1));
  }
  EXPECT_EQ(events.front().state().state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(events.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  std::string csv;
  ASSERT_TRUE(client_->Export(id, v1::MISSION_FORMAT_CSV, &csv).ok());
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 10);

  // The job lives in PostgreSQL (with its first fencing token); the data
  // dir holds only the payloads.
  auto token = SharedPgCluster().Query(
      *db, "SELECT lease_token FROM jobs WHERE id = convert_to('" + id +
               "', 'UTF8')");
  ASSERT_TRUE(token.ok()) << token.status();
  EXPECT_EQ(*token, "1");
  EXPECT_FALSE(std::filesystem::exists(dir_.File("data") + "/vantage.db"));
  EXPECT_TRUE(std::filesystem::exists(dir_.File("data") + "/blobs"));
  // The log names the store without its password (there is none here, but
  // the masked form is what is printed).
  EXPECT_NE(daemon_->Log().find("store postgresql postgresql://postgres@"),
            std::string::npos);
}

// An unreachable database: vantaged gives up after --store-connect-seconds
// with a message naming the store, password masked.
TEST_F(PostgresDaemonTest, RefusesToStartWhenTheDatabaseIsUnreachable) {
  Daemon d(dir_.File("data2"),
           {"--store", "postgresql://vantage:s3cret@127.0.0.1:1/vantage",
            "--store-connect-seconds", "0.5"});
  EXPECT_FALSE(d.Start());
  const std::string log = d.Log();
  EXPECT_NE(log.find("***"), std::string::npos) << log;
  EXPECT_EQ(log.find("s3cret"), std::string::npos) << log;
}

}  // namespace
}  // namespace vantage::testing
