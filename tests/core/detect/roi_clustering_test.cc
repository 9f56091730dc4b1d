#include "core/detect/roi_clustering.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/status_matchers.h"

namespace vantage::detect {
namespace {

Roi Square(double x, double y, double size, double roof_z) {
  Roi r;
  r.polygon = {{{x, y}, {x + size, y}, {x + size, y + size}, {x, y + size}}};
  r.buffered_polygon = r.polygon;
  r.roof_height_m = r.min_roof_height_m = r.max_roof_height_m = roof_z;
  r.area_m2 = size * size;
  return r;
}

TEST(RingsDistance, MeasuresGapsAndOverlaps) {
  const auto a = Square(0, 0, 2, 0).polygon;
  EXPECT_NEAR(RingsDistance(a, Square(5, 0, 2, 0).polygon), 3.0, 1e-12);
  EXPECT_NEAR(RingsDistance(a, Square(5, 6, 2, 0).polygon), 5.0,
              1e-12);  // corner to corner: 3-4-5
  EXPECT_EQ(RingsDistance(a, Square(1, 1, 2, 0).polygon), 0.0);
  EXPECT_EQ(
      RingsDistance(Square(0, 0, 10, 0).polygon, Square(4, 4, 1, 0).polygon),
      0.0);  // inside
}

TEST(ClusterRois, MergesNeighboursAndKeepsFarOnesApart) {
  std::vector<Roi> rois = {Square(0, 0, 2, 10), Square(6, 0, 2, 11),
                           Square(100, 0, 2, 10)};
  auto c = ClusterRois(rois, ClusterParams());
  ASSERT_OK(c);
  ASSERT_EQ(c->size(), 2u);
  EXPECT_THAT((*c)[0].members, ::testing::ElementsAre(0, 1));
  EXPECT_THAT((*c)[1].members, ::testing::ElementsAre(2));
  EXPECT_NEAR((*c)[0].max.x(), 8.0, 1e-12);
  EXPECT_NEAR((*c)[0].area_m2, 8.0, 1e-12);
}

TEST(ClusterRois, SplitsByRoofHeight) {
  // Close in plan, but a 2-storey annex next to a 10-storey block.
  std::vector<Roi> rois = {Square(0, 0, 2, 6), Square(4, 0, 2, 30)};
  auto c = ClusterRois(rois, ClusterParams());
  ASSERT_OK(c);
  EXPECT_EQ(c->size(), 2u);
  // A chain 10 -> 13 -> 16 -> 19 m links pairwise but spans 9 m: split.
  std::vector<Roi> chain = {Square(0, 0, 2, 10), Square(4, 0, 2, 13),
                            Square(8, 0, 2, 16), Square(12, 0, 2, 19)};
  auto s = ClusterRois(chain, ClusterParams());
  ASSERT_OK(s);
  ASSERT_EQ(s->size(), 2u);
  for (const auto& cl : *s)
    EXPECT_LE(cl.max_roof_height_m - cl.min_roof_height_m, 5.0);
}

// Min, max and mean differ: a pitched roof from 10 to 12 m (mean 11) next
// to one from 14 to 17.5 m (mean 15.5). Their means are 4.5 m apart, within
// the 5 m limit, but one flying height would have to cover 7.5 m of roof:
// they must be two clusters. A third, flat ROI at 12.5 m spans 2.5 m with
// the first and joins it.
TEST(ClusterRois, SplitsByEachRoisOwnHeightSpanNotItsMean) {
  Roi pitched = Square(0, 0, 4, 11);
  pitched.min_roof_height_m = 10;
  pitched.max_roof_height_m = 12;
  Roi high = Square(6, 0, 4, 15.5);
  high.min_roof_height_m = 14;
  high.max_roof_height_m = 17.5;
  const Roi flat = Square(0, 6, 4, 12.5);
  auto two = ClusterRois({pitched, high}, ClusterParams());
  ASSERT_OK(two);
  ASSERT_EQ(two->size(), 2u);
  auto three = ClusterRois({pitched, high, flat}, ClusterParams());
  ASSERT_OK(three);
  ASSERT_EQ(three->size(), 2u);
  EXPECT_THAT((*three)[0].members, ::testing::ElementsAre(0, 2));
  EXPECT_THAT((*three)[1].members, ::testing::ElementsAre(1));
  for (const auto& c : *three)
    EXPECT_LE(c.max_roof_height_m - c.min_roof_height_m, 5.0);
  EXPECT_DOUBLE_EQ((*three)[0].min_roof_height_m, 10);
  EXPECT_DOUBLE_EQ((*three)[0].max_roof_height_m, 12.5);
  // A chain through the plan (each neighbour within the limit of the next)
  // is still split so that no cluster spans more than the limit.
  std::vector<Roi> chain;
  for (int i = 0; i < 6; ++i) {
    Roi r = Square(6.0 * i, 20, 4, 10 + 2.0 * i);
    r.min_roof_height_m = 9 + 2.0 * i;
    r.max_roof_height_m = 11 + 2.0 * i;
    chain.push_back(r);
  }
  auto parts = ClusterRois(chain, ClusterParams());
  ASSERT_OK(parts);
  EXPECT_GE(parts->size(), 3u);
  for (const auto& c : *parts)
    EXPECT_LE(c.max_roof_height_m - c.min_roof_height_m, 5.0 + 1e-9);
}

TEST(ClusterRois, ValidatesParams) {
  ClusterParams p;
  p.merge_distance_m = -1;
  EXPECT_THAT(ClusterRois({}, p),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::_));
  auto empty = ClusterRois({}, ClusterParams());
  ASSERT_OK(empty);
  EXPECT_TRUE(empty->empty());
}

}  // namespace
}  // namespace vantage::detect
