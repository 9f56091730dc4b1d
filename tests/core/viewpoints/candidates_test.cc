// Tests of core/viewpoints/candidates (issue 9) and of the independent view
// oracle (tests/support/view_oracle) the reconstruct tests check plans with.
#include "core/viewpoints/candidates.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <set>

#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"
#include "tests/support/view_oracle.h"

namespace vantage::viewpoints {
namespace {

using geometry::TriangleMesh;
using visibility::CameraFrame;
using visibility::Observation;
using visibility::SampleState;
using visibility::SurfaceSample;
using visibility::ViewPose;

constexpr double kDeg = std::numbers::pi / 180;

// One sample per triangle at its centroid (a stand-in for the Poisson-disk
// sampler, which another part implements); downward facets marked.
std::vector<SurfaceSample> CentroidSamples(const TriangleMesh& m) {
  std::vector<SurfaceSample> out;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& f = m.triangles[t];
    SurfaceSample s;
    s.position = (m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3;
    s.normal = m.Normal(t);
    s.facet = static_cast<int32_t>(t);
    s.state =
        s.normal.z() < -0.98 ? SampleState::kDownward : SampleState::kTarget;
    out.push_back(s);
  }
  return out;
}

std::unique_ptr<visibility::RayCaster> Caster(const TriangleMesh& m) {
  auto rc = visibility::RayCaster::Create(m);
  EXPECT_TRUE(rc.ok()) << rc.status();
  return rc.ok() ? std::move(*rc) : nullptr;
}

// What a view sees of `samples` (indices `subset`), computed here with the
// ray caster and the camera frame (ViewVisibility belongs to another part):
// in the image, within [0.5, max_distance] m, under 89 deg, unoccluded.
std::vector<Observation> Observe(const visibility::RayCaster& rc,
                                 std::span<const SurfaceSample> samples,
                                 std::span<const int> subset,
                                 const ViewPose& pose, const CameraModel& cam,
                                 double max_distance) {
  const CameraFrame frame(pose, cam);
  std::vector<Observation> cand;
  std::vector<Eigen::Vector3d> targets;
  for (const int i : subset) {
    const SurfaceSample& s = samples[static_cast<size_t>(i)];
    const Eigen::Vector3d to_cam = pose.position - s.position;
    const double dist = to_cam.norm();
    if (dist < 0.5 || dist > max_distance) continue;
    const double inc =
        std::acos(std::clamp(to_cam.dot(s.normal) / dist, -1.0, 1.0));
    if (inc > 89 * kDeg || !frame.InImage(s.position)) continue;
    cand.push_back({i, static_cast<float>(inc), static_cast<float>(dist)});
    targets.push_back(s.position);
  }
  std::vector<uint8_t> clear;
  rc.ClearBatch(pose.position, targets, &clear);
  std::vector<Observation> out;
  for (size_t k = 0; k < cand.size(); ++k) {
    if (clear[k]) out.push_back(cand[k]);
  }
  return out;
}

CandidateParams Params() {
  CandidateParams p;
  p.distance_m = 30;
  p.anchor_spacing_m = 4;
  p.tilt_rad = 30 * kDeg;
  p.tilt_directions = 4;
  return p;
}

TEST(NormalCandidates, OnTheNormalAtTheDistanceLookingAtTheAnchor) {
  const TriangleMesh mesh = testing::LShapedBuilding(2.0);
  const auto samples = CentroidSamples(mesh);
  const CandidateParams params = Params();
  const auto cands = NormalCandidates(samples, params, 7);
  ASSERT_FALSE(cands.empty());
  ASSERT_EQ(cands.size() % 5, 0u);
  const CameraModel cam;
  for (size_t g = 0; g < cands.size(); g += 5) {
    const int32_t a = cands[g].anchor_sample;
    ASSERT_GE(a, 0);
    const SurfaceSample& s = samples[static_cast<size_t>(a)];
    EXPECT_EQ(s.state, SampleState::kTarget);
    std::vector<Eigen::Vector3d> rays;
    for (size_t k = g; k < g + 5; ++k) {
      const Candidate& c = cands[k];
      EXPECT_EQ(c.anchor_sample, a);
      EXPECT_EQ(c.source, ViewSource::kNormal);
      const Eigen::Vector3d m = c.pose.position - s.position;
      EXPECT_NEAR(m.norm(), params.distance_m, 1e-9);
      // Looks at it: the anchor projects to the principal point.
      const auto px = CameraFrame(c.pose, cam).Project(s.position);
      ASSERT_TRUE(px.has_value());
      EXPECT_NEAR(px->norm(), 0, 1e-6);
      const double angle =
          std::acos(std::clamp(m.normalized().dot(s.normal), -1.0, 1.0));
      EXPECT_NEAR(angle, k == g ? 0.0 : params.tilt_rad, 1e-9);
      if (k > g) rays.push_back(m.normalized());
    }
    // The tilted rays are spread evenly around the normal (90 deg apart).
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d u = rays[k] - rays[k].dot(s.normal) * s.normal;
      const Eigen::Vector3d v =
          rays[(k + 1) % 4] - rays[(k + 1) % 4].dot(s.normal) * s.normal;
      EXPECT_NEAR(std::acos(u.normalized().dot(v.normalized())), 90 * kDeg,
                  1e-9);
    }
  }
}

TEST(NormalCandidates, ThinningKeepsTheSpacingCoversEverySampleAndIsSeeded) {
  const TriangleMesh mesh = testing::CourtyardBuilding(2.0);
  const auto samples = CentroidSamples(mesh);
  CandidateParams params = Params();
  params.tilt_directions = 0;
  const auto cands = NormalCandidates(samples, params, 3);
  std::vector<int32_t> anchors;
  for (const auto& c : cands) anchors.push_back(c.anchor_sample);
  ASSERT_GT(anchors.size(), 50u);
  EXPECT_TRUE(std::is_sorted(anchors.begin(), anchors.end()));
  for (size_t i = 0; i < anchors.size(); ++i) {
    const auto& p = samples[static_cast<size_t>(anchors[i])];
    EXPECT_EQ(p.state, SampleState::kTarget);
    for (size_t j = i + 1; j < anchors.size(); ++j) {
      ASSERT_GE((samples[static_cast<size_t>(anchors[j])].position - p.position)
                    .norm(),
                params.anchor_spacing_m)
          << anchors[i] << " " << anchors[j];
    }
  }
  // Maximal: every target sample lies within the spacing of an anchor.
  for (const auto& s : samples) {
    if (s.state != SampleState::kTarget) continue;
    double nearest = 1e9;
    for (const int32_t a : anchors)
      nearest = std::min(
          nearest,
          (samples[static_cast<size_t>(a)].position - s.position).norm());
    ASSERT_LT(nearest, params.anchor_spacing_m);
  }
  // Deterministic for the seed, another seed another subset.
  const auto again = NormalCandidates(samples, params, 3);
  ASSERT_EQ(again.size(), cands.size());
  for (size_t i = 0; i < cands.size(); ++i)
    EXPECT_EQ(again[i].anchor_sample, cands[i].anchor_sample);
  const auto other = NormalCandidates(samples, params, 4);
  std::vector<int32_t> other_anchors;
  for (const auto& c : other) other_anchors.push_back(c.anchor_sample);
  EXPECT_NE(other_anchors, anchors);
  // Spacing 0: every target sample is an anchor.
  params.anchor_spacing_m = 0;
  size_t targets = 0;
  for (const auto& s : samples) targets += s.state == SampleState::kTarget;
  EXPECT_EQ(NormalCandidates(samples, params, 3).size(), targets);
  // No distance, no candidates.
  params.distance_m = 0;
  EXPECT_TRUE(NormalCandidates(samples, params, 3).empty());
}

TEST(HemisphereCandidates, RingsTimesSectorsPlusThePoleAtTheRadius) {
  geometry::Aabb box;
  box.Extend({10, 20, 2});
  box.Extend({50, 50, 17});
  CandidateParams params = Params();
  params.hemisphere_rings = 3;
  params.hemisphere_sectors = 8;
  const auto cands = HemisphereCandidates(box, params);
  ASSERT_EQ(cands.size(), 3u * 8 + 1);
  const Eigen::Vector3d base(30, 35, 2), centre(30, 35, 9.5);
  const double radius = 0.5 * std::hypot(40.0, 30.0) + 30;
  const CameraModel cam;
  std::set<long> latitudes;
  for (const auto& c : cands) {
    EXPECT_EQ(c.source, ViewSource::kHemisphere);
    EXPECT_EQ(c.anchor_sample, -1);
    EXPECT_NEAR((c.pose.position - base).norm(), radius, 1e-9);
    EXPECT_GT(c.pose.position.z(), base.z() + 1);  // no ring on the ground
    const auto px = CameraFrame(c.pose, cam).Project(centre);
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->norm(), 0, 1e-6);
    latitudes.insert(std::lround((c.pose.position.z() - base.z()) * 1000));
  }
  EXPECT_EQ(latitudes.size(), 4u);  // three rings and the pole
  EXPECT_NEAR(cands.back().pose.pitch_rad, -90 * kDeg, 1e-12);
  EXPECT_NEAR((cands.back().pose.position - base).z(), radius, 1e-9);
  params.hemisphere_rings = 0;
  EXPECT_TRUE(HemisphereCandidates(box, params).empty());
  EXPECT_TRUE(HemisphereCandidates(geometry::Aabb(), Params()).empty());
}

TEST(ViewFilter, EachPoseVerdictFromAConstructedPose) {
  // A 20 x 20 x 15 m box on the ground.
  TriangleMesh mesh;
  testing::AddBox(&mesh, {{0, 0, 0}, {20, 20, 15}});
  const auto rc = Caster(mesh);
  CandidateParams params = Params();
  params.safety_altitude_m = 10;
  params.clearance_m = 5;
  const ViewFilter filter(rc.get(), 0.0, params);
  auto pose = [](double x, double y, double z, double pitch_deg) {
    ViewPose p;
    p.position = {x, y, z};
    p.pitch_rad = pitch_deg * kDeg;
    return p;
  };
  EXPECT_EQ(filter.CheckPose(pose(-30, 10, 20, -30)), ViewVerdict::kOk);
  EXPECT_EQ(filter.CheckPose(pose(10, 10, 15 + 30, -90)), ViewVerdict::kOk);
  EXPECT_EQ(filter.CheckPose(pose(-30, 10, 9.9, -10)),
            ViewVerdict::kBelowSafetyAltitude);
  EXPECT_EQ(filter.CheckPose(pose(-30, 10, 10.1, -10)), ViewVerdict::kOk);
  EXPECT_EQ(filter.CheckPose(pose(-30, 10, 20, 5)), ViewVerdict::kGimbalRange);
  EXPECT_EQ(filter.CheckPose(pose(-30, 10, 20, -95)),
            ViewVerdict::kGimbalRange);
  // 4.9 m from the west wall, then 5.1 m; 3 m above the roof.
  EXPECT_EQ(filter.CheckPose(pose(-4.9, 10, 12, -10)),
            ViewVerdict::kTooCloseToModel);
  EXPECT_EQ(filter.CheckPose(pose(-5.1, 10, 12, -10)), ViewVerdict::kOk);
  EXPECT_EQ(filter.CheckPose(pose(10, 10, 18, -90)),
            ViewVerdict::kTooCloseToModel);
  // Inside the box, 3 m under the roof; and at its centre, 7.5 m from
  // every face (farther than the clearance, but inside).
  EXPECT_EQ(filter.CheckPose(pose(10, 10, 12, -90)),
            ViewVerdict::kTooCloseToModel);
  params.safety_altitude_m = 0;
  EXPECT_EQ(ViewFilter(rc.get(), 0.0, params).CheckPose(pose(10, 10, 7.5, -90)),
            ViewVerdict::kTooCloseToModel);
  params.clearance_m = 0;  // no clearance asked: still not inside
  EXPECT_EQ(ViewFilter(rc.get(), 0.0, params).CheckPose(pose(10, 10, 7.5, -90)),
            ViewVerdict::kTooCloseToModel);
  EXPECT_EQ(ViewFilter(rc.get(), 0.0, params).CheckPose(pose(-1, 10, 7.5, -9)),
            ViewVerdict::kOk);
  params.safety_altitude_m = 10;
  params.clearance_m = 5;
  // The cheap tests come first: below the safety altitude and too close.
  EXPECT_EQ(filter.CheckPose(pose(-1, 10, 5, -10)),
            ViewVerdict::kBelowSafetyAltitude);
  ViewPose bad = pose(-30, 10, 20, -30);
  bad.position.z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(filter.CheckPose(bad), ViewVerdict::kBelowSafetyAltitude);
  bad = pose(-30, 10, 20, -30);
  bad.pitch_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(filter.CheckPose(bad), ViewVerdict::kGimbalRange);
  // The gimbal range is the params'.
  params.gimbal_pitch_min_rad = -60 * kDeg;
  const ViewFilter narrow(rc.get(), 0.0, params);
  EXPECT_EQ(narrow.CheckPose(pose(10, 10, 45, -90)), ViewVerdict::kGimbalRange);
  EXPECT_EQ(narrow.CheckPose(pose(-30, 10, 20, -60)), ViewVerdict::kOk);
  // The safety altitude is above ground_z.
  const ViewFilter high_ground(rc.get(), 12.0, Params());
  EXPECT_EQ(high_ground.CheckPose(pose(-30, 10, 20, -30)),
            ViewVerdict::kBelowSafetyAltitude);
}

TEST(ViewFilter, IncidenceRuleDropsAViewAboveTwentyPercentBeyondSixty) {
  TriangleMesh mesh;
  testing::AddBox(&mesh, {{0, 0, 0}, {1, 1, 1}});
  const auto rc = Caster(mesh);
  const ViewFilter filter(rc.get(), 0.0, Params());
  auto obs = [](int beyond) {
    std::vector<Observation> o(100);
    for (int i = 0; i < 100; ++i) {
      o[static_cast<size_t>(i)].sample = i;
      o[static_cast<size_t>(i)].incidence_rad =
          static_cast<float>((i < beyond ? 61 : 59) * kDeg);
    }
    return o;
  };
  EXPECT_EQ(filter.CheckObservations(obs(19)), ViewVerdict::kOk);
  EXPECT_EQ(filter.CheckObservations(obs(20)), ViewVerdict::kOk);
  EXPECT_EQ(filter.CheckObservations(obs(21)), ViewVerdict::kIncidence);
  EXPECT_EQ(filter.CheckObservations(obs(100)), ViewVerdict::kIncidence);
  EXPECT_EQ(filter.CheckObservations({}), ViewVerdict::kNothingSeen);
  EXPECT_STREQ(ViewVerdictName(ViewVerdict::kIncidence), "incidence");
  EXPECT_STREQ(ViewVerdictName(ViewVerdict::kTooCloseToModel),
               "too_close_to_model");
  EXPECT_STREQ(ViewVerdictName(ViewVerdict::kOk), "ok");
}

// The acceptance check on candidates: every candidate the filter keeps
// obeys every constraint by the oracle, and every pose it rejects breaks
// one by the oracle too.
TEST(ViewFilter, KeptCandidatesObeyTheOracleAndRejectedOnesBreakIt) {
  const CameraModel cam;
  const auto ocam = testing::OracleCameraOf(cam);
  for (const TriangleMesh& mesh :
       {testing::LShapedBuilding(2.0), testing::OverhangBuilding(2.0)}) {
    const auto rc = Caster(mesh);
    const auto samples = CentroidSamples(mesh);
    std::vector<int> subset;
    for (size_t i = 0; i < samples.size(); i += 5) {
      if (samples[i].state == SampleState::kTarget)
        subset.push_back(static_cast<int>(i));
    }
    std::vector<testing::OraclePoint> opoints;
    for (const int i : subset)
      opoints.push_back({samples[static_cast<size_t>(i)].position,
                         samples[static_cast<size_t>(i)].normal});
    CandidateParams params = Params();
    params.anchor_spacing_m = 6;
    auto cands = NormalCandidates(samples, params, 1);
    geometry::Aabb box;
    for (const auto& v : mesh.vertices) box.Extend(v);
    for (const auto& c : HemisphereCandidates(box, params)) cands.push_back(c);
    const ViewFilter filter(rc.get(), 0.0, params);
    const testing::ViewOracle oracle(mesh);
    testing::OracleLimits limits;
    limits.ground_z = 0;
    limits.safety_altitude_m = params.safety_altitude_m;
    limits.clearance_m = params.clearance_m;
    limits.see.max_incidence_rad = 89 * kDeg;
    limits.see.min_distance_m = 0.5;
    limits.see.max_distance_m = 100;
    FilterStats stats;
    for (const auto& c : cands) {
      ++stats.considered;
      ViewVerdict v = filter.CheckPose(c.pose);
      std::vector<Observation> seen;
      if (v == ViewVerdict::kOk) {
        seen = Observe(*rc, samples, subset, c.pose, cam, 100);
        v = filter.CheckObservations(seen);
      }
      ++stats.rejected[static_cast<int>(v)];
      const auto opose = testing::OraclePoseOf(c.pose);
      auto viol = oracle.Violations(opose, ocam, opoints, {}, limits);
      if (c.anchor_sample >= 0) {
        // 001 constraints 1 and 2 (d_g, theta_p = 40 deg) by construction;
        // the anchor itself may be hidden (the overhang's ground-storey
        // roof lies under the upper block), which the filter does not
        // promise: the view still counts for what else it sees.
        const auto& a = samples[static_cast<size_t>(c.anchor_sample)];
        for (auto& m : oracle.AnchorViolations(
                 opose, ocam, {a.position, a.normal}, params.distance_m + 1e-6,
                 40 * kDeg, false, limits.see))
          viol.push_back(m);
      }
      if (v == ViewVerdict::kOk) {
        ++stats.kept;
        EXPECT_THAT(viol, ::testing::IsEmpty())
            << c.pose.position.transpose() << " pitch "
            << c.pose.pitch_rad / kDeg << " sees " << seen.size();
      } else if (v != ViewVerdict::kIncidence &&
                 v != ViewVerdict::kNothingSeen) {
        EXPECT_THAT(viol, ::testing::Not(::testing::IsEmpty()))
            << ViewVerdictName(v) << " " << c.pose.position.transpose();
      }
    }
    // The scene exercises the filters.
    EXPECT_GT(stats.kept, 20);
    EXPECT_GT(
        stats.rejected[static_cast<int>(ViewVerdict::kBelowSafetyAltitude)], 0);
    int64_t total = stats.kept;
    for (int v = 1; v < 6; ++v) total += stats.rejected[v];
    EXPECT_EQ(total, stats.considered);
  }
}

// ---- the oracle itself ----

TEST(ViewOracle, SegmentsAndDistancesMatchABoxAnalytically) {
  const testing::Box a{{0, 0, 0}, {10, 20, 30}}, b{{30, 5, 0}, {36, 11, 8}};
  TriangleMesh mesh;
  testing::AddBox(&mesh, a);
  testing::AddBox(&mesh, b);
  const testing::ViewOracle oracle(mesh);
  EXPECT_EQ(oracle.triangle_count(), 24u);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-10, 45), uy(-10, 30), uz(-5, 40);
  int blocked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng)),
        q(ux(rng), uy(rng), uz(rng));
    auto inside = [](const Eigen::Vector3d& x, const testing::Box& bx) {
      return (x.array() > bx.lo.array()).all() &&
             (x.array() < bx.hi.array()).all();
    };
    // Endpoints inside a box are not well defined for a surface test.
    if (inside(p, a) || inside(q, a) || inside(p, b) || inside(q, b)) continue;
    const bool hits =
        testing::SegmentHitsBox(p, q, a) || testing::SegmentHitsBox(p, q, b);
    ASSERT_EQ(oracle.SegmentClear(p, q, 0.0), !hits)
        << p.transpose() << " / " << q.transpose();
    blocked += hits;
    auto box_dist = [](const Eigen::Vector3d& x, const testing::Box& bx) {
      return (bx.lo - x)
          .cwiseMax(x - bx.hi)
          .cwiseMax(Eigen::Vector3d::Zero())
          .norm();
    };
    const double want = std::min(box_dist(p, a), box_dist(p, b));
    const auto d = oracle.DistanceToMesh(p, 8.0);
    if (want < 7.99) {
      ASSERT_TRUE(d.has_value());
      EXPECT_NEAR(*d, want, 1e-9);
    } else if (want > 8.01) {
      EXPECT_FALSE(d.has_value());
    }
  }
  EXPECT_GT(blocked, 300);
}

TEST(ViewOracle, FrustumFollowsHeadingAndPitch) {
  const testing::OracleCamera cam;
  testing::OraclePose nadir{0, 0, 100, 0, -90 * kDeg};
  // At nadir the image's top points along the heading (north), x east.
  auto p = testing::ViewOracle::Project(nadir, cam, {0, 10, 0});
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), 0, 1e-9);
  EXPECT_GT(p->y(), 0);
  p = testing::ViewOracle::Project(nadir, cam, {10, 0, 0});
  ASSERT_TRUE(p.has_value());
  EXPECT_GT(p->x(), 0);
  EXPECT_NEAR(p->x(), 10.0 / 100 * cam.focal_m / cam.pixel_m, 1e-6);
  EXPECT_FALSE(
      testing::ViewOracle::Project(nadir, cam, {0, 0, 101}).has_value());
  // Heading east, horizontal: straight ahead is the principal point, north
  // is to the left, up is up.
  testing::OraclePose east{0, 0, 10, 90 * kDeg, 0};
  p = testing::ViewOracle::Project(east, cam, {50, 0, 10});
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->norm(), 0, 1e-9);
  p = testing::ViewOracle::Project(east, cam, {50, 5, 12});
  ASSERT_TRUE(p.has_value());
  EXPECT_LT(p->x(), 0);
  EXPECT_GT(p->y(), 0);
  EXPECT_FALSE(testing::ViewOracle::Project(east, cam, {-50, 0, 10}));
  // It agrees with the planner's camera frame on arbitrary poses (the two
  // implement one convention independently).
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    ViewPose vp;
    vp.position = {10 * u(rng), 10 * u(rng), 50 + 10 * u(rng)};
    vp.heading_rad = std::numbers::pi * u(rng);
    vp.pitch_rad = -45 * kDeg + 45 * kDeg * u(rng);
    const Eigen::Vector3d x(30 * u(rng), 30 * u(rng), 20 * u(rng));
    const auto mine =
        testing::ViewOracle::Project(testing::OraclePoseOf(vp), cam, x);
    const auto theirs = CameraFrame(vp, CameraModel()).Project(x);
    ASSERT_EQ(mine.has_value(), theirs.has_value());
    if (mine) {
      EXPECT_LT((*mine - *theirs).norm(), 1e-6 * (1 + mine->norm()));
    }
  }
}

TEST(ViewOracle, SeesViolationsAndCoverage) {
  // A wall x in [0, 1], y in [0, 20], z in [0, 10] between two samples.
  TriangleMesh mesh;
  testing::AddBox(&mesh, {{0, 0, 0}, {1, 20, 10}});
  testing::AddBox(&mesh, {{40, 0, 0}, {42, 2, 2}});  // a far block
  const testing::OracleCamera cam;
  const testing::OraclePoint west{{-10, 10, 0.01}, {0, 0, 1}},
      east{{11, 10, 0.01}, {0, 0, 1}}, steep{{-10, 14, 0.01}, {-1, 0, 0}};
  // Looking down at the west sample from the west side.
  const testing::OraclePose view{-25, 10, 30, 90 * kDeg, -60 * kDeg};
  EXPECT_TRUE(testing::OracleSees(mesh, view, cam, west, 89 * kDeg, 100));
  EXPECT_FALSE(testing::OracleSees(mesh, view, cam, west, 89 * kDeg, 20));
  // The east one is in the image but behind the wall.
  ASSERT_TRUE(testing::ViewOracle::Project(view, cam, east.position));
  EXPECT_FALSE(testing::OracleSees(mesh, view, cam, east, 89 * kDeg, 100));
  // Its normal turns away from the camera: seen only under a loose limit.
  EXPECT_FALSE(testing::OracleSees(mesh, view, cam, steep, 60 * kDeg, 100));
  EXPECT_TRUE(testing::OracleSees(mesh, view, cam, steep, 89 * kDeg, 100));

  testing::OracleLimits limits;
  const std::vector<testing::OraclePoint> pts = {west, east};
  EXPECT_THAT(testing::OracleViolations(mesh, view, cam, pts, {}, limits),
              ::testing::IsEmpty());
  auto with = [&](testing::OraclePose v) {
    return testing::OracleViolations(mesh, v, cam, pts, {}, limits);
  };
  using ::testing::ElementsAre;
  using ::testing::HasSubstr;
  EXPECT_THAT(with({-15, 10, 9, 90 * kDeg, -70 * kDeg}),
              ElementsAre(HasSubstr("safety altitude")));
  EXPECT_THAT(with({-25, 10, 30, 90 * kDeg, 10 * kDeg}),
              ::testing::Contains(HasSubstr("gimbal")));
  EXPECT_THAT(with({-3, 10, 12, 90 * kDeg, -89 * kDeg}),
              ::testing::Contains(HasSubstr("clearance")));
  EXPECT_THAT(with({-25, 10, 30, 270 * kDeg, -60 * kDeg}),
              ElementsAre(HasSubstr("sees none")));
  const std::vector<testing::OraclePose> others = {{-24, 10, 30, 0, -1}};
  limits.min_baseline_m = 2;
  EXPECT_THAT(testing::OracleViolations(mesh, view, cam, pts, others, limits),
              ElementsAre(HasSubstr("baseline")));
  limits.min_baseline_m = 0;
  // Incidence: the steep sample is one of two seen (50 % > 20 %).
  const std::vector<testing::OraclePoint> with_steep = {west, steep};
  EXPECT_THAT(
      testing::OracleViolations(mesh, view, cam, with_steep, {}, limits),
      ElementsAre(HasSubstr("incidence")));

  // Coverage: plain counts per sample.
  const std::vector<testing::OraclePose> views = {
      view, {25, 10, 30, 270 * kDeg, -60 * kDeg}, {10, 10, 40, 0, -90 * kDeg}};
  const auto cov = testing::OracleCoverage(mesh, pts, views, cam, 2);
  EXPECT_THAT(cov.views_per_sample, ElementsAre(2, 2));
  EXPECT_EQ(cov.covered, 2);
  EXPECT_DOUBLE_EQ(cov.share, 1.0);
  const auto strict = testing::OracleCoverage(mesh, pts, views, cam, 3);
  EXPECT_EQ(strict.covered, 0);
}

TEST(ViewOracle, InsideTheModelIsAViolation) {
  TriangleMesh mesh = testing::CourtyardBuilding(3.0);
  const testing::ViewOracle oracle(mesh);
  // In the south wing (y 0..12), 6 m from its long faces and 7 m from its
  // roof and floor: farther than the clearance from every face.
  EXPECT_TRUE(oracle.Inside({20, 6, 7}));
  EXPECT_FALSE(oracle.Inside({20, 20, 7}));  // the courtyard
  EXPECT_FALSE(oracle.Inside({20, -10, 7}));
  testing::OracleLimits limits;
  limits.safety_altitude_m = 0;
  EXPECT_THAT(oracle.Violations({20, 6, 7, 0, -0.5}, {}, {}, {}, limits),
              ::testing::ElementsAre(::testing::HasSubstr("inside")));
  EXPECT_THAT(oracle.Violations({20, 20, 7, 0, -0.5}, {}, {}, {}, limits),
              ::testing::IsEmpty());
}

// The oracle and the planner's ray caster + camera frame implement the
// visibility rules independently: on a 5k-triangle scene their counts of
// views per sample agree (up to samples on an image border or grazing an
// edge), and the oracle answers 300 x 300 pairs in well under seconds.
TEST(ViewOracle, CoverageAgreesWithTheRayCasterAndIsFast) {
  const TriangleMesh mesh = testing::TowerAndHall(2.5);
  ASSERT_GT(mesh.triangles.size(), 3000u);
  const auto rc = Caster(mesh);
  const auto samples = CentroidSamples(mesh);
  std::vector<int> targets, subset;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].state == SampleState::kTarget)
      targets.push_back(static_cast<int>(i));
  }
  for (size_t k = 0; k < 300; ++k)
    subset.push_back(targets[k * targets.size() / 300]);
  geometry::Aabb box;
  for (const auto& v : mesh.vertices) box.Extend(v);
  CandidateParams params = Params();
  params.hemisphere_rings = 6;
  params.hemisphere_sectors = 50;
  std::vector<ViewPose> views;
  for (const auto& c : HemisphereCandidates(box, params))
    views.push_back(c.pose);
  ASSERT_GE(views.size(), 300u);
  const CameraModel cam;
  std::vector<int> want(subset.size(), 0);
  std::vector<int> pos(samples.size(), -1);
  for (size_t k = 0; k < subset.size(); ++k)
    pos[static_cast<size_t>(subset[k])] = static_cast<int>(k);
  for (const auto& v : views) {
    for (const auto& o : Observe(*rc, samples, subset, v, cam, 1e9)) {
      if (o.incidence_rad <= 75 * kDeg)
        ++want[static_cast<size_t>(pos[o.sample])];
    }
  }
  std::vector<testing::OraclePoint> pts;
  for (const int i : subset)
    pts.push_back({samples[static_cast<size_t>(i)].position,
                   samples[static_cast<size_t>(i)].normal});
  const auto t0 = std::chrono::steady_clock::now();
  const auto cov =
      testing::OracleCoverage(mesh, pts, testing::OraclePosesOf(views),
                              testing::OracleCameraOf(cam), 3);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  int differ = 0, seen = 0;
  for (size_t k = 0; k < subset.size(); ++k) {
    differ += std::abs(cov.views_per_sample[k] - want[k]);
    seen += want[k];
  }
  EXPECT_GT(seen, 1000);
  EXPECT_LE(differ, seen / 200) << differ << " of " << seen;
  EXPECT_LT(secs, 5.0);
  std::printf(
      "oracle: %zu samples x %zu views on %zu triangles in %.3f s, "
      "%d of %d observations differ\n",
      pts.size(), views.size(), mesh.triangles.size(), secs, differ, seen);
}

}  // namespace
}  // namespace vantage::viewpoints
