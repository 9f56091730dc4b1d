#include "core/routing/obstacle_cost.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/common/strings.h"

namespace vantage::routing {

namespace {

uint64_t Key(int lo, int hi) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(lo)) << 32) |
         static_cast<uint32_t>(hi);
}

// A multiplicative hash spreads neighbouring legs over the shards.
size_t ShardOf(uint64_t key, int shards) {
  return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 58) %
         static_cast<size_t>(shards);
}

}  // namespace

absl::StatusOr<std::unique_ptr<ObstacleAwareCost>> ObstacleAwareCost::Create(
    std::vector<Eigen::Vector3d> points, const visibility::RayCaster& inflated,
    const ObstacleCostOptions& options, const CancelToken& cancel) {
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      return absl::InvalidArgumentError(StrCat("stop ", i, " is not finite"));
  }
  if (points.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    return absl::InvalidArgumentError("too many stops");
  if (!(options.infeasible_factor >= 1) ||
      !std::isfinite(options.infeasible_factor) ||
      !(options.infeasible_offset_m >= 0) ||
      !std::isfinite(options.infeasible_offset_m)) {
    return absl::InvalidArgumentError(
        "infeasible_factor must be >= 1 and infeasible_offset_m >= 0, both "
        "finite");
  }
  // FindDetour validates the rest; check once here rather than per leg.
  const DetourParams& d = options.detour;
  if (!(d.angle_step_rad > 0) || !(d.max_angle_rad > d.angle_step_rad) ||
      !(d.boundary_offset_m > 0) || d.max_depth < 1) {
    return absl::InvalidArgumentError("bad detour params");
  }
  return std::unique_ptr<ObstacleAwareCost>(
      new ObstacleAwareCost(std::move(points), inflated, options, cancel));
}

std::shared_ptr<const ObstacleAwareCost::Entry> ObstacleAwareCost::Get(
    int i, int j) const {
  const int lo = std::min(i, j), hi = std::max(i, j);
  const uint64_t key = Key(lo, hi);
  Shard& shard = shards_[ShardOf(key, kShards)];
  {
    std::lock_guard<std::mutex> lock(shard.mu);
    const auto it = shard.map.find(key);
    if (it != shard.map.end()) return it->second;
  }
  // Computed outside the lock: a detour takes milliseconds and other
  // threads must not wait for unrelated legs of the same shard.
  const Eigen::Vector3d& a = base_.points()[static_cast<size_t>(lo)];
  const Eigen::Vector3d& b = base_.points()[static_cast<size_t>(hi)];
  auto e = std::make_shared<Entry>();
  const double straight = (b - a).norm();
  e->cost = straight;
  bool counted_blocked = false;
  if (!rc_.Clear(a, b)) {
    counted_blocked = true;
    const auto t0 = std::chrono::steady_clock::now();
    absl::StatusOr<Detour> d = FindDetour(rc_, a, b, options_.detour, cancel_);
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
    detour_ns_.fetch_add(ns, std::memory_order_relaxed);
    detours_.fetch_add(1, std::memory_order_relaxed);
    // Params were validated in Create, so the only error is cancellation:
    // leave the leg uncached.
    if (!d.ok()) return nullptr;
    e->outcome = d->outcome;
    if (d->outcome == DetourOutcome::kDetoured) {
      e->cost = d->length_m;
      e->via.assign(d->points.begin() + 1, d->points.end() - 1);
    } else if (d->outcome == DetourOutcome::kInfeasible) {
      e->cost =
          options_.infeasible_factor * straight + options_.infeasible_offset_m;
    } else {
      // FindDetour's own test said clear (its end shortening differs from
      // ours only at grazing contacts): fly it straight.
      e->outcome = DetourOutcome::kClear;
    }
  }
  std::lock_guard<std::mutex> lock(shard.mu);
  const auto [it, inserted] = shard.map.emplace(key, std::move(e));
  if (inserted) {
    legs_queried_.fetch_add(1, std::memory_order_relaxed);
    if (counted_blocked) legs_blocked_.fetch_add(1, std::memory_order_relaxed);
    if (it->second->outcome == DetourOutcome::kInfeasible)
      infeasible_.fetch_add(1, std::memory_order_relaxed);
  }
  return it->second;
}

double ObstacleAwareCost::Cost(int i, int j) const {
  if (i == j) return 0;
  const uint64_t key = Key(std::min(i, j), std::max(i, j));
  Shard& shard = shards_[ShardOf(key, kShards)];
  {
    std::lock_guard<std::mutex> lock(shard.mu);
    const auto it = shard.map.find(key);
    if (it != shard.map.end()) return it->second->cost;
  }
  const auto e = Get(i, j);
  return e ? e->cost : base_.Cost(i, j);
}

std::vector<Eigen::Vector3d> ObstacleAwareCost::LegPath(int i, int j) const {
  const Eigen::Vector3d& a = base_.points()[static_cast<size_t>(i)];
  const Eigen::Vector3d& b = base_.points()[static_cast<size_t>(j)];
  if (i == j) return {a};
  std::vector<Eigen::Vector3d> path = {a};
  const auto e = Get(i, j);
  if (e) {
    if (i < j) {
      path.insert(path.end(), e->via.begin(), e->via.end());
    } else {
      path.insert(path.end(), e->via.rbegin(), e->via.rend());
    }
  }
  path.push_back(b);
  return path;
}

DetourOutcome ObstacleAwareCost::LegOutcome(int i, int j) const {
  if (i == j) return DetourOutcome::kClear;
  const auto e = Get(i, j);
  // Cancelled before it was computed: nothing is known to be flyable.
  return e ? e->outcome : DetourOutcome::kInfeasible;
}

std::vector<std::pair<int, int>> ObstacleAwareCost::InfeasibleLegs() const {
  std::vector<std::pair<int, int>> out;
  for (const Shard& s : shards_) {
    std::lock_guard<std::mutex> lock(s.mu);
    for (const auto& [key, e] : s.map) {
      if (e->outcome == DetourOutcome::kInfeasible)
        out.emplace_back(static_cast<int>(key >> 32),
                         static_cast<int>(key & 0xffffffffu));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

ObstacleCostStats ObstacleAwareCost::stats() const {
  ObstacleCostStats s;
  s.legs_queried = legs_queried_.load(std::memory_order_relaxed);
  s.legs_blocked = legs_blocked_.load(std::memory_order_relaxed);
  s.detours = detours_.load(std::memory_order_relaxed);
  s.infeasible = infeasible_.load(std::memory_order_relaxed);
  s.detour_seconds =
      1e-9 * static_cast<double>(detour_ns_.load(std::memory_order_relaxed));
  return s;
}

}  // namespace vantage::routing
