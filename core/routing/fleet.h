#pragma once

// Multi-UAV routing (mTSP / multi-depot VRP with range limits and sorties):
// the one code path that every job type producing viewpoints routes through.
// CONTRACT for issue 8: the types below are shared by the fleet solver, the
// flight-time / deconfliction code and the job pipelines. Change them only
// together.

#include <cstdint>
#include <limits>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/routing/cost_model.h"
#include "core/routing/ga_solver.h"

namespace vantage::routing {

// Seed 002 eq. 5 (total of all routes) or the makespan (longest drone).
enum class FleetObjective { kMinSum, kMinMax };

// How a drone's range limit acts: never exceeded (sorties are added when one
// battery cannot cover the work), or seed 002 eq. 6's penalty on the excess.
enum class RangeMode { kHard, kPenalty };

// Which metaheuristic searches: ours (default), seed 000 sec. 2.4's GA, or
// seed 003 sec. 3.3's ant colony (the baselines).
enum class FleetSolver { kDefault, kGa, kAco };

enum class FleetOutcome {
  kTrivial,         // nothing to search (no stops, or every plan is optimal)
  kIterationLimit,  // ran all max_iterations (reproducible for the seed)
  kTimeBudget,      // stopped by time_budget_s
};

// A fleet routing problem over nodes 0..cost.size()-1 of `cost`:
// nodes [0, depot_count) are takeoff sites (depots), the others are stops
// that are visited exactly once by exactly one drone.
struct FleetProblem {
  // Leg costs (symmetric; metres or seconds, the caller's choice). Not owned;
  // must outlive the solve. Per-stop service costs (hover, capture) are
  // expected folded into the legs as (s_i + s_j) / 2 so closed routes sum
  // them exactly.
  const CostModel* cost = nullptr;
  // What range limits are measured in (e.g. metres while `cost` is
  // seconds); null: the same as `cost`. Not owned.
  const CostModel* range_cost = nullptr;
  int depot_count = 1;
  // One entry per drone: the depot it takes off from (and returns to).
  std::vector<int> vehicle_depot;
  // One entry per drone: the limit of one sortie in range_cost units;
  // +inf for none (an empty vector: none for every drone).
  std::vector<double> vehicle_range;
  // False: a route ends at its last stop (no leg back to the depot); the
  // last sortie only, earlier sorties always return.
  bool return_to_depot = true;
  FleetObjective objective = FleetObjective::kMinSum;
  RangeMode range_mode = RangeMode::kHard;
  // Eq. 6 penalty weight per unit of excess (RangeMode::kPenalty): each
  // drone then flies one sortie, and range_penalty * excess is added to its
  // cost in the objective (to the sum for min_sum, to the drone's cost
  // before the maximum for min_max).
  double range_penalty = 1000.0;
  // At most this many sorties per drone (hard range mode).
  int max_sorties = 16;
  // Cost added to a drone's total per extra sortie (battery swap), cost
  // units.
  double sortie_overhead = 0.0;
  // Stops per drone (over all its sorties): mTSPLib's route-size bounds;
  // 0 / max: none. A drone may stay on the ground only when min_stops is 0.
  int min_stops_per_vehicle = 0;
  int max_stops_per_vehicle = std::numeric_limits<int>::max();
};

struct FleetOptions {
  FleetSolver solver = FleetSolver::kDefault;
  uint64_t seed = 1;
  double time_budget_s = 5.0;
  // 0: until the time budget ends. Otherwise the run stops after this many
  // iterations and is then reproducible for the seed on every machine.
  int64_t max_iterations = 0;
  // The GA baseline's own options (solver kGa); its seed, time budget and
  // generation limit come from the fields above.
  GaOptions ga;
};

// One sortie: the stops (node ids of the problem, never depots) in flying
// order, from the drone's depot and (unless it is the last sortie of an
// open route) back to it.
struct Sortie {
  std::vector<int> stops;
  double cost = 0;        // in FleetProblem::cost units, depot legs included
  double range_used = 0;  // in range_cost units
};

struct VehiclePlan {
  int depot = 0;
  std::vector<Sortie> sorties;  // empty: the drone stays on the ground
  // Sum of sortie costs plus sortie_overhead per extra sortie.
  double cost = 0;
};

struct FleetPlan {
  std::vector<VehiclePlan> vehicles;  // one per FleetProblem::vehicle_depot
  double total_cost = 0;              // sum over vehicles
  double max_cost = 0;                // makespan
  // Objective value including any eq. 6 penalty.
  double objective = 0;
  // Range excess summed over sorties (0 in hard mode).
  double range_excess = 0;
  double initial_objective = 0;  // after construction
  int64_t iterations = 0;
  FleetOutcome outcome = FleetOutcome::kTrivial;
  double solve_time_s = 0;
};

// Solves `problem`. Anytime: improves until the budget ends (reporting
// progress on stage "route"), or stops after max_iterations. Single drone,
// single sortie problems go to SolveTsp. InvalidArgument for inconsistent
// problems (also: a stop beyond a drone's range even on a sortie of its
// own in hard mode, naming the stop); Cancelled when cancelled.
absl::StatusOr<FleetPlan> SolveFleet(const FleetProblem& problem,
                                     const FleetOptions& options,
                                     const CancelToken& cancel,
                                     ProgressSink& progress);

}  // namespace vantage::routing
