#include "core/repair/point_normals.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "core/pcl_adapter/pcl_adapter.h"
#include "core/viewpoints/inclined_roofs.h"
#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using ::vantage::testing::StatusIs;

struct Scene {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> truth;  // the planted surface normal
  std::vector<bool> roof;
};

// ALS-like sample (10 pts/m^2, 3 cm noise) of gable roofs of the given
// pitches (ridge along y, 10 x 8 m, eaves at 6 m) on flat ground, with
// walls at 3 pts/m^2; RD-like coordinates.
Scene GableRoofs(const std::vector<double>& pitches_deg, uint64_t seed) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.03);
  const Eigen::Vector3d origin(85000, 447000, 0);
  const double width = 10, depth = 8, eave = 6;
  const double span_x = 14.0 * static_cast<double>(pitches_deg.size()) + 6;
  for (size_t b = 0; b < pitches_deg.size(); ++b) {
    const double t = std::tan(pitches_deg[b] * M_PI / 180);
    const double x0 = 6 + 14.0 * static_cast<double>(b);
    const int n_roof =
        static_cast<int>(10 * width * depth / std::cos(std::atan(t)));
    for (int k = 0; k < n_roof; ++k) {
      const double x = x0 + width * u(rng), y = 6 + depth * u(rng);
      const double dx = x - (x0 + width / 2);
      const Eigen::Vector3d n =
          Eigen::Vector3d(dx > 0 ? t : -t, 0, 1).normalized();
      s.points.push_back(
          origin +
          Eigen::Vector3d(x, y, eave + t * (width / 2 - std::abs(dx))) +
          noise(rng) * n);
      s.truth.push_back(n);
      s.roof.push_back(true);
    }
    for (int k = 0; k < static_cast<int>(3 * 2 * (width + depth) * eave); ++k) {
      const double a = u(rng), z = eave * u(rng);
      Eigen::Vector3d p, n;
      switch (k % 4) {
        case 0:
          p = {x0 + width * a, 6, z};
          n = {0, -1, 0};
          break;
        case 1:
          p = {x0 + width * a, 6 + depth, z};
          n = {0, 1, 0};
          break;
        case 2:
          p = {x0, 6 + depth * a, z};
          n = {-1, 0, 0};
          break;
        default:
          p = {x0 + width, 6 + depth * a, z};
          n = {1, 0, 0};
          break;
      }
      s.points.push_back(origin + p + noise(rng) * n);
      s.truth.push_back(n);
      s.roof.push_back(false);
    }
  }
  for (int k = 0; k < static_cast<int>(10 * span_x * 20); ++k) {
    const Eigen::Vector3d p(span_x * u(rng), 20 * u(rng), noise(rng));
    bool inside = false;
    for (size_t b = 0; b < pitches_deg.size(); ++b) {
      const double x0 = 6 + 14.0 * static_cast<double>(b);
      inside |= p.x() > x0 && p.x() < x0 + width && p.y() > 6 && p.y() < 14;
    }
    if (inside) continue;
    s.points.push_back(origin + p);
    s.truth.push_back(Eigen::Vector3d::UnitZ());
    s.roof.push_back(false);
  }
  return s;
}

absl::StatusOr<PointNormals> Normals(const std::vector<Eigen::Vector3d>& pts,
                                     int k) {
  auto g = EmptyGrid(pts, 0.5, 0.5);
  if (!g.ok()) return g.status();
  if (auto st = RasterizeMax(pts, {}, *g, NeverCancelled()); !st.ok())
    return st;
  if (auto st = FillEmpty(*g, FillRule::kMax, NeverCancelled()); !st.ok())
    return st;
  return PointNormals::Create(pts, {}, *g, k, 2.0);
}

TEST(PointNormals, RecoversPlantedRoofPitchesAndWallSides) {
  const Scene s = GableRoofs({20, 45, 65}, 1);
  auto pn = Normals(s.points, 12);
  ASSERT_OK(pn);
  int good = 0, total = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    const double angle =
        std::acos(std::clamp(pn->At(i).dot(s.truth[i]), -1.0, 1.0));
    ++total;
    good += angle < 10 * M_PI / 180;
  }
  // Only points near edges (eaves, ridges, wall feet) may be off.
  EXPECT_GT(good, total * 9 / 10);
}

// The raster kNN finds the same neighbours as PCL's kd-tree, so the cell
// orientations of the inclined-roof stage (paper 000 sec. 2.2) come out
// the same as from pcl::NormalEstimation over every return.
TEST(PointNormals, CellOrientationsEqualPclNormals) {
  const Scene s = GableRoofs({30, 62, 70}, 2);
  auto pn = Normals(s.points, 12);
  ASSERT_OK(pn);
  auto pcl = pcl_adapter::EstimateNormals(s.points, 12);
  ASSERT_OK(pcl);
  std::vector<Eigen::Vector3d> roof_pts, ours, theirs;
  int same_point = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    same_point += pn->At(i).dot((*pcl)[i]) > std::cos(0.5 * M_PI / 180);
    if (!s.roof[i]) continue;
    roof_pts.push_back(s.points[i]);
    ours.push_back(pn->At(i));
    theirs.push_back((*pcl)[i]);
  }
  EXPECT_GT(same_point, static_cast<int>(s.points.size()) * 98 / 100);
  viewpoints::InclinedRoofParams ip;
  const auto a = viewpoints::OrientCells(roof_pts, ours, {}, {}, ip);
  const auto b = viewpoints::OrientCells(roof_pts, theirs, {}, {}, ip);
  ASSERT_EQ(a.size(), b.size());
  int equal = 0, steep_a = 0, steep_b = 0;
  for (size_t c = 0; c < a.size(); ++c) {
    equal += a[c].elevation_bin == b[c].elevation_bin &&
             a[c].azimuth_bin == b[c].azimuth_bin;
    steep_a += a[c].inclination_rad > ip.min_inclination_rad;
    steep_b += b[c].inclination_rad > ip.min_inclination_rad;
  }
  EXPECT_GE(equal, static_cast<int>(a.size()) * 97 / 100);
  EXPECT_NEAR(steep_a, steep_b, 0.02 * steep_b + 1);
  // The 62 and 70 deg roofs (2 x 2 x 10 x 4 m^2 of steep cells, minus the
  // ridge and eave cells) are found; the 30 deg roof is not steep.
  EXPECT_GT(steep_a, 100);
  EXPECT_LT(steep_a, 170);
}

TEST(PointNormals, RefusesSmallKAndHandlesDegenerateNeighbourhoods) {
  const std::vector<Eigen::Vector3d> line = {
      {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
  auto g = EmptyGrid(line, 0.5, 0);
  ASSERT_OK(g);
  ASSERT_OK(RasterizeMax(line, {}, *g, NeverCancelled()));
  ASSERT_OK(FillEmpty(*g, FillRule::kMax, NeverCancelled()));
  EXPECT_THAT(PointNormals::Create(line, {}, *g, 2, 2.0),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  auto pn = PointNormals::Create(line, {}, *g, 3, 2.0);
  ASSERT_OK(pn);
  EXPECT_EQ(pn->At(2), Eigen::Vector3d::UnitZ());  // collinear: no plane
}

}  // namespace
}  // namespace vantage::repair
