#include "core/viewpoints/completeness.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <numbers>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include "core/common/strings.h"

namespace vantage::viewpoints {

namespace {

constexpr std::string_view kStage = "completeness";
// Cancellation is polled every this many points (well under 50 ms each).
constexpr size_t kPollEvery = 2048;

// nanoflann's dataset adaptor over a span of positions (not owned).
struct PointsAdaptor {
  std::span<const Eigen::Vector3d> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const {
    return pts[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>, PointsAdaptor, 3,
    size_t>;

std::unique_ptr<KdTree> BuildTree(const PointsAdaptor& adaptor) {
  auto tree = std::make_unique<KdTree>(
      3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree->buildIndex();
  return tree;
}

// Sums (1 - exp(-k r_p)) over the points of a radius search without
// storing them (eq. 2 needs only the sum and the count).
class CurvatureSum {
 public:
  CurvatureSum(double radius_sq, const std::vector<float>& rate, double k)
      : radius_sq_(radius_sq), rate_(rate), k_(k) {}
  bool addPoint(double dist_sq, size_t index) {
    if (dist_sq < radius_sq_) {
      sum_ += 1.0 - std::exp(-k_ * rate_[index]);
      ++count_;
    }
    return true;
  }
  double worstDist() const { return radius_sq_; }
  bool full() const { return true; }
  size_t size() const { return count_; }
  double sum() const { return sum_; }

 private:
  double radius_sq_;
  const std::vector<float>& rate_;
  double k_;
  double sum_ = 0;
  size_t count_ = 0;
};

absl::Status CheckParams(const CompletenessParams& p) {
  auto bad = [](std::string what) {
    return absl::InvalidArgumentError(
        StrCat("completeness params: ", std::move(what)));
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (p.knn < 1 || p.knn > 1024) return bad("knn must be in [1, 1024]");
  if (p.normal_knn < 3 || p.normal_knn > 1024)
    return bad("normal_knn must be in [3, 1024]");
  if (!positive(p.sigma_s)) return bad("sigma_s must be > 0");
  if (!positive(p.curvature_k)) return bad("curvature_k must be > 0");
  if (!positive(p.radius_m)) return bad("radius_m must be > 0");
  if (!positive(p.max_distance_m)) return bad("max_distance_m must be > 0");
  if (!positive(p.region_link_m)) return bad("region_link_m must be > 0");
  if (!std::isfinite(p.hole_threshold) || p.hole_threshold < 0)
    return bad("hole_threshold must be >= 0");
  if (!std::isfinite(p.curvature_threshold) || p.curvature_threshold < 0 ||
      p.curvature_threshold > 1)
    return bad("curvature_threshold must be in [0, 1]");
  if (p.min_region_samples < 1) return bad("min_region_samples must be >= 1");
  if (!std::isfinite(p.same_surface_deg) || p.same_surface_deg <= 0 ||
      p.same_surface_deg > 180)
    return bad("same_surface_deg must be in (0, 180]");
  return absl::OkStatus();
}

// Union-find with path halving and union by size.
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n), size_(n, 1) {
    std::iota(parent_.begin(), parent_.end(), 0u);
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
  uint32_t Size(uint32_t a) { return size_[Find(a)]; }

 private:
  std::vector<uint32_t> parent_;
  std::vector<uint32_t> size_;
};

struct CellKey {
  int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};
struct CellHash {
  size_t operator()(const CellKey& c) const {
    uint64_t h = static_cast<uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6);
    h ^= static_cast<uint64_t>(c.z) * 0x165667B19E3779F9ull + (h >> 2);
    return static_cast<size_t>(h);
  }
};

// Links the incomplete samples closer than `link` into regions. The hash
// grid's cells are link / sqrt(3) wide, so any two samples in one cell are
// linked without a distance test (O(n)); between the cells of a 5^3
// neighbourhood the pairs are tested only until one links them or they
// are already one set, so a dense incomplete patch costs about O(n)
// instead of O(n * neighbours). Returns false when cancelled.
bool LinkRegions(std::span<const visibility::SurfaceSample> samples,
                 const std::vector<uint32_t>& members, double link,
                 const CancelToken& cancel, DisjointSets* sets) {
  const double cell = link / std::sqrt(3.0) * (1 - 1e-9);
  std::unordered_map<CellKey, std::vector<uint32_t>, CellHash> grid;
  grid.reserve(members.size());
  auto key_of = [&](const Eigen::Vector3d& p) {
    return CellKey{static_cast<int64_t>(std::floor(p.x() / cell)),
                   static_cast<int64_t>(std::floor(p.y() / cell)),
                   static_cast<int64_t>(std::floor(p.z() / cell))};
  };
  for (size_t m = 0; m < members.size(); ++m) {
    grid[key_of(samples[members[m]].position)].push_back(
        static_cast<uint32_t>(m));
  }
  const double link_sq = link * link;
  size_t done = 0;
  for (const auto& [key, in_cell] : grid) {
    if (++done % 256 == 0 && cancel.IsCancelled()) return false;
    for (size_t i = 1; i < in_cell.size(); ++i)
      sets->Union(in_cell[0], in_cell[i]);
    // Half of the neighbourhood (lexicographically greater offsets): each
    // cell pair is visited once.
    for (int dx = -2; dx <= 2; ++dx) {
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dz = -2; dz <= 2; ++dz) {
          if (std::tie(dx, dy, dz) <= std::make_tuple(0, 0, 0)) continue;
          const auto it =
              grid.find(CellKey{key.x + dx, key.y + dy, key.z + dz});
          if (it == grid.end()) continue;
          const std::vector<uint32_t>& other = it->second;
          if (sets->Find(in_cell[0]) == sets->Find(other[0])) continue;
          bool linked = false;
          for (uint32_t a : in_cell) {
            for (uint32_t b : other) {
              if ((samples[members[a]].position - samples[members[b]].position)
                      .squaredNorm() <= link_sq) {
                sets->Union(a, b);
                linked = true;
                break;
              }
            }
            if (linked) break;
          }
        }
      }
    }
  }
  return true;
}

}  // namespace

absl::StatusOr<CompletenessResult> AnalyzeCompleteness(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const Eigen::Vector3d> dim_points,
    const CompletenessParams& params, const CancelToken& cancel,
    ProgressSink& progress) {
  if (absl::Status s = CheckParams(params); !s.ok()) return s;
  if (dim_points.size() < 3) {
    return absl::InvalidArgumentError(
        StrCat("completeness: the prior point cloud needs at least 3 points, "
               "got ",
               dim_points.size()));
  }
  if (samples.size() >= std::numeric_limits<uint32_t>::max()) {
    return absl::InvalidArgumentError("completeness: too many samples");
  }
  for (size_t i = 0; i < dim_points.size(); ++i) {
    if (!dim_points[i].allFinite()) {
      return absl::InvalidArgumentError(
          StrCat("completeness: prior cloud point ", i, " is not finite"));
    }
  }
  for (size_t i = 0; i < samples.size(); ++i) {
    const double len = samples[i].normal.norm();
    if (!samples[i].position.allFinite() || !std::isfinite(len) ||
        std::abs(len - 1) > 1e-3) {
      return absl::InvalidArgumentError(
          StrCat("completeness: sample ", i,
                 " has a non-finite position or a "
                 "normal that is not unit"));
    }
  }
  const size_t n = samples.size();
  const size_t m = dim_points.size();
  CompletenessResult out;
  out.hole_index.assign(n, 0.f);
  out.curvature_index.assign(n, 0.f);
  out.incomplete.assign(n, 0);
  out.vegetation.assign(n, 0);
  out.region.assign(n, -1);
  if (n == 0) return out;

  progress.Report(kStage, 0.0, "indexing the prior point cloud");
  const PointsAdaptor dim_adaptor{dim_points};
  const std::unique_ptr<KdTree> dim_tree = BuildTree(dim_adaptor);
  std::vector<Eigen::Vector3d> sample_positions(n);
  for (size_t i = 0; i < n; ++i) sample_positions[i] = samples[i].position;
  const PointsAdaptor sample_adaptor{sample_positions};
  const std::unique_ptr<KdTree> sample_tree = BuildTree(sample_adaptor);
  if (cancel.IsCancelled()) return absl::CancelledError("completeness");

  // Each DIM point is assigned the sample of the surface it lies on (its
  // normal stands for the mesh surface there): among its
  // kSurfaceCandidates nearest samples the one whose tangent plane passes
  // closest to it, distance to the sample breaking near-ties. The plain
  // nearest sample would be wrong up to a sample spacing from every
  // building edge (a wall point nearer to a roof sample). O(m log n).
  // Only DIM points of "the same surface" as a sample (their assigned
  // samples' normals within same_surface_deg of its normal) enter its eq. 1
  // neighbourhood and each other's PCA: at a building edge or corner the
  // points of the adjoining face are no evidence for or against a sample,
  // but unfiltered they fill its k nearest with perpendicular normals
  // (each term ~e^-56) and tilt the PCA normals next to the edge, so that
  // every edge would read as a hole.
  constexpr size_t kSurfaceCandidates = 8;
  constexpr double kTieBreak = 0.25;
  std::vector<uint32_t> nearest_sample(m);
  {
    const size_t k = std::min(n, kSurfaceCandidates);
    std::vector<size_t> cand(k);
    std::vector<double> cd2(k);
    for (size_t i = 0; i < m; ++i) {
      if (i % kPollEvery == 0 && cancel.IsCancelled())
        return absl::CancelledError("completeness");
      const size_t got = sample_tree->knnSearch(dim_points[i].data(), k,
                                                cand.data(), cd2.data());
      size_t best = cand[0];
      double best_score = std::numeric_limits<double>::infinity();
      for (size_t j = 0; j < got; ++j) {
        const visibility::SurfaceSample& c = samples[cand[j]];
        const double score =
            std::abs(c.normal.dot(dim_points[i] - c.position)) +
            kTieBreak * std::sqrt(cd2[j]);
        if (score < best_score) {
          best_score = score;
          best = cand[j];
        }
      }
      nearest_sample[i] = static_cast<uint32_t>(best);
    }
  }
  const double same_cos =
      std::cos(params.same_surface_deg * std::numbers::pi / 180.0);
  auto same_surface = [&](size_t dim_index, const Eigen::Vector3d& normal) {
    return samples[nearest_sample[dim_index]].normal.dot(normal) >= same_cos;
  };
  // Neighbours are searched kOversearch times deeper than needed so that
  // enough same-surface ones remain next to an edge.
  constexpr size_t kOversearch = 3;

  // DIM normals and normal change rate r_p by PCA over normal_knn
  // same-surface neighbours (001 sec. 2.1; r_p is the surface variation
  // lambda_0 / sum lambda of Pauly et al. 2002): O(m log m). A DIM cloud
  // carries no consistent orientation, so each normal is flipped to agree
  // with its nearest sample's outward normal: one orientation per point,
  // unlike |n_p . n_s| per pair, so that a point on the front of a thin
  // wall (a parapet) does not confirm a sample on its back.
  std::vector<Eigen::Vector3f> dim_normal(m);
  std::vector<float> rate(m);
  {
    const size_t k =
        std::min<size_t>(static_cast<size_t>(params.normal_knn), m);
    const size_t deep = std::min(m, k * kOversearch);
    std::vector<size_t> idx(deep);
    std::vector<double> d2(deep);
    std::vector<size_t> use;
    use.reserve(k);
    for (size_t i = 0; i < m; ++i) {
      if (i % kPollEvery == 0) {
        if (cancel.IsCancelled()) return absl::CancelledError("completeness");
        progress.Report(kStage, 0.45 * static_cast<double>(i) / m,
                        "prior cloud normals");
      }
      const size_t got = dim_tree->knnSearch(dim_points[i].data(), deep,
                                             idx.data(), d2.data());
      const Eigen::Vector3d& own = samples[nearest_sample[i]].normal;
      use.clear();
      for (size_t j = 0; j < got && use.size() < k; ++j) {
        if (same_surface(idx[j], own)) use.push_back(idx[j]);
      }
      // Too few on its surface (an isolated point): all neighbours.
      if (use.size() < 3)
        use.assign(idx.begin(), idx.begin() + std::min(got, k));
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (size_t j : use) mean += dim_points[j];
      mean /= static_cast<double>(use.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (size_t j : use) {
        const Eigen::Vector3d d = dim_points[j] - mean;
        cov += d * d.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);
      const double sum = lambda.sum();
      rate[i] = sum > 0 ? static_cast<float>(lambda[0] / sum) : 0.f;
      Eigen::Vector3d normal = eig.eigenvectors().col(0);
      if (normal.dot(own) < 0) normal = -normal;
      dim_normal[i] = normal.cast<float>();
    }
  }

  // Per sample: eq. 1 over the knn nearest same-surface DIM points within
  // max_distance_m, eq. 2 over all DIM points within radius_m.
  // O(n (log m + knn + points within R)).
  const size_t knn = std::min<size_t>(static_cast<size_t>(params.knn), m);
  const size_t deep = std::min(m, knn * kOversearch);
  const double max_d2 = params.max_distance_m * params.max_distance_m;
  const double hole_below = params.hole_threshold * params.knn;
  std::vector<size_t> idx(deep);
  std::vector<double> d2(deep);
  std::vector<uint32_t> incomplete_samples;
  for (size_t s = 0; s < n; ++s) {
    if (s % kPollEvery == 0) {
      if (cancel.IsCancelled()) return absl::CancelledError("completeness");
      progress.Report(kStage, 0.45 + 0.45 * static_cast<double>(s) / n,
                      "hole and curvature indices");
    }
    const Eigen::Vector3d& q = samples[s].position;
    const Eigen::Vector3f ns = samples[s].normal.cast<float>();
    const size_t got =
        dim_tree->knnSearch(q.data(), deep, idx.data(), d2.data());
    // Compacts the same-surface neighbours within reach to the front.
    size_t used = 0;
    double d_m = 0;
    for (size_t j = 0; j < got && used < knn && d2[j] <= max_d2; ++j) {
      if (!same_surface(idx[j], samples[s].normal)) continue;
      idx[used] = idx[j];
      d2[used] = d2[j];
      d_m = std::max(d_m, std::sqrt(d2[j]));
      ++used;
    }
    double fh = 0;
    for (size_t j = 0; j < used; ++j) {
      // w(d) = exp(-4 d / d_m); with every neighbour at the sample itself
      // (d_m = 0) each weighs 1.
      const double w = d_m > 0 ? std::exp(-4.0 * std::sqrt(d2[j]) / d_m) : 1.0;
      const double dev = 1.0 - static_cast<double>(dim_normal[idx[j]].dot(ns));
      fh += w * std::exp(-dev * dev / params.sigma_s);
    }
    CurvatureSum curv(params.radius_m * params.radius_m, rate,
                      params.curvature_k);
    dim_tree->radiusSearchCustomCallback(q.data(), curv,
                                         nanoflann::SearchParams(32, 0, false));
    out.hole_index[s] = static_cast<float>(fh);
    out.curvature_index[s] = static_cast<float>(curv.sum());
    const bool hole = fh < hole_below;
    const bool vegetation =
        curv.size() > 0 && curv.sum() / static_cast<double>(curv.size()) >
                               params.curvature_threshold;
    out.vegetation[s] = vegetation ? 1 : 0;
    // Downward and unreachable samples are never coverage targets, so no
    // view is planned for them however incomplete the cloud is there.
    const bool plannable =
        samples[s].state != visibility::SampleState::kDownward &&
        samples[s].state != visibility::SampleState::kUnreachable;
    if (hole && !vegetation && plannable)
      incomplete_samples.push_back(static_cast<uint32_t>(s));
  }

  progress.Report(kStage, 0.9, "incomplete regions");
  DisjointSets sets(incomplete_samples.size());
  if (!LinkRegions(samples, incomplete_samples, params.region_link_m, cancel,
                   &sets)) {
    return absl::CancelledError("completeness");
  }
  // Region ids in the order of their first sample, so the numbering is
  // deterministic; regions below min_region_samples are noise.
  std::unordered_map<uint32_t, int32_t> region_of_root;
  for (size_t i = 0; i < incomplete_samples.size(); ++i) {
    const auto ui = static_cast<uint32_t>(i);
    if (sets.Size(ui) < static_cast<uint32_t>(params.min_region_samples))
      continue;
    const auto [it, inserted] =
        region_of_root.emplace(sets.Find(ui), out.region_count);
    if (inserted) ++out.region_count;
    const uint32_t s = incomplete_samples[i];
    out.region[s] = it->second;
    out.incomplete[s] = 1;
    ++out.incomplete_count;
  }
  progress.Report(kStage, 1.0,
                  StrCat(out.incomplete_count, " incomplete samples in ",
                         out.region_count, " regions"));
  return out;
}

}  // namespace vantage::viewpoints
