#pragma once

// Unit normals of LiDAR points by a plane fit to each point's k nearest
// neighbours (3D Euclidean, the point itself included: what
// pcl::NormalEstimation with setKSearch(k) computes), found in the plan
// raster the DSM is built from instead of a kd-tree over every return,
// and computed only for the points a caller asks about (the inclined-roof
// cells of paper 000 sec. 2.2 need the roof points of the clusters, a
// small fraction of the cloud).
//
// Orientation: up (+z), since airborne LiDAR sees surfaces from above;
// near-vertical normals (|n_z| <= 0.5, walls) point towards the lower side
// of the scene's height field `wall_probe_m` away on either side (the roof
// behind a wall is inside, the street in front of it lower); that height
// field is the max z of the points in 1 m columns, empty columns lowest
// (the rule of pcl_adapter::EstimateNormals, so both orient alike). A point
// whose neighbourhood is degenerate (fewer than 3 neighbours, all collinear)
// gets (0, 0, 1).
//
// Ownership: holds a pointer to the cloud's positions, which must outlive
// it. Thread safety: immutable after
// construction; At() may be called from many threads.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/repair/height_field.h"

namespace vantage::repair {

class PointNormals {
 public:
  // Buckets the points with use[i] (all if `use` is empty) into the cells
  // of `grid` (the DSM's raster; only its geometry is used) for the
  // neighbour search. InvalidArgument for k < 3 or an empty grid;
  // Cancelled.
  static absl::StatusOr<PointNormals> Create(
      const std::vector<Eigen::Vector3d>& points, const std::vector<bool>& use,
      const HeightField& grid, int k, double wall_probe_m,
      const CancelToken& cancel = NeverCancelled());

  // The normal of points[i] (any i < points.size(), bucketed or not).
  Eigen::Vector3d At(size_t i) const;

  PointNormals() = default;

 private:
  const std::vector<Eigen::Vector3d>* points_ = nullptr;
  HeightField grid_;  // bucket geometry (no heights)
  HeightField top_;   // 1 m max-z columns for wall orientation
  int k_ = 12;
  double wall_probe_m_ = 2.0;
  std::vector<uint32_t> start_;  // CSR over surface_ cells
  std::vector<uint32_t> ids_;
};

}  // namespace vantage::repair
