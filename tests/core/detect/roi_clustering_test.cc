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
