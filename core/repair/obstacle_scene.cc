#include "core/repair/obstacle_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::repair {

std::vector<Eigen::Vector3d> ObstacleScene::GroundNear(double x, double y,
                                                       double radius_m,
                                                       size_t max_count) const {
  const HeightField& g = surface;
  std::vector<Eigen::Vector3d> out;
  if (g.nx == 0 || g.ny == 0 || !(radius_m >= 0)) return out;
  if (x < g.x0 || y < g.y0 || x > g.x0 + g.cell * g.nx ||
      y > g.y0 + g.cell * g.ny)
    return out;
  const Eigen::Vector2i c = g.CellOf(x, y);
  const int r = static_cast<int>(std::ceil(radius_m / g.cell));
  double low = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector3d> cells;
  for (int j = std::max(0, c.y() - r); j <= std::min(g.ny - 1, c.y() + r);
       ++j) {
    for (int i = std::max(0, c.x() - r); i <= std::min(g.nx - 1, c.x() + r);
         ++i) {
      const double z = g.At(i, j);
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d p(g.x0 + (i + 0.5) * g.cell,
                              g.y0 + (j + 0.5) * g.cell, z);
      if ((p.head<2>() - Eigen::Vector2d(x, y)).norm() > radius_m) continue;
      low = std::min(low, z);
      cells.push_back(p);
    }
  }
  for (const auto& p : cells) {
    if (p.z() <= low + 1.0) out.push_back(p);
  }
  const Eigen::Vector2d q(x, y);
  std::sort(out.begin(), out.end(), [&](const auto& a, const auto& b) {
    return (a.template head<2>() - q).squaredNorm() <
           (b.template head<2>() - q).squaredNorm();
  });
  if (out.size() > max_count) out.resize(max_count);
  return out;
}

absl::StatusOr<std::vector<Eigen::Vector3d>> SampleMeshSurface(
    const geometry::TriangleMesh& mesh, double spacing_m, size_t max_points) {
  if (!(spacing_m > 0) || !std::isfinite(spacing_m))
    return absl::InvalidArgumentError("sampling spacing must be > 0");
  std::vector<Eigen::Vector3d> out;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(t[0])];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<size_t>(t[1])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<size_t>(t[2])];
    const double longest =
        std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const double steps = std::ceil(longest / spacing_m);
    if (!std::isfinite(steps))
      return absl::InvalidArgumentError("mesh has a non-finite vertex");
    const int n = std::max(1, static_cast<int>(std::min(steps, 1e6)));
    const size_t add =
        static_cast<size_t>(n + 1) * static_cast<size_t>(n + 2) / 2;
    if (out.size() + add > max_points)
      return absl::InvalidArgumentError(
          StrCat("the mesh needs more than ", max_points, " raster samples at ",
                 spacing_m, " m"));
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const double u = static_cast<double>(i) / n;
        const double v = static_cast<double>(j) / n;
        out.push_back(a + u * (b - a) + v * (c - a));
      }
    }
  }
  return out;
}

absl::StatusOr<ObstacleScene> BuildObstacleScene(
    std::span<const Eigen::Vector3d> points, GapFill fill,
    const ObstacleSceneParams& params, const CancelToken& cancel) {
  if (points.empty())
    return absl::InvalidArgumentError("the obstacle scene has no points");
  if (!(params.cell_m > 0) || !(params.safety_distance_m >= 0))
    return absl::InvalidArgumentError(
        "obstacle raster cell must be > 0 and safety distance >= 0");
  // Pad by the safety distance (and a cell) so the whole dilation fits.
  ASSIGN_OR_RETURN(HeightField grid,
                   EmptyGrid(points, params.cell_m,
                             params.safety_distance_m + 2.0 * params.cell_m));
  RETURN_IF_ERROR(RasterizeMax(points, {}, grid, cancel));
  if (fill == GapFill::kHighest) {
    RETURN_IF_ERROR(FillEmpty(grid, FillRule::kMax, cancel));
  } else {
    double low = std::numeric_limits<double>::infinity();
    for (const double z : grid.z) {
      if (std::isfinite(z)) low = std::min(low, z);
    }
    for (double& z : grid.z) {
      if (!std::isfinite(z)) z = low;
    }
  }
  ObstacleScene out;
  ASSIGN_OR_RETURN(const HeightField dilated,
                   DilateByBall(grid, params.safety_distance_m, cancel));
  HeightField filled = dilated;
  RETURN_IF_ERROR(FillEmpty(filled, FillRule::kMax, cancel));
  ASSIGN_OR_RETURN(const geometry::TriangleMesh mesh,
                   MeshHeightField(filled, HeightFieldMeshing::kMaxCorners,
                                   /*wall_jump_m=*/1.0, cancel));
  out.inflated_triangles = static_cast<int64_t>(mesh.triangles.size());
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  ASSIGN_OR_RETURN(out.inflated, visibility::RayCaster::Create(mesh));
  out.surface = std::move(grid);
  return out;
}

}  // namespace vantage::repair
