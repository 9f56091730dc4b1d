#include "core/reconstruct/inflated_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::reconstruct {

namespace {

// Grid indices are (x, y, z) with x fastest: bit (z * ny + y) * row + x,
// rows padded to whole 64-bit words so that a row is a run of words.
struct Grid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // corner of voxel 0
  double cell = 1;
  int64_t nx = 0, ny = 0, nz = 0;
  int64_t row = 0;  // nx rounded up to 64
  int64_t size() const { return row * ny * nz; }
  int64_t Index(int64_t x, int64_t y, int64_t z) const {
    return (z * ny + y) * row + x;
  }
};

class BitGrid {
 public:
  explicit BitGrid(int64_t n) : words_(static_cast<size_t>((n + 63) / 64)) {}
  bool Get(int64_t i) const {
    return (words_[static_cast<size_t>(i >> 6)] >> (i & 63)) & 1u;
  }
  void Set(int64_t i) {
    words_[static_cast<size_t>(i >> 6)] |= uint64_t{1} << (i & 63);
  }
  int64_t Count() const {
    int64_t n = 0;
    for (const uint64_t w : words_) n += __builtin_popcountll(w);
    return n;
  }
  uint64_t& Word(int64_t w) { return words_[static_cast<size_t>(w)]; }
  uint64_t Word(int64_t w) const { return words_[static_cast<size_t>(w)]; }

 private:
  std::vector<uint64_t> words_;
};

// Triangle-box overlap by the separating axis theorem (Akenine-Moller,
// "Fast 3D triangle-box overlap testing", 2001: the 3 box normals, the
// triangle normal and the 9 edge cross products). Vertices relative to the
// box centre; `h` the half size. Touching counts as overlap.
bool TriangleBoxOverlap(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                        const Eigen::Vector3d& v2, double h) {
  for (int k = 0; k < 3; ++k) {
    if (std::min({v0[k], v1[k], v2[k]}) > h ||
        std::max({v0[k], v1[k], v2[k]}) < -h)
      return false;
  }
  const Eigen::Vector3d e[3] = {v1 - v0, v2 - v1, v0 - v2};
  const Eigen::Vector3d n = e[0].cross(e[1]);
  const double r_n = h * n.cwiseAbs().sum();
  if (std::abs(n.dot(v0)) > r_n) return false;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d a = Eigen::Vector3d::Unit(i).cross(e[j]);
      const double p0 = a.dot(v0), p1 = a.dot(v1), p2 = a.dot(v2);
      const double r = h * a.cwiseAbs().sum();
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r)
        return false;
    }
  }
  return true;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// 1D squared distance transform of sampled functions (Felzenszwalb and
// Huttenlocher, "Distance Transforms of Sampled Functions", 2012, sec. 3):
// d(q) = min_p (q - p)^2 + f(p), O(n) by the lower envelope of parabolas.
// `v`, `z` are scratch of size n and n + 1. Infinite f(p) take no part.
void Edt1d(const double* f, int64_t n, int64_t stride, double* d,
           std::vector<int64_t>& v, std::vector<double>& z) {
  int64_t k = -1;
  for (int64_t q = 0; q < n; ++q) {
    const double fq = f[q * stride];
    if (fq == kInf) continue;
    while (k >= 0) {
      const int64_t p = v[static_cast<size_t>(k)];
      const double s = ((fq + static_cast<double>(q * q)) -
                        (f[p * stride] + static_cast<double>(p * p))) /
                       (2.0 * static_cast<double>(q - p));
      if (s <= z[static_cast<size_t>(k)]) {
        --k;
        continue;
      }
      ++k;
      v[static_cast<size_t>(k)] = q;
      z[static_cast<size_t>(k)] = s;
      z[static_cast<size_t>(k) + 1] = kInf;
      break;
    }
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
    }
  }
  if (k < 0) {
    for (int64_t q = 0; q < n; ++q) d[q] = kInf;
    return;
  }
  int64_t j = 0;
  for (int64_t q = 0; q < n; ++q) {
    while (z[static_cast<size_t>(j) + 1] < static_cast<double>(q)) ++j;
    const int64_t p = v[static_cast<size_t>(j)];
    d[q] = static_cast<double>((q - p) * (q - p)) + f[p * stride];
  }
}

// The 1D transform with the box-gap kernel h(t) = max(0, |t| - 1)^2, the
// squared gap between two unit intervals t cells apart: for integers,
// h(t) = min over e in {-1, 0, 1} of (t - e)^2, so it is the parabola
// transform followed by a minimum over the 3 neighbours. In place on
// f[0], f[stride], ...; `tmp` has n entries.
void BoxGap1d(double* f, int64_t n, int64_t stride, std::vector<double>& tmp,
              std::vector<int64_t>& v, std::vector<double>& z) {
  Edt1d(f, n, stride, tmp.data(), v, z);
  for (int64_t q = 0; q < n; ++q) {
    double m = tmp[static_cast<size_t>(q)];
    if (q > 0) m = std::min(m, tmp[static_cast<size_t>(q) - 1]);
    if (q + 1 < n) m = std::min(m, tmp[static_cast<size_t>(q) + 1]);
    f[q * stride] = m;
  }
}

int64_t Cells(double extent, double pad, double cell) {
  return static_cast<int64_t>(std::ceil((extent + 2 * pad) / cell)) + 1;
}

// Marks solid every voxel that the outside cannot reach: the interior of
// a closed building is as much an obstacle as its dilated surface. The
// outside is grown from the grid's border (always free: the grid is
// padded) by sweeps along +-x, +-y, +-z until nothing changes, rows and
// slices word-parallel: O(n / 64) per y/z sweep, O(n) per x sweep, a few
// rounds for building-like shapes, one extra bit per voxel.
absl::Status FillEnclosed(const Grid& g, BitGrid& solid,
                          const CancelToken& cancel) {
  BitGrid out(g.size());
  const int64_t words = g.row / 64;  // per row
  const auto w = [&](int64_t y, int64_t z) { return (z * g.ny + y) * words; };
  const auto free_at = [&](int64_t i) { return !solid.Get(i); };
  for (int64_t z = 0; z < g.nz; ++z) {
    for (int64_t y = 0; y < g.ny; ++y) {
      const bool border = z == 0 || y == 0 || z == g.nz - 1 || y == g.ny - 1;
      for (int64_t x = 0; x < g.nx; ++x) {
        if ((border || x == 0 || x == g.nx - 1) && free_at(g.Index(x, y, z)))
          out.Set(g.Index(x, y, z));
      }
    }
  }
  // Padding bits past nx are solid for the sweeps (never reached).
  const uint64_t last_mask =
      g.nx % 64 == 0 ? ~uint64_t{0} : (uint64_t{1} << (g.nx % 64)) - 1;
  const auto free_word = [&](int64_t base, int64_t k) {
    const uint64_t f = ~solid.Word(base + k);
    return k == words - 1 ? f & last_mask : f;
  };
  bool changed = true;
  while (changed) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    changed = false;
    const auto merge = [&](int64_t dst, int64_t src) {
      for (int64_t k = 0; k < words; ++k) {
        const uint64_t add =
            out.Word(src + k) & free_word(dst, k) & ~out.Word(dst + k);
        if (add) {
          out.Word(dst + k) |= add;
          changed = true;
        }
      }
    };
    for (int64_t z = 0; z < g.nz; ++z) {
      for (int64_t y = 1; y < g.ny; ++y) merge(w(y, z), w(y - 1, z));
      for (int64_t y = g.ny - 2; y >= 0; --y) merge(w(y, z), w(y + 1, z));
    }
    for (int64_t z = 1; z < g.nz; ++z)
      for (int64_t y = 0; y < g.ny; ++y) merge(w(y, z), w(y, z - 1));
    for (int64_t z = g.nz - 2; z >= 0; --z)
      for (int64_t y = 0; y < g.ny; ++y) merge(w(y, z), w(y, z + 1));
    for (int64_t z = 0; z < g.nz; ++z) {
      for (int64_t y = 0; y < g.ny; ++y) {
        const int64_t base = g.Index(0, y, z);
        // A row without solid voxels (most of a city's grid) is reached
        // whole as soon as one of its voxels is: word by word.
        bool any_solid = false, any_out = false;
        for (int64_t k = 0; k < words; ++k) {
          any_solid |= solid.Word(w(y, z) + k) != 0;
          any_out |= out.Word(w(y, z) + k) != 0;
        }
        if (!any_solid) {
          if (!any_out) continue;
          for (int64_t k = 0; k < words; ++k) {
            const uint64_t full = k == words - 1 ? last_mask : ~uint64_t{0};
            if (out.Word(w(y, z) + k) != full) {
              out.Word(w(y, z) + k) = full;
              changed = true;
            }
          }
          continue;
        }
        bool run = false;
        for (int64_t x = 0; x < g.nx; ++x) {
          if (solid.Get(base + x)) {
            run = false;
          } else if (out.Get(base + x)) {
            run = true;
          } else if (run) {
            out.Set(base + x);
            changed = true;
          }
        }
        run = false;
        for (int64_t x = g.nx - 1; x >= 0; --x) {
          if (solid.Get(base + x)) {
            run = false;
          } else if (out.Get(base + x)) {
            run = true;
          } else if (run) {
            out.Set(base + x);
            changed = true;
          }
        }
      }
    }
  }
  for (int64_t z = 0; z < g.nz; ++z) {
    for (int64_t y = 0; y < g.ny; ++y) {
      const int64_t base = w(y, z);
      for (int64_t k = 0; k < words; ++k)
        solid.Word(base + k) |= free_word(base, k) & ~out.Word(base + k);
    }
  }
  return absl::OkStatus();
}

}  // namespace

struct InflatedModel::Impl {
  Grid grid;
  BitGrid solid{0};
  int64_t voxels = 0;
  int64_t triangles = 0;
  std::unique_ptr<visibility::RayCaster> caster;
};

InflatedModel::InflatedModel(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
InflatedModel::~InflatedModel() = default;

const visibility::RayCaster& InflatedModel::caster() const {
  return *impl_->caster;
}
int64_t InflatedModel::voxel_count() const { return impl_->voxels; }
int64_t InflatedModel::triangle_count() const { return impl_->triangles; }

bool InflatedModel::Inside(const Eigen::Vector3d& p) const {
  const Grid& g = impl_->grid;
  const Eigen::Vector3d u = (p - g.origin) / g.cell;
  if (!u.allFinite()) return false;
  const int64_t x = static_cast<int64_t>(std::floor(u.x()));
  const int64_t y = static_cast<int64_t>(std::floor(u.y()));
  const int64_t z = static_cast<int64_t>(std::floor(u.z()));
  if (x < 0 || y < 0 || z < 0 || x >= g.nx || y >= g.ny || z >= g.nz)
    return false;
  return impl_->solid.Get(g.Index(x, y, z));
}

// The steps, with n voxels, S surface voxels and T triangles:
//  1. conservative surface voxels: every voxel a triangle's closed box
//     overlap test accepts (SAT), O(T + voxels of the triangles' boxes);
//     kept as sorted column lists (O(S) memory, not a grid of distances);
//  2. per z slice: the squared box gap (in cells) to the nearest surface
//     voxel of each column (pass 1 along z from the column lists), then
//     the separable box-gap transform along x and y (pass 2, 3): the
//     exact squared distance between the voxel's box and the nearest
//     surface voxel's box, O(n) time and O(nx ny) memory per slice;
//  3. a voxel is solid when that gap is below the clearance: every point
//     closer than the clearance to the surface lies in a solid voxel (the
//     surface is inside its voxels, the point inside its own), and a solid
//     voxel is at most clearance + 2 cell diagonals from the surface;
//  4. the faces between solid and empty voxels, merged greedily into
//     rectangles per plane and orientation, two triangles each.
absl::StatusOr<std::unique_ptr<InflatedModel>> InflatedModel::Build(
    const geometry::TriangleMesh& model, const InflatedModelParams& params,
    const CancelToken& cancel) {
  if (model.triangles.empty() || model.vertices.empty())
    return absl::InvalidArgumentError("the model to inflate has no triangles");
  if (!(params.cell_m > 0) || !std::isfinite(params.cell_m) ||
      !(params.clearance_m >= 0) || !std::isfinite(params.clearance_m) ||
      params.max_voxels <= 0) {
    return absl::InvalidArgumentError(
        "inflated model: cell_m must be > 0, clearance_m >= 0 and max_voxels "
        "> 0");
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = -lo;
  for (const auto& t : model.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || static_cast<size_t>(t[k]) >= model.vertices.size())
        return absl::InvalidArgumentError(
            "inflated model: a triangle indexes past the vertices");
      const Eigen::Vector3d& v = model.vertices[static_cast<size_t>(t[k])];
      if (!v.allFinite())
        return absl::InvalidArgumentError("inflated model: non-finite vertex");
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
  const Eigen::Vector3d ext = hi - lo;
  // Room for the dilation plus an empty layer on every side, so every
  // solid voxel has an empty neighbour inside the grid.
  const auto pad = [&](double cell) { return params.clearance_m + 2 * cell; };
  const auto count = [&](double cell) {
    return static_cast<double>(Cells(ext.x(), pad(cell), cell)) *
           static_cast<double>(Cells(ext.y(), pad(cell), cell)) *
           static_cast<double>(Cells(ext.z(), pad(cell), cell));
  };
  const double cell = params.cell_m;
  if (count(cell) > static_cast<double>(params.max_voxels)) {
    double fit =
        cell * std::cbrt(count(cell) / static_cast<double>(params.max_voxels));
    while (count(fit) > static_cast<double>(params.max_voxels)) fit *= 1.01;
    return absl::ResourceExhaustedError(
        StrCat("the inflated model at cell ", cell, " m needs ", count(cell),
               " voxels, more than max_voxels ", params.max_voxels,
               "; a cell of ", std::ceil(fit * 100) / 100, " m would fit"));
  }
  auto impl = std::make_unique<Impl>();
  Grid& g = impl->grid;
  g.cell = cell;
  g.origin = lo - Eigen::Vector3d::Constant(pad(cell));
  g.nx = Cells(ext.x(), pad(cell), cell);
  g.ny = Cells(ext.y(), pad(cell), cell);
  g.nz = Cells(ext.z(), pad(cell), cell);
  g.row = (g.nx + 63) / 64 * 64;

  // 1. Surface voxels as keys column * nz + z, sorted: the column lists.
  constexpr double kHalf = 0.5 - 0.5e-6;
  std::vector<int64_t> keys;
  for (size_t t = 0; t < model.triangles.size(); ++t) {
    if ((t & 4095) == 0 && cancel.IsCancelled())
      return absl::CancelledError("cancelled");
    Eigen::Vector3d v[3];
    for (int k = 0; k < 3; ++k)
      v[k] = (model.vertices[static_cast<size_t>(model.triangles[t][k])] -
              g.origin) /
             cell;
    const Eigen::Vector3d a = v[0].cwiseMin(v[1]).cwiseMin(v[2]);
    const Eigen::Vector3d b = v[0].cwiseMax(v[1]).cwiseMax(v[2]);
    // A vertex on a voxel face touches both voxels: floor(a - eps).
    const int64_t x0 = std::max<int64_t>(0, std::floor(a.x() - 1e-9));
    const int64_t y0 = std::max<int64_t>(0, std::floor(a.y() - 1e-9));
    const int64_t z0 = std::max<int64_t>(0, std::floor(a.z() - 1e-9));
    const int64_t x1 = std::min<int64_t>(g.nx - 1, std::floor(b.x() + 1e-9));
    const int64_t y1 = std::min<int64_t>(g.ny - 1, std::floor(b.y() + 1e-9));
    const int64_t z1 = std::min<int64_t>(g.nz - 1, std::floor(b.z() + 1e-9));
    const bool one = x0 == x1 && y0 == y1 && z0 == z1;
    // The plane test first: it alone rejects most of the box of a large
    // slanted triangle, at a dot product per voxel.
    const Eigen::Vector3d pn = (v[1] - v[0]).cross(v[2] - v[1]);
    const double pd = pn.dot(v[0]);
    const double pr = (kHalf + 1e-9) * pn.cwiseAbs().sum() * (1 + 1e-9);
    for (int64_t z = z0; z <= z1; ++z) {
      for (int64_t y = y0; y <= y1; ++y) {
        for (int64_t x = x0; x <= x1; ++x) {
          // The box [i, i + 1 - 1e-6] per axis: the half-open voxel of
          // Inside()'s floor, so a face on a voxel boundary belongs to
          // the voxel above it only (not both, which would inflate one
          // side by a cell), up to 10^-6 cells.
          const Eigen::Vector3d c =
              Eigen::Vector3d(x, y, z) + Eigen::Vector3d::Constant(kHalf);
          // (+1e-9 for rounding: a face on the lower boundary touches.)
          if (!one && std::abs(pn.dot(c) - pd) > pr) continue;
          if (one ||
              TriangleBoxOverlap(v[0] - c, v[1] - c, v[2] - c, kHalf + 1e-9))
            keys.push_back((y * g.nx + x) * g.nz + z);
        }
      }
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const int64_t columns = g.nx * g.ny;
  std::vector<int64_t> col_start(static_cast<size_t>(columns) + 1, 0);
  for (const int64_t k : keys) ++col_start[static_cast<size_t>(k / g.nz) + 1];
  for (int64_t c = 0; c < columns; ++c)
    col_start[static_cast<size_t>(c) + 1] += col_start[static_cast<size_t>(c)];
  // keys are sorted by column, then z: key % nz is each list's z, in order.

  // 2, 3. Slice by slice.
  const double r = params.clearance_m / cell;  // in cells
  // Squared gaps are whole numbers of cells^2: below 0.5 means 0, so a
  // clearance of 0 still keeps the surface voxels (and their touching
  // neighbours, at gap 0) solid.
  const double r2 = std::max(r * r, 0.5);
  impl->solid = BitGrid(g.size());
  std::vector<int64_t> ptr(col_start.begin(), col_start.end() - 1);
  std::vector<double> slice(static_cast<size_t>(columns));
  std::vector<double> tmp(static_cast<size_t>(std::max(g.nx, g.ny)));
  std::vector<int64_t> v(tmp.size());
  std::vector<double> zs(tmp.size() + 1);
  int64_t lo_i[3] = {g.nx, g.ny, g.nz}, hi_i[3] = {-1, -1, -1};
  // Only columns with surface voxels seed pass 1; the rest start empty.
  std::vector<int64_t> seeded;
  for (int64_t c = 0; c < columns; ++c) {
    if (col_start[static_cast<size_t>(c) + 1] >
        col_start[static_cast<size_t>(c)])
      seeded.push_back(c);
  }
  std::vector<uint8_t> row_any(static_cast<size_t>(g.ny));
  // Values at or past the clearance are dropped after every pass: the
  // later passes only add, so they can never come back under it.
  const auto cap = [&](double d) { return d < r2 ? d : kInf; };
  std::fill(slice.begin(), slice.end(), kInf);
  for (int64_t z = 0; z < g.nz; ++z) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    std::fill(row_any.begin(), row_any.end(), 0);
    bool any = false;
    for (const int64_t c : seeded) {
      const int64_t begin = col_start[static_cast<size_t>(c)];
      const int64_t end = col_start[static_cast<size_t>(c) + 1];
      int64_t& p = ptr[static_cast<size_t>(c)];
      while (p < end && keys[static_cast<size_t>(p)] % g.nz < z) ++p;
      double best = kInf;
      // The nearest surface voxel at or above z, and the one below.
      for (const int64_t q : {p, p - 1}) {
        if (q < begin || q >= end) continue;
        const double dz =
            std::max<double>(0, std::abs(static_cast<double>(
                                    keys[static_cast<size_t>(q)] % g.nz - z)) -
                                    1);
        best = std::min(best, dz * dz);
      }
      slice[static_cast<size_t>(c)] = cap(best);
      if (best < r2) {
        any = true;
        row_any[static_cast<size_t>(c / g.nx)] = 1;
      }
    }
    if (!any) continue;
    // The list index c = y * nx + x: rows along x are contiguous. Rows
    // without a seed stay empty; after the x pass the finite values lie
    // within r of a seed, in x0 .. x1.
    int64_t x0 = g.nx, x1 = -1, y0 = g.ny, y1 = -1;
    for (int64_t y = 0; y < g.ny; ++y) {
      if (!row_any[static_cast<size_t>(y)]) continue;
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
      double* row = slice.data() + y * g.nx;
      BoxGap1d(row, g.nx, 1, tmp, v, zs);
      for (int64_t x = 0; x < g.nx; ++x) {
        row[x] = cap(row[x]);
        if (row[x] < kInf) {
          x0 = std::min(x0, x);
          x1 = std::max(x1, x);
        }
      }
    }
    for (int64_t x = x0; x <= x1; ++x)
      BoxGap1d(slice.data() + x, g.ny, g.nx, tmp, v, zs);
    // Every finite value now lies in columns x0 .. x1; reading them also
    // resets the slice to empty for the next z.
    for (int64_t y = 0; y < g.ny; ++y) {
      for (int64_t x = x0; x <= x1; ++x) {
        double& d = slice[static_cast<size_t>(y * g.nx + x)];
        const bool in = d < r2;
        d = kInf;
        if (!in) continue;
        impl->solid.Set(g.Index(x, y, z));
        const int64_t at[3] = {x, y, z};
        for (int k = 0; k < 3; ++k) {
          lo_i[k] = std::min(lo_i[k], at[k]);
          hi_i[k] = std::max(hi_i[k], at[k]);
        }
      }
    }
    // (Every seed's row went through the x pass, so no seed lies outside
    // x0 .. x1: the slice is all empty again.)
  }
  RETURN_IF_ERROR(FillEnclosed(g, impl->solid, cancel));
  impl->voxels = impl->solid.Count();
  // (Enclosed voxels lie within the shell's bounds lo_i .. hi_i.)
  if (impl->voxels == 0) {
    return absl::InvalidArgumentError("the inflated model has no voxel");
  }

  // 4. Boundary faces. For axis a, u = (a+1) % 3 and v = (a+2) % 3, so
  // u x v = +a; plane k of axis a lies between voxel layers k-1 and k.
  geometry::TriangleMesh mesh;
  const auto solid = [&](int64_t x, int64_t y, int64_t zz) {
    return x >= 0 && y >= 0 && zz >= 0 && x < g.nx && y < g.ny && zz < g.nz &&
           impl->solid.Get(g.Index(x, y, zz));
  };
  // Rows (y, z) holding a solid voxel: a face needs one on either side,
  // so most of a sparse city's planes are skipped row by row.
  std::vector<uint8_t> row_used(static_cast<size_t>(g.ny * g.nz), 0);
  for (int64_t zz = 0; zz < g.nz; ++zz) {
    for (int64_t y = 0; y < g.ny; ++y) {
      const int64_t base = g.Index(0, y, zz) / 64;
      for (int64_t k = 0; k < g.row / 64; ++k) {
        if (impl->solid.Word(base + k) != 0) {
          row_used[static_cast<size_t>(zz * g.ny + y)] = 1;
          break;
        }
      }
    }
  }
  const auto used = [&](int64_t y, int64_t zz) {
    return y >= 0 && zz >= 0 && y < g.ny && zz < g.nz &&
           row_used[static_cast<size_t>(zz * g.ny + y)];
  };
  std::vector<int8_t> mask;
  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    const int64_t u0 = lo_i[u], nu = hi_i[u] - lo_i[u] + 1;
    const int64_t w0 = lo_i[w], nw = hi_i[w] - lo_i[w] + 1;
    mask.assign(static_cast<size_t>(nu * nw), 0);
    for (int64_t k = lo_i[a]; k <= hi_i[a] + 1; ++k) {
      if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
      // Only the used rows (y, z) on either side of the plane can hold a
      // face; the mask is all zero between planes (the greedy pass
      // consumes every entry), so only faces are written.
      bool any = false;
      const auto put = [&](int64_t x, int64_t y, int64_t zz, int8_t m) {
        const int64_t at[3] = {x, y, zz};
        mask[static_cast<size_t>((at[w] - w0) * nu + (at[u] - u0))] = m;
        any = true;
      };
      // Compares voxel layer k-1 with k along axis a for every x of the
      // row (y, z) of the layer-k voxel (a = x: the same row).
      const auto scan_row = [&](int64_t y, int64_t zz) {
        for (int64_t x = lo_i[0]; x <= hi_i[0]; ++x) {
          int64_t p[3] = {x, y, zz};
          const int64_t q[3] = {x, y, zz};
          p[a] -= 1;
          const bool s0 = solid(p[0], p[1], p[2]);
          const bool s1 = solid(q[0], q[1], q[2]);
          // +1: the face looks along +a (solid below), -1 along -a.
          if (s0 != s1) put(x, y, zz, s0 ? 1 : -1);
        }
      };
      if (a == 0) {
        if (k > hi_i[0] + 1 || k < lo_i[0]) continue;
        for (int64_t zz = lo_i[2]; zz <= hi_i[2]; ++zz) {
          for (int64_t y = lo_i[1]; y <= hi_i[1]; ++y) {
            if (!used(y, zz)) continue;
            const bool s0 = solid(k - 1, y, zz), s1 = solid(k, y, zz);
            if (s0 != s1) put(k, y, zz, s0 ? 1 : -1);
          }
        }
      } else if (a == 1) {
        for (int64_t zz = lo_i[2]; zz <= hi_i[2]; ++zz)
          if (used(k - 1, zz) || used(k, zz)) scan_row(k, zz);
      } else {
        for (int64_t y = lo_i[1]; y <= hi_i[1]; ++y)
          if (used(y, k - 1) || used(y, k)) scan_row(y, k);
      }
      if (!any) continue;
      // Greedy: the widest run along u, then as many rows along v as
      // match it, each rectangle two triangles.
      for (int64_t j = 0; j < nw; ++j) {
        for (int64_t i = 0; i < nu;) {
          const int8_t m = mask[static_cast<size_t>(j * nu + i)];
          if (m == 0) {
            // Skip empty stretches 8 bytes at a time.
            ++i;
            while (i + 8 <= nu) {
              uint64_t eight;
              std::memcpy(&eight, &mask[static_cast<size_t>(j * nu + i)], 8);
              if (eight != 0) break;
              i += 8;
            }
            continue;
          }
          int64_t wu = 1;
          while (i + wu < nu && mask[static_cast<size_t>(j * nu + i + wu)] == m)
            ++wu;
          int64_t hv = 1;
          while (j + hv < nw) {
            bool row = true;
            for (int64_t t = 0; t < wu && row; ++t)
              row = mask[static_cast<size_t>((j + hv) * nu + i + t)] == m;
            if (!row) break;
            ++hv;
          }
          for (int64_t jj = 0; jj < hv; ++jj)
            for (int64_t t = 0; t < wu; ++t)
              mask[static_cast<size_t>((j + jj) * nu + i + t)] = 0;
          const auto corner = [&](int64_t du, int64_t dv) {
            Eigen::Vector3d c;
            c[a] = static_cast<double>(k);
            c[u] = static_cast<double>(u0 + i + du);
            c[w] = static_cast<double>(w0 + j + dv);
            return Eigen::Vector3d(g.origin + c * cell);
          };
          const int base = static_cast<int>(mesh.vertices.size());
          mesh.vertices.push_back(corner(0, 0));
          mesh.vertices.push_back(corner(wu, 0));
          mesh.vertices.push_back(corner(wu, hv));
          mesh.vertices.push_back(corner(0, hv));
          if (m > 0) {
            mesh.triangles.emplace_back(base, base + 1, base + 2);
            mesh.triangles.emplace_back(base, base + 2, base + 3);
          } else {
            mesh.triangles.emplace_back(base, base + 2, base + 1);
            mesh.triangles.emplace_back(base, base + 3, base + 2);
          }
          i += wu;
        }
      }
    }
  }
  impl->triangles = static_cast<int64_t>(mesh.triangles.size());
  ASSIGN_OR_RETURN(impl->caster, visibility::RayCaster::Create(mesh));
  return std::unique_ptr<InflatedModel>(new InflatedModel(std::move(impl)));
}

}  // namespace vantage::reconstruct
