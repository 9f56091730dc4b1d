#include "core/reconstruct/reconstruct_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "core/reconstruct/reconstruct_output.h"
#include "tests/support/test_buildings.h"
#include "tests/support/view_oracle.h"

namespace vantage::reconstruct {
namespace {

using ::testing::HasSubstr;
using visibility::SampleState;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Fast settings for tests: 1 m samples, a short routing budget.
ReconstructParams TestParams() {
  ReconstructParams p;
  p.gsd_m = 0.01;  // d = 36.5 m
  p.sample_spacing_m = 1.0;
  p.routing.time_budget_s = 0.3;
  p.obstacle_cell_m = 1.0;
  return p;
}

TargetMesh Generated(geometry::TriangleMesh m) {
  TargetMesh t;
  t.mesh = std::move(m);
  t.building_count = 1;
  return t;
}

absl::StatusOr<ReconstructResult> RunOn(const TargetMesh& t,
                                        const ReconstructParams& p,
                                        std::optional<PriorFlight> prior = {}) {
  ReconstructRequest req;
  req.target = &t;
  req.params = p;
  req.crs = "LOCAL";
  req.prior = std::move(prior);
  NullProgressSink progress;
  return RunReconstruct(req, NeverCancelled(), progress);
}

struct SceneCase {
  std::string name;
  std::function<absl::StatusOr<TargetMesh>()> load;
};

std::vector<SceneCase> Cases() {
  const std::string lod2 = std::string(VANTAGE_SHARED_DATA) + "/lod2/";
  const auto file = [lod2](std::string name, std::string format) {
    return [lod2, name, format]() {
      return LoadTargetMesh(lod2 + name, format, {}, NeverCancelled());
    };
  };
  return {
      {"LShape", [] { return Generated(testing::LShapedBuilding()); }},
      {"Courtyard", [] { return Generated(testing::CourtyardBuilding()); }},
      {"Overhang", [] { return Generated(testing::OverhangBuilding()); }},
      {"TowerAndHall", [] { return Generated(testing::TowerAndHall()); }},
      {"DenHaag", file("denhaag_subset_lod2.city.json", "cityjson")},
      {"Bag3dMultiLod", file("multi_lod_3dbag.city.json", "cityjson")},
      {"Rotterdam", file("rotterdam_subset_lod2.city.json", "cityjson")},
      {"Bag3dDelft", file("3dbag_delft_small.city.jsonl", "cityjsonseq")},
  };
}

class ReconstructSceneTest : public ::testing::TestWithParam<SceneCase> {};

// Issue 9 acceptance on every test scene: >= 95 % of the reachable,
// non-downward surface seen by >= 3 views within 75 deg, fewer images
// than the five-direction oblique baseline at the same GSD, and every view
// obeying every constraint, all checked by the independent oracle
// (tests/support/view_oracle.h: its own rays, frustum and distances).
TEST_P(ReconstructSceneTest, CoversWithFewerImagesThanObliqueAndObeysAll) {
  absl::StatusOr<TargetMesh> target = GetParam().load();
  ASSERT_TRUE(target.ok()) << target.status();
  const ReconstructParams p = TestParams();
  absl::StatusOr<ReconstructResult> r = RunOn(*target, p);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_FALSE(r->views.empty());
  EXPECT_GE(r->ours.score.coverage, 0.95);

  const testing::ViewOracle oracle(target->mesh);
  const testing::OracleCamera cam = testing::OracleCameraOf(p.camera);
  std::vector<visibility::ViewPose> poses;
  for (const auto& v : r->views) poses.push_back(v.pose);
  const std::vector<testing::OraclePose> views = testing::OraclePosesOf(poses);

  // Coverage of the target samples (reachable, not facing down) by the
  // oracle's own visibility: a plain count of views within 75 deg.
  std::vector<visibility::SurfaceSample> targets;
  for (const auto& s : r->samples) {
    if (s.state == SampleState::kTarget) targets.push_back(s);
  }
  ASSERT_FALSE(targets.empty());
  const std::vector<testing::OraclePoint> target_points =
      testing::OraclePointsOf(targets);
  testing::OracleSeeParams see;
  see.max_incidence_rad = p.max_incidence_rad;
  see.max_distance_m = p.ViewDistanceM() * p.gsd_tolerance;
  const testing::OracleCoverageResult cov =
      oracle.Coverage(target_points, views, cam, p.min_views, see);
  EXPECT_GE(cov.share, 0.95) << cov.covered << " of " << targets.size();

  // Fewer images than the five-direction oblique grid at the same GSD.
  int oblique = 0;
  for (const auto& b : r->baselines) {
    if (b.name == "oblique_five_direction") oblique = b.images;
  }
  ASSERT_GT(oblique, 0);
  EXPECT_LT(r->ours.images, oblique);

  // Every view obeys every constraint.
  const std::vector<testing::OraclePoint> all_points =
      testing::OraclePointsOf(r->samples);
  testing::OracleLimits lim;
  lim.ground_z = target->ground_z;
  lim.safety_altitude_m = p.safety_altitude_m;
  lim.clearance_m = p.clearance_m - 1e-6;
  lim.pitch_min_rad = p.gimbal_pitch_min_rad;
  lim.pitch_max_rad = p.gimbal_pitch_max_rad;
  lim.incidence_limit_rad = p.incidence_filter_rad;
  lim.incidence_max_share = p.incidence_filter_share;
  lim.min_baseline_m = p.min_baseline_m - 1e-6;
  lim.see.max_distance_m = see.max_distance_m;
  lim.see.min_distance_m = std::min(p.clearance_m, 0.5 * p.ViewDistanceM());
  for (size_t i = 0; i < views.size(); ++i) {
    std::vector<testing::OraclePose> others = views;
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    const auto bad = oracle.Violations(views[i], cam, all_points, others, lim);
    EXPECT_TRUE(bad.empty()) << "view " << i << ": " << bad.front();
  }
  // The fleet flies every view once.
  int flown = 0;
  for (const auto& m : r->fleet.missions) {
    for (const auto& w : m.waypoints) flown += w.source_index >= 0;
  }
  EXPECT_EQ(flown, static_cast<int>(r->views.size()));
}

INSTANTIATE_TEST_SUITE_P(Scenes, ReconstructSceneTest,
                         ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

// Zurich's 49 buildings are spread so far that the bounding-box baselines
// exceed their image cap (a note, AnOversizedBaselineIsANoteNotAFailure);
// the rest of the acceptance holds, checked by the oracle on a random
// subset of the targets (the whole set takes minutes by brute force).
TEST(ReconstructTest, ZurichLod2IsCoveredAndEveryViewObeysTheConstraints) {
  absl::StatusOr<TargetMesh> t = LoadTargetMesh(
      std::string(VANTAGE_SHARED_DATA) + "/lod2/zurich_subset_lod2.city.json",
      "cityjson", {}, NeverCancelled());
  ASSERT_TRUE(t.ok()) << t.status();
  const ReconstructParams p = TestParams();
  absl::StatusOr<ReconstructResult> r = RunOn(*t, p);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GE(r->ours.score.coverage, 0.95);
  const testing::ViewOracle oracle(t->mesh);
  const testing::OracleCamera cam = testing::OracleCameraOf(p.camera);
  std::vector<visibility::ViewPose> poses;
  for (const auto& v : r->views) poses.push_back(v.pose);
  const std::vector<testing::OraclePose> views = testing::OraclePosesOf(poses);
  std::vector<visibility::SurfaceSample> targets;
  for (const auto& s : r->samples) {
    if (s.state == SampleState::kTarget) targets.push_back(s);
  }
  std::mt19937_64 rng(5);
  std::shuffle(targets.begin(), targets.end(), rng);
  targets.resize(std::min<size_t>(targets.size(), 1500));
  testing::OracleSeeParams see;
  see.max_incidence_rad = p.max_incidence_rad;
  see.max_distance_m = p.ViewDistanceM() * p.gsd_tolerance;
  const auto cov = oracle.Coverage(testing::OraclePointsOf(targets), views, cam,
                                   p.min_views, see);
  EXPECT_GE(cov.share, 0.95) << cov.covered << " of " << targets.size();
  testing::OracleLimits lim;
  lim.ground_z = t->ground_z;
  lim.safety_altitude_m = p.safety_altitude_m;
  lim.clearance_m = p.clearance_m - 1e-6;
  lim.min_baseline_m = p.min_baseline_m - 1e-6;
  // Poses only: the incidence rule needs every sample (tested on the
  // smaller scenes above).
  lim.require_something_seen = false;
  for (size_t i = 0; i < views.size(); ++i) {
    std::vector<testing::OraclePose> others = views;
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    const auto bad = oracle.Violations(views[i], cam, {}, others, lim);
    EXPECT_TRUE(bad.empty()) << "view " << i << ": " << bad.front();
  }
}

TEST(ReconstructTest, MarksDownwardAndUnreachableSamples) {
  const TargetMesh t = Generated(testing::OverhangBuilding());
  absl::StatusOr<ReconstructResult> r = RunOn(t, TestParams());
  ASSERT_TRUE(r.ok()) << r.status();
  // The cantilever's underside faces down; the lower storey's roof lies
  // inside the upper block: no view can see it.
  int down = 0, unreachable = 0, buried = 0;
  for (const auto& s : r->samples) {
    if (s.state == SampleState::kDownward) {
      ++down;
      EXPECT_LT(s.normal.z(), -0.9);
    }
    unreachable += s.state == SampleState::kUnreachable;
    if (std::abs(s.position.z() - 6) < 1e-6 && s.normal.z() > 0.9) {
      ++buried;
      EXPECT_EQ(s.state, SampleState::kUnreachable) << s.position.transpose();
    }
  }
  EXPECT_GT(buried, 0);
  EXPECT_GT(down, 0);
  EXPECT_EQ(down, r->downward_samples);
  EXPECT_GT(unreachable, 0);
  EXPECT_EQ(unreachable, r->unreachable_samples);
}

TEST(ReconstructTest, ViewsCarryGimbalAndHeadingIntoTheMissions) {
  const TargetMesh t = Generated(testing::LShapedBuilding());
  ReconstructParams p = TestParams();
  p.routing.uav_count = 2;
  absl::StatusOr<ReconstructResult> r = RunOn(t, p);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->fleet.missions.size(), 2u);
  bool oblique = false;
  for (const auto& m : r->fleet.missions) {
    for (const auto& w : m.waypoints) {
      if (w.source_index < 0) continue;
      const auto& v = r->views[static_cast<size_t>(w.source_index)].pose;
      EXPECT_NEAR(w.gimbal_pitch_rad, v.pitch_rad, 1e-9);
      EXPECT_NEAR(std::remainder(w.heading_rad - v.heading_rad, 2 * M_PI), 0,
                  1e-9);
      EXPECT_TRUE(w.position.isApprox(v.position, 1e-9));
      oblique |= v.pitch_rad > -80 * kDeg;
    }
  }
  EXPECT_TRUE(oblique) << "walls need oblique views";
  // The artifacts: every view with its seen samples, every sample a row.
  const std::string views = ViewsJson(*r, "LOCAL");
  EXPECT_THAT(views, HasSubstr("\"gimbal_pitch_deg\""));
  const std::string csv = SamplesCsv(*r);
  EXPECT_EQ(static_cast<size_t>(std::count(csv.begin(), csv.end(), '\n')),
            r->samples.size() + 1);
}

// 001: with a prior flight, only its incomplete regions are planned.
TEST(ReconstructTest, PriorFlightPlansOnlyItsIncompleteRegion) {
  const TargetMesh t = Generated(testing::LShapedBuilding());
  // A dense "DIM" cloud on the whole surface but the south wall (y = 0).
  PriorFlight prior;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (size_t k = 0; k < t.mesh.triangles.size(); ++k) {
    const auto& f = t.mesh.triangles[k];
    const Eigen::Vector3d a = t.mesh.vertices[f[0]], b = t.mesh.vertices[f[1]],
                          c = t.mesh.vertices[f[2]];
    const Eigen::Vector3d n = t.mesh.Normal(k);
    if (n.y() < -0.9) continue;  // the south wall: a hole
    const int count = static_cast<int>(t.mesh.Area(k) * 16);
    for (int i = 0; i < count; ++i) {
      double s = u(rng), q = u(rng);
      if (s + q > 1) {
        s = 1 - s;
        q = 1 - q;
      }
      prior.dim_points.push_back(a + s * (b - a) + q * (c - a));
    }
  }
  const ReconstructParams p = TestParams();
  absl::StatusOr<ReconstructResult> r = RunOn(t, p, prior);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->completeness.has_value());
  EXPECT_GT(r->complete_samples, 0);
  int south = 0;
  for (const auto& s : r->samples) {
    if (s.state != SampleState::kTarget) continue;
    // Targets are on the missing wall (or its edges).
    EXPECT_LT(s.position.y(), 1.5) << s.position.transpose();
    south += s.normal.y() < -0.9;
  }
  EXPECT_GT(south, 0);
  // Every view is there for the missing region: it sees target samples
  // (on the south wall or along its top edge).
  for (const auto& v : r->views) {
    int on_target = 0;
    for (const auto& o : v.seen) {
      on_target += r->samples[o.sample].state == SampleState::kTarget;
    }
    EXPECT_GT(on_target, 0) << v.pose.position.transpose();
  }
  // Fewer views than without the prior flight.
  absl::StatusOr<ReconstructResult> full = RunOn(t, p);
  ASSERT_TRUE(full.ok());
  EXPECT_LT(r->views.size(), full->views.size());
}

// Two buildings 10 km apart: the bounding-box oblique grid would need
// millions of images. The comparison is dropped with a note; the job
// still plans both buildings.
TEST(ReconstructTest, AnOversizedBaselineIsANoteNotAFailure) {
  geometry::TriangleMesh m = testing::LShapedBuilding();
  const size_t base = m.vertices.size();
  const geometry::TriangleMesh far = testing::LShapedBuilding();
  for (const auto& v : far.vertices)
    m.vertices.push_back(v + Eigen::Vector3d(10000, 10000, 0));
  for (const auto& t : far.triangles)
    m.triangles.push_back(t +
                          Eigen::Vector3i::Constant(static_cast<int>(base)));
  const TargetMesh t = Generated(std::move(m));
  absl::StatusOr<ReconstructResult> r = RunOn(t, TestParams());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GE(r->ours.score.coverage, 0.95);
  bool noted = false;
  for (const auto& n : r->notes)
    noted |= n.find("not planned") != std::string::npos;
  EXPECT_TRUE(noted);
  EXPECT_LT(r->baselines.size(), 3u);
}

TEST(ReconstructTest, RefusesBadInputAndHonoursCancel) {
  TargetMesh empty;
  EXPECT_EQ(RunOn(empty, TestParams()).status().code(),
            absl::StatusCode::kInvalidArgument);
  ReconstructRequest none;
  NullProgressSink progress;
  EXPECT_EQ(RunReconstruct(none, NeverCancelled(), progress).status().code(),
            absl::StatusCode::kInvalidArgument);
  const TargetMesh t = Generated(testing::LShapedBuilding());
  ReconstructParams bad = TestParams();
  bad.gimbal_pitch_min_rad = 0.1;
  bad.gimbal_pitch_max_rad = -0.1;
  const absl::Status s = RunOn(t, bad).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("gimbal_pitch_min_deg"));
  // Nothing can be flown when every pose is below the safety altitude.
  ReconstructParams high = TestParams();
  high.safety_altitude_m = 500;
  EXPECT_EQ(RunOn(t, high).status().code(),
            absl::StatusCode::kFailedPrecondition);
  CancelToken cancel;
  cancel.Cancel();
  ReconstructRequest req;
  req.target = &t;
  req.params = TestParams();
  req.crs = "LOCAL";
  EXPECT_EQ(RunReconstruct(req, cancel, progress).status().code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace vantage::reconstruct
