#include "core/report/footprints.h"

#include <gtest/gtest.h>

#include <sstream>

namespace vantage::report {
namespace {

using Vec2 = Eigen::Vector2d;

// A closed box mesh (x0..x1, y0..y1, 0..h) with separate vertices per face,
// as OBJ exports often store them.
geometry::TriangleMesh Box(double x0, double y0, double x1, double y1,
                           double h) {
  geometry::TriangleMesh m;
  const auto quad = [&](Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c,
                        Eigen::Vector3d d) {
    const int i = static_cast<int>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c, d});
    m.triangles.emplace_back(i, i + 1, i + 2);
    m.triangles.emplace_back(i, i + 2, i + 3);
  };
  // Roof (up), floor (down), four walls.
  quad({x0, y0, h}, {x1, y0, h}, {x1, y1, h}, {x0, y1, h});
  quad({x0, y0, 0}, {x0, y1, 0}, {x1, y1, 0}, {x1, y0, 0});
  quad({x0, y0, 0}, {x1, y0, 0}, {x1, y0, h}, {x0, y0, h});
  quad({x1, y0, 0}, {x1, y1, 0}, {x1, y1, h}, {x1, y0, h});
  quad({x1, y1, 0}, {x0, y1, 0}, {x0, y1, h}, {x1, y1, h});
  quad({x0, y1, 0}, {x0, y0, 0}, {x0, y0, h}, {x0, y1, h});
  return m;
}

TEST(MeshFootprints, RoofTrianglesFillAndOnlyTheOuterEdgesOutline) {
  const PlanFootprints f = MeshFootprints(Box(0, 0, 10, 6, 8));
  // The two roof triangles; floor and walls do not project.
  EXPECT_EQ(f.fill.size(), 2u);
  // The roof diagonal is shared by both triangles: 4 outline edges.
  ASSERT_EQ(f.outline.size(), 4u);
  double perimeter = 0;
  for (const auto& e : f.outline) {
    ASSERT_EQ(e.size(), 2u);
    perimeter += (e[1] - e[0]).norm();
  }
  EXPECT_NEAR(perimeter, 32, 1e-9);
}

TEST(MeshFootprints, SkipsDegenerateAndOutOfRangeTriangles) {
  geometry::TriangleMesh m = Box(0, 0, 1, 1, 1);
  m.triangles.emplace_back(0, 0, 0);
  m.triangles.emplace_back(0, 1, 999);
  m.triangles.emplace_back(-1, 1, 2);
  EXPECT_EQ(MeshFootprints(m).fill.size(), 2u);
  EXPECT_TRUE(MeshFootprints(geometry::TriangleMesh{}).fill.empty());
}

TEST(CityModelFootprints, GroundSurfacesOfAnLod1Model) {
  // One LoD1 block without semantics: the reader infers the ground face.
  std::istringstream in(R"({
    "type": "CityJSON", "version": "2.0",
    "transform": {"scale": [1, 1, 1], "translate": [0, 0, 0]},
    "vertices": [[0,0,0],[10,0,0],[10,6,0],[0,6,0],
                 [0,0,8],[10,0,8],[10,6,8],[0,6,8]],
    "CityObjects": {"b1": {"type": "Building", "geometry": [{
      "type": "Solid", "lod": "1",
      "boundaries": [[ [[0,3,2,1]], [[4,5,6,7]],
        [[0,1,5,4]], [[1,2,6,5]], [[2,3,7,6]], [[3,0,4,7]] ]]}]}}})");
  auto model = io::ReadCityJson(in);
  ASSERT_TRUE(model.ok()) << model.status();
  const PlanFootprints f = CityModelFootprints(*model);
  ASSERT_EQ(f.fill.size(), 1u);
  EXPECT_NEAR(std::abs(geometry::SignedArea(f.fill[0])), 60, 1e-9);
  EXPECT_EQ(f.outline.size(), 4u);
}

// A ground surface stored as triangles (as the Delft LoD1 model has it):
// the shared diagonal is not part of the outline.
TEST(CityModelFootprints, TriangulatedGroundOutlinesOnlyTheBoundary) {
  std::istringstream in(R"({
    "type": "CityJSON", "version": "2.0",
    "transform": {"scale": [1, 1, 1], "translate": [0, 0, 0]},
    "vertices": [[0,0,0],[10,0,0],[10,6,0],[0,6,0],
                 [0,0,8],[10,0,8],[10,6,8],[0,6,8]],
    "CityObjects": {"b1": {"type": "Building", "geometry": [{
      "type": "Solid", "lod": "1",
      "boundaries": [[ [[0,3,2]], [[0,2,1]], [[4,5,6,7]],
        [[0,1,5,4]], [[1,2,6,5]], [[2,3,7,6]], [[3,0,4,7]] ]]}]}}})");
  auto model = io::ReadCityJson(in);
  ASSERT_TRUE(model.ok()) << model.status();
  const PlanFootprints f = CityModelFootprints(*model);
  EXPECT_EQ(f.fill.size(), 2u);
  ASSERT_EQ(f.outline.size(), 4u);
  double perimeter = 0;
  for (const auto& e : f.outline) perimeter += (e.back() - e.front()).norm();
  EXPECT_NEAR(perimeter, 32, 1e-9);
}

TEST(ExtentRing, CounterClockwiseRectangleOrNothing) {
  const auto r = ExtentRing(Vec2(1, 2), Vec2(4, 6));
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(geometry::SignedArea(r), 12, 1e-12);
  EXPECT_TRUE(ExtentRing(Vec2(1, 1), Vec2(0, 0)).empty());
}

}  // namespace
}  // namespace vantage::report
