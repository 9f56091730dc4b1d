#pragma once

// The genetic algorithm paper 000 (section 2.4) routes with (scikit-opt's
// GA_TSP: population 50, up to 20,000 generations), as a baseline the
// project's local-search solver is measured against (bench/).
//
// Permutation encoding, tournament selection, ordered crossover (OX1),
// inversion mutation, elitism; random initial population. Deterministic for
// a seed when it stops on the generation limit.

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/routing/cost_model.h"
#include "core/routing/tsp_solver.h"

namespace vantage::routing {

struct GaOptions {
  int population = 50;
  int64_t max_generations = 20000;
  double mutation_rate = 0.3;  // probability a child is mutated
  int tournament = 3;
  int elites = 2;
  uint64_t seed = 1;
  double time_budget_s = 60;
};

// Same contract as SolveTsp (closed tour from stop 0); initial_length is the
// best random tour of the first generation. Reports stage "ga".
absl::StatusOr<TspSolution> SolveTspGa(const CostModel& cost,
                                       const GaOptions& options,
                                       const CancelToken& cancel,
                                       ProgressSink& progress);

}  // namespace vantage::routing
