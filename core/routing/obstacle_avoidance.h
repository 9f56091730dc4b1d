#pragma once

// Obstacle avoidance by ray casting, paper 000 section 2.5. A leg A -> B
// that hits the inflated scene is replaced by a detour found by three ray
// scans from A towards B - raising the elevation, turning clockwise,
// turning counter-clockwise - each stopping at the first ray that misses;
// the last hit, pushed off the surface along its normal, is a boundary
// point, from which the scans repeat towards B. The candidates form a tree;
// the shortest clear path wins (searched best-first instead of the paper's
// exhaustive tree, with the straight distance to B as a lower bound). Finally
// the path is string-pulled (each point joined to the farthest later one it
// sees), an addition to the paper that only ever shortens it.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/visibility/ray_caster.h"

namespace vantage::routing {

struct DetourParams {
  double angle_step_rad = 0.03490658503988659;  // 2 deg
  double max_angle_rad = 1.4835298641951802;    // 85 deg
  // Boundary points are moved this far off the inflated surface, metres.
  double boundary_offset_m = 1.0;
  int max_depth = 6;
  int max_nodes = 4000;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("detour_angle_step_deg", angle_step_rad,
             {.unit = "deg",
              .scale = params::kDegToRad,
              .min = 0.1,
              .max = 30,
              .help = "rotation step of the ray scan around a blocked leg"});
    v.Double("detour_max_angle_deg", max_angle_rad,
             {.unit = "deg",
              .scale = params::kDegToRad,
              .min = 10,
              .max = 89,
              .help = "largest scan angle off the blocked leg"});
    v.Double("detour_boundary_offset_m", boundary_offset_m,
             {.unit = "m",
              .min = 0.01,
              .max = 20,
              .help = "detour points are moved this far off the inflated "
                      "surface"});
    v.Int("detour_max_depth", max_depth,
          {.min = 1, .max = 20, .help = "detour points per leg, at most"});
    v.Int("detour_max_nodes", max_nodes,
          {.min = 10,
           .max = 1000000,
           .help = "boundary points explored per leg, at most"});
  }
};

enum class DetourOutcome {
  kClear,       // the straight leg is free
  kDetoured,    // replaced by a clear detour
  kInfeasible,  // no clear detour found within the limits
};

struct Detour {
  DetourOutcome outcome = DetourOutcome::kClear;
  std::vector<Eigen::Vector3d> points;  // A, ..., B
  double length_m = 0;
  int nodes = 0;  // boundary points explored
};

// `inflated` is the scene dilated by the safety distance.
absl::StatusOr<Detour> FindDetour(const visibility::RayCaster& inflated,
                                  const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b,
                                  const DetourParams& params,
                                  const CancelToken& cancel);

struct AvoidanceReport {
  int legs = 0;
  int colliding_legs = 0;
  int infeasible_legs = 0;
  double added_length_m = 0;
};

// Makes every leg of `path` clear; the result keeps every point of `path`
// (in order) with detour points inserted. A leg without a detour stays as
// it is and is counted in infeasible_legs (callers must not fly it).
absl::StatusOr<std::vector<Eigen::Vector3d>> AvoidObstacles(
    const visibility::RayCaster& inflated,
    const std::vector<Eigen::Vector3d>& path, const DetourParams& params,
    const CancelToken& cancel, AvoidanceReport* report);

// Pushes every vertex along its area-weighted normal by `distance` metres
// (paper 000: the dilation step before the second Poisson reconstruction).
std::vector<Eigen::Vector3d> OffsetVertices(
    const geometry::TriangleMesh& mesh, double distance,
    std::vector<Eigen::Vector3d>* normals);

}  // namespace vantage::routing
