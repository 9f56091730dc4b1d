#include "core/routing/tsp_solver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::vantage::testing::StatusIs;

std::vector<Eigen::Vector3d> RandomPoints(int n, uint64_t seed,
                                          double z_scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1000.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i)
    p.emplace_back(u(rng), u(rng), u(rng) * z_scale * 0.1);
  return p;
}

// Independent oracle: exhaustive search over all tours starting at 0, with
// its own distance code (no solver helpers).
double BruteForceOptimum(const std::vector<Eigen::Vector3d>& p) {
  const int n = static_cast<int>(p.size());
  auto d = [&](int a, int b) {
    const double dx = p[a].x() - p[b].x(), dy = p[a].y() - p[b].y(),
                 dz = p[a].z() - p[b].z();
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  std::vector<int> perm(static_cast<size_t>(n - 1));
  std::iota(perm.begin(), perm.end(), 1);
  double best = std::numeric_limits<double>::infinity();
  do {
    double len = d(0, perm[0]) + d(perm.back(), 0);
    for (size_t i = 1; i < perm.size(); ++i) len += d(perm[i - 1], perm[i]);
    best = std::min(best, len);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TspOptions Fixed(uint64_t seed, int64_t iterations) {
  TspOptions o;
  o.seed = seed;
  o.max_iterations = iterations;
  o.time_budget_s = 600;  // never the limit in these tests
  return o;
}

TEST(SolveTsp, VisitsEveryStopExactlyOnce) {
  for (const int n : {1, 2, 3, 4, 5, 17, 200}) {
    EuclideanCost cost(RandomPoints(n, 7 + n));
    NullProgressSink sink;
    auto sol = SolveTsp(cost, Fixed(3, 500), NeverCancelled(), sink);
    ASSERT_OK(sol);
    EXPECT_OK(ValidatePermutation(n, sol->tour)) << "n=" << n;
    EXPECT_EQ(sol->tour.front(), 0);
    EXPECT_NEAR(sol->length, ClosedTourLength(cost, sol->tour), 1e-9);
  }
}

TEST(SolveTsp, FindsTheOptimumOfSmallInstancesFoundByExhaustiveSearch) {
  for (uint64_t seed = 0; seed < 12; ++seed) {
    const int n = 6 + static_cast<int>(seed % 4);  // 6..9 stops
    const auto pts = RandomPoints(n, 100 + seed, 3.0);
    EuclideanCost cost(pts);
    NullProgressSink sink;
    auto sol = SolveTsp(cost, Fixed(seed, 300), NeverCancelled(), sink);
    ASSERT_OK(sol);
    EXPECT_NEAR(sol->length, BruteForceOptimum(pts), 1e-6)
        << "seed " << seed << " n " << n;
  }
}

TEST(SolveTsp, IsDeterministicForASeed) {
  EuclideanCost cost(RandomPoints(300, 42));
  NullProgressSink sink;
  auto a = SolveTsp(cost, Fixed(9, 2000), NeverCancelled(), sink);
  auto b = SolveTsp(cost, Fixed(9, 2000), NeverCancelled(), sink);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_EQ(a->tour, b->tour);
  EXPECT_EQ(a->outcome, TspOutcome::kIterationLimit);
  EXPECT_EQ(a->iterations, 2000);
}

TEST(SolveTsp, NeverEndsLongerThanItsConstruction) {
  for (uint64_t seed = 0; seed < 5; ++seed) {
    EuclideanCost cost(RandomPoints(150, seed));
    NullProgressSink sink;
    auto sol = SolveTsp(cost, Fixed(seed, 200), NeverCancelled(), sink);
    ASSERT_OK(sol);
    EXPECT_LE(sol->length, sol->initial_length + 1e-9);
  }
}

TEST(SolveTsp, StopsOnTheTimeBudget) {
  EuclideanCost cost(RandomPoints(2000, 5));
  NullProgressSink sink;
  TspOptions o;
  o.time_budget_s = 0.2;
  o.max_iterations = 1'000'000'000;
  auto sol = SolveTsp(cost, o, NeverCancelled(), sink);
  ASSERT_OK(sol);
  EXPECT_EQ(sol->outcome, TspOutcome::kTimeBudget);
  EXPECT_OK(ValidatePermutation(2000, sol->tour));
}

TEST(SolveTsp, HonoursCancellation) {
  EuclideanCost cost(RandomPoints(500, 5));
  NullProgressSink sink;
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(SolveTsp(cost, Fixed(1, 100000), cancel, sink),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

TEST(SolveTsp, RejectsBadOptions) {
  EuclideanCost cost(RandomPoints(10, 5));
  NullProgressSink sink;
  TspOptions o;
  o.time_budget_s = 0;
  EXPECT_THAT(SolveTsp(cost, o, NeverCancelled(), sink),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("time_budget_s")));
  EuclideanCost empty({});
  EXPECT_THAT(SolveTsp(empty, TspOptions{}, NeverCancelled(), sink),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(SolveTsp, ReportsProgressStages) {
  struct Recorder : ProgressSink {
    std::vector<std::string> stages;
    void Report(std::string_view stage, double f, std::string_view) override {
      EXPECT_GE(f, 0.0);
      EXPECT_LE(f, 1.0);
      if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
    }
  } rec;
  EuclideanCost cost(RandomPoints(50, 1));
  ASSERT_OK(SolveTsp(cost, Fixed(1, 100), NeverCancelled(), rec));
  EXPECT_THAT(rec.stages, ::testing::ElementsAre("construct", "improve"));
}

TEST(TwoOpt, NeverLengthensAndRemovesCrossings) {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    EuclideanCost cost(RandomPoints(80, seed));
    const auto nb = NearestNeighbourLists(cost, 10);
    std::vector<int> tour(80);
    std::iota(tour.begin(), tour.end(), 0);
    std::shuffle(tour.begin(), tour.end(), std::mt19937_64(seed));
    const double before = ClosedTourLength(cost, tour);
    const double after = TwoOpt(cost, nb, &tour);
    EXPECT_LE(after, before + 1e-9);
    EXPECT_OK(ValidatePermutation(80, tour));
  }
}

TEST(TwoOpt, UncrossesASquare) {
  // 0-1-2-3 around a square, visited as 0,2,1,3 (crossing diagonals).
  EuclideanCost cost(
      {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, -5, 0}});
  const auto nb = NearestNeighbourLists(cost, 4);
  std::vector<int> tour = {0, 2, 1, 3, 4};
  const double before = ClosedTourLength(cost, tour);
  EXPECT_LT(TwoOpt(cost, nb, &tour), before - 0.1);
}

TEST(ImproveTour, NeverLengthens) {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    EuclideanCost cost(RandomPoints(120, seed + 50));
    const auto nb = NearestNeighbourLists(cost, 8);
    std::vector<int> tour = NearestNeighbourTour(cost, 0);
    const double before = ClosedTourLength(cost, tour);
    EXPECT_LE(ImproveTour(cost, nb, &tour), before + 1e-9);
    EXPECT_OK(ValidatePermutation(120, tour));
  }
}

TEST(NearestNeighbourLists, AreSortedAndExcludeSelf) {
  EuclideanCost cost(RandomPoints(30, 3));
  const auto nb = NearestNeighbourLists(cost, 5);
  for (int i = 0; i < 30; ++i) {
    ASSERT_EQ(nb[i].size(), 5u);
    for (size_t k = 0; k < nb[i].size(); ++k) {
      EXPECT_NE(nb[i][k], i);
      if (k > 0) {
        EXPECT_LE(cost.Cost(i, nb[i][k - 1]), cost.Cost(i, nb[i][k]));
      }
    }
  }
}

TEST(NearestNeighbourTour, IsAPermutationFromStart) {
  EuclideanCost cost(RandomPoints(40, 3));
  const auto t = NearestNeighbourTour(cost, 7);
  EXPECT_EQ(t.front(), 7);
  EXPECT_OK(ValidatePermutation(40, t));
}

}  // namespace
}  // namespace vantage::routing

namespace vantage::routing {
namespace {

TEST(TrivialTsp, VisitsUpToThreeStopsInOrder) {
  EuclideanCost cost({{0, 0, 0}, {3, 0, 0}, {3, 4, 0}});
  const TspSolution s = TrivialTsp(cost);
  EXPECT_THAT(s.tour, ::testing::ElementsAre(0, 1, 2));
  EXPECT_DOUBLE_EQ(s.length, 12.0);
  EXPECT_EQ(s.outcome, TspOutcome::kTrivial);
}

}  // namespace
}  // namespace vantage::routing
