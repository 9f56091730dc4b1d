#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/common/progress.h"
#include "core/routing/cost_model.h"

namespace vantage::routing {

// Options of the single-vehicle TSP solver. Defaults suit interactive use.
struct TspOptions {
  // Seeds every random choice; with the same seed, cost model and
  // max_iterations, a run that stops on the iteration limit returns the same
  // tour on every machine.
  uint64_t seed = 1;
  // Wall-clock budget, seconds (> 0). The solver is anytime: it improves
  // the tour until the budget is spent, unless max_iterations ends it first.
  double time_budget_s = 5.0;
  // Perturbation (kick) rounds of the iterated local search; 0: no limit,
  // the run ends on time_budget_s. With a limit the run is reproducible
  // (same seed -> same tour, independent of machine speed) as long as the
  // limit is reached before the budget; a budget that cuts it first ends it
  // early with outcome kTimeBudget.
  int64_t max_iterations = 0;
  // Candidate neighbours per stop for every move (CandidateLists). Measured
  // with tsplib_gap (10 s): 5 reached fl3795 0.72 % / pr1002 0.52 %, 8 gave
  // 2.97 % / 0.59 % (more candidates, fewer kick rounds).
  int neighbours = 5;
  // Optional coordinates of the stops (not owned; must outlive the solve;
  // size n), metres or any unit: when set, every stop also gets its nearest
  // stops per xy quadrant as candidates (Helsgaun 2000, sec. 5.3), which
  // links clusters on clustered instances (fl3795: 6.8 % -> 2.1 %). When
  // null and `cost` is an EuclideanCost, its points are used. Not a job
  // param.
  const std::vector<Eigen::Vector3d>* coordinates = nullptr;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("time_budget_s", time_budget_s,
             {.unit = "s",
              .min = 0,
              .max = 3600,
              .min_exclusive = true,
              .help = "wall-clock budget of the route solver"});
    v.Uint64("seed", seed,
             {.help = "seeds the solver: same seed and iteration limit give "
                      "the same route"});
    v.Int64("max_iterations", max_iterations,
            {.min = 0,
             .max = 1e9,
             .help = "perturbation rounds of the route solver; 0: until "
                     "time_budget_s (a limit makes the route reproducible)"});
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    if (neighbours < 1) v.Fail("neighbours", "must be >= 1");
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

// How a solve ended. The tour is valid in every case.
enum class TspOutcome {
  kTrivial,         // n <= 3: every tour is optimal
  kIterationLimit,  // ran all max_iterations (reproducible)
  kTimeBudget,      // stopped by time_budget_s
};

struct TspSolution {
  // Closed tour: a permutation of 0..n-1 starting with 0.
  std::vector<int> tour;
  double length = 0;          // closed-tour cost
  double initial_length = 0;  // after nearest-neighbour construction
  int64_t iterations = 0;
  TspOutcome outcome = TspOutcome::kTrivial;
  double solve_time_s = 0;
};

// Solves the symmetric TSP on `cost` (n >= 1, n <= kMaxTspStops), closed
// tour, any cost unit. n <= 3: trivial; n <= 8: exhaustive search (outcome
// kIterationLimit, 0 iterations). Otherwise: candidate lists (alpha-nearness
// + nearest, CandidateLists), nearest-neighbour construction, then local
// search with 2-opt, Or-opt, Or-3opt and a Lin-Kernighan-style move
// (TourLocalSearch), then an anytime iterated local search that kicks the
// tour with a segment-local double bridge, re-optimises around the kick and
// keeps the result when it is not longer (Johnson & McGeoch's ILS scheme),
// until max_iterations rounds or time_budget_s.
//
// Reports stages "construct" and "improve" (fraction = elapsed / budget, or
// rounds / max_iterations when that is larger) to `progress`. Returns
// Cancelled when `cancel` is set (polled every round and every 64 stops of a
// descent: milliseconds), InvalidArgument for bad options or sizes.
// Thread safety: reentrant; `cost` is only read.
absl::StatusOr<TspSolution> SolveTsp(const CostModel& cost,
                                     const TspOptions& options,
                                     const CancelToken& cancel,
                                     ProgressSink& progress);

inline constexpr int kMaxTspStops = 20000;

// Building blocks, public for tests and baselines.

// The solution for n <= 3 stops, where every tour is optimal: 0, 1, 2.
TspSolution TrivialTsp(const CostModel& cost);

// The k cheapest other stops of every stop, ascending by cost.
std::vector<std::vector<int>> NearestNeighbourLists(const CostModel& cost,
                                                    int k);

// The k candidates of every stop with the smallest alpha-nearness
// (Helsgaun 2000, sec. 4.1: alpha(i, j) = c(i, j) minus the longest edge on
// the minimum-spanning-tree path from i to j; tree edges have alpha 0), ties
// by cost; ascending by alpha. O(n^2) cost evaluations, O(n) memory per row.
std::vector<std::vector<int>> AlphaNearnessLists(const CostModel& cost, int k);

// The `per_quadrant` stops nearest by cost in each of the four xy quadrants
// around every stop (ties and coincident stops: quadrant 0), ascending by
// cost. `points` must have cost.size() entries.
std::vector<std::vector<int>> QuadrantNeighbourLists(
    const CostModel& cost, const std::vector<Eigen::Vector3d>& points,
    int per_quadrant);

// The candidate lists SolveTsp uses: the ceil(2k/3) best by alpha-nearness,
// with `points` also the 2 nearest per quadrant, filled up to k (when
// fewer) with the nearest by cost; ascending by cost.
std::vector<std::vector<int>> CandidateLists(
    const CostModel& cost, int k,
    const std::vector<Eigen::Vector3d>* points = nullptr);

// Greedy nearest-neighbour tour from `start`.
std::vector<int> NearestNeighbourTour(const CostModel& cost, int start);

// Applies improving 2-opt and Or-opt moves to `tour` (a permutation) until
// none is left among the candidate neighbours; never lengthens the tour.
// Returns the new closed-tour length.
double ImproveTour(const CostModel& cost,
                   const std::vector<std::vector<int>>& neighbours,
                   std::vector<int>* tour);

// Only 2-opt moves (no Or-opt), for tests that check each move type.
double TwoOpt(const CostModel& cost,
              const std::vector<std::vector<int>>& neighbours,
              std::vector<int>* tour);

}  // namespace vantage::routing
