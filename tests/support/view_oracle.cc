#include "tests/support/view_oracle.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>

namespace vantage::testing {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Distance from p to the segment a-b.
double PointSegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len_sq = ab.squaredNorm();
  double t = len_sq > 0 ? (p - a).dot(ab) / len_sq : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// Distance from p to triangle abc: when p's projection onto the plane lies
// inside (same side of all three edges), the plane distance; otherwise the
// nearest of the three edges. A degenerate triangle is its edges.
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double n_len = n.norm();
  if (n_len > 0) {
    const Eigen::Vector3d u = n / n_len;
    const double h = (p - a).dot(u);
    const Eigen::Vector3d q = p - h * u;
    const double s0 = (b - a).cross(q - a).dot(u);
    const double s1 = (c - b).cross(q - b).dot(u);
    const double s2 = (a - c).cross(q - c).dot(u);
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) return std::abs(h);
  }
  return std::min({PointSegmentDistance(p, a, b), PointSegmentDistance(p, b, c),
                   PointSegmentDistance(p, c, a)});
}

// Moeller & Trumbore (1997): does the closed segment o + t d, t in [0, 1],
// cross triangle abc? Parallel segments (within a relative 1e-12) do not.
bool SegmentHitsTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                         const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d pv = d.cross(e2);
  const double det = e1.dot(pv);
  if (std::abs(det) <= 1e-12 * e1.norm() * e2.norm() * d.norm()) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d tv = o - a;
  const double u = tv.dot(pv) * inv;
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d qv = tv.cross(e1);
  const double v = d.dot(qv) * inv;
  if (v < 0 || u + v > 1) return false;
  const double t = e2.dot(qv) * inv;
  return t >= 0 && t <= 1;
}

}  // namespace

std::vector<OraclePose> OraclePosesOf(
    std::span<const visibility::ViewPose> poses) {
  std::vector<OraclePose> out;
  out.reserve(poses.size());
  for (const auto& p : poses) out.push_back(OraclePoseOf(p));
  return out;
}

std::vector<OraclePoint> OraclePointsOf(
    std::span<const visibility::SurfaceSample> samples) {
  std::vector<OraclePoint> out;
  out.reserve(samples.size());
  for (const auto& s : samples) out.push_back({s.position, s.normal});
  return out;
}

ViewOracle::ViewOracle(const geometry::TriangleMesh& mesh) {
  const int nv = static_cast<int>(mesh.vertices.size());
  double area = 0;
  for (const auto& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= nv) continue;
    Tri tri{mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
    const double a2 = (tri.b - tri.a).cross(tri.c - tri.a).norm();
    if (!(a2 > 0)) continue;
    area += 0.5 * a2;
    tri_.push_back(tri);
  }
  if (tri_.empty()) {
    cell_start_.assign(2, 0);
    return;
  }
  lo_ = Eigen::Vector3d::Constant(kInf);
  hi_ = Eigen::Vector3d::Constant(-kInf);
  for (const auto& t : tri_) {
    for (const auto* v : {&t.a, &t.b, &t.c}) {
      lo_ = lo_.cwiseMin(*v);
      hi_ = hi_.cwiseMax(*v);
    }
  }
  const double extent = (hi_ - lo_).maxCoeff();
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(1e-6 * extent + 1e-6);
  lo_ -= pad;
  hi_ += pad;
  // Cells about twice a typical triangle's size (surface meshes fill a 2D
  // subset of the grid), at most 200 per axis.
  const double s =
      std::max(2.0 * std::sqrt(area / static_cast<double>(tri_.size())),
               (hi_ - lo_).maxCoeff() / 200.0);
  for (int k = 0; k < 3; ++k) {
    dims_[k] =
        std::clamp(static_cast<int>(std::ceil((hi_[k] - lo_[k]) / s)), 1, 200);
    cell_[k] = (hi_[k] - lo_[k]) / dims_[k];
  }
  const int64_t cells = static_cast<int64_t>(dims_[0]) * dims_[1] * dims_[2];
  // Two passes (count, then fill) over each triangle's bounding cells.
  auto cell_range = [&](const Tri& t, int lo_c[3], int hi_c[3]) {
    // Widened by a hair so a triangle on a cell boundary is in both cells
    // (the walk may enter either).
    const Eigen::Vector3d tl = t.a.cwiseMin(t.b).cwiseMin(t.c) - pad;
    const Eigen::Vector3d th = t.a.cwiseMax(t.b).cwiseMax(t.c) + pad;
    for (int k = 0; k < 3; ++k) {
      lo_c[k] = std::clamp(static_cast<int>((tl[k] - lo_[k]) / cell_[k]), 0,
                           dims_[k] - 1);
      hi_c[k] = std::clamp(static_cast<int>((th[k] - lo_[k]) / cell_[k]), 0,
                           dims_[k] - 1);
    }
  };
  cell_start_.assign(static_cast<size_t>(cells) + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int64_t> fill;
    if (pass == 1) {
      for (int64_t c = 0; c < cells; ++c)
        cell_start_[static_cast<size_t>(c + 1)] +=
            cell_start_[static_cast<size_t>(c)];
      cell_tris_.resize(static_cast<size_t>(cell_start_.back()));
      fill.assign(cell_start_.begin(), cell_start_.end() - 1);
    }
    for (size_t t = 0; t < tri_.size(); ++t) {
      int lc[3], hc[3];
      cell_range(tri_[t], lc, hc);
      for (int k = lc[2]; k <= hc[2]; ++k) {
        for (int j = lc[1]; j <= hc[1]; ++j) {
          for (int i = lc[0]; i <= hc[0]; ++i) {
            const int64_t c = CellIndex(i, j, k);
            if (pass == 0) {
              ++cell_start_[static_cast<size_t>(c + 1)];
            } else {
              cell_tris_[static_cast<size_t>(fill[static_cast<size_t>(c)]++)] =
                  static_cast<int32_t>(t);
            }
          }
        }
      }
    }
  }
}

template <typename F>
bool ViewOracle::WalkSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             F&& visit_cell) const {
  if (tri_.empty()) return false;
  // Clip to the grid's box (slabs).
  const Eigen::Vector3d d = b - a;
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-300) {
      if (a[k] < lo_[k] || a[k] > hi_[k]) return false;
      continue;
    }
    double u = (lo_[k] - a[k]) / d[k], v = (hi_[k] - a[k]) / d[k];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
    if (t0 > t1) return false;
  }
  // Amanatides & Woo (1987) voxel traversal from the entry point.
  const Eigen::Vector3d start = a + t0 * d;
  int cell[3], step[3];
  double t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    cell[k] = std::clamp(static_cast<int>((start[k] - lo_[k]) / cell_[k]), 0,
                         dims_[k] - 1);
    if (d[k] > 0) {
      step[k] = 1;
      t_max[k] = (lo_[k] + (cell[k] + 1) * cell_[k] - a[k]) / d[k];
      t_delta[k] = cell_[k] / d[k];
    } else if (d[k] < 0) {
      step[k] = -1;
      t_max[k] = (lo_[k] + cell[k] * cell_[k] - a[k]) / d[k];
      t_delta[k] = -cell_[k] / d[k];
    } else {
      step[k] = 0;
      t_max[k] = kInf;
      t_delta[k] = kInf;
    }
  }
  for (;;) {
    if (visit_cell(CellIndex(cell[0], cell[1], cell[2]))) return true;
    int k = 0;
    if (t_max[1] < t_max[k]) k = 1;
    if (t_max[2] < t_max[k]) k = 2;
    if (t_max[k] > t1) return false;
    cell[k] += step[k];
    if (cell[k] < 0 || cell[k] >= dims_[k]) return false;
    t_max[k] += t_delta[k];
  }
}

bool ViewOracle::SegmentClear(const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, double eps_m) const {
  if (!a.allFinite() || !b.allFinite()) return false;
  const double len = (b - a).norm();
  if (len <= 2 * eps_m) return true;
  const Eigen::Vector3d u = (b - a) / len;
  const Eigen::Vector3d o = a + eps_m * u, e = b - eps_m * u;
  const Eigen::Vector3d d = e - o;
  const bool hit = WalkSegment(o, e, [&](int64_t c) {
    for (int64_t i = cell_start_[static_cast<size_t>(c)];
         i < cell_start_[static_cast<size_t>(c + 1)]; ++i) {
      const Tri& t =
          tri_[static_cast<size_t>(cell_tris_[static_cast<size_t>(i)])];
      if (SegmentHitsTriangle(o, d, t.a, t.b, t.c)) return true;
    }
    return false;
  });
  return !hit;
}

std::optional<double> ViewOracle::DistanceToMesh(const Eigen::Vector3d& p,
                                                 double max_distance_m) const {
  if (tri_.empty() || !p.allFinite() || !(max_distance_m >= 0))
    return std::nullopt;
  int lc[3], hc[3];
  for (int k = 0; k < 3; ++k) {
    const double l = (p[k] - max_distance_m - lo_[k]) / cell_[k];
    const double h = (p[k] + max_distance_m - lo_[k]) / cell_[k];
    if (h < 0 || l >= dims_[k]) return std::nullopt;  // box misses the grid
    lc[k] = std::clamp(static_cast<int>(std::floor(l)), 0, dims_[k] - 1);
    hc[k] = std::clamp(static_cast<int>(std::floor(h)), 0, dims_[k] - 1);
  }
  double best = kInf;
  for (int k = lc[2]; k <= hc[2]; ++k) {
    for (int j = lc[1]; j <= hc[1]; ++j) {
      for (int i = lc[0]; i <= hc[0]; ++i) {
        const int64_t c = CellIndex(i, j, k);
        for (int64_t n = cell_start_[static_cast<size_t>(c)];
             n < cell_start_[static_cast<size_t>(c + 1)]; ++n) {
          const Tri& t =
              tri_[static_cast<size_t>(cell_tris_[static_cast<size_t>(n)])];
          best = std::min(best, PointTriangleDistance(p, t.a, t.b, t.c));
        }
      }
    }
  }
  if (best > max_distance_m) return std::nullopt;
  return best;
}

std::optional<Eigen::Vector2d> ViewOracle::Project(const OraclePose& pose,
                                                   const OracleCamera& camera,
                                                   const Eigen::Vector3d& p) {
  const double h = pose.heading_rad, t = pose.pitch_rad;
  // The optical axis; the image's x axis horizontal, to the right of the
  // heading (roll 0); its y axis completes a right-handed frame with the
  // axis looking forward: up = right x forward.
  const Eigen::Vector3d forward(std::sin(h) * std::cos(t),
                                std::cos(h) * std::cos(t), std::sin(t));
  const Eigen::Vector3d right(std::cos(h), -std::sin(h), 0);
  const Eigen::Vector3d up = right.cross(forward);
  const Eigen::Vector3d v = p - Eigen::Vector3d(pose.x, pose.y, pose.z);
  const double depth = v.dot(forward);
  if (!(depth > 0)) return std::nullopt;
  const double f_px = camera.focal_m / camera.pixel_m;
  return Eigen::Vector2d(f_px * v.dot(right) / depth, f_px * v.dot(up) / depth);
}

double ViewOracle::Incidence(const OraclePose& pose,
                             const OraclePoint& sample) {
  const Eigen::Vector3d to_cam =
      Eigen::Vector3d(pose.x, pose.y, pose.z) - sample.position;
  const double c =
      to_cam.dot(sample.normal) / (to_cam.norm() * sample.normal.norm());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

bool ViewOracle::Sees(const OraclePose& pose, const OracleCamera& camera,
                      const OraclePoint& sample,
                      const OracleSeeParams& see) const {
  const Eigen::Vector3d c(pose.x, pose.y, pose.z);
  const double dist = (sample.position - c).norm();
  if (!(dist >= see.min_distance_m && dist <= see.max_distance_m)) return false;
  const auto xy = Project(pose, camera, sample.position);
  if (!xy || std::abs(xy->x()) > 0.5 * camera.width_px - see.margin_px ||
      std::abs(xy->y()) > 0.5 * camera.height_px - see.margin_px)
    return false;
  if (!(Incidence(pose, sample) <= see.max_incidence_rad)) return false;
  return SegmentClear(c, sample.position, see.eps_m);
}

std::vector<std::string> ViewOracle::Violations(
    const OraclePose& view, const OracleCamera& camera,
    std::span<const OraclePoint> samples, std::span<const OraclePose> others,
    const OracleLimits& limits) const {
  std::vector<std::string> out;
  auto say = [&](auto&&... parts) {
    std::ostringstream os;
    (os << ... << parts);
    out.push_back(os.str());
  };
  const Eigen::Vector3d c(view.x, view.y, view.z);
  if (!c.allFinite() || !std::isfinite(view.heading_rad) ||
      !std::isfinite(view.pitch_rad)) {
    say("pose is not finite");
    return out;
  }
  if (view.z - limits.ground_z < limits.safety_altitude_m)
    say("z ", view.z - limits.ground_z, " m above ground < safety altitude ",
        limits.safety_altitude_m, " m");
  constexpr double kTol = 1e-9;
  if (view.pitch_rad < limits.pitch_min_rad - kTol ||
      view.pitch_rad > limits.pitch_max_rad + kTol)
    say("pitch ", view.pitch_rad * 180 / M_PI,
        " deg outside the gimbal range [", limits.pitch_min_rad * 180 / M_PI,
        ", ", limits.pitch_max_rad * 180 / M_PI, "] deg");
  std::optional<double> near;
  if (limits.clearance_m > 0) {
    near = DistanceToMesh(c, limits.clearance_m);
    if (near && *near < limits.clearance_m)
      say("clearance ", *near, " m to the model < ", limits.clearance_m, " m");
  }
  if (!near && Inside(c)) say("inside the model");
  if (limits.min_baseline_m > 0) {
    for (size_t i = 0; i < others.size(); ++i) {
      const double b =
          (Eigen::Vector3d(others[i].x, others[i].y, others[i].z) - c).norm();
      if (b < limits.min_baseline_m) {
        say("baseline ", b, " m to view ", i, " < ", limits.min_baseline_m,
            " m");
        break;
      }
    }
  }
  if (!samples.empty()) {
    int seen = 0, beyond = 0;
    for (const auto& s : samples) {
      if (!Sees(view, camera, s, limits.see)) continue;
      ++seen;
      beyond += Incidence(view, s) > limits.incidence_limit_rad;
    }
    if (seen == 0 && limits.require_something_seen)
      say("sees none of the ", samples.size(), " samples");
    if (seen > 0 && beyond > limits.incidence_max_share * seen)
      say(beyond, " of ", seen, " seen samples beyond ",
          limits.incidence_limit_rad * 180 / M_PI, " deg incidence (> ",
          100 * limits.incidence_max_share, " %)");
  }
  return out;
}

std::vector<std::string> ViewOracle::AnchorViolations(
    const OraclePose& view, const OracleCamera& camera,
    const OraclePoint& anchor, double max_distance_m, double max_angle_rad,
    bool require_seen, const OracleSeeParams& see) const {
  std::vector<std::string> out;
  const double dist =
      (anchor.position - Eigen::Vector3d(view.x, view.y, view.z)).norm();
  if (!(dist <= max_distance_m)) {
    std::ostringstream os;
    os << "anchor at " << dist << " m > " << max_distance_m << " m";
    out.push_back(os.str());
  }
  const double ang = Incidence(view, anchor);
  if (!(ang <= max_angle_rad)) {
    std::ostringstream os;
    os << "anchor seen at " << ang * 180 / M_PI << " deg from its normal > "
       << max_angle_rad * 180 / M_PI << " deg";
    out.push_back(os.str());
  }
  if (require_seen && !Sees(view, camera, anchor, see))
    out.push_back("anchor not seen");
  return out;
}

int ViewOracle::FirstHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                         double t_max, double* t_hit) const {
  int best = -1;
  double best_t = kInf;
  const Eigen::Vector3d seg = d * t_max;
  // Cells come in ray order: once a hit lies before the end of the cell
  // being walked, no later cell can hold a nearer one. The walk reports
  // cells, not their exit parameter, so keep walking while the best hit is
  // not yet inside a visited cell's box.
  WalkSegment(o, o + seg, [&](int64_t c) {
    for (int64_t n = cell_start_[static_cast<size_t>(c)];
         n < cell_start_[static_cast<size_t>(c + 1)]; ++n) {
      const int ti = cell_tris_[static_cast<size_t>(n)];
      const Tri& t = tri_[static_cast<size_t>(ti)];
      // Moeller-Trumbore again, keeping t.
      const Eigen::Vector3d e1 = t.b - t.a, e2 = t.c - t.a;
      const Eigen::Vector3d pv = seg.cross(e2);
      const double det = e1.dot(pv);
      if (std::abs(det) <= 1e-12 * e1.norm() * e2.norm() * seg.norm()) continue;
      const Eigen::Vector3d tv = o - t.a;
      const double u = tv.dot(pv) / det;
      if (u < 0 || u > 1) continue;
      const Eigen::Vector3d qv = tv.cross(e1);
      const double v = seg.dot(qv) / det;
      if (v < 0 || u + v > 1) continue;
      const double s = e2.dot(qv) / det;
      if (s > 1e-12 && s <= 1 && s < best_t) {
        best_t = s;
        best = ti;
      }
    }
    if (best < 0) return false;
    // Stop when the hit point lies in this cell.
    const Eigen::Vector3d h = o + best_t * seg;
    const int64_t i = c % dims_[0], j = (c / dims_[0]) % dims_[1],
                  k = c / (static_cast<int64_t>(dims_[0]) * dims_[1]);
    const Eigen::Vector3d clo =
        lo_ + Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j),
                              static_cast<double>(k))
                  .cwiseProduct(cell_);
    const Eigen::Vector3d chi = clo + cell_;
    return (h.array() <= chi.array() + 1e-9).all() &&
           (h.array() >= clo.array() - 1e-9).all();
  });
  if (best >= 0 && t_hit) *t_hit = best_t * t_max;
  return best;
}

bool ViewOracle::Inside(const Eigen::Vector3d& p) const {
  if (tri_.empty() || !p.allFinite()) return false;
  const double reach = 2 * (hi_ - lo_).norm() + 1;
  int back = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[axis] = sign;
      double t = 0;
      const int hit = FirstHit(p, d, reach, &t);
      if (hit < 0) continue;
      const Tri& tr = tri_[static_cast<size_t>(hit)];
      back += (tr.b - tr.a).cross(tr.c - tr.a).dot(d) > 0;
    }
  }
  return back >= 4;
}

OracleCoverageResult ViewOracle::Coverage(std::span<const OraclePoint> samples,
                                          std::span<const OraclePose> views,
                                          const OracleCamera& camera,
                                          int min_views,
                                          const OracleSeeParams& see) const {
  OracleCoverageResult r;
  r.views_per_sample.assign(samples.size(), 0);
  const int threads = static_cast<int>(
      std::clamp<unsigned>(std::thread::hardware_concurrency(), 1, 8));
  std::vector<std::vector<int>> counts(static_cast<size_t>(threads),
                                       std::vector<int>(samples.size(), 0));
  std::atomic<size_t> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (size_t v; (v = next.fetch_add(1)) < views.size();) {
        for (size_t s = 0; s < samples.size(); ++s) {
          if (Sees(views[v], camera, samples[s], see))
            ++counts[static_cast<size_t>(t)][s];
        }
      }
    });
  }
  for (auto& th : pool) th.join();
  for (const auto& c : counts) {
    for (size_t s = 0; s < samples.size(); ++s) r.views_per_sample[s] += c[s];
  }
  for (const int n : r.views_per_sample) r.covered += n >= min_views;
  r.share = samples.empty() ? 0.0
                            : static_cast<double>(r.covered) /
                                  static_cast<double>(samples.size());
  return r;
}

bool OracleSees(const geometry::TriangleMesh& mesh, const OraclePose& pose,
                const OracleCamera& camera, const OraclePoint& sample,
                double max_incidence_rad, double max_distance_m) {
  OracleSeeParams see;
  see.max_incidence_rad = max_incidence_rad;
  see.max_distance_m = max_distance_m;
  return ViewOracle(mesh).Sees(pose, camera, sample, see);
}

std::vector<std::string> OracleViolations(const geometry::TriangleMesh& mesh,
                                          const OraclePose& view,
                                          const OracleCamera& camera,
                                          std::span<const OraclePoint> samples,
                                          std::span<const OraclePose> others,
                                          const OracleLimits& limits) {
  return ViewOracle(mesh).Violations(view, camera, samples, others, limits);
}

OracleCoverageResult OracleCoverage(const geometry::TriangleMesh& mesh,
                                    std::span<const OraclePoint> samples,
                                    std::span<const OraclePose> views,
                                    const OracleCamera& camera, int min_views,
                                    double max_incidence_rad,
                                    double max_distance_m) {
  OracleSeeParams see;
  see.max_incidence_rad = max_incidence_rad;
  see.max_distance_m = max_distance_m;
  return ViewOracle(mesh).Coverage(samples, views, camera, min_views, see);
}

}  // namespace vantage::testing
