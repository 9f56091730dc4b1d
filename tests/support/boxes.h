#pragma once

// Axis-aligned boxes as triangle meshes and an exact segment-box test, for
// obstacle tests (the oracle shares no code with the ray caster).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/geometry/mesh.h"

namespace vantage::testing {

struct Box {
  Eigen::Vector3d lo, hi;
};

// Appends the 12 outward-facing triangles of `b`.
inline void AddBox(geometry::TriangleMesh* m, const Box& b) {
  const int base = static_cast<int>(m->vertices.size());
  for (int k = 0; k < 8; ++k) {
    m->vertices.emplace_back(k & 1 ? b.hi.x() : b.lo.x(),
                             k & 2 ? b.hi.y() : b.lo.y(),
                             k & 4 ? b.hi.z() : b.lo.z());
  }
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                        {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                        {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f)
    m->triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
}

// Slab test: does the closed segment a-b touch the box?
inline bool SegmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Box& box) {
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    const double d = b[k] - a[k];
    if (std::abs(d) < 1e-12) {
      if (a[k] < box.lo[k] || a[k] > box.hi[k]) return false;
      continue;
    }
    double u = (box.lo[k] - a[k]) / d, v = (box.hi[k] - a[k]) / d;
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace vantage::testing
