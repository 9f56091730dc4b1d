#include "core/routing/obstacle_avoidance.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::vantage::testing::AddBox;
using ::vantage::testing::Box;
using ::vantage::testing::SegmentHitsBox;

double Length(const std::vector<Eigen::Vector3d>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

TEST(FindDetour, GoesAroundATallBuildingNearlyOptimally) {
  // A 60 m tower, already inflated by 5 m: x in [-5, 25], y in [-5, 25].
  const Box tower{{-5, -5, 0}, {25, 25, 65}};
  geometry::TriangleMesh mesh;
  AddBox(&mesh, tower);
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_OK(rc);
  const Eigen::Vector3d a(-50, 10, 30), b(70, 10, 30);
  auto d = FindDetour(**rc, a, b, DetourParams(), NeverCancelled());
  ASSERT_OK(d);
  EXPECT_EQ(d->outcome, DetourOutcome::kDetoured);
  for (size_t i = 1; i < d->points.size(); ++i) {
    EXPECT_FALSE(SegmentHitsBox(d->points[i - 1], d->points[i], tower))
        << "leg " << i;
  }
  // The shortest clear path bends around two vertical edges of the box.
  const double optimum = 2 * std::hypot(45.0, 15.0) + 30.0;
  EXPECT_LE(d->length_m, 1.10 * optimum);
  EXPECT_NEAR(d->length_m, Length(d->points), 1e-9);
  EXPECT_EQ(d->points.front(), a);
  EXPECT_EQ(d->points.back(), b);
}

TEST(FindDetour, LeavesClearLegsAloneAndHandlesTwoObstacles) {
  const Box b1{{0, -20, 0}, {10, 20, 50}}, b2{{30, -5, 0}, {40, 35, 50}};
  geometry::TriangleMesh mesh;
  AddBox(&mesh, b1);
  AddBox(&mesh, b2);
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_OK(rc);
  auto clear = FindDetour(**rc, {-10, 0, 60}, {50, 0, 60}, DetourParams(),
                          NeverCancelled());
  ASSERT_OK(clear);
  EXPECT_EQ(clear->outcome, DetourOutcome::kClear);
  EXPECT_EQ(clear->points.size(), 2u);
  AvoidanceReport rep;
  auto path = AvoidObstacles(**rc, {{-20, 0, 30}, {60, 10, 30}, {60, 40, 30}},
                             DetourParams(), NeverCancelled(), &rep);
  ASSERT_OK(path);
  EXPECT_EQ(rep.legs, 2);
  EXPECT_EQ(rep.colliding_legs, 1);
  EXPECT_EQ(rep.infeasible_legs, 0);
  EXPECT_GT(rep.added_length_m, 0);
  for (size_t i = 1; i < path->size(); ++i) {
    EXPECT_FALSE(SegmentHitsBox((*path)[i - 1], (*path)[i], b1));
    EXPECT_FALSE(SegmentHitsBox((*path)[i - 1], (*path)[i], b2));
  }
}

TEST(OffsetVertices, MovesABoxOutwards) {
  geometry::TriangleMesh mesh;
  AddBox(&mesh, {{0, 0, 0}, {10, 10, 10}});
  std::vector<Eigen::Vector3d> normals;
  const auto moved = OffsetVertices(mesh, 2.0, &normals);
  for (size_t i = 0; i < moved.size(); ++i) {
    EXPECT_NEAR((moved[i] - mesh.vertices[i]).norm(), 2.0, 1e-9);
    EXPECT_GT((moved[i] - Eigen::Vector3d(5, 5, 5)).norm(),
              (mesh.vertices[i] - Eigen::Vector3d(5, 5, 5)).norm());
  }
}

}  // namespace
}  // namespace vantage::routing
