#pragma once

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
  // Wall-clock cap, seconds (> 0).
  double time_budget_s = 5.0;
  // Perturbation rounds of the iterated local search; 0: 50 per stop, at
  // most 200,000.
  int64_t max_iterations = 0;
  // Candidate neighbours per stop for 2-opt / Or-opt moves.
  int neighbours = 10;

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
             .help = "perturbation rounds; 0: 50 per stop, at most 200,000"});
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

// Solves the symmetric TSP on `cost` (n >= 1, n <= kMaxTspStops):
// nearest-neighbour construction, then 2-opt + Or-opt local search with
// neighbour lists and don't-look bits, then an iterated local search that
// kicks the best tour with a segment-local double bridge and keeps the result
// when it is not longer (Johnson & McGeoch's ILS scheme).
//
// Reports stages "construct" and "improve" to `progress`. Returns Cancelled
// when `cancel` is set (checked every iteration), InvalidArgument for bad
// options or sizes.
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
