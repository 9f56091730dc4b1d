#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::routing {

// The travel cost between stops i and j of a routing problem: cost matrix or
// cost function in, tours out (later: obstacle-aware legs, energy models).
// Costs must be symmetric, finite and non-negative, with Cost(i, i) == 0.
//
// Thread safety: Cost() is const and must be safe to call concurrently.
class CostModel {
 public:
  virtual ~CostModel() = default;
  virtual int size() const = 0;
  virtual double Cost(int i, int j) const = 0;
};

// Straight-line 3D distance between points, metres. Holds a copy of the
// points.
class EuclideanCost final : public CostModel {
 public:
  explicit EuclideanCost(std::vector<Eigen::Vector3d> points)
      : points_(std::move(points)) {}
  int size() const override { return static_cast<int>(points_.size()); }
  double Cost(int i, int j) const override {
    return (points_[static_cast<size_t>(i)] - points_[static_cast<size_t>(j)])
        .norm();
  }
  const std::vector<Eigen::Vector3d>& points() const { return points_; }

 private:
  std::vector<Eigen::Vector3d> points_;
};

// A dense, row-major n x n matrix.
class MatrixCost final : public CostModel {
 public:
  // InvalidArgument unless `costs` has n*n entries that are finite,
  // non-negative, symmetric (to 1e-9 relative) with a zero diagonal.
  static absl::StatusOr<MatrixCost> Create(int n, std::vector<double> costs);

  int size() const override { return n_; }
  double Cost(int i, int j) const override {
    return costs_[static_cast<size_t>(i) * static_cast<size_t>(n_) +
                  static_cast<size_t>(j)];
  }

 private:
  MatrixCost(int n, std::vector<double> costs)
      : n_(n), costs_(std::move(costs)) {}
  int n_;
  std::vector<double> costs_;
};

// Sum of Cost over the closed tour (including the edge back to tour[0]).
double ClosedTourLength(const CostModel& cost, std::span<const int> tour);

// Sum of Cost along the open path tour[0] -> ... -> tour.back().
double PathLength(const CostModel& cost, std::span<const int> path);

// OK iff `tour` is a permutation of 0..n-1.
absl::Status ValidatePermutation(int n, std::span<const int> tour);

}  // namespace vantage::routing
