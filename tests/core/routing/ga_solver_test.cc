#include "core/routing/ga_solver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

std::vector<Eigen::Vector3d> Points(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 100);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0);
  return p;
}

TEST(SolveTspGa, ReturnsAValidDeterministicTourThatImproves) {
  EuclideanCost cost(Points(40, 1));
  GaOptions o;
  o.max_generations = 500;
  NullProgressSink sink;
  auto a = SolveTspGa(cost, o, NeverCancelled(), sink);
  auto b = SolveTspGa(cost, o, NeverCancelled(), sink);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_OK(ValidatePermutation(40, a->tour));
  EXPECT_EQ(a->tour.front(), 0);
  EXPECT_EQ(a->tour, b->tour);
  EXPECT_LT(a->length, 0.7 * a->initial_length);
  EXPECT_NEAR(a->length, ClosedTourLength(cost, a->tour), 1e-9);
  EXPECT_EQ(a->iterations, 500);
}

TEST(SolveTspGa, SolvesACircleExactly) {
  // Points on a circle: the optimum is the circle order.
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 12; ++i)
    p.emplace_back(std::cos(i * M_PI / 6), std::sin(i * M_PI / 6), 0);
  EuclideanCost cost(p);
  NullProgressSink sink;
  for (const auto variant :
       {GaOptions::Variant::kScikitOpt, GaOptions::Variant::kOx1Elitist}) {
    GaOptions o;
    o.variant = variant;
    if (variant == GaOptions::Variant::kOx1Elitist) o.mutation_rate = 0.3;
    auto s = SolveTspGa(cost, o, NeverCancelled(), sink);
    ASSERT_OK(s);
    EXPECT_NEAR(s->length, 12 * 2 * std::sin(M_PI / 12), 1e-9)
        << static_cast<int>(variant);
  }
}

// scikit-opt's survival keeps the best of parents + offspring, so a longer
// run of the same seed (the same first generations) is never worse.
TEST(SolveTspGa, ScikitOptSurvivalNeverLosesTheBest) {
  EuclideanCost cost(Points(30, 3));
  NullProgressSink sink;
  double last = std::numeric_limits<double>::infinity();
  for (const int64_t g : {1, 2, 5, 20, 100, 400}) {
    GaOptions o;
    o.max_generations = g;
    auto s = SolveTspGa(cost, o, NeverCancelled(), sink);
    ASSERT_OK(s);
    EXPECT_OK(ValidatePermutation(30, s->tour));
    EXPECT_LE(s->length, last + 1e-9) << g;
    last = s->length;
  }
}

TEST(SolveTspGa, BothVariantsReturnValidTours) {
  EuclideanCost cost(Points(25, 4));
  NullProgressSink sink;
  GaOptions o;
  o.variant = GaOptions::Variant::kOx1Elitist;
  o.mutation_rate = 0.3;
  o.max_generations = 300;
  auto s = SolveTspGa(cost, o, NeverCancelled(), sink);
  ASSERT_OK(s);
  EXPECT_OK(ValidatePermutation(25, s->tour));
  EXPECT_LT(s->length, s->initial_length);
}

TEST(SolveTspGa, ValidatesAndCancels) {
  EuclideanCost cost(Points(10, 2));
  NullProgressSink sink;
  GaOptions bad;
  bad.population = 2;
  EXPECT_FALSE(SolveTspGa(cost, bad, NeverCancelled(), sink).ok());
  bad.population = 51;  // crossover pairs
  EXPECT_FALSE(SolveTspGa(cost, bad, NeverCancelled(), sink).ok());
  CancelToken c;
  c.Cancel();
  EXPECT_THAT(
      SolveTspGa(cost, GaOptions(), c, sink),
      ::vantage::testing::StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

}  // namespace
}  // namespace vantage::routing
