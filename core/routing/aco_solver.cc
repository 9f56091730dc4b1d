#include "core/routing/aco_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "core/common/strings.h"

namespace vantage::routing {

absl::Status AcoOptions::Validate() const {
  if (!(alpha >= 0) || !std::isfinite(alpha))
    return absl::InvalidArgumentError("aco alpha must be >= 0");
  if (!(beta >= 0) || !std::isfinite(beta))
    return absl::InvalidArgumentError("aco beta must be >= 0");
  if (!(rho > 0 && rho <= 1))
    return absl::InvalidArgumentError("aco rho must be in (0, 1]");
  if (ants < 0) return absl::InvalidArgumentError("aco ants must be >= 0");
  if (candidates < 0)
    return absl::InvalidArgumentError("aco candidates must be >= 0");
  return absl::OkStatus();
}

absl::StatusOr<TspSolution> SolveTspAco(const CostModel& cost,
                                        const AcoOptions& aco,
                                        const TspOptions& tsp,
                                        const CancelToken& cancel,
                                        ProgressSink& progress) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = cost.size();
  if (n < 1) return absl::InvalidArgumentError("TSP needs at least one stop");
  if (n > kMaxAcoStops) {
    return absl::InvalidArgumentError(
        StrCat("ant colony has ", n, " stops; at most ", kMaxAcoStops));
  }
  if (absl::Status s = tsp.Validate(); !s.ok()) return s;
  if (absl::Status s = aco.Validate(); !s.ok()) return s;
  const auto elapsed = [&] {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  const double budget = tsp.time_budget_s;
  if (n <= 3) {
    TspSolution sol = TrivialTsp(cost);
    sol.solve_time_s = elapsed();
    progress.Report("aco", 1.0, "trivial instance");
    return sol;
  }
  const size_t un = static_cast<size_t>(n);
  const int m = aco.ants > 0 ? aco.ants : n;
  const int k = aco.candidates > 0 ? std::min(aco.candidates, n - 1) : 0;
  const auto nn =
      k > 0 ? NearestNeighbourLists(cost, k) : std::vector<std::vector<int>>();
  // eta_ij^beta once; a zero-length leg (coincident stops) gets the
  // heuristic of a very short one instead of infinity.
  double max_cost = 0;
  std::vector<double> eta_beta(un * un, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) max_cost = std::max(max_cost, cost.Cost(i, j));
  const double floor_cost = std::max(max_cost, 1.0) * 1e-9;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      eta_beta[static_cast<size_t>(i) * un + static_cast<size_t>(j)] =
          std::pow(1.0 / std::max(cost.Cost(i, j), floor_cost), aco.beta);
    }
  }
  const double c_nn = ClosedTourLength(cost, NearestNeighbourTour(cost, 0));
  const double tau0 = static_cast<double>(m) / std::max(c_nn, floor_cost);
  std::vector<double> tau(un * un, tau0);
  // choice = tau^alpha eta^beta, refreshed after every pheromone update
  // (Dorigo & Stuetzle 2004, sec. 3.8.1).
  std::vector<double> choice(un * un);
  const auto refresh_choice = [&] {
    for (size_t e = 0; e < un * un; ++e)
      choice[e] = (aco.alpha == 1.0 ? tau[e] : std::pow(tau[e], aco.alpha)) *
                  eta_beta[e];
  };
  refresh_choice();

  std::mt19937_64 rng(tsp.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<int> start_dist(0, n - 1);
  std::vector<std::vector<int>> tours(static_cast<size_t>(m));
  std::vector<double> lengths(static_cast<size_t>(m), 0.0);
  std::vector<char> visited(un);
  std::vector<int> all_stops(un);
  std::iota(all_stops.begin(), all_stops.end(), 0);

  TspSolution sol;
  sol.outcome = TspOutcome::kTimeBudget;
  std::vector<int> best;
  double best_len = std::numeric_limits<double>::infinity();
  double last_report = 0;
  int64_t it = 0;
  bool out_of_time = false;
  progress.Report("aco", 0.0, StrCat(m, " ants, ", n, " stops"));
  for (;; ++it) {
    if (tsp.max_iterations > 0 && it >= tsp.max_iterations) {
      sol.outcome = TspOutcome::kIterationLimit;
      break;
    }
    int built = 0;
    for (int a = 0; a < m; ++a) {
      if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
      if (!best.empty() && elapsed() >= budget) {
        out_of_time = true;
        break;
      }
      auto& t = tours[static_cast<size_t>(a)];
      t.clear();
      std::fill(visited.begin(), visited.end(), 0);
      // With m = n, one ant starts at every stop (Dorigo et al. 1996).
      int cur = m == n ? a : start_dist(rng);
      t.push_back(cur);
      visited[static_cast<size_t>(cur)] = 1;
      for (int step = 1; step < n; ++step) {
        const double* row = &choice[static_cast<size_t>(cur) * un];
        const std::vector<int>& options =
            k > 0 ? nn[static_cast<size_t>(cur)] : all_stops;
        double sum = 0;
        for (const int j : options)
          if (!visited[static_cast<size_t>(j)]) sum += row[j];
        int next = -1;
        if (sum > 0) {
          // Roulette wheel over the unvisited options (eq. 3.2).
          double r = u01(rng) * sum;
          for (const int j : options) {
            if (visited[static_cast<size_t>(j)]) continue;
            next = j;
            r -= row[j];
            if (r <= 0) break;
          }
        } else {
          // Every candidate is visited: the best unvisited stop by
          // tau^alpha eta^beta (sec. 3.8.1).
          double best_choice = -1;
          for (int j = 0; j < n; ++j) {
            if (visited[static_cast<size_t>(j)]) continue;
            if (row[j] > best_choice) {
              best_choice = row[j];
              next = j;
            }
          }
        }
        visited[static_cast<size_t>(next)] = 1;
        t.push_back(next);
        cur = next;
      }
      lengths[static_cast<size_t>(a)] = ClosedTourLength(cost, t);
      if (best.empty()) sol.initial_length = lengths[static_cast<size_t>(a)];
      if (lengths[static_cast<size_t>(a)] < best_len) {
        best_len = lengths[static_cast<size_t>(a)];
        best = t;
      }
      ++built;
    }
    if (out_of_time) break;
    // Ant-cycle update: evaporation (eq. 3.3), then every ant deposits
    // 1 / C^k on the edges of its tour, both directions (eqs. 3.4-3.5).
    for (double& x : tau) x *= 1.0 - aco.rho;
    for (int a = 0; a < built; ++a) {
      const auto& t = tours[static_cast<size_t>(a)];
      const double d =
          1.0 / std::max(lengths[static_cast<size_t>(a)], floor_cost);
      for (int i = 0; i < n; ++i) {
        const size_t x = static_cast<size_t>(t[static_cast<size_t>(i)]);
        const size_t y =
            static_cast<size_t>(t[static_cast<size_t>((i + 1) % n)]);
        tau[x * un + y] += d;
        tau[y * un + x] += d;
      }
    }
    refresh_choice();
    const double now = elapsed();
    if (now - last_report >= 0.1) {
      last_report = now;
      double frac = now / budget;
      if (tsp.max_iterations > 0) {
        frac = std::max(frac, static_cast<double>(it + 1) /
                                  static_cast<double>(tsp.max_iterations));
      }
      progress.Report(
          "aco", std::min(1.0, frac),
          fmt::format("length {:.1f} after {} iterations", best_len, it + 1));
    }
  }
  sol.iterations = it;
  sol.tour = best;
  std::rotate(sol.tour.begin(), std::find(sol.tour.begin(), sol.tour.end(), 0),
              sol.tour.end());
  sol.length = ClosedTourLength(cost, sol.tour);
  sol.solve_time_s = elapsed();
  progress.Report(
      "aco", 1.0,
      fmt::format("length {:.1f} after {} iterations", sol.length, it));
  return sol;
}

}  // namespace vantage::routing
