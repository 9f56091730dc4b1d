// Prins' route-first cluster-second split (Prins 2004, "A simple and
// effective evolutionary algorithm for the vehicle routing problem", sec.
// 3.2), adapted to drones with several sorties: the giant tour is cut into
// one contiguous piece per drone (in drone index order); a piece is cut into
// sorties greedily (a sortie returns to the depot as soon as the next stop
// would break the range).

#include <algorithm>
#include <cmath>

#include "core/routing/fleet_internal.h"

namespace vantage::routing::fleet_internal {

namespace {

constexpr double kEps = 1e-9;

struct Cell {
  double primary = Instance::kInf;  // sum (min_sum) or bottleneck (min_max)
  double secondary = Instance::kInf;
  int parent = -1;
};

bool Less(double p1, double s1, const Cell& c) {
  if (p1 < c.primary - kEps) return true;
  if (p1 > c.primary + kEps) return false;
  return s1 < c.secondary - kEps;
}

}  // namespace

absl::StatusOr<Solution> SplitGiantTour(const Instance& in,
                                        const std::vector<int>& order) {
  const int n = static_cast<int>(order.size());
  const int m = in.vehicles;
  const int lo = in.p->min_stops_per_vehicle;
  const int hi = std::min(n, in.p->max_stops_per_vehicle);
  // dp[k][j]: the first k drones serve order[0, j).
  std::vector<std::vector<Cell>> dp(static_cast<size_t>(m + 1),
                                    std::vector<Cell>(n + 1));
  dp[0][0] = {0, 0, -1};
  const bool open = !in.p->return_to_depot;
  for (int k = 0; k < m; ++k) {
    const int d = in.Depot(k);
    const double limit = in.Limit(k);
    for (int i = 0; i <= n; ++i) {
      const Cell& from = dp[k][i];
      if (!std::isfinite(from.primary)) continue;
      auto relax = [&](int j, double score) {
        const double p =
            in.min_max ? std::max(from.primary, score) : from.primary + score;
        const double s = from.secondary + score;
        if (Less(p, s, dp[k + 1][j])) dp[k + 1][j] = {p, s, i};
      };
      if (lo == 0) relax(i, 0.0);
      // Extend the piece order[i, j) one stop at a time, cutting sorties
      // greedily; the drone's score is closed sorties plus the current one.
      double closed_cost = 0;
      int sorties = 1;
      double cur_cost = 0, cur_range = 0;
      int last = d;
      for (int j = i; j < n && j - i < hi; ++j) {
        const int u = order[j];
        const double c_in = in.cost(last, u), r_in = in.range(last, u);
        // A stop this drone cannot reach on a sortie of its own ends the
        // piece (only closed round trips count here; the search may still
        // end an open route at such a stop).
        if (in.hard && in.range(d, u) + in.range(u, d) > limit + kEps) break;
        const bool fits =
            !in.hard || cur_range + r_in + in.range(u, d) <= limit + kEps;
        if (fits || last == d) {
          cur_cost += c_in;
          cur_range += r_in;
        } else {
          if (++sorties > in.max_sorties) break;
          closed_cost += cur_cost + in.cost(last, d) + in.p->sortie_overhead;
          cur_cost = in.cost(d, u);
          cur_range = in.range(d, u);
        }
        last = u;
        if (j - i + 1 < lo) continue;
        // The piece may end here: its last sortie closes (or stays open).
        const double ret_c = open ? 0.0 : in.cost(u, d);
        const double ret_r = open ? 0.0 : in.range(u, d);
        const double ex =
            in.hard ? 0.0 : std::max(0.0, cur_range + ret_r - limit);
        relax(j + 1, closed_cost + cur_cost + ret_c + in.penalty * ex);
      }
    }
  }
  if (!std::isfinite(dp[m][n].primary))
    return absl::NotFoundError("no feasible split of the giant tour");
  Solution sol;
  sol.v.resize(static_cast<size_t>(m));
  int j = n;
  for (int k = m; k > 0; --k) {
    const int i = dp[k][j].parent;
    // Rebuild drone k-1's sorties with the same greedy cut.
    VehicleState& vs = sol.v[k - 1];
    const int d = in.Depot(k - 1);
    const double limit = in.Limit(k - 1);
    double cur_range = 0;
    int last = d;
    for (int t = i; t < j; ++t) {
      const int u = order[t];
      const bool fits =
          !in.hard ||
          cur_range + in.range(last, u) + in.range(u, d) <= limit + kEps;
      if (vs.sorties.empty() || (!fits && last != d)) {
        vs.sorties.emplace_back();
        cur_range = in.range(d, u);
      } else {
        cur_range += in.range(last, u);
      }
      vs.sorties.back().stops.push_back(u);
      last = u;
    }
    EvaluateVehicle(in, k - 1, &vs);
    j = i;
  }
  return sol;
}

}  // namespace vantage::routing::fleet_internal
