// Tests of core/viewpoints/coverage_rules (issue 9).
#include "core/viewpoints/coverage_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/viewpoints/precision.h"

namespace vantage::viewpoints {
namespace {

using visibility::Observation;
using visibility::SampleState;
using visibility::SurfaceSample;
using visibility::ViewPose;

constexpr double kDeg = 3.14159265358979323846 / 180;

// A view at distance 30 m from `target` in the xz plane, `angle_deg` from
// the vertical, looking at it.
ViewPose At(const Eigen::Vector3d& target, double angle_deg) {
  ViewPose p;
  p.position = target + 30 * Eigen::Vector3d(std::sin(angle_deg * kDeg), 0,
                                             std::cos(angle_deg * kDeg));
  visibility::HeadingPitchOf(target - p.position, &p.heading_rad, &p.pitch_rad);
  return p;
}

Observation Obs(int s, double incidence_deg) {
  return Observation{s, static_cast<float>(incidence_deg * kDeg), 30.0f};
}

SurfaceSample Sample(double x, SampleState state = SampleState::kTarget) {
  SurfaceSample s;
  s.position = {x, 0, 0};
  s.state = state;
  return s;
}

TEST(CountedViews, IncidenceBeyondTheBoundIsNotCounted) {
  const std::vector<SurfaceSample> samples = {Sample(0)};
  const std::vector<ViewPose> views = {At({0, 0, 0}, 0), At({0, 0, 0}, 40),
                                       At({0, 0, 0}, -40)};
  const CoverageRules rules;  // 75 deg
  std::vector<std::vector<Observation>> seen = {
      {Obs(0, 0)}, {Obs(0, 76)}, {Obs(0, 74)}};
  EXPECT_EQ(CountedViews(samples, views, seen, rules)[0], 2);
  seen[1] = {Obs(0, 75)};  // at the bound: counts
  EXPECT_EQ(CountedViews(samples, views, seen, rules)[0], 3);
}

TEST(CountedViews, ParallaxBelowTheBoundIsNotCounted) {
  const Eigen::Vector3d x(0, 0, 0);
  const std::vector<SurfaceSample> samples = {Sample(0)};
  const CoverageRules rules;  // 15 deg
  const std::vector<std::vector<Observation>> seen = {{Obs(0, 0)},
                                                      {Obs(0, 10)}};
  // 10 deg parallax: the second view does not count.
  EXPECT_EQ(CountedViews(samples, std::vector<ViewPose>{At(x, 0), At(x, 10)},
                         seen, rules)[0],
            1);
  // 20 deg: it counts.
  EXPECT_EQ(CountedViews(samples, std::vector<ViewPose>{At(x, 0), At(x, 20)},
                         seen, rules)[0],
            2);
  // Against every counted view, in list order: 0, 20, 10 -> the third is
  // 10 deg from both; 0, 10, 20 -> 10 is refused, 20 counts.
  const std::vector<std::vector<Observation>> seen3 = {
      {Obs(0, 0)}, {Obs(0, 20)}, {Obs(0, 10)}};
  EXPECT_EQ(CountedViews(samples,
                         std::vector<ViewPose>{At(x, 0), At(x, 20), At(x, 10)},
                         seen3, rules)[0],
            2);
  const auto sets = CountedViewIndices(
      samples, std::vector<ViewPose>{At(x, 0), At(x, 10), At(x, 20)}, seen3,
      rules);
  ASSERT_EQ(sets.Count(0), 2);
  EXPECT_EQ(sets.Of(0)[0], 0);
  EXPECT_EQ(sets.Of(0)[1], 2);
  // The parallax is at the sample: two views 16 deg apart seen from the
  // sample count even if they are close to each other.
  EXPECT_TRUE(ParallaxAdmits(x, At(x, 16).position,
                             std::vector<Eigen::Vector3d>{At(x, 0).position},
                             15 * kDeg));
  EXPECT_FALSE(ParallaxAdmits(x, At(x, 14).position,
                              std::vector<Eigen::Vector3d>{At(x, 0).position},
                              15 * kDeg));
}

TEST(CountedViews, OnlyObservedSamplesCountAndBadIndicesAreIgnored) {
  const std::vector<SurfaceSample> samples = {Sample(0), Sample(5)};
  const std::vector<ViewPose> views = {At({0, 0, 0}, 0), At({0, 0, 0}, 30)};
  const std::vector<std::vector<Observation>> seen = {
      {Obs(0, 0), Obs(7, 0), Obs(-1, 0)}, {Obs(0, 30), Obs(0, 30)}};
  const auto counts = CountedViews(samples, views, seen, CoverageRules{});
  EXPECT_EQ(counts[0], 2);  // the duplicate observation counts once
  EXPECT_EQ(counts[1], 0);
  // Zero parallax rule: the duplicate still counts once.
  CoverageRules loose;
  loose.min_parallax_rad = 0;
  EXPECT_EQ(CountedViews(samples, views, seen, loose)[0], 2);
  EXPECT_TRUE(CountedViews({}, views, seen, loose).empty());
}

TEST(ScoreNetwork, TinyScene) {
  const CameraModel cam;
  // s0: seen by four views 0, 25, -25, 50 deg (covered, precise);
  // s1: seen by two (not covered, has an ellipsoid);
  // s2: downward, seen by three (not a target);
  // s3: a target nothing sees.
  std::vector<SurfaceSample> samples = {
      Sample(0), Sample(40), Sample(80, SampleState::kDownward), Sample(120)};
  std::vector<ViewPose> views;
  std::vector<std::vector<Observation>> seen;
  for (double a : {0.0, 25.0, -25.0, 50.0}) {
    views.push_back(At(samples[0].position, a));
    seen.push_back({Obs(0, std::abs(a))});
  }
  for (double a : {0.0, 30.0}) {
    views.push_back(At(samples[1].position, a));
    seen.push_back({Obs(1, a)});
  }
  for (double a : {0.0, 30.0, -30.0}) {
    views.push_back(At(samples[2].position, a));
    seen.push_back({Obs(2, std::abs(a))});
  }
  const CoverageRules rules;
  const double threshold = 0.05;
  const NetworkScore score =
      ScoreNetwork(samples, views, seen, rules, cam, 1.0, threshold);
  EXPECT_EQ(score.images, 9);
  EXPECT_EQ(score.targets, 3);
  EXPECT_EQ(score.covered, 1);
  EXPECT_EQ(score.seen, 2);
  EXPECT_DOUBLE_EQ(score.coverage, 1.0 / 3);
  ASSERT_EQ(score.counted_views.size(), 4u);
  EXPECT_EQ(score.counted_views[0], 4);
  EXPECT_EQ(score.counted_views[1], 2);
  EXPECT_EQ(score.counted_views[2], 3);
  EXPECT_EQ(score.counted_views[3], 0);
  // The ellipsoid of s0 from its four counted views.
  const auto cov = IntersectionCovariance(
      samples[0].position,
      std::vector<ViewPose>(views.begin(), views.begin() + 4), cam, 1.0);
  ASSERT_TRUE(cov.has_value());
  const double m0 = EllipsoidOf(*cov).semi_axes(0);
  EXPECT_NEAR(score.semi_major_m[0], m0, 1e-6 * m0);
  EXPECT_TRUE(std::isfinite(score.semi_major_m[1]));
  EXPECT_TRUE(std::isfinite(score.semi_major_m[2]));
  EXPECT_TRUE(std::isnan(score.semi_major_m[3]));
  // Stats over covered targets only (s0).
  EXPECT_NEAR(score.median_semi_major_m, m0, 1e-12);
  EXPECT_NEAR(score.max_semi_major_m, m0, 1e-12);
  EXPECT_NEAR(score.p95_semi_major_m, m0, 1e-12);
  EXPECT_LT(m0, threshold);
  EXPECT_DOUBLE_EQ(score.precise_share, 1.0);
  const NetworkScore strict =
      ScoreNetwork(samples, views, seen, rules, cam, 1.0, m0 / 2);
  EXPECT_DOUBLE_EQ(strict.precise_share, 0.0);
  // The precision uses the counted views only: a fifth view 5 deg from the
  // first (not counted) leaves s0's ellipsoid unchanged.
  views.push_back(At(samples[0].position, 5));
  seen.push_back({Obs(0, 5)});
  const NetworkScore more =
      ScoreNetwork(samples, views, seen, rules, cam, 1.0, threshold);
  EXPECT_EQ(more.counted_views[0], 4);
  EXPECT_FLOAT_EQ(more.semi_major_m[0], score.semi_major_m[0]);
}

TEST(ScoreNetwork, StatsOverSeveralCoveredTargets) {
  const CameraModel cam;
  std::vector<SurfaceSample> samples;
  std::vector<ViewPose> views;
  std::vector<std::vector<Observation>> seen;
  // Four targets, each covered by three views with a growing spread: the
  // ellipsoids shrink with the spread.
  const double spreads[] = {16, 20, 30, 45};
  for (int i = 0; i < 4; ++i) {
    samples.push_back(Sample(100.0 * i));
    for (double a : {-spreads[i], 0.0, spreads[i]}) {
      views.push_back(At(samples[i].position, a));
      seen.push_back({Obs(i, std::abs(a))});
    }
  }
  const NetworkScore s =
      ScoreNetwork(samples, views, seen, CoverageRules{}, cam, 1.0, 1.0);
  ASSERT_EQ(s.covered, 4);
  for (int i = 1; i < 4; ++i)
    EXPECT_LT(s.semi_major_m[i], s.semi_major_m[i - 1]);
  EXPECT_NEAR(s.max_semi_major_m, s.semi_major_m[0], 1e-6);
  EXPECT_NEAR(s.p95_semi_major_m, s.semi_major_m[0], 1e-6);
  EXPECT_NEAR(s.median_semi_major_m,
              0.5 * (s.semi_major_m[1] + s.semi_major_m[2]), 1e-6);
}

}  // namespace
}  // namespace vantage::viewpoints
