#include "core/repair/point_normals.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/status_macros.h"

namespace vantage::repair {

absl::StatusOr<PointNormals> PointNormals::Create(
    const std::vector<Eigen::Vector3d>& points, const std::vector<bool>& use,
    const HeightField& grid, int k, double wall_probe_m,
    const CancelToken& cancel) {
  if (k < 3) return absl::InvalidArgumentError("normal_k must be >= 3");
  if (grid.nx <= 0 || grid.ny <= 0)
    return absl::InvalidArgumentError("empty raster");
  PointNormals pn;
  pn.points_ = &points;
  pn.k_ = k;
  pn.wall_probe_m_ = wall_probe_m;
  pn.grid_ = grid;
  pn.grid_.z.clear();
  pn.grid_.z.shrink_to_fit();
  {
    std::vector<Eigen::Vector3d> corners = {
        {grid.x0, grid.y0, 0},
        {grid.x0 + grid.nx * grid.cell, grid.y0 + grid.ny * grid.cell, 0}};
    ASSIGN_OR_RETURN(pn.top_, EmptyGrid(corners, 1.0, wall_probe_m + 1.0));
    RETURN_IF_ERROR(RasterizeMax(points, use, pn.top_, cancel));
  }
  const HeightField& g = pn.grid_;
  std::vector<uint32_t> cell(points.size(), UINT32_MAX);
  pn.start_.assign(static_cast<size_t>(g.nx) * static_cast<size_t>(g.ny) + 1,
                   0);
  for (size_t i = 0; i < points.size(); ++i) {
    if (i % (size_t{1} << 17) == 0 && cancel.IsCancelled())
      return absl::CancelledError("cancelled");
    if (!use.empty() && !use[i]) continue;
    const double fi = std::floor((points[i].x() - g.x0) / g.cell);
    const double fj = std::floor((points[i].y() - g.y0) / g.cell);
    if (!(fi >= 0 && fj >= 0 && fi < g.nx && fj < g.ny)) continue;
    cell[i] = static_cast<uint32_t>(
        g.Index(static_cast<int>(fi), static_cast<int>(fj)));
    ++pn.start_[cell[i] + 1];
  }
  for (size_t c = 1; c < pn.start_.size(); ++c)
    pn.start_[c] += pn.start_[c - 1];
  pn.ids_.resize(pn.start_.back());
  std::vector<uint32_t> fill(pn.start_.begin(), pn.start_.end() - 1);
  for (size_t i = 0; i < points.size(); ++i) {
    if (cell[i] != UINT32_MAX)
      pn.ids_[fill[cell[i]]++] = static_cast<uint32_t>(i);
  }
  return pn;
}

Eigen::Vector3d PointNormals::At(size_t index) const {
  const Eigen::Vector3d& q = (*points_)[index];
  const HeightField& g = grid_;
  const Eigen::Vector2i c = g.CellOf(q.x(), q.y());
  // k nearest by rings of cells around q's cell: after ring R every point
  // closer than q's plan distance to the block's border has been seen.
  std::vector<std::pair<double, uint32_t>> best;  // sorted by distance^2
  best.reserve(static_cast<size_t>(k_) + 1);
  const auto offer = [&](uint32_t id) {
    const double d2 = ((*points_)[id] - q).squaredNorm();
    if (static_cast<int>(best.size()) == k_ && d2 >= best.back().first) return;
    best.insert(
        std::upper_bound(best.begin(), best.end(), std::make_pair(d2, id)),
        {d2, id});
    if (static_cast<int>(best.size()) > k_) best.pop_back();
  };
  const int max_ring = std::max(g.nx, g.ny);
  for (int ring = 0; ring <= max_ring; ++ring) {
    const int i0 = c.x() - ring, i1 = c.x() + ring, j0 = c.y() - ring,
              j1 = c.y() + ring;
    const auto visit = [&](int i, int j) {
      if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) return;
      const size_t cell = g.Index(i, j);
      for (uint32_t p = start_[cell]; p < start_[cell + 1]; ++p) offer(ids_[p]);
    };
    for (int j = std::max(j0, 0); j <= std::min(j1, g.ny - 1); ++j) {
      if (j == j0 || j == j1) {
        for (int i = std::max(i0, 0); i <= std::min(i1, g.nx - 1); ++i)
          visit(i, j);
      } else {
        visit(i0, j);
        if (i1 != i0) visit(i1, j);
      }
    }
    if (i0 <= 0 && j0 <= 0 && i1 >= g.nx - 1 && j1 >= g.ny - 1) break;
    if (static_cast<int>(best.size()) == k_) {
      const double reach = std::min(
          {q.x() - (g.x0 + i0 * g.cell), g.x0 + (i1 + 1) * g.cell - q.x(),
           q.y() - (g.y0 + j0 * g.cell), g.y0 + (j1 + 1) * g.cell - q.y()});
      if (reach > 0 && best.back().first <= reach * reach) break;
    }
  }
  if (best.size() < 3) return Eigen::Vector3d::UnitZ();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& [d2, id] : best) mean += (*points_)[id] - q;
  mean /= static_cast<double>(best.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& [d2, id] : best) {
    const Eigen::Vector3d d = (*points_)[id] - q - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  // Eigenvalues ascending: a plane needs two clearly non-zero ones.
  if (!(es.eigenvalues()(1) > 1e-6 * es.eigenvalues()(2)))
    return Eigen::Vector3d::UnitZ();
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (!n.allFinite() || n.norm() < 0.5) return Eigen::Vector3d::UnitZ();
  n.normalize();
  if (n.z() < 0) n = -n;
  if (std::abs(n.z()) <= 0.5) {
    const Eigen::Vector2d h(n.x(), n.y());
    if (h.norm() > 1e-6) {
      const Eigen::Vector2d step = wall_probe_m_ * h.normalized();
      const Eigen::Vector2d p = q.head<2>();
      const auto top = [&](double x, double y) {
        const double z = top_.HeightAt(x, y);
        return std::isnan(z) ? -std::numeric_limits<double>::infinity() : z;
      };
      if (top(p.x() + step.x(), p.y() + step.y()) >
          top(p.x() - step.x(), p.y() - step.y()))
        n = -n;
    }
  }
  return n;
}

}  // namespace vantage::repair
