// Evaluation, greedy insertion, intra-sortie local search and sortie merging
// of the fleet solver (core/routing/fleet_internal.h).

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/routing/fleet_internal.h"

namespace vantage::routing::fleet_internal {

namespace {
constexpr double kEps = 1e-9;

double Excess(double used, double limit) {
  return used > limit ? used - limit : 0.0;
}
}  // namespace

Legs::Legs(const CostModel& model, const CancelToken* cancel)
    : model_(&model), n_(static_cast<size_t>(model.size())) {
  if (model.size() <= kMaxDense) {
    // Costs are symmetric (CostModel's contract): half the evaluations.
    auto dense = std::make_shared<std::vector<double>>(n_ * n_, 0.0);
    for (size_t i = 0; i < n_; ++i) {
      // Seconds for a few thousand stops: stay cancellable. A cancelled
      // fill is incomplete; SolveFleet returns Cancelled right after.
      if (cancel != nullptr && (i & 31) == 0 && cancel->IsCancelled()) break;
      for (size_t j = i + 1; j < n_; ++j) {
        const double c = model.Cost(static_cast<int>(i), static_cast<int>(j));
        (*dense)[i * n_ + j] = c;
        (*dense)[j * n_ + i] = c;
      }
    }
    dense_ = std::move(dense);
  }
}

Instance::Instance(const FleetProblem& problem, const CostModel& c,
                   const CostModel& r, const CancelToken* cancel)
    : p(&problem),
      cost(c, cancel),
      range(&c == &r ? cost : Legs(r, cancel)),
      same_range(&c == &r),
      n(c.size()),
      vehicles(static_cast<int>(problem.vehicle_depot.size())),
      stop_count(c.size() - problem.depot_count),
      hard(problem.range_mode == RangeMode::kHard),
      max_sorties(problem.range_mode == RangeMode::kHard ? problem.max_sorties
                                                         : 1),
      min_max(problem.objective == FleetObjective::kMinMax),
      penalty(problem.range_mode == RangeMode::kPenalty ? problem.range_penalty
                                                        : 0.0) {
  near.resize(static_cast<size_t>(n));
  std::vector<int> others;
  for (int u = problem.depot_count; u < n; ++u) {
    if (cancel != nullptr && (u & 31) == 0 && cancel->IsCancelled()) break;
    others.clear();
    for (int w = problem.depot_count; w < n; ++w)
      if (w != u) others.push_back(w);
    const size_t k = std::min<size_t>(others.size(), kNearInsert);
    std::partial_sort(others.begin(), others.begin() + k, others.end(),
                      [&](int a, int b) {
                        const double ca = cost(u, a), cb = cost(u, b);
                        return ca < cb || (ca == cb && a < b);
                      });
    near[u].assign(others.begin(), others.begin() + k);
  }
}

void EvaluateSortie(const Instance& in, int depot, bool open, SortieState* s) {
  double c = 0, r = 0;
  int prev = depot;
  for (int u : s->stops) {
    c += in.cost(prev, u);
    r += in.range(prev, u);
    prev = u;
  }
  if (!open) {
    c += in.cost(prev, depot);
    r += in.range(prev, depot);
  }
  s->cost = c;
  s->range = r;
}

void EvaluateVehicle(const Instance& in, int v, VehicleState* vs) {
  std::erase_if(vs->sorties,
                [](const SortieState& s) { return s.stops.empty(); });
  vs->count = 0;
  vs->cost = 0;
  vs->excess = 0;
  const int depot = in.Depot(v);
  for (size_t s = 0; s < vs->sorties.size(); ++s) {
    EvaluateSortie(in, depot, IsOpen(in, *vs, s), &vs->sorties[s]);
    vs->count += static_cast<int>(vs->sorties[s].stops.size());
    vs->cost += vs->sorties[s].cost;
    vs->excess += Excess(vs->sorties[s].range, in.Limit(v));
  }
  if (vs->sorties.size() > 1)
    vs->cost +=
        in.p->sortie_overhead * static_cast<double>(vs->sorties.size() - 1);
}

Value Evaluate(const Instance& in, const Solution& s) {
  Value out;
  double total = 0, worst = 0;
  for (const auto& v : s.v) {
    const double score = v.Score(in);
    total += score;
    worst = std::max(worst, score);
  }
  if (in.min_max) {
    out.primary = worst;
    out.secondary = total;
  } else {
    out.primary = total;
  }
  return out;
}

bool Better(const Value& a, const Value& b) {
  const double tol = 1e-9 * std::max(1.0, std::abs(b.primary));
  if (a.primary < b.primary - tol) return true;
  if (a.primary > b.primary + tol) return false;
  return a.secondary < b.secondary - 1e-9 * std::max(1.0, b.secondary);
}

double Scalar(const Instance& in, const Value& v) {
  // The tie-breaker weight is small enough that it never buys a longer
  // makespan by more than 1e-3 of the total per unit, yet breaks plateaus.
  return in.min_max ? v.primary + 1e-3 * v.secondary : v.primary;
}

bool Feasible(const Instance& in, const Solution& s) {
  for (int v = 0; v < in.vehicles; ++v) {
    const auto& vs = s.v[v];
    if (vs.count < in.p->min_stops_per_vehicle ||
        vs.count > in.p->max_stops_per_vehicle)
      return false;
    if (static_cast<int>(vs.sorties.size()) > in.max_sorties) return false;
    if (in.hard)
      for (const auto& so : vs.sorties)
        if (so.range > in.Limit(v) * (1 + 1e-12) + kEps) return false;
  }
  return true;
}

bool GreedyInsert(const Instance& in, const std::vector<int>& stops,
                  double blink, std::mt19937_64* rng, Solution* sol,
                  std::vector<char>* touched) {
  std::uniform_real_distribution<double> unit(0, 1);
  // Blinks (each candidate skipped with probability `blink`) drawn as
  // geometric gaps: one random number per blink, not per candidate.
  const double log_keep = blink > 0 ? std::log(1 - blink) : 0;
  auto next_blink = [&]() -> int64_t {
    if (blink <= 0) return std::numeric_limits<int64_t>::max();
    return static_cast<int64_t>(std::log(std::max(1e-300, unit(*rng))) /
                                log_keep);
  };
  int64_t until_blink = next_blink();
  const int min_stops = in.p->min_stops_per_vehicle;
  const int max_stops = in.p->max_stops_per_vehicle;
  const bool granular = in.stop_count > Instance::kGranular;
  struct Loc {
    int v = -1, s = -1, pos = -1;
  };
  std::vector<Loc> loc;
  auto index_vehicle = [&](int v) {
    const auto& vs = sol->v[v];
    for (size_t s = 0; s < vs.sorties.size(); ++s)
      for (size_t i = 0; i < vs.sorties[s].stops.size(); ++i)
        loc[vs.sorties[s].stops[i]] = {v, static_cast<int>(s),
                                       static_cast<int>(i)};
  };
  if (granular) {
    loc.resize(static_cast<size_t>(in.n));
    for (int v = 0; v < in.vehicles; ++v) index_vehicle(v);
  }
  int deficit = 0;
  double makespan = 0;
  for (const auto& v : sol->v) {
    deficit += std::max(0, min_stops - v.count);
    makespan = std::max(makespan, v.Score(in));
  }
  int remaining = static_cast<int>(stops.size());
  std::vector<char> allowed(static_cast<size_t>(in.vehicles));
  for (int u : stops) {
    // Once the stops left are just enough to lift every drone to its
    // minimum, only those drones may take them (mTSPLib's lower bound).
    const bool forced = deficit > 0 && remaining <= deficit;
    for (int v = 0; v < in.vehicles; ++v)
      allowed[v] = sol->v[v].count < max_stops &&
                   (!forced || sol->v[v].count < min_stops);
    struct Best {
      double raise = Instance::kInf;  // makespan increase (min_max)
      double delta = Instance::kInf;  // score increase
      int v = -1;
      int sortie = -1;  // -1: a new sortie
      int pos = 0;
      double dc = 0, dr = 0;
    } best;
    auto consider = [&](int v, int sortie, int pos, double dc, double dr,
                        double dscore) {
      const double score = sol->v[v].Score(in) + dscore;
      const double raise = in.min_max ? std::max(0.0, score - makespan) : 0.0;
      if (raise < best.raise - kEps ||
          (raise <= best.raise + kEps && dscore < best.delta)) {
        best = {raise, dscore, v, sortie, pos, dc, dr};
      }
    };
    // Before stops[pos] of sortie s of drone v (pos == size: at the end).
    auto try_pos = [&](int v, int s, int pos) {
      if (until_blink-- <= 0) {
        until_blink = next_blink();
        return;
      }
      const VehicleState& vs = sol->v[v];
      const SortieState& so = vs.sorties[s];
      const bool open = IsOpen(in, vs, s);
      const int d = in.Depot(v);
      const int k = static_cast<int>(so.stops.size());
      const int prev = pos > 0 ? so.stops[pos - 1] : d;
      const int next = pos < k ? so.stops[pos] : (open ? -1 : d);
      double dc = in.cost(prev, u), dr;
      if (next >= 0) dc += in.cost(u, next) - in.cost(prev, next);
      if (in.same_range) {
        dr = dc;
      } else {
        dr = in.range(prev, u);
        if (next >= 0) dr += in.range(u, next) - in.range(prev, next);
      }
      const double limit = in.Limit(v);
      if (in.hard && so.range + dr > limit + kEps) return;
      const double dex =
          in.hard ? 0.0
                  : Excess(so.range + dr, limit) - Excess(so.range, limit);
      consider(v, s, pos, dc, dr, dc + in.penalty * dex);
    };
    if (granular) {
      for (int w : in.near[u]) {
        const Loc& l = loc[w];
        if (l.v < 0 || !allowed[l.v]) continue;
        try_pos(l.v, l.s, l.pos);
        try_pos(l.v, l.s, l.pos + 1);
      }
    }
    for (int v = 0; v < in.vehicles; ++v) {
      if (!allowed[v]) continue;
      VehicleState& vs = sol->v[v];
      const int d = in.Depot(v);
      const double limit = in.Limit(v);
      for (size_t s = 0; s < vs.sorties.size(); ++s) {
        const int k = static_cast<int>(vs.sorties[s].stops.size());
        if (granular) {
          // The depot's legs have no neighbour list: always try them.
          try_pos(v, static_cast<int>(s), 0);
          try_pos(v, static_cast<int>(s), k);
        } else {
          for (int pos = 0; pos <= k; ++pos)
            try_pos(v, static_cast<int>(s), pos);
        }
      }
      // A new sortie: the drone's first, or (hard mode) an extra one that
      // returns to the depot before the open last sortie.
      if (vs.sorties.empty() ||
          static_cast<int>(vs.sorties.size()) < in.max_sorties) {
        const bool open = vs.sorties.empty() && !in.p->return_to_depot;
        double dc = in.cost(d, u) + (open ? 0.0 : in.cost(u, d));
        const double dr = in.range(d, u) + (open ? 0.0 : in.range(u, d));
        if (!vs.sorties.empty()) dc += in.p->sortie_overhead;
        if (!in.hard || dr <= limit + kEps) {
          const double dex = in.hard ? 0.0 : Excess(dr, limit);
          consider(v, -1, 0, dc, dr, dc + in.penalty * dex);
        }
      }
    }
    if (best.v < 0) return false;
    VehicleState& vs = sol->v[best.v];
    const double limit = in.Limit(best.v);
    if (best.sortie < 0) {
      SortieState so;
      so.stops = {u};
      so.cost = best.dc - (vs.sorties.empty() ? 0.0 : in.p->sortie_overhead);
      so.range = best.dr;
      vs.excess += Excess(so.range, limit);
      const size_t at = vs.sorties.empty() ? 0 : vs.sorties.size() - 1;
      vs.sorties.insert(vs.sorties.begin() + static_cast<ptrdiff_t>(at),
                        std::move(so));
    } else {
      SortieState& so = vs.sorties[best.sortie];
      vs.excess -= Excess(so.range, limit);
      so.stops.insert(so.stops.begin() + best.pos, u);
      so.cost += best.dc;
      so.range += best.dr;
      vs.excess += Excess(so.range, limit);
    }
    if (granular) index_vehicle(best.v);
    vs.cost += best.dc;
    if (touched) (*touched)[best.v] = 1;
    if (vs.count < min_stops) --deficit;
    ++vs.count;
    --remaining;
    makespan = std::max(makespan, vs.Score(in));
  }
  return true;
}

namespace {

// Cost change of replacing legs (a,b),(c,d) by (a,c),(b,d) (2-opt), with
// d == -1 for an open end.
template <typename L>
double TwoOptDelta(const L& legs, int a, int b, int c, int d) {
  double delta = legs(a, c) - legs(a, b);
  if (d >= 0) delta += legs(b, d) - legs(c, d);
  return delta;
}

// Cost change of moving the segment first..last (between prev and next) to
// between p and q (q == -1: an open end), reversed when `rev`.
template <typename L>
double OrOptDelta(const L& legs, int prev, int first, int last, int next, int p,
                  int q, bool rev) {
  double delta = -legs(prev, first);
  if (next >= 0) delta += legs(prev, next) - legs(last, next);
  const int head = rev ? last : first, tail = rev ? first : last;
  delta += legs(p, head);
  if (q >= 0) delta += legs(tail, q) - legs(p, q);
  return delta;
}

}  // namespace

void ImproveSortie(const Instance& in, int v, size_t s, VehicleState* vs,
                   const std::vector<char>* active) {
  SortieState& so = vs->sorties[s];
  const bool open = IsOpen(in, *vs, s);
  const int d = in.Depot(v);
  const double limit = in.Limit(v);
  // a = depot, stops..., depot (closed) or depot, stops... (open).
  std::vector<int> a;
  a.reserve(so.stops.size() + 2);
  a.push_back(d);
  a.insert(a.end(), so.stops.begin(), so.stops.end());
  if (!open) a.push_back(d);
  const int len = static_cast<int>(a.size());
  // Short sorties scan every move; long ones only moves that create a leg
  // to one of a stop's kNear nearest stops (neighbour lists, as in
  // Johnson & McGeoch's 2-opt), which finds nearly the same local optimum
  // in O(len * kNear) per pass instead of O(len^2).
  const bool full = len <= 40;
  std::vector<int> pos;
  auto reindex = [&] {
    if (full) return;
    if (pos.empty()) pos.assign(static_cast<size_t>(in.n), -1);
    for (int i = 1; i < len; ++i)
      if (a[i] != d) pos[a[i]] = i;
  };
  reindex();
  auto at = [&](int i) { return i < len ? a[i] : -1; };
  // Accepts a move when it lowers the drone's score and keeps the range.
  auto accept = [&](double dc, double dr) {
    if (in.hard) return dc < -kEps && so.range + dr <= limit + kEps;
    const double dex = Excess(so.range + dr, limit) - Excess(so.range, limit);
    return dc + in.penalty * dex < -kEps;
  };
  const int jmax = open ? len - 1 : len - 2;
  std::function<void(int)> touched_ends;  // set by the don't-look-bit loop
  // 2-opt: reverse a[i+1..j], 0 <= i, i + 2 <= j <= jmax.
  auto try_two_opt = [&](int i, int j) {
    if (i > j) std::swap(i, j);
    if (i < 0 || j > jmax || j < i + 2) return false;
    const double dc = TwoOptDelta(in.cost, a[i], a[i + 1], a[j], at(j + 1));
    if (dc > -kEps && in.same_range) return false;
    const double dr =
        in.same_range ? dc
                      : TwoOptDelta(in.range, a[i], a[i + 1], a[j], at(j + 1));
    if (!accept(dc, dr)) return false;
    if (touched_ends) {
      touched_ends(a[i]);
      touched_ends(a[i + 1]);
      touched_ends(a[j]);
      touched_ends(at(j + 1));
    }
    std::reverse(a.begin() + i + 1, a.begin() + j + 1);
    so.cost += dc;
    so.range += dr;
    reindex();
    return true;
  };
  const int last_stop = open ? len - 1 : len - 2;
  // Or-opt: move a[i..i+l-1] (stops) to between a[j] and a[j+1].
  auto try_or_opt = [&](int i, int l, int j) {
    const int e = i + l - 1;
    if (i < 1 || e > last_stop || j < 0 || j >= len) return false;
    if (j >= i - 1 && j <= e) return false;
    const int p = a[j], q = at(j + 1);
    if (q < 0 && !open) return false;
    const int prev = a[i - 1], next = at(e + 1);
    for (int rev = 0; rev < 2; ++rev) {
      if (l == 1 && rev) break;
      const double dc = OrOptDelta(in.cost, prev, a[i], a[e], next, p, q, rev);
      if (dc > -kEps && in.same_range) continue;
      const double dr = in.same_range ? dc
                                      : OrOptDelta(in.range, prev, a[i], a[e],
                                                   next, p, q, rev);
      if (!accept(dc, dr)) continue;
      if (touched_ends) {
        for (int x : {prev, a[i], a[e], next, p, q}) touched_ends(x);
      }
      std::vector<int> seg(a.begin() + i, a.begin() + e + 1);
      if (rev) std::reverse(seg.begin(), seg.end());
      std::vector<int> b;
      b.reserve(a.size());
      for (int k = 0; k < len; ++k) {
        if (k >= i && k <= e) continue;
        b.push_back(a[k]);
        if (k == j) b.insert(b.end(), seg.begin(), seg.end());
      }
      a.swap(b);
      so.cost += dc;
      so.range += dr;
      reindex();
      return true;
    }
    return false;
  };
  bool improved = true;
  int rounds = 0;
  while (improved && rounds++ < 200) {
    improved = false;
    if (full) {
      for (int i = 0; i + 2 <= jmax; ++i)
        for (int j = i + 2; j <= jmax; ++j) improved |= try_two_opt(i, j);
      for (int l = 1; l <= 3; ++l)
        for (int i = 1; i + l - 1 <= last_stop; ++i)
          for (int j = 0; j < len; ++j) improved |= try_or_opt(i, l, j);
      continue;
    }
    // Don't-look bits (Bentley 1992): only stops whose legs changed are
    // examined; a move wakes up the stops at the ends of its new legs.
    const int kNearLs =
        std::min<int>(Instance::kNear, static_cast<int>(in.near[a[1]].size()));
    std::vector<int> queue;
    std::vector<char> queued(static_cast<size_t>(in.n), 0);
    auto wake = [&](int u) {
      if (u >= 0 && u != d && !queued[u]) {
        queued[u] = 1;
        queue.push_back(u);
      }
    };
    bool depot_active = active == nullptr;
    for (int i = 1; i < len; ++i) {
      if (active == nullptr || (*active)[a[i]]) {
        wake(a[i]);
        if (i == 1 || i >= len - 2) depot_active = true;
      }
    }
    touched_ends = [&](int x) { wake(x); };
    // Depot legs have no neighbour list: scan them in full.
    if (depot_active)
      for (int j = 2; j <= jmax; ++j) try_two_opt(0, j);
    while (!queue.empty()) {
      const int u = queue.back();
      queue.pop_back();
      queued[u] = 0;
      const int i = pos[u];
      if (i < 0 || i >= len || a[i] != u) continue;
      for (int t = 0; t < kNearLs; ++t) {
        const int w = in.near[u][t];
        const int j = pos[w];
        if (j < 0 || j >= len || a[j] != w) continue;  // another sortie
        // New leg u-w: 2-opt removing the legs after both or before both.
        bool moved = try_two_opt(i, j) || try_two_opt(i - 1, j - 1);
        // Or-opt: a segment starting or ending at u goes next to w.
        for (int l = 1; l <= 3 && !moved; ++l)
          moved = try_or_opt(i, l, j) || try_or_opt(i, l, j - 1) ||
                  try_or_opt(i - l + 1, l, j) ||
                  try_or_opt(i - l + 1, l, j - 1);
        if (moved) {
          wake(u);
          break;
        }
      }
    }
    break;
  }
  so.stops.assign(a.begin() + 1, open ? a.end() : a.end() - 1);
  EvaluateVehicle(in, v, vs);
}

void MergeSorties(const Instance& in, Solution* sol) {
  for (int v = 0; v < in.vehicles; ++v) {
    VehicleState& vs = sol->v[v];
    bool merged = true;
    while (merged && vs.sorties.size() > 1) {
      merged = false;
      for (size_t i = 0; i < vs.sorties.size() && !merged; ++i) {
        for (size_t j = 0; j < vs.sorties.size() && !merged; ++j) {
          if (i == j) continue;
          VehicleState trial = vs;
          auto& si = trial.sorties[i].stops;
          const auto& sj = trial.sorties[j].stops;
          si.insert(si.end(), sj.begin(), sj.end());
          trial.sorties[j].stops.clear();
          // Keep the merged sortie where the open one was, if either was.
          if (IsOpen(in, vs, j)) std::swap(trial.sorties[i], trial.sorties[j]);
          EvaluateVehicle(in, v, &trial);
          bool ok = trial.Score(in) <= vs.Score(in) + kEps;
          if (in.hard)
            for (const auto& so : trial.sorties)
              ok = ok && so.range <= in.Limit(v) + kEps;
          if (ok) {
            vs = std::move(trial);
            merged = true;
          }
        }
      }
    }
  }
}

FleetPlan ToPlan(const Instance& in, const Solution& s) {
  FleetPlan plan;
  plan.vehicles.resize(static_cast<size_t>(in.vehicles));
  double penalised_max = 0, penalised_sum = 0;
  for (int v = 0; v < in.vehicles; ++v) {
    const VehicleState& vs = s.v[v];
    VehiclePlan& vp = plan.vehicles[v];
    vp.depot = in.Depot(v);
    vp.cost = vs.cost;
    for (const auto& so : vs.sorties) {
      Sortie out;
      out.stops = so.stops;
      out.cost = so.cost;
      out.range_used = so.range;
      vp.sorties.push_back(std::move(out));
    }
    plan.total_cost += vs.cost;
    plan.max_cost = std::max(plan.max_cost, vs.cost);
    plan.range_excess += in.hard ? 0.0 : vs.excess;
    penalised_max = std::max(penalised_max, vs.Score(in));
    penalised_sum += vs.Score(in);
  }
  plan.objective = in.min_max ? penalised_max : penalised_sum;
  return plan;
}

}  // namespace vantage::routing::fleet_internal
