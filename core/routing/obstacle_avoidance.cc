#include "core/routing/obstacle_avoidance.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <queue>

namespace vantage::routing {

namespace {

double PolylineLength(const std::vector<Eigen::Vector3d>& p) {
  double len = 0;
  for (size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

struct Search {
  const visibility::RayCaster& rc;
  const DetourParams& params;
  const CancelToken& cancel;
  Eigen::Vector3d b;
  std::vector<Eigen::Vector3d> best;
  double best_len = std::numeric_limits<double>::infinity();
  int nodes = 0;
  bool cancelled = false;

  // The boundary point of one scan from p towards b, if any.
  std::optional<Eigen::Vector3d> Scan(const Eigen::Vector3d& p,
                                      int mode) const {
    const Eigen::Vector3d d0 = (b - p).normalized();
    const double len = (b - p).norm();
    Eigen::Vector3d axis;
    if (mode == 0) {  // elevation: tilt up in the vertical plane of p-b
      axis = d0.cross(Eigen::Vector3d::UnitZ());
      if (axis.norm() < 1e-9) return std::nullopt;
      axis.normalize();
    } else {
      axis = Eigen::Vector3d(
          0, 0, mode == 1 ? -1.0 : 1.0);  // cw / ccw seen from above
    }
    auto prev = rc.FirstHit(p, d0, len);
    if (!prev) return std::nullopt;  // nothing to go around
    for (double th = params.angle_step_rad; th <= params.max_angle_rad + 1e-12;
         th += params.angle_step_rad) {
      const Eigen::Vector3d d = Eigen::AngleAxisd(th, axis) * d0;
      auto hit = rc.FirstHit(p, d, len);
      if (!hit) {
        const Eigen::Vector3d q =
            prev->point + params.boundary_offset_m * prev->normal;
        // Also leave room in the scan direction, past the silhouette edge.
        const Eigen::Vector3d along = d - d.dot(prev->normal) * prev->normal;
        if (along.norm() > 1e-6) {
          const Eigen::Vector3d q2 =
              q + params.boundary_offset_m * along.normalized();
          if (rc.Clear(p, q2)) return q2;
        }
        if (rc.Clear(p, q)) return q;
        return std::nullopt;
      }
      prev = hit;
    }
    return std::nullopt;
  }

  // Best-first over the candidate tree, ordered by length so far plus the
  // straight distance still to go (a lower bound), so the first complete
  // path taken off the queue is the shortest in the tree.
  void Run(const Eigen::Vector3d& a) {
    struct Node {
      double f, g;
      int depth;
      bool complete;
      std::vector<Eigen::Vector3d> path;
    };
    const auto worse = [](const Node& x, const Node& y) { return x.f > y.f; };
    std::priority_queue<Node, std::vector<Node>, decltype(worse)> open(worse);
    open.push({(b - a).norm(), 0.0, 0, false, {a}});
    while (!open.empty()) {
      if (cancel.IsCancelled()) {
        cancelled = true;
        return;
      }
      Node n = open.top();
      open.pop();
      if (n.complete) {
        best = std::move(n.path);
        best_len = n.g;
        return;
      }
      const Eigen::Vector3d p = n.path.back();
      if (rc.Clear(p, b)) {
        Node done = n;
        done.g += (b - p).norm();
        done.f = done.g;
        done.complete = true;
        done.path.push_back(b);
        open.push(std::move(done));
        continue;
      }
      if (n.depth >= params.max_depth || nodes >= params.max_nodes) continue;
      for (int mode = 0; mode < 3; ++mode) {
        auto q = Scan(p, mode);
        if (!q) continue;
        ++nodes;
        Node child = n;
        child.g += (*q - p).norm();
        child.f = child.g + (b - *q).norm();
        child.depth = n.depth + 1;
        child.path.push_back(*q);
        open.push(std::move(child));
      }
    }
  }
};

// Joins each point to the farthest later point it sees.
std::vector<Eigen::Vector3d> StringPull(const visibility::RayCaster& rc,
                                        const std::vector<Eigen::Vector3d>& p) {
  std::vector<Eigen::Vector3d> out = {p.front()};
  size_t i = 0;
  while (i + 1 < p.size()) {
    size_t j = p.size() - 1;
    while (j > i + 1 && !rc.Clear(p[i], p[j])) --j;
    out.push_back(p[j]);
    i = j;
  }
  return out;
}

}  // namespace

absl::StatusOr<Detour> FindDetour(const visibility::RayCaster& inflated,
                                  const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b,
                                  const DetourParams& params,
                                  const CancelToken& cancel) {
  if (!(params.angle_step_rad > 0) ||
      !(params.max_angle_rad > params.angle_step_rad) ||
      !(params.boundary_offset_m > 0) || params.max_depth < 1) {
    return absl::InvalidArgumentError("bad detour params");
  }
  Detour d;
  if (inflated.Clear(a, b)) {
    d.points = {a, b};
    d.length_m = (b - a).norm();
    return d;
  }
  Search s{inflated, params, cancel,
           b,        {},     std::numeric_limits<double>::infinity(),
           0,        false};
  s.Run(a);
  if (s.cancelled) return absl::CancelledError("cancelled");
  d.nodes = s.nodes;
  if (s.best.empty()) {
    d.outcome = DetourOutcome::kInfeasible;
    d.points = {a, b};
    d.length_m = (b - a).norm();
    return d;
  }
  d.outcome = DetourOutcome::kDetoured;
  d.points = StringPull(inflated, s.best);
  d.length_m = PolylineLength(d.points);
  return d;
}

absl::StatusOr<std::vector<Eigen::Vector3d>> AvoidObstacles(
    const visibility::RayCaster& inflated,
    const std::vector<Eigen::Vector3d>& path, const DetourParams& params,
    const CancelToken& cancel, AvoidanceReport* report) {
  AvoidanceReport rep;
  std::vector<Eigen::Vector3d> out;
  if (path.empty()) return out;
  out.push_back(path[0]);
  for (size_t i = 1; i < path.size(); ++i) {
    ++rep.legs;
    auto d = FindDetour(inflated, path[i - 1], path[i], params, cancel);
    if (!d.ok()) return d.status();
    if (d->outcome != DetourOutcome::kClear) ++rep.colliding_legs;
    if (d->outcome == DetourOutcome::kInfeasible) ++rep.infeasible_legs;
    if (d->outcome == DetourOutcome::kDetoured)
      rep.added_length_m += d->length_m - (path[i] - path[i - 1]).norm();
    out.insert(out.end(), d->points.begin() + 1, d->points.end());
  }
  if (report) *report = rep;
  return out;
}

std::vector<Eigen::Vector3d> OffsetVertices(
    const geometry::TriangleMesh& mesh, double distance,
    std::vector<Eigen::Vector3d>* normals) {
  std::vector<Eigen::Vector3d> n(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d fn =
        (mesh.vertices[static_cast<size_t>(t[1])] -
         mesh.vertices[static_cast<size_t>(t[0])])
            .cross(mesh.vertices[static_cast<size_t>(t[2])] -
                   mesh.vertices[static_cast<size_t>(t[0])]);
    for (int k = 0; k < 3; ++k)
      n[static_cast<size_t>(t[k])] += fn;  // area weighted
  }
  std::vector<Eigen::Vector3d> out(mesh.vertices.size());
  for (size_t i = 0; i < n.size(); ++i) {
    if (n[i].norm() > 0) n[i].normalize();
    out[i] = mesh.vertices[i] + distance * n[i];
  }
  if (normals) *normals = std::move(n);
  return out;
}

}  // namespace vantage::routing
