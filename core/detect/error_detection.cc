#include "core/detect/error_detection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/common/strings.h"
#include "core/geometry/grid_index.h"

namespace vantage::detect {

namespace {

struct Tri2 {
  Eigen::Vector3d a, b, c;
  int face = 0;
  // Steeper than max_roof_slope: not a modelled roof cell, but points on
  // it are explained by it (a mansard, a parapet face).
  bool steep = false;
  // The triangle's own plane (unit normal up): faces of real models are
  // not always planar, and a point on one of its triangles is on the roof.
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
};

// Barycentric plan containment (inclusive).
bool InTriangle(const Tri2& t, double x, double y) {
  const double d = (t.b.y() - t.c.y()) * (t.a.x() - t.c.x()) +
                   (t.c.x() - t.b.x()) * (t.a.y() - t.c.y());
  if (std::abs(d) < 1e-12) return false;
  const double l1 = ((t.b.y() - t.c.y()) * (x - t.c.x()) +
                     (t.c.x() - t.b.x()) * (y - t.c.y())) /
                    d;
  const double l2 = ((t.c.y() - t.a.y()) * (x - t.c.x()) +
                     (t.a.x() - t.c.x()) * (y - t.c.y())) /
                    d;
  const double l3 = 1 - l1 - l2;
  return l1 >= -1e-9 && l2 >= -1e-9 && l3 >= -1e-9;
}

double SegmentDistance2(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t =
      len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Plan distance from (x, y) to the triangle, 0 inside.
double PlanDistance(const Tri2& t, double x, double y) {
  if (InTriangle(t, x, y)) return 0;
  const Eigen::Vector2d p(x, y);
  return std::min({SegmentDistance2(p, t.a.head<2>(), t.b.head<2>()),
                   SegmentDistance2(p, t.b.head<2>(), t.c.head<2>()),
                   SegmentDistance2(p, t.c.head<2>(), t.a.head<2>())});
}

// Height of the triangle's plane at (x, y).
double ZAt(const Tri2& t, double x, double y) {
  const Eigen::Vector3d n = (t.b - t.a).cross(t.c - t.a);
  if (std::abs(n.z()) < 1e-12) return std::max({t.a.z(), t.b.z(), t.c.z()});
  return t.a.z() - (n.x() * (x - t.a.x()) + n.y() * (y - t.a.y())) / n.z();
}

struct FacePlane {
  Eigen::Vector3d n;  // unit, pointing up
  Eigen::Vector3d p;  // a point on it
};

struct CellStats {
  int tri = -1;  // roof triangle under the cell centre (highest)
  double roof_z = 0;
  int points = 0;
  int outliers = 0;
  // Points on another building's roof that overhangs this one here: the
  // cell is hidden, neither supported nor a no-data error.
  int hidden = 0;
  double dev_sum = 0;
  double dev_max = 0;
};

// Where the survey has data at all: 5 m cells holding any point (any
// class), plus every empty region enclosed by them (a glass roof without
// returns is inside the survey; the land beyond the tile edge is not).
// Empty cells reachable from the raster border are outside.
CellMask Coverage(const std::vector<Eigen::Vector3d>& points, double cell) {
  if (points.empty()) return CellMask();
  Eigen::Vector2d lo = points[0].head<2>(), hi = lo;
  for (const auto& p : points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  lo -= Eigen::Vector2d::Constant(cell);
  const int w = static_cast<int>((hi.x() - lo.x()) / cell) + 2;
  const int h = static_cast<int>((hi.y() - lo.y()) / cell) + 2;
  CellMask occupied(w, h, lo, cell);
  for (const auto& p : points) {
    occupied.set(static_cast<int>((p.x() - lo.x()) / cell),
                 static_cast<int>((p.y() - lo.y()) / cell));
  }
  CellMask outside(w, h, lo, cell);
  std::vector<std::pair<int, int>> stack;
  for (int i = 0; i < w; ++i) {
    stack.emplace_back(i, 0);
    stack.emplace_back(i, h - 1);
  }
  for (int j = 0; j < h; ++j) {
    stack.emplace_back(0, j);
    stack.emplace_back(w - 1, j);
  }
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    if (!occupied.in(i, j) || occupied.at(i, j) || outside.at(i, j)) continue;
    outside.set(i, j);
    stack.emplace_back(i + 1, j);
    stack.emplace_back(i - 1, j);
    stack.emplace_back(i, j + 1);
    stack.emplace_back(i, j - 1);
  }
  CellMask covered(w, h, lo, cell);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) covered.set(i, j, !outside.at(i, j));
  }
  return covered;
}

bool Covered(const CellMask& coverage, const Eigen::Vector2d& p) {
  if (coverage.width() == 0) return false;
  const Eigen::Vector2d d = (p - coverage.origin()) / coverage.cell();
  return coverage.at(static_cast<int>(std::floor(d.x())),
                     static_cast<int>(std::floor(d.y())));
}

}  // namespace

std::string_view ErrorKindName(ErrorKind kind) {
  return kind == ErrorKind::kNoData ? "no_data" : "outlier";
}

absl::StatusOr<DetectionResult> DetectModelErrors(
    const io::CityModel& model, const geometry::PointCloud& cloud,
    const DetectionParams& params, const CancelToken& cancel,
    ProgressSink& progress) {
  if (absl::Status s = params.Validate(); !s.ok()) return s;
  DetectionResult result;
  // Roof evidence: the requested classes, or everything if none is present.
  std::vector<bool> keep_class(256, params.point_classes.empty());
  for (const uint8_t c : params.point_classes) keep_class[c] = true;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (keep_class[cloud.classification[i]]) pts.push_back(cloud.points[i]);
  }
  if (pts.empty() && !params.point_classes.empty()) {
    pts = cloud.points;
    result.used_all_classes = true;
  }
  const geometry::GridIndex2 index(pts, 4.0);
  const CellMask coverage = Coverage(cloud.points, params.coverage_cell_m);
  const double c = params.cell_size_m;
  const size_t nb = model.buildings.size();

  // Roof triangles and face planes of every building first: a point over
  // one building may be explained by another's roof (a building part that
  // overhangs it), which a per-building test alone would call an outlier.
  struct BuildingRoof {
    std::vector<Tri2> tris;
    std::vector<FacePlane> planes;
    Eigen::Vector2d lo, hi;  // plan box of the non-steep roof triangles
  };
  std::vector<BuildingRoof> roofs(nb);
  constexpr double kGlobalCell = 4.0;
  std::unordered_map<uint64_t, std::vector<std::pair<uint32_t, uint32_t>>>
      global;  // 4 m cell -> (building, triangle)
  const auto cell_key = [](int64_t i, int64_t j) {
    return (static_cast<uint64_t>(i) << 32) ^ static_cast<uint32_t>(j);
  };
  for (size_t bi = 0; bi < nb; ++bi) {
    const io::CityBuilding& b = model.buildings[bi];
    BuildingRoof& roof = roofs[bi];
    roof.planes.resize(b.faces.size());
    for (size_t f = 0; f < b.faces.size(); ++f) {
      Eigen::Vector3d n = geometry::NewellNormal(b.faces[f].polygon[0]);
      if (n.z() < 0) n = -n;
      const double len = n.norm();
      roof.planes[f] = {
          len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ(),
          b.faces[f].polygon[0][0]};
    }
    roof.lo =
        Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    roof.hi = -roof.lo;
    for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
      const int f = b.face_of_triangle[t];
      if (b.faces[static_cast<size_t>(f)].type != io::SurfaceType::kRoof)
        continue;
      const auto& tri = b.mesh.triangles[t];
      Tri2 t2{b.mesh.vertices[static_cast<size_t>(tri[0])],
              b.mesh.vertices[static_cast<size_t>(tri[1])],
              b.mesh.vertices[static_cast<size_t>(tri[2])], f};
      t2.steep = std::abs(roof.planes[static_cast<size_t>(f)].n.z()) <
                 std::cos(params.max_roof_slope_rad);  // a vertical "roof"
      {
        Eigen::Vector3d tn = (t2.b - t2.a).cross(t2.c - t2.a);
        if (tn.z() < 0) tn = -tn;
        const double len = tn.norm();
        t2.n = len > 0 ? Eigen::Vector3d(tn / len)
                       : roof.planes[static_cast<size_t>(f)].n;
      }
      Eigen::Vector2d tlo =
          t2.a.head<2>().cwiseMin(t2.b.head<2>()).cwiseMin(t2.c.head<2>());
      Eigen::Vector2d thi =
          t2.a.head<2>().cwiseMax(t2.b.head<2>()).cwiseMax(t2.c.head<2>());
      if (!t2.steep) {
        roof.lo = roof.lo.cwiseMin(tlo);
        roof.hi = roof.hi.cwiseMax(thi);
      }
      const auto idx = static_cast<uint32_t>(roof.tris.size());
      roof.tris.push_back(t2);
      // Filed with the half-cell margin the lookup accepts.
      tlo.array() -= 0.5 * params.cell_size_m;
      thi.array() += 0.5 * params.cell_size_m;
      for (auto i = static_cast<int64_t>(std::floor(tlo.x() / kGlobalCell));
           i <= static_cast<int64_t>(std::floor(thi.x() / kGlobalCell)); ++i) {
        for (auto j = static_cast<int64_t>(std::floor(tlo.y() / kGlobalCell));
             j <= static_cast<int64_t>(std::floor(thi.y() / kGlobalCell)); ++j)
          global[cell_key(i, j)].emplace_back(static_cast<uint32_t>(bi), idx);
      }
    }
  }
  // True when another building's roof face contains `p` in plan (within
  // half a cell) and lies within the outlier threshold of it.
  const auto explained_elsewhere = [&](size_t self, const Eigen::Vector3d& p) {
    const auto it = global.find(
        cell_key(static_cast<int64_t>(std::floor(p.x() / kGlobalCell)),
                 static_cast<int64_t>(std::floor(p.y() / kGlobalCell))));
    if (it == global.end()) return false;
    for (const auto& [ob, ot] : it->second) {
      if (ob == self) continue;
      const BuildingRoof& r = roofs[ob];
      const Tri2& tr = r.tris[ot];
      if (PlanDistance(tr, p.x(), p.y()) > 0.5 * c) continue;
      if (std::abs(tr.n.dot(p - tr.a)) <= params.outlier_threshold_m)
        return true;
    }
    return false;
  };

  for (size_t bi = 0; bi < nb; ++bi) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    if (bi % 16 == 0) {
      progress.Report("detect",
                      static_cast<double>(bi) / static_cast<double>(nb),
                      StrCat(bi, " of ", nb, " buildings"));
    }
    const io::CityBuilding& b = model.buildings[bi];
    const std::vector<Tri2>& tris = roofs[bi].tris;
    const Eigen::Vector2d lo = roofs[bi].lo, hi = roofs[bi].hi;
    BuildingReport report;
    report.id = b.id;
    if (!std::isfinite(lo.x())) {  // no roof triangle that is not steep
      result.buildings.push_back(report);
      continue;
    }
    const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) / c)) + 1;
    const int h = static_cast<int>(std::ceil((hi.y() - lo.y()) / c)) + 1;
    if (static_cast<int64_t>(w) * h > 16'000'000) {
      return absl::InvalidArgumentError(StrCat("building ", b.id, " spans ", w,
                                               " x ", h,
                                               " cells; raise cell_size_m"));
    }
    CellMask modelled(w, h, lo, c);
    std::vector<CellStats> cells(static_cast<size_t>(w) *
                                 static_cast<size_t>(h));
    // Cells per triangle (cell-centre sampling), and each cell's candidate
    // triangles for exact point assignment.
    std::vector<std::vector<int>> candidates(cells.size());
    for (size_t t = 0; t < tris.size(); ++t) {
      const Tri2& tr = tris[t];
      const double x0 = std::min({tr.a.x(), tr.b.x(), tr.c.x()}),
                   x1 = std::max({tr.a.x(), tr.b.x(), tr.c.x()});
      const double y0 = std::min({tr.a.y(), tr.b.y(), tr.c.y()}),
                   y1 = std::max({tr.a.y(), tr.b.y(), tr.c.y()});
      const int i0 = std::max(0, static_cast<int>((x0 - lo.x()) / c)),
                i1 = std::min(w - 1, static_cast<int>((x1 - lo.x()) / c));
      const int j0 = std::max(0, static_cast<int>((y0 - lo.y()) / c)),
                j1 = std::min(h - 1, static_cast<int>((y1 - lo.y()) / c));
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          const size_t k = modelled.Index(i, j);
          candidates[k].push_back(static_cast<int>(t));
          if (tr.steep) continue;
          const Eigen::Vector2d ctr = modelled.Center(i, j);
          if (!InTriangle(tr, ctr.x(), ctr.y())) continue;
          const double z = ZAt(tr, ctr.x(), ctr.y());
          if (cells[k].tri < 0 || z > cells[k].roof_z) {
            cells[k].tri = static_cast<int>(t);
            cells[k].roof_z = z;
          }
          modelled.set(i, j);
        }
      }
    }
    // Assign points: the roof face nearest to the point among those whose
    // triangles contain it in plan or lie within half a cell of it (a point
    // on the border between two faces, or on a face another face overhangs
    // in the model, belongs to the face it is on, not to the highest one;
    // faces too steep to be modelled roof cells count too, so their points
    // (a mansard, a parapet) are not outliers of the roof beside them:
    // otherwise every face border is a one-cell outlier seam). Its plane
    // gives the orthogonal distance. Points outside the roof in plan do not
    // count for this building.
    const double border = 0.5 * c;
    index.ForEachNear(lo, hi, [&](uint32_t pi) {
      const Eigen::Vector3d& p = pts[pi];
      const int i = static_cast<int>((p.x() - lo.x()) / c);
      const int j = static_cast<int>((p.y() - lo.y()) / c);
      if (!modelled.at(i, j)) return;
      CellStats& cs = cells[modelled.Index(i, j)];
      double d = std::numeric_limits<double>::infinity();
      bool inside = false;
      for (const int t : candidates[modelled.Index(i, j)]) {
        const Tri2& tr = tris[static_cast<size_t>(t)];
        const double plan = PlanDistance(tr, p.x(), p.y());
        if (plan > border) continue;
        inside |= plan == 0;
        const double dt = tr.n.dot(p - tr.a);
        if (std::abs(dt) < std::abs(d)) d = dt;
      }
      // A point in a border cell but outside this building's roof in plan
      // is evidence for its neighbour (a lower roof next door), not an
      // outlier here.
      if (!inside) return;
      if (std::abs(d) > params.outlier_threshold_m &&
          explained_elsewhere(bi, p)) {
        ++cs.hidden;  // on the roof of a building part that overhangs this
        return;
      }
      ++cs.points;
      ++report.points;
      if (std::abs(d) > params.outlier_threshold_m) {
        ++cs.outliers;
        cs.dev_sum += d;
        cs.dev_max = std::max(cs.dev_max, std::abs(d));
      }
    });
    CellMask no_data(w, h, lo, c), outlier(w, h, lo, c);
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i < w; ++i) {
        if (!modelled.at(i, j)) continue;
        ++report.modelled_cells;
        if (Covered(coverage, modelled.Center(i, j))) ++report.covered_cells;
        const CellStats& cs = cells[modelled.Index(i, j)];
        if (cs.points == 0) {
          // Outside the survey there is no evidence either way; under
          // another building's roof no survey can see this one.
          if (!Covered(coverage, modelled.Center(i, j)) || cs.hidden > 0)
            continue;
          no_data.set(i, j);
          ++report.no_data_cells;
        } else if (cs.outliers >= params.outlier_cell_fraction * cs.points) {
          outlier.set(i, j);
          ++report.outlier_cells;
        }
      }
    }
    result.buildings.push_back(report);
    for (const ErrorKind kind : {ErrorKind::kNoData, ErrorKind::kOutlier}) {
      CellMask mask = kind == ErrorKind::kNoData ? no_data : outlier;
      const int k =
          static_cast<int>(std::lround(2 * params.opening_radius_m / c));
      // Outlier cells are a majority vote, a coin flip on cells an error
      // covers by half: close first so a 1 m dormer that straddles cells is
      // one region, then open. No-data cells are missing points, and
      // closing them would join sampling gaps: open only.
      if (k > 1 && kind == ErrorKind::kOutlier)
        mask = And(CloseSquare(mask, k), modelled);
      if (k > 1) mask = And(OpenSquare(mask, k), modelled);
      for (const CellMask& comp : ConnectedComponents(mask)) {
        if (comp.Area() + 1e-9 < params.min_area_m2 || comp.Count() == 0)
          continue;
        Roi roi;
        roi.building_id = b.id;
        roi.kind = kind;
        // A no-data region is the set of cells without any point. Cells on
        // its border that are partly void are empty only when no point fell
        // in their covered part (at 12 pts/m^2 and 0.5 m cells, e^-3(1-t)
        // for void fraction t), so the detected border lies on average
        // 0.18 cells inside the true one: offset the outline by c/4 (on a 4x
        // finer raster, within the modelled roof). Outlier cells use a
        // majority vote, which is already centred on the border.
        if (kind == ErrorKind::kNoData) {
          const CellMask fine =
              And(Dilate(Upsample(comp, 4), 1), Upsample(modelled, 4));
          roi.polygon = TraceOutline(fine);
          roi.area_m2 = fine.Area();
        } else {
          roi.polygon = TraceOutline(comp);
          roi.area_m2 = comp.Area();
        }
        const CellMask buffered = DilateDisk(comp, params.buffer_m);
        roi.buffered_polygon = TraceOutline(buffered);
        roi.buffered_area_m2 = buffered.Area();
        double zsum = 0, dsum = 0;
        int n = 0, outliers = 0;
        roi.min_roof_height_m = std::numeric_limits<double>::infinity();
        roi.max_roof_height_m = -std::numeric_limits<double>::infinity();
        Eigen::Vector2d csum = Eigen::Vector2d::Zero();
        for (int j = 0; j < h; ++j) {
          for (int i = 0; i < w; ++i) {
            if (!comp.at(i, j)) continue;
            const CellStats& cs = cells[comp.Index(i, j)];
            zsum += cs.roof_z;
            csum += comp.Center(i, j);
            roi.min_roof_height_m = std::min(roi.min_roof_height_m, cs.roof_z);
            roi.max_roof_height_m = std::max(roi.max_roof_height_m, cs.roof_z);
            ++n;
            roi.point_count += cs.points;
            outliers += cs.outliers;
            dsum += cs.dev_sum;
            roi.max_deviation_m = std::max(roi.max_deviation_m, cs.dev_max);
          }
        }
        roi.roof_height_m = zsum / n;
        roi.centroid = csum / n;
        roi.mean_deviation_m = outliers > 0 ? dsum / outliers : 0.0;
        result.rois.push_back(std::move(roi));
      }
    }
  }
  progress.Report("detect", 1.0,
                  StrCat(result.rois.size(), " regions of interest"));
  return result;
}

}  // namespace vantage::detect
