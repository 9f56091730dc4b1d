// Tests of core/visibility/view_visibility (issue 9).
//
// The oracle here shares no code with the module: its own camera axes and
// projection, its own segment-triangle test (Moeller & Trumbore 1997) in
// double precision, over every sample and every triangle.
#include "core/visibility/view_visibility.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/visibility/poisson_disk.h"
#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"

namespace vantage::visibility {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::IsOk;
using ::vantage::testing::StatusIs;

constexpr double kDeg = M_PI / 180.0;

std::vector<SurfaceSample> Samples(const geometry::TriangleMesh& mesh,
                                   double spacing) {
  PoissonDiskParams p;
  p.spacing_m = spacing;
  NullProgressSink progress;
  auto s = PoissonDiskSample(mesh, p, NeverCancelled(), progress);
  EXPECT_THAT(s, IsOk());
  return s.ok() ? *s : std::vector<SurfaceSample>{};
}

struct Scene {
  geometry::TriangleMesh mesh;
  std::unique_ptr<RayCaster> caster;
  std::vector<SurfaceSample> samples;
};

Scene MakeScene(geometry::TriangleMesh mesh, double spacing) {
  Scene s;
  s.mesh = std::move(mesh);
  auto c = RayCaster::Create(s.mesh);
  EXPECT_THAT(c, IsOk());
  s.caster = std::move(*c);
  s.samples = Samples(s.mesh, spacing);
  return s;
}

std::unique_ptr<ViewVisibility> Make(const Scene& s,
                                     const ViewVisibilityParams& p = {},
                                     const viewpoints::CameraModel& cam = {}) {
  auto v = ViewVisibility::Create(*s.caster, s.samples, cam, p);
  EXPECT_THAT(v, IsOk());
  return v.ok() ? std::move(*v) : nullptr;
}

// --- The oracle ---------------------------------------------------------

enum class Verdict { kSeen, kNotSeen, kAmbiguous };

// Segment p + t d, t in (t0, t1), against triangle abc: 1 hit, 0 miss, -1
// too close to an edge or an end to call in float precision (Embree works
// in floats: ~1e-5 m on these scenes).
int SegmentHitsTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                        double t0, double t1, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  const double scale = e1.norm() * e2.norm();
  if (std::abs(det) < 1e-12 * scale) return 0;  // parallel
  const Eigen::Vector3d s = p - a;
  const double u = s.dot(h) / det;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) / det;
  const double t = e2.dot(q) / det;
  constexpr double kBary = 1e-5, kT = 1e-4;
  const double w = 1 - u - v;
  const bool inside = u > kBary && v > kBary && w > kBary;
  const bool outside = u < -kBary || v < -kBary || w < -kBary;
  const bool in_range = t > t0 + kT && t < t1 - kT;
  const bool out_range = t < t0 - kT || t > t1 + kT;
  if (outside || out_range) return 0;
  if (inside && in_range) return 1;
  return -1;
}

struct Oracle {
  const Scene& scene;
  viewpoints::CameraModel cam;
  ViewVisibilityParams params;

  Verdict Judge(const ViewPose& pose, const SurfaceSample& s) const {
    const double h = pose.heading_rad, pt = pose.pitch_rad;
    const Eigen::Vector3d fwd(std::sin(h) * std::cos(pt),
                              std::cos(h) * std::cos(pt), std::sin(pt));
    const Eigen::Vector3d right(std::cos(h), -std::sin(h), 0);
    const Eigen::Vector3d up = right.cross(fwd);
    const Eigen::Vector3d d = s.position - pose.position;
    const double dist = d.norm();
    if (dist < params.min_distance_m || dist > params.max_distance_m)
      return Verdict::kNotSeen;
    const double cos_inc = -s.normal.dot(d) / dist;
    if (std::acos(std::clamp(cos_inc, -1.0, 1.0)) >= params.max_incidence_rad)
      return Verdict::kNotSeen;
    const double depth = fwd.dot(d);
    if (depth <= 0) return Verdict::kNotSeen;
    const double f = cam.focal_length_m / cam.pixel_size_m;
    const double x = f * right.dot(d) / depth, y = f * up.dot(d) / depth;
    const double hx = 0.5 * cam.width_px - params.image_margin_px;
    const double hy = 0.5 * cam.height_px - params.image_margin_px;
    const double edge = std::min(hx - std::abs(x), hy - std::abs(y));
    if (std::abs(edge) < 1e-6 * hx) return Verdict::kAmbiguous;
    if (edge < 0) return Verdict::kNotSeen;
    // Occlusion: the segment camera -> sample, both ends shortened by eps.
    const Eigen::Vector3d dir = d / dist;
    bool ambiguous = false;
    for (const auto& t : scene.mesh.triangles) {
      const int r = SegmentHitsTriangle(
          pose.position, dir, params.ray_eps_m, dist - params.ray_eps_m,
          scene.mesh.vertices[t[0]], scene.mesh.vertices[t[1]],
          scene.mesh.vertices[t[2]]);
      if (r == 1) return Verdict::kNotSeen;
      if (r < 0) ambiguous = true;
    }
    return ambiguous ? Verdict::kAmbiguous : Verdict::kSeen;
  }
};

// Poses on rings around a scene's centre looking at random points on it,
// plus a few nadir ones.
std::vector<ViewPose> RandomPoses(const Eigen::Vector3d& centre, double radius,
                                  double top, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ViewPose> out;
  for (int i = 0; i < n; ++i) {
    ViewPose p;
    if (i % 5 == 4) {
      p.position = centre + Eigen::Vector3d((u(rng) - 0.5) * radius,
                                            (u(rng) - 0.5) * radius,
                                            top + 10 + 30 * u(rng));
      p.heading_rad = 2 * M_PI * u(rng);
      p.pitch_rad = -M_PI / 2;
    } else {
      const double a = 2 * M_PI * u(rng);
      const double r = radius * (0.8 + 0.6 * u(rng));
      p.position = centre + Eigen::Vector3d(r * std::cos(a), r * std::sin(a),
                                            2 + (top + 20) * u(rng));
      const Eigen::Vector3d look =
          centre + Eigen::Vector3d((u(rng) - 0.5) * radius * 0.6,
                                   (u(rng) - 0.5) * radius * 0.6, top * u(rng));
      HeadingPitchOf(look - p.position, &p.heading_rad, &p.pitch_rad);
    }
    out.push_back(p);
  }
  return out;
}

struct Tally {
  int compared = 0, ambiguous = 0, seen = 0, mismatches = 0;
};

void CompareWithOracle(const Scene& scene, const ViewVisibility& vis,
                       const std::vector<ViewPose>& poses, Tally* tally) {
  const Oracle oracle{scene, vis.camera(), vis.params()};
  for (size_t k = 0; k < poses.size(); ++k) {
    const auto obs = vis.See(poses[k]);
    for (size_t i = 1; i < obs.size(); ++i)
      ASSERT_LT(obs[i - 1].sample, obs[i].sample) << "ascending, no repeats";
    std::vector<uint8_t> seen(scene.samples.size(), 0);
    for (const auto& o : obs) seen[static_cast<size_t>(o.sample)] = 1;
    for (size_t i = 0; i < scene.samples.size(); ++i) {
      const Verdict v = oracle.Judge(poses[k], scene.samples[i]);
      if (v == Verdict::kAmbiguous) {
        ++tally->ambiguous;
        continue;
      }
      ++tally->compared;
      tally->seen += v == Verdict::kSeen;
      if ((v == Verdict::kSeen) != (seen[i] != 0)) {
        ++tally->mismatches;
        ADD_FAILURE() << "pose " << k << " sample " << i << " oracle "
                      << (v == Verdict::kSeen) << " ours " << int{seen[i]};
        if (tally->mismatches > 10) return;
      }
    }
  }
}

TEST(ViewVisibilityTest, EqualsABruteForceOracleAroundTestBuildings) {
  struct Case {
    geometry::TriangleMesh mesh;
    Eigen::Vector3d centre;
    double top;
  };
  std::vector<Case> cases;
  {
    auto m = testing::LShapedBuilding();
    testing::AddGround(&m, 20, 15, 35);
    cases.push_back({std::move(m), {20, 15, 0}, 15});
  }
  cases.push_back({testing::CourtyardBuilding(), {20, 20, 0}, 14});
  cases.push_back({testing::OverhangBuilding(4.0), {15, 15, 0}, 14});
  {
    auto m = testing::TowerAndHall();
    testing::AddGround(&m, 35, 6, 45);
    cases.push_back({std::move(m), {35, 6, 0}, 60});
  }
  Tally tally;
  uint64_t seed = 1;
  for (auto& c : cases) {
    const Scene scene = MakeScene(std::move(c.mesh), 1.5);
    ViewVisibilityParams p;
    p.max_distance_m = 80;
    p.min_distance_m = 2;
    p.max_incidence_rad = 80 * kDeg;
    auto vis = Make(scene, p);
    ASSERT_NE(vis, nullptr);
    CompareWithOracle(scene, *vis, RandomPoses(c.centre, 35, c.top, 15, seed++),
                      &tally);
  }
  EXPECT_EQ(tally.mismatches, 0);
  // The comparison is not vacuous: many samples seen, few left undecided.
  EXPECT_GT(tally.seen, 5000);
  EXPECT_LT(tally.ambiguous, tally.compared / 1000 + 10);
  RecordProperty("compared", tally.compared);
  RecordProperty("ambiguous", tally.ambiguous);
}

TEST(ViewVisibilityTest, EqualsTheOracleWithAMarginAndFineMesh) {
  auto m = testing::CourtyardBuilding(4.0);
  testing::AddGround(&m, 20, 20, 30, 8.0);
  const Scene scene = MakeScene(std::move(m), 1.2);
  ViewVisibilityParams p;
  p.image_margin_px = 400;
  p.max_distance_m = 60;
  auto vis = Make(scene, p);
  ASSERT_NE(vis, nullptr);
  Tally tally;
  CompareWithOracle(scene, *vis, RandomPoses({20, 20, 0}, 30, 14, 10, 99),
                    &tally);
  EXPECT_EQ(tally.mismatches, 0);
  EXPECT_GT(tally.seen, 2000);
}

// A wall with a box in front of it: the camera never sees the part of the
// wall the box hides, and sees the rest of the wall's face in the image.
TEST(ViewVisibilityTest, AnOccludedSampleIsNeverSeen) {
  geometry::TriangleMesh m;
  // Wall: x in [-15, 15], y in [10, 11], z in [0, 12]; its face y = 10
  // looks at the camera at the origin. Box: x in [-2, 2], y in [4, 6],
  // z in [0, 6].
  testing::AddPrism(&m, {{-15, 10}, {15, 10}, {15, 11}, {-15, 11}}, {}, 0, 12);
  testing::AddPrism(&m, {{-2, 4}, {2, 4}, {2, 6}, {-2, 6}}, {}, 0, 6);
  const Scene scene = MakeScene(std::move(m), 0.25);
  ViewVisibilityParams p;
  p.max_distance_m = 50;
  auto vis = Make(scene, p);
  ASSERT_NE(vis, nullptr);
  ViewPose pose;
  pose.position = {0, -5, 3};
  HeadingPitchOf(Eigen::Vector3d(0, 15, 3), &pose.heading_rad, &pose.pitch_rad);
  const CameraFrame frame(pose, vis->camera());
  std::vector<uint8_t> seen(scene.samples.size(), 0);
  for (const auto& o : vis->See(pose)) seen[static_cast<size_t>(o.sample)] = 1;
  // The box as slabs: does the segment pass through its (shrunk or grown)
  // volume?
  const auto through_box = [&](const Eigen::Vector3d& to, double grow) {
    const Eigen::Vector3d lo(-2 - grow, 4 - grow, -grow),
        hi(2 + grow, 6 + grow, 6 + grow);
    const Eigen::Vector3d d = to - pose.position;
    double t0 = 0, t1 = 1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) {
        if (pose.position[k] < lo[k] || pose.position[k] > hi[k]) return false;
        continue;
      }
      double a = (lo[k] - pose.position[k]) / d[k];
      double b = (hi[k] - pose.position[k]) / d[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
    return t0 < t1;
  };
  int hidden = 0, open = 0;
  for (size_t i = 0; i < scene.samples.size(); ++i) {
    const SurfaceSample& s = scene.samples[i];
    if (!(s.normal.y() < -0.99 && std::abs(s.position.y() - 10) < 1e-9))
      continue;  // only the wall's front face
    if (through_box(s.position, -0.05)) {
      EXPECT_FALSE(seen[i]) << i;
      ++hidden;
    } else if (!through_box(s.position, 0.05) && s.position.z() > 0.05 &&
               frame.InImage(s.position)) {
      EXPECT_TRUE(seen[i]) << i;
      ++open;
    }
  }
  EXPECT_GT(hidden, 200);
  EXPECT_GT(open, 1000);
}

// A 100 x 100 m ground plate, samples every ~1 m.
Scene Plate() {
  geometry::TriangleMesh m;
  testing::AddGround(&m, 0, 0, 50, 10.0);
  return MakeScene(std::move(m), 1.0);
}

TEST(ViewVisibilityTest, NadirSeesExactlyTheFootprint) {
  const Scene scene = Plate();
  for (const double margin : {0.0, 500.0}) {
    ViewVisibilityParams p;
    p.image_margin_px = margin;
    auto vis = Make(scene, p);
    ASSERT_NE(vis, nullptr);
    const viewpoints::CameraModel cam;
    ViewPose pose;
    pose.position = {3, -2, 30};
    pose.heading_rad = 0;  // image x east, y north
    const double f = cam.focal_length_m / cam.pixel_size_m;
    const double hx = 30 * (0.5 * cam.width_px - margin) / f;
    const double hy = 30 * (0.5 * cam.height_px - margin) / f;
    std::vector<uint8_t> seen(scene.samples.size(), 0);
    for (const auto& o : vis->See(pose))
      seen[static_cast<size_t>(o.sample)] = 1;
    int in = 0, out = 0;
    for (size_t i = 0; i < scene.samples.size(); ++i) {
      const Eigen::Vector3d d = scene.samples[i].position - pose.position;
      const double ex = std::abs(d.x()) - hx, ey = std::abs(d.y()) - hy;
      if (std::max(ex, ey) < -1e-6) {
        EXPECT_TRUE(seen[i]) << i;
        ++in;
      } else if (std::max(ex, ey) > 1e-6) {
        EXPECT_FALSE(seen[i]) << i;
        ++out;
      }
    }
    EXPECT_GT(in, 300);
    EXPECT_GT(out, 300);
  }
}

// The samples seen with `cut` are exactly those seen with wide limits
// that pass `keep` (which sees the true incidence and distance), up to a
// band of +-`band` around the limit.
template <typename Keep>
void ExpectCutBy(const Scene& scene, const ViewPose& pose,
                 const ViewVisibilityParams& cut, Keep keep, int* dropped,
                 int* kept) {
  ViewVisibilityParams wide;
  wide.max_distance_m = 500;
  wide.min_distance_m = 0;
  auto all = Make(scene, wide);
  auto part = Make(scene, cut);
  ASSERT_NE(all, nullptr);
  ASSERT_NE(part, nullptr);
  std::vector<uint8_t> in_part(scene.samples.size(), 0);
  for (const auto& o : part->See(pose))
    in_part[static_cast<size_t>(o.sample)] = 1;
  for (const auto& o : all->See(pose)) {
    const SurfaceSample& s = scene.samples[static_cast<size_t>(o.sample)];
    const Eigen::Vector3d to_cam = pose.position - s.position;
    const double dist = to_cam.norm();
    const double inc = std::acos(s.normal.dot(to_cam) / dist);
    // The observation's own numbers are the geometry's.
    EXPECT_NEAR(o.distance_m, dist, 1e-4);
    EXPECT_NEAR(o.incidence_rad, inc, 1e-5);
    const int k = keep(inc, dist);  // 1 keep, 0 drop, -1 on the limit
    if (k < 0) continue;
    EXPECT_EQ(in_part[static_cast<size_t>(o.sample)], k) << o.sample;
    ++(k ? *kept : *dropped);
  }
}

TEST(ViewVisibilityTest, IncidenceExcludesWhatItShould) {
  const Scene scene = Plate();
  // From 20 m high looking north 30 deg down: farther samples are seen at
  // steeper incidence (60 deg at 40 m).
  ViewPose pose;
  pose.position = {0, -45, 20};
  pose.pitch_rad = -30 * kDeg;
  ViewVisibilityParams cut;
  cut.max_distance_m = 500;
  cut.max_incidence_rad = 60 * kDeg;
  int dropped = 0, kept = 0;
  ExpectCutBy(
      scene, pose, cut,
      [](double inc, double) {
        return inc > 60.01 * kDeg ? 0 : inc < 59.99 * kDeg ? 1 : -1;
      },
      &dropped, &kept);
  EXPECT_GT(dropped, 300);
  EXPECT_GT(kept, 100);
}

TEST(ViewVisibilityTest, RangeExcludesWhatItShould) {
  const Scene scene = Plate();
  // 50 deg down from 20 m: the image reaches from ~21 m to ~50 m away.
  ViewPose pose;
  pose.position = {0, -45, 20};
  pose.pitch_rad = -50 * kDeg;
  ViewVisibilityParams cut;
  cut.min_distance_m = 25;
  cut.max_distance_m = 40;
  int dropped = 0, kept = 0;
  ExpectCutBy(
      scene, pose, cut,
      [](double, double d) {
        if (d < 24.99 || d > 40.01) return 0;
        return d > 25.01 && d < 39.99 ? 1 : -1;
      },
      &dropped, &kept);
  EXPECT_GT(dropped, 200);
  EXPECT_GT(kept, 200);
}

TEST(ViewVisibilityTest, BackFacingAndBehindAreNotSeen) {
  const Scene scene = Plate();
  auto vis = Make(scene);
  ASSERT_NE(vis, nullptr);
  ViewPose below;  // under the plate, looking up at its back
  below.position = {0, 0, -30};
  below.pitch_rad = 80 * kDeg;
  EXPECT_TRUE(vis->See(below).empty());
  ViewPose away;  // above it, looking at the sky
  away.position = {0, 0, 30};
  away.pitch_rad = 10 * kDeg;
  EXPECT_TRUE(vis->See(away).empty());
  ViewPose nan;
  nan.position = {std::nan(""), 0, 30};
  EXPECT_TRUE(vis->See(nan).empty());
  ViewPose nadir;
  nadir.position = {0, 0, 30};
  EXPECT_FALSE(vis->See(nadir).empty());
}

TEST(ViewVisibilityTest, SeeAllEqualsSeeWithOneOrTwoThreads) {
  auto m = testing::TowerAndHall(5.0);
  testing::AddGround(&m, 35, 6, 45, 10.0);
  const Scene scene = MakeScene(std::move(m), 1.0);
  const auto poses = RandomPoses({35, 6, 0}, 40, 60, 60, 5);
  std::vector<std::vector<std::vector<Observation>>> results;
  for (const int threads : {1, 2}) {
    ViewVisibilityParams p;
    p.threads = threads;
    auto vis = Make(scene, p);
    ASSERT_NE(vis, nullptr);
    NullProgressSink progress;
    VisibilityStats stats;
    auto all = vis->SeeAll(poses, NeverCancelled(), progress, &stats);
    ASSERT_THAT(all, IsOk());
    ASSERT_EQ(all->size(), poses.size());
    int64_t rays = 0, seen = 0;
    for (size_t k = 0; k < poses.size(); ++k) {
      const auto one = vis->See(poses[k]);
      ASSERT_EQ((*all)[k].size(), one.size()) << k;
      for (size_t i = 0; i < one.size(); ++i) {
        EXPECT_EQ((*all)[k][i].sample, one[i].sample);
        EXPECT_EQ((*all)[k][i].incidence_rad, one[i].incidence_rad);
        EXPECT_EQ((*all)[k][i].distance_m, one[i].distance_m);
      }
      rays += static_cast<int64_t>(vis->RayTargets(poses[k]).size());
      seen += static_cast<int64_t>(one.size());
    }
    EXPECT_EQ(stats.views, static_cast<int64_t>(poses.size()));
    EXPECT_EQ(stats.rays, rays);
    EXPECT_GE(stats.rays, seen);
    EXPECT_GT(seen, 10000);
    EXPECT_GT(stats.seconds, 0);
    results.push_back(std::move(*all));
  }
  for (size_t k = 0; k < poses.size(); ++k) {
    ASSERT_EQ(results[0][k].size(), results[1][k].size());
    for (size_t i = 0; i < results[0][k].size(); ++i)
      EXPECT_EQ(results[0][k][i].sample, results[1][k][i].sample);
  }
}

TEST(ViewVisibilityTest, RayTargetsAreTheTestedSamplesInSpatialOrder) {
  auto m = testing::LShapedBuilding(3.0);
  testing::AddGround(&m, 20, 15, 35, 5.0);
  const Scene scene = MakeScene(std::move(m), 0.5);
  auto vis = Make(scene);
  ASSERT_NE(vis, nullptr);
  ViewPose pose;
  pose.position = {-20, -20, 35};
  HeadingPitchOf(Eigen::Vector3d(40, 35, -35), &pose.heading_rad,
                 &pose.pitch_rad);
  const auto targets = vis->RayTargets(pose);
  const auto obs = vis->See(pose);
  ASSERT_GT(obs.size(), 1000u);
  EXPECT_GE(targets.size(), obs.size());
  // Every seen sample is a target; consecutive targets are mostly close
  // (Morton order), unlike the samples' own order.
  std::vector<Eigen::Vector3d> seen_pos;
  for (const auto& o : obs)
    seen_pos.push_back(scene.samples[static_cast<size_t>(o.sample)].position);
  const auto step = [](const std::vector<Eigen::Vector3d>& v) {
    std::vector<double> d;
    for (size_t i = 1; i < v.size(); ++i) d.push_back((v[i] - v[i - 1]).norm());
    std::sort(d.begin(), d.end());
    return d[d.size() * 9 / 10];
  };
  EXPECT_LT(step(targets), 2.0);
  for (const auto& q : seen_pos) {
    EXPECT_NE(std::find(targets.begin(), targets.end(), q), targets.end());
  }
}

TEST(ViewVisibilityTest, RejectsMalformedParamsAndSamples) {
  const Scene scene = Plate();
  const viewpoints::CameraModel cam;
  const auto bad = [&](ViewVisibilityParams p) {
    return ViewVisibility::Create(*scene.caster, scene.samples, cam, p);
  };
  ViewVisibilityParams p;
  p.min_distance_m = 50;
  p.max_distance_m = 40;
  EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                               HasSubstr("min_distance_m")));
  p = {};
  p.min_distance_m = -1;
  EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                               HasSubstr("min_distance_m")));
  p = {};
  p.max_distance_m = std::nan("");
  EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                               HasSubstr("max_distance_m")));
  p = {};
  p.max_distance_m = HUGE_VAL;
  EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                               HasSubstr("max_distance_m")));
  for (const double inc : {0.0, -0.1, 1.6, std::nan("")}) {
    p = {};
    p.max_incidence_rad = inc;
    EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                                 HasSubstr("max_incidence")))
        << inc;
  }
  for (const double margin : {-1.0, 1824.0, std::nan("")}) {
    p = {};
    p.image_margin_px = margin;
    EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                                 HasSubstr("image_margin_px")))
        << margin;
  }
  p = {};
  p.threads = -1;
  EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                               HasSubstr("threads")));
  p = {};
  p.ray_eps_m = -1;
  EXPECT_THAT(bad(p), StatusIs(absl::StatusCode::kInvalidArgument,
                               HasSubstr("ray_eps_m")));
  viewpoints::CameraModel no_focal;
  no_focal.focal_length_m = 0;
  EXPECT_THAT(ViewVisibility::Create(*scene.caster, scene.samples, no_focal,
                                     ViewVisibilityParams{}),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  auto samples = scene.samples;
  samples[7].normal = {0, 0, 2};
  EXPECT_THAT(ViewVisibility::Create(*scene.caster, samples, cam, {}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("sample 7 has a non-unit normal")));
  samples = scene.samples;
  samples[3].position.z() = std::nan("");
  EXPECT_THAT(ViewVisibility::Create(*scene.caster, samples, cam, {}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("sample 3 has a non-finite position")));
  // No samples: valid, sees nothing.
  auto empty = ViewVisibility::Create(*scene.caster, {}, cam, {});
  ASSERT_THAT(empty, IsOk());
  EXPECT_TRUE((*empty)->See(ViewPose{{0, 0, 30}}).empty());
}

class CancelOnReport : public ProgressSink {
 public:
  explicit CancelOnReport(CancelToken* token) : token_(token) {}
  void Report(std::string_view, double fraction, std::string_view) override {
    ++reports;
    last = fraction;
    if (token_ != nullptr) token_->Cancel();
  }
  int reports = 0;
  double last = -1;

 private:
  CancelToken* token_;
};

TEST(ViewVisibilityTest, SeeAllHonoursCancelAndReportsProgress) {
  const Scene scene = Plate();
  ViewVisibilityParams p;
  p.threads = 2;
  auto vis = Make(scene, p);
  ASSERT_NE(vis, nullptr);
  std::vector<ViewPose> poses(400, ViewPose{{0, 0, 30}});
  CancelToken pre;
  pre.Cancel();
  NullProgressSink null;
  EXPECT_THAT(vis->SeeAll(poses, pre, null),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  CancelToken token;
  CancelOnReport cancelling(&token);
  EXPECT_THAT(vis->SeeAll(poses, token, cancelling),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  EXPECT_GE(cancelling.reports, 1);
  CancelOnReport counting(nullptr);
  EXPECT_THAT(vis->SeeAll(poses, NeverCancelled(), counting), IsOk());
  EXPECT_GT(counting.reports, 2);
  EXPECT_EQ(counting.last, 1.0);
}

}  // namespace
}  // namespace vantage::visibility
