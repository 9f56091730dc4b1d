#pragma once

// Local nadir camera networks over ROI clusters, paper 000 section 2.2:
// a grid of viewpoints in the cluster's bounding box extended by one
// baseline, the baselines from the image overlap (end-lap = side-lap), the
// relative height bounded by eq. (1), and viewpoints far from the ROIs
// removed (those that see a steep roof are restored by
// RetainInclinedRoofViewpoints, inclined_roofs.h).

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
};

// The automatic relative height (an addition to the paper, which sets it by
// hand): fly as high as eq. (1) allows on the lowest roof, but low enough
// that the shorter baseline is at most half the cluster's shorter extent D,
// so at least three stations line up across every ROI:
//   H = clamp(D * f / (2 (1 - overlap) s_short), H_min, H_max - roof span),
// with s_short the shorter sensor side. Small ROIs get low, sharp networks
// whose images stay on them; large ones fly at the GSD limit.
double AutoRelativeHeight(const detect::RoiCluster& cluster,
                          const CameraModel& camera,
                          const NadirNetworkParams& params, double overlap);

// InvalidArgument when the GSD cannot be met above the minimum height, or
// for bad params (overlap must be in [0.5, 0.95)).
absl::StatusOr<ClusterNetwork> PlanNadirNetwork(
    int cluster_index, const detect::RoiCluster& cluster,
    const std::vector<detect::Roi>& rois, const CameraModel& camera,
    const NadirNetworkParams& params, double overlap);

}  // namespace vantage::viewpoints
