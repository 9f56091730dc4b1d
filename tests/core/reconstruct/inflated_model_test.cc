#include "core/reconstruct/inflated_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <random>

#include "core/common/progress.h"
#include "core/mission/fleet_missions.h"
#include "core/reconstruct/target_mesh.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace vantage::reconstruct {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;

// --- An oracle that shares no code with InflatedModel ---------------------

// Closest point of triangle abc to p (by the Voronoi regions of its
// vertices, edges and face).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p,
                                  const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double den = 1.0 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

double DistanceToMesh(const geometry::TriangleMesh& m,
                      const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d q =
        ClosestOnTriangle(p, m.vertices[static_cast<size_t>(t[0])],
                          m.vertices[static_cast<size_t>(t[1])],
                          m.vertices[static_cast<size_t>(t[2])]);
    best = std::min(best, (q - p).norm());
  }
  return best;
}

// The smallest distance from segment ab to the mesh, sampled every 5 cm
// (so within 2.5 cm of the exact value).
double SegmentDistanceToMesh(const geometry::TriangleMesh& m,
                             const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.05)));
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i)
    best = std::min(best, DistanceToMesh(m, a + (b - a) * (double(i) / n)));
  return best;
}

geometry::TriangleMesh Cube(double lo, double hi) {
  geometry::TriangleMesh m;
  vantage::testing::AddPrism(&m, {{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}}, {},
                             lo, hi);
  return m;
}

std::unique_ptr<InflatedModel> Build(const geometry::TriangleMesh& m,
                                     double clearance, double cell) {
  InflatedModelParams p;
  p.clearance_m = clearance;
  p.cell_m = cell;
  auto b = InflatedModel::Build(m, p, NeverCancelled());
  EXPECT_OK(b);
  return b.ok() ? *std::move(b) : nullptr;
}

// --- Tests -----------------------------------------------------------------

TEST(InflatedModel, ABoxIsInflatedByTheClearanceToWithinACell) {
  const auto box = Cube(0, 20);
  const auto im = Build(box, 5, 0.5);
  ASSERT_NE(im, nullptr);
  for (const Eigen::Vector3d& dir :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0),
        Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)}) {
    const Eigen::Vector3d face = Eigen::Vector3d::Constant(10) + 10 * dir;
    EXPECT_TRUE(im->Inside(face + (5 - 0.5) * dir)) << dir.transpose();
    EXPECT_FALSE(im->Inside(face + (5 + 0.5) * dir))
        << dir.transpose() << " " << (face + (5 + 0.5) * dir).transpose();
  }
  EXPECT_TRUE(im->Inside(Eigen::Vector3d(10, 10, 10)));  // the core too
  EXPECT_FALSE(im->Inside(Eigen::Vector3d(1e9, 0, 0)));
  EXPECT_FALSE(im->Inside(
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())));
  // Greedy merging: a convex blob's boundary is a few hundred rectangles,
  // not the ~ 6 * 60^2 * 2 voxel faces.
  EXPECT_GT(im->triangle_count(), 12);
  EXPECT_LT(im->triangle_count(), 6000);
  EXPECT_EQ(static_cast<int64_t>(im->caster().triangle_count()),
            im->triangle_count());
  // Roughly the rounded box of volume 20^3 + 6 * 20^2 * 5 + 12 * 20 * pi
  // 5^2 / 4 + 4/3 pi 5^3 in voxels of 0.125 m^3 (over-inflated by < 1 cell).
  const double exact =
      8000 + 12000 + 12 * 20 * M_PI * 25 / 4 + 4.0 / 3 * M_PI * 125;
  EXPECT_GT(im->voxel_count() * 0.125, exact);
  EXPECT_LT(im->voxel_count() * 0.125, exact * 1.25);
}

// Sound (nothing closer than the clearance is free, nor inside) and tight
// (nothing outside farther than the clearance plus two cell diagonals is
// solid), checked against the exact point-mesh distance at random points.
TEST(InflatedModel, SolidExactlyWhereTheOracleSaysCloseToTheSurface) {
  const auto l = vantage::testing::LShapedBuilding(6.0);
  const double c = 3, cell = 0.4;
  const auto im = Build(l, c, cell);
  ASSERT_NE(im, nullptr);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-6, 46), y(-6, 36), z(-6, 21);
  // The L's plan (tests/support/test_buildings.h), 15 m high.
  const auto in_l = [](const Eigen::Vector3d& p) {
    return p.z() > 0 && p.z() < 15 && p.x() > 0 && p.y() > 0 &&
           ((p.x() < 40 && p.y() < 12) || (p.x() < 12 && p.y() < 30));
  };
  int near = 0, far = 0, inside = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    const double d = DistanceToMesh(l, p);
    if (in_l(p)) {
      // The enclosed interior is solid too, however deep.
      ++inside;
      EXPECT_TRUE(im->Inside(p)) << p.transpose() << " inside";
    } else if (d < c) {
      ++near;
      EXPECT_TRUE(im->Inside(p)) << p.transpose() << " at " << d;
    } else if (d > c + 2 * std::sqrt(3.0) * cell) {
      ++far;
      EXPECT_FALSE(im->Inside(p)) << p.transpose() << " at " << d;
    }
  }
  EXPECT_GT(near, 100);
  EXPECT_GT(far, 100);
  EXPECT_GT(inside, 100);
}

TEST(InflatedModel, BlocksSegmentsWithinTheClearanceOnly) {
  const auto im = Build(Cube(0, 20), 5, 0.5);
  ASSERT_NE(im, nullptr);
  // Segments along the box at 2 m and 7 m from its face x = 20.
  EXPECT_FALSE(im->caster().Clear({22, -30, 10}, {22, 50, 10}));
  EXPECT_TRUE(im->caster().Clear({27, -30, 10}, {27, 50, 10}));
  // Over the roof, likewise.
  EXPECT_FALSE(im->caster().Clear({-30, 10, 22}, {50, 10, 22}));
  EXPECT_TRUE(im->caster().Clear({-30, 10, 27}, {50, 10, 27}));
}

// The 3D model leaves the space under a cantilever free, which a 2.5D
// max-height raster (repair's obstacle scene) fills down to the ground.
TEST(InflatedModel, LeavesFreeSpaceUnderAnOverhang) {
  const auto o = vantage::testing::OverhangBuilding(0);
  const auto im = Build(o, 3, 0.5);
  ASSERT_NE(im, nullptr);
  // 7 m below the underside (z = 6) and 6 m outside the lower storey's
  // wall x = 5; 1 m outside the upper block's footprint.
  const Eigen::Vector3d p(-1, 15, -1);
  ASSERT_GT(DistanceToMesh(o, p), 3 + 2 * std::sqrt(3.0) * 0.5);
  EXPECT_FALSE(im->Inside(p));
  // Right under the cantilever: 4 m below it, 3.5 m from the lower wall.
  const auto fine = Build(o, 2.5, 0.25);
  ASSERT_NE(fine, nullptr);
  const Eigen::Vector3d under(1.5, 15, 2);
  ASSERT_GE(DistanceToMesh(o, under), 3.5);
  EXPECT_FALSE(fine->Inside(under));
  EXPECT_TRUE(fine->Inside(Eigen::Vector3d(1.5, 15, 4.5)));  // 1.5 below
  // A drone can fly in under the overhang from outside.
  EXPECT_TRUE(fine->caster().Clear({-20, 15, 2}, under));
}

TEST(InflatedModel, RefusesBadInputAndNamesACellThatFits) {
  InflatedModelParams p;
  EXPECT_THAT(
      InflatedModel::Build({}, p, NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no triangles")));
  p.cell_m = 0;
  EXPECT_THAT(
      InflatedModel::Build(Cube(0, 1), p, NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("cell_m")));
  p = {};
  p.max_voxels = 1'000'000;
  const auto tower = vantage::testing::TowerAndHall(0);
  const auto big = InflatedModel::Build(tower, p, NeverCancelled());
  ASSERT_THAT(big, StatusIs(absl::StatusCode::kResourceExhausted,
                            HasSubstr("would fit")));
  // The named cell does fit.
  const std::string msg(big.status().message());
  const size_t at = msg.find("a cell of ");
  ASSERT_NE(at, std::string::npos);
  p.cell_m = std::stod(msg.substr(at + 10));
  EXPECT_GT(p.cell_m, 0.5);
  EXPECT_OK(InflatedModel::Build(tower, p, NeverCancelled()));
  geometry::TriangleMesh bad = Cube(0, 1);
  bad.triangles[0][1] = 99;
  EXPECT_THAT(InflatedModel::Build(bad, {}, NeverCancelled()),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("past the vertices")));
  // Clearance 0: the surface's voxels alone, still an obstacle.
  const auto bare = Build(Cube(0, 4), 0, 0.5);
  ASSERT_NE(bare, nullptr);
  EXPECT_TRUE(bare->Inside({4.1, 2, 2}));
  EXPECT_TRUE(bare->Inside({2, 2, 2}));  // enclosed
  EXPECT_FALSE(bare->Inside({5.1, 2, 2}));
  EXPECT_FALSE(bare->caster().Clear({2, -3, 2}, {2, 7, 2}));
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(InflatedModel::Build(tower, {}, cancel),
              StatusIs(absl::StatusCode::kCancelled, HasSubstr("cancelled")));
}

// Stops 8 m from the walls of a tower beside a hall, three drones, legs
// detoured around the inflated model: every flown leg keeps at least the
// clearance minus a cell from the real model.
TEST(InflatedModel, FleetMissionsAroundTowerAndHallClearTheModel) {
  const auto model = vantage::testing::TowerAndHall(0);
  const double clearance = 5, cell = 0.5;
  const auto im = Build(model, clearance, cell);
  ASSERT_NE(im, nullptr);
  std::vector<mission::FleetStop> stops;
  const auto ring = [&](double x0, double y0, double x1, double y1, double z) {
    for (double t = 0; t < 1; t += 0.125) {
      const double w = x1 - x0, h = y1 - y0, per = 2 * (w + h);
      double s = t * per;
      Eigen::Vector3d p;
      if (s < w) {
        p = {x0 + s, y0, z};
      } else if ((s -= w) < h) {
        p = {x1, y0 + s, z};
      } else if ((s -= h) < w) {
        p = {x1 - s, y1, z};
      } else {
        p = {x0, y1 - (s - w), z};
      }
      // 8 m from the nearest wall or roof, whichever building it is.
      if (std::abs(DistanceToMesh(model, p) - 8) > 1e-9) continue;
      mission::FleetStop st;
      st.position = p;
      st.source_index = static_cast<int>(stops.size());
      stops.push_back(st);
    }
  };
  for (const double z : {10.0, 30.0, 50.0}) ring(-8, -8, 20, 20, z);
  ring(14, -14, 80, 27, 4);
  ring(22, -6, 72, 19, 16);  // over the hall's roof
  ASSERT_GE(stops.size(), 20u);
  mission::FleetMissionRequest r;
  r.stops = stops;
  r.crs = "LOCAL";
  r.routing.uav_count = 3;
  r.routing.takeoff = {Eigen::Vector3d(-40, -40, 0),
                       Eigen::Vector3d(110, -40, 0),
                       Eigen::Vector3d(40, 60, 0)};
  r.routing.max_iterations = 300;
  r.routing.time_budget_s = 30;
  r.obstacles = &im->caster();
  r.safety_distance_m = clearance;
  NullProgressSink progress;
  const auto fm = mission::PlanFleetMissions(r, NeverCancelled(), progress);
  ASSERT_OK(fm);
  ASSERT_EQ(fm->missions.size(), 3u);
  EXPECT_GT(fm->colliding_legs, 0);  // some legs had to go around
  size_t survey = 0;
  for (const auto& m : fm->missions) {
    for (size_t i = 0; i < m.waypoints.size(); ++i) {
      survey += m.waypoints[i].role == mission::WaypointRole::kSurvey;
      if (i == 0) continue;
      const double d = SegmentDistanceToMesh(model, m.waypoints[i - 1].position,
                                             m.waypoints[i].position);
      EXPECT_GE(d, clearance - cell - 0.025)
          << "uav " << m.uav_index << " leg " << i << " "
          << m.waypoints[i - 1].position.transpose() << " -> "
          << m.waypoints[i].position.transpose();
    }
  }
  EXPECT_EQ(survey, stops.size());
}

geometry::TriangleMesh Translated(geometry::TriangleMesh m,
                                  const Eigen::Vector3d& by) {
  for (auto& v : m.vertices) v += by;
  return m;
}

geometry::TriangleMesh Joined(const geometry::TriangleMesh& a,
                              const geometry::TriangleMesh& b) {
  geometry::TriangleMesh m = a;
  const int n = static_cast<int>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const auto& t : b.triangles)
    m.triangles.push_back(t + Eigen::Vector3i::Constant(n));
  return m;
}

// The voxels of one grid over a box of side `side` (InflatedModel's
// padding: clearance + 2 cells each side, one more cell per axis).
double OneGrid(double side, double clearance, double cell) {
  const double n = std::ceil((side + 2 * (clearance + 2 * cell)) / cell) + 1;
  return n * n * n;
}

TEST(InflatedModel, BuildingsFarApartGetAGridEach) {
  const auto one = Cube(0, 20);
  const auto two = Joined(one, Translated(one, {500, 0, 0}));
  const auto single = Build(one, 5, 0.5);
  ASSERT_NE(single, nullptr);
  // Two 20 m grids fit; one grid spanning both (1065 x 65 x 65) would not.
  InflatedModelParams p;
  p.max_voxels = 3 * static_cast<int64_t>(OneGrid(20, 5, 0.5));
  ASSERT_GT(1065.0 * 65 * 65, static_cast<double>(p.max_voxels));
  auto built = InflatedModel::Build(two, p, NeverCancelled());
  ASSERT_OK(built);
  const auto& im = *built;
  EXPECT_EQ(single->cluster_count(), 1);
  EXPECT_EQ(im->cluster_count(), 2);
  // The same box in a translated grid: the same voxels up to rounding.
  EXPECT_NEAR(static_cast<double>(im->voxel_count()),
              2.0 * static_cast<double>(single->voxel_count()),
              0.01 * static_cast<double>(single->voxel_count()));
  EXPECT_NEAR(static_cast<double>(im->triangle_count()),
              2.0 * static_cast<double>(single->triangle_count()),
              0.1 * static_cast<double>(single->triangle_count()));
  EXPECT_EQ(static_cast<int64_t>(im->caster().triangle_count()),
            im->triangle_count());
  for (const double x0 : {0.0, 500.0}) {
    EXPECT_TRUE(im->Inside({x0 + 24, 10, 10})) << x0;  // 4 m off a wall
    EXPECT_TRUE(im->Inside({x0 - 4, 10, 10})) << x0;
    EXPECT_TRUE(im->Inside({x0 + 10, 10, 10})) << x0;   // the core
    EXPECT_TRUE(im->Inside({x0 + 10, 10, 24})) << x0;   // over the roof
    EXPECT_FALSE(im->Inside({x0 + 26, 10, 10})) << x0;  // 6 m off
    EXPECT_FALSE(im->Inside({x0 + 10, 10, 26})) << x0;
  }
  EXPECT_FALSE(im->Inside({250, 10, 10}));
  // Free air between them; blocked at either end, so both clusters'
  // faces are in the one scene.
  EXPECT_TRUE(im->caster().Clear({30, 10, 10}, {470, 10, 10}));
  EXPECT_FALSE(im->caster().Clear({30, 10, 10}, {497, 10, 10}));
  EXPECT_FALSE(im->caster().Clear({10, 10, 30}, {10, 10, 22}));
  EXPECT_FALSE(im->caster().Clear({-30, 10, 10}, {550, 10, 10}));
  EXPECT_TRUE(im->caster().Clear({-30, 10, 30}, {550, 10, 30}));
}

TEST(InflatedModel, BuildingsCloserThanTheReachShareAGrid) {
  const auto one = Cube(0, 20);
  // 3 m apart, clearance 5: the dilations overlap, the gap is solid.
  const auto near = Build(Joined(one, Translated(one, {23, 0, 0})), 5, 0.5);
  ASSERT_NE(near, nullptr);
  EXPECT_EQ(near->cluster_count(), 1);
  EXPECT_TRUE(near->Inside({21.5, 10, 10}));
  EXPECT_FALSE(near->caster().Clear({21.5, -30, 10}, {21.5, 50, 10}));
  // A chain of three, each 3 m from the next: one cluster, transitively,
  // even though the outer two are 26 m apart.
  const auto chain = Build(Joined(Joined(one, Translated(one, {23, 0, 0})),
                                  Translated(one, {46, 0, 0})),
                           5, 0.5);
  ASSERT_NE(chain, nullptr);
  EXPECT_EQ(chain->cluster_count(), 1);
  // 30 m apart: boxes grown by 5 + 2 * 0.5 are 18 m apart, two clusters,
  // and the middle of the gap (15 m from both) is free.
  const auto apart = Build(Joined(one, Translated(one, {50, 0, 0})), 5, 0.5);
  ASSERT_NE(apart, nullptr);
  EXPECT_EQ(apart->cluster_count(), 2);
  EXPECT_FALSE(apart->Inside({35, 10, 10}));
  EXPECT_TRUE(apart->Inside({46, 10, 10}));
  EXPECT_TRUE(apart->caster().Clear({35, -30, 10}, {35, 50, 10}));
  // Offset in y and z as well: the boxes must overlap on every axis.
  const auto diag = Build(Joined(one, Translated(one, {23, 100, 0})), 5, 0.5);
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->cluster_count(), 2);
}

TEST(InflatedModel, MaxVoxelsBoundsTheSumOverClusters) {
  const auto one = Cube(0, 20);
  const auto two = Joined(one, Translated(one, {500, 0, 0}));
  InflatedModelParams p;
  p.max_voxels = static_cast<int64_t>(1.5 * OneGrid(20, 5, 0.5));
  ASSERT_OK(InflatedModel::Build(one, p, NeverCancelled()));
  const auto big = InflatedModel::Build(two, p, NeverCancelled());
  ASSERT_THAT(big, StatusIs(absl::StatusCode::kResourceExhausted,
                            HasSubstr("2 cluster(s)")));
  const std::string msg(big.status().message());
  const size_t at = msg.find("a cell of ");
  ASSERT_NE(at, std::string::npos) << msg;
  p.cell_m = std::stod(msg.substr(at + 10));
  EXPECT_GT(p.cell_m, 0.5);
  EXPECT_OK(InflatedModel::Build(two, p, NeverCancelled()));
  // No grid is this small (every axis has at least 5 cells).
  p = {};
  p.max_voxels = 10;
  EXPECT_THAT(InflatedModel::Build(one, p, NeverCancelled()),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       HasSubstr("no cell size fits")));
}

// The Zurich LoD2 subset spans kilometres with its buildings far apart:
// one grid would need 1.7e11 voxels at 0.5 m.
TEST(InflatedModel, ZurichBuildsAtHalfAMetre) {
  auto t = LoadTargetMesh(
      vantage::testing::SharedData("lod2/zurich_subset_lod2.city.json"),
      "cityjson", {}, NeverCancelled());
  ASSERT_OK(t);
  const geometry::TriangleMesh& m = t->mesh;
  const double clearance = 5, cell = 0.5;
  const auto t0 = std::chrono::steady_clock::now();
  const auto im = Build(m, clearance, cell);
  const double sec =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  ASSERT_NE(im, nullptr);
  std::printf(
      "zurich: %zu triangles, cell %.1f: %.3f s, %lld voxels, %lld "
      "boundary triangles, %d clusters\n",
      m.triangles.size(), cell, sec, static_cast<long long>(im->voxel_count()),
      static_cast<long long>(im->triangle_count()), im->cluster_count());
  EXPECT_GT(im->cluster_count(), 1);
  EXPECT_LT(im->voxel_count(), 400'000'000);
  // Walls (large, near-vertical triangles): 1 m out is Inside; 20 m out,
  // where nothing of the model is within reach, is not.
  int walls = 0;
  for (size_t i = 0; i < m.triangles.size() && walls < 40; ++i) {
    const Eigen::Vector3d n = m.Normal(i);
    if (std::abs(n.z()) > 0.1 || m.Area(i) < 4) continue;
    const auto& f = m.triangles[i];
    const Eigen::Vector3d c = (m.vertices[static_cast<size_t>(f[0])] +
                               m.vertices[static_cast<size_t>(f[1])] +
                               m.vertices[static_cast<size_t>(f[2])]) /
                              3;
    const Eigen::Vector3d far = c + 20 * n;
    if (DistanceToMesh(m, far) < clearance + 2 * std::sqrt(3.0) * cell)
      continue;
    ++walls;
    EXPECT_TRUE(im->Inside(c + 1 * n)) << (c + n).transpose();
    EXPECT_TRUE(im->Inside(c - 1 * n)) << (c - n).transpose();
    EXPECT_FALSE(im->Inside(far)) << far.transpose();
    EXPECT_FALSE(im->caster().Clear(far, c));
  }
  EXPECT_GE(walls, 20);
  // Sound everywhere: random points near random triangles, every one
  // closer than the clearance is Inside, whichever cluster it falls in.
  std::mt19937 rng(9);
  std::uniform_int_distribution<size_t> tri(0, m.triangles.size() - 1);
  std::uniform_real_distribution<double> off(-9, 9);
  int near = 0;
  for (int i = 0; i < 1500; ++i) {
    const Eigen::Vector3d p =
        m.vertices[static_cast<size_t>(m.triangles[tri(rng)][0])] +
        Eigen::Vector3d(off(rng), off(rng), off(rng));
    if (DistanceToMesh(m, p) >= clearance) continue;
    ++near;
    EXPECT_TRUE(im->Inside(p)) << p.transpose();
  }
  EXPECT_GT(near, 300);
}

// Build time, voxels and boundary triangles at cells of 0.5 and 1.0 m
// (clearance 5 m) for the report; not part of the suite:
//   reconstruct_test --gtest_also_run_disabled_tests
//                    --gtest_filter='*InflatedModelBench*'
TEST(InflatedModelBench, DISABLED_BuildTimes) {
  struct Scene {
    std::string name;
    geometry::TriangleMesh mesh;
  };
  std::vector<Scene> scenes;
  scenes.push_back({"L-shape", vantage::testing::LShapedBuilding(0)});
  scenes.push_back({"L-shape fine", vantage::testing::LShapedBuilding(0.14)});
  for (const char* f : {"lod2/zurich_subset_lod2.city.json",
                        "lod2/rotterdam_subset_lod2.city.json",
                        "lod2/denhaag_subset_lod2.city.json",
                        "lod2/3dbag_delft_small.city.jsonl"}) {
    const std::string name(f);
    auto t =
        LoadTargetMesh(vantage::testing::SharedData(f),
                       name.ends_with(".jsonl") ? "cityjsonseq" : "cityjson",
                       {}, NeverCancelled());
    ASSERT_OK(t);
    scenes.push_back({std::string(f), std::move(t->mesh)});
  }
  for (const auto& s : scenes) {
    for (const double cell : {0.5, 1.0}) {
      InflatedModelParams p;
      p.clearance_m = 5;
      p.cell_m = cell;
      const auto t0 = std::chrono::steady_clock::now();
      auto im = InflatedModel::Build(s.mesh, p, NeverCancelled());
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
              .count();
      if (!im.ok()) {
        std::printf("%-40s cell %.1f: %s\n", s.name.c_str(), cell,
                    im.status().ToString().c_str());
        continue;
      }
      std::printf(
          "%-40s %9zu tris  cell %.1f: %7.3f s  %11lld voxels  %8lld "
          "boundary triangles  %5d clusters\n",
          s.name.c_str(), s.mesh.triangles.size(), cell, sec,
          static_cast<long long>((*im)->voxel_count()),
          static_cast<long long>((*im)->triangle_count()),
          (*im)->cluster_count());
    }
  }
}

}  // namespace
}  // namespace vantage::reconstruct
