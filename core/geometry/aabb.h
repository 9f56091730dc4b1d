#pragma once

#include <Eigen/Core>
#include <limits>

namespace vantage::geometry {

// Axis-aligned bounding box; empty until the first Extend().
struct Aabb {
  Eigen::Vector3d min =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max =
      Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return !(min.array() <= max.array()).all(); }
  void Extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
};

}  // namespace vantage::geometry
