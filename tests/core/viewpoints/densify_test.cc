#include "core/viewpoints/densify.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

#include "tests/support/status_matchers.h"

namespace vantage::viewpoints {
namespace {

// A scripted network: overlap -> (viewpoints, points seen >= 3 times).
NetworkAtOverlap Script(std::map<int, std::pair<int, int>> by_percent,
                        std::vector<double>* asked) {
  return [by_percent, asked](double o)
             -> absl::StatusOr<
                 std::pair<ClusterNetwork, visibility::VisibilityReport>> {
    asked->push_back(o);
    const auto& [n, seen] =
        by_percent.at(static_cast<int>(std::lround(o * 100)));
    ClusterNetwork net;
    net.overlap = o;
    net.viewpoints.resize(static_cast<size_t>(n));
    visibility::VisibilityReport rep;
    rep.eligible = 100;
    rep.seen_enough = seen;
    rep.rate = seen / 100.0;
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

TEST(Densify, RefusesAStepThatGrowsTheNetworkByHalf) {
  std::vector<double> asked;
  // 75 % needs +50 % viewpoints: refused however much it sees; 80 % (+40 %
  // over the kept 70 % network) is accepted by the look-ahead.
  auto r = Densify(Script({{70, {10, 50}},
                           {75, {15, 90}},
                           {80, {14, 80}},
                           {85, {21, 95}},
                           {90, {22, 96}}},
                          &asked),
                   DensifyParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_EQ(r->steps[1].verdict, DensifyVerdict::kTooManyViewpoints);
  EXPECT_EQ(r->steps[2].verdict, DensifyVerdict::kAccepted);
  EXPECT_NEAR(r->network.overlap, 0.80, 1e-9);
  EXPECT_EQ(r->steps[3].verdict,
            DensifyVerdict::kTooManyViewpoints);  // 21 vs 14
}

TEST(Densify, ValidatesParams) {
  std::vector<double> asked;
  DensifyParams p;
  p.max_overlap = 0.99;
  EXPECT_FALSE(Densify(Script({}, &asked), p, NeverCancelled()).ok());
}

}  // namespace
}  // namespace vantage::viewpoints
