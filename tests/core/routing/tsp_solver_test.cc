#include "core/routing/tsp_solver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <numeric>
#include <random>
#include <thread>
#include <tuple>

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

TEST(SolveTsp, HonoursMaxIterationsExactlyAndReproducibly) {
  EuclideanCost cost(RandomPoints(250, 8));
  NullProgressSink sink;
  for (const int64_t iters : {1, 17, 1500}) {
    auto a = SolveTsp(cost, Fixed(2, iters), NeverCancelled(), sink);
    ASSERT_OK(a);
    EXPECT_EQ(a->iterations, iters);
    EXPECT_EQ(a->outcome, TspOutcome::kIterationLimit);
    // A different (still non-binding) budget must not change the result.
    TspOptions o = Fixed(2, iters);
    o.time_budget_s = 120;
    auto b = SolveTsp(cost, o, NeverCancelled(), sink);
    ASSERT_OK(b);
    EXPECT_EQ(a->tour, b->tour) << iters;
  }
}

TEST(SolveTsp, KeepsImprovingUntilTheBudgetWithoutALimit) {
  // The old solver stopped after 50 rounds per stop whatever the budget;
  // with max_iterations = 0 it must run until time_budget_s.
  EuclideanCost cost(RandomPoints(60, 3));
  NullProgressSink sink;
  TspOptions o;
  o.time_budget_s = 0.3;
  o.max_iterations = 0;
  auto sol = SolveTsp(cost, o, NeverCancelled(), sink);
  ASSERT_OK(sol);
  EXPECT_EQ(sol->outcome, TspOutcome::kTimeBudget);
  EXPECT_GE(sol->solve_time_s, 0.3);
}

TEST(SolveTsp, SolvesTwoSeparateGridsOptimally) {
  // Two 10 x 10 unit grids 50 apart (a clustered instance, like viewpoints
  // on two roofs). Any tour crosses the gap at least twice (>= 50 each) and
  // has 198 more edges of length >= 1, so 298 is optimal and attainable.
  std::vector<Eigen::Vector3d> pts;
  for (int g = 0; g < 2; ++g)
    for (int x = 0; x < 10; ++x)
      for (int y = 0; y < 10; ++y) pts.emplace_back(x + g * 59.0, y, 0);
  EuclideanCost cost(pts);
  NullProgressSink sink;
  auto sol = SolveTsp(cost, Fixed(1, 3000), NeverCancelled(), sink);
  ASSERT_OK(sol);
  EXPECT_NEAR(sol->length, 298.0, 1e-6);
  // 2-opt + Or-opt alone from a bad (random) start does not get there.
  std::vector<int> tour(200);
  std::iota(tour.begin(), tour.end(), 0);
  std::shuffle(tour.begin(), tour.end(), std::mt19937_64(3));
  const double local = ImproveTour(cost, NearestNeighbourLists(cost, 8), &tour);
  EXPECT_GT(local, 298.0 + 0.5);
}

TEST(SolveTsp, CancelsWithinMilliseconds) {
  EuclideanCost cost(RandomPoints(3000, 5));
  NullProgressSink sink;
  CancelToken cancel;
  TspOptions o;
  o.time_budget_s = 60;
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    cancel.Cancel();
  });
  const auto t0 = std::chrono::steady_clock::now();
  auto sol = SolveTsp(cost, o, cancel, sink);
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  canceller.join();
  EXPECT_THAT(sol, StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  // Generous bound (sanitizers, shared machines); the point is that it does
  // not run to the 60 s budget.
  EXPECT_LT(s, 10.0);
}

TEST(CandidateLists, HoldTheSpanningTreeEdgesAndAreSortedByCost) {
  // Two clusters: the one tree edge that joins them has alpha 0, so both of
  // its ends list each other although each has 5 nearer stops.
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 6; ++i) pts.emplace_back(i, 0, 0);
  for (int i = 0; i < 6; ++i) pts.emplace_back(105 + i, 0, 0);
  EuclideanCost cost(pts);
  const auto alpha = AlphaNearnessLists(cost, 3);
  EXPECT_NE(std::find(alpha[5].begin(), alpha[5].end(), 6), alpha[5].end());
  EXPECT_NE(std::find(alpha[6].begin(), alpha[6].end(), 5), alpha[6].end());
  const auto nearest = NearestNeighbourLists(cost, 3);
  EXPECT_EQ(std::find(nearest[5].begin(), nearest[5].end(), 6),
            nearest[5].end());
  const auto cand = CandidateLists(cost, 4);
  for (int i = 0; i < 12; ++i) {
    ASSERT_EQ(cand[i].size(), 4u);
    for (size_t k = 1; k < cand[i].size(); ++k)
      EXPECT_LE(cost.Cost(i, cand[i][k - 1]), cost.Cost(i, cand[i][k]));
    for (const int j : cand[i]) EXPECT_NE(j, i);
  }
  EXPECT_NE(std::find(cand[5].begin(), cand[5].end(), 6), cand[5].end());
}

TEST(QuadrantNeighbourLists, TakeTheNearestPerQuadrant) {
  // Stop 0 at the origin; many stops close on +x, one far stop in each of
  // the other quadrants: the far ones must be listed, the +x crowd only 2.
  std::vector<Eigen::Vector3d> pts = {{0, 0, 0}};
  for (int i = 1; i <= 6; ++i) pts.emplace_back(i, 0.5, 0);  // quadrant 0
  pts.emplace_back(-50, 1, 0);                               // 1
  pts.emplace_back(-60, -1, 0);                              // 2
  pts.emplace_back(70, -1, 0);                               // 3
  EuclideanCost cost(pts);
  const auto q = QuadrantNeighbourLists(cost, pts, 2);
  EXPECT_THAT(q[0], ::testing::ElementsAre(1, 2, 7, 8, 9));
  // Wrong size: no lists rather than reading past the end.
  std::vector<Eigen::Vector3d> short_pts(3);
  EXPECT_TRUE(QuadrantNeighbourLists(cost, short_pts, 2)[0].empty());
}

TEST(SolveTsp, RejectsCoordinatesOfTheWrongSize) {
  EuclideanCost cost(RandomPoints(20, 1));
  std::vector<Eigen::Vector3d> pts(19);
  TspOptions o = Fixed(1, 10);
  o.coordinates = &pts;
  NullProgressSink sink;
  EXPECT_THAT(SolveTsp(cost, o, NeverCancelled(), sink),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("coordinates")));
}

TEST(AlphaNearnessLists, MatchABruteForceOracle) {
  // alpha(i, j) recomputed by brute force: the longest edge on the tree path
  // found by a DFS over an independently built MST (Kruskal).
  const auto pts = RandomPoints(40, 77);
  const int n = 40;
  EuclideanCost cost(pts);
  std::vector<std::tuple<double, int, int>> edges;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) edges.emplace_back(cost.Cost(i, j), i, j);
  std::sort(edges.begin(), edges.end());
  std::vector<int> root(n);
  std::iota(root.begin(), root.end(), 0);
  std::function<int(int)> find = [&](int x) {
    return root[x] == x ? x : root[x] = find(root[x]);
  };
  std::vector<std::vector<std::pair<int, double>>> adj(n);
  for (const auto& [c, i, j] : edges) {
    if (find(i) == find(j)) continue;
    root[find(i)] = find(j);
    adj[i].emplace_back(j, c);
    adj[j].emplace_back(i, c);
  }
  const auto lists = AlphaNearnessLists(cost, 5);
  for (int i = 0; i < n; ++i) {
    std::vector<double> beta(n, -1);
    std::function<void(int, int, double)> dfs = [&](int u, int from,
                                                    double mx) {
      beta[u] = mx;
      for (const auto& [v, c] : adj[u])
        if (v != from) dfs(v, u, std::max(mx, c));
    };
    dfs(i, -1, 0);
    std::vector<double> alpha;
    for (int j = 0; j < n; ++j)
      if (j != i) alpha.push_back(cost.Cost(i, j) - beta[j]);
    std::sort(alpha.begin(), alpha.end());
    ASSERT_EQ(lists[i].size(), 5u);
    for (size_t k = 0; k < 5; ++k) {
      const int j = lists[i][k];
      EXPECT_NEAR(cost.Cost(i, j) - beta[j], alpha[k], 1e-9) << i << " " << k;
    }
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
