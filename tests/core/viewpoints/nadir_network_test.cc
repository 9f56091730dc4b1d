#include "core/viewpoints/nadir_network.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "tests/support/status_matchers.h"

namespace vantage::viewpoints {
namespace {

detect::Roi SquareRoi(double x, double y, double size, double roof_z) {
  detect::Roi r;
  r.polygon = {{{x, y}, {x + size, y}, {x + size, y + size}, {x, y + size}}};
  r.buffered_polygon = r.polygon;
  r.roof_height_m = r.min_roof_height_m = r.max_roof_height_m = roof_z;
  r.area_m2 = size * size;
  return r;
}

detect::RoiCluster ClusterOf(const std::vector<detect::Roi>& rois) {
  auto c = detect::ClusterRois(rois, detect::ClusterParams{1000, 500});
  EXPECT_TRUE(c.ok() && c->size() == 1u);
  return (*c)[0];
}

TEST(CameraModel, Equation1AndFootprint) {
  CameraModel cam;
  EXPECT_NEAR(cam.MaxHeightForGsd(0.02), 0.02 * 8.8e-3 / 2.41e-6,
              1e-9);  // 73.03 m
  EXPECT_NEAR(cam.GsdAt(cam.MaxHeightForGsd(0.02)), 0.02, 1e-12);
  const Eigen::Vector2d fp = cam.FootprintAt(50);
  EXPECT_NEAR(fp.x(), 50 * 5472 * 2.41e-6 / 8.8e-3, 1e-9);
  EXPECT_NEAR(fp.y() / fp.x(), 3648.0 / 5472.0, 1e-12);
  EXPECT_OK(cam.Validate());
  cam.focal_length_m = 0;
  EXPECT_FALSE(cam.Validate().ok());
}

constexpr double kNoData = -std::numeric_limits<double>::infinity();

ClusterHeight HeightOf(const detect::RoiCluster& c, const CameraModel& cam,
                       const NadirNetworkParams& p, double data_top = kNoData) {
  auto h = ChooseClusterHeight(c, cam, p, 0.7, data_top);
  EXPECT_TRUE(h.ok()) << h.status();
  return h.value_or(ClusterHeight{});
}

TEST(ChooseClusterHeight, SmallRoisFlyLowLargeOnesAtTheGsdLimit) {
  CameraModel cam;
  NadirNetworkParams p;
  const auto small = ClusterOf({SquareRoi(0, 0, 4, 10)});
  EXPECT_DOUBLE_EQ(HeightOf(small, cam, p).relative_height_m,
                   p.min_relative_height_m);
  const auto mid = ClusterOf({SquareRoi(0, 0, 30, 10)});
  const double h = HeightOf(mid, cam, p).relative_height_m;
  EXPECT_GT(h, p.min_relative_height_m);
  EXPECT_LT(h, cam.MaxHeightForGsd(p.gsd_m));
  // Three stations across at the start overlap on both axes: each baseline
  // at most half the extent, the longer one (image x) exactly half.
  EXPECT_NEAR(cam.FootprintAt(h).x() * 0.3, 15.0, 1e-6);
  EXPECT_LE(cam.FootprintAt(h).y() * 0.3, 15.0 + 1e-9);
  // A cluster long in y and short in x: the x axis decides, with the wide
  // sensor side (pairing the short extent with the short sensor side gave
  // a baseline of 0.75 of the extent).
  detect::Roi wide = SquareRoi(0, 0, 20, 10);
  wide.polygon = {{{0, 0}, {20, 0}, {20, 60}, {0, 60}}};
  wide.buffered_polygon = wide.polygon;
  const double hw = HeightOf(ClusterOf({wide}), cam, p).relative_height_m;
  EXPECT_LE(cam.FootprintAt(hw).x() * 0.3, 10.0 + 1e-9);
  EXPECT_LE(cam.FootprintAt(hw).y() * 0.3, 30.0 + 1e-9);
  const auto big = ClusterOf({SquareRoi(0, 0, 400, 10)});
  EXPECT_NEAR(HeightOf(big, cam, p).relative_height_m,
              cam.MaxHeightForGsd(p.gsd_m), 1e-9);
}

// Sec. 3 fixes the flying height and raises the overlap: from 70 % to 90 %
// the camera stays where it is, the baseline shrinks, the viewpoint count
// grows and the GSD stays within the bound. (With the height tied to the
// overlap, a 10 m cluster climbed from 16.7 m to 50 m and its GSD from
// 0.46 to 1.37 cm while the baseline hardly changed.)
TEST(ChooseClusterHeight, DensifyingShrinksTheBaselineNotTheCameraHeight) {
  CameraModel cam;
  NadirNetworkParams p;
  for (const double size : {10.0, 30.0, 120.0}) {
    SCOPED_TRACE(size);
    const std::vector<detect::Roi> rois = {SquareRoi(0, 0, size, 12)};
    const auto cluster = ClusterOf(rois);
    const ClusterHeight h = HeightOf(cluster, cam, p);
    EXPECT_TRUE(h.gsd_met);
    size_t last = 0, first = 0;
    double last_baseline = std::numeric_limits<double>::infinity();
    for (const double o : {0.7, 0.75, 0.8, 0.85, 0.9}) {
      auto net = PlanNadirNetwork(0, cluster, rois, cam, p, h, o);
      ASSERT_OK(net);
      EXPECT_DOUBLE_EQ(net->flying_height_m, h.flying_height_m);
      EXPECT_LE(net->gsd_m, p.gsd_m + 1e-12);
      EXPECT_LT(net->baseline.x(), last_baseline);
      // The grid is whole stations: a small step may add none.
      EXPECT_GE(net->viewpoints.size(), last);
      if (first == 0) first = net->viewpoints.size();
      last = net->viewpoints.size();
      last_baseline = net->baseline.x();
    }
    EXPECT_GE(last, 2 * first);  // 90 % vs 70 %: a third of the baseline
  }
}

// A mast or a new storey the model does not have raises the flight: the
// relative height is measured from the highest LiDAR return of the cluster.
TEST(ChooseClusterHeight, TheHighestLidarReturnRaisesTheFlight) {
  CameraModel cam;
  NadirNetworkParams p;
  const auto cluster = ClusterOf({SquareRoi(0, 0, 10, 12)});
  const ClusterHeight model_only = HeightOf(cluster, cam, p);
  EXPECT_DOUBLE_EQ(model_only.top_m, 12);
  const ClusterHeight lower_data = HeightOf(cluster, cam, p, 11.0);
  EXPECT_DOUBLE_EQ(lower_data.flying_height_m, model_only.flying_height_m);
  // A 3 m storey on the roof: the camera stays the minimum height above it.
  const ClusterHeight storey = HeightOf(cluster, cam, p, 15.0);
  EXPECT_DOUBLE_EQ(storey.top_m, 15);
  EXPECT_GE(storey.flying_height_m, 15 + p.min_relative_height_m);
  EXPECT_TRUE(storey.gsd_met);
  EXPECT_LE(storey.gsd_m, p.gsd_m);
  // A 70 m mast: safety first, the GSD bound is reported as missed.
  const ClusterHeight mast = HeightOf(cluster, cam, p, 82.0);
  EXPECT_DOUBLE_EQ(mast.flying_height_m, 82 + p.min_relative_height_m);
  EXPECT_FALSE(mast.gsd_met);
}

TEST(PlanNadirNetwork, EveryRoiPointIsInAtLeastThreeImages) {
  CameraModel cam;
  NadirNetworkParams p;
  const std::vector<detect::Roi> rois = {SquareRoi(100, 200, 12, 20),
                                         SquareRoi(120, 205, 6, 22)};
  const auto cluster = ClusterOf(rois);
  const ClusterHeight h = HeightOf(cluster, cam, p);
  for (const double overlap : {0.7, 0.8, 0.9}) {
    auto net = PlanNadirNetwork(0, cluster, rois, cam, p, h, overlap);
    ASSERT_OK(net);
    EXPECT_EQ(net->grid_size,
              static_cast<int>(net->viewpoints.size() + net->removed.size()));
    EXPECT_NEAR(net->flying_height_m, 22 + net->relative_height_m, 1e-9);
    EXPECT_LE(net->gsd_m, p.gsd_m + 1e-12);
    // Independent check: footprints on the lowest roof plane.
    for (const auto& roi : rois) {
      for (double x = roi.polygon[0][0].x(); x <= roi.polygon[0][2].x();
           x += 0.5) {
        for (double y = roi.polygon[0][0].y(); y <= roi.polygon[0][2].y();
             y += 0.5) {
          int seen = 0;
          for (const auto& v : net->viewpoints) {
            const Eigen::Vector2d fp =
                cam.FootprintAt(v.position.z() - roi.roof_height_m);
            seen += std::abs(v.position.x() - x) <= fp.x() / 2 &&
                    std::abs(v.position.y() - y) <= fp.y() / 2;
          }
          ASSERT_GE(seen, 3)
              << "overlap " << overlap << " at " << x << "," << y;
        }
      }
    }
  }
}

TEST(PlanNadirNetwork, DenserWithMoreOverlapAndRemovesFarViewpoints) {
  CameraModel cam;
  NadirNetworkParams p;
  const std::vector<detect::Roi> rois = {SquareRoi(0, 0, 40, 10),
                                         SquareRoi(35, 35, 4, 10)};
  const auto cluster = ClusterOf(rois);
  const ClusterHeight h = HeightOf(cluster, cam, p);
  auto a = PlanNadirNetwork(0, cluster, rois, cam, p, h, 0.7);
  auto b = PlanNadirNetwork(0, cluster, rois, cam, p, h, 0.85);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_GT(b->viewpoints.size(), a->viewpoints.size());
  EXPECT_FALSE(a->removed.empty());  // corners of the L-shaped cluster
}

TEST(PlanNadirNetwork, RefusesAnUnreachableGsd) {
  CameraModel cam;
  NadirNetworkParams p;
  p.gsd_m = 0.003;  // H_max = 11 m < 15 m minimum
  const std::vector<detect::Roi> rois = {SquareRoi(0, 0, 10, 10)};
  EXPECT_THAT(ChooseClusterHeight(ClusterOf(rois), cam, p, 0.7, kNoData),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("eq. 1")));
  const ClusterHeight h = HeightOf(ClusterOf(rois), cam, NadirNetworkParams());
  EXPECT_THAT(PlanNadirNetwork(0, ClusterOf(rois), rois, cam,
                               NadirNetworkParams(), h, 0.99),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("overlap")));
}

}  // namespace
}  // namespace vantage::viewpoints
