// The fleet solver's metaheuristic: SISR-style ruin and recreate under
// simulated annealing, and the per-sortie TSP polish
// (core/routing/fleet_internal.h).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "core/common/strings.h"
#include "core/routing/fleet_internal.h"
#include "core/routing/tsp_solver.h"

namespace vantage::routing::fleet_internal {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// SISR's parameters (Christiaens & Vanden Berghe 2020, sec. 5: c-bar = 10
// average removed stops, L_max = 10 stops per string) and blink rate 0.01.
constexpr double kAvgRemoved = 10;
constexpr double kMaxString = 10;
constexpr double kBlink = 0.01;
// Annealing from T0 to Tf, exponentially over the budget (sec. 5 uses 100
// and 1 on CVRP instances; here relative to the mean leg of the start
// solution, so that the schedule does not depend on the cost units; 1 and
// 0.01 were the best of 0.1 .. 3 on the mTSPLib instances of bench/).
constexpr double kT0 = 1.0;
constexpr double kTf = 0.01;
constexpr int kNeighbours = 64;

struct Where {
  int v = -1;
  int s = -1;
  int pos = -1;
};

class Searcher {
 public:
  Searcher(const Instance& in, uint64_t seed) : in_(in), rng_(seed) {
    // Neighbour lists over the stops, ascending by leg cost.
    const int first = in.p->depot_count;
    adj_.resize(static_cast<size_t>(in.n));
    std::vector<int> others;
    for (int u = first; u < in.n; ++u) {
      others.clear();
      for (int w = first; w < in.n; ++w)
        if (w != u) others.push_back(w);
      const size_t k = std::min<size_t>(others.size(), kNeighbours);
      std::partial_sort(others.begin(), others.begin() + k, others.end(),
                        [&](int a, int b) {
                          const double ca = in.cost(u, a), cb = in.cost(u, b);
                          return ca < cb || (ca == cb && a < b);
                        });
      adj_[u].assign(others.begin(), others.begin() + k);
    }
    depot_dist_.assign(static_cast<size_t>(in.n), Instance::kInf);
    for (int u = first; u < in.n; ++u)
      for (int d = 0; d < first; ++d)
        depot_dist_[u] = std::min(depot_dist_[u], in.cost(d, u));
  }

  // Removes stops from `sol` (its routes keep their order) and returns them.
  std::vector<int> Ruin(Solution* sol, std::vector<char>* touched) {
    std::vector<Where> where(static_cast<size_t>(in_.n));
    int sorties = 0;
    for (int v = 0; v < in_.vehicles; ++v)
      for (size_t s = 0; s < sol->v[v].sorties.size(); ++s) {
        ++sorties;
        const auto& st = sol->v[v].sorties[s].stops;
        for (size_t i = 0; i < st.size(); ++i)
          where[st[i]] = {v, static_cast<int>(s), static_cast<int>(i)};
      }
    std::vector<int> removed;
    std::uniform_real_distribution<double> unit(0, 1);
    const int first = in_.p->depot_count;
    std::uniform_int_distribution<int> any_stop(first, in_.n - 1);
    if (unit(rng_) < 0.1) {
      // Random removal: a few stops anywhere.
      const int k = std::uniform_int_distribution<int>(
          1, std::min(in_.stop_count, 2 * static_cast<int>(kAvgRemoved)))(rng_);
      std::vector<char> gone(static_cast<size_t>(in_.n), 0);
      for (int t = 0; t < k; ++t) {
        const int u = any_stop(rng_);
        if (gone[u]) continue;
        gone[u] = 1;
        removed.push_back(u);
      }
      for (int u : removed) {
        auto& st = sol->v[where[u].v].sorties[where[u].s].stops;
        st.erase(std::find(st.begin(), st.end(), u));
        (*touched)[where[u].v] = 1;
      }
      return removed;
    }
    const double avg = static_cast<double>(in_.stop_count) /
                       static_cast<double>(std::max(1, sorties));
    const double ls_max = std::min(kMaxString, avg);
    const double ks_max = 4 * kAvgRemoved / (1 + ls_max) - 1;
    const int ks = static_cast<int>(std::floor(
        std::uniform_real_distribution<double>(1, ks_max + 1)(rng_)));
    int seed = any_stop(rng_);
    if (in_.min_max && unit(rng_) < 0.5) {
      // Take stops out of the longest route (the makespan).
      int worst = 0;
      for (int v = 1; v < in_.vehicles; ++v)
        if (sol->v[v].Score(in_) > sol->v[worst].Score(in_)) worst = v;
      const auto& vs = sol->v[worst];
      if (vs.count > 0) {
        int pick = std::uniform_int_distribution<int>(0, vs.count - 1)(rng_);
        for (const auto& so : vs.sorties) {
          if (pick < static_cast<int>(so.stops.size())) {
            seed = so.stops[pick];
            break;
          }
          pick -= static_cast<int>(so.stops.size());
        }
      }
    }
    std::vector<std::pair<int, int>> ruined;
    auto visit = [&](int c) {
      const Where w = where[c];
      if (w.v < 0) return;
      for (const auto& r : ruined)
        if (r.first == w.v && r.second == w.s) return;
      auto& st = sol->v[w.v].sorties[w.s].stops;
      const int size = static_cast<int>(st.size());
      const int lmax = std::max(
          1, static_cast<int>(std::min(static_cast<double>(size), ls_max)));
      const int l = std::uniform_int_distribution<int>(1, lmax)(rng_);
      const int lo = std::max(0, w.pos - l + 1);
      const int hi = std::min(w.pos, size - l);
      const int start = std::uniform_int_distribution<int>(lo, hi)(rng_);
      for (int i = start; i < start + l; ++i) {
        removed.push_back(st[i]);
        where[st[i]].v = -1;
      }
      st.erase(st.begin() + start, st.begin() + start + l);
      ruined.emplace_back(w.v, w.s);
      (*touched)[w.v] = 1;
    };
    visit(seed);
    for (int c : adj_[seed]) {
      if (static_cast<int>(ruined.size()) >= ks) break;
      visit(c);
    }
    return removed;
  }

  void Order(std::vector<int>* stops) {
    const int r = std::uniform_int_distribution<int>(0, 6)(rng_);
    if (r < 4) {
      std::shuffle(stops->begin(), stops->end(), rng_);
    } else if (r < 6) {
      std::stable_sort(stops->begin(), stops->end(), [&](int a, int b) {
        return depot_dist_[a] > depot_dist_[b];
      });
    } else {
      std::stable_sort(stops->begin(), stops->end(), [&](int a, int b) {
        return depot_dist_[a] < depot_dist_[b];
      });
    }
  }

  std::mt19937_64& rng() { return rng_; }

 private:
  const Instance& in_;
  std::mt19937_64 rng_;
  std::vector<std::vector<int>> adj_;
  std::vector<double> depot_dist_;
};

// A sortie's nodes as a CostModel (node 0 the depot); with `dummy`, one more
// node at zero cost from every stop and from the depot, and `big` added to
// every depot-stop leg, so that the best closed tour runs depot - stops -
// dummy - depot: the best open path from the depot.
class SortieCost final : public CostModel {
 public:
  SortieCost(const Legs& legs, std::vector<int> nodes, bool dummy, double big)
      : legs_(legs), nodes_(std::move(nodes)), dummy_(dummy), big_(big) {}
  int size() const override {
    return static_cast<int>(nodes_.size()) + (dummy_ ? 1 : 0);
  }
  double Cost(int i, int j) const override {
    if (i == j) return 0;
    const int last = static_cast<int>(nodes_.size());
    if (dummy_ && (i == last || j == last)) return 0;
    const double c = legs_(nodes_[i], nodes_[j]);
    return dummy_ && (i == 0 || j == 0) ? c + big_ : c;
  }

 private:
  const Legs& legs_;
  std::vector<int> nodes_;
  bool dummy_;
  double big_;
};

}  // namespace

absl::StatusOr<SearchResult> Search(const Instance& in, Solution start,
                                    uint64_t seed, int64_t max_iterations,
                                    double budget_s, const CancelToken& cancel,
                                    ProgressSink& progress) {
  const auto t0 = Clock::now();
  Searcher searcher(in, seed);
  std::uniform_real_distribution<double> unit(0, 1);
  SearchResult out;
  Solution cur = std::move(start);
  Value cur_value = Evaluate(in, cur);
  out.best = cur;
  Value best_value = cur_value;
  double total = 0;
  for (const auto& v : cur.v) total += v.cost;
  const double mean_leg =
      std::max(1e-12, total / static_cast<double>(in.stop_count + in.vehicles));
  const double temp0 = kT0 * mean_leg, tempf = kTf * mean_leg;
  std::vector<char> touched(static_cast<size_t>(in.vehicles));
  std::vector<char> active(static_cast<size_t>(in.n), 0);
  std::vector<int> prev(static_cast<size_t>(in.n), -1),
      next(static_cast<size_t>(in.n), -1);
  bool links_valid = false;
  int64_t it = 0;
  out.outcome = FleetOutcome::kTimeBudget;
  for (;; ++it) {
    if (cancel.IsCancelled()) return absl::CancelledError("fleet search");
    if (max_iterations > 0 && it >= max_iterations) {
      out.outcome = FleetOutcome::kIterationLimit;
      break;
    }
    const double elapsed = Seconds(t0);
    if (elapsed >= budget_s) break;
    const double frac =
        max_iterations > 0
            ? static_cast<double>(it) / static_cast<double>(max_iterations)
            : elapsed / budget_s;
    const double temp = temp0 * std::pow(tempf / temp0, frac);
    if ((it & 255) == 0)
      progress.Report("route", std::min(1.0, frac),
                      StrCat("iteration ", it, ", best ", best_value.primary));
    Solution cand = cur;
    std::fill(touched.begin(), touched.end(), 0);
    if (!links_valid) {
      // Neighbours of every stop in the current solution (-1: the depot).
      for (const auto& vs : cur.v)
        for (const auto& so : vs.sorties) {
          const int k = static_cast<int>(so.stops.size());
          for (int i = 0; i < k; ++i) {
            prev[so.stops[i]] = i > 0 ? so.stops[i - 1] : -1;
            next[so.stops[i]] = i + 1 < k ? so.stops[i + 1] : -1;
          }
        }
      links_valid = true;
    }
    std::vector<int> removed = searcher.Ruin(&cand, &touched);
    searcher.Order(&removed);
    for (int v = 0; v < in.vehicles; ++v)
      if (touched[v]) EvaluateVehicle(in, v, &cand.v[v]);
    if (!GreedyInsert(in, removed, kBlink, &searcher.rng(), &cand, &touched))
      continue;
    // Stops whose neighbours in the route changed start the local search.
    for (int v = 0; v < in.vehicles; ++v) {
      if (!touched[v]) continue;
      for (const auto& so : cand.v[v].sorties) {
        const int k = static_cast<int>(so.stops.size());
        for (int i = 0; i < k; ++i) {
          const int u = so.stops[i];
          const int p = i > 0 ? so.stops[i - 1] : -1;
          const int q = i + 1 < k ? so.stops[i + 1] : -1;
          active[u] = prev[u] != p || next[u] != q;
        }
      }
    }
    for (int v = 0; v < in.vehicles; ++v) {
      if (!touched[v]) continue;
      EvaluateVehicle(in, v, &cand.v[v]);
      for (size_t s = 0; s < cand.v[v].sorties.size(); ++s)
        ImproveSortie(in, v, s, &cand.v[v], &active);
    }
    if (!Feasible(in, cand)) continue;
    const Value value = Evaluate(in, cand);
    const double threshold =
        Scalar(in, cur_value) -
        temp * std::log(std::max(1e-300, unit(searcher.rng())));
    if (Scalar(in, value) < threshold) {
      cur = std::move(cand);
      links_valid = false;
      cur_value = value;
      if (Better(cur_value, best_value)) {
        out.best = cur;
        best_value = cur_value;
      }
    }
  }
  out.iterations = it;
  return out;
}

absl::Status PolishSorties(const Instance& in, double budget_s,
                           int64_t max_iterations, uint64_t seed,
                           const CancelToken& cancel, Solution* sol) {
  constexpr size_t kMinStops = 6;
  size_t total = 0;
  for (const auto& v : sol->v)
    for (const auto& so : v.sorties)
      if (so.stops.size() >= kMinStops) total += so.stops.size();
  if (total == 0) return absl::OkStatus();
  NullProgressSink sink;
  for (int v = 0; v < in.vehicles; ++v) {
    VehicleState& vs = sol->v[v];
    for (size_t s = 0; s < vs.sorties.size(); ++s) {
      SortieState& so = vs.sorties[s];
      if (so.stops.size() < kMinStops) continue;
      const bool open = IsOpen(in, vs, s);
      std::vector<int> nodes;
      nodes.push_back(in.Depot(v));
      nodes.insert(nodes.end(), so.stops.begin(), so.stops.end());
      SortieCost view(in.cost, nodes, open, 2 * so.cost + 1);
      TspOptions o;
      o.seed = seed + static_cast<uint64_t>(v) * 131 + s;
      o.time_budget_s =
          std::max(1e-3, budget_s * static_cast<double>(so.stops.size()) /
                             static_cast<double>(total));
      if (max_iterations > 0) {
        o.max_iterations = max_iterations;
        o.time_budget_s = std::max(o.time_budget_s, 60.0);
      }
      auto tsp = SolveTsp(view, o, cancel, sink);
      if (!tsp.ok()) return tsp.status();
      // Rotate to the depot (node 0) and read the order; the open variant
      // runs depot -> stops -> dummy, in either direction.
      std::vector<int> t = tsp->tour;
      std::rotate(t.begin(), std::find(t.begin(), t.end(), 0), t.end());
      const int dummy = static_cast<int>(nodes.size());
      if (open && !t.empty() && t[1] == dummy)
        std::reverse(t.begin() + 1, t.end());
      SortieState trial;
      for (size_t i = 1; i < t.size(); ++i)
        if (t[i] != dummy) trial.stops.push_back(nodes[t[i]]);
      EvaluateSortie(in, in.Depot(v), open, &trial);
      const bool in_range = !in.hard || trial.range <= in.Limit(v) + 1e-9 ||
                            trial.range <= so.range;
      const double old_score =
          so.cost + in.penalty * std::max(0.0, so.range - in.Limit(v));
      const double new_score =
          trial.cost + in.penalty * std::max(0.0, trial.range - in.Limit(v));
      if (in_range && new_score < old_score - 1e-9) so = std::move(trial);
    }
    EvaluateVehicle(in, v, &vs);
  }
  return absl::OkStatus();
}

}  // namespace vantage::routing::fleet_internal
