// District repair jobs split into tile sub-jobs (docs/district.md) against
// real vantaged processes: a tiled job equals the untiled one on the Delft
// sample, two replicas on one SQLite store share the tiles, a replica
// killed while it runs a tile loses it to the other, and cancelling the
// parent cancels its tiles.

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <set>
#include <thread>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using Clock = std::chrono::steady_clock;

struct Scenes {
  std::string city, cloud;
};

Scenes UploadDelft(Client& c) {
  v1::Scene city, cloud;
  EXPECT_TRUE(c.Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                       v1::SCENE_KIND_CITY_MODEL, "EPSG:7415",
                       "delft.city.json", &city)
                  .ok());
  EXPECT_TRUE(c.Upload(ReadFile(SharedData(
                           "ahn3-delft/ahn3_crop_84880_447480_100m.las")),
                       v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "ahn3.las",
                       &cloud, 1 << 20)
                  .ok());
  return {city.id(), cloud.id()};
}

// The Delft 100 m crop with ROIs clustered within 5 m (instead of 10), so
// that the district has several clusters in several 40 m tiles; the same
// params, tiled or not.
v1::SubmitJobRequest RepairRequest(const Scenes& s, double tile_size_m) {
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_REPAIR);
  req.add_scene_ids(s.city);
  req.add_scene_ids(s.cloud);
  v1::RepairParams* p = req.mutable_repair();
  p->set_seed(3);
  p->set_merge_distance_m(5);
  p->set_ga_generations(200);  // the baseline only; not the flown tour
  // Open ground (a street: returns within 1 m of the ground in 16 x 8 m)
  // so that the home does not depend on the first viewpoint.
  v1::Vec3* home = p->add_takeoff();
  home->set_x(84964);
  home->set_y(447512);
  home->set_z(0.1);
  if (tile_size_m > 0) p->set_tile_size_m(tile_size_m);
  return req;
}

std::string Submit(Client& c, const v1::SubmitJobRequest& req) {
  v1::SubmitJobResponse resp;
  const auto st = c.Submit(req, &resp);
  EXPECT_TRUE(st.ok()) << st.error_message();
  return resp.job().id();
}

bool Ended(const v1::Job& j) {
  return j.state() == v1::JOB_STATE_SUCCEEDED ||
         j.state() == v1::JOB_STATE_FAILED ||
         j.state() == v1::JOB_STATE_CANCELLED;
}

v1::Job WaitEnded(Client& c, const std::string& id,
                  std::chrono::seconds timeout = std::chrono::seconds(600)) {
  v1::Job j;
  EXPECT_TRUE(c.WaitFor(id, Ended, timeout, &j)) << id;
  return j;
}

// The ROIs as the job's rois.json states them (index, building, kind,
// areas, outline): equal documents = the same ROIs.
std::string Rois(Client& c, const std::string& job) {
  std::string json;
  EXPECT_TRUE(c.Artifact(job, "rois.json", &json).ok());
  return json;
}

std::vector<v1::Job> Tiles(const Daemon& d, const std::string& parent) {
  grpc::ClientContext ctx;
  v1::ListJobsRequest req;
  (*req.mutable_labels())["vantage.parent"] = parent;
  req.set_page_size(1000);
  v1::ListJobsResponse resp;
  auto stub = v1::JobService::NewStub(d.Channel());
  EXPECT_TRUE(stub->ListJobs(&ctx, req, &resp).ok());
  return {resp.jobs().begin(), resp.jobs().end()};
}

// "host:pid:nonce" of the worker that first started `job` (its first
// RUNNING state event, the second event, says "started by
// host:pid:nonce/wN"); empty if none yet.
std::string StartedBy(Client& c, const std::string& job) {
  std::vector<v1::JobEvent> events;
  c.Watch(job, 0, &events, 2, std::chrono::seconds(2));
  std::string by;
  for (const auto& e : events) {
    if (!e.has_state() || e.state().state() != v1::JOB_STATE_RUNNING) continue;
    const std::string& m = e.state().message();
    const size_t at = m.find("started by ");
    if (at == std::string::npos) continue;
    by = m.substr(at + 11);
    return by.substr(0, by.rfind('/'));
  }
  return by;
}

std::string Replica(const std::string& worker) {
  return worker.substr(0, worker.rfind('/'));
}

// The reference: the same job untiled on its own daemon.
struct Reference {
  std::string rois;
  int clusters = 0, viewpoints = 0;
  double flight_m = 0;
};

Reference RunUntiled(Client& c, const Scenes& s) {
  const std::string id = Submit(c, RepairRequest(s, 0));
  const v1::Job j = WaitEnded(c, id);
  EXPECT_EQ(j.state(), v1::JOB_STATE_SUCCEEDED) << j.error();
  const auto& r = j.result().repair();
  EXPECT_EQ(r.tile_count(), 0);
  return {Rois(c, id), r.cluster_count(), r.viewpoint_count(),
          r.flight_length_m()};
}

void ExpectSameAsReference(Client& c, const v1::Job& j, const Reference& ref) {
  ASSERT_EQ(j.state(), v1::JOB_STATE_SUCCEEDED) << j.error();
  const auto& r = j.result().repair();
  std::cout << "tiled: " << r.tile_count() << " tiles, " << r.roi_count()
            << " ROIs, " << r.cluster_count() << " clusters, "
            << r.viewpoint_count() << " viewpoints, flight "
            << r.flight_length_m() << " m; untiled: " << ref.clusters
            << " clusters, " << ref.viewpoints << " viewpoints, flight "
            << ref.flight_m << " m\n";
  EXPECT_EQ(Rois(c, j.id()), ref.rois);
  EXPECT_EQ(r.cluster_count(), ref.clusters);
  EXPECT_EQ(r.viewpoint_count(), ref.viewpoints);
  EXPECT_NEAR(r.flight_length_m(), ref.flight_m, 0.01 * ref.flight_m);
}

constexpr double kTile = 40;

TEST(DistrictRepair, TiledJobEqualsTheUntiledJobOnTheDelftSample) {
  TempDir dir;
  Daemon d(dir.File("data"), {"--workers", "2"});
  ASSERT_TRUE(d.Start()) << d.Log();
  Client c(d.Channel());
  const Scenes s = UploadDelft(c);
  const Reference ref = RunUntiled(c, s);
  ASSERT_GE(ref.clusters, 3) << "the scene must need several tiles";

  const std::string id = Submit(c, RepairRequest(s, kTile));
  std::vector<v1::JobEvent> events;
  ASSERT_TRUE(
      c.Watch(id, 0, &events, SIZE_MAX, std::chrono::seconds(600)).ok());
  v1::Job j;
  ASSERT_TRUE(c.GetJob(id, &j).ok());
  ExpectSameAsReference(c, j, ref);
  if (HasFailure()) std::cerr << d.Log();
  const auto& r = j.result().repair();
  ASSERT_GE(r.tile_count(), 2);
  ASSERT_EQ(r.tiles_size(), r.tile_count());
  int clusters = 0, viewpoints = 0;
  for (int i = 0; i < r.tiles_size(); ++i) {
    const v1::RepairTileRun& t = r.tiles(i);
    EXPECT_EQ(t.tile(), i);
    EXPECT_GT(t.seconds(), 0);
    EXPECT_GT(t.cropped_points(), 0);
    EXPECT_FALSE(t.worker().empty());
    clusters += t.cluster_count();
    viewpoints += t.viewpoint_count();
    // A tile is a job of its own: labelled with its parent, idempotent on
    // "<parent>/tile/<i>", shown as a repair job with the parent's params.
    v1::Job tile;
    ASSERT_TRUE(c.GetJob(t.job_id(), &tile).ok());
    EXPECT_EQ(tile.state(), v1::JOB_STATE_SUCCEEDED);
    EXPECT_EQ(tile.type(), v1::JOB_TYPE_REPAIR);
    EXPECT_EQ(tile.labels().at("vantage.parent"), id);
    EXPECT_EQ(tile.labels().at("vantage.tile"), std::to_string(i));
    EXPECT_EQ(tile.idempotency_key(), id + "/tile/" + std::to_string(i));
    EXPECT_EQ(tile.repair().tile_size_m(), kTile);
    // Its input, written by the parent while it ran: the tile's clusters
    // and ROIs (the tile detects nothing itself).
    std::string input;
    EXPECT_TRUE(
        c.Artifact(id, "tile/" + std::to_string(i) + "/input.json", &input)
            .ok());
    EXPECT_NE(input.find("\"tile\":" + std::to_string(i) + ","),
              std::string::npos)
        << input.substr(0, 200);
    EXPECT_NE(input.find("\"work_clusters\":["), std::string::npos);
    EXPECT_LE(tile.result().repair().roi_count(), r.roi_count());
  }
  // Every cluster planned by exactly one tile.
  EXPECT_EQ(clusters, ref.clusters);
  EXPECT_EQ(viewpoints, ref.viewpoints);
  EXPECT_EQ(Tiles(d, id).size(), static_cast<size_t>(r.tile_count()));
  // Progress aggregates over the tiles: a "tiles" stage from 0 to 1.
  double last = -1;
  bool reached_end = false;
  for (const auto& e : events) {
    if (!e.has_progress() || e.progress().stage() != "tiles") continue;
    EXPECT_GE(e.progress().fraction(), last - 1e-9);
    last = e.progress().fraction();
    reached_end |= e.progress().fraction() >= 1.0 - 1e-9;
  }
  EXPECT_TRUE(reached_end);
  // The parent and every tile report the repair type's stages in their
  // order (DescribeJobTypes), with an overall that never goes back.
  std::vector<std::string> repair_stages;
  {
    grpc::ClientContext ctx;
    v1::DescribeJobTypesResponse types;
    ASSERT_TRUE(
        c.jobs()
            .DescribeJobTypes(&ctx, v1::DescribeJobTypesRequest(), &types)
            .ok());
    for (const auto& t : types.job_types())
      if (t.type() == v1::JOB_TYPE_REPAIR)
        repair_stages.assign(t.stages().begin(), t.stages().end());
  }
  const auto expect_in_order = [&](const std::vector<v1::JobEvent>& evs,
                                   const std::string& who) {
    size_t at = 0;
    double overall = 0;
    for (const auto& e : evs) {
      if (!e.has_progress()) continue;
      const auto it = std::find(repair_stages.begin(), repair_stages.end(),
                                e.progress().stage());
      ASSERT_NE(it, repair_stages.end()) << who << ": " << e.progress().stage();
      EXPECT_GE(static_cast<size_t>(it - repair_stages.begin()), at)
          << who << ": " << e.progress().stage();
      at = static_cast<size_t>(it - repair_stages.begin());
      EXPECT_GE(e.progress().overall(), overall) << who;
      overall = e.progress().overall();
    }
    EXPECT_GT(overall, 0.5) << who;
  };
  expect_in_order(events, "parent " + id);
  for (const auto& t : r.tiles()) {
    std::vector<v1::JobEvent> tile_events;
    ASSERT_TRUE(c.Watch(t.job_id(), 0, &tile_events).ok());
    expect_in_order(tile_events, "tile " + t.job_id());
  }
  // The stage table names the fan-out and the fan-in.
  std::set<std::string> stages;
  for (const auto& st : r.stages()) stages.insert(st.stage());
  EXPECT_TRUE(stages.count("tiles") && stages.count("route"))
      << r.DebugString();
}

// Two vantaged on one SQLite store and data dir (a symlink gives the
// second its own port and log file names).
class TwoReplicas : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(::symlink(dir_.File("data").c_str(), dir_.File("data-b").c_str()),
              0);
  }
  void Start(Daemon& d) { ASSERT_TRUE(d.Start()) << d.Log(); }
  void TearDown() override {
    if (HasFailure())
      std::cerr << "--- A ---\n" << a_.Log() << "--- B ---\n" << b_.Log();
  }
  TempDir dir_;
  // One worker each and a short lease: a dead replica's tile is re-leased
  // within 2 s.
  Daemon a_{dir_.File("data"), {"--workers", "1", "--lease-seconds", "2"}};
  Daemon b_{dir_.File("data-b"), {"--workers", "1", "--lease-seconds", "2"}};
};

TEST_F(TwoReplicas, ShareTheTilesOfOneJob) {
  Start(a_);
  Start(b_);
  Client c(a_.Channel());
  const Scenes s = UploadDelft(c);
  const Reference ref = RunUntiled(c, s);
  const std::string id = Submit(c, RepairRequest(s, kTile));
  // Watched through the other replica: the same store.
  Client cb(b_.Channel());
  const v1::Job j = WaitEnded(cb, id);
  ExpectSameAsReference(c, j, ref);
  std::set<std::string> replicas;
  for (const auto& t : j.result().repair().tiles())
    replicas.insert(Replica(t.worker()));
  EXPECT_EQ(replicas.size(), 2u) << j.result().repair().DebugString();
}

TEST_F(TwoReplicas, AKilledReplicasTileIsReleasedAndTheJobFinishes) {
  Start(a_);
  Client c(a_.Channel());
  const Scenes s = UploadDelft(c);
  const Reference ref = RunUntiled(c, s);
  const std::string id = Submit(c, RepairRequest(s, kTile));
  v1::Job j;
  ASSERT_TRUE(c.WaitFor(
      id, [](const v1::Job& x) { return x.state() == v1::JOB_STATE_RUNNING; },
      std::chrono::seconds(60), &j));
  const std::string parent_runner = StartedBy(c, id);
  ASSERT_FALSE(parent_runner.empty());
  Start(b_);
  // Kill B while it runs a tile.
  std::string killed_tile;
  const auto deadline = Clock::now() + std::chrono::seconds(300);
  while (killed_tile.empty() && Clock::now() < deadline) {
    for (const v1::Job& t : Tiles(a_, id)) {
      if (t.state() != v1::JOB_STATE_RUNNING) continue;
      const std::string by = StartedBy(c, t.id());
      if (!by.empty() && by != parent_runner) {
        b_.Kill();
        killed_tile = t.id();
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(killed_tile.empty()) << "B never ran a tile";
  j = WaitEnded(c, id);
  ExpectSameAsReference(c, j, ref);
  bool rerun = false;
  for (const auto& t : j.result().repair().tiles()) {
    if (t.job_id() != killed_tile) continue;
    rerun = true;
    EXPECT_GE(t.attempt(), 2);
    EXPECT_EQ(Replica(t.worker()), parent_runner);
  }
  EXPECT_TRUE(rerun);
}

TEST(DistrictRepair, CancellingTheParentCancelsItsTiles) {
  TempDir dir;
  Daemon d(dir.File("data"), {"--workers", "1"});
  ASSERT_TRUE(d.Start()) << d.Log();
  Client c(d.Channel());
  const Scenes s = UploadDelft(c);
  const std::string id = Submit(c, RepairRequest(s, kTile));
  // Once the first tile runs (the others are queued behind it: one
  // worker), cancel the parent.
  const auto deadline = Clock::now() + std::chrono::seconds(300);
  bool running = false;
  while (!running && Clock::now() < deadline) {
    for (const v1::Job& t : Tiles(d, id))
      running |= t.state() == v1::JOB_STATE_RUNNING;
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(running);
  v1::Job j;
  ASSERT_TRUE(c.Cancel(id, &j).ok());
  j = WaitEnded(c, id, std::chrono::seconds(120));
  EXPECT_EQ(j.state(), v1::JOB_STATE_CANCELLED) << j.error();
  const std::vector<v1::Job> tiles = Tiles(d, id);
  ASSERT_GE(tiles.size(), 2u);
  int cancelled = 0;
  for (const v1::Job& t : tiles) {
    const v1::Job e = WaitEnded(c, t.id(), std::chrono::seconds(60));
    EXPECT_TRUE(Ended(e)) << t.id();
    EXPECT_NE(e.state(), v1::JOB_STATE_FAILED) << e.error();
    cancelled += e.state() == v1::JOB_STATE_CANCELLED;
  }
  // The running tile stops with its parent (unless it was just ending),
  // the queued ones never start.
  EXPECT_GE(cancelled, static_cast<int>(tiles.size()) - 1) << d.Log();
}

}  // namespace
}  // namespace vantage::testing
