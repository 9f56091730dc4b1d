#include "core/repair/height_field.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "core/visibility/ray_caster.h"
#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using ::vantage::testing::StatusIs;

absl::StatusOr<HeightField> Raster(const std::vector<Eigen::Vector3d>& pts,
                                   double cell, double pad) {
  auto g = EmptyGrid(pts, cell, pad);
  if (!g.ok()) return g.status();
  if (auto s = RasterizeMax(pts, {}, *g, NeverCancelled()); !s.ok()) return s;
  if (auto s = FillEmpty(*g, FillRule::kMax, NeverCancelled()); !s.ok())
    return s;
  return g;
}

// Height of the mesh under (x, y): the first hit of a ray cast straight
// down from far above.
double MeshHeight(const visibility::RayCaster& rc, double x, double y) {
  const auto hit =
      rc.FirstHit(Eigen::Vector3d(x, y, 1000), Eigen::Vector3d(0, 0, -1), 2000);
  return hit ? hit->point.z() : -std::numeric_limits<double>::infinity();
}

// The oracle, straight from the definition of the dilated solid: the
// lowest height at plan position x that is at least r from every input
// point's column (the point and everything below it), allowing `slack`
// metres of plan distance (0: exact).
double Required(const std::vector<Eigen::Vector3d>& pts,
                const Eigen::Vector2d& x, double r, double slack) {
  double need = -std::numeric_limits<double>::infinity();
  for (const auto& p : pts) {
    const double d = std::max(0.0, (p.head<2>() - x).norm() - slack);
    if (d <= r) need = std::max(need, p.z() + std::sqrt(r * r - d * d));
  }
  return need;
}

TEST(DilateByBall, MeshIsAtLeastRFromEveryColumnAndNotMuchMore) {
  // Dense ground (every 0.2 m, gentle slope), a 6 m block, a gable roof
  // and a few isolated spikes (masts).
  std::vector<Eigen::Vector3d> pts;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);
  for (double x = 0; x <= 30; x += 0.2) {
    for (double y = 0; y <= 20; y += 0.2) {
      double z = 0.02 * x;
      if (x > 5 && x < 11 && y > 5 && y < 12) z = 6;
      if (x > 16 && x < 24 && y > 4 && y < 14)
        z = 4 + 0.8 * (5 - std::abs(y - 9));  // 38.7 deg gable
      pts.emplace_back(x + jitter(rng), y + jitter(rng), z);
    }
  }
  pts.emplace_back(13.3, 14.1, 12.0);
  pts.emplace_back(23.0, 5.0, 9.0);
  const double r = 3.0, cell = 0.5;
  auto g = Raster(pts, cell, r + cell);
  ASSERT_OK(g);
  auto d = DilateByBall(*g, r, NeverCancelled());
  ASSERT_OK(d);
  auto mesh = MeshHeightField(*d, HeightFieldMeshing::kMaxCorners, 1.0,
                              NeverCancelled());
  ASSERT_OK(mesh);
  auto rc = visibility::RayCaster::Create(*mesh);
  ASSERT_OK(rc);
  std::uniform_real_distribution<double> ux(-2, 32), uy(-2, 22);
  // The mesh's corner vertex takes the max of its four cells, the cells
  // bound distances between rectangles: positions are off by at most
  // three cell diagonals.
  const double slack = 3 * std::sqrt(2.0) * cell;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector2d x(ux(rng), uy(rng));
    const double h = MeshHeight(**rc, x.x(), x.y());
    EXPECT_GE(h, Required(pts, x, r, 0) - 1e-6) << x.transpose();
    // Near the data's border the padding is filled by extrapolation, which
    // the oracle does not know about: check the bound inside.
    const bool inside = x.x() > r + 1.5 && x.x() < 30 - r - 1.5 &&
                        x.y() > r + 1.5 && x.y() < 20 - r - 1.5;
    if (inside) {
      EXPECT_LE(h, Required(pts, x, r, slack) + 1e-6) << x.transpose();
    }
  }
}

TEST(DilateByBall, ASingleSpikeBecomesASphericalCapNotACone) {
  std::vector<Eigen::Vector3d> pts;
  for (double x = -6; x <= 6; x += 0.1)
    for (double y = -6; y <= 6; y += 0.1) pts.emplace_back(x, y, 0);
  pts.emplace_back(0.0001, 0.0001, 10);
  const double r = 3, cell = 0.1;
  auto g = Raster(pts, cell, r + cell);
  ASSERT_OK(g);
  auto d = DilateByBall(*g, r, NeverCancelled());
  ASSERT_OK(d);
  for (const double rho : {0.0, 0.75, 1.5, 2.25, 2.8}) {
    const double cap = 10 + std::sqrt(r * r - rho * rho);
    const double cone = 10 + r - rho;  // what a distance transform gives
    const double h = d->HeightAt(rho, 0.05);
    EXPECT_GE(h, cap - 1e-9) << rho;
    // Conservative by at most the cell size in plan.
    EXPECT_LE(
        h,
        10 +
            std::sqrt(
                r * r -
                std::pow(std::max(0.0, rho - 2 * std::sqrt(2.0) * cell), 2)) +
            1e-9)
        << rho;
    if (rho > 0.5) {
      EXPECT_GT(h - cone, 0.2) << rho;
    }
  }
  // Beyond r the spike is gone: the dilated ground, r above it.
  EXPECT_NEAR(d->HeightAt(4.0, 0.05), r, 1e-9);
  EXPECT_NEAR(d->HeightAt(0.05, 0.05), 10 + r, 1e-9);
}

TEST(DilateByBall, RefusesABadRadiusAndHonoursCancel) {
  auto g = Raster({{0, 0, 0}, {1, 1, 1}}, 0.5, 1);
  ASSERT_OK(g);
  EXPECT_THAT(DilateByBall(*g, 0, NeverCancelled()),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(DilateByBall(*g, 2, cancel),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

TEST(FillEmpty, HolesTakeTheHighestNearestValue) {
  HeightField g;
  g.nx = 7;
  g.ny = 1;
  g.cell = 1;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  g.z = {0, nan, nan, nan, nan, 8, 8};
  ASSERT_OK(FillEmpty(g, FillRule::kMax, NeverCancelled()));
  // Layer 1 from both sides, then the middle takes the higher neighbour.
  EXPECT_THAT(g.z, ::testing::ElementsAre(0, 0, 0, 8, 8, 8, 8));
  HeightField empty;
  empty.nx = empty.ny = 2;
  empty.z.assign(4, nan);
  EXPECT_THAT(FillEmpty(empty, FillRule::kMax, NeverCancelled()),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(FillEmpty, MedianKeepsAStreetGapAStreetAndARoofHoleARoof) {
  // 8 m block over x >= 3 on 0 m ground, 1 m cells; one empty street cell
  // beside the wall, one empty cell inside the roof.
  HeightField g;
  g.nx = 6;
  g.ny = 5;
  g.cell = 1;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 6; ++i) g.z.push_back(i >= 3 ? 8.0 : 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  HeightField max = g;
  for (HeightField* h : {&g, &max}) {
    h->z[h->Index(2, 2)] = nan;
    h->z[h->Index(4, 2)] = nan;
  }
  ASSERT_OK(FillEmpty(g, FillRule::kMedian, NeverCancelled()));
  ASSERT_OK(FillEmpty(max, FillRule::kMax, NeverCancelled()));
  EXPECT_EQ(g.At(2, 2), 0);  // 5 street neighbours, 3 roof
  EXPECT_EQ(g.At(4, 2), 8);
  EXPECT_EQ(max.At(2, 2), 8);  // the obstacle raster guesses high
  EXPECT_EQ(max.At(4, 2), 8);
}

TEST(EmptyGrid, RefusesHugeRastersAndNonFinitePoints) {
  const std::vector<Eigen::Vector3d> far = {{0, 0, 0}, {1e6, 1e6, 0}};
  EXPECT_THAT(EmptyGrid(far, 0.1, 0),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("cells")));
  const std::vector<Eigen::Vector3d> bad = {
      {0, 0, 0}, {std::numeric_limits<double>::infinity(), 0, 0}};
  EXPECT_THAT(EmptyGrid(bad, 1, 0),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(EmptyGrid({}, 1, 0),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(EmptyGrid(far, -1, 0),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(RasterizeMax, KeepsTheHighestReturnPerCellAndSkipsUnused) {
  const std::vector<Eigen::Vector3d> pts = {{0.1, 0.1, 1},
                                            {0.2, 0.3, 5},
                                            {0.4, 0.4, 3},
                                            {1.5, 0.5, 2},
                                            {1.6, 0.6, 50}};
  auto g = EmptyGrid(pts, 1, 0);
  ASSERT_OK(g);
  ASSERT_OK(
      RasterizeMax(pts, {true, true, true, true, false}, *g, NeverCancelled()));
  EXPECT_EQ(g->HeightAt(0.5, 0.5), 5);
  EXPECT_EQ(g->HeightAt(1.5, 0.5), 2);
}

// Every segment from above the scene mesh to below it must hit it: the
// mesh of a random, jumpy height field has no gap, at walls and at corners
// where four different heights meet.
TEST(MeshHeightField, SlopedMeshWithWallsIsWatertight) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uh(0, 10), u(0, 1);
  HeightField g;
  g.x0 = 100;
  g.y0 = 200;
  g.cell = 0.5;
  g.nx = 24;
  g.ny = 18;
  for (int k = 0; k < g.nx * g.ny; ++k)
    g.z.push_back(u(rng) < 0.5 ? std::round(uh(rng)) : 0.3 * u(rng));
  const double jump = 1.0;
  auto mesh = MeshHeightField(g, HeightFieldMeshing::kSlopedWithWalls, jump,
                              NeverCancelled());
  ASSERT_OK(mesh);
  auto rc = visibility::RayCaster::Create(*mesh);
  ASSERT_OK(rc);
  int tested = 0;
  for (int k = 0; k < 3000; ++k) {
    const int i = static_cast<int>(u(rng) * g.nx),
              j = static_cast<int>(u(rng) * g.ny);
    const int a = static_cast<int>(u(rng) * g.nx),
              b = static_cast<int>(u(rng) * g.ny);
    // Below the cell's top everywhere (its corners stay within `jump`),
    // above the highest cell.
    const Eigen::Vector3d below(g.x0 + (i + 0.5) * g.cell,
                                g.y0 + (j + 0.5) * g.cell,
                                g.At(i, j) - jump - 0.05);
    const Eigen::Vector3d above(g.x0 + (a + u(rng)) * g.cell,
                                g.y0 + (b + u(rng)) * g.cell, 10.5);
    ++tested;
    EXPECT_FALSE((*rc)->Clear(above, below))
        << above.transpose() << " -> " << below.transpose();
  }
  EXPECT_EQ(tested, 3000);
}

TEST(MeshHeightField, AHorizontalRayAtAWallIsBlockedAndWallsFaceOut) {
  // A 10 m block on flat ground.
  HeightField g;
  g.cell = 0.5;
  g.nx = 20;
  g.ny = 20;
  g.z.assign(400, 0.0);
  for (int j = 6; j < 14; ++j)
    for (int i = 6; i < 14; ++i) g.z[g.Index(i, j)] = 10;
  auto mesh = MeshHeightField(g, HeightFieldMeshing::kSlopedWithWalls, 1.0,
                              NeverCancelled());
  ASSERT_OK(mesh);
  auto rc = visibility::RayCaster::Create(*mesh);
  ASSERT_OK(rc);
  for (double z = 0.2; z < 10; z += 0.7) {
    for (double y = 3.1; y < 6.9; y += 0.37) {
      // From the west, towards the wall at x = 3.
      const auto hit =
          (*rc)->FirstHit({0.5, y, z}, Eigen::Vector3d(1, 0, 0), 20);
      ASSERT_TRUE(hit.has_value()) << y << " " << z;
      EXPECT_NEAR(hit->point.x(), 3.0, 1e-6);
    }
  }
  // Tops face up, walls face away from the block.
  const Eigen::Vector3d centre(5, 5, 5);
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    const Eigen::Vector3d n = mesh->Normal(t);
    const auto& f = mesh->triangles[t];
    const Eigen::Vector3d c =
        (mesh->vertices[f[0]] + mesh->vertices[f[1]] + mesh->vertices[f[2]]) /
        3;
    if (std::abs(n.z()) > 0.9) {
      EXPECT_GT(n.z(), 0);
    } else if (c.x() > 2.9 && c.x() < 7.1 && c.y() > 2.9 && c.y() < 7.1 &&
               c.z() > 0) {
      Eigen::Vector3d out = c - centre;
      out.z() = 0;
      EXPECT_GT(n.dot(out.normalized()), 0.5) << c.transpose();
    }
  }
}

TEST(MeshHeightField, SlopesAreFollowedNotStepped) {
  // A 30 deg plane: the scene mesh follows it (no walls, normals tilted).
  HeightField g;
  g.cell = 0.5;
  g.nx = 10;
  g.ny = 10;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i)
      g.z.push_back(std::tan(M_PI / 6) * (i + 0.5) * g.cell);
  auto mesh = MeshHeightField(g, HeightFieldMeshing::kSlopedWithWalls, 1.0,
                              NeverCancelled());
  ASSERT_OK(mesh);
  int inner = 0;
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    const auto& f = mesh->triangles[t];
    const Eigen::Vector3d c =
        (mesh->vertices[f[0]] + mesh->vertices[f[1]] + mesh->vertices[f[2]]) /
        3;
    if (c.x() < 0.6 || c.x() > 4.4 || c.y() < 0.1 || c.y() > 4.9) continue;
    if (c.z() < -0.5) continue;  // skirt
    ++inner;
    EXPECT_NEAR(std::acos(mesh->Normal(t).z()), M_PI / 6, 1e-6);
  }
  EXPECT_GT(inner, 100);
}

TEST(MeshHeightField, RefusesEmptyCells) {
  HeightField g;
  g.nx = g.ny = 2;
  g.z = {0, 1, std::numeric_limits<double>::quiet_NaN(), 2};
  EXPECT_THAT(
      MeshHeightField(g, HeightFieldMeshing::kMaxCorners, 1, NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

}  // namespace
}  // namespace vantage::repair
