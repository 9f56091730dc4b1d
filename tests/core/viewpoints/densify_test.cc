#include "core/viewpoints/densify.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tests/support/status_matchers.h"

namespace vantage::viewpoints {
namespace {

// A scripted network: overlap -> (viewpoints, points seen >= 3 times).
// `eligible` surface samples in the cluster.
NetworkAtOverlap Script(std::map<int, std::pair<int, int>> by_percent,
                        std::vector<double>* asked, int eligible = 100) {
  return [by_percent, asked, eligible](double o)
             -> absl::StatusOr<
                 std::pair<ClusterNetwork, visibility::VisibilityReport>> {
    asked->push_back(o);
    const auto& [n, seen] =
        by_percent.at(static_cast<int>(std::lround(o * 100)));
    ClusterNetwork net;
    net.overlap = o;
    net.viewpoints.resize(static_cast<size_t>(n));
    visibility::VisibilityReport rep;
    rep.eligible = eligible;
    rep.seen_enough = seen;
    rep.rate = static_cast<double>(seen) / eligible;
    return std::make_pair(net, rep);
  };
}

TEST(Densify, StopsAfterTwoSmallGainsAndKeepsTheBest) {
  std::vector<double> asked;
  // 75 % gains 10, 80 % and 85 % gain only 2 over it (two misses).
  auto r = Densify(Script({{70, {10, 50}},
                           {75, {12, 60}},
                           {80, {14, 62}},
                           {85, {16, 62}},
                           {90, {18, 90}}},
                          &asked),
                   DensifyParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_NEAR(r->network.overlap, 0.75, 1e-9);
  EXPECT_EQ(r->visibility.seen_enough, 60);
  EXPECT_EQ(asked.size(), 4u);  // 90 % is never tried: two misses in a row
  ASSERT_EQ(r->steps.size(), 4u);
  EXPECT_EQ(r->steps[2].verdict, DensifyVerdict::kSmallGain);
}

TEST(Densify, LookAheadRecoversALateGain) {
  std::vector<double> asked;
  // 75 % no gain, 80 % a big gain over 70 %: accepted by the look-ahead.
  auto r = Densify(Script({{70, {10, 50}},
                           {75, {12, 51}},
                           {80, {14, 70}},
                           {85, {16, 71}},
                           {90, {18, 72}}},
                          &asked),
                   DensifyParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_NEAR(r->network.overlap, 0.80, 1e-9);
  EXPECT_NEAR(r->steps.back().overlap, 0.90, 1e-9);
}

// Sec. 3: +50 % viewpoints over the previous step ends densification with
// the kept set, however much the step sees.
TEST(Densify, AStepThatGrowsTheNetworkByHalfEndsIt) {
  std::vector<double> asked;
  auto r = Densify(Script({{70, {10, 50}},
                           {75, {15, 90}},
                           {80, {16, 95}},
                           {85, {17, 96}},
                           {90, {18, 97}}},
                          &asked),
                   DensifyParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_EQ(r->steps[1].verdict, DensifyVerdict::kTooManyViewpoints);
  EXPECT_NEAR(r->network.overlap, 0.70, 1e-9);
  EXPECT_EQ(asked.size(), 2u);
}

// Growth is measured against the previous step, not the kept network: 75 %
// gains too little, 80 % has +33 % viewpoints over 75 % (but +60 % over the
// kept 70 %) and gains 10 points over the kept network: accepted.
TEST(Densify, GrowthIsMeasuredAgainstThePreviousStep) {
  std::vector<double> asked;
  auto r = Densify(Script({{70, {10, 50}},
                           {75, {12, 51}},
                           {80, {16, 60}},
                           {85, {19, 61}},
                           {90, {22, 61}}},
                          &asked),
                   DensifyParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_EQ(r->steps[2].verdict, DensifyVerdict::kAccepted);
  EXPECT_NEAR(r->network.overlap, 0.80, 1e-9);
}

// Sec. 3's rule is 3 percentage points of the rate whatever the cluster's
// size: +2 points is too little on 100, 1,000 or 10,000 samples, +4 is
// enough. (Counting 3 samples instead accepts the small step on any cluster
// of more than 150 samples.)
TEST(Densify, TheThreePercentRuleIsInRatePointsAtEveryClusterSize) {
  for (const int n : {100, 1000, 10000}) {
    SCOPED_TRACE(n);
    const auto at = [n](double rate) {
      return static_cast<int>(std::lround(rate * n));
    };
    std::vector<double> asked;
    // 75 % and 80 %: +2 points each over 70 % (too little, look-ahead
    // spent): stays at 70 %.
    auto small = Densify(Script({{70, {10, at(0.50)}},
                                 {75, {12, at(0.52)}},
                                 {80, {14, at(0.52)}},
                                 {85, {16, at(0.9)}},
                                 {90, {18, at(0.9)}}},
                                &asked, n),
                         DensifyParams(), NeverCancelled());
    ASSERT_OK(small);
    EXPECT_NEAR(small->network.overlap, 0.70, 1e-9);
    EXPECT_EQ(small->steps[1].verdict, DensifyVerdict::kSmallGain);
    EXPECT_EQ(asked.size(), 3u);
    // +4 points at each step: densified to 90 %.
    auto big = Densify(Script({{70, {10, at(0.50)}},
                               {75, {12, at(0.54)}},
                               {80, {14, at(0.58)}},
                               {85, {16, at(0.62)}},
                               {90, {18, at(0.66)}}},
                              &asked, n),
                       DensifyParams(), NeverCancelled());
    ASSERT_OK(big);
    EXPECT_NEAR(big->network.overlap, 0.90, 1e-9);
  }
}

TEST(Densify, ExactlyThreePointsIsEnough) {
  std::vector<double> asked;
  auto r = Densify(Script({{70, {10, 500}},
                           {75, {12, 530}},
                           {80, {14, 531}},
                           {85, {16, 532}},
                           {90, {18, 533}}},
                          &asked, 1000),
                   DensifyParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_NEAR(r->network.overlap, 0.75, 1e-9);
}

TEST(Densify, ValidatesParams) {
  std::vector<double> asked;
  DensifyParams p;
  p.max_overlap = 0.99;
  EXPECT_FALSE(Densify(Script({}, &asked), p, NeverCancelled()).ok());
}

}  // namespace
}  // namespace vantage::viewpoints
