#include "core/routing/fleet.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numeric>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/routing/aco_solver.h"
#include "core/routing/fleet_internal.h"
#include "core/routing/ga_solver.h"
#include "core/routing/tsp_solver.h"

namespace vantage::routing {

namespace {

using fleet_internal::Instance;
using fleet_internal::Solution;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Costs are checked in full up to this size (n^2 calls), beyond it only the
// depot legs (the search would otherwise spend its budget here).
constexpr int kFullCheck = 3000;

absl::Status CheckModel(const CostModel& c, int depot_count,
                        std::string_view what) {
  const int n = c.size();
  const int rows = n <= kFullCheck ? n : depot_count;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < n; ++j) {
      const double v = c.Cost(i, j);
      if (!std::isfinite(v) || v < 0)
        return absl::InvalidArgumentError(
            StrCat(what, " of leg ", i, " -> ", j, " is ", v,
                   " (must be finite and non-negative)"));
    }
  return absl::OkStatus();
}

absl::Status Validate(const FleetProblem& p, const FleetOptions& o) {
  if (p.cost == nullptr)
    return absl::InvalidArgumentError("fleet problem without a cost model");
  const int n = p.cost->size();
  if (p.depot_count < 1 || p.depot_count > n)
    return absl::InvalidArgumentError(
        StrCat("depot_count ", p.depot_count, " outside [1, ", n, "]"));
  if (p.range_cost != nullptr && p.range_cost->size() != n)
    return absl::InvalidArgumentError(
        StrCat("range cost has ", p.range_cost->size(), " nodes, cost ", n));
  if (p.vehicle_depot.empty())
    return absl::InvalidArgumentError("fleet problem without vehicles");
  for (size_t v = 0; v < p.vehicle_depot.size(); ++v)
    if (p.vehicle_depot[v] < 0 || p.vehicle_depot[v] >= p.depot_count)
      return absl::InvalidArgumentError(
          StrCat("vehicle ", v, ": depot ", p.vehicle_depot[v], " outside [0, ",
                 p.depot_count, ")"));
  if (!p.vehicle_range.empty() &&
      p.vehicle_range.size() != p.vehicle_depot.size())
    return absl::InvalidArgumentError(
        StrCat(p.vehicle_range.size(), " ranges for ", p.vehicle_depot.size(),
               " vehicles"));
  for (size_t v = 0; v < p.vehicle_range.size(); ++v)
    if (std::isnan(p.vehicle_range[v]) || p.vehicle_range[v] <= 0)
      return absl::InvalidArgumentError(StrCat(
          "vehicle ", v, ": range ", p.vehicle_range[v], " must be > 0"));
  if (!std::isfinite(p.range_penalty) || p.range_penalty < 0)
    return absl::InvalidArgumentError("range_penalty must be finite, >= 0");
  if (p.max_sorties < 1)
    return absl::InvalidArgumentError("max_sorties must be >= 1");
  if (!std::isfinite(p.sortie_overhead) || p.sortie_overhead < 0)
    return absl::InvalidArgumentError("sortie_overhead must be finite, >= 0");
  const int64_t stops = n - p.depot_count;
  const int64_t m = static_cast<int64_t>(p.vehicle_depot.size());
  if (p.min_stops_per_vehicle < 0 ||
      p.max_stops_per_vehicle < p.min_stops_per_vehicle ||
      p.max_stops_per_vehicle < 1)
    return absl::InvalidArgumentError(
        StrCat("stops per vehicle bounds [", p.min_stops_per_vehicle, ", ",
               p.max_stops_per_vehicle, "] are empty"));
  if (stops > 0 && (m * p.min_stops_per_vehicle > stops ||
                    m * static_cast<int64_t>(p.max_stops_per_vehicle) < stops))
    return absl::InvalidArgumentError(
        StrCat(stops, " stops cannot be shared by ", m,
               " vehicles with between ", p.min_stops_per_vehicle, " and ",
               p.max_stops_per_vehicle, " stops each"));
  if (!(o.time_budget_s > 0) || !std::isfinite(o.time_budget_s))
    return absl::InvalidArgumentError("time_budget_s must be > 0");
  if (o.max_iterations < 0)
    return absl::InvalidArgumentError("max_iterations must be >= 0");
  RETURN_IF_ERROR(CheckModel(*p.cost, p.depot_count, "cost"));
  if (p.range_cost != nullptr)
    RETURN_IF_ERROR(CheckModel(*p.range_cost, p.depot_count, "range cost"));
  return absl::OkStatus();
}

// Hard mode: every stop must fit on a sortie of its own for some drone.
absl::Status CheckReachable(const Instance& in) {
  if (!in.hard || in.p->vehicle_range.empty()) return absl::OkStatus();
  for (int u = in.p->depot_count; u < in.n; ++u) {
    double best = Instance::kInf;
    bool ok = false;
    for (int v = 0; v < in.vehicles && !ok; ++v) {
      const int d = in.Depot(v);
      const double need =
          in.range(d, u) + (in.p->return_to_depot ? in.range(u, d) : 0.0);
      best = std::min(best, need);
      ok = need <= in.Limit(v) + 1e-9;
    }
    if (!ok)
      return absl::InvalidArgumentError(
          StrCat("stop ", u, " is out of range: a sortie to it alone needs ",
                 best, " (range units), more than any drone's range"));
  }
  return absl::OkStatus();
}

// A subset of the nodes as a CostModel: node i is `nodes[i]`.
class SubsetCost final : public CostModel {
 public:
  SubsetCost(const fleet_internal::Legs& legs, std::vector<int> nodes)
      : legs_(legs), nodes_(std::move(nodes)) {}
  int size() const override { return static_cast<int>(nodes_.size()); }
  double Cost(int i, int j) const override {
    return legs_(nodes_[i], nodes_[j]);
  }
  const std::vector<int>& nodes() const { return nodes_; }

 private:
  const fleet_internal::Legs& legs_;
  std::vector<int> nodes_;
};

// The giant tour (stops in visiting order) from a closed tour over
// [depot, stops...] of `view`.
std::vector<int> StopOrder(const SubsetCost& view,
                           const std::vector<int>& tour) {
  std::vector<int> t = tour;
  std::rotate(t.begin(), std::find(t.begin(), t.end(), 0), t.end());
  std::vector<int> order;
  for (size_t i = 1; i < t.size(); ++i) order.push_back(view.nodes()[t[i]]);
  return order;
}

// The best feasible split of `order` or of its reverse.
absl::StatusOr<Solution> BestSplit(const Instance& in,
                                   const std::vector<int>& order) {
  auto a = fleet_internal::SplitGiantTour(in, order);
  std::vector<int> rev(order.rbegin(), order.rend());
  auto b = fleet_internal::SplitGiantTour(in, rev);
  if (!a.ok()) return b;
  if (!b.ok()) return a;
  return fleet_internal::Better(fleet_internal::Evaluate(in, *b),
                                fleet_internal::Evaluate(in, *a))
             ? b
             : a;
}

// A baseline's giant tour over `view` (a closed tour from node 0).
using GiantTour = std::function<absl::StatusOr<TspSolution>(
    const CostModel& view, const FleetOptions& options,
    const CancelToken& cancel, ProgressSink& progress)>;

// Seed 000 sec. 2.4's GA (scikit-opt's GA_TSP); max_iterations counts
// generations.
absl::StatusOr<TspSolution> GaGiantTour(const CostModel& view,
                                        const FleetOptions& options,
                                        const CancelToken& cancel,
                                        ProgressSink& progress) {
  GaOptions ga = options.ga;
  ga.seed = options.seed;
  // Its own budget (ga_time_budget_s), within the solver's.
  ga.time_budget_s = std::min(options.ga.time_budget_s, options.time_budget_s);
  if (options.max_iterations > 0) ga.max_generations = options.max_iterations;
  return SolveTspGa(view, ga, cancel, progress);
}

// Seed 003 sec. 3.3's ant colony (core/routing/aco_solver.h) with the
// paper's parameters; max_iterations counts its iterations.
absl::StatusOr<TspSolution> AcoGiantTour(const CostModel& view,
                                         const FleetOptions& options,
                                         const CancelToken& cancel,
                                         ProgressSink& progress) {
  TspOptions tsp;
  tsp.seed = options.seed;
  tsp.time_budget_s = options.time_budget_s;
  tsp.max_iterations = options.max_iterations;
  return SolveTspAco(view, AcoOptions{}, tsp, cancel, progress);
}

FleetPlan Finish(const Instance& in, const Solution& s, double initial,
                 int64_t iterations, FleetOutcome outcome,
                 Clock::time_point t0) {
  FleetPlan plan = fleet_internal::ToPlan(in, s);
  plan.initial_objective = initial;
  plan.iterations = iterations;
  plan.outcome = outcome;
  plan.solve_time_s = Seconds(t0);
  return plan;
}

}  // namespace

absl::StatusOr<FleetPlan> SolveFleet(const FleetProblem& problem,
                                     const FleetOptions& options,
                                     const CancelToken& cancel,
                                     ProgressSink& progress) {
  const auto t0 = Clock::now();
  RETURN_IF_ERROR(Validate(problem, options));
  const CostModel& range_model =
      problem.range_cost != nullptr ? *problem.range_cost : *problem.cost;
  progress.Report("route", 0.0, "preparing legs");
  const Instance in(problem, *problem.cost, range_model, &cancel);
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  RETURN_IF_ERROR(CheckReachable(in));
  const bool iteration_mode = options.max_iterations > 0;

  if (in.stop_count == 0) {
    Solution empty;
    empty.v.resize(static_cast<size_t>(in.vehicles));
    progress.Report("route", 1.0, "no stops");
    return Finish(in, empty, 0, 0, FleetOutcome::kTrivial, t0);
  }

  // The giant tour over the first drone's depot and every stop.
  std::vector<int> nodes{in.Depot(0)};
  for (int u = problem.depot_count; u < in.n; ++u) nodes.push_back(u);
  SubsetCost view(in.cost, nodes);
  const bool unlimited =
      problem.vehicle_range.empty() ||
      std::all_of(problem.vehicle_range.begin(), problem.vehicle_range.end(),
                  [](double r) { return std::isinf(r); });
  const bool single_tsp = in.vehicles == 1 && problem.return_to_depot &&
                          unlimited && options.solver == FleetSolver::kDefault;
  std::vector<int> order;
  double tsp_time = 0;
  if (options.solver != FleetSolver::kDefault) {
    // The baselines: their giant tour, split optimally (no search after).
    const GiantTour baseline = options.solver == FleetSolver::kGa
                                   ? GiantTour(GaGiantTour)
                                   : GiantTour(AcoGiantTour);
    // The giant tour is the whole search: its steps ("ga", "aco") are
    // this stage's progress.
    StepProgress steps(progress, "route", 0.0, 1.0);
    ASSIGN_OR_RETURN(TspSolution tour, baseline(view, options, cancel, steps));
    order = StopOrder(view, tour.tour);
    ASSIGN_OR_RETURN(Solution sol, BestSplit(in, order));
    const double value = fleet_internal::Evaluate(in, sol).primary;
    return Finish(in, sol, value, tour.iterations,
                  tour.outcome == TspOutcome::kTimeBudget
                      ? FleetOutcome::kTimeBudget
                      : FleetOutcome::kIterationLimit,
                  t0);
  }
  {
    TspOptions tsp;
    tsp.seed = options.seed;
    // One drone, one sortie, no range: the whole problem is this TSP.
    tsp.time_budget_s = single_tsp
                            ? options.time_budget_s
                            : std::min(2.0, 0.05 * options.time_budget_s);
    if (iteration_mode)
      tsp.max_iterations =
          single_tsp
              ? options.max_iterations
              : std::min<int64_t>(options.max_iterations,
                                  10 * static_cast<int64_t>(nodes.size()));
    const auto ts = Clock::now();
    // The TSP's "construct" and "improve" as steps of this stage: all of
    // it for the single TSP, the first 2 % (its share of the budget, at
    // most 5 %) before the fleet search otherwise.
    StepProgress steps(progress, "route", 0.0, single_tsp ? 1.0 : 0.02);
    ASSIGN_OR_RETURN(TspSolution tour, SolveTsp(view, tsp, cancel, steps));
    tsp_time = Seconds(ts);
    order = StopOrder(view, tour.tour);
    if (single_tsp) {
      Solution sol;
      sol.v.resize(1);
      sol.v[0].sorties.emplace_back();
      sol.v[0].sorties[0].stops = order;
      fleet_internal::EvaluateVehicle(in, 0, &sol.v[0]);
      return Finish(in, sol, tour.initial_length, tour.iterations,
                    tour.outcome == TspOutcome::kTrivial
                        ? FleetOutcome::kTrivial
                    : tour.outcome == TspOutcome::kIterationLimit
                        ? FleetOutcome::kIterationLimit
                        : FleetOutcome::kTimeBudget,
                    t0);
    }
  }
  progress.Report("route", 0.02, "construction");
  // Construction: the split giant tour, or greedy insertion from nothing
  // (for when the split cannot satisfy the bounds), whichever is better.
  absl::StatusOr<Solution> start = BestSplit(in, order);
  {
    Solution greedy;
    greedy.v.resize(static_cast<size_t>(in.vehicles));
    std::mt19937_64 rng(options.seed);
    std::vector<int> stops(nodes.begin() + 1, nodes.end());
    std::shuffle(stops.begin(), stops.end(), rng);
    if (fleet_internal::GreedyInsert(in, stops, 0.0, &rng, &greedy)) {
      for (int v = 0; v < in.vehicles; ++v)
        for (size_t s = 0; s < greedy.v[v].sorties.size(); ++s)
          fleet_internal::ImproveSortie(in, v, s, &greedy.v[v]);
      if (fleet_internal::Feasible(in, greedy) &&
          (!start.ok() ||
           fleet_internal::Better(fleet_internal::Evaluate(in, greedy),
                                  fleet_internal::Evaluate(in, *start))))
        start = std::move(greedy);
    }
  }
  if (!start.ok())
    return absl::InvalidArgumentError(
        StrCat("no feasible plan found: the ", in.vehicles,
               " drones cannot cover the ", in.stop_count,
               " stops within max_sorties ", problem.max_sorties,
               " and the stops-per-drone bounds"));
  const double initial = fleet_internal::Evaluate(in, *start).primary;

  // The search gets what is left of the budget but a share for the polish.
  const double left = options.time_budget_s - Seconds(t0);
  const double polish = 0.05 * left;
  ASSIGN_OR_RETURN(
      fleet_internal::SearchResult found,
      fleet_internal::Search(
          in, *std::move(start), options.seed, options.max_iterations,
          iteration_mode ? std::max(left, 1e-3) : std::max(left - polish, 1e-3),
          cancel, progress));
  (void)tsp_time;
  Solution best = std::move(found.best);
  RETURN_IF_ERROR(fleet_internal::PolishSorties(
      in, std::max(polish, 1e-3),
      iteration_mode ? 20 * static_cast<int64_t>(in.stop_count) : 0,
      options.seed, cancel, &best));
  fleet_internal::MergeSorties(in, &best);
  progress.Report(
      "route", 1.0,
      fmt::format("{} iterations, objective {:.1f}", found.iterations,
                  fleet_internal::Evaluate(in, best).primary));
  return Finish(in, best, initial, found.iterations, found.outcome, t0);
}

}  // namespace vantage::routing
