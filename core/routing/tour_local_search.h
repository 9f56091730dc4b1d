#pragma once

// Local search moves on one closed tour, shared by the TSP solver
// (tsp_solver.h) and its tests: 2-opt, Or-opt, Or-3opt (segment insertion)
// and a Lin-Kernighan-style variable-depth move, all driven by candidate
// lists and a don't-look-bit queue (Bentley 1992, "Fast algorithms for
// geometric traveling salesman problems", sec. 3-4).
//
// Representation: an array tour plus the position of every stop. Every
// change is a sequence of 2-opt "flips" (reversal of the shorter side, O(n)
// worst case, as Applegate et al. use for n up to ~10^4 before 2-level lists
// pay off), and every flip can be journalled so a rejected iterated-local-
// search round is undone exactly (the array, not just the cycle, returns to
// its earlier state).
//
// Not thread safe; one instance per solve. Holds references to the cost
// model and candidate lists, which must outlive it.

#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include "core/routing/cost_model.h"

namespace vantage::routing {

// Which move families Run() tries, in this order, at each queued stop.
struct MoveSet {
  bool two_opt = true;
  bool or_opt = true;    // segments of 1..3 stops, both orientations
  bool or_3opt = false;  // segment insertion of any length, 3 orientations
  bool lk = false;       // variable-depth flip sequences (depth <= lk_depth)
  int lk_depth = 12;     // flips per chain
};

class TourLocalSearch {
 public:
  // `candidates[v]`: candidate neighbours of v, ascending by Cost(v, .).
  TourLocalSearch(const CostModel& cost,
                  const std::vector<std::vector<int>>& candidates,
                  MoveSet moves);

  void set_moves(MoveSet moves) { moves_ = moves; }

  // Replaces the tour (a permutation of 0..n-1, n = cost.size() >= 5).
  void SetTour(const std::vector<int>& tour);
  const std::vector<int>& tour() const { return tour_; }
  int Next(int v) const {
    const int p = pos_[static_cast<size_t>(v)] + 1;
    return tour_[static_cast<size_t>(p == n_ ? 0 : p)];
  }
  int Prev(int v) const {
    const int p = pos_[static_cast<size_t>(v)] - 1;
    return tour_[static_cast<size_t>(p < 0 ? n_ - 1 : p)];
  }

  // Queues v (clears its don't-look bit).
  void Push(int v);
  void PushAll();

  // Applies improving moves until the queue is empty, or until
  // `should_stop()` (polled every 64 queued stops) returns true. Returns the
  // change in closed-tour length (<= 0).
  template <typename StopFn>
  double Run(StopFn should_stop) {
    double delta = 0;
    int polls = 0;
    while (!queue_.empty()) {
      if (++polls == 64) {
        polls = 0;
        if (should_stop()) break;
      }
      const int v = queue_.front();
      queue_.pop_front();
      queued_[static_cast<size_t>(v)] = 0;
      double d = 0;
      while ((d = ImproveAt(v)) < 0) delta += d;
    }
    return delta;
  }
  double Run() {
    return Run([] { return false; });
  }

  // One improving move that involves stop v, of the first family in MoveSet
  // order that has one; returns its (negative) gain, or 0 when none.
  double ImproveAt(int v);

  // Individual move families at v (for tests); each applies its first
  // improving move and returns the change (< 0), or returns 0.
  double TryTwoOpt(int v);
  double TryOrOpt(int v);
  double TryOr3Opt(int v);
  double TryLinKernighan(int v);

  // Segment-local double bridge (Johnson & McGeoch 1997, sec. 3.4.2 with
  // the "local" variant of Applegate et al. 2003): picks a random stop a1
  // and two consecutive segments A, B of 1..max_segment stops after it, and
  // swaps them (a1 A B c2 -> a1 B A c2). Queues the six endpoints. Returns
  // the change in length. Needs n >= 8.
  double Kick(std::mt19937_64& rng, int max_segment);

  // Journal of flips since StartJournal(); Undo() reverts them all (exactly
  // restoring the array), Commit() forgets them.
  void StartJournal();
  void Undo();
  void Commit();

 private:
  double C(int a, int b) const { return cost_.Cost(a, b); }
  // Successor / predecessor / between in the orientation `fwd`.
  int Succ(int v, bool fwd) const { return fwd ? Next(v) : Prev(v); }
  int Pred(int v, bool fwd) const { return fwd ? Prev(v) : Next(v); }
  // True when b lies on the path from a forward to c (inclusive).
  bool Between(int a, int b, int c, bool fwd) const;

  // Reverses array positions i..j (circular, inclusive) or the complement,
  // whichever is shorter; journalled.
  void ReversePositions(int i, int j);
  // 2-opt: removes tour edges (a, b) and (c, d), adds (a, c) and (b, d).
  // Needs b = Succ(a), d = Succ(c) in one orientation.
  void Move2(int a, int b, int c, int d);
  // With a1 A B c2 in orientation fwd (A = a2..b1, B = b2..c1), rebuilds
  // it as a1 B' A' c2, where ' is optional reversal.
  void SwapBlocks(int a1, int a2, int b1, int b2, int c1, int c2,
                  bool reverse_a, bool reverse_b);

  // Lin-Kernighan step: t1 fixed, (t1, t2) the tour edge to break next;
  // `gain` = removed - added so far, without the closing edge. Returns true
  // when the chain holds an improving prefix (lk_best_gain_ > 0).
  bool LkStep(int depth, int t1, int t2, double gain);

  const CostModel& cost_;
  const std::vector<std::vector<int>>& cand_;
  // cand_cost_[v][k] = Cost(v, cand_[v][k]): the scans read it far more
  // often than anything else.
  std::vector<std::vector<double>> cand_cost_;
  MoveSet moves_;
  const int n_;
  std::vector<int> tour_;
  std::vector<int> pos_;
  std::deque<int> queue_;
  std::vector<char> queued_;

  bool journal_on_ = false;
  std::vector<std::pair<int, int>> journal_;

  // Lin-Kernighan state of the current chain.
  struct LkFlip {
    int a, b, c, d;
  };
  std::vector<LkFlip> lk_flips_;
  std::vector<std::pair<int, int>> lk_added_;
  double lk_best_gain_ = 0;
  size_t lk_best_depth_ = 0;
};

}  // namespace vantage::routing
