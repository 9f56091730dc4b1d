#include "core/detect/roi_clustering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace vantage::detect {

namespace {

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& q,
                       const Eigen::Vector2d& r, const Eigen::Vector2d& s) {
  const auto point_seg = [](const Eigen::Vector2d& x, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0 ? std::clamp((x - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    return (a + t * ab - x).norm();
  };
  const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  const double d1 = cross(q - p, r - p), d2 = cross(q - p, s - p);
  const double d3 = cross(s - r, p - r), d4 = cross(s - r, q - r);
  if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)))
    return 0.0;  // proper crossing
  return std::min({point_seg(p, r, s), point_seg(q, r, s), point_seg(r, p, q),
                   point_seg(s, p, q)});
}

struct Box {
  Eigen::Vector2d lo, hi;
};

Box BoxOf(const std::vector<geometry::Ring2>& rings) {
  Box b{Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()),
        Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity())};
  for (const auto& r : rings) {
    for (const auto& p : r) {
      b.lo = b.lo.cwiseMin(p);
      b.hi = b.hi.cwiseMax(p);
    }
  }
  return b;
}

double BoxDistance(const Box& a, const Box& b) {
  const double dx = std::max({0.0, a.lo.x() - b.hi.x(), b.lo.x() - a.hi.x()});
  const double dy = std::max({0.0, a.lo.y() - b.hi.y(), b.lo.y() - a.hi.y()});
  return std::hypot(dx, dy);
}

int Find(std::vector<int>& parent, int x) {
  while (parent[static_cast<size_t>(x)] != x) {
    parent[static_cast<size_t>(x)] =
        parent[static_cast<size_t>(parent[static_cast<size_t>(x)])];
    x = parent[static_cast<size_t>(x)];
  }
  return x;
}

// The roof-height span of a set of ROIs: each ROI's own span counts (a
// pitched roof from eaves to ridge), not only its mean.
double UnionSpan(double lo, double hi) { return hi - lo; }

// Splits `members` until every part spans at most `max_span`: sorted by the
// middle of their roof-height intervals, cut where the larger of the two
// parts' spans is smallest; among equal cuts the most central, so a uniform
// chain halves instead of shedding one ROI at a time. An ROI whose own span
// exceeds `max_span` ends up alone.
void SplitByHeight(std::vector<int> members, const std::vector<Roi>& rois,
                   double max_span, std::vector<std::vector<int>>* out) {
  const auto lo = [&](int m) {
    return rois[static_cast<size_t>(m)].min_roof_height_m;
  };
  const auto hi = [&](int m) {
    return rois[static_cast<size_t>(m)].max_roof_height_m;
  };
  std::sort(members.begin(), members.end(), [&](int a, int b) {
    const double ma = lo(a) + hi(a), mb = lo(b) + hi(b);
    return ma != mb ? ma < mb : a < b;
  });
  const size_t n = members.size();
  std::vector<double> pre_lo(n), pre_hi(n), suf_lo(n), suf_hi(n);
  for (size_t i = 0; i < n; ++i) {
    pre_lo[i] = std::min(i ? pre_lo[i - 1] : lo(members[i]), lo(members[i]));
    pre_hi[i] = std::max(i ? pre_hi[i - 1] : hi(members[i]), hi(members[i]));
  }
  for (size_t k = n; k-- > 0;) {
    suf_lo[k] =
        std::min(k + 1 < n ? suf_lo[k + 1] : lo(members[k]), lo(members[k]));
    suf_hi[k] =
        std::max(k + 1 < n ? suf_hi[k + 1] : hi(members[k]), hi(members[k]));
  }
  if (n == 1 || UnionSpan(pre_lo[n - 1], pre_hi[n - 1]) <= max_span) {
    out->push_back(std::move(members));
    return;
  }
  size_t cut = 1;
  double best = std::numeric_limits<double>::infinity();
  const double mid = 0.5 * static_cast<double>(n);
  for (size_t i = 1; i < n; ++i) {
    const double worst = std::max(UnionSpan(pre_lo[i - 1], pre_hi[i - 1]),
                                  UnionSpan(suf_lo[i], suf_hi[i]));
    const bool tie = std::abs(worst - best) <= 1e-9;
    if ((worst < best - 1e-9) ||
        (tie && std::abs(static_cast<double>(i) - mid) <
                    std::abs(static_cast<double>(cut) - mid))) {
      best = std::min(best, worst);
      cut = i;
    }
  }
  SplitByHeight(
      std::vector<int>(members.begin(),
                       members.begin() + static_cast<std::ptrdiff_t>(cut)),
      rois, max_span, out);
  SplitByHeight(
      std::vector<int>(members.begin() + static_cast<std::ptrdiff_t>(cut),
                       members.end()),
      rois, max_span, out);
}

}  // namespace

double RingsDistance(const std::vector<geometry::Ring2>& a,
                     const std::vector<geometry::Ring2>& b) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  if (geometry::Contains(a, b[0][0]) || geometry::Contains(b, a[0][0]))
    return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& ra : a) {
    for (size_t i = 0; i < ra.size(); ++i) {
      const auto& p = ra[i];
      const auto& q = ra[(i + 1) % ra.size()];
      for (const auto& rb : b) {
        for (size_t j = 0; j < rb.size(); ++j) {
          best = std::min(
              best, SegmentDistance(p, q, rb[j], rb[(j + 1) % rb.size()]));
          if (best == 0) return 0;
        }
      }
    }
  }
  return best;
}

absl::StatusOr<std::vector<RoiCluster>> ClusterRois(
    const std::vector<Roi>& rois, const ClusterParams& params) {
  if (absl::Status s = params.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(rois.size());
  std::vector<Box> boxes;
  for (const auto& r : rois)
    boxes.push_back(
        BoxOf(r.buffered_polygon.empty() ? r.polygon : r.buffered_polygon));
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Roi& a = rois[static_cast<size_t>(i)];
      const Roi& b = rois[static_cast<size_t>(j)];
      // Link only ROIs whose roof heights together span at most the limit
      // (each ROI's own min..max, not its mean).
      if (std::max(a.max_roof_height_m, b.max_roof_height_m) -
              std::min(a.min_roof_height_m, b.min_roof_height_m) >
          params.max_height_difference_m)
        continue;
      if (BoxDistance(boxes[static_cast<size_t>(i)],
                      boxes[static_cast<size_t>(j)]) >= params.merge_distance_m)
        continue;
      const double d = RingsDistance(
          a.buffered_polygon.empty() ? a.polygon : a.buffered_polygon,
          b.buffered_polygon.empty() ? b.polygon : b.buffered_polygon);
      if (d < params.merge_distance_m)
        parent[static_cast<size_t>(Find(parent, i))] = Find(parent, j);
    }
  }
  std::vector<std::vector<int>> groups(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    groups[static_cast<size_t>(Find(parent, i))].push_back(i);
  std::vector<std::vector<int>> parts;
  for (auto& g : groups) {
    if (!g.empty())
      SplitByHeight(g, rois, params.max_height_difference_m, &parts);
  }
  std::vector<RoiCluster> out;
  for (auto& members : parts) {
    std::sort(members.begin(), members.end());
    RoiCluster c;
    c.members = members;
    c.min = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    c.max = -c.min;
    c.min_roof_height_m = std::numeric_limits<double>::infinity();
    c.max_roof_height_m = -std::numeric_limits<double>::infinity();
    for (const int m : members) {
      const Roi& r = rois[static_cast<size_t>(m)];
      c.min = c.min.cwiseMin(boxes[static_cast<size_t>(m)].lo);
      c.max = c.max.cwiseMax(boxes[static_cast<size_t>(m)].hi);
      c.min_roof_height_m = std::min(c.min_roof_height_m, r.min_roof_height_m);
      c.max_roof_height_m = std::max(c.max_roof_height_m, r.max_roof_height_m);
      c.area_m2 += r.area_m2;
    }
    out.push_back(std::move(c));
  }
  std::sort(out.begin(), out.end(),
            [](const RoiCluster& a, const RoiCluster& b) {
              return a.members[0] < b.members[0];
            });
  return out;
}

}  // namespace vantage::detect
