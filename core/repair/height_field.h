#pragma once

// A 2.5D obstacle surface for airborne LiDAR: a max-height raster (digital
// surface model, DSM) of the returns, its exact dilation by a ball, and a
// triangle mesh of either for Embree (issue 7, "Fast"; the scene surface of
// paper 000 sec. 2.3 / 2.5 without Poisson).
//
// Frame: scene CRS metres. Cell (i, j) covers [x0 + i c, x0 + (i+1) c) x
// [y0 + j c, y0 + (j+1) c); values are heights (z) in metres, NaN = empty.
// Everything here is a plain function of its inputs (reentrant, no shared
// state); the CancelToken is polled about every 10^5 cells or points.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/geometry/mesh.h"

namespace vantage::repair {

struct HeightField {
  double x0 = 0, y0 = 0;  // lower-left corner of cell (0, 0)
  double cell = 1;        // metres
  int nx = 0, ny = 0;
  std::vector<double> z;  // row-major, j * nx + i; NaN = no value

  size_t Index(int i, int j) const {
    return static_cast<size_t>(j) * static_cast<size_t>(nx) +
           static_cast<size_t>(i);
  }
  double At(int i, int j) const { return z[Index(i, j)]; }
  // The cell of plan point (x, y), clamped to the grid.
  Eigen::Vector2i CellOf(double x, double y) const;
  // Height of the cell under (x, y) (clamped to the grid).
  double HeightAt(double x, double y) const {
    const Eigen::Vector2i c = CellOf(x, y);
    return At(c.x(), c.y());
  }
};

// The grid covering the plan bbox of `points` grown by `pad_m` on every
// side, with cell size `cell_m`, every value NaN. InvalidArgument for no
// points, a non-positive cell or more than 2^31 cells.
absl::StatusOr<HeightField> EmptyGrid(std::span<const Eigen::Vector3d> points,
                                      double cell_m, double pad_m);

// Max z of the points that fall in each cell of `grid` (points with
// use[i] == false are skipped; `use` empty = all). Cells without a point
// stay NaN. Cancelled.
absl::Status RasterizeMax(std::span<const Eigen::Vector3d> points,
                          const std::vector<bool>& use, HeightField& grid,
                          const CancelToken& cancel);

// How an empty cell takes its value from its filled neighbours.
enum class FillRule {
  // The highest: for the obstacle raster, since an ALS gap may be a dark
  // or glass roof and guessing high is the safe side of a collision check.
  kMax,
  // The median (upper median for an even count): for the scene raster,
  // which the visibility test samples and casts against. Most gaps are
  // shadows on the ground beside walls (sparse returns at 0.5 m cells) or
  // dark roofs: a gap takes the surface most of its neighbours are on, so
  // a street cell does not become a 1-cell tower beside a wall and a roof
  // hole (a no-data error) stays a roof.
  kMedian,
};

// Fills the empty cells (NaN) from the nearest filled ones: breadth-first
// from the filled cells over 8-neighbours, each empty cell taking `rule`
// over its already-filled neighbours (layer by layer, so the result does
// not depend on scan order). InvalidArgument if no cell has a value;
// Cancelled.
absl::Status FillEmpty(HeightField& grid, FillRule rule,
                       const CancelToken& cancel);

// The exact dilation of the solid under the height field by a ball of
// radius r (Minkowski sum; its upper surface is
//   H(x) = max over |d| <= r of h(x + d) + sqrt(r^2 - |d|^2),
// issue 7), evaluated conservatively per cell: d is the smallest distance
// between the two cells' rectangles and h the cell's max, so every point
// of a source cell is covered from every point of the target cell. The
// result has the input's grid (pad the input by r to see the whole
// dilation). Empty input cells contribute nothing; a target with no source
// within r stays NaN. Cancelled.
absl::StatusOr<HeightField> DilateByBall(const HeightField& grid, double r,
                                         const CancelToken& cancel);

enum class HeightFieldMeshing {
  // Scene surface: one top per cell whose corners follow the neighbouring
  // cells of the same surface (within `wall_jump_m` of the cell), so roofs
  // and terrain keep their slopes; vertical walls close every step between
  // cells whose tops do not meet (a jump). Watertight.
  kSlopedWithWalls,
  // Obstacle surface: one vertex per grid corner at the max of its (up to
  // four) cells: a continuous height field that is nowhere below any
  // cell's value (conservative for collision checks), no walls needed.
  kMaxCorners,
};

// A triangle mesh of `grid` (every cell must have a value: FillEmpty
// first): two triangles per cell, counter-clockwise seen from above
// (normals up), walls facing the lower side, and a skirt down to
// min(z) - 1 m along the grid border so a ray entering from the side is
// blocked too. Cancelled.
absl::StatusOr<geometry::TriangleMesh> MeshHeightField(
    const HeightField& grid, HeightFieldMeshing meshing, double wall_jump_m,
    const CancelToken& cancel);

}  // namespace vantage::repair
