// Issue 11 ("Also for reports and tickets"): the mission preview PNG through
// a real vantaged, by the CLI (`vantage mission preview JOB --out FILE`)
// and by MissionService.GetMissionPreview: a 3-drone route job and a repair
// job of the shipped Delft sample, decoded back and checked for each
// drone's colour, the footprints and the ROIs; hostile sizes and jobs
// without missions.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/report/palette.h"
#include "tests/integration/cli_runner.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/png_image.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

int CountColour(const PngImage& img, const report::Rgb& c, int tol = 10) {
  return img.Count(c.r, c.g, c.b, tol);
}

class PreviewTest : public DaemonTest {
 protected:
  void SetUp() override { StartDaemon(); }
  std::string srv() const { return daemon_->address(); }

  std::string CliUpload(const std::string& args) {
    const CliRun up = Cli(srv(), "scene upload " + args);
    EXPECT_EQ(up.code, 0) << up.all();
    return LastLine(up.out);
  }
  // The demo's fleet: three drones from two sites (scripts/demo.sh).
  std::string FleetRoute() {
    const std::string scene =
        CliUpload("--kind waypoints --crs EPSG:7415 " +
                  RepoFile("data/demo/delft_roof_waypoints.csv"));
    const CliRun sub =
        Cli(srv(), "job submit --type route --scene " + scene +
                       " --set uav_count=3 --set objective=min_max"
                       " --set takeoff=[[84900,447500,0],[85100,447400,0],"
                       "[84900,447500,0]] --set range_m=450,400,450"
                       " --set time_budget_s=1 --set max_iterations=500");
    EXPECT_EQ(sub.code, 0) << sub.all();
    const std::string job = LastLine(sub.out);
    const CliRun w = Cli(srv(), "job watch " + job);
    EXPECT_EQ(w.code, 0) << w.all();
    return job;
  }

  grpc::Status Preview(const std::string& job, int w, int h,
                       v1::MissionPreview* out) {
    v1::GetMissionPreviewRequest req;
    req.set_job_id(job);
    req.set_width_px(w);
    req.set_height_px(h);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(60));
    return client_->missions().GetMissionPreview(&ctx, req, out);
  }
};

TEST_F(PreviewTest, ThreeDroneRouteThroughTheCli) {
  const std::string job = FleetRoute();
  ASSERT_FALSE(job.empty());
  const std::string path = dir_.File("route.png");
  const CliRun run = Cli(srv(), "mission preview " + job + " --out " + path);
  ASSERT_EQ(run.code, 0) << run.all();
  EXPECT_THAT(run.out, HasSubstr("1600 x 1200"));
  const PngImage img(ReadFile(path));
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.width(), 1600);
  EXPECT_EQ(img.height(), 1200);
  // Every drone in its own palette colour (routes, viewpoints, legend).
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(CountColour(img, report::DroneColour(k)), 500) << "drone " << k;
  }
  // No fourth drone, and no ROIs in a route job (their outline ink).
  EXPECT_LT(CountColour(img, report::DroneColour(3), 4), 20);
  EXPECT_LT(img.Count(0x3A, 0x3A, 0x3A, 3), 2000);

  // Another size; the file is replaced like every download, and --json
  // says what was written.
  const CliRun small = Cli(srv(), "--json mission preview " + job +
                                      " --width 640 --height 480 -o " + path);
  ASSERT_EQ(small.code, 0) << small.all();
  const Json j = Json::parse(small.out, nullptr, false);
  EXPECT_EQ(j.value("path", ""), path);
  EXPECT_EQ(j.value("width_px", 0), 640);
  EXPECT_EQ(j.value("media_type", ""), "image/png");
  const PngImage again(ReadFile(path));
  EXPECT_EQ(again.width(), 640);
  EXPECT_EQ(again.height(), 480);
  EXPECT_EQ(std::filesystem::file_size(path), j.value("bytes", 0u));
}

TEST_F(PreviewTest, RepairJobShowsFootprintsRoisAndTheRoute) {
  v1::Scene city, cloud;
  ASSERT_TRUE(
      client_
          ->Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                   v1::SCENE_KIND_CITY_MODEL, "EPSG:7415", "delft.city.json",
                   &city)
          .ok());
  ASSERT_TRUE(client_
                  ->Upload(ReadFile(SharedData(
                               "ahn3-delft/ahn3_crop_84880_447480_100m.las")),
                           v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "ahn3.las",
                           &cloud, 1 << 20)
                  .ok());
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_REPAIR);
  req.add_scene_ids(city.id());
  req.add_scene_ids(cloud.id());
  req.mutable_repair()->set_seed(1);
  req.mutable_repair()->set_time_budget_s(1);
  v1::SubmitJobResponse resp;
  ASSERT_TRUE(client_->Submit(req, &resp).ok());
  const std::string job = resp.job().id();
  v1::Job done;
  ASSERT_TRUE(client_->WaitFor(
      job,
      [](const v1::Job& j) { return j.state() >= v1::JOB_STATE_SUCCEEDED; },
      std::chrono::seconds(240), &done));
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error();

  v1::MissionPreview p;
  const grpc::Status st = Preview(job, 0, 0, &p);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(p.media_type(), "image/png");
  EXPECT_EQ(p.filename(), job + ".preview.png");
  EXPECT_EQ(p.width_px(), 1600);
  EXPECT_EQ(p.height_px(), 1200);
  const PngImage img(p.png());
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.width(), 1600);
  // Building footprints (grey fill), the route of drone 0, the ROI hatch
  // (dark grey on the light map) are all there.
  EXPECT_GT(img.Count(0xD4, 0xD4, 0xD4, 3), 20000);
  EXPECT_GT(CountColour(img, report::DroneColour(0)), 500);
  // The ROI outlines' ink (text is darker, footprint lines lighter).
  EXPECT_GT(img.Count(0x3A, 0x3A, 0x3A, 3), 5000);
  // The CLI writes the same bytes (deterministic rendering).
  const std::string path = dir_.File("repair.png");
  const CliRun run = Cli(srv(), "mission preview " + job + " -o " + path);
  ASSERT_EQ(run.code, 0) << run.all();
  EXPECT_EQ(ReadFile(path), p.png());
}

TEST_F(PreviewTest, HostileSizesUnknownJobsAndJobsWithoutMissions) {
  v1::MissionPreview p;
  EXPECT_EQ(Preview("job-nope", 0, 0, &p).error_code(),
            grpc::StatusCode::NOT_FOUND);
  const CliRun unknown =
      Cli(srv(), "mission preview job-nope -o " + dir_.File("x.png"));
  EXPECT_EQ(unknown.code, 1);
  EXPECT_THAT(unknown.err, HasSubstr("NOT_FOUND"));
  EXPECT_FALSE(std::filesystem::exists(dir_.File("x.png")));

  // A job still queued or running has no missions yet.
  v1::Scene scene;
  ASSERT_TRUE(client_
                  ->Upload(RandomWaypointsCsv(300, 7), v1::SCENE_KIND_WAYPOINTS,
                           "LOCAL", "wp.csv", &scene)
                  .ok());
  v1::RouteParams rp;
  rp.set_time_budget_s(30);
  const std::string busy = client_->SubmitRoute(scene.id(), rp);
  const grpc::Status pending = Preview(busy, 0, 0, &p);
  EXPECT_EQ(pending.error_code(), grpc::StatusCode::FAILED_PRECONDITION)
      << pending.error_message();
  v1::Job cancelled;
  ASSERT_TRUE(client_->Cancel(busy, &cancelled).ok());

  // Sizes are checked before the job is looked at.
  for (const auto& [w, h] :
       {std::pair{-1, 100}, std::pair{100, -5}, std::pair{100000, 100},
        std::pair{100, 100000}, std::pair{4097, 4096}, std::pair{31, 100}}) {
    const grpc::Status s = Preview("job-nope", w, h, &p);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << w << "x" << h << ": " << s.error_message();
  }
  const CliRun neg = Cli(
      srv(), "mission preview job-nope --width=-3 -o " + dir_.File("y.png"));
  EXPECT_EQ(neg.code, 1) << neg.all();
  EXPECT_THAT(neg.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(neg.err, HasSubstr("width_px"));
}

// The cap itself renders: 4096 x 4096 stays below the 4 MiB a response
// may carry.
TEST_F(PreviewTest, LargestSizeFitsOneResponse) {
  const std::string job = FleetRoute();
  v1::MissionPreview p;
  const grpc::Status st = Preview(job, 4096, 4096, &p);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(p.width_px(), 4096);
  const PngImage img(p.png());
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.height(), 4096);
  EXPECT_LT(p.png().size(), 4u << 20);
}

}  // namespace
}  // namespace vantage::testing
