#include "core/routing/flight_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

TEST(FlightParams, DefaultsAndUnitsAreSi) {
  const FlightParams p;
  EXPECT_EQ(p.speed_m_s, 8.0);
  EXPECT_EQ(p.vertical_speed_m_s, 3.0);
  EXPECT_EQ(p.acceleration_m_s2, 2.0);
  EXPECT_EQ(p.hover_s, 1.0);
  EXPECT_EQ(p.capture_s, 0.5);
  EXPECT_NEAR(p.yaw_rate_rad_s, 60 * kDeg, 1e-12);
  EXPECT_NEAR(p.gimbal_rate_rad_s, 90 * kDeg, 1e-12);
  const auto info = params::DescribeParams<FlightParams>();
  std::vector<std::string> names;
  for (const auto& i : info) names.push_back(i.name);
  EXPECT_THAT(
      names, ::testing::ElementsAre("speed_m_s", "vertical_speed_m_s",
                                    "acceleration_m_s2", "hover_s", "capture_s",
                                    "yaw_rate_deg_s", "gimbal_rate_deg_s"));
  // The table is in degrees at the edge.
  EXPECT_NEAR(info[5].default_value, 60.0, 1e-9);
  EXPECT_OK(params::ValidateParams(p));
  FlightParams bad = p;
  bad.speed_m_s = 0;
  EXPECT_FALSE(params::ValidateParams(bad).ok());
  EXPECT_FALSE(ValidateFlightParams(bad).ok());
  bad = p;
  bad.hover_s = -1;
  EXPECT_FALSE(ValidateFlightParams(bad).ok());
  bad = p;
  bad.yaw_rate_rad_s = std::nan("");
  EXPECT_FALSE(ValidateFlightParams(bad).ok());
}

TEST(StraightLegProfile, TrapezoidOnALongLevelLeg) {
  const FlightParams p;
  const LegProfile leg = StraightLegProfile({0, 0, 50}, {100, 0, 50}, 0, p);
  // 4 s to reach 8 m/s (16 m), 68 m at 8 m/s (8.5 s), 4 s braking.
  EXPECT_NEAR(leg.duration_s, 100.0 / 8 + 8.0 / 2, 1e-12);
  EXPECT_NEAR(leg.t_accel_s, 4.0, 1e-12);
  EXPECT_NEAR(leg.t_cruise_s, 8.5, 1e-12);
  EXPECT_NEAR(leg.DistanceAt(4.0), 16.0, 1e-12);
  EXPECT_NEAR(leg.DistanceAt(leg.duration_s / 2), 50.0, 1e-9);
  EXPECT_NEAR(leg.DistanceAt(leg.duration_s), 100.0, 1e-12);
}

TEST(StraightLegProfile, TriangleOnAShortLeg) {
  const FlightParams p;
  const LegProfile leg = StraightLegProfile({0, 0, 0}, {0, 4, 0}, 0, p);
  EXPECT_NEAR(leg.duration_s, 2 * std::sqrt(4.0 / 2.0), 1e-12);
  EXPECT_EQ(leg.t_cruise_s, 0);
  EXPECT_LT(leg.cruise_m_s, p.speed_m_s);
}

TEST(StraightLegProfile, ClimbsAtTheVerticalSpeedAndSlantsAtTheSaturatingAxis) {
  const FlightParams p;
  const LegProfile climb = StraightLegProfile({0, 0, 0}, {0, 0, 30}, 0, p);
  EXPECT_NEAR(climb.duration_s, 30.0 / 3 + 3.0 / 2, 1e-12);
  const LegProfile down = StraightLegProfile({0, 0, 30}, {0, 0, 0}, 0, p);
  EXPECT_NEAR(down.duration_s, climb.duration_s, 1e-12);
  // 40 m across, 30 m up: at 5 m/s along the line the vertical component is
  // 3 m/s (saturated) and the horizontal one 4 m/s (< 8).
  const LegProfile slant = StraightLegProfile({0, 0, 0}, {40, 0, 30}, 0, p);
  EXPECT_NEAR(slant.v_max_m_s, 5.0, 1e-12);
  EXPECT_NEAR(slant.duration_s, 50.0 / 5 + 5.0 / 2, 1e-12);
  // Slower than the horizontal leg of the same length, faster than the
  // climb of the same length.
  EXPECT_GT(slant.duration_s,
            StraightLegProfile({0, 0, 0}, {50, 0, 0}, 0, p).duration_s);
  EXPECT_LT(slant.duration_s,
            StraightLegProfile({0, 0, 0}, {0, 0, 50}, 0, p).duration_s);
}

TEST(RotationTime, WrapsHeadingsAndTurnsBothAxesTogether) {
  const FlightParams p;
  EXPECT_NEAR(RotationTime(0.0, std::nullopt, kPi, std::nullopt, p), 3.0,
              1e-12);
  EXPECT_NEAR(
      RotationTime(350 * kDeg, std::nullopt, 10 * kDeg, std::nullopt, p),
      20.0 / 60.0, 1e-12);
  EXPECT_NEAR(
      RotationTime(10 * kDeg, std::nullopt, 350 * kDeg, std::nullopt, p),
      20.0 / 60.0, 1e-12);
  // 90 deg of pitch (1 s) while turning 30 deg (0.5 s): 1 s.
  EXPECT_NEAR(RotationTime(0.0, 0.0, 30 * kDeg, -90 * kDeg, p), 1.0, 1e-12);
  // A missing pose costs nothing.
  EXPECT_EQ(RotationTime(std::nullopt, std::nullopt, kPi, -1.0, p), 0.0);
}

TEST(StraightLegProfile, ALongTurnSlowsTheLegDown) {
  const FlightParams p;
  // 2 m takes 2 s; a 180 deg turn takes 3 s.
  const LegProfile leg = StraightLegProfile({0, 0, 0}, {2, 0, 0}, 3.0, p);
  EXPECT_NEAR(leg.translation_s, 2.0, 1e-12);
  EXPECT_NEAR(leg.duration_s, 3.0, 1e-12);
  EXPECT_NEAR(2 * leg.t_accel_s + leg.t_cruise_s, 3.0, 1e-12);
  EXPECT_NEAR(leg.DistanceAt(3.0), 2.0, 1e-12);
  EXPECT_NEAR(leg.DistanceAt(1.5), 1.0, 1e-12);
  EXPECT_LE(leg.accel_m_s2, p.acceleration_m_s2);
  // Turning on the spot.
  const LegProfile spot = StraightLegProfile({1, 1, 1}, {1, 1, 1}, 3.0, p);
  EXPECT_EQ(spot.duration_s, 3.0);
}

TEST(FlightTimeCost, IsSymmetricAndFoldsServiceIntoLegs) {
  const FlightParams p;
  std::vector<FlightStop> stops(4);
  stops[0].position = {0, 0, 0};  // a takeoff site: no service, no pose
  stops[1] = {{0, 0, 40}, 0.0, -kPi / 2, p.SurveyServiceS()};
  stops[2] = {{100, 0, 40}, kPi, -kPi / 2, p.SurveyServiceS()};
  stops[3] = {{100, 0.5, 40}, 0.0, -kPi / 4, p.SurveyServiceS()};
  auto cost = FlightTimeCost::Create(stops, p);
  ASSERT_OK(cost);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(cost->Cost(i, i), 0);
    for (int j = 0; j < 4; ++j) EXPECT_EQ(cost->Cost(i, j), cost->Cost(j, i));
  }
  // Climb 40 m: 40/3 + 1.5 s, plus half of stop 1's service.
  EXPECT_NEAR(cost->Cost(0, 1), 40.0 / 3 + 1.5 + 0.75, 1e-9);
  // The 180 deg turn (3 s) happens during the 16.5 s leg.
  EXPECT_NEAR(cost->LegTime(1, 2), 16.5, 1e-9);
  // 0.5 m (1 s) with a 180 deg turn (3 s): the turn bounds the leg.
  EXPECT_NEAR(cost->LegTime(2, 3), 3.0, 1e-9);
  // A closed tour sums every service exactly once.
  const std::vector<int> tour = {0, 1, 2, 3};
  const double legs = cost->LegTime(0, 1) + cost->LegTime(1, 2) +
                      cost->LegTime(2, 3) + cost->LegTime(3, 0);
  EXPECT_NEAR(ClosedTourLength(*cost, tour), legs + 3 * p.SurveyServiceS(),
              1e-9);
}

TEST(FlightTimeCost, RejectsMalformedStops) {
  const FlightParams p;
  std::vector<FlightStop> stops(2);
  stops[1].service_s = -1;
  EXPECT_FALSE(FlightTimeCost::Create(stops, p).ok());
  stops[1].service_s = 0;
  stops[1].position.x() = std::nan("");
  EXPECT_FALSE(FlightTimeCost::Create(stops, p).ok());
  stops[1].position.x() = 0;
  stops[1].heading_rad = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(FlightTimeCost::Create(stops, p).ok());
  FlightParams bad = p;
  bad.acceleration_m_s2 = -1;
  EXPECT_FALSE(FlightTimeCost::Create({}, bad).ok());
}

TEST(TimeParameterize, GivesEtasAndFollowsTheProfile) {
  const FlightParams p;
  std::vector<TrajectoryPoint> pts(4);
  pts[0].role = TrajectoryRole::kHome;
  pts[0].position = {0, 0, 0};
  pts[0].hold_s = 2.0;  // on the ground before takeoff
  pts[1].position = {0, 0, 30};
  pts[1].heading_rad = 0;
  pts[1].hold_s = 1.5;
  pts[2].position = {100, 0, 30};
  pts[2].heading_rad = kPi / 2;
  pts[2].hold_s = 1.5;
  pts[3].role = TrajectoryRole::kHome;
  pts[3].position = {100, 0, 0};
  auto tr = TimeParameterize(pts, p);
  ASSERT_OK(tr);
  const double climb = 30.0 / 3 + 1.5;
  EXPECT_NEAR(tr->start_s(), 2.0, 1e-12);
  EXPECT_NEAR(tr->arrival_s[1], 2.0 + climb, 1e-9);
  EXPECT_NEAR(tr->departure_s[1], 2.0 + climb + 1.5, 1e-9);
  EXPECT_NEAR(tr->arrival_s[2], tr->departure_s[1] + 16.5, 1e-9);
  EXPECT_NEAR(tr->end_s(), tr->departure_s[2] + climb, 1e-9);
  // Parked before and after.
  EXPECT_EQ(tr->PositionAt(-5), pts[0].position);
  EXPECT_EQ(tr->PositionAt(1.0), pts[0].position);
  EXPECT_EQ(tr->PositionAt(tr->end_s() + 100), pts[3].position);
  // Holding at the waypoints.
  EXPECT_TRUE(tr->PositionAt(tr->arrival_s[2] + 1.0).isApprox(pts[2].position));
  // Half-way along the level leg at half its time (symmetric profile).
  const double mid = tr->departure_s[1] + 16.5 / 2;
  EXPECT_NEAR((tr->PositionAt(mid) - Eigen::Vector3d(50, 0, 30)).norm(), 0,
              1e-9);
  // Continuous, within the speed limits (finite differences at 1 ms).
  const double dt = 1e-3;
  for (double t = 0; t < tr->end_s(); t += dt) {
    const Eigen::Vector3d v = (tr->PositionAt(t + dt) - tr->PositionAt(t)) / dt;
    ASSERT_LE(std::hypot(v.x(), v.y()), p.speed_m_s + 1e-6) << t;
    ASSERT_LE(std::abs(v.z()), p.vertical_speed_m_s + 1e-6) << t;
  }
  // Pieces are contiguous.
  for (size_t k = 1; k < tr->pieces.size(); ++k) {
    EXPECT_NEAR(tr->pieces[k].t0, tr->pieces[k - 1].t1, 1e-9);
    EXPECT_LT(
        (tr->pieces[k].p0 - tr->pieces[k - 1].At(tr->pieces[k - 1].t1)).norm(),
        1e-9);
  }
}

TEST(TimeParameterize, TransitPointsKeepTheHeadingAndTheTurnIsTimed) {
  const FlightParams p;
  std::vector<TrajectoryPoint> pts(3);
  pts[0].position = {0, 0, 10};
  pts[0].heading_rad = 0;
  pts[1].role = TrajectoryRole::kTransit;  // no pose: keeps heading 0
  pts[1].position = {1, 0, 10};
  pts[2].position = {2, 0, 10};
  pts[2].heading_rad = kPi;  // 3 s turn on the last 1 m leg (1.41 s)
  auto tr = TimeParameterize(pts, p);
  ASSERT_OK(tr);
  EXPECT_NEAR(tr->arrival_s[1], 2 * std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(tr->arrival_s[2] - tr->arrival_s[1], 3.0, 1e-9);
}

TEST(TimeParameterize, RejectsMalformedInput) {
  const FlightParams p;
  EXPECT_FALSE(TimeParameterize({}, p).ok());
  std::vector<TrajectoryPoint> pts(2);
  pts[1].hold_s = -1;
  EXPECT_FALSE(TimeParameterize(pts, p).ok());
  pts[1].hold_s = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(TimeParameterize(pts, p).ok());
  pts[1].hold_s = 0;
  pts[1].position.z() = std::nan("");
  EXPECT_FALSE(TimeParameterize(pts, p).ok());
  pts[1].position.z() = 0;
  pts[1].gimbal_pitch_rad = std::nan("");
  EXPECT_FALSE(TimeParameterize(pts, p).ok());
  // One point: parked there for ever.
  auto one = TimeParameterize({TrajectoryPoint{}}, p);
  ASSERT_OK(one);
  EXPECT_EQ(one->end_s(), 0);
  EXPECT_TRUE(one->pieces.empty());
}

}  // namespace
}  // namespace vantage::routing
