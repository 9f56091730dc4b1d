#pragma once

// An obstacle scene for routing from any scene a job is given: a point
// cloud, a city model or a mesh becomes a max-height raster (a 2.5D
// surface: nothing can be flown under an overhang), dilated exactly by the
// safety distance (height_field.h) and meshed for Embree, so legs can be
// tested and detoured (core/routing/obstacle_cost.h). Also answers "where
// is the ground below this point" for drone homes without a takeoff param.
//
// Frame: the planning CRS, metres. Thread safety: const methods are safe
// to call concurrently.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/geometry/mesh.h"
#include "core/repair/height_field.h"
#include "core/visibility/ray_caster.h"

namespace vantage::repair {

struct ObstacleSceneParams {
  double safety_distance_m = 5.0;  // kept from every surface
  double cell_m = 1.0;             // raster cell
};

struct ObstacleScene {
  // The scene dilated by the safety distance.
  std::unique_ptr<visibility::RayCaster> inflated;
  // The undilated max-height raster (every cell filled).
  HeightField surface;
  int64_t inflated_triangles = 0;

  // Ground positions within `radius_m` of (x, y), nearest first: cell
  // centres within 1 m of the lowest surface there (the ground beside a
  // building when (x, y) is above its roof), at most `max_count`. Empty
  // outside the raster.
  std::vector<Eigen::Vector3d> GroundNear(double x, double y,
                                          double radius_m = 50.0,
                                          size_t max_count = 256) const;
};

// How the raster's empty cells are filled.
enum class GapFill {
  kHighest,  // point clouds: a gap may be a dark roof (repair's rule)
  kLowest,   // models and meshes: what is not modelled is the ground
};

// InvalidArgument for no points or bad params; Cancelled.
absl::StatusOr<ObstacleScene> BuildObstacleScene(
    std::span<const Eigen::Vector3d> points, GapFill fill,
    const ObstacleSceneParams& params, const CancelToken& cancel);

// Points on every triangle of `mesh` at most `spacing_m` apart (a
// barycentric grid per triangle, vertices included): deterministic, for
// rasterising a model. InvalidArgument for a non-positive spacing or more
// than `max_points` points.
absl::StatusOr<std::vector<Eigen::Vector3d>> SampleMeshSurface(
    const geometry::TriangleMesh& mesh, double spacing_m,
    size_t max_points = 200'000'000);

}  // namespace vantage::repair
