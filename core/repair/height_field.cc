#include "core/repair/height_field.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/common/strings.h"

namespace vantage::repair {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A raster larger than this is a parameter mistake (0.05 m cells over a
// city), not a job: 2^28 cells are 2 GiB of heights.
constexpr size_t kMaxCells = size_t{1} << 28;
constexpr size_t kCancelEvery = 1 << 17;

}  // namespace

Eigen::Vector2i HeightField::CellOf(double x, double y) const {
  const int i = static_cast<int>(std::floor((x - x0) / cell));
  const int j = static_cast<int>(std::floor((y - y0) / cell));
  return {std::clamp(i, 0, nx - 1), std::clamp(j, 0, ny - 1)};
}

absl::StatusOr<HeightField> EmptyGrid(std::span<const Eigen::Vector3d> points,
                                      double cell_m, double pad_m) {
  if (points.empty()) return absl::InvalidArgumentError("no points to raster");
  if (!(cell_m > 0) || !(pad_m >= 0))
    return absl::InvalidArgumentError("raster cell must be > 0, pad >= 0");
  Eigen::Vector2d lo = points[0].head<2>(), hi = lo;
  for (const auto& p : points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  if (!lo.allFinite() || !hi.allFinite())
    return absl::InvalidArgumentError("non-finite point coordinates");
  HeightField g;
  g.cell = cell_m;
  g.x0 = std::floor((lo.x() - pad_m) / cell_m) * cell_m;
  g.y0 = std::floor((lo.y() - pad_m) / cell_m) * cell_m;
  const double nx = std::floor((hi.x() + pad_m - g.x0) / cell_m) + 1;
  const double ny = std::floor((hi.y() + pad_m - g.y0) / cell_m) + 1;
  if (nx * ny > static_cast<double>(kMaxCells)) {
    return absl::InvalidArgumentError(
        StrCat("a ", cell_m, " m raster of this extent has ", nx * ny,
               " cells (limit ", kMaxCells, "): use larger cells"));
  }
  g.nx = static_cast<int>(nx);
  g.ny = static_cast<int>(ny);
  g.z.assign(static_cast<size_t>(g.nx) * static_cast<size_t>(g.ny),
             std::numeric_limits<double>::quiet_NaN());
  return g;
}

absl::Status RasterizeMax(std::span<const Eigen::Vector3d> points,
                          const std::vector<bool>& use, HeightField& grid,
                          const CancelToken& cancel) {
  for (size_t k = 0; k < points.size(); ++k) {
    if (k % kCancelEvery == 0 && cancel.IsCancelled())
      return absl::CancelledError("cancelled");
    if (!use.empty() && !use[k]) continue;
    const Eigen::Vector3d& p = points[k];
    const double fi = std::floor((p.x() - grid.x0) / grid.cell);
    const double fj = std::floor((p.y() - grid.y0) / grid.cell);
    if (!(fi >= 0 && fj >= 0 && fi < grid.nx && fj < grid.ny)) continue;
    double& z = grid.z[grid.Index(static_cast<int>(fi), static_cast<int>(fj))];
    if (!(z >= p.z())) z = p.z();  // NaN compares false: first point wins
  }
  return absl::OkStatus();
}

absl::Status FillEmpty(HeightField& grid, FillRule rule,
                       const CancelToken& cancel) {
  const int nx = grid.nx, ny = grid.ny;
  std::vector<uint8_t> done(grid.z.size(), 0);
  std::vector<uint32_t> frontier;
  for (size_t k = 0; k < grid.z.size(); ++k) {
    if (!std::isnan(grid.z[k])) {
      done[k] = 1;
      frontier.push_back(static_cast<uint32_t>(k));
    }
  }
  if (frontier.empty())
    return absl::InvalidArgumentError("the raster has no filled cell");
  if (frontier.size() == grid.z.size()) return absl::OkStatus();
  std::vector<uint32_t> next;
  std::vector<double> value;
  size_t work = 0;
  while (!frontier.empty()) {
    next.clear();
    for (const uint32_t k : frontier) {
      const int i = static_cast<int>(k % static_cast<uint32_t>(nx));
      const int j = static_cast<int>(k / static_cast<uint32_t>(nx));
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj;
          if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
          const size_t n = grid.Index(a, b);
          if (done[n]) continue;
          done[n] = 2;  // queued for this layer
          next.push_back(static_cast<uint32_t>(n));
        }
      }
      if (++work % kCancelEvery == 0 && cancel.IsCancelled())
        return absl::CancelledError("cancelled");
    }
    value.assign(next.size(), -kInf);
    for (size_t q = 0; q < next.size(); ++q) {
      const int i = static_cast<int>(next[q] % static_cast<uint32_t>(nx));
      const int j = static_cast<int>(next[q] / static_cast<uint32_t>(nx));
      std::array<double, 8> around;
      int n_around = 0;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj;
          if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
          const size_t n = grid.Index(a, b);
          if (done[n] == 1) around[static_cast<size_t>(n_around++)] = grid.z[n];
        }
      }
      if (rule == FillRule::kMax) {
        value[q] = *std::max_element(around.begin(), around.begin() + n_around);
      } else {
        auto mid = around.begin() + n_around / 2;
        std::nth_element(around.begin(), mid, around.begin() + n_around);
        value[q] = *mid;
      }
    }
    for (size_t q = 0; q < next.size(); ++q) {
      grid.z[next[q]] = value[q];
      done[next[q]] = 1;
    }
    frontier.swap(next);
  }
  return absl::OkStatus();
}

absl::StatusOr<HeightField> DilateByBall(const HeightField& grid, double r,
                                         const CancelToken& cancel) {
  if (!(r > 0))
    return absl::InvalidArgumentError("dilation radius must be > 0");
  struct Offset {
    int di, dj;
    double bonus;
  };
  // Cells whose rectangles come within r of each other: the gap between
  // two cells i apart is (|i| - 1) cells.
  const int reach = static_cast<int>(std::ceil(r / grid.cell)) + 1;
  std::vector<Offset> offsets;
  for (int dj = -reach; dj <= reach; ++dj) {
    for (int di = -reach; di <= reach; ++di) {
      const double gx = std::max(std::abs(di) - 1, 0) * grid.cell;
      const double gy = std::max(std::abs(dj) - 1, 0) * grid.cell;
      const double d2 = gx * gx + gy * gy;
      if (d2 <= r * r) offsets.push_back({di, dj, std::sqrt(r * r - d2)});
    }
  }
  const int nx = grid.nx, ny = grid.ny;
  std::vector<double> in(grid.z.size());
  for (size_t k = 0; k < in.size(); ++k)
    in[k] = std::isnan(grid.z[k]) ? -kInf : grid.z[k];
  HeightField out = grid;
  std::fill(out.z.begin(), out.z.end(), -kInf);
  // One pass per offset over whole rows: contiguous, vectorisable max.
  for (const Offset& o : offsets) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    const int i0 = std::max(0, -o.di), i1 = std::min(nx, nx - o.di);
    for (int j = std::max(0, -o.dj); j < std::min(ny, ny - o.dj); ++j) {
      double* dst = &out.z[out.Index(0, j)];
      const double* src = &in[grid.Index(0, j + o.dj)] + o.di;
      for (int i = i0; i < i1; ++i) dst[i] = std::max(dst[i], src[i] + o.bonus);
    }
  }
  for (double& z : out.z) {
    if (z == -kInf) z = std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

absl::StatusOr<geometry::TriangleMesh> MeshHeightField(
    const HeightField& grid, HeightFieldMeshing meshing, double wall_jump_m,
    const CancelToken& cancel) {
  const int nx = grid.nx, ny = grid.ny;
  if (nx <= 0 || ny <= 0) return absl::InvalidArgumentError("empty raster");
  double zmin = kInf;
  for (const double z : grid.z) {
    if (std::isnan(z))
      return absl::InvalidArgumentError("raster has empty cells: fill first");
    zmin = std::min(zmin, z);
  }
  const int cx = nx + 1, cy = ny + 1;  // corners
  geometry::TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<size_t>(cx) * static_cast<size_t>(cy));
  mesh.triangles.reserve(2 * grid.z.size());
  // vid[4 * corner + s]: the vertex of the corner's cell in slot s, slot
  // s = (s & 1 ? right : left) + (s & 2 ? upper : lower) cell of the corner.
  std::vector<int> vid(4 * static_cast<size_t>(cx) * static_cast<size_t>(cy),
                       -1);
  const auto corner = [&](int a, int b) {
    return static_cast<size_t>(b) * static_cast<size_t>(cx) +
           static_cast<size_t>(a);
  };
  for (int b = 0; b < cy; ++b) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    for (int a = 0; a < cx; ++a) {
      std::array<double, 4> h;
      std::array<bool, 4> ok;
      for (int s = 0; s < 4; ++s) {
        const int i = a - 1 + (s & 1), j = b - 1 + (s >> 1);
        ok[s] = i >= 0 && j >= 0 && i < nx && j < ny;
        h[s] = ok[s] ? grid.At(i, j) : 0;
      }
      std::array<double, 4> zc{};
      for (int s = 0; s < 4; ++s) {
        if (!ok[s]) continue;
        if (meshing == HeightFieldMeshing::kMaxCorners) {
          double m = -kInf;
          for (int t = 0; t < 4; ++t)
            if (ok[t]) m = std::max(m, h[t]);
          zc[s] = m;
        } else {
          double sum = 0;
          int n = 0;
          for (int t = 0; t < 4; ++t) {
            if (ok[t] && std::abs(h[t] - h[s]) <= wall_jump_m) {
              sum += h[t];
              ++n;
            }
          }
          zc[s] = sum / n;
        }
      }
      const size_t k = corner(a, b);
      for (int s = 0; s < 4; ++s) {
        if (!ok[s]) continue;
        for (int t = 0; t < s; ++t) {
          if (ok[t] && zc[t] == zc[s]) {
            vid[4 * k + s] = vid[4 * k + t];
            break;
          }
        }
        if (vid[4 * k + s] >= 0) continue;
        vid[4 * k + s] = static_cast<int>(mesh.vertices.size());
        mesh.vertices.emplace_back(grid.x0 + a * grid.cell,
                                   grid.y0 + b * grid.cell, zc[s]);
      }
    }
  }
  // The vertex of cell (i, j) at its corner (i + dx, j + dy).
  const auto v = [&](int i, int j, int dx, int dy) {
    return vid[4 * corner(i + dx, j + dy) + (1 - dx) + 2 * (1 - dy)];
  };
  const auto add = [&](int p, int q, int r, const Eigen::Vector3d& facing) {
    const Eigen::Vector3d n = (mesh.vertices[static_cast<size_t>(q)] -
                               mesh.vertices[static_cast<size_t>(p)])
                                  .cross(mesh.vertices[static_cast<size_t>(r)] -
                                         mesh.vertices[static_cast<size_t>(p)]);
    if (n.squaredNorm() < 1e-18) return;  // degenerate
    if (n.dot(facing) < 0) std::swap(q, r);
    mesh.triangles.emplace_back(p, q, r);
  };
  // A vertical quad between two cells' edges at the shared corners 1, 2:
  // a1/a2 of the first cell, b1/b2 of the second; faces the lower side.
  const auto wall = [&](int a1, int a2, int b1, int b2,
                        const Eigen::Vector3d& a_to_b) {
    if (a1 == b1 && a2 == b2) return;
    const auto z = [&](int id) {
      return mesh.vertices[static_cast<size_t>(id)].z();
    };
    const Eigen::Vector3d facing =
        z(a1) + z(a2) > z(b1) + z(b2) ? a_to_b : Eigen::Vector3d(-a_to_b);
    if (a1 == b1) {
      add(a1, a2, b2, facing);
    } else if (a2 == b2) {
      add(a1, b1, a2, facing);
    } else {
      add(a1, b1, b2, facing);
      add(a1, b2, a2, facing);
      if ((z(a1) - z(b1)) * (z(a2) - z(b2)) < 0) {  // the edges cross
        add(a1, b1, a2, facing);
        add(b1, b2, a2, facing);
      }
    }
  };
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(),
                        ey = Eigen::Vector3d::UnitY(),
                        up = Eigen::Vector3d::UnitZ();
  for (int j = 0; j < ny; ++j) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    for (int i = 0; i < nx; ++i) {
      const int v00 = v(i, j, 0, 0), v10 = v(i, j, 1, 0), v11 = v(i, j, 1, 1),
                v01 = v(i, j, 0, 1);
      add(v00, v10, v11, up);
      add(v00, v11, v01, up);
      if (i + 1 < nx)
        wall(v(i, j, 1, 0), v(i, j, 1, 1), v(i + 1, j, 0, 0), v(i + 1, j, 0, 1),
             ex);
      if (j + 1 < ny)
        wall(v(i, j, 0, 1), v(i, j, 1, 1), v(i, j + 1, 0, 0), v(i, j + 1, 1, 0),
             ey);
    }
  }
  // Skirt: the border edges down to below the lowest cell.
  const double zbot = zmin - 1.0;
  const auto skirt = [&](int t1, int t2, const Eigen::Vector3d& out) {
    const int b1 = static_cast<int>(mesh.vertices.size());
    Eigen::Vector3d p1 = mesh.vertices[static_cast<size_t>(t1)],
                    p2 = mesh.vertices[static_cast<size_t>(t2)];
    p1.z() = zbot;
    p2.z() = zbot;
    mesh.vertices.push_back(p1);
    mesh.vertices.push_back(p2);
    add(t1, b1, b1 + 1, out);
    add(t1, b1 + 1, t2, out);
  };
  for (int i = 0; i < nx; ++i) {
    skirt(v(i, 0, 0, 0), v(i, 0, 1, 0), -ey);
    skirt(v(i, ny - 1, 0, 1), v(i, ny - 1, 1, 1), ey);
  }
  for (int j = 0; j < ny; ++j) {
    skirt(v(0, j, 0, 0), v(0, j, 0, 1), -ex);
    skirt(v(nx - 1, j, 1, 0), v(nx - 1, j, 1, 1), ex);
  }
  return mesh;
}

}  // namespace vantage::repair
