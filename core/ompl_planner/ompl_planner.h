#pragma once

// Free-space path planning with OMPL (RRT* in R^3), the alternative to the
// ray-scanning detour of paper 000 section 2.5: states are valid when
// nothing of the inflated scene is above them (so never inside a building
// or under a canopy), motions when Embree finds the straight segment clear.
// OMPL stays in ompl_planner.cc.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/visibility/ray_caster.h"

namespace vantage::ompl_planner {

enum class PlanOutcome {
  kExact,
  kApproximate,
  kTimeout,
  kInfeasible,
  kCancelled
};

struct OmplPath {
  PlanOutcome outcome = PlanOutcome::kInfeasible;
  std::vector<Eigen::Vector3d> points;  // a, ..., b (exact solutions only)
  double length_m = 0;
  double solve_time_s = 0;
};

struct OmplParams {
  double time_budget_s = 2.0;
  // The search box: the a-b box grown by this margin, metres (z from the
  // lower end's height, not below it).
  double margin_m = 60.0;
  double max_altitude_m = 300.0;
  uint64_t seed = 1;
};

// Shortest path from a to b (RRT* with the path simplifier). kExact when it
// reaches b with every motion clear; anything else is not flyable.
absl::StatusOr<OmplPath> PlanClearPath(const visibility::RayCaster& inflated,
                                       const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b,
                                       const OmplParams& params,
                                       const CancelToken& cancel);

}  // namespace vantage::ompl_planner
