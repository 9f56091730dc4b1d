#pragma once

// The ant colony baseline of paper 003 (sec. 3.3: "the ant colony algorithm
// is then used to plan the optimal flight path"). The paper names neither a
// variant nor parameters, so this is the algorithm that name refers to, the
// Ant System (ant-cycle) of Dorigo, Maniezzo & Colorni (IEEE SMC-B 26(1),
// 1996), in the formulation and with the defaults of Dorigo & Stuetzle,
// "Ant Colony Optimization" (MIT Press 2004), sec. 3.3.1 and Table 3.3:
//
//   choice   p_ij = tau_ij^alpha eta_ij^beta / sum_l tau_il^alpha eta_il^beta
//            over the unvisited l, eta = 1 / c                      (eq. 3.2)
//   evaporation   tau_ij <- (1 - rho) tau_ij                        (eq. 3.3)
//   deposit  tau_ij <- tau_ij + sum_k 1 / C^k over the ants k whose tour
//            (length C^k) uses edge ij                          (eqs. 3.4-3.5)
//   alpha = 1, beta = 5 (the 1996 paper's best; the book: 2 to 5),
//   rho = 0.5, m = n ants, tau_0 = m / C^nn (nearest-neighbour tour).
//
// One speed-up from the book (sec. 3.8.1) is on by default: an ant chooses
// among its `candidates` nearest unvisited stops with eq. 3.2, and only when
// all of them are visited takes the unvisited stop with the largest
// tau^alpha eta^beta. candidates = 0 gives the plain Ant System.
//
// No local search: it is a baseline, measured in bench/tsplib_gap.

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/routing/cost_model.h"
#include "core/routing/tsp_solver.h"

namespace vantage::routing {

struct AcoOptions {
  double alpha = 1.0;   // pheromone exponent (eq. 3.2), >= 0
  double beta = 5.0;    // heuristic exponent (eq. 3.2), >= 0
  double rho = 0.5;     // evaporation rate (eq. 3.3), in (0, 1]
  int ants = 0;         // 0: one per stop (m = n), starting one per stop
  int candidates = 20;  // nearest-neighbour choice lists; 0: all stops

  absl::Status Validate() const;
};

// The pheromone matrix is n x n doubles: at most this many stops.
inline constexpr int kMaxAcoStops = 5000;

// Same contract as SolveTsp: closed tour starting at stop 0, the best tour
// any ant built. `tsp.seed` seeds the tour construction; `tsp.max_iterations`
// counts colony iterations (every ant builds a tour, then one pheromone
// update; 0: until the budget); `tsp.time_budget_s` caps the run (checked
// after every ant; the first ant always completes). With an iteration limit
// that is reached before the budget, the result is reproducible.
// initial_length: the first ant's tour. Reports stage "aco" (fraction as
// SolveTsp's "improve"). Cancelled when `cancel` is set (polled after every
// ant); InvalidArgument for bad options or n > kMaxAcoStops.
// Thread safety: reentrant; `cost` is only read.
absl::StatusOr<TspSolution> SolveTspAco(const CostModel& cost,
                                        const AcoOptions& aco,
                                        const TspOptions& tsp,
                                        const CancelToken& cancel,
                                        ProgressSink& progress);

}  // namespace vantage::routing
