#pragma once

// ROI clustering, paper 000 section 2.1 (end): ROIs close to each other in
// plan are observed by one local camera network; a cluster whose roof
// heights differ too much is split again so that one flying height keeps
// the image scale (GSD) of all its ROIs.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/params.h"
#include "core/detect/error_detection.h"

namespace vantage::detect {

struct ClusterParams {
  // ROIs whose buffered outlines are closer than this in plan are merged,
  // metres.
  double merge_distance_m = 10.0;
  // Largest roof-height span inside one cluster (lowest to highest roof
  // point of its ROIs), metres.
  double max_height_difference_m = 5.0;

  template <typename V>
  void VisitParams(V& v) {
    v.Double(
        "merge_distance_m", merge_distance_m,
        {.unit = "m",
         .min = 0,
         .max = 1000,
         .help = "cluster ROIs whose buffered outlines are closer than this"});
    v.Double("max_height_difference_m", max_height_difference_m,
             {.unit = "m",
              .min = 0,
              .max = 500,
              .help = "split clusters whose roof heights span more"});
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

struct RoiCluster {
  std::vector<int> members;  // indices into the ROI list, ascending
  // Plan box of the members' buffered outlines, scene CRS.
  Eigen::Vector2d min = Eigen::Vector2d::Zero();
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  double min_roof_height_m = 0;
  double max_roof_height_m = 0;
  double area_m2 = 0;  // detected ROI area
};

// Plan distance between two sets of rings (0 when they overlap), metres.
double RingsDistance(const std::vector<geometry::Ring2>& a,
                     const std::vector<geometry::Ring2>& b);

// Single-linkage clustering of ROIs by plan distance of their buffered
// outlines, linking only ROIs whose roof heights (each ROI's own min..max
// span) together span at most max_height_difference_m; a cluster that
// still spans more (through a chain) is split until none does. Deterministic:
// clusters are ordered by their smallest member index.
absl::StatusOr<std::vector<RoiCluster>> ClusterRois(
    const std::vector<Roi>& rois, const ClusterParams& params);

}  // namespace vantage::detect
