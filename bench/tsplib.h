#pragma once

// Minimal TSPLIB95 reader for EUC_2D instances (bench and tests only).

#include <Eigen/Core>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/routing/cost_model.h"

namespace vantage::bench {

struct TsplibInstance {
  std::string name;
  std::vector<Eigen::Vector3d> points;  // z = 0
};

inline bool ReadTsplib(const std::string& path, TsplibInstance* out) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  bool coords = false;
  while (std::getline(in, line)) {
    if (line.rfind("NAME", 0) == 0) {
      out->name = line.substr(line.find(':') + 1);
      out->name.erase(0, out->name.find_first_not_of(' '));
    } else if (line.rfind("NODE_COORD_SECTION", 0) == 0) {
      coords = true;
    } else if (line.rfind("EOF", 0) == 0) {
      break;
    } else if (coords) {
      std::istringstream ss(line);
      int id;
      double x, y;
      if (ss >> id >> x >> y) out->points.emplace_back(x, y, 0.0);
    }
  }
  return !out->points.empty();
}

// TSPLIB's EUC_2D distance: nint of the Euclidean distance.
inline long TsplibLength(const std::vector<Eigen::Vector3d>& p,
                         const std::vector<int>& tour) {
  long sum = 0;
  for (size_t i = 0; i < tour.size(); ++i) {
    const auto& a = p[static_cast<size_t>(tour[i])];
    const auto& b = p[static_cast<size_t>(tour[(i + 1) % tour.size()])];
    sum += std::lround(std::sqrt((a - b).squaredNorm()));
  }
  return sum;
}

// The TSPLIB EUC_2D metric as a cost model, so the solvers optimise the
// same integer lengths the published optima are stated in (TSPLIB95 sec.
// 2.1: nint of the Euclidean distance).
class TsplibCost final : public routing::CostModel {
 public:
  explicit TsplibCost(const std::vector<Eigen::Vector3d>& points)
      : points_(points) {}
  int size() const override { return static_cast<int>(points_.size()); }
  double Cost(int i, int j) const override {
    const auto& a = points_[static_cast<size_t>(i)];
    const auto& b = points_[static_cast<size_t>(j)];
    // (int)(x + 0.5) as TSPLIB's nint; distances are non-negative.
    return static_cast<double>(
        static_cast<long>(std::sqrt((a - b).squaredNorm()) + 0.5));
  }

 private:
  const std::vector<Eigen::Vector3d>& points_;
};

}  // namespace vantage::bench
