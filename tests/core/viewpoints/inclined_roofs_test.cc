#include "core/viewpoints/inclined_roofs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

namespace vantage::viewpoints {
namespace {

// A 70 deg roof facing east (normal azimuth 90 deg) over x in [0, 3], and a
// flat roof next to it; normals as a plane fit would give them.
void SteepAndFlat(std::vector<Eigen::Vector3d>* pts,
                  std::vector<Eigen::Vector3d>* nrm) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const double inc = 70 * M_PI / 180;
  const Eigen::Vector3d steep_n(std::sin(inc), 0, std::cos(inc));
  for (int i = 0; i < 4000; ++i) {
    const double x = 3 * u(rng), y = 10 * u(rng);
    pts->emplace_back(x, y, 20 - x * std::tan(inc));
    nrm->push_back(steep_n);
  }
  for (int i = 0; i < 4000; ++i) {
    pts->emplace_back(10 + 5 * u(rng), 10 * u(rng), 12);
    nrm->emplace_back(0, 0, 1);
  }
}

TEST(OrientCells, FindsTheSteepCellsAndTheirAzimuth) {
  std::vector<Eigen::Vector3d> pts, nrm;
  SteepAndFlat(&pts, &nrm);
  InclinedRoofParams p;
  const auto cells = OrientCells(pts, nrm, {}, {}, p);
  int steep = 0, flat = 0;
  for (const auto& c : cells) {
    if (c.inclination_rad > p.min_inclination_rad) {
      ++steep;
      EXPECT_EQ(c.azimuth_bin,
                2);  // 90..135 deg: east (90 sits on the bin edge)
      EXPECT_NEAR(c.inclination_rad, 67.5 * M_PI / 180, 1e-9);
    } else {
      ++flat;
      EXPECT_EQ(c.elevation_bin, 5);
    }
  }
  EXPECT_EQ(steep, 30);
  EXPECT_EQ(flat, 50);
  // Restricted to a region: only the flat roof.
  const geometry::Ring2 flat_region = {{9, -1}, {16, -1}, {16, 11}, {9, 11}};
  for (const auto& c : OrientCells(pts, nrm, {}, {flat_region}, p))
    EXPECT_GT(c.center.x(), 9);
}

TEST(RetainInclinedRoofViewpoints,
     KeepsOnlyViewpointsFacedByASteepCellInTheCone) {
  std::vector<Eigen::Vector3d> pts, nrm;
  SteepAndFlat(&pts, &nrm);
  InclinedRoofParams p;
  const auto cells = OrientCells(pts, nrm, {}, {}, p);
  // 40 m above the steep roof; 22 deg off the plumb line is 16 m away.
  const double h = 40, off = std::tan(22 * M_PI / 180) * h;
  Viewpoint east, west, near, far;
  east.position = {1.5 + off, 5.2,
                   16 + h};  // the side the roof faces, in the cone
  west.position = {1.5 - off, 5.2, 16 + h};  // behind the roof
  near.position = {1.5 + 3, 5.2, 16 + h};    // ~4 deg off the plumb line
  far.position = {1.5 + 60, 5.2, 16 + h};    // ~56 deg
  const auto kept =
      RetainInclinedRoofViewpoints({east, west, near, far}, cells, p);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_NEAR(kept[0].position.x(), east.position.x(), 1e-9);
  EXPECT_TRUE(kept[0].kept_for_inclined_roof);
}

// A tree beside a flat roof: its returns (unclassified, as AHN leaves
// trees) have normals in every direction, so with every class some 1 x 1 m
// cells look steep and keep a viewpoint. Building returns only (the
// default) leave no steep cell and keep nothing; so does class 5 (high
// vegetation, where a survey classifies it) with classes {1, 6}.
TEST(OrientCells, ATreeBesideAFlatRoofKeepsNoExtraViewpoint) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector3d> pts, nrm;
  std::vector<uint8_t> cls;
  for (int i = 0; i < 4000; ++i) {  // flat roof, 10 x 10 m at 12 m
    pts.emplace_back(10 * u(rng), 10 * u(rng), 12);
    nrm.emplace_back(0, 0, 1);
    cls.push_back(6);
  }
  for (int i = 0; i < 3000; ++i) {  // crown of radius 3 m at (13, 5, 9)
    Eigen::Vector3d d(g(rng), g(rng), std::abs(g(rng)));
    d.normalize();
    pts.push_back(Eigen::Vector3d(13, 5, 9) + 3 * u(rng) * d);
    nrm.push_back(d);  // crown normals point every way
    cls.push_back(1);
  }
  InclinedRoofParams p;
  std::vector<Viewpoint> removed;  // a ring of candidates around the tree
  for (int k = 0; k < 16; ++k) {
    const double a = k * M_PI / 8, r = std::tan(22 * M_PI / 180) * 30;
    Viewpoint v;
    v.position = {13 + r * std::sin(a), 5 + r * std::cos(a), 9 + 30};
    removed.push_back(v);
  }
  const auto all = OrientCells(pts, nrm, {}, {}, p);
  EXPECT_FALSE(RetainInclinedRoofViewpoints(removed, all, p).empty())
      << "the oracle: the tree makes steep cells when every class counts";
  const auto roof = OrientCells(pts, nrm, cls, {}, p);
  for (const auto& c : roof)
    EXPECT_LT(c.inclination_rad, p.min_inclination_rad);
  EXPECT_TRUE(RetainInclinedRoofViewpoints(removed, roof, p).empty());
  std::vector<uint8_t> veg = cls;
  for (auto& c : veg) c = c == 1 ? 5 : c;
  InclinedRoofParams with_unclassified;
  with_unclassified.point_classes = {1, 6};
  EXPECT_TRUE(RetainInclinedRoofViewpoints(
                  removed, OrientCells(pts, nrm, veg, {}, with_unclassified),
                  with_unclassified)
                  .empty());
  EXPECT_FALSE(RetainInclinedRoofViewpoints(
                   removed, OrientCells(pts, nrm, cls, {}, with_unclassified),
                   with_unclassified)
                   .empty())
      << "AHN trees are class 1: {1, 6} keeps their viewpoints";
  // The steep roof of SteepAndFlat is class 6: still found with classes.
  std::vector<Eigen::Vector3d> sp, sn;
  SteepAndFlat(&sp, &sn);
  const std::vector<uint8_t> six(sp.size(), 6);
  int steep = 0;
  for (const auto& c : OrientCells(sp, sn, six, {}, p))
    steep += c.inclination_rad > p.min_inclination_rad;
  EXPECT_EQ(steep, 30);
}

TEST(SupportsInclinedCell, ChecksInclinationConeAndAzimuth) {
  InclinedRoofParams p;
  OrientedCell c;
  c.center = {0, 0, 10};
  c.inclination_rad = 75 * M_PI / 180;
  c.azimuth_bin = 0;  // facing north
  Viewpoint v;
  v.position = {0, std::tan(20 * M_PI / 180) * 30,
                40};  // north, 20 deg off plumb
  EXPECT_TRUE(SupportsInclinedCell(v, c, p));
  c.inclination_rad = 50 * M_PI / 180;
  EXPECT_FALSE(SupportsInclinedCell(v, c, p));
}

}  // namespace
}  // namespace vantage::viewpoints
