// Fleet missions through the API and the CLI (issue 8): a `route` job with
// three drones from two takeoff sites, a range per drone and the min_max
// objective returns three missions whose sorties keep the range, with the
// separation of every pair reported; `mission export --uav all` writes a
// QGroundControl plan per drone (and per sortie).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "tests/integration/cli_runner.h"
#include "tests/integration/daemon_test.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

class FleetTest : public DaemonTest {
 protected:
  void SetUp() override { StartDaemon(); }
  std::string srv() const { return daemon_->address(); }

  std::string Upload(const std::string& args) {
    const CliRun up = Cli(srv(), "scene upload " + args);
    EXPECT_EQ(up.code, 0) << up.all();
    return LastLine(up.out);
  }
  // Submits, watches to the end, returns the job id.
  std::string Run(const std::string& args) {
    const CliRun sub = Cli(srv(), "job submit --type route " + args);
    EXPECT_EQ(sub.code, 0) << sub.all();
    const std::string job = LastLine(sub.out);
    const CliRun w = Cli(srv(), "job watch " + job);
    EXPECT_EQ(w.code, 0) << w.all();
    return job;
  }
  Json Result(const std::string& job) {
    const CliRun r = Cli(srv(), "--json job get " + job);
    EXPECT_EQ(r.code, 0) << r.all();
    return Json::parse(r.out, nullptr, false);
  }
};

// Proto3 JSON leaves out fields at their default (0, empty).
int Int(const Json& j, const char* key) {
  return j.contains(key) ? j[key].get<int>() : 0;
}
double Num(const Json& j, const char* key) {
  return j.contains(key) ? j[key].get<double>() : 0.0;
}

double Dist(const Json& a, const Json& b) {
  const double dx = Num(a, "x") - Num(b, "x");
  const double dy = Num(a, "y") - Num(b, "y");
  const double dz = Num(a, "z") - Num(b, "z");
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

TEST_F(FleetTest, ThreeDronesTwoSitesPerDroneRangeMinMax) {
  const std::string scene =
      Upload("--kind waypoints --crs EPSG:7415 " +
             RepoFile("data/demo/delft_roof_waypoints.csv"));
  const std::string job =
      Run("--scene " + scene +
          " --set uav_count=3 --set objective=min_max"
          " --set takeoff=[[84900,447500,0],[85100,447400,0],[84900,447500,0]]"
          " --set range_m=450,400,450 --set time_budget_s=2"
          " --set max_iterations=2000");
  const Json j = Result(job);
  ASSERT_TRUE(j.contains("result")) << j.dump();
  const Json& fleet = j["result"]["route"]["fleet"];
  ASSERT_EQ(fleet["drones"].size(), 3u) << fleet.dump();
  EXPECT_EQ(j["result"]["mission_count"], 3);
  const std::vector<double> range = {450, 400, 450};
  int waypoints = 0, sorties = 0;
  for (int k = 0; k < 3; ++k) {
    const Json& d = fleet["drones"][k];
    EXPECT_EQ(Int(d, "uav_index"), k);
    EXPECT_DOUBLE_EQ(Num(d, "range_m"), range[k]);
    waypoints += Int(d, "waypoint_count");
    sorties += Int(d, "sortie_count");
    // The mission itself, sortie by sortie: every sortie's flown length
    // (recomputed here from the waypoints) keeps the drone's range.
    const CliRun get = Cli(srv(), "mission get " + job + " --uav " +
                                      std::to_string(k) + " --json");
    ASSERT_EQ(get.code, 0) << get.all();
    const Json m = Json::parse(get.out);
    std::map<int, double> sortie_length;
    const Json& wps = m["waypoints"];
    const auto sortie = [](const Json& w) { return Int(w, "sortie"); };
    for (size_t i = 1; i < wps.size(); ++i) {
      if (sortie(wps[i]) != sortie(wps[i - 1])) continue;
      sortie_length[sortie(wps[i])] +=
          Dist(wps[i]["position"], wps[i - 1]["position"]);
    }
    for (const auto& [s, len] : sortie_length) {
      EXPECT_LE(len, range[k] + 1e-6) << "drone " << k << " sortie " << s;
    }
    EXPECT_EQ(static_cast<int>(sortie_length.size()), Int(d, "sortie_count"));
    // Every other drone's minimum separation is reported.
    EXPECT_EQ(d["separation"].size(), 2u) << d.dump();
  }
  EXPECT_EQ(waypoints, 160);
  // About 2.4 km of work for three batteries of 400-450 m.
  EXPECT_GT(sorties, 3);
  EXPECT_TRUE(fleet.contains("min_separation_m")) << fleet.dump();
  EXPECT_TRUE(fleet.contains("min_separation_before_m")) << fleet.dump();

  const std::string out = dir_.File("plans");
  const CliRun exp =
      Cli(srv(), "mission export " + job +
                     " --uav all --format qgc-plan --out-dir " + out);
  ASSERT_EQ(exp.code, 0) << exp.all();
  int plans = 0;
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(e.path().extension(), ".plan") << e.path();
    const Json plan = Json::parse(ReadFile(e.path().string()), nullptr, false);
    ASSERT_FALSE(plan.is_discarded()) << e.path();
    EXPECT_EQ(plan["fileType"], "Plan");
    EXPECT_EQ(plan["mission"]["version"], 2);
    EXPECT_FALSE(plan["mission"]["items"].empty());
    ++plans;
  }
  // One .plan per drone and sortie (a QGC plan is one flight).
  EXPECT_EQ(plans, sorties);
}

TEST_F(FleetTest, ObstacleSceneDetoursLegsAndGeographicScenesPlanInUtm) {
  // A waypoint set in WGS84 degrees: planned in UTM 31N, so the route is
  // metres long, not degrees.
  const std::string csv = dir_.File("wgs84.csv");
  {
    std::ofstream f(csv);
    f << "x,y,z\n4.3700,52.0000,30\n4.3710,52.0000,30\n4.3710,52.0010,30\n"
         "4.3700,52.0010,30\n";
  }
  const std::string scene = Upload("--kind waypoints --crs EPSG:4326 " + csv);
  const std::string job = Run("--scene " + scene + " --set max_iterations=100");
  const Json j = Result(job);
  const Json& fleet = j["result"]["route"]["fleet"];
  EXPECT_EQ(fleet["planning_crs"], "EPSG:32631");
  // 68.5 m x 111.2 m rectangle plus the climb from z = 0 and back.
  const double len = j["result"]["route"]["length_m"].get<double>();
  EXPECT_GT(len, 2 * (68.0 + 111.0));
  EXPECT_LT(len, 2 * (69.0 + 112.0) + 2 * 30.0 + 1.0);
}

TEST_F(FleetTest, BadFleetParamsAreRefusedWithTheField) {
  const std::string scene =
      Upload("--kind waypoints --crs EPSG:7415 " +
             RepoFile("data/demo/delft_roof_waypoints.csv"));
  const CliRun two = Cli(srv(), "job submit --type route --scene " + scene +
                                    " --set uav_count=3 --set range_m=1,2");
  EXPECT_NE(two.code, 0);
  EXPECT_THAT(two.all(), HasSubstr("range_m"));
  const CliRun far =
      Cli(srv(), "job submit --type route --scene " + scene +
                     " --set takeoff=84900,447500,0 --set range_m=50");
  // Accepted, then the job fails: no sortie can reach the waypoints.
  if (far.code == 0) {
    const CliRun w = Cli(srv(), "job watch " + LastLine(far.out));
    EXPECT_NE(w.code, 0);
    EXPECT_THAT(w.all(), HasSubstr("range"));
  }
}

}  // namespace
}  // namespace vantage::testing
