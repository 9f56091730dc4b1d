#include "core/routing/route_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

std::vector<Eigen::Vector3d> Points(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-200.0, 200.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i)
    p.emplace_back(u(rng), u(rng), 30 + u(rng) * 0.05);
  return p;
}

// Exhaustive oracle over stop orders for a flight from takeoff.
double BestFlight(const std::vector<Eigen::Vector3d>& p,
                  const Eigen::Vector3d& takeoff, bool back) {
  std::vector<int> perm(p.size());
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double len = (p[perm[0]] - takeoff).norm();
    for (size_t i = 1; i < perm.size(); ++i)
      len += (p[perm[i]] - p[perm[i - 1]]).norm();
    if (back) len += (p[perm.back()] - takeoff).norm();
    best = std::min(best, len);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

RouteRequest Request(std::vector<Eigen::Vector3d> stops) {
  RouteRequest r;
  r.stops = std::move(stops);
  r.solver.max_iterations = 300;
  r.solver.time_budget_s = 600;
  return r;
}

TEST(PlanRoute, ClosedTourWithoutTakeoffStartsAtFirstStop) {
  auto req = Request(Points(30, 1));
  NullProgressSink sink;
  auto r = PlanRoute(req, NeverCancelled(), sink);
  ASSERT_OK(r);
  EXPECT_TRUE(r->closed);
  EXPECT_EQ(r->order.front(), 0);
  EXPECT_OK(ValidatePermutation(30, r->order));
}

TEST(PlanRoute, ReturnToTakeoffIsOptimalOnSmallInstances) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    auto req = Request(Points(7, seed));
    req.takeoff = Eigen::Vector3d(0, 0, 0);
    NullProgressSink sink;
    auto r = PlanRoute(req, NeverCancelled(), sink);
    ASSERT_OK(r);
    EXPECT_TRUE(r->closed);
    EXPECT_NEAR(r->length_m, BestFlight(req.stops, *req.takeoff, true), 1e-6);
  }
}

TEST(PlanRoute, OpenPathFromTakeoffIsOptimalOnSmallInstances) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    auto req = Request(Points(7, seed + 20));
    req.takeoff = Eigen::Vector3d(150, -150, 0);
    req.return_to_takeoff = false;
    NullProgressSink sink;
    auto r = PlanRoute(req, NeverCancelled(), sink);
    ASSERT_OK(r);
    EXPECT_FALSE(r->closed);
    EXPECT_OK(ValidatePermutation(7, r->order));
    EXPECT_NEAR(r->length_m, BestFlight(req.stops, *req.takeoff, false), 1e-6);
    EXPECT_GE(r->initial_length_m, r->length_m - 1e-6);
  }
}

TEST(PlanRoute, GeneticAlgorithmGivesAValidRouteNoShorterThanTheOptimum) {
  auto req = Request(Points(7, 3));
  req.takeoff = Eigen::Vector3d(0, 0, 0);
  req.algorithm = RouteRequest::Algorithm::kGenetic;
  req.ga.max_generations = 300;
  NullProgressSink sink;
  auto r = PlanRoute(req, NeverCancelled(), sink);
  ASSERT_OK(r);
  EXPECT_OK(ValidatePermutation(7, r->order));
  EXPECT_GE(r->length_m, BestFlight(req.stops, *req.takeoff, true) - 1e-9);
}

TEST(PlanRoute, HandlesOneAndTwoStops) {
  NullProgressSink sink;
  auto one = Request({{1, 2, 3}});
  one.takeoff = Eigen::Vector3d(0, 0, 0);
  auto r1 = PlanRoute(one, NeverCancelled(), sink);
  ASSERT_OK(r1);
  EXPECT_THAT(r1->order, ::testing::ElementsAre(0));
  EXPECT_NEAR(r1->length_m, 2 * std::sqrt(14.0), 1e-9);
  auto two = Request({{1, 0, 0}, {2, 0, 0}});
  two.takeoff = Eigen::Vector3d(0, 0, 0);
  two.return_to_takeoff = false;
  auto r2 = PlanRoute(two, NeverCancelled(), sink);
  ASSERT_OK(r2);
  EXPECT_THAT(r2->order, ::testing::ElementsAre(0, 1));
  EXPECT_NEAR(r2->length_m, 2.0, 1e-9);
}

TEST(PlanRoute, RejectsEmptyAndNonFinite) {
  NullProgressSink sink;
  EXPECT_THAT(PlanRoute(Request({}), NeverCancelled(), sink),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::_));
  auto bad = Request({{1, 2, std::nan("")}});
  EXPECT_THAT(PlanRoute(bad, NeverCancelled(), sink),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("non-finite")));
}

}  // namespace
}  // namespace vantage::routing
