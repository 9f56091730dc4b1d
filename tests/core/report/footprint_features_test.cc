#include "core/report/footprint_features.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <sstream>

#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::report {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using Vec2 = Eigen::Vector2d;
using geometry::Ring2;

Ring2 Square(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// Oracle: the polygon area from the shoelace of its rings (holes are
// clockwise, so they subtract).
double Area(const PlanPolygon& p) {
  double a = 0;
  for (const auto& r : p.rings) a += geometry::SignedArea(r);
  return a;
}

// Oracle: a point's membership by even-odd over every ring of every
// polygon, independent of the tracer.
bool Inside(const std::vector<PlanPolygon>& ps, const Vec2& q) {
  bool in = false;
  for (const auto& p : ps) in ^= geometry::Contains(p.rings, q);
  return in;
}

std::vector<PlanPolygon> Traced(const PlanUnion& u) {
  auto r = u.Trace();
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *r : std::vector<PlanPolygon>{};
}

TEST(PlanUnion, AdjacentFacesMergeIntoOneRingWithoutStraightVertices) {
  PlanUnion u;
  u.AddFace({Square(0, 0, 1, 1)});
  // Clockwise on purpose: the winding of a face does not matter.
  Ring2 cw = Square(1, 0, 2, 1);
  std::reverse(cw.begin(), cw.end());
  u.AddFace({cw});
  const auto ps = Traced(u);
  ASSERT_EQ(ps.size(), 1u);
  ASSERT_EQ(ps[0].rings.size(), 1u);
  EXPECT_EQ(ps[0].rings[0].size(), 4u);  // the shared edge's ends are gone
  EXPECT_NEAR(geometry::SignedArea(ps[0].rings[0]), 2, 1e-12);  // CCW
}

TEST(PlanUnion, FaceHolesAndHolesOfTheUnionAreClockwise) {
  // A face with a hole, and a frame of eight faces (a 3 x 3 grid without
  // its middle cell; faces meet at shared vertices) around an empty middle.
  PlanUnion u;
  u.AddFace({Square(0, 0, 10, 10), Square(4, 4, 6, 6)});
  const double xs[] = {20, 22, 28, 30}, ys[] = {0, 2, 8, 10};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i != 1 || j != 1)
        u.AddFace({Square(xs[i], ys[j], xs[i + 1], ys[j + 1])});
    }
  }
  const auto ps = Traced(u);
  ASSERT_EQ(ps.size(), 2u);
  for (const auto& p : ps) {
    ASSERT_EQ(p.rings.size(), 2u);
    EXPECT_GT(geometry::SignedArea(p.rings[0]), 0);
    EXPECT_LT(geometry::SignedArea(p.rings[1]), 0);
  }
  EXPECT_NEAR(Area(ps[0]), 100 - 4, 1e-9);
  EXPECT_NEAR(Area(ps[1]), 100 - 36, 1e-9);
  EXPECT_TRUE(Inside(ps, {1, 1}));
  EXPECT_FALSE(Inside(ps, {5, 5}));
  EXPECT_FALSE(Inside(ps, {25, 5}));
  EXPECT_TRUE(Inside(ps, {21, 5}));
}

TEST(PlanUnion, DisjointFacesLargestFirstAndVerticesWeldedWithinAMillimetre) {
  PlanUnion u;
  u.AddFace({Square(0, 0, 1, 1)});
  u.AddFace({Square(5, 0, 8, 3)});
  // Stored with its own vertices, off by 0.2 mm: still joins the big one.
  u.AddFace({Square(8.0002, 0, 9, 3.0001)});
  const auto ps = Traced(u);
  ASSERT_EQ(ps.size(), 2u);
  EXPECT_NEAR(Area(ps[0]), 12, 1e-3);
  EXPECT_NEAR(Area(ps[1]), 1, 1e-12);
}

TEST(PlanUnion, RandomTriangleFansCoverExactlyTheirUnion) {
  // A random star polygon fanned into triangles from its centre: the
  // union is the star; checked against the star itself at random points.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> radius(2, 10);
  Ring2 star;
  const int n = 37;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    const double r = radius(rng);
    star.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  PlanUnion u;
  for (int k = 0; k < n; ++k) u.AddTriangle({0, 0}, star[k], star[(k + 1) % n]);
  const auto ps = Traced(u);
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_NEAR(Area(ps[0]), geometry::SignedArea(star), 1e-9);
  std::uniform_real_distribution<double> xy(-11, 11);
  for (int i = 0; i < 2000; ++i) {
    const Vec2 q(xy(rng), xy(rng));
    EXPECT_EQ(Inside(ps, q), geometry::Contains({star}, q)) << q.transpose();
  }
}

TEST(PlanUnion, DegenerateFacesAndCancellation) {
  PlanUnion u;
  u.AddFace({{{0, 0}, {1, 1}, {2, 2}}});  // no area
  u.AddFace({{{0, 0}, {1, 0}}});          // two vertices
  u.AddFace({});
  EXPECT_EQ(u.edge_count(), 0u);
  EXPECT_TRUE(Traced(u).empty());
  PlanUnion big;
  for (int i = 0; i < 3000; ++i) big.AddFace({Square(i, 0, i + 0.5, 1)});
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(big.Trace(cancel).status(),
              StatusIs(absl::StatusCode::kCancelled, HasSubstr("cancelled")));
}

TEST(BuildingFeatures, OneFeaturePerBuildingWithItsIdFromGroundOrRoofs) {
  // b1: an LoD1 block without semantics (ground inferred, stored as two
  // triangles); b2: a roofs-only MultiSurface with semantics, two roof
  // faces meeting at a ridge; b3: walls only (no feature).
  std::istringstream in(R"({
    "type": "CityJSON", "version": "2.0",
    "transform": {"scale": [1, 1, 1], "translate": [0, 0, 0]},
    "vertices": [[0,0,0],[10,0,0],[10,6,0],[0,6,0],
                 [0,0,8],[10,0,8],[10,6,8],[0,6,8],
                 [20,0,5],[24,0,5],[24,3,7],[20,3,7],[24,6,5],[20,6,5],
                 [40,0,0],[41,0,0],[41,0,3],[40,0,3]],
    "CityObjects": {
      "b1": {"type": "Building", "geometry": [{
        "type": "Solid", "lod": "1",
        "boundaries": [[ [[0,3,2]], [[0,2,1]], [[4,5,6,7]],
          [[0,1,5,4]], [[1,2,6,5]], [[2,3,7,6]], [[3,0,4,7]] ]]}]},
      "b2": {"type": "Building", "geometry": [{
        "type": "MultiSurface", "lod": "2",
        "boundaries": [ [[8,9,10,11]], [[11,10,12,13]] ],
        "semantics": {"surfaces": [{"type": "RoofSurface"}],
                      "values": [0, 0]}}]},
      "b3": {"type": "Building", "geometry": [{
        "type": "MultiSurface", "lod": "2",
        "boundaries": [ [[14,15,16,17]] ],
        "semantics": {"surfaces": [{"type": "WallSurface"}],
                      "values": [0]}}]}}})");
  auto model = io::ReadCityJson(in);
  ASSERT_TRUE(model.ok()) << model.status();
  auto fs = BuildingFeatures(*model, 1e-3, NeverCancelled());
  ASSERT_TRUE(fs.ok()) << fs.status();
  ASSERT_EQ(fs->size(), 2u);
  std::map<std::string, const SceneFeature*> by_id;
  for (const auto& f : *fs) by_id[f.id] = &f;
  ASSERT_TRUE(by_id.count("b1") && by_id.count("b2"));
  for (const auto& [id, f] : by_id) {
    EXPECT_EQ(f->shape, FeatureShape::kPolygon);
    ASSERT_EQ(f->polygons.size(), 1u) << id;
    ASSERT_EQ(f->polygons[0].rings.size(), 1u) << id;
    EXPECT_EQ(f->polygons[0].rings[0].size(), 4u) << id;
  }
  EXPECT_NEAR(Area(by_id["b1"]->polygons[0]), 60, 1e-9);
  EXPECT_NEAR(Area(by_id["b2"]->polygons[0]), 24, 1e-9);
  EXPECT_EQ(by_id["b1"]->VertexCount(), 4);

  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(BuildingFeatures(*model, 1e-3, cancel).status().code(),
            absl::StatusCode::kCancelled);
}

TEST(MeshFeatures, RoofSilhouettePerPartLargestFirst) {
  geometry::TriangleMesh m;
  testing::AddBox(&m, {{0, 0, 0}, {2, 2, 3}});
  testing::AddBox(&m, {{10, 0, 0}, {20, 6, 8}});
  m.triangles.emplace_back(0, 1, 999);  // out of range: skipped
  m.triangles.emplace_back(0, 0, 0);    // degenerate: skipped
  auto fs = MeshFeatures(m, 100, 1e-3, NeverCancelled());
  ASSERT_TRUE(fs.ok()) << fs.status();
  ASSERT_EQ(fs->size(), 2u);
  EXPECT_EQ((*fs)[0].id, "mesh/0");
  EXPECT_EQ((*fs)[1].id, "mesh/1");
  EXPECT_NEAR(Area((*fs)[0].polygons[0]), 60, 1e-9);
  EXPECT_NEAR(Area((*fs)[1].polygons[0]), 4, 1e-9);
  // Four roof triangles face up; three allowed is too few.
  EXPECT_THAT(MeshFeatures(m, 3, 1e-3, NeverCancelled()).status(),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       HasSubstr("more than 3 triangles")));
  EXPECT_TRUE(MeshFeatures({}, 10, 1e-3, NeverCancelled())->empty());
}

TEST(CoverageGrid, OutlinesTheCoveredAreaClosingSmallGapsKeepingBigHoles) {
  // Points every 0.5 m over 100 x 60 m, except a 1 m wide strip (a road
  // without returns, closed) and a 20 x 20 m courtyard (kept as a hole).
  CoverageGrid grid({0, 0}, {100, 60}, 1.5);
  for (double x = 0; x <= 100; x += 0.5) {
    for (double y = 0; y <= 60; y += 0.5) {
      if (x > 50 && x < 51) continue;
      if (x > 20 && x < 40 && y > 20 && y < 40) continue;
      grid.Add({x, y});
    }
  }
  grid.Add({1e9, 0});           // far outside: ignored
  grid.Add({std::nan(""), 0});  // not finite: ignored
  const auto ps = grid.Outline();
  ASSERT_EQ(ps.size(), 1u);
  ASSERT_EQ(ps[0].rings.size(), 2u);
  // Cells are 1.5 m: the outline is within a cell of the truth.
  EXPECT_NEAR(Area(ps[0]), 6000 - 400, 2 * 1.5 * (320 + 80));
  EXPECT_TRUE(Inside(ps, {50.5, 10}));
  EXPECT_FALSE(Inside(ps, {30, 30}));
  EXPECT_FALSE(Inside(ps, {-3, 30}));
  EXPECT_EQ(ps[0].rings[0].size(), 4u);  // a rectangle, simplified
}

TEST(CoverageGrid, CellsGrowToTheSideLimitAndEmptyGridsHaveNoOutline) {
  CoverageGrid big({0, 0}, {1e6, 10}, 0.01, 256);
  EXPECT_NEAR(big.cell(), 1e6 / 256, 1e-6);
  EXPECT_TRUE(big.Outline().empty());
  CoverageGrid hostile({0, 0}, {std::nan(""), 1e308}, -1);
  hostile.Add({0, 0});
  EXPECT_FALSE(hostile.Outline().empty());
}

TEST(Simplify, DouglasPeuckerOnRingsAndPaths) {
  // A square with points on its edges, each off the line by <= 1 cm.
  Ring2 noisy;
  for (int side = 0; side < 4; ++side) {
    for (int k = 0; k < 10; ++k) {
      const double t = k / 10.0 * 10, e = (k % 2) * 0.01;
      const Vec2 p[4] = {{t, e}, {10 - e, t}, {10 - t, 10 - e}, {e, 10 - t}};
      noisy.push_back(p[side]);
    }
  }
  const Ring2 s = SimplifyRing(noisy, 0.05);
  EXPECT_EQ(s.size(), 4u);
  EXPECT_NEAR(geometry::SignedArea(s), 100, 0.5);
  EXPECT_EQ(SimplifyRing(noisy, 0).size(), noisy.size());
  // A sliver thinner than the tolerance collapses.
  EXPECT_LT(SimplifyRing({{0, 0}, {10, 0}, {10, 0.01}, {0, 0.01}}, 1).size(),
            3u);
  const std::vector<Vec2> path = {{0, 0}, {1, 0.001}, {2, 0}, {2, 5}};
  EXPECT_EQ(SimplifyPath(path, 0.1),
            (std::vector<Vec2>{{0, 0}, {2, 0}, {2, 5}}));

  // A feature: the outer ring stays when it would collapse, the hole
  // that would is dropped.
  SceneFeature f;
  f.polygons.push_back({{Square(0, 0, 10, 0.01), Square(1, 0.001, 2, 0.002)}});
  f.polygons.push_back({{noisy, Square(4, 4, 4.001, 6)}});
  SimplifyFeature(1, &f);
  ASSERT_EQ(f.polygons[0].rings.size(), 1u);
  EXPECT_EQ(f.polygons[0].rings[0].size(), 4u);
  ASSERT_EQ(f.polygons[1].rings.size(), 1u);
  EXPECT_EQ(f.polygons[1].rings[0].size(), 4u);
}

}  // namespace
}  // namespace vantage::report
