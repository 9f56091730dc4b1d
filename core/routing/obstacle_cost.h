#pragma once

// Obstacle-aware leg lengths for the routing solvers (issue 8, "Cost
// model"): a leg whose straight line is blocked by the inflated scene costs
// the length of the obstacle-avoiding detour of `repair` (paper 000 sec.
// 2.5, FindDetour in core/routing/obstacle_avoidance.h), so the matrix
// holds the flyable length.
//
// Lazy: nothing is computed up front. A leg is ray-tested (one Embree ray)
// and, if blocked, detoured the first time a solver asks for it; the
// solvers only ask for candidate legs (neighbour lists, move candidates),
// so a small fraction of the n^2 legs is ever touched. Results are cached.
//
// Symmetric by construction: the detour of {i, j} is always searched from
// min(i, j) to max(i, j) and reversed for the other direction.
//
// The straight 3D distance is an admissible lower bound of every leg
// (LowerBound), for neighbour-list construction without detours.
//
// Frame: scene CRS, metres. Thread safety: every const method may be called
// concurrently (the cache is a sharded, mutex-protected hash map; detours
// run outside the locks, a leg computed twice by racing threads keeps the
// first result). The RayCaster and the CancelToken are not owned and must
// outlive this object.

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/routing/cost_model.h"
#include "core/routing/obstacle_avoidance.h"
#include "core/visibility/ray_caster.h"

namespace vantage::routing {

struct ObstacleCostOptions {
  DetourParams detour;
  // A leg that cannot be detoured costs infeasible_factor * straight length
  // + infeasible_offset_m: finite (CostModel's contract) but never worth
  // flying; InfeasibleLegs() names them so a pipeline can refuse.
  double infeasible_factor = 100.0;
  double infeasible_offset_m = 1e6;
};

struct ObstacleCostStats {
  int64_t legs_queried = 0;   // distinct legs {i, j} looked at
  int64_t legs_blocked = 0;   // of which the straight line is blocked
  int64_t detours = 0;        // FindDetour searches run (blocked legs)
  int64_t infeasible = 0;     // blocked legs without a detour
  double detour_seconds = 0;  // wall time inside FindDetour, summed
};

class ObstacleAwareCost final : public CostModel {
 public:
  // `points` are the stops (metres); `inflated` is the scene dilated by the
  // safety distance (as for FindDetour). InvalidArgument for non-finite
  // points or bad options.
  static absl::StatusOr<std::unique_ptr<ObstacleAwareCost>> Create(
      std::vector<Eigen::Vector3d> points,
      const visibility::RayCaster& inflated, const ObstacleCostOptions& options,
      const CancelToken& cancel);

  int size() const override { return base_.size(); }
  // Flyable length of leg i-j, metres. After cancellation legs not yet
  // cached cost their straight length (the solver stops anyway).
  double Cost(int i, int j) const override;
  // The straight 3D distance: <= Cost(i, j), no scene query.
  double LowerBound(int i, int j) const { return base_.Cost(i, j); }
  // LowerBound as a CostModel, e.g. for NearestNeighbourLists: candidate
  // lists are built without a single scene query.
  const CostModel& lower_bound_model() const { return base_; }
  // The polyline a drone flies for leg i -> j: points[i], transit points,
  // points[j] (two points for a clear or infeasible leg).
  std::vector<Eigen::Vector3d> LegPath(int i, int j) const;
  DetourOutcome LegOutcome(int i, int j) const;
  // Legs found infeasible so far, as (min, max) pairs.
  std::vector<std::pair<int, int>> InfeasibleLegs() const;

  ObstacleCostStats stats() const;
  const std::vector<Eigen::Vector3d>& points() const { return base_.points(); }

 private:
  struct Entry {
    double cost = 0;
    DetourOutcome outcome = DetourOutcome::kClear;
    // Transit points strictly between points[lo] and points[hi], in the
    // lo -> hi direction (empty unless detoured).
    std::vector<Eigen::Vector3d> via;
  };
  struct Shard {
    mutable std::mutex mu;
    std::unordered_map<uint64_t, std::shared_ptr<const Entry>> map;
  };
  static constexpr int kShards = 64;

  ObstacleAwareCost(std::vector<Eigen::Vector3d> points,
                    const visibility::RayCaster& inflated,
                    const ObstacleCostOptions& options,
                    const CancelToken& cancel)
      : base_(std::move(points)),
        rc_(inflated),
        options_(options),
        cancel_(cancel) {}
  // The cached entry of {i, j}, computing it if needed; null only when
  // cancelled before it was computed.
  std::shared_ptr<const Entry> Get(int i, int j) const;

  EuclideanCost base_;
  const visibility::RayCaster& rc_;
  ObstacleCostOptions options_;
  const CancelToken& cancel_;
  mutable std::array<Shard, kShards> shards_;
  mutable std::atomic<int64_t> legs_queried_{0}, legs_blocked_{0}, detours_{0},
      infeasible_{0}, detour_ns_{0};
};

}  // namespace vantage::routing
