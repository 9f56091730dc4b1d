// Tests of core/viewpoints/conventional_patterns (issue 9 stage 8): the
// nadir grid, the five-direction oblique grid and the orbit rings at the
// GSD distance, checked with plain geometry and the independent oracle.
#include "core/viewpoints/conventional_patterns.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"
#include "tests/support/view_oracle.h"

namespace vantage::viewpoints {
namespace {

using geometry::TriangleMesh;
using visibility::ViewPose;

constexpr double kDeg = std::numbers::pi / 180;

struct Scene {
  TriangleMesh mesh;
  std::unique_ptr<visibility::RayCaster> caster;
  Eigen::Vector3d lo, hi;
};

Scene Make(TriangleMesh mesh) {
  Scene s;
  s.mesh = std::move(mesh);
  auto rc = visibility::RayCaster::Create(s.mesh);
  EXPECT_TRUE(rc.ok()) << rc.status();
  if (rc.ok()) s.caster = std::move(*rc);
  s.lo = s.hi = s.mesh.vertices[0];
  for (const auto& v : s.mesh.vertices) {
    s.lo = s.lo.cwiseMin(v);
    s.hi = s.hi.cwiseMax(v);
  }
  return s;
}

Pattern MakePattern(PatternKind kind, const Scene& s,
                    const PatternParams& params = {}) {
  auto p =
      ConventionalPattern(kind, s.mesh, *s.caster, 0.0, CameraModel(), params);
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *p : Pattern();
}

double HeadingDiff(double a, double b) {
  return std::abs(std::remainder(a - b, 2 * std::numbers::pi));
}

TEST(NadirGrid, SpacingMeetsTheOverlapsAtTheTopInSerpentineOrder) {
  const Scene s = Make(testing::LShapedBuilding());
  const CameraModel cam;
  const PatternParams params;
  const Pattern p = MakePattern(PatternKind::kNadirGrid, s, params);
  ASSERT_GT(p.views.size(), 4u);
  EXPECT_EQ(p.removed, 0);
  EXPECT_EQ(p.kind, PatternKind::kNadirGrid);
  const double d = cam.MaxHeightForGsd(params.gsd_m);
  // The footprint on the top, measured with the oracle's own frustum:
  // along the heading it spans the image height, across it the width.
  const auto ocam = testing::OracleCameraOf(cam);
  const double top = s.hi.z();
  auto extent = [&](const ViewPose& v, const Eigen::Vector2d& dir) {
    double lo = 0, hi = 200;  // bisection on the half extent
    for (int it = 0; it < 60; ++it) {
      const double m = 0.5 * (lo + hi);
      const Eigen::Vector3d q(v.position.x() + m * dir.x(),
                              v.position.y() + m * dir.y(), top);
      const auto px =
          testing::ViewOracle::Project(testing::OraclePoseOf(v), ocam, q);
      const bool in = px && std::abs(px->x()) <= 0.5 * ocam.width_px &&
                      std::abs(px->y()) <= 0.5 * ocam.height_px;
      (in ? lo : hi) = m;
    }
    return 2 * lo;
  };
  int along_pairs = 0, line_changes = 0;
  for (size_t i = 0; i < p.views.size(); ++i) {
    const ViewPose& v = p.views[i];
    EXPECT_NEAR(v.pitch_rad, -90 * kDeg, 1e-12);
    EXPECT_NEAR(v.position.z() - top, d, 1e-9);
    // GSD at the model (the top) is the asked one.
    EXPECT_NEAR(cam.GsdAt(v.position.z() - top), params.gsd_m,
                0.01 * params.gsd_m);
    if (i == 0) continue;
    const ViewPose& u = p.views[i - 1];
    const Eigen::Vector2d step = (v.position - u.position).head<2>();
    const Eigen::Vector2d heading(std::sin(u.heading_rad),
                                  std::cos(u.heading_rad));
    if (HeadingDiff(u.heading_rad, v.heading_rad) < 1e-9) {
      // Same line: one step forward along the heading, 80 % overlap.
      ++along_pairs;
      EXPECT_NEAR(step.dot(heading), step.norm(), 1e-9);
      const double along = extent(u, heading);
      EXPECT_NEAR(1 - step.norm() / along, params.forward_overlap, 1e-6);
    } else {
      // Next line: the heading turns round, the line is one side step
      // across, 70 % side overlap.
      ++line_changes;
      EXPECT_NEAR(HeadingDiff(u.heading_rad, v.heading_rad), std::numbers::pi,
                  1e-9);
      EXPECT_NEAR(step.dot(heading), 0, 1e-9);
      const Eigen::Vector2d across_dir(heading.y(), -heading.x());
      const double across = extent(u, across_dir);
      EXPECT_NEAR(1 - step.norm() / across, params.side_overlap, 1e-6);
    }
  }
  EXPECT_GT(along_pairs, 0);
  EXPECT_GT(line_changes, 0);
  // The stations span the plan box (first and last on its border).
  Eigen::Vector2d lo = p.views[0].position.head<2>(), hi = lo;
  for (const auto& v : p.views) {
    lo = lo.cwiseMin(v.position.head<2>());
    hi = hi.cwiseMax(v.position.head<2>());
  }
  EXPECT_LE(lo.x(), s.lo.x() + 1e-9);
  EXPECT_LE(lo.y(), s.lo.y() + 1e-9);
  EXPECT_GE(hi.x(), s.hi.x() - 1e-9);
  EXPECT_GE(hi.y(), s.hi.y() - 1e-9);
  EXPECT_THAT(p.description, ::testing::HasSubstr("80/70 % overlap"));
}

TEST(ObliqueFiveDirection, FiveViewsPerStationAtTheGsdSlantDistance) {
  const Scene s = Make(testing::CourtyardBuilding());
  const CameraModel cam;
  PatternParams params;
  const Pattern p = MakePattern(PatternKind::kObliqueFiveDirection, s, params);
  ASSERT_EQ(p.views.size() % 5, 0u);
  ASSERT_GT(p.views.size(), 20u);
  const double d = cam.MaxHeightForGsd(params.gsd_m);
  const double top = s.hi.z();
  const double pad = d * std::cos(45 * kDeg);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (size_t g = 0; g < p.views.size(); g += 5) {
    const ViewPose& nadir = p.views[g];
    EXPECT_NEAR(nadir.pitch_rad, -90 * kDeg, 1e-12);
    lo = lo.cwiseMin(nadir.position.head<2>());
    hi = hi.cwiseMax(nadir.position.head<2>());
    for (int k = 1; k < 5; ++k) {
      const ViewPose& o = p.views[g + static_cast<size_t>(k)];
      EXPECT_EQ(o.position, nadir.position);
      EXPECT_NEAR(o.pitch_rad, params.oblique_pitch_rad, 1e-12);
      EXPECT_LT(HeadingDiff(o.heading_rad, (k - 1) * 90 * kDeg), 1e-9);
      // The axis meets the model's top plane at slant distance d: the GSD.
      const double slant = (o.position.z() - top) / std::sin(-o.pitch_rad);
      EXPECT_NEAR(cam.GsdAt(slant), params.gsd_m, 0.01 * params.gsd_m);
    }
  }
  // Padded by the obliques' reach to the top on every side.
  EXPECT_LE(lo.x(), s.lo.x() - pad + 1e-6);
  EXPECT_LE(lo.y(), s.lo.y() - pad + 1e-6);
  EXPECT_GE(hi.x(), s.hi.x() + pad - 1e-6);
  EXPECT_GE(hi.y(), s.hi.y() + pad - 1e-6);
  // More images than the nadir grid over the same model.
  EXPECT_GT(p.views.size(),
            MakePattern(PatternKind::kNadirGrid, s, params).views.size());
}

// The facade point a horizontal-ish ring camera looks at lies at slant
// distance d (a box building: its hull is its facade).
TEST(OrbitRings, EncircleTheFootprintAtTheGsdDistanceRingByRing) {
  TriangleMesh box;
  testing::AddBox(&box, {{100, 200, 0}, {130, 220, 40}});
  const Scene s = Make(std::move(box));
  const CameraModel cam;
  PatternParams params;
  const Pattern p = MakePattern(PatternKind::kOrbitRings, s, params);
  const Pattern nadir = MakePattern(PatternKind::kNadirGrid, s, params);
  ASSERT_GT(p.views.size(), nadir.views.size());
  const size_t n_ring = p.views.size() - nadir.views.size();
  // The roofs' nadir grid comes last, unchanged.
  for (size_t i = 0; i < nadir.views.size(); ++i) {
    EXPECT_EQ(p.views[n_ring + i].position, nadir.views[i].position);
    EXPECT_EQ(p.views[n_ring + i].pitch_rad, nadir.views[i].pitch_rad);
  }
  const double d = cam.MaxHeightForGsd(params.gsd_m);
  const double r = d * std::cos(params.orbit_pitch_rad);
  const double rise = d * std::sin(-params.orbit_pitch_rad);
  const double step_z = (1 - params.side_overlap) * cam.FootprintAt(d).y();
  const Eigen::Vector2d centre = 0.5 * (s.lo + s.hi).head<2>();
  std::vector<double> ring_z;
  std::vector<std::vector<double>> ring_angles;
  for (size_t i = 0; i < n_ring; ++i) {
    const ViewPose& v = p.views[i];
    EXPECT_NEAR(v.pitch_rad, params.orbit_pitch_rad, 1e-12);
    // Horizontal distance to the footprint (the box's plan rectangle).
    const Eigen::Vector2d q = v.position.head<2>();
    const Eigen::Vector2d over = (s.lo.head<2>() - q)
                                     .cwiseMax(q - s.hi.head<2>())
                                     .cwiseMax(Eigen::Vector2d::Zero());
    EXPECT_NEAR(over.norm(), r, 1e-6) << q.transpose();
    // Facing the footprint: the axis' horizontal part points at the
    // nearest plan point.
    const Eigen::Vector2d nearest =
        q.cwiseMax(s.lo.head<2>()).cwiseMin(s.hi.head<2>());
    const Eigen::Vector2d axis(std::sin(v.heading_rad),
                               std::cos(v.heading_rad));
    EXPECT_NEAR(axis.dot((nearest - q).normalized()), 1, 1e-9);
    // Where the axis aims below the top, it meets the facade at slant d
    // (off the corners, where it would graze the box's vertical edge).
    const double aim = v.position.z() - rise;
    const bool at_corner = (q.x() < s.lo.x() || q.x() > s.hi.x()) &&
                           (q.y() < s.lo.y() || q.y() > s.hi.y());
    if (aim < s.hi.z() - 0.1 && !at_corner) {
      const auto hit = s.caster->FirstHit(
          v.position, visibility::ViewDirection(v.heading_rad, v.pitch_rad),
          10 * d);
      ASSERT_TRUE(hit.has_value());
      EXPECT_NEAR(cam.GsdAt(hit->distance), params.gsd_m, 0.01 * params.gsd_m);
    }
    if (ring_z.empty() || std::abs(ring_z.back() - v.position.z()) > 1e-9) {
      ring_z.push_back(v.position.z());
      ring_angles.emplace_back();
    }
    ring_angles.back().push_back(
        std::atan2(q.y() - centre.y(), q.x() - centre.x()));
  }
  ASSERT_GE(ring_z.size(), 2u);
  // From the safety altitude (or the ground aim) up, one side step apart,
  // the last ring aiming at or above the top, the one below it under.
  EXPECT_NEAR(ring_z[0], std::max(params.safety_altitude_m, rise), 1e-9);
  for (size_t k = 1; k < ring_z.size(); ++k)
    EXPECT_NEAR(ring_z[k] - ring_z[k - 1], step_z, 1e-9);
  EXPECT_GE(ring_z.back() - rise, s.hi.z() - 1e-9);
  EXPECT_LT(ring_z[ring_z.size() - 2] - rise, s.hi.z());
  // Every ring goes all the way round: no gap wider than a station step
  // seen from the centre (a quarter turn at most on this footprint).
  for (auto& a : ring_angles) {
    ASSERT_GE(a.size(), 8u);
    std::sort(a.begin(), a.end());
    double gap = a.front() + 2 * std::numbers::pi - a.back();
    for (size_t i = 1; i < a.size(); ++i) gap = std::max(gap, a[i] - a[i - 1]);
    EXPECT_LT(gap, 30 * kDeg);
  }
}

// No station of any pattern on any test building is nearer the model than
// the clearance, below the safety altitude or outside the gimbal range, by
// the oracle; also when the GSD distance is shorter than the clearance
// (stations moved up / out) and under a high safety altitude.
TEST(ConventionalPattern, EveryViewObeysTheOracleOnEveryTestBuilding) {
  const testing::OracleCamera ocam = testing::OracleCameraOf(CameraModel());
  struct Case {
    double gsd_m, safety_m, clearance_m;
  };
  for (const Case c :
       {Case{0.015, 10, 5}, Case{0.001, 10, 6}, Case{0.01, 70, 5}}) {
    for (TriangleMesh mesh :
         {testing::LShapedBuilding(), testing::CourtyardBuilding(),
          testing::OverhangBuilding(), testing::TowerAndHall()}) {
      const Scene s = Make(std::move(mesh));
      const testing::ViewOracle oracle(s.mesh);
      PatternParams params;
      params.gsd_m = c.gsd_m;
      params.safety_altitude_m = c.safety_m;
      params.clearance_m = c.clearance_m;
      testing::OracleLimits limits;
      limits.safety_altitude_m = c.safety_m;
      limits.clearance_m = c.clearance_m;
      for (const PatternKind kind :
           {PatternKind::kNadirGrid, PatternKind::kObliqueFiveDirection,
            PatternKind::kOrbitRings}) {
        const Pattern p = MakePattern(kind, s, params);
        ASSERT_FALSE(p.views.empty()) << PatternKindName(kind);
        EXPECT_EQ(p.removed, 0);
        for (const auto& v : p.views) {
          EXPECT_THAT(
              oracle.Violations(testing::OraclePoseOf(v), ocam, {}, {}, limits),
              ::testing::IsEmpty())
              << PatternKindName(kind) << " gsd " << c.gsd_m << " at "
              << v.position.transpose();
        }
        if (c.gsd_m == 0.001 && kind != PatternKind::kObliqueFiveDirection) {
          EXPECT_THAT(p.description, ::testing::HasSubstr("moved"))
              << PatternKindName(kind);
        }
        if (c.safety_m == 70 && s.hi.z() < 30) {  // not the 60 m tower
          EXPECT_THAT(p.description, ::testing::HasSubstr("safety altitude"))
              << PatternKindName(kind);
        }
      }
    }
  }
}

TEST(ConventionalPattern, RejectsBadInput) {
  const Scene s = Make(testing::LShapedBuilding());
  const CameraModel cam;
  using ::testing::HasSubstr;
  using ::vantage::testing::StatusIs;
  auto with = [&](PatternParams p, PatternKind kind = PatternKind::kNadirGrid) {
    return ConventionalPattern(kind, s.mesh, *s.caster, 0.0, cam, p);
  };
  EXPECT_THAT(ConventionalPattern(PatternKind::kNadirGrid, TriangleMesh(),
                                  *s.caster, 0.0, cam, {}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
  PatternParams p;
  p.gsd_m = 0;
  EXPECT_THAT(with(p),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("gsd_m")));
  p = {};
  p.forward_overlap = 1.0;
  EXPECT_THAT(with(p), StatusIs(absl::StatusCode::kInvalidArgument,
                                HasSubstr("forward_overlap")));
  p = {};
  p.oblique_pitch_rad = 0;
  EXPECT_THAT(with(p, PatternKind::kObliqueFiveDirection),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("oblique_pitch_rad")));
  p = {};
  p.orbit_pitch_rad = -90 * kDeg;
  EXPECT_THAT(with(p, PatternKind::kOrbitRings),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("orbit_pitch_rad")));
  p = {};
  p.clearance_m = -1;
  EXPECT_THAT(with(p), StatusIs(absl::StatusCode::kInvalidArgument,
                                HasSubstr("clearance_m")));
  // Too many images: refused before any allocation.
  p = {};
  p.gsd_m = 0.0005;
  p.max_images = 1000;
  for (const PatternKind kind :
       {PatternKind::kNadirGrid, PatternKind::kObliqueFiveDirection,
        PatternKind::kOrbitRings}) {
    EXPECT_THAT(with(p, kind), StatusIs(absl::StatusCode::kInvalidArgument,
                                        HasSubstr("max_images")));
  }
  CameraModel bad_cam;
  bad_cam.focal_length_m = 0;
  EXPECT_FALSE(ConventionalPattern(PatternKind::kNadirGrid, s.mesh, *s.caster,
                                   0.0, bad_cam, {})
                   .ok());
  EXPECT_STREQ(PatternKindName(PatternKind::kOrbitRings), "orbit_rings");
  EXPECT_STREQ(PatternKindName(PatternKind::kObliqueFiveDirection),
               "oblique_five_direction");
  EXPECT_STREQ(PatternKindName(PatternKind::kNadirGrid), "nadir_grid");
}

}  // namespace
}  // namespace vantage::viewpoints
