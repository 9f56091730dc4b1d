#include "core/routing/deconfliction.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::vantage::testing::StatusIs;

TrajectoryPoint Pt(double x, double y, double z, double hold = 0,
                   TrajectoryRole role = TrajectoryRole::kSurvey) {
  TrajectoryPoint p;
  p.position = {x, y, z};
  p.hold_s = hold;
  p.role = role;
  return p;
}
TrajectoryPoint Home(double x, double y, double z = 0, double hold = 0) {
  return Pt(x, y, z, hold, TrajectoryRole::kHome);
}

// Brute-force oracle: the smallest distance sampled every 1 ms over
// [t0, t1], from PositionAt alone.
double SampledMin(const TimedTrajectory& a, const TimedTrajectory& b, double t0,
                  double t1) {
  double best = std::numeric_limits<double>::infinity();
  for (double t = t0; t <= t1; t += 1e-3)
    best = std::min(best, (a.PositionAt(t) - b.PositionAt(t)).norm());
  return best;
}
double SampledMin(const TimedTrajectory& a, const TimedTrajectory& b) {
  return SampledMin(a, b, 0, std::max(a.end_s(), b.end_s()));
}

TimedTrajectory Time(std::vector<TrajectoryPoint> pts) {
  auto tr = TimeParameterize(std::move(pts), FlightParams());
  EXPECT_OK(tr);
  return tr.ok() ? *tr : TimedTrajectory();
}

TEST(DeconflictionParams, TableAndValidation) {
  const auto info = params::DescribeParams<DeconflictionParams>();
  ASSERT_EQ(info.size(), 3u);
  EXPECT_EQ(info[0].name, "separation_m");
  EXPECT_EQ(info[0].default_value, 10.0);
  EXPECT_EQ(info[1].name, "deconfliction");
  EXPECT_EQ(info[1].DefaultText(), "hold");
  EXPECT_THAT(info[1].choices,
              ::testing::ElementsAre("hold", "altitude", "combined", "none"));
  EXPECT_EQ(info[2].name, "deconfliction_max_hold_s");
  DeconflictionParams bad;
  bad.separation_m = -1;
  EXPECT_THAT(
      Deconflict({{Pt(0, 0, 0)}}, FlightParams(), bad, NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(MinSeparation, MatchesABruteForceOracleOnRandomFlights) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-60, 60), h(5, 40), hold(0, 3);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<TrajectoryPoint> pa, pb;
    for (int k = 0; k < 4; ++k)
      pa.push_back(Pt(u(rng), u(rng), h(rng), hold(rng)));
    for (int k = 0; k < 4; ++k)
      pb.push_back(Pt(u(rng), u(rng), h(rng), hold(rng)));
    const auto a = Time(pa), b = Time(pb);
    const ClosestApproach c = MinSeparation(a, b, 0.0);
    const double sampled = SampledMin(a, b);
    // The analytic minimum is never above any sample and within what 1 ms
    // of relative motion (< 25 m/s) can hide.
    EXPECT_LE(c.distance_m, sampled + 1e-9) << trial;
    EXPECT_GE(c.distance_m, sampled - 0.03) << trial;
    EXPECT_NEAR((a.PositionAt(c.time_s) - b.PositionAt(c.time_s)).norm(),
                c.distance_m, 1e-6);
    EXPECT_TRUE(c.position_a.isApprox(a.PositionAt(c.time_s), 1e-9) &&
                c.position_b.isApprox(b.PositionAt(c.time_s), 1e-9))
        << c.position_a.transpose() << " vs "
        << a.PositionAt(c.time_s).transpose() << " b "
        << c.position_b.transpose() << " vs "
        << b.PositionAt(c.time_s).transpose() << " t " << c.time_s << " end "
        << a.end_s() << " " << b.end_s();
  }
}

// Two drones crossing at the origin at the same time.
std::vector<std::vector<TrajectoryPoint>> Crossing() {
  return {{Pt(-100, 0, 30), Pt(100, 0, 30)}, {Pt(0, -100, 30), Pt(0, 100, 30)}};
}

TEST(Deconflict, FindsAndResolvesACrossingByHolding) {
  const auto drones = Crossing();
  const auto a = Time(drones[0]), b = Time(drones[1]);
  // The oracle: they meet (within 1 ms of motion) at the origin.
  EXPECT_LT(SampledMin(a, b), 0.02);
  const ClosestApproach c = MinSeparation(a, b, 10);
  EXPECT_NEAR(c.distance_m, 0, 1e-6);
  EXPECT_NEAR(c.time_s, a.end_s() / 2, 1e-6);
  EXPECT_GE(FirstConflictTime(a, b, 10), 0);

  auto res = Deconflict(drones, FlightParams(), DeconflictionParams(),
                        NeverCancelled());
  ASSERT_OK(res);
  EXPECT_EQ(res->outcome, DeconflictionOutcome::kResolved);
  ASSERT_EQ(res->pairs.size(), 1u);
  const PairSeparation& ps = res->pairs[0];
  EXPECT_EQ(ps.outcome, PairOutcome::kResolved);
  EXPECT_NEAR(ps.before.distance_m, 0, 1e-6);
  EXPECT_GE(ps.after.distance_m, 10.0 - 1e-9);
  const auto& ta = res->trajectories[0];
  const auto& tb = res->trajectories[1];
  EXPECT_GE(SampledMin(ta, tb), 10.0 - 1e-9);
  EXPECT_NEAR(ps.after.distance_m, SampledMin(ta, tb), 0.03);
  // The lower-priority drone waited at its start; drone 0 flies unchanged.
  EXPECT_EQ(res->added_hold_s[0][0], 0);
  const double held = res->added_hold_s[1][0];
  EXPECT_GT(held, 0);
  EXPECT_NEAR(tb.start_s(), held, 1e-12);
  EXPECT_EQ(res->holds_added, 1);
  // The hold is the smallest (to the 1 ms bisection): 5 ms less conflicts.
  auto shorter = drones[1];
  shorter[0].hold_s = held - 5e-3;
  EXPECT_GE(FirstConflictTime(ta, Time(shorter), 10), 0);
}

TEST(Deconflict, StaggersTakeoffsFromASharedSite) {
  const std::vector<std::vector<TrajectoryPoint>> drones = {
      {Home(0, 0), Pt(0, 0, 30), Pt(80, 0, 30, 1.5), Home(0, 0)},
      {Home(0, 0), Pt(0, 0, 30), Pt(-80, 0, 30, 1.5), Home(0, 0)}};
  auto res = Deconflict(drones, FlightParams(), DeconflictionParams(),
                        NeverCancelled());
  ASSERT_OK(res);
  EXPECT_EQ(res->outcome, DeconflictionOutcome::kResolved) << res->message;
  EXPECT_NEAR(res->pairs[0].before.distance_m, 0, 1e-9);
  EXPECT_GT(res->added_hold_s[1][0], 0);  // drone 1 waits on the ground
  const auto& ta = res->trajectories[0];
  const auto& tb = res->trajectories[1];
  // Oracle over the time both are in the air (parked drones at their own
  // shared site do not count).
  const double t0 = std::max(ta.start_s(), tb.start_s());
  const double t1 = std::min(ta.end_s(), tb.end_s());
  ASSERT_LT(t0, t1);
  EXPECT_GE(SampledMin(ta, tb, t0, t1), 10.0 - 1e-9);
  EXPECT_GE(res->pairs[0].after.distance_m, 10.0 - 1e-9);
}

TEST(Deconflict, ReportsAConflictWithALandedDroneAsUnresolved) {
  // Drone 0 lands at its home at (0, 0, 0) early and stays there; drone 1
  // must photograph a point 9.4 m from it afterwards: no hold helps.
  const std::vector<std::vector<TrajectoryPoint>> drones = {
      {Home(0, 0), Pt(0, 0, 20), Home(0, 0)},
      {Home(300, 0, 0, 0), Pt(300, 0, 20), Pt(5, 0, 8, 1.5), Home(300, 0)}};
  DeconflictionParams p;
  p.max_hold_s = 30;
  auto res = Deconflict(drones, FlightParams(), p, NeverCancelled());
  ASSERT_OK(res);
  EXPECT_EQ(res->outcome, DeconflictionOutcome::kUnresolved);
  EXPECT_EQ(res->pairs[0].outcome, PairOutcome::kUnresolved);
  EXPECT_NEAR(res->pairs[0].after.distance_m, std::hypot(5.0, 8.0), 1e-6);
  EXPECT_THAT(res->message, ::testing::HasSubstr("drones 0 and 1"));
}

TEST(Deconflict, AltitudeLayersSeparateTransitsButNeverMoveSurveyPoints) {
  // Takeoff climbs that cross above the origin at the same time.
  const std::vector<std::vector<TrajectoryPoint>> drones = {
      {Home(0, -100), Pt(0, 100, 30, 1.5), Home(0, -100)},
      {Home(-100, 0), Pt(100, 0, 30, 1.5), Home(-100, 0)}};
  DeconflictionParams p;
  p.mode = DeconflictionMode::kAltitude;
  auto layered = Deconflict(drones, FlightParams(), p, NeverCancelled());
  ASSERT_OK(layered);
  EXPECT_LT(layered->pairs[0].before.distance_m, 10);
  EXPECT_EQ(layered->outcome, DeconflictionOutcome::kResolved);
  EXPECT_EQ(layered->holds_added, 0);
  EXPECT_GE(SampledMin(layered->trajectories[0], layered->trajectories[1]),
            10.0 - 1e-9);
  for (size_t d = 0; d < 2; ++d) {
    const auto& pts = layered->trajectories[d].points;
    // Home, up to the layer, across, down to the survey point and back.
    ASSERT_EQ(pts.size(), 7u);
    EXPECT_EQ(pts[1].position.z(), 30.0 + 10.0 * static_cast<double>(d + 1));
    EXPECT_EQ(pts[3].position, drones[d][1].position);
    EXPECT_EQ(pts[3].role, TrajectoryRole::kSurvey);
  }
  // Holding alone resolves it too, but makes a drone wait; combined flies
  // the layers and needs no hold here.
  p.mode = DeconflictionMode::kHold;
  auto held = Deconflict(drones, FlightParams(), p, NeverCancelled());
  ASSERT_OK(held);
  EXPECT_EQ(held->outcome, DeconflictionOutcome::kResolved);
  EXPECT_GT(held->added_hold_s[1][0], 0);
  p.mode = DeconflictionMode::kCombined;
  auto combined = Deconflict(drones, FlightParams(), p, NeverCancelled());
  ASSERT_OK(combined);
  EXPECT_EQ(combined->outcome, DeconflictionOutcome::kResolved);
  EXPECT_EQ(combined->holds_added, 0);
}

TEST(LayerTransits, RewritesOnlyLegsFromAndToHome) {
  // Two sorties with a battery swap at home between them.
  const std::vector<TrajectoryPoint> in = {
      Home(0, 0),         Pt(50, 0, 30, 1.5), Pt(60, 0, 30, 1.5),
      Home(0, 0, 0, 120), Pt(0, 50, 25, 1.5), Home(0, 0)};
  const auto out = LayerTransits(in, 70);
  // Every home leg (4) gains two transit points; 60 -> 50 is survey work
  // and home -> home does not occur.
  ASSERT_EQ(out.size(), in.size() + 8);
  std::vector<Eigen::Vector3d> kept;
  for (const auto& p : out) {
    if (p.role == TrajectoryRole::kTransit) {
      EXPECT_EQ(p.position.z(), 70.0);
      EXPECT_EQ(p.hold_s, 0);
    } else {
      kept.push_back(p.position);
    }
  }
  ASSERT_EQ(kept.size(), in.size());
  for (size_t k = 0; k < in.size(); ++k) EXPECT_EQ(kept[k], in[k].position);
  // Vertical climb above home, then level, then vertical descent.
  EXPECT_EQ(out[1].position, Eigen::Vector3d(0, 0, 70));
  EXPECT_EQ(out[2].position, Eigen::Vector3d(50, 0, 70));
  EXPECT_EQ(out[3].position, in[1].position);
  EXPECT_EQ(out[4].position, in[2].position);
  EXPECT_EQ(out[7].position, in[3].position);
  EXPECT_EQ(out[7].hold_s, 120);
}

TEST(Deconflict, AltitudeCannotSeparateDronesImagingTheSamePlace) {
  const std::vector<std::vector<TrajectoryPoint>> drones = {
      {Home(0, -100), Pt(0, 0, 30, 1.5), Home(0, -100)},
      {Home(0, 100), Pt(3, 0, 30, 1.5), Home(0, 100)}};
  DeconflictionParams p;
  p.mode = DeconflictionMode::kAltitude;
  auto res = Deconflict(drones, FlightParams(), p, NeverCancelled());
  ASSERT_OK(res);
  EXPECT_EQ(res->outcome, DeconflictionOutcome::kUnresolved);
  EXPECT_LT(res->pairs[0].after.distance_m, 10);
  EXPECT_FALSE(res->message.empty());
  // Holding one of them resolves it.
  p.mode = DeconflictionMode::kCombined;
  auto fixed = Deconflict(drones, FlightParams(), p, NeverCancelled());
  ASSERT_OK(fixed);
  EXPECT_EQ(fixed->outcome, DeconflictionOutcome::kResolved);
  EXPECT_GE(SampledMin(fixed->trajectories[0], fixed->trajectories[1]),
            10.0 - 1e-9);
}

TEST(Deconflict, ModeNoneOnlyReports) {
  DeconflictionParams p;
  p.mode = DeconflictionMode::kNone;
  auto res = Deconflict(Crossing(), FlightParams(), p, NeverCancelled());
  ASSERT_OK(res);
  EXPECT_EQ(res->outcome, DeconflictionOutcome::kNotAttempted);
  EXPECT_EQ(res->pairs[0].outcome, PairOutcome::kUnresolved);
  EXPECT_EQ(res->pairs[0].before.distance_m, res->pairs[0].after.distance_m);
  // Far apart: nothing to do.
  auto far = Deconflict(
      {{Pt(0, 0, 30), Pt(10, 0, 30)}, {Pt(0, 500, 30), Pt(10, 500, 30)}},
      FlightParams(), DeconflictionParams(), NeverCancelled());
  ASSERT_OK(far);
  EXPECT_EQ(far->outcome, DeconflictionOutcome::kNoConflict);
  EXPECT_EQ(far->pairs[0].outcome, PairOutcome::kSeparated);
  EXPECT_NEAR(far->pairs[0].after.distance_m, 500, 1e-9);
}

TEST(Deconflict, RejectsMalformedInputAndHonoursCancel) {
  EXPECT_THAT(
      Deconflict({{}}, FlightParams(), DeconflictionParams(), NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(Deconflict({{Pt(0, std::nan(""), 0)}}, FlightParams(),
                         DeconflictionParams(), NeverCancelled()),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(
      Deconflict(Crossing(), FlightParams(), DeconflictionParams(), cancel),
      StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

}  // namespace
}  // namespace vantage::routing
