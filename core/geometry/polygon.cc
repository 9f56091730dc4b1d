#include "core/geometry/polygon.h"

#include <limits>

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

namespace {

// Even-odd crossings of one ring.
bool InRing(const Ring2& r, const Eigen::Vector2d& p) {
  bool inside = false;
  for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
    const auto& a = r[i];
    const auto& b = r[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

}  // namespace

bool Contains(const std::vector<Ring2>& rings, const Eigen::Vector2d& p) {
  bool inside = false;
  for (const auto& r : rings) {
    if (!r.empty() && InRing(r, p)) inside = !inside;
  }
  return inside;
}

std::vector<std::vector<const Ring2*>> GroupRings(
    const std::vector<Ring2>& rings) {
  double net = 0;
  for (const auto& r : rings) {
    if (r.size() >= 3) net += SignedArea(r);
  }
  const double outer_sign = net < 0 ? -1.0 : 1.0;
  struct Outer {
    double area;
    Eigen::Vector2d min, max;
  };
  std::vector<std::vector<const Ring2*>> polygons;
  std::vector<Outer> outers;
  std::vector<const Ring2*> holes;
  for (const auto& r : rings) {
    if (r.size() < 3) continue;
    const double a = outer_sign * SignedArea(r);
    if (a > 0) {
      Outer o{a, Eigen::Vector2d::Constant(std::numeric_limits<double>::max()),
              Eigen::Vector2d::Constant(-std::numeric_limits<double>::max())};
      for (const auto& p : r) {
        o.min = o.min.cwiseMin(p);
        o.max = o.max.cwiseMax(p);
      }
      polygons.push_back({&r});
      outers.push_back(o);
    } else {
      holes.push_back(&r);
    }
  }
  for (const Ring2* h : holes) {
    const Eigen::Vector2d& p = (*h)[0];
    int best = -1;
    for (size_t k = 0; k < polygons.size(); ++k) {
      const Outer& o = outers[k];
      if ((p.array() < o.min.array()).any() ||
          (p.array() > o.max.array()).any())
        continue;
      if (best >= 0 && o.area >= outers[static_cast<size_t>(best)].area)
        continue;
      if (InRing(*polygons[k][0], p)) best = static_cast<int>(k);
    }
    if (best >= 0) polygons[static_cast<size_t>(best)].push_back(h);
  }
  return polygons;
}

}  // namespace vantage::geometry
