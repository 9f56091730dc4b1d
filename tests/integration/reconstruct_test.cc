// The `reconstruct` job through the API and the CLI (issue 9): a 3D BAG
// block with three drones gives three missions whose every survey waypoint
// carries heading and gimbal pitch and whose legs keep clear of the model
// (checked against the model's own triangles by the independent oracle);
// the views and samples artifacts agree with the summary; ours covers the
// reachable surface with fewer images than the five-direction oblique
// baseline; bad params and wrong scenes are refused with the field.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/reconstruct/target_mesh.h"
#include "tests/integration/cli_runner.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/view_oracle.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

const std::string kBag =
    std::string(VANTAGE_SHARED_DATA) + "/lod2/multi_lod_3dbag.city.json";

class ReconstructTest : public DaemonTest {
 protected:
  void SetUp() override { StartDaemon(); }
  std::string srv() const { return daemon_->address(); }

  std::string Upload(const std::string& args) {
    const CliRun up = Cli(srv(), "scene upload " + args);
    EXPECT_EQ(up.code, 0) << up.all();
    return LastLine(up.out);
  }
  Json Result(const std::string& job) {
    const CliRun r = Cli(srv(), "--json job get " + job);
    EXPECT_EQ(r.code, 0) << r.all();
    return Json::parse(r.out, nullptr, false);
  }
};

double Num(const Json& j, const char* key) {
  return j.contains(key) ? j[key].get<double>() : 0.0;
}

// Closest distance between segment p-q and the model, capped at 50 m
// (far beyond any clearance checked): the segment sampled every 0.25 m,
// each point's exact distance by the independent oracle
// (tests/support/view_oracle.h), which shares no code with the planner.
double SegmentToMesh(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                     const ViewOracle& model) {
  double best = 50.0;
  const int steps = std::max(2, static_cast<int>((q - p).norm() / 0.25));
  for (int s = 0; s <= steps; ++s) {
    const Eigen::Vector3d x = p + (q - p) * (static_cast<double>(s) / steps);
    best = std::min(best, model.DistanceToMesh(x, best).value_or(best));
  }
  return best;
}

TEST_F(ReconstructTest, BagBlockWithThreeDronesClearsTheModel) {
  const std::string scene = Upload("--kind city-model --crs EPSG:7415 " + kBag);
  const double clearance = 6.0, cell = 0.5;
  const CliRun sub =
      Cli(srv(), "job submit --type reconstruct --scene " + scene +
                     " --set uav_count=3 --set gsd_m=0.008 --set "
                     "sample_spacing_m=1.0 --set clearance_m=6 --set "
                     "obstacle_cell_m=0.5 --set time_budget_s=1");
  ASSERT_EQ(sub.code, 0) << sub.all();
  const std::string job = LastLine(sub.out);
  const CliRun w = Cli(srv(), "job watch " + job);
  ASSERT_EQ(w.code, 0) << w.all();
  // Every stage's end is an event.
  for (const char* s : {"samples", "candidates", "select", "precision",
                        "redundancy", "obstacles", "baselines", "route"}) {
    EXPECT_THAT(w.out, HasSubstr(s)) << w.out;
  }
  const Json j = Result(job);
  ASSERT_TRUE(j.contains("result")) << j.dump();
  EXPECT_EQ(j["result"]["mission_count"], 3);
  const Json& r = j["result"]["reconstruct"];
  const int views = r["view_count"].get<int>();
  ASSERT_GT(views, 0);
  EXPECT_GE(Num(r["ours"], "coverage"), 0.95) << r.dump();
  int oblique = 0;
  for (const auto& b : r["baselines"]) {
    if (b["name"] == "oblique_five_direction") oblique = b["images"].get<int>();
  }
  EXPECT_GT(oblique, 0) << r.dump();
  EXPECT_LT(views, oblique) << r.dump();

  auto target =
      reconstruct::LoadTargetMesh(kBag, "cityjson", {}, NeverCancelled());
  ASSERT_TRUE(target.ok()) << target.status();
  const ViewOracle model(target->mesh);
  int survey = 0;
  for (int k = 0; k < 3; ++k) {
    const CliRun get = Cli(srv(), "mission get " + job + " --uav " +
                                      std::to_string(k) + " --json");
    ASSERT_EQ(get.code, 0) << get.all();
    const Json m = Json::parse(get.out);
    const Json& wps = m["waypoints"];
    ASSERT_GE(wps.size(), 2u);
    for (size_t i = 0; i < wps.size(); ++i) {
      const Json& wp = wps[i];
      if (wp.value("role", "") == "WAYPOINT_ROLE_SURVEY") {
        ++survey;
        ASSERT_TRUE(wp.contains("heading_deg")) << wp.dump();
        ASSERT_TRUE(wp.contains("gimbal_pitch_deg")) << wp.dump();
        EXPECT_GE(wp["gimbal_pitch_deg"].get<double>(), -90.0 - 1e-9);
        EXPECT_LE(wp["gimbal_pitch_deg"].get<double>(), 1e-9);
      }
      if (i == 0) continue;
      const Json& pa = wps[i - 1]["position"];
      const Json& pb = wp["position"];
      const Eigen::Vector3d a(Num(pa, "x"), Num(pa, "y"), Num(pa, "z"));
      const Eigen::Vector3d b(Num(pb, "x"), Num(pb, "y"), Num(pb, "z"));
      // Legs avoid the model inflated by the clearance less one voxel
      // (docs/reconstruct.md); the takeoff leg starts on the ground.
      if (wps[i - 1].value("role", "") == "WAYPOINT_ROLE_TAKEOFF") continue;
      EXPECT_GE(SegmentToMesh(a, b, model), clearance - 2 * cell)
          << "uav" << k << " leg " << i;
    }
  }
  EXPECT_EQ(survey, views);

  // The artifacts agree with the summary.
  const CliRun va = Cli(srv(), "job artifact " + job + " views.json");
  ASSERT_EQ(va.code, 0) << va.err;
  const Json vj = Json::parse(va.out);
  ASSERT_EQ(vj["views"].size(), static_cast<size_t>(views));
  for (const auto& v : vj["views"]) {
    EXPECT_GE(v["uav"].get<int>(), 0);
    EXPECT_LT(v["uav"].get<int>(), 3);
    EXPECT_FALSE(v["seen"].empty());
  }
  const CliRun sa = Cli(srv(), "job artifact " + job + " samples.csv");
  ASSERT_EQ(sa.code, 0) << sa.err;
  std::istringstream lines(sa.out);
  std::string line;
  int rows = -1;  // the header
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, r["sample_count"].get<int>());

  // The human view has the comparison table.
  const CliRun human = Cli(srv(), "job get " + job);
  EXPECT_THAT(human.out, HasSubstr("oblique_five"));
  EXPECT_THAT(human.out, HasSubstr("ours"));
}

TEST_F(ReconstructTest, BadParamsAndScenesAreRefused) {
  const std::string scene = Upload("--kind city-model --crs EPSG:7415 " + kBag);
  CliRun sub = Cli(srv(), "job submit --type reconstruct --scene " + scene +
                              " --set gimbal_pitch_min_deg=-10 --set "
                              "gimbal_pitch_max_deg=-20");
  EXPECT_NE(sub.code, 0);
  EXPECT_THAT(sub.all(), HasSubstr("gimbal_pitch_min_deg"));
  sub = Cli(srv(), "job submit --type reconstruct --scene " + scene +
                       " --set gsd_m=-1");
  EXPECT_NE(sub.code, 0);
  EXPECT_THAT(sub.all(), HasSubstr("gsd_m"));
  sub = Cli(srv(), "job submit --type reconstruct --scene " + scene +
                       " --set min_views=0");
  EXPECT_NE(sub.code, 0);
  EXPECT_THAT(sub.all(), HasSubstr("min_views"));
  // A waypoint scene is not a target.
  const std::string wp = Upload("--kind waypoints --crs EPSG:7415 " +
                                RepoFile("data/demo/delft_roof_waypoints.csv"));
  sub = Cli(srv(), "job submit --type reconstruct --scene " + wp);
  EXPECT_NE(sub.code, 0);
  EXPECT_THAT(sub.all(), HasSubstr("target"));
}

}  // namespace
}  // namespace vantage::testing
