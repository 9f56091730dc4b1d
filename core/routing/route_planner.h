#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/routing/ga_solver.h"
#include "core/routing/tsp_solver.h"

namespace vantage::routing {

// A single-UAV route request: visit every stop once. Coordinates in one
// metric CRS (the scene's), metres; legs cost their straight 3D length.
struct RouteRequest {
  std::vector<Eigen::Vector3d> stops;
  // Without takeoff: a closed tour through the stops, starting at stops[0].
  std::optional<Eigen::Vector3d> takeoff;
  // With takeoff: fly back to it after the last stop (closed) or end at the
  // last stop (open path).
  bool return_to_takeoff = true;
  // kLocalSearch: SolveTsp (default); kGenetic: the paper's GA (baseline).
  enum class Algorithm { kLocalSearch, kGenetic };
  Algorithm algorithm = Algorithm::kLocalSearch;
  TspOptions solver;
  GaOptions ga;

  // The parameters of a `route` job (everything but the stops).
  template <typename V>
  void VisitParams(V& v) {
    v.OptionalVec3(
        "takeoff", takeoff,
        {.unit = "m",
         .min = -1e8,
         .max = 1e8,
         .help = "start (and by default end) of the flight, scene CRS; "
                 "without it a closed tour from the first waypoint"});
    v.Bool("return_to_takeoff", return_to_takeoff,
           {.help = "fly back to takeoff after the last waypoint"});
    params::VisitEnum(v, "solver", algorithm, kAlgorithmChoices,
                      {.help = "route solver: local (iterated 2-opt/Or-opt) or "
                               "ga (paper 000's baseline)"});
    solver.VisitParams(v);
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    solver.CheckCrossFields(v);
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }

  static constexpr params::Choice<Algorithm> kAlgorithmChoices[] = {
      {"local", Algorithm::kLocalSearch}, {"ga", Algorithm::kGenetic}};
};

struct Route {
  // Indices into RouteRequest::stops in flying order (each exactly once).
  std::vector<int> order;
  // The flight ends where it started (takeoff, or order[0] without one).
  bool closed = true;
  // 3D length of the whole flight, including takeoff/return legs, metres.
  double length_m = 0;
  // Same, for the nearest-neighbour tour before local search.
  double initial_length_m = 0;
  int64_t iterations = 0;
  TspOutcome outcome = TspOutcome::kTrivial;
  double solve_time_s = 0;
};

// Plans the route with SolveTsp. An open path from takeoff is solved as a
// closed tour with a dummy stop at cost 0 from every stop, and every takeoff
// edge except the one to the dummy made dearer by a constant larger than any
// tour, which forces the dummy next to takeoff: cutting the tour there gives
// the shortest open path. InvalidArgument for no stops or non-finite
// coordinates; Cancelled when cancelled.
absl::StatusOr<Route> PlanRoute(const RouteRequest& request,
                                const CancelToken& cancel,
                                ProgressSink& progress);

}  // namespace vantage::routing
