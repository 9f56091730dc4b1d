#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace vantage::geometry {

// A uniform plan (x, y) bucket grid over points, for rectangle queries in
// O(points returned + buckets touched). Stored as CSR arrays (one int per
// point), so 100 M points cost 400 MB, not a vector per bucket.
//
// Holds indices into the point array it was built from (not the points).
// Immutable after construction; safe to query from many threads.
class GridIndex2 {
 public:
  GridIndex2(const std::vector<Eigen::Vector3d>& points, double bucket_m)
      : bucket_(bucket_m) {
    if (points.empty()) return;
    min_ = Eigen::Vector2d(points[0].x(), points[0].y());
    Eigen::Vector2d max = min_;
    for (const auto& p : points) {
      min_ = min_.cwiseMin(p.head<2>());
      max = max.cwiseMax(p.head<2>());
    }
    w_ = static_cast<int>((max.x() - min_.x()) / bucket_) + 1;
    h_ = static_cast<int>((max.y() - min_.y()) / bucket_) + 1;
    start_.assign(static_cast<size_t>(w_) * static_cast<size_t>(h_) + 1, 0);
    for (const auto& p : points) ++start_[Bucket(p.x(), p.y()) + 1];
    for (size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
    ids_.resize(points.size());
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < points.size(); ++i) {
      ids_[fill[Bucket(points[i].x(), points[i].y())]++] =
          static_cast<uint32_t>(i);
    }
  }

  // Calls f(index) for every point in buckets overlapping the rectangle
  // (a superset of the points inside it; callers test exactly).
  template <typename F>
  void ForEachNear(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                   F&& f) const {
    if (ids_.empty()) return;
    const int i0 = std::max(
        0, static_cast<int>(std::floor((lo.x() - min_.x()) / bucket_)));
    const int j0 = std::max(
        0, static_cast<int>(std::floor((lo.y() - min_.y()) / bucket_)));
    const int i1 = std::min(
        w_ - 1, static_cast<int>(std::floor((hi.x() - min_.x()) / bucket_)));
    const int j1 = std::min(
        h_ - 1, static_cast<int>(std::floor((hi.y() - min_.y()) / bucket_)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const size_t b = static_cast<size_t>(j) * static_cast<size_t>(w_) +
                         static_cast<size_t>(i);
        for (uint32_t k = start_[b]; k < start_[b + 1]; ++k) f(ids_[k]);
      }
    }
  }

 private:
  size_t Bucket(double x, double y) const {
    const int i =
        std::clamp(static_cast<int>((x - min_.x()) / bucket_), 0, w_ - 1);
    const int j =
        std::clamp(static_cast<int>((y - min_.y()) / bucket_), 0, h_ - 1);
    return static_cast<size_t>(j) * static_cast<size_t>(w_) +
           static_cast<size_t>(i);
  }

  double bucket_;
  Eigen::Vector2d min_ = Eigen::Vector2d::Zero();
  int w_ = 0, h_ = 0;
  std::vector<uint32_t> start_;
  std::vector<uint32_t> ids_;
};

}  // namespace vantage::geometry
