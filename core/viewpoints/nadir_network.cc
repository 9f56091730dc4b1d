#include "core/viewpoints/nadir_network.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/strings.h"

namespace vantage::viewpoints {

namespace {

double PlanDistanceToRois(const Eigen::Vector2d& p, const detect::RoiCluster& c,
                          const std::vector<detect::Roi>& rois) {
  const std::vector<geometry::Ring2> point = {
      {p, p + Eigen::Vector2d(1e-6, 0), p + Eigen::Vector2d(0, 1e-6)}};
  double best = std::numeric_limits<double>::infinity();
  for (const int m : c.members) {
    const detect::Roi& r = rois[static_cast<size_t>(m)];
    best = std::min(
        best, detect::RingsDistance(
                  r.buffered_polygon.empty() ? r.polygon : r.buffered_polygon,
                  point));
  }
  return best;
}

}  // namespace

absl::StatusOr<ClusterHeight> ChooseClusterHeight(
    const detect::RoiCluster& cluster, const CameraModel& camera,
    const NadirNetworkParams& params, double start_overlap, double data_top_m) {
  if (absl::Status s = camera.Validate(); !s.ok()) return s;
  if (absl::Status s = params.Validate(); !s.ok()) return s;
  if (!(start_overlap >= 0.5 && start_overlap < 0.95))
    return absl::InvalidArgumentError("overlap must be in [0.5, 0.95)");
  if (cluster.members.empty())
    return absl::InvalidArgumentError("empty cluster");
  const double h_max = camera.MaxHeightForGsd(params.gsd_m);
  if (params.min_relative_height_m > h_max) {
    return absl::InvalidArgumentError(
        StrCat("GSD ", params.gsd_m, " m needs the camera within ", h_max,
               " m of the roof (eq. 1), below the minimum relative height ",
               params.min_relative_height_m, " m"));
  }
  ClusterHeight h;
  h.lowest_roof_m = cluster.min_roof_height_m;
  h.top_m = std::max(cluster.max_roof_height_m, data_top_m);
  const double span = h.top_m - h.lowest_roof_m;
  // Each axis with its own sensor side (image x is east at heading 0): the
  // baseline along x is H s_w (1 - o0) / f, along y H s_h (1 - o0) / f;
  // both at most half the cluster's extent on that axis.
  const double k = camera.focal_length_m / (2.0 * (1.0 - start_overlap));
  const double h_fit = std::min(
      (cluster.max.x() - cluster.min.x()) * k / camera.SensorWidthM(),
      (cluster.max.y() - cluster.min.y()) * k / camera.SensorHeightM());
  h.relative_height_m =
      std::clamp(h_fit, params.min_relative_height_m,
                 std::max(params.min_relative_height_m, h_max - span));
  h.flying_height_m = h.top_m + h.relative_height_m;
  h.gsd_m = camera.GsdAt(h.relative_height_m + span);
  h.gsd_met = h.gsd_m <= params.gsd_m * (1 + 1e-12);
  return h;
}

absl::StatusOr<ClusterNetwork> PlanNadirNetwork(
    int cluster_index, const detect::RoiCluster& cluster,
    const std::vector<detect::Roi>& rois, const CameraModel& camera,
    const NadirNetworkParams& params, const ClusterHeight& height,
    double overlap) {
  if (absl::Status s = camera.Validate(); !s.ok()) return s;
  if (!(overlap >= 0.5 && overlap < 0.95))
    return absl::InvalidArgumentError("overlap must be in [0.5, 0.95)");
  if (absl::Status s = params.Validate(); !s.ok()) return s;
  if (cluster.members.empty())
    return absl::InvalidArgumentError("empty cluster");
  if (!(height.relative_height_m > 0))
    return absl::InvalidArgumentError("relative height must be > 0");
  ClusterNetwork net;
  net.cluster = cluster_index;
  net.overlap = overlap;
  net.relative_height_m = height.relative_height_m;
  net.flying_height_m = height.flying_height_m;
  net.gsd_m = height.gsd_m;
  const Eigen::Vector2d fp = camera.FootprintAt(net.relative_height_m);
  net.baseline = fp * (1.0 - overlap);
  // Grid over the cluster box extended by one baseline, centred on it.
  const Eigen::Vector2d lo = cluster.min - net.baseline;
  const Eigen::Vector2d hi = cluster.max + net.baseline;
  const Eigen::Vector2d center = 0.5 * (lo + hi);
  const int nx =
      static_cast<int>(std::ceil((hi.x() - lo.x()) / net.baseline.x())) + 1;
  const int ny =
      static_cast<int>(std::ceil((hi.y() - lo.y()) / net.baseline.y())) + 1;
  if (static_cast<int64_t>(nx) * ny > 200000) {
    return absl::InvalidArgumentError(
        StrCat("cluster needs ", nx, " x ", ny, " viewpoints; raise the GSD"));
  }
  const double keep =
      params.keep_range_m > 0 ? params.keep_range_m : net.baseline.minCoeff();
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      Viewpoint v;
      v.position = {center.x() + (i - 0.5 * (nx - 1)) * net.baseline.x(),
                    center.y() + (j - 0.5 * (ny - 1)) * net.baseline.y(),
                    net.flying_height_m};
      v.cluster = cluster_index;
      ++net.grid_size;
      if (PlanDistanceToRois(v.position.head<2>(), cluster, rois) <= keep) {
        net.viewpoints.push_back(v);
      } else {
        net.removed.push_back(v);
      }
    }
  }
  return net;
}

}  // namespace vantage::viewpoints
