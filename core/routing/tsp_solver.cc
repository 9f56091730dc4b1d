#include "core/routing/tsp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <tuple>

#include "core/common/strings.h"
#include "core/routing/tour_local_search.h"

namespace vantage::routing {

namespace {

// Moves must gain more than this to be accepted, so rounding noise cannot
// make the search cycle.
constexpr double kEps = 1e-9;

// Instances up to this size are solved by exhaustive search.
constexpr int kExhaustiveMax = 8;

// Segment lengths of the local double bridge: two consecutive segments of
// 1..kKickSegment stops each, so a kick touches a window of at most ~100
// stops (a "segment-local" kick; Applegate et al. 2003, sec. 3, find local
// kicks far better than random double bridges on large instances).
constexpr int kKickSegment = 50;
constexpr int kWideKickSegment = 250;
constexpr int64_t kStagnationRounds = 20000;

std::vector<int> RotateToZero(std::vector<int> tour) {
  const auto it = std::find(tour.begin(), tour.end(), 0);
  std::rotate(tour.begin(), it, tour.end());
  return tour;
}

// Exact solution by enumerating the (n-1)! tours that start at 0.
std::vector<int> ExhaustiveTour(const CostModel& cost) {
  const int n = cost.size();
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::vector<int> best = perm;
  double best_len = ClosedTourLength(cost, perm);
  while (std::next_permutation(perm.begin() + 1, perm.end())) {
    const double len = ClosedTourLength(cost, perm);
    if (len < best_len - kEps) {
      best_len = len;
      best = perm;
    }
  }
  return best;
}

}  // namespace

TspSolution TrivialTsp(const CostModel& cost) {
  TspSolution sol;
  sol.tour.resize(static_cast<size_t>(cost.size()));
  std::iota(sol.tour.begin(), sol.tour.end(), 0);
  sol.length = sol.initial_length = ClosedTourLength(cost, sol.tour);
  sol.outcome = TspOutcome::kTrivial;
  return sol;
}

std::vector<std::vector<int>> NearestNeighbourLists(const CostModel& cost,
                                                    int k) {
  const int n = cost.size();
  k = std::max(0, std::min(k, n - 1));
  std::vector<std::vector<int>> out(static_cast<size_t>(n));
  std::vector<std::pair<double, int>> row;
  for (int i = 0; i < n; ++i) {
    row.clear();
    for (int j = 0; j < n; ++j) {
      if (j != i) row.emplace_back(cost.Cost(i, j), j);
    }
    std::partial_sort(row.begin(), row.begin() + k, row.end());
    auto& list = out[static_cast<size_t>(i)];
    for (int t = 0; t < k; ++t)
      list.push_back(row[static_cast<size_t>(t)].second);
  }
  return out;
}

std::vector<int> NearestNeighbourTour(const CostModel& cost, int start) {
  const int n = cost.size();
  std::vector<int> tour;
  if (n == 0) return tour;
  std::vector<bool> used(static_cast<size_t>(n), false);
  tour.reserve(static_cast<size_t>(n));
  int cur = start;
  used[static_cast<size_t>(cur)] = true;
  tour.push_back(cur);
  for (int step = 1; step < n; ++step) {
    int best = -1;
    double best_cost = 0;
    for (int j = 0; j < n; ++j) {
      if (used[static_cast<size_t>(j)]) continue;
      const double c = cost.Cost(cur, j);
      if (best < 0 || c < best_cost) {
        best = j;
        best_cost = c;
      }
    }
    used[static_cast<size_t>(best)] = true;
    tour.push_back(best);
    cur = best;
  }
  return tour;
}

std::vector<std::vector<int>> AlphaNearnessLists(const CostModel& cost, int k) {
  const int n = cost.size();
  k = std::max(0, std::min(k, n - 1));
  std::vector<std::vector<int>> out(static_cast<size_t>(n));
  if (n < 2 || k == 0) return out;
  // Minimum spanning tree by Prim on the dense costs, O(n^2); `order` is a
  // topological order (parent before child).
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<int> dad(static_cast<size_t>(n), -1);
  std::vector<double> key(static_cast<size_t>(n), kInf);
  std::vector<char> in_tree(static_cast<size_t>(n), 0);
  std::vector<int> order;
  order.reserve(static_cast<size_t>(n));
  key[0] = 0;
  for (int step = 0; step < n; ++step) {
    int u = -1;
    for (int v = 0; v < n; ++v) {
      if (!in_tree[static_cast<size_t>(v)] &&
          (u < 0 || key[static_cast<size_t>(v)] < key[static_cast<size_t>(u)]))
        u = v;
    }
    in_tree[static_cast<size_t>(u)] = 1;
    order.push_back(u);
    for (int v = 0; v < n; ++v) {
      if (in_tree[static_cast<size_t>(v)]) continue;
      const double c = cost.Cost(u, v);
      if (c < key[static_cast<size_t>(v)]) {
        key[static_cast<size_t>(v)] = c;
        dad[static_cast<size_t>(v)] = u;
      }
    }
  }
  // alpha(i, j) = c(i, j) - beta(i, j), beta = the longest tree edge on the
  // path i .. j (Helsgaun 2000, sec. 4.1, computed per i in O(n): first up
  // the path from i to the root, then down in topological order).
  std::vector<double> beta(static_cast<size_t>(n));
  std::vector<int> mark(static_cast<size_t>(n), -1);
  std::vector<std::tuple<double, double, int>> row;
  for (int i = 0; i < n; ++i) {
    beta[static_cast<size_t>(i)] = -kInf;
    mark[static_cast<size_t>(i)] = i;
    for (int u = i; dad[static_cast<size_t>(u)] >= 0;
         u = dad[static_cast<size_t>(u)]) {
      const size_t d = static_cast<size_t>(dad[static_cast<size_t>(u)]);
      beta[d] =
          std::max(beta[static_cast<size_t>(u)], key[static_cast<size_t>(u)]);
      mark[d] = i;
    }
    row.clear();
    for (const int j : order) {
      const size_t sj = static_cast<size_t>(j);
      if (mark[sj] != i) {
        beta[sj] = std::max(beta[static_cast<size_t>(dad[sj])], key[sj]);
      }
      if (j == i) continue;
      const double c = cost.Cost(i, j);
      row.emplace_back(c - beta[sj], c, j);
    }
    std::partial_sort(row.begin(), row.begin() + k, row.end());
    auto& list = out[static_cast<size_t>(i)];
    for (int t = 0; t < k; ++t)
      list.push_back(std::get<2>(row[static_cast<size_t>(t)]));
  }
  return out;
}

std::vector<std::vector<int>> QuadrantNeighbourLists(
    const CostModel& cost, const std::vector<Eigen::Vector3d>& points,
    int per_quadrant) {
  const int n = cost.size();
  std::vector<std::vector<int>> out(static_cast<size_t>(n));
  if (per_quadrant < 1 || static_cast<int>(points.size()) != n) return out;
  // best[q] holds up to per_quadrant (cost, stop) pairs, ascending.
  std::vector<std::vector<std::pair<double, int>>> best(4);
  for (int i = 0; i < n; ++i) {
    for (auto& b : best) b.clear();
    const Eigen::Vector3d& pi = points[static_cast<size_t>(i)];
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const Eigen::Vector3d d = points[static_cast<size_t>(j)] - pi;
      const int q = d.x() > 0 ? (d.y() >= 0 ? 0 : 3) : (d.y() > 0 ? 1 : 2);
      auto& b = best[static_cast<size_t>(q)];
      const double c = cost.Cost(i, j);
      if (static_cast<int>(b.size()) == per_quadrant && b.back().first <= c)
        continue;
      if (static_cast<int>(b.size()) == per_quadrant) b.pop_back();
      b.emplace(std::upper_bound(b.begin(), b.end(), std::make_pair(c, j)), c,
                j);
    }
    std::vector<std::pair<double, int>> all;
    for (const auto& b : best) all.insert(all.end(), b.begin(), b.end());
    std::sort(all.begin(), all.end());
    for (const auto& [c, j] : all) out[static_cast<size_t>(i)].push_back(j);
  }
  return out;
}

std::vector<std::vector<int>> CandidateLists(
    const CostModel& cost, int k, const std::vector<Eigen::Vector3d>* points) {
  const int n = cost.size();
  k = std::max(0, std::min(k, n - 1));
  const auto quadrant = points != nullptr
                            ? QuadrantNeighbourLists(cost, *points, 2)
                            : std::vector<std::vector<int>>();
  // Most by alpha-nearness (keeps the tree edges that join clusters, which
  // pure nearest-neighbour lists miss on instances like fl3795), the rest
  // nearest by cost.
  const int k_alpha = (k * 2 + 2) / 3;
  const auto alpha = AlphaNearnessLists(cost, k_alpha);
  const auto nearest = NearestNeighbourLists(cost, k);
  std::vector<std::vector<int>> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    auto& list = out[static_cast<size_t>(i)];
    list = alpha[static_cast<size_t>(i)];
    if (!quadrant.empty()) {
      for (const int j : quadrant[static_cast<size_t>(i)]) {
        if (std::find(list.begin(), list.end(), j) == list.end())
          list.push_back(j);
      }
    }
    for (const int j : nearest[static_cast<size_t>(i)]) {
      if (static_cast<int>(list.size()) >= k) break;
      if (std::find(list.begin(), list.end(), j) == list.end())
        list.push_back(j);
    }
    // The moves stop scanning at the first candidate that is too far, so
    // the list must be ascending by cost.
    std::stable_sort(list.begin(), list.end(), [&](int a, int b) {
      return cost.Cost(i, a) < cost.Cost(i, b);
    });
  }
  return out;
}

double ImproveTour(const CostModel& cost,
                   const std::vector<std::vector<int>>& neighbours,
                   std::vector<int>* tour) {
  if (cost.size() >= 5) {
    TourLocalSearch ls(cost, neighbours, MoveSet{});
    ls.SetTour(*tour);
    ls.PushAll();
    ls.Run();
    *tour = ls.tour();
  }
  return ClosedTourLength(cost, *tour);
}

double TwoOpt(const CostModel& cost,
              const std::vector<std::vector<int>>& neighbours,
              std::vector<int>* tour) {
  if (cost.size() >= 5) {
    TourLocalSearch ls(cost, neighbours, MoveSet{.or_opt = false});
    ls.SetTour(*tour);
    ls.PushAll();
    ls.Run();
    *tour = ls.tour();
  }
  return ClosedTourLength(cost, *tour);
}

absl::StatusOr<TspSolution> SolveTsp(const CostModel& cost,
                                     const TspOptions& options,
                                     const CancelToken& cancel,
                                     ProgressSink& progress) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = cost.size();
  if (n < 1) return absl::InvalidArgumentError("TSP needs at least one stop");
  if (n > kMaxTspStops) {
    return absl::InvalidArgumentError(
        StrCat("TSP has ", n, " stops; at most ", kMaxTspStops));
  }
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (options.coordinates != nullptr &&
      static_cast<int>(options.coordinates->size()) != n) {
    return absl::InvalidArgumentError(StrCat("TSP has ", n, " stops but ",
                                             options.coordinates->size(),
                                             " coordinates"));
  }
  const auto elapsed = [&] {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  const double budget = options.time_budget_s;

  if (n <= 3) {
    TspSolution sol = TrivialTsp(cost);
    sol.solve_time_s = elapsed();
    progress.Report("improve", 1.0, "trivial instance");
    return sol;
  }
  TspSolution sol;
  std::mt19937_64 rng(options.seed);
  progress.Report("construct", 0.0, StrCat(n, " stops"));
  if (n <= kExhaustiveMax) {
    sol.tour = ExhaustiveTour(cost);
    sol.initial_length = sol.length = ClosedTourLength(cost, sol.tour);
    sol.outcome = TspOutcome::kIterationLimit;
    sol.solve_time_s = elapsed();
    progress.Report("construct", 1.0, "exhaustive search");
    progress.Report("improve", 1.0, "exhaustive search");
    return sol;
  }
  const std::vector<Eigen::Vector3d>* coords = options.coordinates;
  if (coords == nullptr) {
    if (const auto* e = dynamic_cast<const EuclideanCost*>(&cost))
      coords = &e->points();
  }
  const auto nb = CandidateLists(cost, options.neighbours, coords);
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  std::uniform_int_distribution<int> start_dist(0, n - 1);
  std::vector<int> tour = NearestNeighbourTour(cost, start_dist(rng));
  sol.initial_length = ClosedTourLength(cost, tour);
  progress.Report("construct", 1.0,
                  fmt::format("nearest neighbour: {:.1f}", sol.initial_length));
  progress.Intermediate(
      "initial_tour",
      fmt::format("{{\"length\":{:.6f},\"stops\":{}}}", sol.initial_length, n));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  // Or-3opt only in the first descent: in the kick rounds it mostly finds
  // the inverse of the kick (the double bridge is a pure segment insertion),
  // and without it pr1002 reached 0.50 % instead of 0.58 % in 10 s.
  MoveSet moves{.or_3opt = true, .lk = true, .lk_depth = 12};
  TourLocalSearch ls(cost, nb, moves);
  ls.SetTour(tour);
  ls.PushAll();
  // Polled every 64 queued stops inside the descent, so cancel and the
  // budget are seen within milliseconds even on the first descent.
  bool cancelled = false;
  const auto should_stop = [&] {
    if (cancel.IsCancelled()) cancelled = true;
    return cancelled || elapsed() >= budget;
  };
  ls.Run(should_stop);
  if (cancelled) return absl::CancelledError("cancelled");
  double best_len = ClosedTourLength(cost, ls.tour());
  moves.or_3opt = false;
  ls.set_moves(moves);

  // Iterated local search (Johnson & McGeoch 1997, sec. 3.4; Applegate et
  // al. 2003): kick the current tour with a segment-local double bridge,
  // descend again from the kicked stops only (their don't-look bits are the
  // only ones cleared), keep the result when it is not longer (plateau moves
  // let the search drift) and undo the round's flips otherwise.
  const int64_t max_iter = options.max_iterations;

  sol.outcome = TspOutcome::kTimeBudget;
  double last_report = elapsed();
  int64_t it = 0;
  int64_t last_gain = 0;
  for (;; ++it) {
    if (max_iter > 0 && it >= max_iter) {
      sol.outcome = TspOutcome::kIterationLimit;
      break;
    }
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    const double t = elapsed();
    if (t >= budget) break;
    if (t - last_report >= 0.1) {
      last_report = t;
      double frac = t / budget;
      if (max_iter > 0) {
        frac = std::max(
            frac, static_cast<double>(it) / static_cast<double>(max_iter));
      }
      progress.Report(
          "improve", std::min(1.0, frac),
          fmt::format("length {:.1f} after {} rounds", best_len, it));
    }
    ls.StartJournal();
    // Stagnating (no improvement for many rounds): kick wider, so the
    // search leaves a local optimum that segment-local kicks cannot.
    const int kick =
        it - last_gain > kStagnationRounds ? kWideKickSegment : kKickSegment;
    double cur_len = best_len + ls.Kick(rng, kick);
    cur_len += ls.Run(should_stop);
    if (cancelled) return absl::CancelledError("cancelled");
    if (cur_len <= best_len + kEps) {
      ls.Commit();
      if (cur_len < best_len - kEps) last_gain = it;
      best_len = std::min(best_len, cur_len);
    } else {
      ls.Undo();
    }
  }
  sol.iterations = it;
  sol.tour = RotateToZero(ls.tour());
  sol.length = ClosedTourLength(cost, sol.tour);
  sol.solve_time_s = elapsed();
  progress.Report("improve", 1.0,
                  fmt::format("length {:.1f} after {} rounds", sol.length, it));
  return sol;
}

}  // namespace vantage::routing
