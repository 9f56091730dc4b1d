#include "core/routing/route_planner.h"

#include <algorithm>
#include <cmath>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::routing {

namespace {

// Node 0 = takeoff, 1..m = stops, m+1 = dummy (open path only).
class TakeoffCost final : public CostModel {
 public:
  TakeoffCost(std::vector<Eigen::Vector3d> points, bool with_dummy,
              double penalty)
      : points_(std::move(points)), dummy_(with_dummy), penalty_(penalty) {}

  int size() const override {
    return static_cast<int>(points_.size()) + (dummy_ ? 1 : 0);
  }
  double Cost(int i, int j) const override {
    if (i == j) return 0.0;
    const int d = static_cast<int>(points_.size());
    if (dummy_ && (i == d || j == d)) return 0.0;
    const double c =
        (points_[static_cast<size_t>(i)] - points_[static_cast<size_t>(j)])
            .norm();
    if (dummy_ && (i == 0 || j == 0)) return c + penalty_;
    return c;
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  bool dummy_;
  double penalty_;
};

double FlightLength(const std::vector<Eigen::Vector3d>& p,
                    const std::vector<int>& order,
                    const std::optional<Eigen::Vector3d>& takeoff,
                    bool closed) {
  std::vector<Eigen::Vector3d> seq;
  if (takeoff) seq.push_back(*takeoff);
  for (const int i : order) seq.push_back(p[static_cast<size_t>(i)]);
  double len = 0;
  for (size_t i = 1; i < seq.size(); ++i) len += (seq[i] - seq[i - 1]).norm();
  if (closed && seq.size() > 1) len += (seq.front() - seq.back()).norm();
  return len;
}

// Turns a closed tour over TakeoffCost nodes into an order of stops.
absl::StatusOr<std::vector<int>> StopsFromTour(std::vector<int> tour, int m,
                                               bool dummy) {
  std::vector<int> order;
  if (!dummy) {
    // Tour starts at node 0 (takeoff).
    for (size_t i = 1; i < tour.size(); ++i) order.push_back(tour[i] - 1);
    return order;
  }
  const int d = m + 1;
  const auto it = std::find(tour.begin(), tour.end(), d);
  std::rotate(tour.begin(), it, tour.end());  // dummy first
  if (tour.back() == 0) std::reverse(tour.begin() + 1, tour.end());
  if (tour[1] != 0) {
    return absl::InternalError(
        "open-path reduction left takeoff off the dummy");
  }
  for (size_t i = 2; i < tour.size(); ++i) order.push_back(tour[i] - 1);
  return order;
}

absl::StatusOr<TspSolution> Solve(const CostModel& cost, const RouteRequest& r,
                                  const CancelToken& cancel,
                                  ProgressSink& progress) {
  if (r.algorithm == RouteRequest::Algorithm::kGenetic)
    return SolveTspGa(cost, r.ga, cancel, progress);
  return SolveTsp(cost, r.solver, cancel, progress);
}

}  // namespace

absl::StatusOr<Route> PlanRoute(const RouteRequest& request,
                                const CancelToken& cancel,
                                ProgressSink& progress) {
  const int m = static_cast<int>(request.stops.size());
  if (m == 0)
    return absl::InvalidArgumentError("route needs at least one stop");
  for (int i = 0; i < m; ++i) {
    if (!request.stops[static_cast<size_t>(i)].allFinite()) {
      return absl::InvalidArgumentError(
          StrCat("stop ", i, " has a non-finite coordinate"));
    }
  }
  if (request.takeoff && !request.takeoff->allFinite()) {
    return absl::InvalidArgumentError("takeoff has a non-finite coordinate");
  }

  Route route;
  TspSolution sol;
  double penalty_used = 1.0;
  if (!request.takeoff) {
    EuclideanCost cost(request.stops);
    ASSIGN_OR_RETURN(sol, Solve(cost, request, cancel, progress));
    route.order = sol.tour;  // starts at stop 0
    route.closed = true;
  } else {
    const bool dummy = !request.return_to_takeoff;
    std::vector<Eigen::Vector3d> points;
    points.push_back(*request.takeoff);
    points.insert(points.end(), request.stops.begin(), request.stops.end());
    double penalty = 1.0;
    if (dummy) {
      Eigen::Vector3d lo = points[0], hi = points[0];
      for (const auto& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      // Larger than any tour: (m + 2) legs of at most the box diagonal.
      penalty = (hi - lo).norm() * (m + 2) + 1.0;
    }
    penalty_used = penalty;
    TakeoffCost cost(std::move(points), dummy, penalty);
    ASSIGN_OR_RETURN(sol, Solve(cost, request, cancel, progress));
    ASSIGN_OR_RETURN(route.order, StopsFromTour(sol.tour, m, dummy));
    route.closed = request.return_to_takeoff;
  }
  RETURN_IF_ERROR(ValidatePermutation(m, route.order));
  route.length_m =
      FlightLength(request.stops, route.order, request.takeoff, route.closed);
  route.initial_length_m = sol.initial_length;
  if (request.takeoff && !request.return_to_takeoff) {
    // Solver units include one penalty per takeoff edge that does not touch
    // the dummy (one or two); the penalty exceeds any tour, so floor() counts
    // them.
    route.initial_length_m -=
        std::floor(sol.initial_length / penalty_used) * penalty_used;
  }
  route.iterations = sol.iterations;
  route.outcome = sol.outcome;
  route.solve_time_s = sol.solve_time_s;
  return route;
}

}  // namespace vantage::routing
