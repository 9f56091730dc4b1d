#include "core/mission/fleet_missions.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "tests/support/boxes.h"

namespace vantage::mission {
namespace {

using ::testing::HasSubstr;

// A lawn-mower grid of stops at height z over [x0, x0 + w] x [y0, y0 + h].
std::vector<FleetStop> Grid(double x0, double y0, double w, double h,
                            double step, double z) {
  std::vector<FleetStop> out;
  int i = 0;
  for (double y = y0; y <= y0 + h + 1e-9; y += step) {
    for (double x = x0; x <= x0 + w + 1e-9; x += step) {
      FleetStop s;
      s.position = Eigen::Vector3d(x, y, z);
      s.source_index = i++;
      out.push_back(s);
    }
  }
  return out;
}

FleetMissionRequest Request(std::vector<FleetStop> stops) {
  FleetMissionRequest r;
  r.stops = std::move(stops);
  r.crs = "LOCAL";
  r.routing.max_iterations = 300;
  r.routing.time_budget_s = 30;  // the iteration limit ends the run
  return r;
}

absl::StatusOr<FleetMissions> Plan(const FleetMissionRequest& r) {
  NullProgressSink progress;
  return PlanFleetMissions(r, CancelToken(), progress);
}

double SortieLength(const Mission& m, int sortie) {
  double len = 0;
  const MissionWaypoint* prev = nullptr;
  for (const auto& w : m.waypoints) {
    if (w.sortie != sortie) continue;
    if (prev != nullptr) len += (w.position - prev->position).norm();
    prev = &w;
  }
  return len;
}

// Every stop exactly once over all drones, as a photo.
void ExpectEveryStopOnce(const FleetMissions& fm, size_t n) {
  std::multiset<int> seen;
  for (const auto& m : fm.missions) {
    for (const auto& w : m.waypoints) {
      if (w.role == WaypointRole::kSurvey) {
        seen.insert(w.source_index);
        EXPECT_EQ(w.actions.size(), 1u);
      }
    }
  }
  ASSERT_EQ(seen.size(), n);
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(seen.count(static_cast<int>(i)), 1u);
}

TEST(PlanFleetMissions, OneDroneWithoutTakeoffStartsBelowTheFirstWaypoint) {
  const auto fm = Plan(Request(Grid(0, 0, 30, 30, 10, 30)));
  ASSERT_TRUE(fm.ok()) << fm.status();
  ASSERT_EQ(fm->missions.size(), 1u);
  const Mission& m = fm->missions[0];
  EXPECT_EQ(m.home.source, HomeSource::kFirstWaypointDatum);
  EXPECT_EQ(m.home.position, Eigen::Vector3d(0, 0, 0));
  ASSERT_GE(m.waypoints.size(), 16u + 4u);
  // Takeoff on the ground, the climb above it, the photos, back down.
  EXPECT_EQ(m.waypoints.front().role, WaypointRole::kTakeoff);
  EXPECT_EQ(m.waypoints[1].role, WaypointRole::kTransit);
  EXPECT_EQ(m.waypoints[1].position, Eigen::Vector3d(0, 0, 30));
  EXPECT_EQ(m.waypoints.back().role, WaypointRole::kReturn);
  ExpectEveryStopOnce(*fm, 16);
  EXPECT_THAT(fm->notes, ::testing::Contains(HasSubstr("z = 0")));
  // The 4 x 4 grid's optimal closed tour is 16 x 10 m; the climb above the
  // first waypoint, 2 x 30 m.
  EXPECT_NEAR(fm->total_length_m, 160 + 60, 1e-6);
  // Timing: monotone ETAs, each photo waypoint holds hover + capture.
  double prev = -1;
  for (const auto& w : m.waypoints) {
    EXPECT_GE(w.eta_s, prev);
    prev = w.eta_s;
    if (w.role == WaypointRole::kSurvey) {
      EXPECT_DOUBLE_EQ(w.hold_s, 1.5);
    }
  }
  EXPECT_GT(m.flight_time_s, 160 / 8.0 + 16 * 1.5);
  EXPECT_EQ(fm->drones[0].sortie_count, 1);
  EXPECT_TRUE(fm->drones[0].separation.empty());
}

TEST(PlanFleetMissions, RangesAreKeptBySortiesOfEveryDrone) {
  // 231 stops 10 m apart: ~2,300 m of work.
  FleetMissionRequest r = Request(Grid(0, 0, 200, 100, 10, 40));
  r.routing.uav_count = 3;
  r.routing.takeoff = {Eigen::Vector3d(-10, 50, 0), Eigen::Vector3d(210, 50, 0),
                       Eigen::Vector3d(-10, 50, 0)};
  r.routing.range_m = {700, 600, 650};
  r.routing.objective = routing::FleetObjective::kMinMax;
  const auto fm = Plan(r);
  ASSERT_TRUE(fm.ok()) << fm.status();
  ASSERT_EQ(fm->missions.size(), 3u);
  ExpectEveryStopOnce(*fm, 231);
  int sorties = 0;
  for (int k = 0; k < 3; ++k) {
    const Mission& m = fm->missions[static_cast<size_t>(k)];
    EXPECT_EQ(m.home.source, HomeSource::kTakeoffParam);
    const DroneReport& d = fm->drones[static_cast<size_t>(k)];
    ASSERT_EQ(d.sortie_length_m.size(), static_cast<size_t>(d.sortie_count));
    for (int s = 0; s < d.sortie_count; ++s) {
      // Oracle: the flown polyline of the sortie, recomputed.
      const double len = SortieLength(m, s);
      EXPECT_LE(len, r.routing.range_m[static_cast<size_t>(k)] + 1e-6)
          << "drone " << k << " sortie " << s;
      EXPECT_NEAR(len, d.sortie_length_m[static_cast<size_t>(s)], 1e-6);
    }
    sorties += d.sortie_count;
    // Each sortie starts and ends at the drone's home.
    for (const auto& w : m.waypoints) {
      if (w.role == WaypointRole::kTakeoff || w.role == WaypointRole::kReturn) {
        EXPECT_EQ(w.position, r.routing.takeoff[static_cast<size_t>(k)]);
      }
    }
    EXPECT_EQ(d.separation.size(), 2u);
  }
  // ~2,300 m of work cannot fit three batteries of 600-700 m.
  EXPECT_GT(sorties, 3);
  EXPECT_TRUE(std::isfinite(fm->min_separation_m));
}

TEST(PlanFleetMissions, HoldsKeepTwoDronesFromOneSiteApart) {
  FleetMissionRequest r = Request(Grid(0, 0, 100, 60, 20, 30));
  r.routing.uav_count = 2;
  r.routing.takeoff = {Eigen::Vector3d(50, -40, 0)};
  r.deconfliction.separation_m = 10;
  const auto fm = Plan(r);
  ASSERT_TRUE(fm.ok()) << fm.status();
  ExpectEveryStopOnce(*fm, 24);
  EXPECT_TRUE(fm->separated);
  EXPECT_GE(fm->min_separation_m, 10 - 1e-6);
  ASSERT_EQ(fm->drones[0].separation.size(), 1u);
  EXPECT_EQ(fm->drones[0].separation[0].other_uav, 1);
  EXPECT_EQ(fm->drones[1].separation[0].other_uav, 0);
}

TEST(PlanFleetMissions, LegsThroughAnObstacleAreDetouredAndClear) {
  // Two rows of stops with a tower between them.
  std::vector<FleetStop> stops;
  for (int i = 0; i < 4; ++i) {
    FleetStop a, b;
    a.position = Eigen::Vector3d(i * 10.0, 0, 20);
    b.position = Eigen::Vector3d(i * 10.0, 80, 20);
    a.source_index = 2 * i;
    b.source_index = 2 * i + 1;
    stops.push_back(a);
    stops.push_back(b);
  }
  const testing::Box tower{Eigen::Vector3d(5, 30, -1),
                           Eigen::Vector3d(25, 50, 60)};
  const testing::Box inflated{tower.lo - Eigen::Vector3d::Constant(5),
                              tower.hi + Eigen::Vector3d::Constant(5)};
  geometry::TriangleMesh mesh;
  testing::AddBox(&mesh, inflated);
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_TRUE(rc.ok());
  FleetMissionRequest r = Request(stops);
  r.routing.takeoff = {Eigen::Vector3d(0, -30, 0)};
  r.obstacles = rc->get();
  const auto fm = Plan(r);
  ASSERT_TRUE(fm.ok()) << fm.status();
  ExpectEveryStopOnce(*fm, 8);
  EXPECT_GT(fm->colliding_legs, 0);
  EXPECT_GT(fm->obstacle_stats.legs_queried, 0);
  const Mission& m = fm->missions[0];
  for (size_t i = 1; i < m.waypoints.size(); ++i) {
    EXPECT_FALSE(testing::SegmentHitsBox(m.waypoints[i - 1].position,
                                         m.waypoints[i].position, tower))
        << "leg " << i;
  }
}

TEST(PlanFleetMissions, RefusesWhatCannotBeFlown) {
  EXPECT_EQ(Plan(Request({})).status().code(),
            absl::StatusCode::kInvalidArgument);
  FleetMissionRequest r = Request(Grid(0, 0, 20, 20, 10, 30));
  r.routing.uav_count = 2;
  r.routing.takeoff = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                       Eigen::Vector3d::Zero()};
  EXPECT_EQ(Plan(r).status().code(), absl::StatusCode::kInvalidArgument);
  FleetMissionRequest far = Request(Grid(1000, 0, 20, 20, 10, 30));
  far.routing.takeoff = {Eigen::Vector3d::Zero()};
  far.routing.range_m = {500};
  const auto s = Plan(far);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("range"));
  FleetMissionRequest nan = Request(Grid(0, 0, 20, 20, 10, 30));
  nan.stops[3].position.x() = std::nan("");
  EXPECT_EQ(Plan(nan).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PlanFleetMissions, CancelledBeforeItStarts) {
  CancelToken cancel;
  cancel.Cancel();
  NullProgressSink progress;
  FleetMissionRequest r = Request(Grid(0, 0, 100, 100, 10, 30));
  r.routing.max_iterations = 0;
  EXPECT_EQ(PlanFleetMissions(r, cancel, progress).status().code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace vantage::mission
