#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/common/params.h"
#include "core/common/strings.h"
#include "core/routing/fleet.h"

namespace vantage::routing {

// The routing params every job that flies viewpoints shares (`route`,
// `repair`, later `reconstruct`): how many drones, from where, how far
// each may fly, what to minimise and how long to search. Coordinates in
// the planning CRS (the scene's, or the local UTM zone of a geographic
// scene), metres.
struct RoutingParams {
  int uav_count = 1;
  FleetObjective objective = FleetObjective::kMinMax;
  // None: each drone takes off below its first waypoint; one: every drone
  // takes off there; otherwise one per drone.
  std::vector<Eigen::Vector3d> takeoff;
  bool return_to_takeoff = true;
  // Range of one battery (sortie), metres: none (unlimited), one for every
  // drone, or one per drone.
  std::vector<double> range_m;
  RangeMode range_mode = RangeMode::kHard;
  // Seed 002 eq. 6: objective units (seconds) per metre beyond the range.
  double range_penalty = 1000.0;
  int max_sorties = 16;
  // Battery swap between sorties, seconds.
  double sortie_overhead_s = 120.0;
  FleetSolver solver = FleetSolver::kDefault;
  double time_budget_s = 5.0;
  uint64_t seed = 1;
  int64_t max_iterations = 0;

  static constexpr params::Choice<FleetObjective> kObjectiveChoices[] = {
      {"min_sum", FleetObjective::kMinSum},
      {"min_max", FleetObjective::kMinMax}};
  static constexpr params::Choice<RangeMode> kRangeModeChoices[] = {
      {"hard", RangeMode::kHard}, {"penalty", RangeMode::kPenalty}};
  static constexpr params::Choice<FleetSolver> kSolverChoices[] = {
      {"default", FleetSolver::kDefault},
      {"ga", FleetSolver::kGa},
      {"aco", FleetSolver::kAco}};

  template <typename V>
  void VisitParams(V& v) {
    v.Int("uav_count", uav_count,
          {.min = 1, .max = 64, .help = "drones that share the work"});
    params::VisitEnum(
        v, "objective", objective, kObjectiveChoices,
        {.help = "min_sum: total flight time of all drones (seed 002 eq. 5); "
                 "min_max: the longest drone's flight time (makespan)"});
    v.Vec3List("takeoff", takeoff,
               {.unit = "m",
                .min = -1e8,
                .max = 1e8,
                .help = "takeoff (home) sites in the scene CRS: one for "
                        "every drone or one per drone; none: below each "
                        "drone's first waypoint"});
    v.Bool("return_to_takeoff", return_to_takeoff,
           {.help = "fly back to takeoff after the last waypoint"});
    v.DoubleList("range_m", range_m,
                 {.unit = "m",
                  .min = 0,
                  .max = 1e7,
                  .min_exclusive = true,
                  .help = "flight length of one battery: one for every "
                          "drone or one per drone; none: unlimited"});
    params::VisitEnum(
        v, "range_mode", range_mode, kRangeModeChoices,
        {.help = "hard: never beyond range (extra sorties back to takeoff); "
                 "penalty: seed 002 eq. 6 penalty on the excess"});
    v.Double("range_penalty", range_penalty,
             {.unit = "s/m",
              .min = 0,
              .max = 1e9,
              .help = "penalty mode: objective seconds per metre of excess"});
    v.Int("max_sorties", max_sorties,
          {.min = 1, .max = 100, .help = "sorties (batteries) per drone"});
    v.Double("sortie_overhead_s", sortie_overhead_s,
             {.unit = "s",
              .min = 0,
              .max = 86400,
              .help = "battery swap time between two sorties"});
    params::VisitEnum(v, "solver", solver, kSolverChoices,
                      {.help = "default (iterated local search with "
                               "Or-opt/LK moves and multi-route LNS), ga "
                               "(seed 000 sec. 2.4) or aco (seed 003 sec. "
                               "3.3)"});
    v.Double("time_budget_s", time_budget_s,
             {.unit = "s",
              .min = 0,
              .max = 3600,
              .min_exclusive = true,
              .help = "wall-clock budget of the route solver; it improves "
                      "the routes until the budget ends"});
    v.Uint64("seed", seed,
             {.help = "seeds the solver: same seed and iteration limit give "
                      "the same routes"});
    v.Int64("max_iterations", max_iterations,
            {.min = 0,
             .max = 1e9,
             .help = "stop after this many solver iterations (reproducible); "
                     "0: run until the time budget ends"});
  }

  void CheckCrossFields(params::ValidateVisitor& v) const {
    const auto per_drone = [&](size_t n) {
      return n == 0 || n == 1 || n == static_cast<size_t>(uav_count);
    };
    if (!per_drone(takeoff.size())) {
      v.Fail("takeoff", StrCat("gives ", takeoff.size(),
                               " sites; give none, one, or one per drone (",
                               uav_count, ")"));
    }
    if (!per_drone(range_m.size())) {
      v.Fail("range_m", StrCat("gives ", range_m.size(),
                               " ranges; give none, one, or one per drone (",
                               uav_count, ")"));
    }
  }

  // The takeoff site of drone k, if any.
  const Eigen::Vector3d* TakeoffOf(int k) const {
    if (takeoff.empty()) return nullptr;
    return &takeoff[takeoff.size() == 1 ? 0 : static_cast<size_t>(k)];
  }
  // The range of drone k, +inf without one.
  double RangeOf(int k) const {
    if (range_m.empty()) return std::numeric_limits<double>::infinity();
    return range_m[range_m.size() == 1 ? 0 : static_cast<size_t>(k)];
  }
};

}  // namespace vantage::routing
