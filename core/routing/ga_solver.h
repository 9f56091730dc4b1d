#pragma once

// The genetic algorithm paper 000 (section 2.4) routes with (scikit-opt's
// GA_TSP: population 50, up to 20,000 generations), as a baseline the
// project's local-search solver is measured against (bench/).
//
// The default variant follows scikit-opt's GA_TSP (sko/GA.py), the tool the
// paper used: permutation encoding, random initial population; per
// generation tournament selection (3), partially mapped crossover (PMX) of
// consecutive pairs, reverse mutation of an individual with probability
// 0.001, and survival of the best `population` of parents + offspring.
// The variant vantage used before (OX1 crossover, mutation rate 0.3, two
// elites, generational replacement) stays selectable for the comparison in
// bench/routing_bench (docs/repair.md has the numbers). Deterministic for a
// seed when it stops on the generation limit.

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/common/progress.h"
#include "core/routing/cost_model.h"
#include "core/routing/tsp_solver.h"

namespace vantage::routing {

struct GaOptions {
  enum class Variant {
    kScikitOpt,   // sko GA_TSP: PMX, reverse mutation, (mu + lambda)
    kOx1Elitist,  // OX1, generational with `elites` kept
  };
  Variant variant = Variant::kScikitOpt;
  int population = 50;  // even for kScikitOpt (crossover pairs)
  int64_t max_generations = 20000;
  double mutation_rate = 0.001;  // probability an individual is mutated
  int tournament = 3;
  int elites = 2;  // kOx1Elitist only
  uint64_t seed = 1;
  double time_budget_s = 60;

  template <typename V>
  void VisitParams(V& v) {
    v.Int("ga_population", population,
          {.min = 4, .max = 10000, .help = "GA population (even)"});
    v.Int64("ga_generations", max_generations,
            {.min = 1, .max = 1e9, .help = "GA generation limit"});
    v.Double("ga_mutation_rate", mutation_rate,
             {.min = 0,
              .max = 1,
              .help = "probability an individual's segment is reversed "
                      "(scikit-opt: 0.001)"});
    v.Int("ga_tournament", tournament,
          {.min = 1, .max = 100, .help = "tournament size of the selection"});
    v.Double("ga_time_budget_s", time_budget_s,
             {.unit = "s",
              .min = 0,
              .max = 3600,
              .min_exclusive = true,
              .help = "GA wall-clock budget"});
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    if (variant == Variant::kScikitOpt && population % 2 != 0)
      v.Fail("ga_population", "must be even (crossover pairs)");
  }
};

// Same contract as SolveTsp (closed tour from stop 0); initial_length is the
// best random tour of the first generation. Reports stage "ga".
absl::StatusOr<TspSolution> SolveTspGa(const CostModel& cost,
                                       const GaOptions& options,
                                       const CancelToken& cancel,
                                       ProgressSink& progress);

}  // namespace vantage::routing
