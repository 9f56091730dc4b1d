#include "core/visibility/poisson_disk.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/common/strings.h"

namespace vantage::visibility {

namespace {

// Dart throwing on a dense presample of the surface (Corsini, Cignoni &
// Scopigno 2012, "Efficient and flexible sampling with blue noise
// properties of triangular meshes", sec. 4; the scheme of MeshLab's
// Poisson-disk filter): candidates are drawn so that every point of the
// surface lies within kCandidateEdge * spacing of one, then each candidate
// is accepted iff no accepted sample is closer than the spacing (exact 3D
// distance through a hash grid). The result keeps the minimum distance
// exactly and is maximal on the presample, hence every surface point lies
// closer than (1 + kCandidateEdge) * spacing to a sample.
//
// Candidates: every triangle is split by longest-edge bisection until its
// longest edge is at most kCandidateEdge * spacing, one uniform point per
// leaf, so slivers get candidates along their whole length and the
// presample never leaves a gap wider than a leaf. Leaves are streamed in
// blocks of kBlock and each block is shuffled before the dart test: the
// random order that makes the result isotropic (an ordered sweep would
// pack rows), with O(kBlock) working memory instead of a whole presample.
constexpr double kCandidateEdge = 0.5;
constexpr size_t kBlock = 4096;
// Area per sample of random sequential packing at min distance s: the
// continuum jams at density 0.547 of disks of radius s/2 (~1.43 s^2 a
// sample); on a presample of kCandidateEdge = 0.5 it stops earlier,
// measured 1.53-1.59 s^2 on the test buildings (1.53 at 0.35 for twice the
// time). Only for the up-front estimate (a little low, so it never refuses
// a feasible spacing by much); the count is checked again while sampling.
constexpr double kAreaPerSample = 1.5;

uint64_t SplitMix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A small deterministic generator (same stream on every platform, unlike
// std::uniform_real_distribution / std::shuffle).
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(SplitMix(seed)) {}
  uint64_t Next() {
    s_ = SplitMix(s_);
    return s_;
  }
  double Uniform() {  // [0, 1)
    return static_cast<double>(Next() >> 11) * 0x1.0p-53;
  }
  size_t Below(size_t n) {  // [0, n), n > 0
    return static_cast<size_t>(Uniform() * static_cast<double>(n)) % n;
  }

 private:
  uint64_t s_;
};

// Open-addressing map from a packed cell key to the first sample in the
// cell (samples of one cell chained through `next`). Keys are three 21-bit
// cell coordinates taken modulo 2^21: distant cells may share a key, which
// only adds candidates to the exact distance test, never hides a
// neighbour (a neighbour's wrapped key is the key looked up).
class CellMap {
 public:
  static constexpr uint64_t kEmpty = ~uint64_t{0};

  explicit CellMap(size_t expected) {
    size_t cap = 1024;
    while (cap < 2 * expected) cap *= 2;
    keys_.assign(cap, kEmpty);
    heads_.assign(cap, -1);
  }

  int32_t Find(uint64_t key) const {
    const size_t mask = keys_.size() - 1;
    for (size_t i = Slot(key);; i = (i + 1) & mask) {
      if (keys_[i] == key) return heads_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }

  // The head slot of `key`, inserted (-1) when new.
  int32_t& Head(uint64_t key) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    const size_t mask = keys_.size() - 1;
    for (size_t i = Slot(key);; i = (i + 1) & mask) {
      if (keys_[i] == key) return heads_[i];
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        ++size_;
        return heads_[i];
      }
    }
  }

 private:
  size_t Slot(uint64_t key) const {
    return static_cast<size_t>(SplitMix(key)) & (keys_.size() - 1);
  }
  void Grow() {
    std::vector<uint64_t> keys(2 * keys_.size(), kEmpty);
    std::vector<int32_t> heads(keys.size(), -1);
    std::swap(keys, keys_);
    std::swap(heads, heads_);
    const size_t mask = keys_.size() - 1;
    for (size_t j = 0; j < keys.size(); ++j) {
      if (keys[j] == kEmpty) continue;
      size_t i = Slot(keys[j]);
      while (keys_[i] != kEmpty) i = (i + 1) & mask;
      keys_[i] = keys[j];
      heads_[i] = heads[j];
    }
  }

  std::vector<uint64_t> keys_;
  std::vector<int32_t> heads_;
  size_t size_ = 0;
};

constexpr int64_t kKeyMask = (int64_t{1} << 21) - 1;

uint64_t PackCell(int64_t x, int64_t y, int64_t z) {
  return (static_cast<uint64_t>(x & kKeyMask) << 42) |
         (static_cast<uint64_t>(y & kKeyMask) << 21) |
         static_cast<uint64_t>(z & kKeyMask);
}

struct Candidate {
  Eigen::Vector3d p;
  int32_t facet;
};

class Sampler {
 public:
  Sampler(const geometry::TriangleMesh& mesh, const PoissonDiskParams& params,
          const Eigen::Vector3d& lo, size_t expected, const CancelToken& cancel)
      : mesh_(mesh),
        params_(params),
        cancel_(cancel),
        lo_(lo),
        s2_(params.spacing_m * params.spacing_m),
        inv_cell_(1.0 / params.spacing_m),
        cos_down_(std::cos(params.downward_tolerance_rad)),
        cells_(expected),
        shuffle_(params.seed ^ 0x5bd1e995ull) {
    block_.reserve(kBlock);
    out_.reserve(expected);
  }

  // Adds triangle t's candidates; flushes full blocks. False (status() set)
  // when cancelled or more than max_samples were accepted.
  bool AddTriangle(size_t t) {
    const auto& f = mesh_.triangles[t];
    // Per-triangle streams: a triangle's candidates do not depend on how
    // many the triangles before it drew.
    Rng rng(params_.seed * 0x100000001B3ull + t);
    const double h2 = kCandidateEdge * kCandidateEdge * s2_;
    stack_.clear();
    stack_.push_back(
        {mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]});
    while (!stack_.empty()) {
      const auto [a, b, c] = stack_.back();
      stack_.pop_back();
      const double ab = (b - a).squaredNorm(), bc = (c - b).squaredNorm(),
                   ca = (a - c).squaredNorm();
      const double longest = std::max({ab, bc, ca});
      if (longest > h2) {
        // Longest-edge bisection; the two halves keep the orientation.
        if (ab >= bc && ab >= ca) {
          const Eigen::Vector3d m = 0.5 * (a + b);
          stack_.push_back({a, m, c});
          stack_.push_back({m, b, c});
        } else if (bc >= ca) {
          const Eigen::Vector3d m = 0.5 * (b + c);
          stack_.push_back({a, b, m});
          stack_.push_back({a, m, c});
        } else {
          const Eigen::Vector3d m = 0.5 * (c + a);
          stack_.push_back({a, b, m});
          stack_.push_back({m, b, c});
        }
        continue;
      }
      double r1 = rng.Uniform(), r2 = rng.Uniform();
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      block_.push_back(
          {a + r1 * (b - a) + r2 * (c - a), static_cast<int32_t>(t)});
      if (block_.size() == kBlock && !Flush()) return false;
    }
    return true;
  }

  // Dart-tests the buffered candidates in a shuffled order. Polls cancel:
  // a block is a few hundred microseconds of work.
  bool Flush() {
    if (cancel_.IsCancelled()) {
      status_ = absl::CancelledError("cancelled");
      return false;
    }
    for (size_t i = block_.size(); i > 1; --i)
      std::swap(block_[i - 1], block_[shuffle_.Below(i)]);
    for (const Candidate& c : block_) {
      const Eigen::Vector3d q = (c.p - lo_) * inv_cell_;
      const int64_t cx = static_cast<int64_t>(std::floor(q.x()));
      const int64_t cy = static_cast<int64_t>(std::floor(q.y()));
      const int64_t cz = static_cast<int64_t>(std::floor(q.z()));
      // Cells are `spacing` wide, so every sample closer than the spacing
      // is in the 27 cells around; the own cell first (most rejections).
      bool free = Free(PackCell(cx, cy, cz), c.p);
      for (int dz = -1; free && dz <= 1; ++dz) {
        for (int dy = -1; free && dy <= 1; ++dy) {
          for (int dx = -1; free && dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            free = Free(PackCell(cx + dx, cy + dy, cz + dz), c.p);
          }
        }
      }
      if (!free) continue;
      if (out_.size() >= params_.max_samples) {
        status_ = absl::InvalidArgumentError(
            StrCat("Poisson-disk spacing ", params_.spacing_m,
                   " m gives more than max_samples ", params_.max_samples,
                   " samples; use a coarser spacing"));
        return false;
      }
      int32_t& head = cells_.Head(PackCell(cx, cy, cz));
      next_.push_back(head);
      head = static_cast<int32_t>(out_.size());
      SurfaceSample s;
      s.position = c.p;
      s.normal = mesh_.Normal(static_cast<size_t>(c.facet));
      s.facet = c.facet;
      s.state = s.normal.z() < -cos_down_ ? SampleState::kDownward
                                          : SampleState::kTarget;
      out_.push_back(s);
    }
    block_.clear();
    ++flushes_;
    return true;
  }

  std::vector<SurfaceSample> Take() { return std::move(out_); }
  const absl::Status& status() const { return status_; }
  size_t flushes() const { return flushes_; }

 private:
  bool Free(uint64_t key, const Eigen::Vector3d& p) const {
    for (int32_t i = cells_.Find(key); i >= 0;
         i = next_[static_cast<size_t>(i)]) {
      if ((out_[static_cast<size_t>(i)].position - p).squaredNorm() < s2_)
        return false;
    }
    return true;
  }

  struct Tri {
    Eigen::Vector3d a, b, c;
  };

  const geometry::TriangleMesh& mesh_;
  const PoissonDiskParams& params_;
  const CancelToken& cancel_;
  Eigen::Vector3d lo_;
  double s2_;
  double inv_cell_;
  double cos_down_;
  CellMap cells_;
  Rng shuffle_;
  std::vector<Candidate> block_;
  std::vector<Tri> stack_;
  std::vector<int32_t> next_;
  std::vector<SurfaceSample> out_;
  absl::Status status_;
  size_t flushes_ = 0;
};

}  // namespace

absl::StatusOr<std::vector<SurfaceSample>> PoissonDiskSample(
    const geometry::TriangleMesh& mesh, const PoissonDiskParams& params,
    const CancelToken& cancel, ProgressSink& progress) {
  if (mesh.triangles.empty())
    return absl::InvalidArgumentError("Poisson-disk sampling of an empty mesh");
  if (!(params.spacing_m > 0) || !std::isfinite(params.spacing_m)) {
    return absl::InvalidArgumentError(
        StrCat("Poisson-disk spacing must be positive and finite, got ",
               params.spacing_m, " m"));
  }
  if (!(params.downward_tolerance_rad >= 0) ||
      !(params.downward_tolerance_rad <= 1.5707963267948966)) {
    return absl::InvalidArgumentError(
        "downward tolerance must be within [0, pi/2] rad");
  }
  const int nv = static_cast<int>(mesh.vertices.size());
  Eigen::Vector3d lo =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite())
      return absl::InvalidArgumentError("mesh has a non-finite vertex");
    lo = lo.cwiseMin(v);
  }
  // Degenerate triangles (zero area relative to their size: collinear or
  // repeated vertices) have no normal and are skipped.
  std::vector<uint8_t> usable(mesh.triangles.size(), 0);
  double area = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= nv)
        return absl::InvalidArgumentError(
            StrCat("mesh triangle ", t, " has a vertex index out of range"));
    }
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const double cross = (b - a).cross(c - a).norm();
    const double longest = std::max(
        {(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    if (!(cross > 1e-12 * longest)) continue;
    usable[t] = 1;
    area += 0.5 * cross;
  }
  if (!(area > 0))
    return absl::InvalidArgumentError("mesh has no non-degenerate triangle");
  const double expected =
      area / (kAreaPerSample * params.spacing_m * params.spacing_m);
  if (!(expected <= static_cast<double>(params.max_samples))) {
    return absl::InvalidArgumentError(
        StrCat("Poisson-disk spacing ", params.spacing_m, " m gives about ",
               static_cast<int64_t>(std::min(expected, 9e18)), " samples on ",
               static_cast<int64_t>(area), " m^2, more than max_samples ",
               params.max_samples, "; use a coarser spacing"));
  }

  Sampler sampler(mesh, params, lo, static_cast<size_t>(expected) + 16, cancel);
  double done_area = 0;
  size_t reported = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!usable[t]) continue;
    if (!sampler.AddTriangle(t)) return sampler.status();
    done_area += mesh.Area(t);
    if (sampler.flushes() >= reported + 16) {
      reported = sampler.flushes();
      progress.Report("surface_samples", done_area / area, "");
    }
  }
  if (!sampler.Flush()) return sampler.status();
  std::vector<SurfaceSample> out = sampler.Take();
  progress.Report(
      "surface_samples", 1.0,
      StrCat(out.size(), " Poisson-disk samples at ", params.spacing_m, " m"));
  return out;
}

}  // namespace vantage::visibility
