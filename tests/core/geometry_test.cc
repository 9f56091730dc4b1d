#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "core/geometry/polygon.h"
#include "core/geometry/triangulate.h"
#include "tests/support/status_matchers.h"

namespace vantage::geometry {
namespace {

// Independent oracle: triangle areas by the cross product.
double TriangleAreaSum(const Polygon3& poly,
                       const std::vector<Eigen::Vector3i>& tris) {
  std::vector<Eigen::Vector3d> all;
  for (const auto& r : poly) all.insert(all.end(), r.begin(), r.end());
  double sum = 0;
  for (const auto& t : tris)
    sum += 0.5 * (all[t[1]] - all[t[0]]).cross(all[t[2]] - all[t[0]]).norm();
  return sum;
}

Eigen::Vector3d TriangleNormal(const Polygon3& poly, const Eigen::Vector3i& t) {
  std::vector<Eigen::Vector3d> all;
  for (const auto& r : poly) all.insert(all.end(), r.begin(), r.end());
  return (all[t[1]] - all[t[0]]).cross(all[t[2]] - all[t[0]]);
}

TEST(NewellNormal, GivesOrientationAndTwiceTheArea) {
  const std::vector<Eigen::Vector3d> sq = {
      {0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  EXPECT_TRUE(NewellNormal(sq).isApprox(Eigen::Vector3d(0, 0, 8)));
  EXPECT_DOUBLE_EQ(PolygonArea({sq}), 4.0);
}

TEST(TriangulatePolygon, ConvexSquare) {
  Polygon3 p = {{{0, 0, 5}, {1, 0, 5}, {1, 1, 5}, {0, 1, 5}}};
  auto t = TriangulatePolygon(p);
  ASSERT_OK(t);
  EXPECT_EQ(t->size(), 2u);
  EXPECT_NEAR(TriangleAreaSum(p, *t), 1.0, 1e-12);
  for (const auto& tri : *t) EXPECT_GT(TriangleNormal(p, tri).z(), 0);
}

TEST(TriangulatePolygon, ConcaveLShapeKeepsOrientation) {
  // Clockwise seen from above (normal down), as ground faces are.
  Polygon3 p = {
      {{0, 0, 0}, {0, 2, 0}, {1, 2, 0}, {1, 1, 0}, {2, 1, 0}, {2, 0, 0}}};
  auto t = TriangulatePolygon(p);
  ASSERT_OK(t);
  EXPECT_EQ(t->size(), 4u);
  EXPECT_NEAR(TriangleAreaSum(p, *t), 3.0, 1e-12);
  for (const auto& tri : *t) EXPECT_LT(TriangleNormal(p, tri).z(), 0);
}

TEST(TriangulatePolygon, SquareWithTwoHolesOnATiltedPlane) {
  // A 10 x 10 square with two 2 x 2 holes, rotated onto a 30 deg roof.
  const double c = std::cos(0.5236), s = std::sin(0.5236);
  auto tilt = [&](double x, double y) {
    return Eigen::Vector3d(x, y * c, y * s + 10);
  };
  Polygon3 p = {{tilt(0, 0), tilt(10, 0), tilt(10, 10), tilt(0, 10)},
                {tilt(2, 2), tilt(2, 4), tilt(4, 4), tilt(4, 2)},
                {tilt(6, 6), tilt(6, 8), tilt(8, 8), tilt(8, 6)}};
  auto t = TriangulatePolygon(p);
  ASSERT_OK(t);
  EXPECT_NEAR(PolygonArea(p), 92.0, 1e-9);
  EXPECT_NEAR(TriangleAreaSum(p, *t), 92.0, 1e-9);
  // n + 2h - 2 triangles for n outer vertices and h holes of 4.
  EXPECT_EQ(t->size(), 4u + 8u + 2u * 2u - 2u);
  for (const auto& tri : *t)
    EXPECT_GT(TriangleNormal(p, tri).dot(NewellNormal(p[0])), 0);
}

TEST(TriangulatePolygon, GridOfAlignedHoles) {
  // 4 x 4 holes whose edges line up, so bridges meet earlier bridges.
  Polygon3 p = {{{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}}};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const double x = 2 + 4.5 * i, y = 2 + 4.5 * j;
      p.push_back({{x, y, 0}, {x + 2, y, 0}, {x + 2, y + 2, 0}, {x, y + 2, 0}});
    }
  }
  auto t = TriangulatePolygon(p);
  ASSERT_OK(t);
  EXPECT_NEAR(PolygonArea(p), 400.0 - 64.0, 1e-9);
  EXPECT_NEAR(TriangleAreaSum(p, *t), 336.0, 1e-6);
  EXPECT_EQ(t->size(), 4u + 16u * 4u + 2u * 16u - 2u);
}

TEST(TriangulatePolygon, ToleratesDuplicateAndCollinearVertices) {
  Polygon3 p = {{{0, 0, 0},
                 {1, 0, 0},
                 {1, 0, 0},
                 {2, 0, 0},
                 {2, 2, 0},
                 {0, 2, 0},
                 {0, 1, 0}}};
  auto t = TriangulatePolygon(p);
  ASSERT_OK(t);
  EXPECT_NEAR(TriangleAreaSum(p, *t), 4.0, 1e-12);
}

TEST(TriangulatePolygon, DegenerateGivesNothingAndBadInputErrors) {
  auto flat = TriangulatePolygon({{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}});
  ASSERT_OK(flat);
  EXPECT_TRUE(flat->empty());
  EXPECT_THAT(TriangulatePolygon({{{0, 0, 0}, {1, 0, 0}}}),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("2 vertices")));
  EXPECT_THAT(
      TriangulatePolygon({{{0, 0, 0}, {1, 0, 0}, {0, std::nan(""), 0}}}),
      ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                   ::testing::HasSubstr("non-finite")));
}

TEST(TriangulatePolygon, RandomStarPolygonsAreCoveredExactly) {
  std::srand(3);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 5 + trial % 30;
    std::vector<Eigen::Vector3d> ring;
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      const double r = 1 + 4.0 * std::rand() / RAND_MAX;
      ring.emplace_back(r * std::cos(a), r * std::sin(a),
                        0.3 * r * std::cos(a));
    }
    Polygon3 p = {ring};
    auto t = TriangulatePolygon(p);
    ASSERT_OK(t);
    EXPECT_EQ(t->size(), static_cast<size_t>(n - 2)) << trial;
    EXPECT_NEAR(TriangleAreaSum(p, *t), PolygonArea(p), 1e-9 * PolygonArea(p))
        << trial;
  }
}

Ring2 Rect(double x0, double y0, double x1, double y1, bool ccw) {
  Ring2 r = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  if (!ccw) std::reverse(r.begin(), r.end());
  return r;
}

TEST(GroupRings, HolesGoToTheSmallestOuterRingAroundThem) {
  // A big square with a hole, a small square on an island inside that
  // hole with its own hole, a hole outside everything, a two-vertex ring.
  const std::vector<Ring2> rings = {
      Rect(0, 0, 100, 100, true),   Rect(10, 10, 90, 90, false),
      Rect(40, 40, 60, 60, true),   Rect(45, 45, 55, 55, false),
      Rect(200, 0, 210, 10, false), {{0, 0}, {1, 1}}};
  const auto groups = GroupRings(rings);
  ASSERT_EQ(groups.size(), 2u);
  ASSERT_EQ(groups[0].size(), 2u);
  EXPECT_EQ(groups[0][0], &rings[0]);
  EXPECT_EQ(groups[0][1], &rings[1]);
  ASSERT_EQ(groups[1].size(), 2u);
  EXPECT_EQ(groups[1][0], &rings[2]);
  EXPECT_EQ(groups[1][1], &rings[3]);
}

TEST(GroupRings, EitherWindingConventionByTheNetArea) {
  // Outer clockwise, hole counter-clockwise (the net area is negative).
  const std::vector<Ring2> rings = {Rect(0, 0, 10, 10, false),
                                    Rect(2, 2, 4, 4, true)};
  const auto groups = GroupRings(rings);
  ASSERT_EQ(groups.size(), 1u);
  ASSERT_EQ(groups[0].size(), 2u);
  EXPECT_EQ(groups[0][0], &rings[0]);
  EXPECT_TRUE(GroupRings({}).empty());
}

}  // namespace
}  // namespace vantage::geometry
