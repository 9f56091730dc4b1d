#include "core/geometry/triangulate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <list>

#include "core/common/strings.h"

namespace vantage::geometry {

namespace {

struct P2 {
  double x, y;
  int id;  // index into the concatenated input vertices
};

double Cross(const P2& o, const P2& a, const P2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

double SignedArea(const std::vector<P2>& r) {
  double a = 0;
  for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++)
    a += (r[j].x - r[i].x) * (r[j].y + r[i].y);
  return 0.5 * a;  // > 0: counter-clockwise
}

bool PointInTriangle(const P2& p, const P2& a, const P2& b, const P2& c) {
  // Inclusive of the boundary, so that a reflex vertex on an ear's edge
  // blocks it (keeps bridges and collinear chains valid).
  const double d1 = Cross(a, b, p), d2 = Cross(b, c, p), d3 = Cross(c, a, p);
  const bool neg = d1 < 0 || d2 < 0 || d3 < 0;
  const bool pos = d1 > 0 || d2 > 0 || d3 > 0;
  return !(neg && pos);
}

// Removes consecutive duplicates (within eps) of a ring.
std::vector<P2> Clean(std::vector<P2> r, double eps) {
  std::vector<P2> out;
  for (const P2& p : r) {
    if (!out.empty() && std::abs(out.back().x - p.x) <= eps &&
        std::abs(out.back().y - p.y) <= eps)
      continue;
    out.push_back(p);
  }
  while (out.size() > 1 && std::abs(out.front().x - out.back().x) <= eps &&
         std::abs(out.front().y - out.back().y) <= eps) {
    out.pop_back();
  }
  return out;
}

// Connects `hole` (clockwise) into `outer` (counter-clockwise) with a
// bridge from the hole's rightmost vertex to a vertex of the outer ring
// visible from it.
void Bridge(std::vector<P2>& outer, const std::vector<P2>& hole) {
  size_t mi = 0;
  for (size_t i = 1; i < hole.size(); ++i) {
    if (hole[i].x > hole[mi].x) mi = i;
  }
  const P2 m = hole[mi];
  // Ray from m towards +x: nearest intersected edge of the outer ring.
  double best_x = std::numeric_limits<double>::infinity();
  size_t best = 0;
  const size_t n = outer.size();
  for (size_t i = 0; i < n; ++i) {
    const P2& a = outer[i];
    const P2& b = outer[(i + 1) % n];
    if ((a.y > m.y) == (b.y > m.y) && a.y != m.y && b.y != m.y) continue;
    if (a.y == b.y) continue;
    if (std::min(a.y, b.y) > m.y || std::max(a.y, b.y) < m.y) continue;
    const double t = (m.y - a.y) / (b.y - a.y);
    const double x = a.x + t * (b.x - a.x);
    if (x >= m.x && x < best_x) {
      best_x = x;
      best = (a.x > b.x) ? i : (i + 1) % n;  // the edge end with larger x
    }
  }
  if (!std::isfinite(best_x)) {  // degenerate; connect to the nearest vertex
    double bd = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      const double d = std::hypot(outer[i].x - m.x, outer[i].y - m.y);
      if (d < bd) {
        bd = d;
        best = i;
      }
    }
  } else {
    // A reflex vertex inside triangle (m, hit, candidate) may block the
    // view; take the one with the smallest angle to the ray instead.
    const P2 hit{best_x, m.y, -1};
    const P2 cand = outer[best];
    double best_angle = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      const P2& v = outer[i];
      if (i == best || v.x < m.x) continue;
      const P2& prev = outer[(i + n - 1) % n];
      const P2& next = outer[(i + 1) % n];
      if (Cross(prev, v, next) >= 0) continue;  // convex
      if (!PointInTriangle(v, m, hit, cand)) continue;
      const double angle = std::atan2(std::abs(v.y - m.y), v.x - m.x);
      if (angle < best_angle) {
        best_angle = angle;
        best = i;
      }
    }
  }
  // After earlier bridges a vertex can occur twice; connect to the copy
  // whose interior wedge contains the hole, or the bridge would cross.
  const auto in_wedge = [&](size_t k) {
    const P2& a = outer[(k + n - 1) % n];
    const P2& v = outer[k];
    const P2& b = outer[(k + 1) % n];
    const bool left_in = Cross(a, v, m) >= 0;
    const bool left_out = Cross(v, b, m) >= 0;
    return Cross(a, v, b) >= 0 ? (left_in && left_out) : (left_in || left_out);
  };
  if (!in_wedge(best)) {
    for (size_t k = 0; k < n; ++k) {
      if (k != best && outer[k].x == outer[best].x &&
          outer[k].y == outer[best].y && in_wedge(k)) {
        best = k;
        break;
      }
    }
  }
  std::vector<P2> merged;
  merged.reserve(outer.size() + hole.size() + 2);
  for (size_t i = 0; i <= best; ++i) merged.push_back(outer[i]);
  for (size_t k = 0; k <= hole.size(); ++k)
    merged.push_back(hole[(mi + k) % hole.size()]);
  for (size_t i = best; i < n; ++i) merged.push_back(outer[i]);
  outer.swap(merged);
}

}  // namespace

Eigen::Vector3d NewellNormal(const std::vector<Eigen::Vector3d>& ring) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector3d& a = ring[i];
    const Eigen::Vector3d& b = ring[(i + 1) % ring.size()];
    n.x() += (a.y() - b.y()) * (a.z() + b.z());
    n.y() += (a.z() - b.z()) * (a.x() + b.x());
    n.z() += (a.x() - b.x()) * (a.y() + b.y());
  }
  return n;
}

double PolygonArea(const Polygon3& polygon) {
  if (polygon.empty()) return 0;
  const Eigen::Vector3d n0 = NewellNormal(polygon[0]);
  const double len = n0.norm();
  if (len == 0) return 0;
  const Eigen::Vector3d u = n0 / len;
  double area = 0.5 * len;
  for (size_t h = 1; h < polygon.size(); ++h)
    area -= 0.5 * std::abs(NewellNormal(polygon[h]).dot(u));
  return std::max(0.0, area);
}

absl::StatusOr<std::vector<Eigen::Vector3i>> TriangulatePolygon(
    const Polygon3& polygon) {
  if (polygon.empty())
    return absl::InvalidArgumentError("polygon without rings");
  for (size_t r = 0; r < polygon.size(); ++r) {
    if (polygon[r].size() < 3) {
      return absl::InvalidArgumentError(
          StrCat("ring ", r, " has ", polygon[r].size(), " vertices"));
    }
    for (const auto& p : polygon[r]) {
      if (!p.allFinite())
        return absl::InvalidArgumentError(
            StrCat("ring ", r, " has a non-finite vertex"));
    }
  }
  const Eigen::Vector3d n = NewellNormal(polygon[0]);
  std::vector<Eigen::Vector3i> tris;
  if (n.norm() < 1e-12) return tris;
  // 2D frame in the polygon plane, right-handed with the normal, so the
  // outer ring is counter-clockwise in 2D.
  const Eigen::Vector3d w = n.normalized();
  const Eigen::Vector3d a = std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX()
                                                  : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = w.cross(a).normalized();
  const Eigen::Vector3d v = w.cross(u);
  const Eigen::Vector3d o = polygon[0][0];
  double extent = 0;
  std::vector<std::vector<P2>> rings;
  int id = 0;
  for (const auto& ring : polygon) {
    std::vector<P2> r;
    for (const auto& p : ring) {
      const Eigen::Vector3d d = p - o;
      r.push_back({d.dot(u), d.dot(v), id++});
      extent = std::max({extent, std::abs(r.back().x), std::abs(r.back().y)});
    }
    rings.push_back(std::move(r));
  }
  const double eps = std::max(1e-12, extent * 1e-12);
  std::vector<P2> outer = Clean(rings[0], eps);
  if (outer.size() < 3) return tris;
  if (SignedArea(outer) < 0) std::reverse(outer.begin(), outer.end());
  std::vector<std::vector<P2>> holes;
  for (size_t h = 1; h < rings.size(); ++h) {
    std::vector<P2> hole = Clean(rings[h], eps);
    if (hole.size() < 3 || std::abs(SignedArea(hole)) <= eps) continue;
    if (SignedArea(hole) > 0) std::reverse(hole.begin(), hole.end());
    holes.push_back(std::move(hole));
  }
  // Bridge holes from right to left (Eberly).
  std::sort(holes.begin(), holes.end(), [](const auto& x, const auto& y) {
    const auto mx = [](const std::vector<P2>& r) {
      double m = -std::numeric_limits<double>::infinity();
      for (const auto& p : r) m = std::max(m, p.x);
      return m;
    };
    return mx(x) > mx(y);
  });
  for (const auto& hole : holes) Bridge(outer, hole);

  // Ear clipping over a doubly linked list.
  std::vector<P2> pts = outer;
  const size_t n2 = pts.size();
  std::vector<size_t> prev(n2), next(n2);
  for (size_t i = 0; i < n2; ++i) {
    prev[i] = (i + n2 - 1) % n2;
    next[i] = (i + 1) % n2;
  }
  size_t remaining = n2;
  size_t cur = 0;
  size_t stall = 0;
  const auto is_ear = [&](size_t i) {
    const P2& pa = pts[prev[i]];
    const P2& pb = pts[i];
    const P2& pc = pts[next[i]];
    if (Cross(pa, pb, pc) <= eps * eps) return false;  // reflex or flat
    for (size_t j = next[next[i]]; j != prev[i]; j = next[j]) {
      const P2& q = pts[j];
      // Duplicated bridge vertices coincide with an ear corner: skip them.
      if ((q.x == pa.x && q.y == pa.y) || (q.x == pb.x && q.y == pb.y) ||
          (q.x == pc.x && q.y == pc.y))
        continue;
      if (Cross(pts[prev[j]], q, pts[next[j]]) > 0)
        continue;  // only reflex vertices can block
      if (PointInTriangle(q, pa, pb, pc)) return false;
    }
    return true;
  };
  while (remaining > 3) {
    if (is_ear(cur)) {
      tris.emplace_back(pts[prev[cur]].id, pts[cur].id, pts[next[cur]].id);
      next[prev[cur]] = next[cur];
      prev[next[cur]] = prev[cur];
      --remaining;
      cur = next[cur];
      stall = 0;
      continue;
    }
    // Drop flat (collinear) vertices: they add no area.
    const double c = Cross(pts[prev[cur]], pts[cur], pts[next[cur]]);
    if (std::abs(c) <= eps * eps && stall > remaining) {
      next[prev[cur]] = next[cur];
      prev[next[cur]] = prev[cur];
      --remaining;
      cur = next[cur];
      stall = 0;
      continue;
    }
    cur = next[cur];
    if (++stall > 2 * remaining) {
      // No ear left (self-touching or numerically degenerate input): clip
      // the most convex vertex so the polygon is still covered.
      size_t bestv = cur;
      double bestc = -std::numeric_limits<double>::infinity();
      size_t k = cur;
      for (size_t s = 0; s < remaining; ++s, k = next[k]) {
        const double ck = Cross(pts[prev[k]], pts[k], pts[next[k]]);
        if (ck > bestc) {
          bestc = ck;
          bestv = k;
        }
      }
      if (bestc > 0)
        tris.emplace_back(pts[prev[bestv]].id, pts[bestv].id,
                          pts[next[bestv]].id);
      next[prev[bestv]] = next[bestv];
      prev[next[bestv]] = prev[bestv];
      --remaining;
      cur = next[bestv];
      stall = 0;
    }
  }
  if (remaining == 3 &&
      Cross(pts[prev[cur]], pts[cur], pts[next[cur]]) > eps * eps) {
    tris.emplace_back(pts[prev[cur]].id, pts[cur].id, pts[next[cur]].id);
  }
  return tris;
}

}  // namespace vantage::geometry
