#include "core/routing/tour_local_search.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/routing/tsp_solver.h"
#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1000.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.0);
  return p;
}

std::vector<int> Shuffled(int n, uint64_t seed) {
  std::vector<int> t(static_cast<size_t>(n));
  std::iota(t.begin(), t.end(), 0);
  std::shuffle(t.begin(), t.end(), std::mt19937_64(seed));
  return t;
}

// Independent length of a closed tour (no solver helper).
double Length(const std::vector<Eigen::Vector3d>& p,
              const std::vector<int>& t) {
  double s = 0;
  for (size_t i = 0; i < t.size(); ++i)
    s += (p[t[i]] - p[t[(i + 1) % t.size()]]).norm();
  return s;
}

// Next/Prev must agree with the array.
void ExpectConsistent(const TourLocalSearch& ls, int n) {
  const auto& t = ls.tour();
  ASSERT_OK(ValidatePermutation(n, t));
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(ls.Next(t[i]), t[(i + 1) % n]);
    EXPECT_EQ(ls.Prev(t[(i + 1) % n]), t[i]);
  }
}

enum class Family { kTwoOpt, kOrOpt, kOr3Opt, kLk };

double Try(TourLocalSearch& ls, Family f, int v) {
  switch (f) {
    case Family::kTwoOpt:
      return ls.TryTwoOpt(v);
    case Family::kOrOpt:
      return ls.TryOrOpt(v);
    case Family::kOr3Opt:
      return ls.TryOr3Opt(v);
    case Family::kLk:
      return ls.TryLinKernighan(v);
  }
  return 0;
}

class EveryMove : public ::testing::TestWithParam<Family> {};

// Each family, applied at every stop of random tours until none applies:
// each move's reported change equals the real change (so it never
// lengthens the tour), and the tour stays a consistent permutation.
TEST_P(EveryMove, ReportsItsExactChangeAndNeverLengthens) {
  int applied = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    const int n = 30 + 17 * static_cast<int>(seed);
    const auto pts = RandomPoints(n, seed);
    EuclideanCost cost(pts);
    const auto cand = CandidateLists(cost, 8);
    TourLocalSearch ls(cost, cand, MoveSet{.lk_depth = 5});
    ls.SetTour(Shuffled(n, seed));
    double len = Length(pts, ls.tour());
    for (int round = 0; round < 50; ++round) {
      bool any = false;
      for (int v = 0; v < n; ++v) {
        const double d = Try(ls, GetParam(), v);
        if (d == 0) continue;
        any = true;
        ++applied;
        ASSERT_LT(d, 0);
        const double now = Length(pts, ls.tour());
        ASSERT_NEAR(now, len + d, 1e-6) << "seed " << seed << " v " << v;
        len = now;
      }
      if (!any) break;
    }
    ExpectConsistent(ls, n);
  }
  EXPECT_GT(applied, 20);
}

INSTANTIATE_TEST_SUITE_P(Families, EveryMove,
                         ::testing::Values(Family::kTwoOpt, Family::kOrOpt,
                                           Family::kOr3Opt, Family::kLk));

// Stops on a line at x = 0..13 (closed by a far stop 14), visited with two
// blocks of four swapped: 0 1 2 [7 8 9 10] [3 4 5 6] 11 12 13 14. Repairing
// that takes one pure segment insertion of a 4-stop block (beyond Or-opt's
// 3); Or-3opt alone must find it and reach the sorted optimum.
std::vector<Eigen::Vector3d> LinePoints() {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 14; ++i) pts.emplace_back(i, 0.001 * (i % 2), 0);
  pts.emplace_back(6.5, -40, 0);
  return pts;
}
const std::vector<int> kSwapped = {0, 1, 2, 7,  8,  9,  10, 3,
                                   4, 5, 6, 11, 12, 13, 14};

TEST(TourLocalSearch, Or3OptRepairsASwappedBlockInOneMove) {
  const auto pts = LinePoints();
  EuclideanCost cost(pts);
  const auto cand = NearestNeighbourLists(cost, 14);
  TourLocalSearch or3(
      cost, cand, MoveSet{.two_opt = false, .or_opt = false, .or_3opt = true});
  or3.SetTour(kSwapped);
  std::vector<int> sorted(15);
  std::iota(sorted.begin(), sorted.end(), 0);
  const double optimum = Length(pts, sorted);
  const double before = Length(pts, kSwapped);
  // The move starts at stop 2 (edge 2-7 broken, 2-3 added).
  const double d = or3.TryOr3Opt(2);
  EXPECT_NEAR(d, optimum - before, 1e-9);
  EXPECT_NEAR(Length(pts, or3.tour()), optimum, 1e-9);
  ExpectConsistent(or3, 15);
}

TEST(TourLocalSearch, LinKernighanReachesTheOptimumFromTheSwappedBlocks) {
  const auto pts = LinePoints();
  EuclideanCost cost(pts);
  const auto cand = NearestNeighbourLists(cost, 14);
  TourLocalSearch lk(
      cost, cand,
      MoveSet{.two_opt = false, .or_opt = false, .lk = true, .lk_depth = 4});
  lk.SetTour(kSwapped);
  lk.PushAll();
  lk.Run();
  std::vector<int> sorted(15);
  std::iota(sorted.begin(), sorted.end(), 0);
  EXPECT_NEAR(Length(pts, lk.tour()), Length(pts, sorted), 1e-9);
  ExpectConsistent(lk, 15);
}

TEST(TourLocalSearch, UndoRestoresTheExactArray) {
  const int n = 200;
  const auto pts = RandomPoints(n, 11);
  EuclideanCost cost(pts);
  const auto cand = CandidateLists(cost, 8);
  TourLocalSearch ls(cost, cand, MoveSet{.or_3opt = true, .lk = true});
  ls.SetTour(Shuffled(n, 3));
  ls.PushAll();
  ls.Run();
  std::mt19937_64 rng(5);
  for (int round = 0; round < 200; ++round) {
    const std::vector<int> before = ls.tour();
    const double len = Length(pts, before);
    ls.StartJournal();
    double d = ls.Kick(rng, 30);
    d += ls.Run();
    ASSERT_NEAR(Length(pts, ls.tour()), len + d, 1e-6);
    if (round % 2 == 0) {
      ls.Undo();
      ASSERT_EQ(ls.tour(), before);
    } else {
      ls.Commit();
    }
    ExpectConsistent(ls, n);
  }
}

TEST(TourLocalSearch, KickSwapsTwoAdjacentSegments) {
  const int n = 40;
  const auto pts = RandomPoints(n, 2);
  EuclideanCost cost(pts);
  const auto cand = NearestNeighbourLists(cost, 5);
  TourLocalSearch ls(cost, cand, MoveSet{});
  std::vector<int> id(n);
  std::iota(id.begin(), id.end(), 0);
  ls.SetTour(id);
  std::mt19937_64 rng(1);
  const double before = Length(pts, id);
  const double d = ls.Kick(rng, 5);
  EXPECT_NEAR(Length(pts, ls.tour()), before + d, 1e-9);
  // Exactly three tour edges differ.
  int changed = 0;
  for (int v = 0; v < n; ++v) {
    const int w = (v + 1) % n;
    if (ls.Next(v) != w && ls.Prev(v) != w) ++changed;
  }
  EXPECT_EQ(changed, 3);
  ExpectConsistent(ls, n);
}

TEST(TourLocalSearch, RunHonoursItsStopFunction) {
  const int n = 2000;
  const auto pts = RandomPoints(n, 4);
  EuclideanCost cost(pts);
  const auto cand = NearestNeighbourLists(cost, 8);
  TourLocalSearch ls(cost, cand, MoveSet{});
  ls.SetTour(Shuffled(n, 1));
  ls.PushAll();
  int polls = 0;
  ls.Run([&] { return ++polls >= 2; });
  EXPECT_EQ(polls, 2);
  ExpectConsistent(ls, n);
}

}  // namespace
}  // namespace vantage::routing
