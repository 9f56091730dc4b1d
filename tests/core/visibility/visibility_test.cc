#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "core/visibility/ray_caster.h"
#include "core/visibility/surface_samples.h"
#include "core/visibility/visibility_rate.h"
#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::visibility {
namespace {

using geometry::TriangleMesh;

// A 10 x 10 x 20 m tower (box) and, east of it, a 10 x 10 m house with a
// gabled roof (eaves 6 m, ridge 9 m along y), placed far from the origin
// like real RD coordinates.
constexpr double kX0 = 85000, kY0 = 447000;

void AddQuad(TriangleMesh* m, Eigen::Vector3d a, Eigen::Vector3d b,
             Eigen::Vector3d c, Eigen::Vector3d d) {
  const int base = static_cast<int>(m->vertices.size());
  for (const auto& p : {a, b, c, d})
    m->vertices.push_back(p + Eigen::Vector3d(kX0, kY0, 0));
  m->triangles.emplace_back(base, base + 1, base + 2);
  m->triangles.emplace_back(base, base + 2, base + 3);
}

TriangleMesh Scene() {
  TriangleMesh m;
  // Tower x in [0, 10], y in [0, 10], z in [0, 20].
  AddQuad(&m, {0, 0, 20}, {10, 0, 20}, {10, 10, 20}, {0, 10, 20});
  AddQuad(&m, {0, 0, 0}, {10, 0, 0}, {10, 0, 20}, {0, 0, 20});
  AddQuad(&m, {10, 0, 0}, {10, 10, 0}, {10, 10, 20}, {10, 0, 20});
  AddQuad(&m, {10, 10, 0}, {0, 10, 0}, {0, 10, 20}, {10, 10, 20});
  AddQuad(&m, {0, 10, 0}, {0, 0, 0}, {0, 0, 20}, {0, 10, 20});
  // House x in [15, 25]: walls to 6 m, roof planes meeting at x = 20, z = 9.
  AddQuad(&m, {15, 0, 6}, {20, 0, 9}, {20, 10, 9}, {15, 10, 6});  // west slope
  AddQuad(&m, {20, 0, 9}, {25, 0, 6}, {25, 10, 6}, {20, 10, 9});  // east slope
  AddQuad(&m, {15, 0, 0}, {25, 0, 0}, {25, 0, 6}, {15, 0, 6});
  AddQuad(&m, {25, 0, 0}, {25, 10, 0}, {25, 10, 6}, {25, 0, 6});
  AddQuad(&m, {25, 10, 0}, {15, 10, 0}, {15, 10, 6}, {25, 10, 6});
  AddQuad(&m, {15, 10, 0}, {15, 0, 0}, {15, 0, 6}, {15, 10, 6});
  return m;
}

// Independent oracle: Moller-Trumbore over every triangle, in doubles.
bool SegmentBlocked(const TriangleMesh& m, const Eigen::Vector3d& a,
                    const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d v0 = m.vertices[t[0]], e1 = m.vertices[t[1]] - v0,
                          e2 = m.vertices[t[2]] - v0;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Eigen::Vector3d s = a - v0;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double tt = e2.dot(q) / det;
    if (tt > 1e-6 && tt < 1 - 1e-6) return true;
  }
  return false;
}

std::vector<SurfacePoint> RoofSamples() {
  std::vector<SurfacePoint> pts;
  const double s = 3.0 / std::sqrt(34.0),
               c = 5.0 / std::sqrt(34.0);  // slope 3 in 5
  for (double y = 0.5; y < 10; y += 1.0) {
    for (double x = 15.5; x < 25; x += 1.0) {
      const bool west = x < 20;
      const double z = west ? 6 + 0.6 * (x - 15) : 9 - 0.6 * (x - 20);
      pts.push_back(
          {{kX0 + x, kY0 + y, z},
           west ? Eigen::Vector3d(-s, 0, c) : Eigen::Vector3d(s, 0, c)});
    }
  }
  // Ineligible: a wall point and a downward-facing point.
  pts.push_back({{kX0 + 25, kY0 + 5, 3}, Eigen::Vector3d(1, 0, 0)});
  pts.push_back({{kX0 + 20, kY0 + 5, 5}, Eigen::Vector3d(0, 0, -1)});
  return pts;
}

TEST(RayCaster, BlocksThroughTheTowerAndClearsAboveIt) {
  auto rc = RayCaster::Create(Scene());
  ASSERT_OK(rc);
  EXPECT_EQ((*rc)->triangle_count(), 22u);
  const Eigen::Vector3d west(kX0 - 10, kY0 + 5, 10),
      east(kX0 + 12, kY0 + 5, 10);
  EXPECT_FALSE((*rc)->Clear(west, east));
  EXPECT_TRUE((*rc)->Clear(west + Eigen::Vector3d(0, 0, 15),
                           east + Eigen::Vector3d(0, 0, 15)));
  // A point on the roof sees the sky.
  EXPECT_TRUE((*rc)->Clear({kX0 + 5, kY0 + 5, 20.01}, {kX0 + 5, kY0 + 5, 80}));
  std::vector<Eigen::Vector3d> targets = {east,
                                          east + Eigen::Vector3d(0, 0, 40)};
  std::vector<uint8_t> clear;
  (*rc)->ClearBatch(west + Eigen::Vector3d(0, 0, 1), targets, &clear);
  EXPECT_THAT(clear, ::testing::ElementsAre(0, 1));
}

TEST(RayCaster, RejectsBadMeshes) {
  EXPECT_FALSE(RayCaster::Create(TriangleMesh()).ok());
  TriangleMesh bad;
  bad.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad.triangles = {{0, 1, 5}};
  EXPECT_THAT(RayCaster::Create(bad),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("index")));
}

TEST(EvaluateVisibility, MatchesABruteForceOracleAndTheThreeViewRule) {
  const TriangleMesh mesh = Scene();
  auto rc = RayCaster::Create(mesh);
  ASSERT_OK(rc);
  const auto pts = RoofSamples();
  viewpoints::CameraModel cam;
  // Two rows of nadir viewpoints at 26 m, west of the house and over the
  // tower: the tower hides the west slope from several of them (10 of 100
  // points keep >= 3 views; 40 would without occlusion), and the east slope
  // turns away from the western ones.
  std::vector<viewpoints::Viewpoint> vps;
  for (double x = -20; x <= 16; x += 6.5) {
    for (const double y : {2.0, 8.0}) {
      viewpoints::Viewpoint v;
      v.position = {kX0 + x, kY0 + y, 26};
      vps.push_back(v);
    }
  }
  VisibilityParams params;
  auto rep = EvaluateVisibility(**rc, pts, vps, cam, params, NeverCancelled());
  ASSERT_OK(rep);
  const double cos75 = std::cos(params.max_observation_angle_rad);
  const double tx = 0.5 * cam.SensorWidthM() / cam.focal_length_m,
               ty = 0.5 * cam.SensorHeightM() / cam.focal_length_m;
  int eligible = 0, enough = 0, occluded_somewhere = 0,
      enough_without_occlusion = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto& sp = pts[i];
    if (sp.normal.z() < std::cos(80 * M_PI / 180)) {
      EXPECT_EQ(rep->views[i], -1);
      continue;
    }
    ++eligible;
    int views = 0, unoccluded_views = 0;
    for (const auto& v : vps) {
      const Eigen::Vector3d d = v.position - sp.position;
      if (d.z() <= 0 || std::abs(d.x()) > d.z() * tx ||
          std::abs(d.y()) > d.z() * ty)
        continue;
      if (d.normalized().dot(sp.normal) < cos75) continue;
      ++unoccluded_views;
      if (SegmentBlocked(mesh, sp.position + 0.05 * sp.normal, v.position)) {
        ++occluded_somewhere;
        continue;
      }
      ++views;
    }
    EXPECT_EQ(rep->views[i], views) << "point " << i;
    enough += views >= 3;
    enough_without_occlusion += unoccluded_views >= 3;
  }
  // The scene really tests occlusion: it changes which points pass the
  // three-view rule.
  EXPECT_GT(occluded_somewhere, 0);
  EXPECT_GT(enough_without_occlusion, enough);
  EXPECT_EQ(rep->eligible, eligible);
  EXPECT_EQ(rep->seen_enough, enough);
  EXPECT_DOUBLE_EQ(rep->rate, static_cast<double>(enough) / eligible);
  EXPECT_LT(rep->rate, 1.0) << enough << " of " << eligible;
  EXPECT_GT(rep->rate, 0.0) << enough << " of " << eligible;
}

TEST(EvaluateVisibility, ObservationAngleLimitExcludesGrazingViews) {
  const TriangleMesh mesh = Scene();
  auto rc = RayCaster::Create(mesh);
  ASSERT_OK(rc);
  // A steep (80 deg) roof point facing east, seen from straight above: the
  // angle between its normal and the view ray is 80 deg > 75.
  SurfacePoint steep{
      {kX0 + 30, kY0 + 5, 1},
      Eigen::Vector3d(std::sin(80 * M_PI / 180), 0, std::cos(80 * M_PI / 180))};
  viewpoints::Viewpoint above;
  above.position = {kX0 + 30, kY0 + 5, 40};
  viewpoints::Viewpoint east = above;
  east.position.x() += 20;  // looks at it from the side it faces
  VisibilityParams params;
  params.min_normal_z = 0.1;
  auto rep =
      EvaluateVisibility(**rc, {steep}, {above, east},
                         viewpoints::CameraModel(), params, NeverCancelled());
  ASSERT_OK(rep);
  EXPECT_EQ(rep->views[0], 1);
}

TEST(InNadirFrustum, RespectsHeadingAndFov) {
  viewpoints::CameraModel cam;
  viewpoints::Viewpoint v;
  v.position = {0, 0, 100};
  const double half_w =
      100 * 0.5 * cam.SensorWidthM() / cam.focal_length_m;  // ~75 m
  EXPECT_TRUE(InNadirFrustum(v, cam, {half_w - 1, 0, 0}));
  EXPECT_FALSE(InNadirFrustum(
      v, cam, {0, half_w - 1, 0}));  // the short side is north-south
  v.heading_rad = M_PI / 2;          // facing east: long side north-south
  EXPECT_TRUE(InNadirFrustum(v, cam, {0, half_w - 1, 0}));
  EXPECT_FALSE(InNadirFrustum(v, cam, {0, 0, 101}));
}

}  // namespace
}  // namespace vantage::visibility

namespace vantage::visibility {
namespace {

TEST(SampleSurface, UniformDensityWithTriangleNormalsInsideTheRegion) {
  geometry::TriangleMesh m;
  m.vertices = {{0, 0, 5},  {10, 0, 5},  {10, 10, 5}, {0, 10, 5},
                {20, 0, 0}, {20, 10, 0}, {20, 0, 10}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};  // a 100 m^2 roof and a wall
  std::mt19937_64 rng(5);
  const auto all = SampleSurface(m, {}, 4.0, rng);
  EXPECT_NEAR(static_cast<double>(all.size()), 400 + 4 * 50, 3);
  const geometry::Ring2 roof = {{-1, -1}, {11, -1}, {11, 11}, {-1, 11}};
  const auto on_roof = SampleSurface(m, {roof}, 4.0, rng);
  EXPECT_NEAR(static_cast<double>(on_roof.size()), 400, 2);
  for (const auto& p : on_roof) {
    EXPECT_NEAR(p.position.z(), 5, 1e-12);
    EXPECT_NEAR(p.normal.z(), 1, 1e-12);
  }
}

}  // namespace
}  // namespace vantage::visibility

namespace vantage::visibility {
namespace {

// Distance from p to the surface of the axis-aligned box [lo, hi]: outside,
// the norm of the per-axis overshoot; inside, the nearest face.
double BoxSurfaceDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                          const Eigen::Vector3d& hi) {
  const Eigen::Vector3d over =
      (lo - p).cwiseMax(p - hi).cwiseMax(Eigen::Vector3d::Zero());
  if (over.squaredNorm() > 0) return over.norm();
  return (p - lo).cwiseMin(hi - p).minCoeff();
}

class DistanceToSurfaceTest : public ::testing::Test {
 protected:
  // A 10 x 20 x 30 m box at RD-like coordinates (the caster shifts them).
  const Eigen::Vector3d lo_{kX0, kY0, 2};
  const Eigen::Vector3d hi_{kX0 + 10, kY0 + 20, 32};
  void SetUp() override {
    geometry::TriangleMesh m;
    testing::AddBox(&m, {lo_, hi_});
    auto rc = RayCaster::Create(m);
    ASSERT_OK(rc);
    caster_ = std::move(*rc);
  }
  Eigen::Vector3d At(double x, double y, double z) const {
    return lo_ + Eigen::Vector3d(x, y, z);
  }
  std::unique_ptr<RayCaster> caster_;
};

TEST_F(DistanceToSurfaceTest, FacesEdgesCornersAndInside) {
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    Eigen::Vector3d p;
    double want;
  };
  const Case cases[] = {
      {At(-3, 5, 5), 3},                            // off the west face
      {At(5, 10, 34), 4},                           // above the roof
      {At(-3, -4, 5), 5},                           // off the south-west edge
      {At(12, 22, 15), std::sqrt(8.0)},             // off the NE edge
      {At(-1, -2, -2), 3},                          // off the bottom SW corner
      {At(13, 24, 42), std::sqrt(9 + 16 + 144.0)},  // off the top NE corner
      {At(2, 10, 15), 2},  // inside, nearest the west face
      {At(5, 10, 29), 1},  // inside, under the roof
      {At(5, 0, 5), 0},    // on a face
  };
  for (const auto& c : cases) {
    const auto d = caster_->DistanceToSurface(c.p, inf);
    ASSERT_TRUE(d.has_value()) << c.p.transpose();
    EXPECT_NEAR(*d, c.want, 1e-4) << (c.p - lo_).transpose();
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(-8, 18), uy(-8, 28), uz(-8, 38);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p = At(ux(rng), uy(rng), uz(rng));
    const auto d = caster_->DistanceToSurface(p, inf);
    ASSERT_TRUE(d.has_value());
    ASSERT_NEAR(*d, BoxSurfaceDistance(p, lo_, hi_), 1e-4)
        << (p - lo_).transpose();
  }
}

TEST_F(DistanceToSurfaceTest, BeyondMaxDistanceIsNullopt) {
  const Eigen::Vector3d p = At(-3, 5, 5);  // 3 m off the west face
  EXPECT_FALSE(caster_->DistanceToSurface(p, 2.9).has_value());
  const auto d = caster_->DistanceToSurface(p, 3.1);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(*d, 3, 1e-4);
  EXPECT_FALSE(caster_->DistanceToSurface(At(-50, 5, 5), 40).has_value());
  // Bad input never reaches Embree.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(caster_->DistanceToSurface(At(nan, 0, 0), 10).has_value());
  EXPECT_FALSE(caster_->DistanceToSurface(p, -1).has_value());
  EXPECT_FALSE(caster_->DistanceToSurface(p, nan).has_value());
}

TEST_F(DistanceToSurfaceTest, ConcurrentCallsAgreeWithTheAnalyticDistance) {
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937_64 rng(100 + t);
      std::uniform_real_distribution<double> u(-10, 40);
      for (int i = 0; i < 3000; ++i) {
        const Eigen::Vector3d p = At(u(rng), u(rng), u(rng));
        const double want = BoxSurfaceDistance(p, lo_, hi_);
        const auto d = caster_->DistanceToSurface(p, 12.0);
        const bool ok = want <= 12.0 - 1e-3
                            ? d.has_value() && std::abs(*d - want) < 1e-4
                        : want > 12.0 + 1e-3 ? !d.has_value()
                                             : true;
        if (!ok) ++wrong;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(RayCasterIsInside, ClosedBoxOpenFloorAndARoofOnlyPlate) {
  geometry::TriangleMesh m;
  testing::AddBox(&m, {{0, 0, 0}, {10, 10, 10}});
  auto rc = RayCaster::Create(m);
  ASSERT_OK(rc);
  EXPECT_TRUE((*rc)->IsInside({5, 5, 5}));
  EXPECT_TRUE((*rc)->IsInside({0.5, 9.5, 9.9}));
  EXPECT_FALSE((*rc)->IsInside({-1, 5, 5}));
  EXPECT_FALSE((*rc)->IsInside({5, 5, 11}));
  EXPECT_FALSE((*rc)->IsInside({20, 20, 20}));
  EXPECT_FALSE((*rc)->IsInside({std::nan(""), 5, 5}));
  // Without its floor (LoD2 models often lack one) the inside still wins
  // the vote.
  geometry::TriangleMesh open = m;
  open.triangles.erase(open.triangles.begin(), open.triangles.begin() + 2);
  auto rc_open = RayCaster::Create(open);
  ASSERT_OK(rc_open);
  EXPECT_TRUE((*rc_open)->IsInside({5, 5, 5}));
  EXPECT_FALSE((*rc_open)->IsInside({5, 5, -3}));
  // Under a lone upward-facing plate: one back hit of six, outside.
  geometry::TriangleMesh plate;
  plate.vertices = {{0, 0, 10}, {10, 0, 10}, {10, 10, 10}, {0, 10, 10}};
  plate.triangles = {{0, 1, 2}, {0, 2, 3}};
  auto rc_plate = RayCaster::Create(plate);
  ASSERT_OK(rc_plate);
  EXPECT_FALSE((*rc_plate)->IsInside({5, 5, 5}));
}

}  // namespace
}  // namespace vantage::visibility
