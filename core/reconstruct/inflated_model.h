#pragma once

// A true 3D obstacle for routing around a target model (unlike repair's
// 2.5D raster, a drone may fly under an overhang or into a courtyard): the
// model's surface voxelised at `cell_m`, dilated by a ball of radius
// `clearance_m` (exact Euclidean distance transform on the voxel grid),
// and the boundary faces of the occupied voxels meshed for Embree, so
// legs can be tested and detoured by routing::ObstacleAwareCost
// (the legs of paper 002 sec. 2.3 that avoid obstacles).
//
// Exactly: a voxel is solid when its box comes closer than clearance_m to
// the box of a voxel the surface passes through (a conservative
// triangle-box test), computed as a separable squared distance transform
// (Felzenszwalb-Huttenlocher) slice by slice. So every point closer than
// the clearance to the model is Inside, and no solid voxel is farther than
// the clearance plus two cell diagonals. Voxels the outside cannot reach
// (a closed building's interior) are solid too. Memory: two bits per voxel
// plus O(surface voxels + one slice); time O(voxels + triangle boxes).
//
// A spread-out target (a city's buildings hundreds of metres apart) gets
// one such grid per cluster: the model's connected pieces whose boxes,
// grown by the clearance plus two cells, overlap or touch, transitively.
// The voxels (and max_voxels) are the sum over the clusters' grids, the
// boundary faces of all clusters form one Embree scene, and a target of
// one cluster gets exactly the single grid over its bounding box.
//
// Frame: the model's CRS, metres. Thread safety: const methods are safe to
// call concurrently.

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/geometry/mesh.h"
#include "core/visibility/ray_caster.h"

namespace vantage::reconstruct {

struct InflatedModelParams {
  double clearance_m = 5.0;
  double cell_m = 0.5;
  // ResourceExhausted rather than a grid of more voxels.
  int64_t max_voxels = 400'000'000;
};

class InflatedModel {
 public:
  // InvalidArgument for an empty mesh or bad params; ResourceExhausted
  // when the clusters' grids together exceed max_voxels, naming a cell size
  // that would fit; Cancelled.
  static absl::StatusOr<std::unique_ptr<InflatedModel>> Build(
      const geometry::TriangleMesh& model, const InflatedModelParams& params,
      const CancelToken& cancel);

  // The dilated voxels' boundary as an Embree scene (not owned by the
  // caller; lives as long as this object).
  const visibility::RayCaster& caster() const;
  // Whether `p` lies in a dilated voxel (closer to the model than about
  // the clearance): a waypoint there cannot be flown to.
  bool Inside(const Eigen::Vector3d& p) const;

  int64_t voxel_count() const;     // occupied after dilation, all clusters
  int64_t triangle_count() const;  // of the boundary mesh
  int cluster_count() const;       // grids, >= 1

  ~InflatedModel();

 private:
  struct Impl;
  explicit InflatedModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::reconstruct
