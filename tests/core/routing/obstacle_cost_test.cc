#include "core/routing/obstacle_cost.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "core/routing/flight_model.h"
#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::vantage::testing::AddBox;
using ::vantage::testing::Box;
using ::vantage::testing::SegmentHitsBox;

constexpr double kSafety = 5.0;

// Euclidean distance from p to an axis-aligned box (0 inside).
double PointBoxDistance(const Eigen::Vector3d& p, const Box& b) {
  const Eigen::Vector3d q = p.cwiseMax(b.lo).cwiseMin(b.hi);
  return (p - q).norm();
}

// Smallest distance of a polyline to the box, sampled every 1 cm (an
// oracle that shares nothing with Embree).
double PathBoxDistance(const std::vector<Eigen::Vector3d>& path, const Box& b) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t k = 1; k < path.size(); ++k) {
    const double len = (path[k] - path[k - 1]).norm();
    const int steps = std::max(1, static_cast<int>(len / 0.01));
    for (int s = 0; s <= steps; ++s) {
      const double u = static_cast<double>(s) / steps;
      d = std::min(
          d, PointBoxDistance(path[k - 1] + u * (path[k] - path[k - 1]), b));
    }
  }
  return d;
}

double Length(const std::vector<Eigen::Vector3d>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

class ObstacleAwareCostTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A 40 m building between stops 0 and 1, inflated by the safety
    // distance (as repair's dilated scene is).
    geometry::TriangleMesh mesh;
    AddBox(&mesh, Inflated(building_));
    auto rc = visibility::RayCaster::Create(mesh);
    ASSERT_OK(rc);
    rc_ = std::move(*rc);
  }
  static Box Inflated(const Box& b) {
    const Eigen::Vector3d s(kSafety, kSafety, kSafety);
    return {b.lo - s, b.hi + s};
  }
  std::unique_ptr<ObstacleAwareCost> Make(
      std::vector<Eigen::Vector3d> pts,
      const CancelToken& cancel = NeverCancelled()) {
    auto c = ObstacleAwareCost::Create(std::move(pts), *rc_,
                                       ObstacleCostOptions(), cancel);
    EXPECT_OK(c);
    return c.ok() ? std::move(*c) : nullptr;
  }
  const Box building_{{40, -10, 0}, {60, 10, 40}};
  std::unique_ptr<visibility::RayCaster> rc_;
};

TEST_F(ObstacleAwareCostTest, BlockedLegCostsItsDetourAndClearsTheBox) {
  auto cost = Make({{0, 0, 20}, {100, 0, 20}, {0, 60, 20}, {100, 60, 20}});
  ASSERT_NE(cost, nullptr);
  const double c01 = cost->Cost(0, 1);
  EXPECT_GT(c01, 100.0 + 1.0);
  EXPECT_EQ(cost->LegOutcome(0, 1), DetourOutcome::kDetoured);
  const auto path = cost->LegPath(0, 1);
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), Eigen::Vector3d(0, 0, 20));
  EXPECT_EQ(path.back(), Eigen::Vector3d(100, 0, 20));
  EXPECT_NEAR(Length(path), c01, 1e-9);
  for (size_t k = 1; k < path.size(); ++k)
    EXPECT_FALSE(SegmentHitsBox(path[k - 1], path[k], Inflated(building_)));
  EXPECT_GE(PathBoxDistance(path, building_), kSafety - 1e-2);
  // The shortest way is over the roof (45 m inflated top): up 25 m, across,
  // down; the detour is within 15 % of that.
  const double over = 2 * std::hypot(35.0, 25.0) + 30.0;
  EXPECT_LE(c01, 1.15 * over);
  // Symmetric, reversed path the other way.
  EXPECT_EQ(cost->Cost(1, 0), c01);
  auto back = cost->LegPath(1, 0);
  std::reverse(back.begin(), back.end());
  EXPECT_EQ(back, path);
  // The straight length is a lower bound.
  EXPECT_EQ(cost->LowerBound(0, 1), 100.0);
  EXPECT_LE(cost->LowerBound(0, 1), c01);
  // An unblocked leg is its Euclidean length, flown straight.
  EXPECT_EQ(cost->Cost(2, 3), 100.0);
  EXPECT_EQ(cost->LegPath(2, 3).size(), 2u);
  EXPECT_EQ(cost->LegOutcome(2, 3), DetourOutcome::kClear);
  EXPECT_EQ(cost->Cost(2, 2), 0.0);
}

TEST_F(ObstacleAwareCostTest, ComputesOnlyTheLegsAskedForOnce) {
  // Two rows of 10 stops on either side of the building: 100 of the 190
  // legs cross it.
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < 10; ++k) pts.emplace_back(0, -9 + 2 * k, 20);
  for (int k = 0; k < 10; ++k) pts.emplace_back(100, -9 + 2 * k, 20);
  auto cost = Make(pts);
  ASSERT_NE(cost, nullptr);
  EXPECT_EQ(cost->stats().legs_queried, 0);
  // A solver asking for a few candidate legs, some repeatedly.
  for (int rep = 0; rep < 3; ++rep) {
    cost->Cost(0, 10);
    cost->Cost(10, 0);
    cost->Cost(0, 1);
    cost->Cost(5, 15);
  }
  ObstacleCostStats s = cost->stats();
  EXPECT_EQ(s.legs_queried, 3);
  EXPECT_EQ(s.legs_blocked, 2);
  EXPECT_EQ(s.detours, 2);
  EXPECT_GT(s.detour_seconds, 0);
  // LowerBound never touches the scene.
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) cost->LowerBound(i, j);
  EXPECT_EQ(cost->stats().legs_queried, 3);
  const CostModel& lb = cost->lower_bound_model();
  EXPECT_EQ(lb.size(), 20);
  EXPECT_EQ(lb.Cost(0, 10), 100.0);
  EXPECT_EQ(cost->stats().legs_queried, 3);
}

TEST_F(ObstacleAwareCostTest, ConcurrentQueriesAgreeWithSerialOnes) {
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < 6; ++k) pts.emplace_back(0, -10 + 4 * k, 20);
  for (int k = 0; k < 6; ++k) pts.emplace_back(100, -10 + 4 * k, 20);
  auto serial = Make(pts);
  auto shared = Make(pts);
  ASSERT_NE(serial, nullptr);
  ASSERT_NE(shared, nullptr);
  const int n = static_cast<int>(pts.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) shared->Cost((i + t) % n, j);
    });
  }
  for (auto& th : threads) th.join();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      EXPECT_EQ(shared->Cost(i, j), serial->Cost(i, j)) << i << " " << j;
  EXPECT_EQ(shared->stats().legs_queried, n * (n - 1) / 2);
  EXPECT_EQ(shared->stats().legs_blocked, serial->stats().legs_blocked);
  EXPECT_GE(shared->stats().detours, serial->stats().detours);
}

TEST_F(ObstacleAwareCostTest, InfeasibleLegsAreExpensiveAndListed) {
  // Stop 1 sits inside a closed (inflated) shell: no way in.
  geometry::TriangleMesh mesh;
  AddBox(&mesh, {{190, -10, 0}, {210, 10, 40}});
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_OK(rc);
  auto cost =
      ObstacleAwareCost::Create({{150, 0, 20}, {200, 0, 20}}, **rc,
                                ObstacleCostOptions(), NeverCancelled());
  ASSERT_OK(cost);
  const ObstacleCostOptions o;
  EXPECT_EQ((*cost)->Cost(0, 1),
            o.infeasible_factor * 50 + o.infeasible_offset_m);
  EXPECT_EQ((*cost)->LegOutcome(1, 0), DetourOutcome::kInfeasible);
  EXPECT_THAT((*cost)->InfeasibleLegs(),
              ::testing::ElementsAre(std::pair<int, int>(0, 1)));
  EXPECT_EQ((*cost)->stats().infeasible, 1);
  // Also prohibitive in flight time (not the straight 50 m leg's 10 s).
  std::vector<FlightStop> stops(2);
  stops[0].position = {150, 0, 20};
  stops[1].position = {200, 0, 20};
  const FlightParams fp;
  auto time = FlightTimeCost::Create(stops, fp, cost->get());
  ASSERT_OK(time);
  EXPECT_NEAR(time->Cost(0, 1), (*cost)->Cost(0, 1) / fp.speed_m_s, 1e-9);
}

TEST_F(ObstacleAwareCostTest, CancelledLegsAreNotCached) {
  CancelToken cancel;
  cancel.Cancel();
  auto cost = Make({{0, 0, 20}, {100, 0, 20}}, cancel);
  ASSERT_NE(cost, nullptr);
  EXPECT_EQ(cost->Cost(0, 1), 100.0);
  EXPECT_EQ(cost->LegOutcome(0, 1), DetourOutcome::kInfeasible);
  EXPECT_EQ(cost->stats().legs_queried, 0);
}

TEST_F(ObstacleAwareCostTest, RejectsMalformedInput) {
  EXPECT_FALSE(ObstacleAwareCost::Create({{0, std::nan(""), 0}}, *rc_,
                                         ObstacleCostOptions(),
                                         NeverCancelled())
                   .ok());
  ObstacleCostOptions o;
  o.detour.angle_step_rad = 0;
  EXPECT_FALSE(
      ObstacleAwareCost::Create({{0, 0, 0}}, *rc_, o, NeverCancelled()).ok());
  o = ObstacleCostOptions();
  o.infeasible_factor = 0.5;  // would make infeasible legs look cheap
  EXPECT_FALSE(
      ObstacleAwareCost::Create({{0, 0, 0}}, *rc_, o, NeverCancelled()).ok());
}

TEST_F(ObstacleAwareCostTest, FlightTimeFliesTheDetour) {
  const std::vector<Eigen::Vector3d> pts = {
      {0, 0, 20}, {100, 0, 20}, {0, 60, 20}, {100, 60, 20}};
  auto paths = Make(pts);
  ASSERT_NE(paths, nullptr);
  std::vector<FlightStop> stops;
  for (const auto& p : pts) stops.push_back({p, std::nullopt, std::nullopt, 0});
  const FlightParams fp;
  auto straight = FlightTimeCost::Create(stops, fp);
  auto around = FlightTimeCost::Create(stops, fp, paths.get());
  ASSERT_OK(straight);
  ASSERT_OK(around);
  EXPECT_NEAR(around->Cost(2, 3), straight->Cost(2, 3), 1e-12);
  // Stops at every detour vertex, so also slower than the detour's length
  // at cruise speed.
  EXPECT_GT(around->Cost(0, 1), paths->Cost(0, 1) / fp.speed_m_s);
  EXPECT_GT(around->Cost(0, 1), straight->Cost(0, 1));
  EXPECT_EQ(around->Cost(0, 1), around->Cost(1, 0));
  EXPECT_NEAR(around->Cost(0, 1), PolylineTime(paths->LegPath(0, 1), 0, fp),
              1e-12);
  EXPECT_FALSE(FlightTimeCost::Create({stops[0]}, fp, paths.get()).ok());
}

}  // namespace
}  // namespace vantage::routing
