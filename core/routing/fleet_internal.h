#pragma once

// Internals of SolveFleet (core/routing/fleet.h), shared by fleet.cc (checks,
// construction, baselines), fleet_split.cc (giant-tour split) and
// fleet_search.cc (the ruin-and-recreate search). Not a public API: only the
// fleet solver and its tests include it.

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/routing/cost_model.h"
#include "core/routing/fleet.h"

namespace vantage::routing::fleet_internal {

// Leg costs of a CostModel, cached as a dense matrix when it is small enough
// (the search evaluates millions of legs; a virtual call each is the
// bottleneck otherwise). Borrows `model`, which must outlive it; copies
// share the matrix.
class Legs {
 public:
  static constexpr int kMaxDense = 3000;  // 72 MB of doubles at most
  // A set `cancel` stops the fill early (the Legs are then incomplete).
  explicit Legs(const CostModel& model, const CancelToken* cancel = nullptr);
  double operator()(int i, int j) const {
    return dense_ == nullptr ? model_->Cost(i, j)
                             : (*dense_)[static_cast<size_t>(i) * n_ + j];
  }

 private:
  const CostModel* model_;
  size_t n_;
  std::shared_ptr<const std::vector<double>> dense_;
};

// A validated problem with its cached legs. Stops are the nodes
// [depot_count, n).
struct Instance {
  const FleetProblem* p = nullptr;
  Legs cost;
  Legs range;
  bool same_range = true;  // range_cost is cost (range deltas = cost deltas)
  int n = 0;
  int vehicles = 0;
  int stop_count = 0;
  bool hard = true;
  int max_sorties = 1;  // 1 in penalty mode (seed eq. 6 prices one route)
  bool min_max = false;
  double penalty = 0;  // per unit excess, penalty mode only
  // The kNearInsert cheapest other stops of every stop (empty for depots),
  // ascending: the first kNear drive the moves inside long sorties, all of
  // them the insertion positions on large instances.
  static constexpr int kNear = 10;
  static constexpr int kNearInsert = 30;
  // Above this many stops insertion only tries positions next to a stop's
  // neighbours and the depot ends (granular insertion).
  static constexpr int kGranular = 200;
  std::vector<std::vector<int>> near;
  Instance(const FleetProblem& problem, const CostModel& c, const CostModel& r,
           const CancelToken* cancel = nullptr);
  double Limit(int v) const {
    return p->vehicle_range.empty() ? kInf : p->vehicle_range[v];
  }
  int Depot(int v) const { return p->vehicle_depot[v]; }
  static constexpr double kInf = std::numeric_limits<double>::infinity();
};

struct SortieState {
  std::vector<int> stops;
  double cost = 0;
  double range = 0;
};

struct VehicleState {
  std::vector<SortieState> sorties;  // none empty; the last is the open one
  int count = 0;                     // stops over all sorties
  double cost = 0;                   // sorties + overhead per extra sortie
  double excess = 0;                 // range excess (penalty mode)
  // cost plus the eq. 6 penalty: what the objective sums or maximises.
  double Score(const Instance& in) const { return cost + in.penalty * excess; }
};

struct Solution {
  std::vector<VehicleState> v;
};

// The last sortie of a drone is open when routes do not return to the
// depot.
inline bool IsOpen(const Instance& in, const VehicleState& v, size_t s) {
  return !in.p->return_to_depot && s + 1 == v.sorties.size();
}

// Cost and range of one sortie from `depot` (and back unless `open`).
void EvaluateSortie(const Instance& in, int depot, bool open, SortieState* s);
// Recomputes every sortie and the vehicle totals; drops empty sorties.
void EvaluateVehicle(const Instance& in, int v, VehicleState* vs);

// (makespan, total) for min_max, (total, 0) for min_sum; scores include the
// eq. 6 penalty.
struct Value {
  double primary = 0;
  double secondary = 0;
};
Value Evaluate(const Instance& in, const Solution& s);
// Lexicographic with a relative tolerance (float noise is not progress).
bool Better(const Value& a, const Value& b);
// The scalar the annealing acceptance compares: the primary value, with the
// total as a small tie-breaker for min_max so that the search prefers slack
// in the routes that are not the longest.
double Scalar(const Instance& in, const Value& v);

// Range feasibility of the whole solution (hard mode) and the route-size
// bounds; the checks the search keeps invariant.
bool Feasible(const Instance& in, const Solution& s);

// Prins' split of a giant tour `order` (stop ids) into contiguous pieces, one
// per drone in index order, each drone's piece cut greedily into sorties that
// respect its range: exact dynamic programme over the cut points for min_sum
// (sum) and min_max (bottleneck: min over cuts of the max drone score),
// respecting the route-size bounds. NotFound when no split is feasible.
absl::StatusOr<Solution> SplitGiantTour(const Instance& in,
                                        const std::vector<int>& order);

// Inserts `stops` into `sol` one by one, in the given order, at the cheapest
// feasible position (the recreate step of the search; min_max ranks a
// position first by how much it raises the makespan). Each candidate position
// is skipped with probability `blink` (SISR's blinks). Stops go to drones
// below min_stops_per_vehicle once the remaining stops are just enough to
// fill them. False when a stop has no feasible position. Marks the drones
// that received a stop in `touched` (size vehicles) when not null.
bool GreedyInsert(const Instance& in, const std::vector<int>& stops,
                  double blink, std::mt19937_64* rng, Solution* sol,
                  std::vector<char>* touched = nullptr);

// 2-opt and Or-opt (segments of 1-3, both orientations) inside one sortie
// until no improving move is left; keeps the range feasible in hard mode.
// Long sorties start from the stops flagged in `active` (indexed by node;
// null: all), the ones whose legs changed.
void ImproveSortie(const Instance& in, int v, size_t s, VehicleState* vs,
                   const std::vector<char>* active = nullptr);

// Merges sorties of one drone while the range allows (never longer by the
// triangle inequality, and saves the overhead).
void MergeSorties(const Instance& in, Solution* sol);

struct SearchResult {
  Solution best;
  int64_t iterations = 0;
  FleetOutcome outcome = FleetOutcome::kIterationLimit;
};

// Ruin-and-recreate with simulated annealing (Christiaens & Vanden Berghe
// 2020, "Slack induction by string removals for vehicle routing problems":
// string removals around a seed stop, greedy insertion with blinks), plus
// 2-opt / Or-opt inside every sortie it changed, starting from `start`
// (feasible). Runs for `budget_s` seconds or `max_iterations` (0: none),
// whichever ends first. Cancelled when cancelled.
absl::StatusOr<SearchResult> Search(const Instance& in, Solution start,
                                    uint64_t seed, int64_t max_iterations,
                                    double budget_s, const CancelToken& cancel,
                                    ProgressSink& progress);

// Re-solves every sortie of `sol` with more than a few stops as a TSP
// (SolveTsp on the sortie's nodes; an open sortie through a zero-cost dummy
// node) and keeps the new order when it is shorter and within range.
// `budget_s` is shared by the sorties by size; `max_iterations` > 0 (TSP
// rounds per sortie) makes it reproducible. Cancelled when cancelled.
absl::Status PolishSorties(const Instance& in, double budget_s,
                           int64_t max_iterations, uint64_t seed,
                           const CancelToken& cancel, Solution* sol);

// Builds the plan the caller sees from a solution.
FleetPlan ToPlan(const Instance& in, const Solution& s);

}  // namespace vantage::routing::fleet_internal
