#include "core/viewpoints/inclined_roofs.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

namespace vantage::viewpoints {

namespace {

constexpr double kTwoPi = 2 * M_PI;

// Clockwise from north (+y), [0, 2 pi).
double PlanAzimuth(double dx, double dy) {
  double a = std::atan2(dx, dy);
  if (a < 0) a += kTwoPi;
  return a;
}

int AzimuthBin(double az, int bins) {
  return std::min(bins - 1, static_cast<int>(az / (kTwoPi / bins)));
}

}  // namespace

std::vector<OrientedCell> OrientCells(
    const std::vector<Eigen::Vector3d>& points,
    const std::vector<Eigen::Vector3d>& normals,
    const std::vector<uint8_t>& classes,
    const std::vector<geometry::Ring2>& region,
    const InclinedRoofParams& params) {
  std::array<bool, 256> use{};
  for (const uint8_t c : params.point_classes) use[c] = true;
  struct Acc {
    std::vector<int> hist;
    double zsum = 0;
    int n = 0;
  };
  const int bins = params.elevation_bins * params.azimuth_bins;
  std::map<std::pair<int64_t, int64_t>, Acc> cells;
  const double c = params.cell_size_m;
  const double elev_step = (M_PI / 2) / params.elevation_bins;
  for (size_t i = 0; i < points.size() && i < normals.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    if (!classes.empty() && (i >= classes.size() || !use[classes[i]])) continue;
    if (!region.empty() && !geometry::Contains(region, p.head<2>())) continue;
    const Eigen::Vector3d& n = normals[i];
    const double elev = std::asin(std::clamp(n.z(), -1.0, 1.0));
    if (elev < 0) continue;  // facing down: not a roof
    const int eb =
        std::min(params.elevation_bins - 1, static_cast<int>(elev / elev_step));
    const int ab = AzimuthBin(PlanAzimuth(n.x(), n.y()), params.azimuth_bins);
    auto& acc = cells[{static_cast<int64_t>(std::floor(p.x() / c)),
                       static_cast<int64_t>(std::floor(p.y() / c))}];
    if (acc.hist.empty()) acc.hist.assign(static_cast<size_t>(bins), 0);
    ++acc.hist[static_cast<size_t>(eb * params.azimuth_bins + ab)];
    acc.zsum += p.z();
    ++acc.n;
  }
  std::vector<OrientedCell> out;
  for (const auto& [key, acc] : cells) {
    if (acc.n < params.min_points_per_cell) continue;
    const int best = static_cast<int>(
        std::max_element(acc.hist.begin(), acc.hist.end()) - acc.hist.begin());
    OrientedCell cell;
    cell.center = {(static_cast<double>(key.first) + 0.5) * c,
                   (static_cast<double>(key.second) + 0.5) * c,
                   acc.zsum / acc.n};
    cell.elevation_bin = best / params.azimuth_bins;
    cell.azimuth_bin = best % params.azimuth_bins;
    // Bin centre: normal elevation (eb + 0.5) * 15 deg.
    cell.inclination_rad = M_PI / 2 - (cell.elevation_bin + 0.5) * elev_step;
    out.push_back(cell);
  }
  return out;
}

bool SupportsInclinedCell(const Viewpoint& v, const OrientedCell& cell,
                          const InclinedRoofParams& params) {
  if (cell.inclination_rad <= params.min_inclination_rad) return false;
  const Eigen::Vector3d d = v.position - cell.center;
  if (d.z() <= 0) return false;
  const double off_plumb = std::atan2(d.head<2>().norm(), d.z());
  if (off_plumb < params.cone_min_rad || off_plumb > params.cone_max_rad)
    return false;
  return AzimuthBin(PlanAzimuth(d.x(), d.y()), params.azimuth_bins) ==
         cell.azimuth_bin;
}

std::vector<Viewpoint> RetainInclinedRoofViewpoints(
    const std::vector<Viewpoint>& removed,
    const std::vector<OrientedCell>& cells, const InclinedRoofParams& params) {
  std::vector<const OrientedCell*> steep;
  for (const auto& c : cells) {
    if (c.inclination_rad > params.min_inclination_rad) steep.push_back(&c);
  }
  std::vector<Viewpoint> kept;
  for (const auto& v : removed) {
    for (const OrientedCell* c : steep) {
      if (SupportsInclinedCell(v, *c, params)) {
        Viewpoint k = v;
        k.kept_for_inclined_roof = true;
        kept.push_back(k);
        break;
      }
    }
  }
  return kept;
}

}  // namespace vantage::viewpoints
