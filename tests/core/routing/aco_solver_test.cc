#include "core/routing/aco_solver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::vantage::testing::StatusIs;

std::vector<Eigen::Vector3d> RandomPoints(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1000.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.0);
  return p;
}

TspOptions Iterations(uint64_t seed, int64_t it) {
  TspOptions o;
  o.seed = seed;
  o.max_iterations = it;
  o.time_budget_s = 600;
  return o;
}

TEST(SolveTspAco, ReturnsAValidTourFromStopZero) {
  for (const int n : {1, 2, 3, 4, 9, 60}) {
    EuclideanCost cost(RandomPoints(n, 3 + n));
    NullProgressSink sink;
    auto sol = SolveTspAco(cost, AcoOptions{}, Iterations(1, 5),
                           NeverCancelled(), sink);
    ASSERT_OK(sol);
    EXPECT_OK(ValidatePermutation(n, sol->tour));
    EXPECT_EQ(sol->tour.front(), 0);
    EXPECT_NEAR(sol->length, ClosedTourLength(cost, sol->tour), 1e-9);
    EXPECT_LE(sol->length, sol->initial_length + 1e-9);
  }
}

TEST(SolveTspAco, IsReproducibleWithAnIterationLimit) {
  EuclideanCost cost(RandomPoints(80, 9));
  NullProgressSink sink;
  for (const int cands : {20, 0}) {
    AcoOptions a;
    a.candidates = cands;
    auto x = SolveTspAco(cost, a, Iterations(4, 7), NeverCancelled(), sink);
    auto y = SolveTspAco(cost, a, Iterations(4, 7), NeverCancelled(), sink);
    ASSERT_OK(x);
    ASSERT_OK(y);
    EXPECT_EQ(x->tour, y->tour);
    EXPECT_EQ(x->iterations, 7);
    EXPECT_EQ(x->outcome, TspOutcome::kIterationLimit);
    auto z = SolveTspAco(cost, a, Iterations(5, 7), NeverCancelled(), sink);
    ASSERT_OK(z);
    EXPECT_NE(x->tour, z->tour) << "the seed should matter";
  }
}

TEST(SolveTspAco, BeatsNearestNeighbourOnASmallInstance) {
  // The pheromone feedback must matter: 150 iterations of 40 ants on 40
  // random stops end clearly below the greedy tour from stop 0, and below
  // the colony's own first tour.
  EuclideanCost cost(RandomPoints(40, 21));
  const double nn = ClosedTourLength(cost, NearestNeighbourTour(cost, 0));
  NullProgressSink sink;
  auto sol = SolveTspAco(cost, AcoOptions{}, Iterations(1, 150),
                         NeverCancelled(), sink);
  ASSERT_OK(sol);
  EXPECT_LT(sol->length, nn * 0.97);
  EXPECT_LT(sol->length, sol->initial_length * 0.97);
}

TEST(SolveTspAco, StopsOnTheBudgetAndOnCancel) {
  EuclideanCost cost(RandomPoints(400, 2));
  NullProgressSink sink;
  TspOptions o;
  o.time_budget_s = 0.2;
  auto sol = SolveTspAco(cost, AcoOptions{}, o, NeverCancelled(), sink);
  ASSERT_OK(sol);
  EXPECT_EQ(sol->outcome, TspOutcome::kTimeBudget);
  EXPECT_OK(ValidatePermutation(400, sol->tour));
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(SolveTspAco(cost, AcoOptions{}, o, cancel, sink),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

TEST(SolveTspAco, RejectsBadOptions) {
  EuclideanCost cost(RandomPoints(10, 2));
  NullProgressSink sink;
  for (auto bad :
       {AcoOptions{.rho = 0}, AcoOptions{.rho = 1.5}, AcoOptions{.alpha = -1},
        AcoOptions{.ants = -2}, AcoOptions{.candidates = -1}}) {
    EXPECT_THAT(SolveTspAco(cost, bad, TspOptions{}, NeverCancelled(), sink),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  }
  EuclideanCost big(RandomPoints(kMaxAcoStops + 1, 1));
  EXPECT_THAT(
      SolveTspAco(big, AcoOptions{}, TspOptions{}, NeverCancelled(), sink),
      StatusIs(absl::StatusCode::kInvalidArgument,
               ::testing::HasSubstr("at most")));
}

}  // namespace
}  // namespace vantage::routing
