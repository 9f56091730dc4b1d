#include "core/geometry/polygon.h"

namespace vantage::geometry {

double SignedArea(const Ring2& r) {
  double a = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    const auto& p = r[i];
    const auto& q = r[(i + 1) % r.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

bool Contains(const std::vector<Ring2>& rings, const Eigen::Vector2d& p) {
  bool inside = false;
  for (const auto& r : rings) {
    for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
      const auto& a = r[i];
      const auto& b = r[j];
      if ((a.y() > p.y()) != (b.y() > p.y()) &&
          p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
        inside = !inside;
      }
    }
  }
  return inside;
}

}  // namespace vantage::geometry
