#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace vantage::geometry {

// ASPRS LAS classification codes used by the pipelines.
inline constexpr uint8_t kClassUnclassified = 1;
inline constexpr uint8_t kClassGround = 2;
inline constexpr uint8_t kClassBuilding = 6;
inline constexpr uint8_t kClassLowNoise = 7;
inline constexpr uint8_t kClassHighNoise = 18;  // LAS 1.4

// Points in a scene CRS, metres, with their LAS classification (0 when the
// source has none). Structure of arrays so hot loops touch only positions.
struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<uint8_t> classification;

  size_t size() const { return points.size(); }
  void Reserve(size_t n) {
    points.reserve(n);
    classification.reserve(n);
  }
  void Add(const Eigen::Vector3d& p, uint8_t cls) {
    points.push_back(p);
    classification.push_back(cls);
  }
};

}  // namespace vantage::geometry
