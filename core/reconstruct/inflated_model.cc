#include "core/reconstruct/inflated_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <tuple>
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

// Union-find with path halving and union by size: near-constant amortised
// time per operation.
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n), size_(n, 1) {
    for (size_t i = 0; i < n; ++i) parent_[i] = static_cast<uint32_t>(i);
  }
  uint32_t Find(uint32_t a) {
    while (parent_[a] != a) {
      parent_[a] = parent_[parent_[a]];
      a = parent_[a];
    }
    return a;
  }
  void Union(uint32_t a, uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }

 private:
  std::vector<uint32_t> parent_;
  std::vector<uint32_t> size_;
};

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf);
  Eigen::Vector3d hi = -Eigen::Vector3d::Constant(kInf);
  void Add(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void Add(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
};

// The connected pieces of the model (triangles sharing a vertex index; in
// a triangle soup also a vertex position): the unit of clustering, so that
// a building's many triangles, whose boxes all overlap, become one box
// before the sweep. O(V + T) (union-find, radix sort).
struct Pieces {
  std::vector<uint32_t> of_triangle;
  std::vector<Box> boxes;
};

// Joins the vertices of equal position: (32-bit hash of the position,
// index) keys radix-sorted by the hash, then the positions compared within
// each run of equal hashes. O(V).
void WeldEqualPositions(const geometry::TriangleMesh& model,
                        DisjointSets& sets) {
  const size_t nv = model.vertices.size();
  std::vector<uint64_t> keys(nv), other(nv);
  for (size_t i = 0; i < nv; ++i) {
    uint64_t h = 0x9e3779b97f4a7c15u;
    for (int k = 0; k < 3; ++k) {
      const double c = model.vertices[i][k] + 0.0;  // -0 as +0
      uint64_t bits;
      std::memcpy(&bits, &c, sizeof bits);
      h = (h ^ bits) * 0xff51afd7ed558ccdu;
      h ^= h >> 32;
    }
    keys[i] = (h << 32) | static_cast<uint64_t>(i);
  }
  // LSD radix sort on the hash's 4 bytes, stable.
  for (int shift = 32; shift < 64; shift += 8) {
    size_t count[257] = {};
    for (const uint64_t k : keys) ++count[((k >> shift) & 255) + 1];
    for (int d = 0; d < 256; ++d) count[d + 1] += count[d];
    for (const uint64_t k : keys) other[count[(k >> shift) & 255]++] = k;
    keys.swap(other);
  }
  std::vector<uint32_t> run;
  for (size_t i = 0; i < nv;) {
    size_t j = i + 1;
    while (j < nv && (keys[j] >> 32) == (keys[i] >> 32)) ++j;
    if (j - i == 1) {
      i = j;
      continue;
    }
    run.clear();
    for (size_t k = i; k < j; ++k)
      run.push_back(static_cast<uint32_t>(keys[k] & 0xffffffffu));
    // Join each with the run's first equal position; a hash collision
    // (rare) leaves a remainder for another round.
    while (run.size() > 1) {
      const Eigen::Vector3d& p = model.vertices[run[0]];
      size_t keep = 0;
      for (size_t k = 1; k < run.size(); ++k) {
        if (model.vertices[run[k]] == p) {
          sets.Union(run[0], run[k]);
        } else {
          run[keep++] = run[k];
        }
      }
      run.resize(keep);
    }
    i = j;
  }
}

Pieces ConnectedPieces(const geometry::TriangleMesh& model) {
  const size_t nv = model.vertices.size();
  DisjointSets sets(nv);
  for (const auto& t : model.triangles) {
    sets.Union(static_cast<uint32_t>(t[0]), static_cast<uint32_t>(t[1]));
    sets.Union(static_cast<uint32_t>(t[0]), static_cast<uint32_t>(t[2]));
  }
  // An indexed mesh (CityJSON, OBJ, PLY) is joined by its indices; a
  // triangle soup (fewer than 8 triangles per piece) by positions too, so
  // that the sweep sees buildings, not triangles.
  {
    std::vector<uint8_t> root(nv, 0);
    size_t n = 0;
    for (const auto& t : model.triangles) {
      uint8_t& r = root[sets.Find(static_cast<uint32_t>(t[0]))];
      n += r == 0;
      r = 1;
    }
    if (n * 8 > model.triangles.size()) WeldEqualPositions(model, sets);
  }
  Pieces pieces;
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> id(nv, kNone);
  pieces.of_triangle.resize(model.triangles.size());
  for (size_t t = 0; t < model.triangles.size(); ++t) {
    const auto& tri = model.triangles[t];
    uint32_t& piece = id[sets.Find(static_cast<uint32_t>(tri[0]))];
    if (piece == kNone) {
      piece = static_cast<uint32_t>(pieces.boxes.size());
      pieces.boxes.emplace_back();
    }
    pieces.of_triangle[t] = piece;
    for (int k = 0; k < 3; ++k)
      pieces.boxes[piece].Add(model.vertices[static_cast<size_t>(tri[k])]);
  }
  return pieces;
}

// Groups the pieces whose boxes, grown by `pad` on every side, overlap or
// touch (a gap of at most 2 pad), transitively: the connected components
// of the overlap graph, found by a sweep over the boxes sorted by their
// lower x with the boxes still open in x kept active. O(P log P + the
// pairs of pieces overlapping in x), about O(P log P) for buildings
// spread over a plane. Cluster ids in order of their first piece.
struct Clusters {
  std::vector<uint32_t> of_piece;
  std::vector<Box> boxes;  // the union of their pieces' boxes
};

absl::StatusOr<Clusters> ClusterPieces(const std::vector<Box>& boxes,
                                       double pad, const CancelToken& cancel) {
  const size_t n = boxes.size();
  const double reach = 2 * pad;
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = static_cast<uint32_t>(i);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return boxes[a].lo.x() < boxes[b].lo.x() ||
           (boxes[a].lo.x() == boxes[b].lo.x() && a < b);
  });
  DisjointSets sets(n);
  std::vector<uint32_t> active;
  for (size_t k = 0; k < n; ++k) {
    if ((k & 1023) == 0 && cancel.IsCancelled())
      return absl::CancelledError("cancelled");
    const Box& b = boxes[order[k]];
    size_t keep = 0;
    for (const uint32_t j : active) {
      const Box& a = boxes[j];
      // Sorted by lower x: a box that ends before this one's reach ends
      // before every later one's too.
      if (a.hi.x() + reach < b.lo.x()) continue;
      active[keep++] = j;
      if (a.lo.y() <= b.hi.y() + reach && b.lo.y() <= a.hi.y() + reach &&
          a.lo.z() <= b.hi.z() + reach && b.lo.z() <= a.hi.z() + reach)
        sets.Union(j, order[k]);
    }
    active.resize(keep);
    active.push_back(order[k]);
  }
  Clusters c;
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> id(n, kNone);
  c.of_piece.resize(n);
  for (size_t i = 0; i < n; ++i) {
    uint32_t& cluster = id[sets.Find(static_cast<uint32_t>(i))];
    if (cluster == kNone) {
      cluster = static_cast<uint32_t>(c.boxes.size());
      c.boxes.emplace_back();
    }
    c.of_piece[i] = cluster;
    c.boxes[cluster].Add(boxes[i]);
  }
  return c;
}

// Room for the dilation plus an empty layer on every side, so every
// solid voxel has an empty neighbour inside its grid: the dilation's reach.
double Pad(const InflatedModelParams& params, double cell) {
  return params.clearance_m + 2 * cell;
}

// The voxels of one cluster's grid (box padded by Pad()), unpadded rows.
double GridVoxels(const Box& box, double pad, double cell) {
  const Eigen::Vector3d ext = box.hi - box.lo;
  return static_cast<double>(Cells(ext.x(), pad, cell)) *
         static_cast<double>(Cells(ext.y(), pad, cell)) *
         static_cast<double>(Cells(ext.z(), pad, cell));
}

double TotalVoxels(const Clusters& c, double pad, double cell) {
  double n = 0;
  for (const Box& b : c.boxes) n += GridVoxels(b, pad, cell);
  return n;
}

struct ClusterGrid {
  Grid grid;
  BitGrid solid{0};
  int64_t voxels = 0;
};

// Steps 1-4 of Build (see there) for the triangles `tris` of `model`, whose
// vertices span `box`: one grid, its boundary faces appended to `mesh`.
absl::Status BuildClusterGrid(const geometry::TriangleMesh& model,
                              std::span<const uint32_t> tris, const Box& box,
                              const InflatedModelParams& params,
                              const CancelToken& cancel, ClusterGrid& out,
                              geometry::TriangleMesh& mesh) {
  const double cell = params.cell_m;
  const double pad = Pad(params, cell);
  const Eigen::Vector3d ext = box.hi - box.lo;
  Grid& g = out.grid;
  g.cell = cell;
  g.origin = box.lo - Eigen::Vector3d::Constant(pad);
  g.nx = Cells(ext.x(), pad, cell);
  g.ny = Cells(ext.y(), pad, cell);
  g.nz = Cells(ext.z(), pad, cell);
  g.row = (g.nx + 63) / 64 * 64;

  // 1. Surface voxels as keys column * nz + z, sorted: the column lists.
  constexpr double kHalf = 0.5 - 0.5e-6;
  std::vector<int64_t> keys;
  for (size_t i = 0; i < tris.size(); ++i) {
    if ((i & 4095) == 0 && cancel.IsCancelled())
      return absl::CancelledError("cancelled");
    const size_t t = static_cast<size_t>(tris[i]);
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
  out.solid = BitGrid(g.size());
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
        out.solid.Set(g.Index(x, y, z));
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
  RETURN_IF_ERROR(FillEnclosed(g, out.solid, cancel));
  out.voxels = out.solid.Count();
  // (Enclosed voxels lie within the shell's bounds lo_i .. hi_i.)
  if (out.voxels == 0) return absl::OkStatus();

  // 4. Boundary faces. For axis a, u = (a+1) % 3 and v = (a+2) % 3, so
  // u x v = +a; plane k of axis a lies between voxel layers k-1 and k.
  const auto solid = [&](int64_t x, int64_t y, int64_t zz) {
    return x >= 0 && y >= 0 && zz >= 0 && x < g.nx && y < g.ny && zz < g.nz &&
           out.solid.Get(g.Index(x, y, zz));
  };
  // Rows (y, z) holding a solid voxel: a face needs one on either side,
  // so most of a sparse city's planes are skipped row by row.
  std::vector<uint8_t> row_used(static_cast<size_t>(g.ny * g.nz), 0);
  for (int64_t zz = 0; zz < g.nz; ++zz) {
    for (int64_t y = 0; y < g.ny; ++y) {
      const int64_t base = g.Index(0, y, zz) / 64;
      for (int64_t k = 0; k < g.row / 64; ++k) {
        if (out.solid.Word(base + k) != 0) {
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
  return absl::OkStatus();
}

}  // namespace

struct InflatedModel::Impl {
  std::vector<ClusterGrid> clusters;
  // Inside()'s index: a uniform grid of bins over the clusters' grids in
  // plan, each bin listing the clusters whose grid overlaps it (CSR).
  Eigen::Vector2d bin_origin = Eigen::Vector2d::Zero();
  Eigen::Vector2d bin_size = Eigen::Vector2d::Ones();
  int64_t bins_x = 1, bins_y = 1;
  std::vector<uint32_t> bin_start, bin_clusters;
  int64_t voxels = 0;
  int64_t triangles = 0;
  std::unique_ptr<visibility::RayCaster> caster;

  // The bin holding (x, y), clamped to the index.
  int64_t BinX(double x) const {
    return std::clamp<int64_t>(
        static_cast<int64_t>(std::floor((x - bin_origin.x()) / bin_size.x())),
        0, bins_x - 1);
  }
  int64_t BinY(double y) const {
    return std::clamp<int64_t>(
        static_cast<int64_t>(std::floor((y - bin_origin.y()) / bin_size.y())),
        0, bins_y - 1);
  }
  void BuildIndex();
};

// About four bins per cluster, square in plan: a lookup tests the few
// clusters near p, not all of them. O(clusters + bins they cover).
void InflatedModel::Impl::BuildIndex() {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(kInf), hi = -lo;
  for (const ClusterGrid& c : clusters) {
    const Grid& g = c.grid;
    lo = lo.cwiseMin(g.origin.head<2>());
    hi = hi.cwiseMax(
        (g.origin.head<2>() + Eigen::Vector2d(g.nx, g.ny) * g.cell).eval());
  }
  const Eigen::Vector2d ext = hi - lo;
  const double side = std::sqrt(ext.x() * ext.y() /
                                (4.0 * static_cast<double>(clusters.size())));
  constexpr int64_t kMaxBins = 4096;  // per axis
  const auto bins = [&](double e) {
    if (!(side > 0)) return int64_t{1};
    return std::clamp<int64_t>(static_cast<int64_t>(std::ceil(e / side)), 1,
                               kMaxBins);
  };
  bins_x = bins(ext.x());
  bins_y = bins(ext.y());
  bin_origin = lo;
  bin_size = Eigen::Vector2d(ext.x() / static_cast<double>(bins_x),
                             ext.y() / static_cast<double>(bins_y));
  for (int k = 0; k < 2; ++k)
    if (!(bin_size[k] > 0)) bin_size[k] = 1;
  // Two passes over the clusters' bin ranges: count, then fill.
  bin_start.assign(static_cast<size_t>(bins_x * bins_y) + 1, 0);
  const auto each = [&](const auto& f) {
    for (size_t c = 0; c < clusters.size(); ++c) {
      const Grid& g = clusters[c].grid;
      const int64_t x0 = BinX(g.origin.x());
      const int64_t x1 =
          BinX(g.origin.x() + static_cast<double>(g.nx) * g.cell);
      const int64_t y0 = BinY(g.origin.y());
      const int64_t y1 =
          BinY(g.origin.y() + static_cast<double>(g.ny) * g.cell);
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t x = x0; x <= x1; ++x)
          f(static_cast<size_t>(y * bins_x + x), static_cast<uint32_t>(c));
    }
  };
  each([&](size_t bin, uint32_t) { ++bin_start[bin + 1]; });
  for (size_t b = 1; b < bin_start.size(); ++b)
    bin_start[b] += bin_start[b - 1];
  bin_clusters.resize(bin_start.back());
  std::vector<uint32_t> fill(bin_start.begin(), bin_start.end() - 1);
  each([&](size_t bin, uint32_t c) { bin_clusters[fill[bin]++] = c; });
}

InflatedModel::InflatedModel(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
InflatedModel::~InflatedModel() = default;

const visibility::RayCaster& InflatedModel::caster() const {
  return *impl_->caster;
}
int64_t InflatedModel::voxel_count() const { return impl_->voxels; }
int64_t InflatedModel::triangle_count() const { return impl_->triangles; }
int InflatedModel::cluster_count() const {
  return static_cast<int>(impl_->clusters.size());
}

bool InflatedModel::Inside(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) return false;
  const Impl& m = *impl_;
  const size_t bin =
      static_cast<size_t>(m.BinY(p.y()) * m.bins_x + m.BinX(p.x()));
  for (uint32_t k = m.bin_start[bin]; k < m.bin_start[bin + 1]; ++k) {
    const ClusterGrid& c = m.clusters[m.bin_clusters[k]];
    const Grid& g = c.grid;
    const Eigen::Vector3d u = (p - g.origin) / g.cell;
    if (!u.allFinite()) continue;
    const int64_t x = static_cast<int64_t>(std::floor(u.x()));
    const int64_t y = static_cast<int64_t>(std::floor(u.y()));
    const int64_t z = static_cast<int64_t>(std::floor(u.z()));
    if (x < 0 || y < 0 || z < 0 || x >= g.nx || y >= g.ny || z >= g.nz)
      continue;
    if (c.solid.Get(g.Index(x, y, z))) return true;
  }
  return false;
}

// Clusters: the model's connected pieces are grouped where their boxes
// grown by the dilation's reach (clearance + 2 cells, the grid padding)
// overlap or touch, and each group gets a grid of its own: a city's
// buildings far apart cost the voxels around them, not the volume
// between them. A piece's solid voxels lie inside its grown box (a solid
// voxel's box is within the clearance of a surface voxel's, which touches
// the piece's box), so clusters never share a solid voxel or a boundary
// face, and every point closer than the clearance to a piece lies in its
// cluster's grid: the guarantees below hold per cluster and so for the
// union. (Only a cavity walled in jointly by two clusters that never
// touch stays free; it is farther than the clearance from both.) A model
// of one cluster gets exactly the single grid over its bounding box.
//
// The steps per cluster, with n voxels, S surface voxels and T triangles:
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
// The clusters' faces go into one mesh and one Embree scene.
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
  if (model.vertices.size() >= std::numeric_limits<uint32_t>::max() ||
      model.triangles.size() >= std::numeric_limits<uint32_t>::max())
    return absl::InvalidArgumentError("inflated model: too many vertices");
  for (const auto& t : model.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || static_cast<size_t>(t[k]) >= model.vertices.size())
        return absl::InvalidArgumentError(
            "inflated model: a triangle indexes past the vertices");
      if (!model.vertices[static_cast<size_t>(t[k])].allFinite())
        return absl::InvalidArgumentError("inflated model: non-finite vertex");
    }
  }
  const Pieces pieces = ConnectedPieces(model);
  const double cell = params.cell_m;
  ASSIGN_OR_RETURN(const Clusters clusters,
                   ClusterPieces(pieces.boxes, Pad(params, cell), cancel));
  const double max = static_cast<double>(params.max_voxels);
  const double total = TotalVoxels(clusters, Pad(params, cell), cell);
  if (total > max) {
    // A coarser cell also grows the pad, which may merge clusters: each
    // candidate is clustered anew, and the named value (3 significant
    // digits, rounded up) is the one checked.
    std::string fits;
    double fit = cell * std::cbrt(total / max);
    for (int i = 0; i < 3000 && fits.empty(); ++i, fit *= 1.01) {
      const double unit = std::pow(10.0, std::floor(std::log10(fit)) - 2);
      const std::string s = fmt::format("{:.3g}", std::ceil(fit / unit) * unit);
      const std::optional<double> named = ParseFiniteDouble(s);
      if (!named || !(*named > 0)) continue;
      ASSIGN_OR_RETURN(
          const Clusters coarse,
          ClusterPieces(pieces.boxes, Pad(params, *named), cancel));
      if (TotalVoxels(coarse, Pad(params, *named), *named) <= max) fits = s;
    }
    return absl::ResourceExhaustedError(
        StrCat("the inflated model at cell ", cell, " m needs ", total,
               " voxels in ", clusters.boxes.size(),
               " cluster(s), more than max_voxels ", params.max_voxels,
               fits.empty() ? std::string("; no cell size fits")
                            : StrCat("; a cell of ", fits, " m would fit")));
  }

  // The triangles of each cluster, in model order (counting sort).
  const size_t nc = clusters.boxes.size();
  std::vector<uint32_t> start(nc + 1, 0), tris(model.triangles.size());
  const auto cluster_of = [&](size_t t) {
    return clusters.of_piece[pieces.of_triangle[t]];
  };
  for (size_t t = 0; t < model.triangles.size(); ++t)
    ++start[cluster_of(t) + 1];
  for (size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t t = 0; t < model.triangles.size(); ++t)
      tris[fill[cluster_of(t)]++] = static_cast<uint32_t>(t);
  }

  auto impl = std::make_unique<Impl>();
  impl->clusters.resize(nc);
  geometry::TriangleMesh mesh;
  for (size_t c = 0; c < nc; ++c) {
    RETURN_IF_ERROR(BuildClusterGrid(
        model,
        std::span<const uint32_t>(tris.data() + start[c],
                                  start[c + 1] - start[c]),
        clusters.boxes[c], params, cancel, impl->clusters[c], mesh));
    impl->voxels += impl->clusters[c].voxels;
  }
  if (impl->voxels == 0) {
    return absl::InvalidArgumentError("the inflated model has no voxel");
  }
  impl->BuildIndex();
  impl->triangles = static_cast<int64_t>(mesh.triangles.size());
  ASSIGN_OR_RETURN(impl->caster, visibility::RayCaster::Create(mesh));
  return std::unique_ptr<InflatedModel>(new InflatedModel(std::move(impl)));
}

}  // namespace vantage::reconstruct
