#include "core/report/footprint_features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::report {

namespace {

using Vec2 = Eigen::Vector2d;

// Rings kept by a trace, the largest: bounds the hole-to-outer-ring
// matching (O(holes x outer rings)) for a hostile mesh of many tiny rings,
// well above the features an answer carries (20,000).
constexpr size_t kMaxTraceRings = 40'000;
// Edges between two polls of the cancel token.
constexpr size_t kPollEdges = 4096;

uint32_t From(uint64_t e) { return static_cast<uint32_t>(e >> 32); }
uint32_t To(uint64_t e) { return static_cast<uint32_t>(e & 0xffffffffu); }

double Cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Drops vertices where the ring goes straight on (a ground surface split
// into several polygons leaves them on the shared ends).
geometry::Ring2 DropStraight(geometry::Ring2 ring) {
  bool changed = true;
  for (int pass = 0; pass < 4 && changed && ring.size() > 3; ++pass) {
    changed = false;
    geometry::Ring2 out;
    out.reserve(ring.size());
    const size_t n = ring.size();
    for (size_t k = 0; k < n; ++k) {
      const Vec2& a = ring[(k + n - 1) % n];
      const Vec2& b = ring[k];
      const Vec2& c = ring[(k + 1) % n];
      const Vec2 u = b - a, v = c - b;
      if (std::abs(Cross(u, v)) <= 1e-12 * u.norm() * v.norm() &&
          u.dot(v) > 0) {
        changed = true;
        continue;
      }
      out.push_back(b);
    }
    ring = std::move(out);
  }
  return ring;
}

double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 == 0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Marks in `keep` the vertices of pts[i..j] Douglas-Peucker keeps (i and j
// themselves are marked by the caller).
void MarkDouglasPeucker(const std::vector<Vec2>& pts, size_t i, size_t j,
                        double tolerance, std::vector<char>* keep) {
  std::vector<std::pair<size_t, size_t>> stack = {{i, j}};
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    double worst = -1;
    size_t at = a;
    for (size_t k = a + 1; k < b; ++k) {
      const double d = SegmentDistance(pts[k], pts[a], pts[b]);
      if (d > worst) {
        worst = d;
        at = k;
      }
    }
    if (worst > tolerance) {
      (*keep)[at] = 1;
      stack.emplace_back(a, at);
      stack.emplace_back(at, b);
    }
  }
}

std::vector<PlanPolygon> ToPolygons(const std::vector<geometry::Ring2>& rings) {
  std::vector<PlanPolygon> out;
  for (const auto& group : geometry::GroupRings(rings)) {
    PlanPolygon p;
    for (const geometry::Ring2* r : group) p.rings.push_back(*r);
    out.push_back(std::move(p));
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const PlanPolygon& a, const PlanPolygon& b) {
                     return std::abs(geometry::SignedArea(a.rings[0])) >
                            std::abs(geometry::SignedArea(b.rings[0]));
                   });
  return out;
}

geometry::Ring2 Project(const std::vector<Eigen::Vector3d>& ring) {
  geometry::Ring2 out;
  out.reserve(ring.size());
  for (const auto& p : ring) out.emplace_back(p.x(), p.y());
  return out;
}

}  // namespace

int64_t SceneFeature::VertexCount() const {
  int64_t n = static_cast<int64_t>(path.size());
  for (const PlanPolygon& p : polygons) {
    for (const auto& r : p.rings) n += static_cast<int64_t>(r.size());
  }
  return n;
}

// ------------------------------------------------------------ PlanUnion
uint32_t PlanUnion::Vertex(const Vec2& p) {
  const auto q = [this](double v) {
    double s = v / weld_;
    // Keeps llround defined for hostile coordinates (and NaN).
    if (!(std::abs(s) < 9e15)) s = 0;
    return static_cast<int64_t>(std::llround(s));
  };
  const auto [it, inserted] = ids_.try_emplace(
      {q(p.x()), q(p.y())}, static_cast<uint32_t>(points_.size()));
  if (inserted) points_.push_back(p);
  return it->second;
}

void PlanUnion::AddRing(const geometry::Ring2& ring, bool counter_clockwise) {
  const bool ccw = geometry::SignedArea(ring) > 0;
  const size_t n = ring.size();
  std::vector<uint32_t> ids;
  ids.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    ids.push_back(Vertex(ring[ccw == counter_clockwise ? k : n - 1 - k]));
  }
  for (size_t k = 0; k < n; ++k) {
    const uint32_t a = ids[k], b = ids[(k + 1) % n];
    if (a != b) edges_.push_back(uint64_t{a} << 32 | b);
  }
}

void PlanUnion::AddFace(const std::vector<geometry::Ring2>& rings) {
  const double min_area = weld_ * weld_;
  for (size_t i = 0; i < rings.size(); ++i) {
    const bool usable = rings[i].size() >= 3 &&
                        std::abs(geometry::SignedArea(rings[i])) > min_area;
    if (i == 0 && !usable) return;
    if (usable) AddRing(rings[i], i == 0);
  }
}

void PlanUnion::AddTriangle(const Vec2& a, const Vec2& b, const Vec2& c) {
  AddFace({{a, b, c}});
}

absl::StatusOr<std::vector<PlanPolygon>> PlanUnion::Trace(
    const CancelToken& cancel) const {
  const auto cancelled = [&] {
    return absl::CancelledError("footprint tracing cancelled");
  };
  std::vector<uint64_t> sorted = edges_;
  std::sort(sorted.begin(), sorted.end());
  // a->b stays as often as it is added more often than b->a: the net
  // boundary; every vertex keeps as many edges in as out.
  std::vector<uint64_t> kept;
  size_t polls = 0;
  for (size_t i = 0; i < sorted.size();) {
    if (++polls % kPollEdges == 0 && cancel.IsCancelled()) return cancelled();
    size_t j = i;
    while (j < sorted.size() && sorted[j] == sorted[i]) ++j;
    const uint64_t e = sorted[i];
    const uint64_t rev = uint64_t{To(e)} << 32 | From(e);
    const auto [lo, hi] = std::equal_range(sorted.begin(), sorted.end(), rev);
    const auto net = static_cast<int64_t>(j - i) - (hi - lo);
    for (int64_t k = 0; k < net; ++k) kept.push_back(e);
    i = j;
  }
  // `kept` is sorted by its from-vertex: the out-edges of v are a range.
  std::vector<char> used(kept.size(), 0);
  // Per vertex, the first out-edge that may still be unused: a hostile
  // vertex with a million edges is not scanned a million times.
  std::unordered_map<uint32_t, size_t> cursor;
  const auto out_range = [&](uint32_t v) {
    const auto lo =
        std::lower_bound(kept.begin(), kept.end(), uint64_t{v} << 32);
    const auto hi = std::lower_bound(lo, kept.end(), (uint64_t{v} + 1) << 32);
    return std::make_pair(static_cast<size_t>(lo - kept.begin()),
                          static_cast<size_t>(hi - kept.begin()));
  };
  std::vector<geometry::Ring2> rings;
  const double min_area = weld_ * weld_;
  for (size_t s = 0; s < kept.size(); ++s) {
    if (used[s]) continue;
    used[s] = 1;
    const uint32_t start = From(kept[s]);
    uint32_t prev = start, cur = To(kept[s]);
    geometry::Ring2 ring = {points_[start]};
    while (cur != start) {
      if (++polls % kPollEdges == 0 && cancel.IsCancelled()) return cancelled();
      ring.push_back(points_[cur]);
      auto [lo, hi] = out_range(cur);
      size_t& first = cursor.try_emplace(cur, lo).first->second;
      while (first < hi && used[first]) ++first;
      if (first >= hi) break;  // cannot happen: in = out at every vertex
      // At a vertex two rings touch, the sharpest left turn keeps the
      // interior on the left and the rings apart (as TraceOutline does on
      // the grid); a few candidates only, for the hostile case.
      size_t pick = first;
      const Vec2 d = points_[cur] - points_[prev];
      double best = -std::numeric_limits<double>::infinity();
      for (size_t k = first, seen = 0; k < hi && seen < 8; ++k) {
        if (used[k]) continue;
        ++seen;
        const Vec2 e = points_[To(kept[k])] - points_[cur];
        const double turn = std::atan2(Cross(d, e), d.dot(e));
        if (turn > best) {
          best = turn;
          pick = k;
        }
      }
      used[pick] = 1;
      prev = cur;
      cur = To(kept[pick]);
    }
    ring = DropStraight(std::move(ring));
    if (ring.size() >= 3 && std::abs(geometry::SignedArea(ring)) > min_area) {
      rings.push_back(std::move(ring));
    }
  }
  if (rings.size() > kMaxTraceRings) {
    std::nth_element(rings.begin(), rings.begin() + kMaxTraceRings, rings.end(),
                     [](const auto& a, const auto& b) {
                       return std::abs(geometry::SignedArea(a)) >
                              std::abs(geometry::SignedArea(b));
                     });
    rings.resize(kMaxTraceRings);
  }
  return ToPolygons(rings);
}

// ------------------------------------------------------------ features
absl::StatusOr<std::vector<SceneFeature>> BuildingFeatures(
    const io::CityModel& model, double weld, const CancelToken& cancel) {
  std::vector<SceneFeature> out;
  for (const io::CityBuilding& b : model.buildings) {
    if (cancel.IsCancelled())
      return absl::CancelledError("footprints cancelled");
    const bool any_ground =
        std::any_of(b.faces.begin(), b.faces.end(), [](const io::CityFace& f) {
          return f.type == io::SurfaceType::kGround;
        });
    const io::SurfaceType wanted =
        any_ground ? io::SurfaceType::kGround : io::SurfaceType::kRoof;
    PlanUnion u(weld);
    for (const io::CityFace& f : b.faces) {
      if (f.type != wanted) continue;
      std::vector<geometry::Ring2> rings;
      for (const auto& r : f.polygon) rings.push_back(Project(r));
      u.AddFace(rings);
    }
    ASSIGN_OR_RETURN(std::vector<PlanPolygon> polygons, u.Trace(cancel));
    if (polygons.empty()) continue;
    SceneFeature f;
    f.id = b.id;
    f.polygons = std::move(polygons);
    out.push_back(std::move(f));
  }
  return out;
}

absl::StatusOr<std::vector<SceneFeature>> MeshFeatures(
    const geometry::TriangleMesh& mesh, size_t max_triangles, double weld,
    const CancelToken& cancel) {
  const auto n = static_cast<int>(mesh.vertices.size());
  std::vector<size_t> up;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    if ((f.array() < 0).any() || (f.array() >= n).any()) continue;
    // NaN (a degenerate triangle) is not > 0.05 either.
    if (!(mesh.Normal(t).z() > 0.05)) continue;
    if (up.size() >= max_triangles) {
      return absl::ResourceExhaustedError(
          StrCat("the mesh has more than ", max_triangles,
                 " triangles facing up; its silhouette is not traced"));
    }
    up.push_back(t);
  }
  PlanUnion u(weld);
  for (size_t k = 0; k < up.size(); ++k) {
    if (k % (1 << 16) == 0 && cancel.IsCancelled())
      return absl::CancelledError("footprints cancelled");
    const Eigen::Vector3i& f = mesh.triangles[up[k]];
    const auto p = [&](int i) {
      const Eigen::Vector3d& v = mesh.vertices[static_cast<size_t>(f[i])];
      return Vec2(v.x(), v.y());
    };
    u.AddTriangle(p(0), p(1), p(2));
  }
  ASSIGN_OR_RETURN(std::vector<PlanPolygon> polygons, u.Trace(cancel));
  std::vector<SceneFeature> out;
  for (size_t k = 0; k < polygons.size(); ++k) {
    SceneFeature f;
    f.id = StrCat("mesh/", k);
    f.polygons.push_back(std::move(polygons[k]));
    out.push_back(std::move(f));
  }
  return out;
}

// ---------------------------------------------------------- CoverageGrid
CoverageGrid::CoverageGrid(const Vec2& min, const Vec2& max, double cell,
                           int max_side) {
  max_side = std::max(max_side, 1);
  Vec2 extent = (max - min).cwiseMax(Vec2::Zero());
  if (!extent.allFinite()) extent = Vec2::Zero();
  double c = std::isfinite(cell) && cell > 0 ? cell : 1.0;
  c = std::max(c, extent.maxCoeff() / max_side);
  const auto side = [&](double e) {
    return std::clamp(static_cast<int>(std::ceil(e / c)), 1, max_side);
  };
  const Vec2 origin = min.allFinite() ? min : Vec2::Zero();
  mask_ =
      detect::CellMask(side(extent.x()) + 2 * kPad, side(extent.y()) + 2 * kPad,
                       origin - Vec2::Constant(kPad * c), c);
}

void CoverageGrid::Add(const Vec2& p) {
  if (!p.allFinite()) return;
  const Vec2 q = (p - mask_.origin()) / mask_.cell();
  const double i = std::floor(q.x()), j = std::floor(q.y());
  // The bbox's max edge falls on the next cell: clamp it back.
  const int w = mask_.width() - kPad, h = mask_.height() - kPad;
  if (i < kPad - 1 || j < kPad - 1 || i > w || j > h) return;
  mask_.set(std::clamp(static_cast<int>(i), kPad, w - 1),
            std::clamp(static_cast<int>(j), kPad, h - 1));
}

std::vector<PlanPolygon> CoverageGrid::Outline(int close_cells) const {
  const detect::CellMask m =
      close_cells > 1 ? detect::CloseSquare(mask_, close_cells) : mask_;
  std::vector<geometry::Ring2> rings;
  for (auto& r : detect::TraceOutline(m)) {
    geometry::Ring2 s = SimplifyRing(r, mask_.cell());
    rings.push_back(s.size() >= 3 ? std::move(s) : std::move(r));
  }
  return ToPolygons(rings);
}

// ---------------------------------------------------------- simplify
geometry::Ring2 SimplifyRing(const geometry::Ring2& ring, double tolerance) {
  const size_t n = ring.size();
  if (!(tolerance > 0) || n < 4) return ring;
  size_t far = 0;
  double far_d = -1;
  for (size_t k = 1; k < n; ++k) {
    const double d = (ring[k] - ring[0]).squaredNorm();
    if (d > far_d) {
      far_d = d;
      far = k;
    }
  }
  // The closed ring as a path 0..n (vertex n is vertex 0 again).
  std::vector<Vec2> pts(ring.begin(), ring.end());
  pts.push_back(ring[0]);
  std::vector<char> keep(n + 1, 0);
  keep[0] = keep[far] = 1;
  MarkDouglasPeucker(pts, 0, far, tolerance, &keep);
  MarkDouglasPeucker(pts, far, n, tolerance, &keep);
  geometry::Ring2 out;
  for (size_t k = 0; k < n; ++k) {
    if (keep[k]) out.push_back(ring[k]);
  }
  return out;
}

std::vector<Vec2> SimplifyPath(const std::vector<Vec2>& path,
                               double tolerance) {
  const size_t n = path.size();
  if (!(tolerance > 0) || n < 3) return path;
  std::vector<char> keep(n, 0);
  keep[0] = keep[n - 1] = 1;
  MarkDouglasPeucker(path, 0, n - 1, tolerance, &keep);
  std::vector<Vec2> out;
  for (size_t k = 0; k < n; ++k) {
    if (keep[k]) out.push_back(path[k]);
  }
  return out;
}

void SimplifyFeature(double tolerance, SceneFeature* f) {
  if (!(tolerance > 0)) return;
  for (PlanPolygon& p : f->polygons) {
    std::vector<geometry::Ring2> rings;
    for (size_t k = 0; k < p.rings.size(); ++k) {
      geometry::Ring2 s = SimplifyRing(p.rings[k], tolerance);
      if (s.size() >= 3) {
        rings.push_back(std::move(s));
      } else if (k == 0) {
        rings.push_back(std::move(p.rings[k]));
      }
    }
    p.rings = std::move(rings);
  }
  if (f->shape == FeatureShape::kLineString)
    f->path = SimplifyPath(f->path, tolerance);
}

}  // namespace vantage::report
