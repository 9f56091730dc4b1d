#include "core/repair/scene_surface.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <thread>

#include "core/visibility/ray_caster.h"
#include "core/visibility/surface_samples.h"
#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using ::vantage::testing::AddBox;
using ::vantage::testing::Box;
using ::vantage::testing::StatusIs;

// ALS-like sample: a 12 x 10 x 8 m building (roof 10 pts/m^2, walls
// 3 pts/m^2) on 60 x 50 m ground (5 pts/m^2), RD-like coordinates.
geometry::PointCloud BuildingScene(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  geometry::PointCloud c;
  const Eigen::Vector3d o(85000, 447000, 0);
  for (int k = 0; k < 60 * 50 * 5; ++k) {
    const double x = 60 * u(rng), y = 50 * u(rng);
    if (x > 24 && x < 36 && y > 20 && y < 30) continue;
    c.Add(o + Eigen::Vector3d(x, y, 0), geometry::kClassGround);
  }
  for (int k = 0; k < 12 * 10 * 10; ++k)
    c.Add(o + Eigen::Vector3d(24 + 12 * u(rng), 20 + 10 * u(rng), 8),
          geometry::kClassBuilding);
  for (int k = 0; k < 3 * 44 * 8; ++k) {
    const double a = u(rng), z = 8 * u(rng);
    Eigen::Vector3d p;
    switch (k % 4) {
      case 0:
        p = {24 + 12 * a, 20, z};
        break;
      case 1:
        p = {24 + 12 * a, 30, z};
        break;
      case 2:
        p = {24, 20 + 10 * a, z};
        break;
      default:
        p = {36, 20 + 10 * a, z};
        break;
    }
    c.Add(o + p, geometry::kClassBuilding);
  }
  return c;
}

// A box whose triangles all face inward (each wound backwards).
geometry::TriangleMesh InwardBox(const Box& b) {
  geometry::TriangleMesh m;
  AddBox(&m, b);
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

TEST(OrientOutward, TurnsAClosedBoxOutwardWhateverItsWinding) {
  // A closed box has as much area facing down as up: "make it face up"
  // cannot orient it; its volume can.
  const Box b{{85000, 447000, 0}, {85010, 447008, 6}};
  for (const bool inward : {true, false}) {
    geometry::TriangleMesh m = inward ? InwardBox(b) : geometry::TriangleMesh();
    if (!inward) AddBox(&m, b);
    EXPECT_EQ(OrientOutward(m), inward ? 12u : 0u);
    const Eigen::Vector3d centre = 0.5 * (b.lo + b.hi);
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& f = m.triangles[t];
      const Eigen::Vector3d c =
          (m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3;
      EXPECT_GT(m.Normal(t).dot(c - centre), 0) << t;
    }
  }
}

TEST(OrientOutward, OpenTerrainFacesUpAndEachComponentIsOrientedAlone) {
  geometry::TriangleMesh m;
  // A downward-facing ground patch ...
  m.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};
  // ... and a separate closed box facing outward already.
  AddBox(&m, Box{{20, 20, 0}, {22, 22, 2}});
  EXPECT_EQ(OrientOutward(m), 2u);
  EXPECT_GT(m.Normal(0).z(), 0.99);
  EXPECT_GT(m.Normal(1).z(), 0.99);
}

// A box's closed Poisson-like bubble, far from the points, leaves nothing
// behind after trimming: no triangle and no vertex.
TEST(TrimToData, DropsTheVerticesOfTrimmedTriangles) {
  geometry::TriangleMesh m;
  AddBox(&m, Box{{0, 0, 0}, {10, 10, 1}});      // over the data
  AddBox(&m, Box{{50, 50, 30}, {60, 60, 40}});  // the bubble
  std::vector<Eigen::Vector3d> pts;
  for (double x = 0; x <= 10; x += 0.5)
    for (double y = 0; y <= 10; y += 0.5) pts.emplace_back(x, y, 0.5);
  const auto out = TrimToData(m, pts, 2.0, 2.0);
  EXPECT_EQ(out.triangles.size(), 12u);
  EXPECT_EQ(out.vertices.size(), 8u);  // was 16: the bubble's 8 stayed
  for (const auto& v : out.vertices) EXPECT_LT(v.x(), 11);
  std::vector<int> used(out.vertices.size(), 0);
  for (const auto& t : out.triangles)
    for (int k = 0; k < 3; ++k) ++used[static_cast<size_t>(t[k])];
  for (const int u : used) EXPECT_GT(u, 0);
}

TEST(BuildSceneSurface, DsmSceneFacesOutAndItsDilationIsTheSafetyDistance) {
  const geometry::PointCloud cloud = BuildingScene(1);
  SurfaceParams p;  // dsm
  NullProgressSink sink;
  auto s = BuildSceneSurface(cloud, p, 5.0, NeverCancelled(), sink);
  ASSERT_OK(s);
  auto scene = visibility::RayCaster::Create(s->scene);
  auto dilated = visibility::RayCaster::Create(s->dilated);
  ASSERT_OK(scene);
  ASSERT_OK(dilated);
  const Eigen::Vector3d o(85000, 447000, 0);
  // A horizontal ray at the wall is blocked, near x = 24.
  for (const double z : {0.5, 3.0, 7.5}) {
    const auto hit = (*scene)->FirstHit(o + Eigen::Vector3d(10, 25, z),
                                        Eigen::Vector3d(1, 0, 0), 30);
    ASSERT_TRUE(hit.has_value()) << z;
    EXPECT_NEAR(hit->point.x() - o.x(), 24, 0.6);
  }
  // Above the roof the obstacle starts 5 m up, beside the wall 5 m out.
  EXPECT_FALSE((*dilated)->Clear(o + Eigen::Vector3d(30, 25, 12.5),
                                 o + Eigen::Vector3d(30, 25, 40)));
  EXPECT_TRUE((*dilated)->Clear(o + Eigen::Vector3d(30, 25, 13.6),
                                o + Eigen::Vector3d(30, 25, 40)));
  EXPECT_FALSE((*dilated)->Clear(o + Eigen::Vector3d(10, 25, 7),
                                 o + Eigen::Vector3d(19.5, 25, 7)));
  EXPECT_TRUE((*dilated)->Clear(o + Eigen::Vector3d(10, 25, 7),
                                o + Eigen::Vector3d(17.5, 25, 7)));
  // Surface samples on the roof and the ground face up; on the building's
  // walls out (a few wall samples belong to the steps that single empty or
  // wall-point cells make in the raster, which face along the wall).
  std::mt19937_64 rng(1);
  const auto samples = visibility::SampleSurface(s->scene, {}, 1.0, rng);
  ASSERT_GT(samples.size(), 2000u);
  int walls = 0, outward = 0;
  for (const auto& sp : samples) {
    const Eigen::Vector3d q = sp.position - o;
    if (q.x() < 1 || q.x() > 59 || q.y() < 1 || q.y() > 49) continue;
    if (std::abs(sp.normal.z()) > 0.5) {
      EXPECT_GT(sp.normal.z(), 0) << q.transpose();
      continue;
    }
    const Eigen::Vector2d out = q.head<2>() - Eigen::Vector2d(30, 25);
    if (q.z() < 1 || q.z() > 7) continue;
    ++walls;
    outward += sp.normal.head<2>().dot(out) > 0;
  }
  EXPECT_GT(walls, 44 * 6 / 2);  // most of the 44 x 6 m^2 of wall
  EXPECT_GT(outward, walls * 9 / 10);
  // Normals for the roof points come with the surface.
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (std::abs(cloud.points[i].z() - 8) < 1e-9 &&
        std::abs(cloud.points[i].x() - o.x() - 30) < 4 &&
        std::abs(cloud.points[i].y() - o.y() - 25) < 3) {
      EXPECT_GT(s->normals.At(i).z(), 0.99);
    }
  }
}

TEST(BuildSceneSurface, NoiseReturnsAreNoObstacle) {
  geometry::PointCloud cloud = BuildingScene(2);
  const Eigen::Vector3d o(85000, 447000, 0);
  cloud.Add(o + Eigen::Vector3d(10, 10, 60), 18);  // a bird
  cloud.Add(o + Eigen::Vector3d(12, 10, -20), 7);  // multipath
  SurfaceParams p;
  NullProgressSink sink;
  auto s = BuildSceneSurface(cloud, p, 5.0, NeverCancelled(), sink);
  ASSERT_OK(s);
  auto dilated = visibility::RayCaster::Create(s->dilated);
  ASSERT_OK(dilated);
  EXPECT_TRUE((*dilated)->Clear(o + Eigen::Vector3d(10, 10, 6),
                                o + Eigen::Vector3d(10, 10, 100)));
}

// The district fan-in routes over the obstacle surface alone
// (docs/district.md): it must be BuildSceneSurface's dilated mesh exactly,
// noise ignored, in both methods' errors.
TEST(BuildObstacleSurface, IsTheSceneSurfacesDilatedMeshExactly) {
  geometry::PointCloud cloud = BuildingScene(3);
  cloud.Add(Eigen::Vector3d(85010, 447010, 60), 18);  // a bird: not solid
  SurfaceParams p;                                    // dsm
  p.dilated_cell_m = 1.5;
  NullProgressSink sink;
  auto full = BuildSceneSurface(cloud, p, 4.0, NeverCancelled(), sink);
  ASSERT_OK(full);
  auto alone = BuildObstacleSurface(cloud, p, 4.0, NeverCancelled(), sink);
  ASSERT_OK(alone);
  ASSERT_GT(alone->triangles.size(), 1000u);
  EXPECT_EQ(alone->vertices, full->dilated.vertices);
  EXPECT_EQ(alone->triangles, full->dilated.triangles);
  // Another safety distance gives another surface (the test can fail).
  auto wider = BuildObstacleSurface(cloud, p, 6.0, NeverCancelled(), sink);
  ASSERT_OK(wider);
  EXPECT_NE(wider->vertices, full->dilated.vertices);

  EXPECT_THAT(BuildObstacleSurface(cloud, p, 0, NeverCancelled(), sink),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  geometry::PointCloud few;
  for (int i = 0; i < 15; ++i) few.Add(Eigen::Vector3d(i, 0, 0), 2);
  for (int i = 0; i < 30; ++i) few.Add(Eigen::Vector3d(i, 1, 0), 7);
  EXPECT_THAT(
      BuildObstacleSurface(few, p, 4.0, NeverCancelled(), sink),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("16")));
  CancelToken cancelled;
  cancelled.Cancel();
  EXPECT_THAT(BuildObstacleSurface(cloud, p, 4.0, cancelled, sink),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

// Surface hygiene of the paper's method: the scene's triangles face out
// (they are the samples' normals), and the dilation is built from the
// trimmed mesh only, so no fragment of the closing bubble survives.
TEST(BuildSceneSurface, PoissonSceneFacesOutAndLeavesNoFragments) {
  const geometry::PointCloud cloud = BuildingScene(3);
  SurfaceParams p;
  p.method = SurfaceParams::Method::kPoisson;
  p.poisson_depth = 7;
  NullProgressSink sink;
  auto s = BuildSceneSurface(cloud, p, 5.0, NeverCancelled(), sink);
  ASSERT_OK(s);
  const Eigen::Vector3d o(85000, 447000, 0);
  double up = 0, down = 0;
  for (size_t t = 0; t < s->scene.triangles.size(); ++t) {
    const double a = s->scene.Area(t), nz = s->scene.Normal(t).z();
    if (nz > 0.9) up += a;
    if (nz < -0.9) down += a;
  }
  EXPECT_GT(up, 20 * down);  // ground and roof seen from above
  for (const auto* m : {&s->scene, &s->dilated}) {
    for (const auto& v : m->vertices) {
      const Eigen::Vector3d q = v - o;
      // Trim cells (2 m) around the data, grown by the dilation.
      EXPECT_GT(q.x(), -10);
      EXPECT_LT(q.x(), 70);
      EXPECT_GT(q.y(), -10);
      EXPECT_LT(q.y(), 60);
      EXPECT_LT(q.z(), 8 + 5 + 2 + 2 + 2);
    }
  }
  // The dilated roof is about 5 m above the roof.
  auto dilated = visibility::RayCaster::Create(s->dilated);
  ASSERT_OK(dilated);
  const auto hit = (*dilated)->FirstHit(o + Eigen::Vector3d(30, 25, 50),
                                        Eigen::Vector3d(0, 0, -1), 100);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point.z(), 13, 1.0);
}

// Cancel reaches into PCL's Poisson: the reconstruction runs in a child
// process that is killed, so the call returns within a poll interval.
TEST(BuildSceneSurface, PoissonIsCancelledWithinMilliseconds) {
  geometry::PointCloud cloud = BuildingScene(4);
  SurfaceParams p;
  p.method = SurfaceParams::Method::kPoisson;
  p.poisson_depth = 10;  // seconds of work
  NullProgressSink sink;
  CancelToken cancel;
  using Clock = std::chrono::steady_clock;
  Clock::time_point cancelled_at;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    cancelled_at = Clock::now();
    cancel.Cancel();
  });
  const auto t0 = Clock::now();
  auto s = BuildSceneSurface(cloud, p, 5.0, cancel, sink);
  const auto t1 = Clock::now();
  t.join();
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  const double latency =
      std::chrono::duration<double>(t1 - cancelled_at).count();
  // Correctness, not speed (bench/repair_bench --cancel-after measures the
  // latency: ~40 ms): the call must return Cancelled long before the
  // reconstruction would end, also under sanitizers and a loaded machine.
  EXPECT_LT(latency, 3.0) << "returned "
                          << std::chrono::duration<double>(t1 - t0).count()
                          << " s after the start";
}

TEST(BuildSceneSurface, DsmHonoursAPreCancelledTokenAndRefusesTooFewPoints) {
  const geometry::PointCloud cloud = BuildingScene(5);
  CancelToken cancel;
  cancel.Cancel();
  NullProgressSink sink;
  EXPECT_THAT(BuildSceneSurface(cloud, SurfaceParams(), 5.0, cancel, sink),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  geometry::PointCloud few;
  for (int i = 0; i < 40; ++i) few.Add({i * 1.0, 0, 0}, 7);  // all noise
  EXPECT_THAT(
      BuildSceneSurface(few, SurfaceParams(), 5.0, NeverCancelled(), sink),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

}  // namespace
}  // namespace vantage::repair
