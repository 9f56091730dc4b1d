#pragma once

// Local nadir camera networks over ROI clusters, paper 000 section 2.2:
// a grid of viewpoints in the cluster's bounding box extended by one
// baseline, the baselines from the image overlap (end-lap = side-lap), the
// relative height bounded by eq. (1), and viewpoints far from the ROIs
// removed (those that see a steep roof are restored by
// RetainInclinedRoofViewpoints, inclined_roofs.h).
//
// The flying height is chosen once per cluster (ChooseClusterHeight) and
// kept while densification raises the overlap (sec. 3): more overlap means
// a shorter baseline and more viewpoints at the same GSD.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/detect/roi_clustering.h"
#include "core/viewpoints/camera.h"
#include "core/viewpoints/viewpoint.h"

namespace vantage::viewpoints {

struct NadirNetworkParams {
  // Required ground sampling distance on the lowest roof of a cluster, m.
  double gsd_m = 0.02;
  // Lowest relative height above the highest roof of a cluster, metres
  // (rotor-wash and obstacle margin; also caps how fine the GSD gets).
  double min_relative_height_m = 15.0;
  // Viewpoints farther than this (plan) from every buffered ROI outline are
  // removed; <= 0 means one baseline (the shorter one).
  double keep_range_m = 0;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("gsd_m", gsd_m,
             {.unit = "m",
              .min = 0.001,
              .max = 1,
              .help = "required GSD on the lowest roof"});
    v.Double("min_relative_height_m", min_relative_height_m,
             {.unit = "m",
              .min = 1,
              .max = 500,
              .help = "lowest flight above the highest roof of a cluster"});
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

// A cluster's flying height, fixed for all its densification steps.
struct ClusterHeight {
  // Highest surface the network flies over: the highest modelled roof or
  // the caller's LiDAR top (the pipeline passes the third-highest
  // non-ground, non-noise return in the cluster's box: a new storey or a
  // mast is an error the model does not know), metres.
  double top_m = 0;
  double lowest_roof_m = 0;      // lowest modelled roof of the cluster
  double relative_height_m = 0;  // above top_m
  double flying_height_m = 0;    // absolute, scene vertical datum
  double gsd_m = 0;              // on the lowest roof
  // False when the minimum relative height above top_m already puts the
  // lowest roof beyond eq. (1)'s H_max: the network flies at the minimum
  // height (safety first) and the GSD bound is missed there.
  bool gsd_met = true;
};

struct ClusterNetwork {
  int cluster = -1;
  double overlap = 0.7;
  double relative_height_m = 0;  // above the cluster's highest roof
  double flying_height_m = 0;    // absolute, scene vertical datum
  double gsd_m = 0;              // on the lowest roof
  Eigen::Vector2d baseline = Eigen::Vector2d::Zero();  // x, y spacing
  int grid_size = 0;                  // viewpoints before removal
  std::vector<Viewpoint> viewpoints;  // kept
  std::vector<Viewpoint> removed;     // candidates for inclined-roof retention
  // Viewpoints the caller dropped from `viewpoints` because they cannot be
  // flown to (inside or under the inflated scene).
  int unflyable = 0;
};

// The automatic relative height (an addition to the paper, which sets it by
// hand, sec. 3: 40 m over small ROIs, 65 m over large ones), chosen once per
// cluster at the start overlap o0: fly as high as eq. (1) allows on the
// lowest roof, but low enough that on each axis the baseline at o0 is at
// most half the cluster's extent, so at least three stations line up
// across every ROI:
//   H = clamp(min(D_x f / (2 (1 - o0) s_w), D_y f / (2 (1 - o0) s_h)),
//             H_min, H_max - span),
// with D_x, D_y the cluster box's sides, s_w, s_h the sensor sides along
// image x (east at heading 0) and y, and span = top - lowest roof. Small
// ROIs get low, sharp networks whose images stay on them; large ones fly at
// the GSD limit. `data_top_m` is the highest non-ground LiDAR return in the
// cluster's box (-inf when unknown); the top is the higher of it and the
// highest modelled roof.
// InvalidArgument when the GSD cannot be met even over a flat roof at the
// minimum height (H_min > H_max), or for bad params.
absl::StatusOr<ClusterHeight> ChooseClusterHeight(
    const detect::RoiCluster& cluster, const CameraModel& camera,
    const NadirNetworkParams& params, double start_overlap, double data_top_m);

// The grid at `overlap` and the fixed `height`. InvalidArgument for bad
// params (overlap must be in [0.5, 0.95)).
absl::StatusOr<ClusterNetwork> PlanNadirNetwork(
    int cluster_index, const detect::RoiCluster& cluster,
    const std::vector<detect::Roi>& rois, const CameraModel& camera,
    const NadirNetworkParams& params, const ClusterHeight& height,
    double overlap);

}  // namespace vantage::viewpoints
