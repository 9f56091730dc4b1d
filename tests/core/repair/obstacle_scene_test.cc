#include "core/repair/obstacle_scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/boxes.h"

namespace vantage::repair {
namespace {

geometry::TriangleMesh Tower() {
  geometry::TriangleMesh m;
  testing::AddBox(&m, {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 30)});
  // The ground around it, as two triangles 100 m wide.
  const int b = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(-50, -50, 0);
  m.vertices.emplace_back(60, -50, 0);
  m.vertices.emplace_back(60, 60, 0);
  m.vertices.emplace_back(-50, 60, 0);
  m.triangles.emplace_back(b, b + 1, b + 2);
  m.triangles.emplace_back(b, b + 2, b + 3);
  return m;
}

TEST(SampleMeshSurface, CoversEveryTriangleAtTheSpacing) {
  const auto pts = SampleMeshSurface(Tower(), 0.5);
  ASSERT_TRUE(pts.ok()) << pts.status();
  // Some sample is within the spacing of the roof centre and of a far
  // ground corner.
  const auto near = [&](const Eigen::Vector3d& q) {
    for (const auto& p : *pts)
      if ((p - q).norm() <= 0.5) return true;
    return false;
  };
  EXPECT_TRUE(near(Eigen::Vector3d(5, 5, 30)));
  EXPECT_TRUE(near(Eigen::Vector3d(-49, 59, 0)));
  EXPECT_EQ(SampleMeshSurface(Tower(), 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SampleMeshSurface(Tower(), 0.01, 1000).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(BuildObstacleScene, KeepsTheSafetyDistanceAndFindsTheGround) {
  const auto pts = SampleMeshSurface(Tower(), 0.5);
  ASSERT_TRUE(pts.ok());
  ObstacleSceneParams p;
  p.safety_distance_m = 5;
  p.cell_m = 1;
  CancelToken cancel;
  const auto scene = BuildObstacleScene(*pts, GapFill::kLowest, p, cancel);
  ASSERT_TRUE(scene.ok()) << scene.status();
  const visibility::RayCaster& rc = *scene->inflated;
  // Over the tower at 33 m (3 m above its roof) is blocked; at 37 m free.
  EXPECT_FALSE(
      rc.Clear(Eigen::Vector3d(-20, 5, 33), Eigen::Vector3d(30, 5, 33)));
  EXPECT_TRUE(
      rc.Clear(Eigen::Vector3d(-20, 5, 37), Eigen::Vector3d(30, 5, 37)));
  // Beside it: 3 m off the wall blocked, 7 m off free (at 20 m height).
  EXPECT_FALSE(
      rc.Clear(Eigen::Vector3d(13, -20, 20), Eigen::Vector3d(13, 30, 20)));
  EXPECT_TRUE(
      rc.Clear(Eigen::Vector3d(17.5, -20, 20), Eigen::Vector3d(17.5, 30, 20)));
  // The ground beside the roof, not the roof: nearest first, all on the
  // ground, none inside the tower's plan.
  const auto g = scene->GroundNear(5, 5, 25);
  ASSERT_FALSE(g.empty());
  for (size_t i = 0; i < g.size(); ++i) {
    EXPECT_NEAR(g[i].z(), 0.0, 1e-9);
    EXPECT_FALSE(g[i].x() > 0 && g[i].x() < 10 && g[i].y() > 0 &&
                 g[i].y() < 10);
    if (i > 0) {
      EXPECT_LE((g[i - 1].head<2>() - Eigen::Vector2d(5, 5)).norm(),
                (g[i].head<2>() - Eigen::Vector2d(5, 5)).norm() + 1e-9);
    }
  }
  EXPECT_LT((g[0].head<2>() - Eigen::Vector2d(5, 5)).norm(), 7.0);
  EXPECT_TRUE(scene->GroundNear(1000, 1000).empty());
  EXPECT_EQ(BuildObstacleScene({}, GapFill::kLowest, p, cancel).status().code(),
            absl::StatusCode::kInvalidArgument);
  CancelToken cancelled;
  cancelled.Cancel();
  EXPECT_EQ(
      BuildObstacleScene(*pts, GapFill::kHighest, p, cancelled).status().code(),
      absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace vantage::repair
