#include "core/routing/tsp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <numeric>
#include <random>

#include "core/common/strings.h"

namespace vantage::routing {

namespace {

// Moves must gain more than this to be applied, so rounding noise cannot
// make the search cycle.
constexpr double kEps = 1e-9;

// Tour as an array plus the position of every stop, with 2-opt and Or-opt
// moves driven by a don't-look-bit queue (Bentley 1992).
class LocalSearch {
 public:
  LocalSearch(const CostModel& cost, const std::vector<std::vector<int>>& nb,
              bool or_opt)
      : cost_(cost), nb_(nb), or_opt_(or_opt), n_(cost.size()) {
    pos_.resize(static_cast<size_t>(n_));
    queued_.assign(static_cast<size_t>(n_), 0);
  }

  void SetTour(const std::vector<int>& tour) {
    tour_ = tour;
    for (int i = 0; i < n_; ++i) pos_[At(i)] = i;
  }
  const std::vector<int>& tour() const { return tour_; }

  void PushAll() {
    for (const int v : tour_) Push(v);
  }
  void Push(int v) {
    if (!queued_[static_cast<size_t>(v)]) {
      queued_[static_cast<size_t>(v)] = 1;
      queue_.push_back(v);
    }
  }

  // Runs moves until the queue is empty; returns the total change in length
  // (<= 0).
  double Run() {
    double delta = 0;
    while (!queue_.empty()) {
      const int v = queue_.front();
      queue_.pop_front();
      queued_[static_cast<size_t>(v)] = 0;
      double d = 0;
      while ((d = TryTwoOpt(v)) < 0 || (or_opt_ && (d = TryOrOpt(v)) < 0)) {
        delta += d;
      }
    }
    return delta;
  }

  // Segment-local double bridge: cuts the tour at a random position and at
  // two more positions within a window after it, and swaps the two middle
  // segments (A B C D -> A C B D).
  // Returns the change in length; queues the touched stops.
  double Kick(std::mt19937_64& rng) {
    const int window = std::min(n_ - 1, 60);
    std::uniform_int_distribution<int> start_dist(0, n_ - 1);
    std::rotate(tour_.begin(), tour_.begin() + start_dist(rng), tour_.end());
    // Cuts after positions 0 < j < k <= window: A = [0], B = (0, j],
    // C = (j, k], D = the rest.
    std::uniform_int_distribution<int> cut(1, window);
    int j = 0, k = 0;
    do {
      j = cut(rng);
      k = cut(rng);
    } while (j == k);
    if (j > k) std::swap(j, k);
    const int i = 0;
    // Edges (i,i+1), (j,j+1), (k,k+1) become (i,j+1), (k,i+1), (j,k+1).
    const int a = tour_[i], a1 = tour_[i + 1];
    const int b = tour_[j], b1 = tour_[j + 1];
    const int e = tour_[k], e1 = tour_[(k + 1) % n_];
    const double before = C(a, a1) + C(b, b1) + C(e, e1);
    const double after = C(a, b1) + C(e, a1) + C(b, e1);
    std::rotate(tour_.begin() + i + 1, tour_.begin() + j + 1,
                tour_.begin() + k + 1);
    for (int p = 0; p < n_; ++p) pos_[At(p)] = p;
    for (const int v : {a, a1, b, b1, e, e1}) Push(v);
    return after - before;
  }

 private:
  size_t At(int i) const {
    return static_cast<size_t>(tour_[static_cast<size_t>(i)]);
  }
  double C(int a, int b) const { return cost_.Cost(a, b); }
  int Next(int v) const {
    const int p = pos_[static_cast<size_t>(v)] + 1;
    return tour_[static_cast<size_t>(p == n_ ? 0 : p)];
  }
  int Prev(int v) const {
    const int p = pos_[static_cast<size_t>(v)] - 1;
    return tour_[static_cast<size_t>(p < 0 ? n_ - 1 : p)];
  }

  // Reverses the tour from position i forward to position j (circular).
  // Reverses the complement instead when that is shorter: the same cycle.
  void Reverse(int i, int j) {
    int len = (j - i + n_) % n_ + 1;
    if (2 * len > n_) {
      const int ni = (j + 1) % n_;
      const int nj = (i - 1 + n_) % n_;
      i = ni;
      j = nj;
      len = n_ - len;
    }
    for (int s = 0; s < len / 2; ++s) {
      const size_t pi = static_cast<size_t>(i);
      const size_t pj = static_cast<size_t>(j);
      std::swap(tour_[pi], tour_[pj]);
      pos_[static_cast<size_t>(tour_[pi])] = i;
      pos_[static_cast<size_t>(tour_[pj])] = j;
      i = (i + 1) % n_;
      j = (j - 1 + n_) % n_;
    }
  }

  // Tries 2-opt moves that add an edge (v, c) for a candidate c.
  double TryTwoOpt(int v) {
    for (int dir = 0; dir < 2; ++dir) {
      const int a = v;
      const int b = dir == 0 ? Next(a) : Prev(a);
      const double ab = C(a, b);
      for (const int c : nb_[static_cast<size_t>(a)]) {
        const double ac = C(a, c);
        if (ac >= ab - kEps) break;  // neighbours are sorted
        const int d = dir == 0 ? Next(c) : Prev(c);
        if (c == b || d == a) continue;
        const double delta = ac + C(b, d) - ab - C(c, d);
        if (delta < -kEps) {
          // dir 0: a b ... c d -> a c ... b d: reverse b..c.
          // dir 1: d c ... b a -> reverse a..d seen forward: b a .. d c ->
          //        b d .. a c.
          if (dir == 0) {
            Reverse(pos_[static_cast<size_t>(b)], pos_[static_cast<size_t>(c)]);
          } else {
            Reverse(pos_[static_cast<size_t>(a)], pos_[static_cast<size_t>(d)]);
          }
          for (const int x : {a, b, c, d}) Push(x);
          return delta;
        }
      }
    }
    return 0;
  }

  // Tries to move the segment of 1..3 stops that starts at v to between two
  // adjacent stops x, y near one of its ends, in either orientation.
  double TryOrOpt(int v) {
    if (n_ < 8) return 0;
    for (int len = 1; len <= 3; ++len) {
      const int s1 = v;
      const int p0 = pos_[static_cast<size_t>(s1)];
      const int sl = tour_[static_cast<size_t>((p0 + len - 1) % n_)];
      const int p = Prev(s1);
      const int nx = Next(sl);
      const double removal = C(p, s1) + C(sl, nx) - C(p, nx);
      if (removal <= kEps) continue;
      const auto in_segment = [&](int x) {
        return (pos_[static_cast<size_t>(x)] - p0 + n_) % n_ < len;
      };
      for (const int end : {s1, sl}) {
        for (const int c : nb_[static_cast<size_t>(end)]) {
          if (C(end, c) >= removal - kEps) break;
          if (in_segment(c)) continue;
          for (int side = 0; side < 2; ++side) {
            const int x = side == 0 ? c : Prev(c);
            const int y = side == 0 ? Next(c) : c;
            if (in_segment(x) || in_segment(y)) continue;
            const double xy = C(x, y);
            const double fwd = C(x, s1) + C(sl, y) - xy;
            const double rev = C(x, sl) + C(s1, y) - xy;
            const bool reversed = rev < fwd;
            const double delta = std::min(fwd, rev) - removal;
            if (delta < -kEps) {
              MoveSegment(p0, len, x, reversed);
              for (const int t : {p, nx, s1, sl, x, y}) Push(t);
              return delta;
            }
          }
        }
      }
    }
    return 0;
  }

  // Rebuilds the tour as nx .. x, segment (maybe reversed), y .. p.
  void MoveSegment(int p0, int len, int x, bool reversed) {
    scratch_.clear();
    std::vector<int> seg;
    for (int i = 0; i < len; ++i)
      seg.push_back(tour_[static_cast<size_t>((p0 + i) % n_)]);
    if (reversed) std::reverse(seg.begin(), seg.end());
    int q = (p0 + len) % n_;  // position of nx
    const int px = pos_[static_cast<size_t>(x)];
    while (true) {
      scratch_.push_back(tour_[static_cast<size_t>(q)]);
      if (q == px) break;
      q = (q + 1) % n_;
    }
    scratch_.insert(scratch_.end(), seg.begin(), seg.end());
    q = (px + 1) % n_;
    while (q != p0) {
      scratch_.push_back(tour_[static_cast<size_t>(q)]);
      q = (q + 1) % n_;
    }
    tour_.swap(scratch_);
    for (int i = 0; i < n_; ++i) pos_[At(i)] = i;
  }

  const CostModel& cost_;
  const std::vector<std::vector<int>>& nb_;
  const bool or_opt_;
  const int n_;
  std::vector<int> tour_;
  std::vector<int> pos_;
  std::vector<int> scratch_;
  std::deque<int> queue_;
  std::vector<char> queued_;
};

std::vector<int> RotateToZero(std::vector<int> tour) {
  const auto it = std::find(tour.begin(), tour.end(), 0);
  std::rotate(tour.begin(), it, tour.end());
  return tour;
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

double ImproveTour(const CostModel& cost,
                   const std::vector<std::vector<int>>& neighbours,
                   std::vector<int>* tour) {
  if (cost.size() >= 4) {
    LocalSearch ls(cost, neighbours, /*or_opt=*/true);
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
  if (cost.size() >= 4) {
    LocalSearch ls(cost, neighbours, /*or_opt=*/false);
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
  const auto elapsed = [&] {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };

  if (n <= 3) {
    TspSolution sol = TrivialTsp(cost);
    sol.solve_time_s = elapsed();
    progress.Report("improve", 1.0, "trivial instance");
    return sol;
  }
  TspSolution sol;

  std::mt19937_64 rng(options.seed);
  progress.Report("construct", 0.0, StrCat(n, " stops"));
  const auto nb = NearestNeighbourLists(cost, options.neighbours);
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

  LocalSearch ls(cost, nb, /*or_opt=*/true);
  ls.SetTour(tour);
  ls.PushAll();
  ls.Run();
  std::vector<int> best = ls.tour();
  double best_len = ClosedTourLength(cost, best);

  const int64_t max_iter =
      options.max_iterations > 0
          ? options.max_iterations
          : std::min<int64_t>(200000, 50 * static_cast<int64_t>(n));
  sol.outcome = TspOutcome::kIterationLimit;
  double last_report = elapsed();
  double cur_len = best_len;
  int64_t it = 0;
  for (; it < max_iter; ++it) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    const double t = elapsed();
    if (t >= options.time_budget_s) {
      sol.outcome = TspOutcome::kTimeBudget;
      break;
    }
    if (t - last_report >= 0.1) {
      last_report = t;
      const double frac =
          std::max(static_cast<double>(it) / static_cast<double>(max_iter),
                   t / options.time_budget_s);
      progress.Report(
          "improve", std::min(1.0, frac),
          fmt::format("length {:.1f} after {} rounds", best_len, it));
    }
    cur_len = best_len + ls.Kick(rng);
    cur_len += ls.Run();
    if (cur_len <= best_len + kEps) {
      // Keep plateau moves too: they let the search drift off a local optimum.
      if (cur_len < best_len - kEps) best_len = cur_len;
      best = ls.tour();
    } else {
      ls.SetTour(best);
    }
  }
  sol.iterations = it;
  sol.tour = RotateToZero(best);
  sol.length = ClosedTourLength(cost, sol.tour);
  sol.solve_time_s = elapsed();
  progress.Report("improve", 1.0,
                  fmt::format("length {:.1f} after {} rounds", sol.length, it));
  return sol;
}

}  // namespace vantage::routing
