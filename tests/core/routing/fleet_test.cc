#include "core/routing/fleet.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<Eigen::Vector3d> Points(int n, uint64_t seed, double size = 100) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, size);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0);
  return p;
}

// Random stops in a 100 m square with the depot (node 0) in its centre, so
// that every stop is within 71 m of it.
std::vector<Eigen::Vector3d> Centred(int n, uint64_t seed) {
  auto p = Points(n, seed);
  p[0] = Eigen::Vector3d(50, 50, 0);
  return p;
}

// Leg costs times a factor: a range model in other units than the cost.
class ScaledCost final : public CostModel {
 public:
  ScaledCost(const CostModel& base, double f) : base_(base), f_(f) {}
  int size() const override { return base_.size(); }
  double Cost(int i, int j) const override { return f_ * base_.Cost(i, j); }

 private:
  const CostModel& base_;
  double f_;
};

class NanCost final : public CostModel {
 public:
  int size() const override { return 5; }
  double Cost(int i, int j) const override {
    return (i == 2 && j == 3) || (i == 3 && j == 2)
               ? std::numeric_limits<double>::quiet_NaN()
               : std::abs(i - j);
  }
};

FleetProblem Problem(const CostModel& cost, int vehicles,
                     FleetObjective objective, double range = kInf) {
  FleetProblem p;
  p.cost = &cost;
  p.vehicle_depot.assign(static_cast<size_t>(vehicles), 0);
  p.vehicle_range.assign(static_cast<size_t>(vehicles), range);
  p.objective = objective;
  return p;
}

FleetOptions Iterations(int64_t n, uint64_t seed = 1) {
  FleetOptions o;
  o.seed = seed;
  o.max_iterations = n;
  o.time_budget_s = 60;
  return o;
}

absl::StatusOr<FleetPlan> Solve(const FleetProblem& p, const FleetOptions& o) {
  NullProgressSink sink;
  return SolveFleet(p, o, NeverCancelled(), sink);
}

// The oracle: recomputes every number of the plan from the problem alone and
// checks every constraint; does not use the solver's helpers.
void CheckPlan(const FleetProblem& p, const FleetPlan& plan) {
  const CostModel& c = *p.cost;
  const CostModel& r = p.range_cost ? *p.range_cost : c;
  ASSERT_EQ(plan.vehicles.size(), p.vehicle_depot.size());
  std::vector<int> seen(static_cast<size_t>(c.size()), 0);
  double total = 0, worst = 0, excess = 0, penalised_worst = 0;
  for (size_t v = 0; v < plan.vehicles.size(); ++v) {
    const VehiclePlan& vp = plan.vehicles[v];
    const int d = p.vehicle_depot[v];
    const double limit = p.vehicle_range.empty() ? kInf : p.vehicle_range[v];
    EXPECT_EQ(vp.depot, d);
    EXPECT_LE(static_cast<int>(vp.sorties.size()),
              p.range_mode == RangeMode::kHard ? p.max_sorties : 1);
    double vcost = 0, vexcess = 0;
    int stops = 0;
    for (size_t s = 0; s < vp.sorties.size(); ++s) {
      const Sortie& so = vp.sorties[s];
      EXPECT_FALSE(so.stops.empty());
      const bool open = !p.return_to_depot && s + 1 == vp.sorties.size();
      double sc = 0, sr = 0;
      int prev = d;
      for (int u : so.stops) {
        ASSERT_GE(u, p.depot_count);
        ASSERT_LT(u, c.size());
        ++seen[static_cast<size_t>(u)];
        sc += c.Cost(prev, u);
        sr += r.Cost(prev, u);
        prev = u;
        ++stops;
      }
      if (!open) {
        sc += c.Cost(prev, d);
        sr += r.Cost(prev, d);
      }
      EXPECT_NEAR(so.cost, sc, 1e-6 * (1 + sc));
      EXPECT_NEAR(so.range_used, sr, 1e-6 * (1 + sr));
      if (p.range_mode == RangeMode::kHard) {
        EXPECT_LE(sr, limit * (1 + 1e-9)) << "vehicle " << v << " sortie " << s;
      }
      vexcess += std::max(0.0, sr - limit);
      vcost += sc;
    }
    if (vp.sorties.size() > 1)
      vcost += p.sortie_overhead * static_cast<double>(vp.sorties.size() - 1);
    EXPECT_GE(stops, p.min_stops_per_vehicle);
    EXPECT_LE(stops, p.max_stops_per_vehicle);
    EXPECT_NEAR(vp.cost, vcost, 1e-6 * (1 + vcost));
    total += vcost;
    worst = std::max(worst, vcost);
    excess += vexcess;
    penalised_worst =
        std::max(penalised_worst, vcost + (p.range_mode == RangeMode::kPenalty
                                               ? p.range_penalty * vexcess
                                               : 0.0));
  }
  for (int u = p.depot_count; u < c.size(); ++u)
    EXPECT_EQ(seen[static_cast<size_t>(u)], 1) << "stop " << u;
  EXPECT_NEAR(plan.total_cost, total, 1e-6 * (1 + total));
  EXPECT_NEAR(plan.max_cost, worst, 1e-6 * (1 + worst));
  if (p.range_mode == RangeMode::kHard) {
    EXPECT_EQ(plan.range_excess, 0);
  } else {
    EXPECT_NEAR(plan.range_excess, excess, 1e-6 * (1 + excess));
  }
  const double objective = p.objective == FleetObjective::kMinSum
                               ? total + (p.range_mode == RangeMode::kPenalty
                                              ? p.range_penalty * excess
                                              : 0.0)
                               : penalised_worst;
  EXPECT_NEAR(plan.objective, objective, 1e-6 * (1 + objective));
}

TEST(SolveFleet, VisitsEveryStopOnceForBothObjectives) {
  EuclideanCost cost(Points(61, 3));
  for (auto objective : {FleetObjective::kMinSum, FleetObjective::kMinMax}) {
    FleetProblem p = Problem(cost, 3, objective);
    auto plan = Solve(p, Iterations(2000));
    ASSERT_OK(plan);
    CheckPlan(p, *plan);
    EXPECT_EQ(plan->outcome, FleetOutcome::kIterationLimit);
    EXPECT_EQ(plan->iterations, 2000);
    EXPECT_LE(plan->objective, plan->initial_objective + 1e-9);
  }
}

// The optimum of a tiny problem by enumeration: Held-Karp for the best
// closed tour of every subset of stops from the depot, then every
// assignment of stops to drones. Returns (best total, (makespan, total)).
struct Optimum {
  double min_sum = kInf;
  double makespan = kInf;
  double makespan_total = kInf;
};

Optimum BruteForce(const CostModel& c, int vehicles) {
  const int k = c.size() - 1;  // stops 1..k, depot 0
  const int full = 1 << k;
  std::vector<std::vector<double>> path(
      static_cast<size_t>(full),
      std::vector<double>(static_cast<size_t>(k), kInf));
  for (int i = 0; i < k; ++i) path[1 << i][i] = c.Cost(0, i + 1);
  for (int mask = 1; mask < full; ++mask)
    for (int i = 0; i < k; ++i) {
      if (!(mask & (1 << i)) || path[mask][i] == kInf) continue;
      for (int j = 0; j < k; ++j) {
        if (mask & (1 << j)) continue;
        const int next = mask | (1 << j);
        path[next][j] =
            std::min(path[next][j], path[mask][i] + c.Cost(i + 1, j + 1));
      }
    }
  std::vector<double> tour(static_cast<size_t>(full), kInf);
  tour[0] = 0;
  for (int mask = 1; mask < full; ++mask)
    for (int i = 0; i < k; ++i)
      if (mask & (1 << i))
        tour[mask] = std::min(tour[mask], path[mask][i] + c.Cost(i + 1, 0));
  Optimum best;
  std::vector<int> owner(static_cast<size_t>(k), 0);
  while (true) {
    std::vector<int> masks(static_cast<size_t>(vehicles), 0);
    for (int i = 0; i < k; ++i) masks[owner[i]] |= 1 << i;
    double sum = 0, worst = 0;
    for (int m : masks) {
      sum += tour[m];
      worst = std::max(worst, tour[m]);
    }
    best.min_sum = std::min(best.min_sum, sum);
    if (worst < best.makespan - 1e-9 ||
        (worst < best.makespan + 1e-9 && sum < best.makespan_total)) {
      best.makespan = worst;
      best.makespan_total = sum;
    }
    int i = 0;
    while (i < k && ++owner[i] == vehicles) owner[i++] = 0;
    if (i == k) break;
  }
  return best;
}

TEST(SolveFleet, FindsTheOptimumOfTinyProblems) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const int stops = 6 + static_cast<int>(seed % 3);  // 6..8
    EuclideanCost cost(Points(stops + 1, 100 + seed));
    for (int m : {2, 3}) {
      const Optimum opt = BruteForce(cost, m);
      FleetProblem sum = Problem(cost, m, FleetObjective::kMinSum);
      auto a = Solve(sum, Iterations(500, seed));
      ASSERT_OK(a);
      CheckPlan(sum, *a);
      EXPECT_NEAR(a->objective, opt.min_sum, 1e-6) << seed << " m=" << m;
      FleetProblem max = Problem(cost, m, FleetObjective::kMinMax);
      auto b = Solve(max, Iterations(500, seed));
      ASSERT_OK(b);
      CheckPlan(max, *b);
      EXPECT_NEAR(b->objective, opt.makespan, 1e-6) << seed << " m=" << m;
      // Ties on the makespan are broken by the total.
      EXPECT_NEAR(b->total_cost, opt.makespan_total, 1e-6)
          << seed << " m=" << m;
    }
  }
}

TEST(SolveFleet, MinMaxSplitsASymmetricInstanceEvenly) {
  // Four clusters of three stops, one in each direction from the depot:
  // min_max gives each drone one cluster, min_sum one drone could do all.
  std::vector<Eigen::Vector3d> p{{0, 0, 0}};
  for (int q = 0; q < 4; ++q) {
    const double a = q * M_PI / 2;
    const Eigen::Vector3d dir(std::cos(a), std::sin(a), 0);
    const Eigen::Vector3d side(-std::sin(a), std::cos(a), 0);
    for (int s = -1; s <= 1; ++s) p.push_back(50 * dir + 5.0 * s * side);
  }
  EuclideanCost cost(p);
  FleetProblem pr = Problem(cost, 4, FleetObjective::kMinMax);
  auto plan = Solve(pr, Iterations(1000));
  ASSERT_OK(plan);
  CheckPlan(pr, *plan);
  for (const auto& v : plan->vehicles) {
    ASSERT_EQ(v.sorties.size(), 1u);
    EXPECT_EQ(v.sorties[0].stops.size(), 3u);
    EXPECT_NEAR(v.cost, plan->max_cost, 1e-9);
  }
}

TEST(SolveFleet, HardRangeIsNeverExceededAndSortiesAppearWhenNeeded) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    EuclideanCost cost(Centred(41, seed));
    ScaledCost energy(cost, 2.0);  // range in other units than the cost
    for (bool scaled : {false, true}) {
      // 150 m of range per sortie reaches every stop of a 100 m square from a
      // corner-ish depot but covers only a few stops per sortie.
      FleetProblem p =
          Problem(cost, 2, FleetObjective::kMinMax, scaled ? 2 * 150.0 : 150.0);
      if (scaled) p.range_cost = &energy;
      p.max_sorties = 20;
      auto plan = Solve(p, Iterations(1500, seed));
      ASSERT_OK(plan);
      CheckPlan(p, *plan);
      size_t sorties = 0;
      for (const auto& v : plan->vehicles) sorties += v.sorties.size();
      EXPECT_GT(sorties, 2u) << seed;
    }
  }
}

TEST(SolveFleet, NoSortiesWhenOneBatteryIsEnough) {
  EuclideanCost cost(Points(41, 9));
  FleetProblem p = Problem(cost, 2, FleetObjective::kMinMax, 1e6);
  auto plan = Solve(p, Iterations(1500));
  ASSERT_OK(plan);
  CheckPlan(p, *plan);
  for (const auto& v : plan->vehicles) EXPECT_LE(v.sorties.size(), 1u);
}

TEST(SolveFleet, MaxSortiesTooSmallIsReported) {
  EuclideanCost cost(Centred(41, 4));
  FleetProblem p = Problem(cost, 1, FleetObjective::kMinSum, 150.0);
  p.max_sorties = 1;  // one 150 m battery cannot cover 40 stops
  EXPECT_THAT(
      Solve(p, Iterations(100)),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("max_sorties")));
}

TEST(SolveFleet, SortieOverheadIsCountedPerExtraSortie) {
  EuclideanCost cost(Centred(31, 5));
  FleetProblem p = Problem(cost, 1, FleetObjective::kMinSum, 150.0);
  p.max_sorties = 30;
  p.sortie_overhead = 25.0;
  auto plan = Solve(p, Iterations(1000));
  ASSERT_OK(plan);
  CheckPlan(p, *plan);
  EXPECT_GT(plan->vehicles[0].sorties.size(), 1u);
}

TEST(SolveFleet, RespectsRouteSizeBounds) {
  EuclideanCost cost(Points(31, 6));
  // Without bounds min_sum flies one drone (triangle inequality).
  FleetProblem free = Problem(cost, 3, FleetObjective::kMinSum);
  auto unbounded = Solve(free, Iterations(1000));
  ASSERT_OK(unbounded);
  int used = 0;
  for (const auto& v : unbounded->vehicles) used += v.sorties.empty() ? 0 : 1;
  EXPECT_EQ(used, 1);
  FleetProblem p = free;
  p.min_stops_per_vehicle = 8;
  p.max_stops_per_vehicle = 12;
  for (auto objective : {FleetObjective::kMinSum, FleetObjective::kMinMax}) {
    p.objective = objective;
    auto plan = Solve(p, Iterations(1000));
    ASSERT_OK(plan);
    CheckPlan(p, *plan);
  }
}

TEST(SolveFleet, OpenRoutesEndAtTheLastStop) {
  // Stops on a line away from the depot: the open route flies out once.
  std::vector<Eigen::Vector3d> p{{0, 0, 0}};
  for (int i = 1; i <= 10; ++i) p.emplace_back(10.0 * i, 0, 0);
  EuclideanCost cost(p);
  FleetProblem pr = Problem(cost, 2, FleetObjective::kMinSum);
  pr.return_to_depot = false;
  auto plan = Solve(pr, Iterations(500));
  ASSERT_OK(plan);
  CheckPlan(pr, *plan);
  EXPECT_NEAR(plan->total_cost, 100.0, 1e-9);
  // With five more stops up the y axis and 120 m of range the one drone
  // needs two sorties: up and back (100 m), then out to x = 100 (open).
  for (int i = 1; i <= 5; ++i) p.emplace_back(0, 10.0 * i, 0);
  EuclideanCost cost2(p);
  pr.cost = &cost2;
  pr.vehicle_depot = {0};
  pr.vehicle_range = {120.0};
  auto sorties = Solve(pr, Iterations(500));
  ASSERT_OK(sorties);
  CheckPlan(pr, *sorties);
  ASSERT_EQ(sorties->vehicles[0].sorties.size(), 2u);
  EXPECT_NEAR(sorties->total_cost, 200.0, 1e-9);
  EXPECT_EQ(sorties->vehicles[0].sorties.back().stops.back(), 10);
}

TEST(SolveFleet, MultiDepotDronesServeTheirOwnSide) {
  // Depots 0 and 1 are 1 km apart with ten stops around each.
  std::vector<Eigen::Vector3d> p{{0, 0, 0}, {1000, 0, 0}};
  for (const Eigen::Vector3d& q : Points(10, 7, 50)) p.push_back(q);
  for (const Eigen::Vector3d& q : Points(10, 8, 50))
    p.push_back(q + Eigen::Vector3d(1000, 0, 0));
  EuclideanCost cost(p);
  for (auto objective : {FleetObjective::kMinSum, FleetObjective::kMinMax}) {
    FleetProblem pr = Problem(cost, 2, objective);
    pr.depot_count = 2;
    pr.vehicle_depot = {1, 0};
    auto plan = Solve(pr, Iterations(1000));
    ASSERT_OK(plan);
    CheckPlan(pr, *plan);
    for (const auto& so : plan->vehicles[0].sorties)
      for (int u : so.stops) EXPECT_GE(u, 12);
    for (const auto& so : plan->vehicles[1].sorties)
      for (int u : so.stops) EXPECT_LT(u, 12);
  }
}

TEST(SolveFleet, PenaltyModeTradesExcessAgainstLength) {
  EuclideanCost cost(Centred(31, 11));
  FleetProblem p = Problem(cost, 2, FleetObjective::kMinSum, 250.0);
  p.range_mode = RangeMode::kPenalty;
  p.range_penalty = 0.0;  // excess is free: one long route
  auto cheap = Solve(p, Iterations(1000));
  ASSERT_OK(cheap);
  CheckPlan(p, *cheap);
  EXPECT_GT(cheap->range_excess, 0);
  p.range_penalty = 100.0;  // eq. 6 with a steep k_d: split to avoid excess
  auto strict = Solve(p, Iterations(1000));
  ASSERT_OK(strict);
  CheckPlan(p, *strict);
  EXPECT_LT(strict->range_excess, cheap->range_excess);
  EXPECT_GE(strict->total_cost, cheap->total_cost - 1e-9);
}

TEST(SolveFleet, IsReproducibleForASeedAndIterationLimit) {
  EuclideanCost cost(Points(51, 12));
  FleetProblem p = Problem(cost, 3, FleetObjective::kMinMax, 300.0);
  auto a = Solve(p, Iterations(1500, 7));
  auto b = Solve(p, Iterations(1500, 7));
  ASSERT_OK(a);
  ASSERT_OK(b);
  ASSERT_EQ(a->vehicles.size(), b->vehicles.size());
  for (size_t v = 0; v < a->vehicles.size(); ++v) {
    ASSERT_EQ(a->vehicles[v].sorties.size(), b->vehicles[v].sorties.size());
    for (size_t s = 0; s < a->vehicles[v].sorties.size(); ++s)
      EXPECT_EQ(a->vehicles[v].sorties[s].stops,
                b->vehicles[v].sorties[s].stops);
  }
  EXPECT_EQ(a->objective, b->objective);
}

TEST(SolveFleet, SingleDroneWithoutRangeIsATsp) {
  EuclideanCost cost(Points(30, 13));
  FleetProblem p = Problem(cost, 1, FleetObjective::kMinMax);
  auto plan = Solve(p, Iterations(500));
  ASSERT_OK(plan);
  CheckPlan(p, *plan);
  ASSERT_EQ(plan->vehicles[0].sorties.size(), 1u);
  EXPECT_EQ(plan->vehicles[0].sorties[0].stops.size(), 29u);
}

TEST(SolveFleet, NoStopsIsTrivial) {
  EuclideanCost cost(Points(2, 1));
  FleetProblem p = Problem(cost, 2, FleetObjective::kMinSum);
  p.depot_count = 2;
  auto plan = Solve(p, Iterations(10));
  ASSERT_OK(plan);
  EXPECT_EQ(plan->outcome, FleetOutcome::kTrivial);
  EXPECT_TRUE(plan->vehicles[0].sorties.empty());
}

TEST(SolveFleet, StopsWhenCancelled) {
  EuclideanCost cost(Points(41, 14));
  FleetProblem p = Problem(cost, 2, FleetObjective::kMinMax);
  CancelToken cancel;
  cancel.Cancel();
  NullProgressSink sink;
  EXPECT_THAT(SolveFleet(p, Iterations(100000), cancel, sink),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

TEST(SolveFleet, UsesTheTimeBudget) {
  EuclideanCost cost(Points(81, 15));
  FleetProblem p = Problem(cost, 3, FleetObjective::kMinMax);
  FleetOptions o;
  o.time_budget_s = 0.5;
  auto plan = Solve(p, o);
  ASSERT_OK(plan);
  CheckPlan(p, *plan);
  EXPECT_EQ(plan->outcome, FleetOutcome::kTimeBudget);
  EXPECT_GT(plan->solve_time_s, 0.4);
  EXPECT_LT(plan->solve_time_s, 2.0);
}

TEST(SolveFleet, GaAndAcoBaselinesGiveValidPlans) {
  EuclideanCost cost(Points(31, 16));
  FleetProblem p = Problem(cost, 3, FleetObjective::kMinMax, 250.0);
  FleetOptions o = Iterations(300);
  o.solver = FleetSolver::kGa;
  auto plan = Solve(p, o);
  ASSERT_OK(plan);
  CheckPlan(p, *plan);
  o.solver = FleetSolver::kAco;
  o.max_iterations = 20;
  auto aco = Solve(p, o);
  ASSERT_OK(aco);
  CheckPlan(p, *aco);
}

TEST(SolveFleet, RejectsMalformedProblems) {
  EuclideanCost cost(Points(6, 17));
  const FleetOptions o = Iterations(10);
  auto invalid = [&](const FleetProblem& p, const std::string& what) {
    EXPECT_THAT(Solve(p, o),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)));
  };
  FleetProblem p = Problem(cost, 2, FleetObjective::kMinSum);
  FleetProblem q = p;
  q.cost = nullptr;
  invalid(q, "cost model");
  q = p;
  q.vehicle_depot.clear();
  q.vehicle_range.clear();
  invalid(q, "without vehicles");
  q = p;
  q.vehicle_depot[1] = 1;  // only depot 0 exists
  invalid(q, "depot 1");
  q = p;
  q.depot_count = 7;
  invalid(q, "depot_count");
  q = p;
  q.vehicle_range[0] = -5;
  invalid(q, "range");
  q = p;
  q.vehicle_range[1] = std::numeric_limits<double>::quiet_NaN();
  invalid(q, "range");
  q = p;
  q.vehicle_range.pop_back();
  invalid(q, "ranges for");
  q = p;
  q.max_sorties = 0;
  invalid(q, "max_sorties");
  q = p;
  q.min_stops_per_vehicle = 3;  // 2 drones x 3 > 5 stops
  invalid(q, "cannot be shared");
  q = p;
  q.max_stops_per_vehicle = 2;  // 2 drones x 2 < 5 stops
  invalid(q, "cannot be shared");
  q = p;
  q.range_penalty = std::numeric_limits<double>::quiet_NaN();
  invalid(q, "range_penalty");
  NanCost nan;
  q = p;
  q.cost = &nan;
  invalid(q, "2 -> 3");
  EuclideanCost other(Points(7, 1));
  q = p;
  q.range_cost = &other;
  invalid(q, "range cost has 7");
  FleetOptions bad = o;
  bad.time_budget_s = 0;
  EXPECT_THAT(Solve(p, bad),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(SolveFleet, NamesAStopOutOfRange) {
  std::vector<Eigen::Vector3d> p{
      {0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {500, 0, 0}};
  EuclideanCost cost(p);
  FleetProblem pr = Problem(cost, 2, FleetObjective::kMinSum, 100.0);
  EXPECT_THAT(Solve(pr, Iterations(10)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("stop 3 is out of range")));
  pr.range_mode = RangeMode::kPenalty;  // penalised, not refused
  auto plan = Solve(pr, Iterations(100));
  ASSERT_OK(plan);
  CheckPlan(pr, *plan);
  EXPECT_GT(plan->range_excess, 0);
}

}  // namespace
}  // namespace vantage::routing
