#include "core/viewpoints/candidates.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <random>
#include <unordered_map>

namespace vantage::viewpoints {

namespace {

using visibility::SampleState;
using visibility::SurfaceSample;

// Hash of an integer grid cell (three 21-bit fields; the grid is local to
// one call, so wrap-around far from the samples only costs a collision).
uint64_t CellKey(int64_t i, int64_t j, int64_t k) {
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  return (static_cast<uint64_t>(i) & kMask) |
         ((static_cast<uint64_t>(j) & kMask) << 21) |
         ((static_cast<uint64_t>(k) & kMask) << 42);
}

// Dart throwing in a random order (Poisson-disk thinning, Bridson-style
// acceptance on a hash grid of cell size = spacing): a sample is kept when
// no kept one lies within `spacing` (3D). O(n) expected: each test looks at
// the 27 cells around the sample, which hold O(1) kept anchors each.
// Deterministic for `seed`: the permutation uses mt19937_64's specified
// output sequence, not std::shuffle (whose algorithm is unspecified).
std::vector<int32_t> ThinAnchors(std::span<const SurfaceSample> samples,
                                 double spacing, uint64_t seed) {
  std::vector<int32_t> order;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].state == SampleState::kTarget &&
        samples[i].position.allFinite() && samples[i].normal.allFinite())
      order.push_back(static_cast<int32_t>(i));
  }
  if (!(spacing > 0)) return order;
  std::mt19937_64 rng(seed);
  for (size_t i = order.size(); i > 1; --i) {
    const size_t j = static_cast<size_t>(rng() % i);
    std::swap(order[i - 1], order[j]);
  }
  std::unordered_map<uint64_t, std::vector<int32_t>> grid;
  grid.reserve(order.size());
  const double inv = 1.0 / spacing, spacing_sq = spacing * spacing;
  std::vector<int32_t> kept;
  for (const int32_t s : order) {
    const Eigen::Vector3d& p = samples[static_cast<size_t>(s)].position;
    const int64_t ci = static_cast<int64_t>(std::floor(p.x() * inv));
    const int64_t cj = static_cast<int64_t>(std::floor(p.y() * inv));
    const int64_t ck = static_cast<int64_t>(std::floor(p.z() * inv));
    bool free = true;
    for (int64_t di = -1; di <= 1 && free; ++di) {
      for (int64_t dj = -1; dj <= 1 && free; ++dj) {
        for (int64_t dk = -1; dk <= 1 && free; ++dk) {
          const auto it = grid.find(CellKey(ci + di, cj + dj, ck + dk));
          if (it == grid.end()) continue;
          for (const int32_t o : it->second) {
            if ((samples[static_cast<size_t>(o)].position - p).squaredNorm() <
                spacing_sq) {
              free = false;
              break;
            }
          }
        }
      }
    }
    if (!free) continue;
    grid[CellKey(ci, cj, ck)].push_back(s);
    kept.push_back(s);
  }
  // Sample order: spatially coherent when the samples are (the sampler
  // emits them facet by facet), and independent of the permutation.
  std::sort(kept.begin(), kept.end());
  return kept;
}

visibility::ViewPose LookingAt(const Eigen::Vector3d& position,
                               const Eigen::Vector3d& target) {
  visibility::ViewPose pose;
  pose.position = position;
  visibility::HeadingPitchOf(target - position, &pose.heading_rad,
                             &pose.pitch_rad);
  return pose;
}

}  // namespace

std::vector<Candidate> NormalCandidates(
    std::span<const visibility::SurfaceSample> samples,
    const CandidateParams& params, uint64_t seed) {
  std::vector<Candidate> out;
  if (!(params.distance_m > 0) || !std::isfinite(params.distance_m)) return out;
  const std::vector<int32_t> anchors =
      ThinAnchors(samples, params.anchor_spacing_m, seed);
  const int tilts =
      params.tilt_rad > 0 ? std::max(0, params.tilt_directions) : 0;
  out.reserve(anchors.size() * static_cast<size_t>(1 + tilts));
  const double ct = std::cos(params.tilt_rad), st = std::sin(params.tilt_rad);
  for (const int32_t a : anchors) {
    const SurfaceSample& s = samples[static_cast<size_t>(a)];
    const double len = s.normal.norm();
    if (!(len > 0)) continue;
    const Eigen::Vector3d n = s.normal / len;
    // 002 Fig. 3: the candidate on the normal at d_g, looking back at the
    // anchor along -n.
    out.push_back({LookingAt(s.position + params.distance_m * n, s.position),
                   ViewSource::kNormal, a});
    if (tilts == 0) continue;
    // Tilted rays m_c at tilt_rad from n, evenly around it, starting with
    // the horizontal direction u across n (so on a wall the first tilt is
    // sideways, the next one upwards: v = n x u has a positive z unless n
    // is vertical, where u = east and v = north).
    Eigen::Vector3d u = Eigen::Vector3d::UnitZ().cross(n);
    if (u.norm() < 1e-9) u = Eigen::Vector3d::UnitX();
    u.normalize();
    const Eigen::Vector3d v = n.cross(u);
    for (int k = 0; k < tilts; ++k) {
      const double az = 2 * std::numbers::pi * k / tilts;
      const Eigen::Vector3d m =
          ct * n + st * (std::cos(az) * u + std::sin(az) * v);
      out.push_back({LookingAt(s.position + params.distance_m * m, s.position),
                     ViewSource::kNormal, a});
    }
  }
  return out;
}

std::vector<Candidate> HemisphereCandidates(const geometry::Aabb& target,
                                            const CandidateParams& params) {
  std::vector<Candidate> out;
  if (target.empty() || !(params.distance_m > 0) ||
      params.hemisphere_rings < 1 || params.hemisphere_sectors < 1)
    return out;
  const Eigen::Vector3d base(0.5 * (target.min.x() + target.max.x()),
                             0.5 * (target.min.y() + target.max.y()),
                             target.min.z());
  const Eigen::Vector3d look_at = 0.5 * (target.min + target.max);
  const double radius = 0.5 * std::hypot(target.max.x() - target.min.x(),
                                         target.max.y() - target.min.y()) +
                        params.distance_m;
  const int rings = params.hemisphere_rings,
            sectors = params.hemisphere_sectors;
  out.reserve(static_cast<size_t>(rings * sectors + 1));
  // 003 sec. 3.2: latitude/longitude division of the hemisphere. The
  // latitudes are spread evenly over (0, 90 deg] with the pole as the last
  // step, so no ring lies on the ground (lat 0 would be below any safety
  // altitude); odd rings are turned by half a sector so that the views of
  // neighbouring rings interleave.
  for (int r = 0; r < rings; ++r) {
    const double lat = 0.5 * std::numbers::pi * (r + 1) / (rings + 1);
    for (int k = 0; k < sectors; ++k) {
      const double lon = 2 * std::numbers::pi * (k + 0.5 * (r % 2)) / sectors;
      const Eigen::Vector3d p =
          base + radius * Eigen::Vector3d(std::cos(lat) * std::cos(lon),
                                          std::cos(lat) * std::sin(lon),
                                          std::sin(lat));
      out.push_back({LookingAt(p, look_at), ViewSource::kHemisphere, -1});
    }
  }
  visibility::ViewPose top;
  top.position = base + radius * Eigen::Vector3d::UnitZ();
  top.heading_rad = 0;
  top.pitch_rad = -0.5 * std::numbers::pi;
  out.push_back({top, ViewSource::kHemisphere, -1});
  return out;
}

const char* ViewVerdictName(ViewVerdict v) {
  switch (v) {
    case ViewVerdict::kOk:
      return "ok";
    case ViewVerdict::kBelowSafetyAltitude:
      return "below_safety_altitude";
    case ViewVerdict::kTooCloseToModel:
      return "too_close_to_model";
    case ViewVerdict::kGimbalRange:
      return "gimbal_range";
    case ViewVerdict::kNothingSeen:
      return "nothing_seen";
    case ViewVerdict::kIncidence:
      return "incidence";
  }
  return "unknown";
}

ViewFilter::ViewFilter(const visibility::RayCaster* model, double ground_z,
                       const CandidateParams& params)
    : model_(model), ground_z_(ground_z), params_(params) {}

ViewVerdict ViewFilter::CheckPose(const visibility::ViewPose& pose) const {
  // Written as negated "ok" tests so that NaN fails them (001 constraint 6:
  // z above the safety altitude).
  if (!(pose.position.z() - ground_z_ >= params_.safety_altitude_m) ||
      !pose.position.allFinite())
    return ViewVerdict::kBelowSafetyAltitude;
  // 003 sec. 2.4: the gimbal's pitch range; a 1e-9 rad tolerance keeps a
  // nadir pose computed as atan2(-z, 0) = -pi/2 inside [-pi/2, 0].
  constexpr double kTol = 1e-9;
  if (!(pose.pitch_rad >= params_.gimbal_pitch_min_rad - kTol &&
        pose.pitch_rad <= params_.gimbal_pitch_max_rad + kTol) ||
      !std::isfinite(pose.heading_rad))
    return ViewVerdict::kGimbalRange;
  // Closer than the clearance to any triangle (Embree point query, the
  // costliest tests last), or deep inside a wing of the model, farther
  // than the clearance from every face (a normal candidate pushed through
  // a courtyard).
  std::optional<double> d;
  if (params_.clearance_m > 0) {
    d = model_->DistanceToSurface(pose.position, params_.clearance_m);
    if (d && *d < params_.clearance_m) return ViewVerdict::kTooCloseToModel;
  }
  if (!d && model_->IsInside(pose.position))
    return ViewVerdict::kTooCloseToModel;
  return ViewVerdict::kOk;
}

ViewVerdict ViewFilter::CheckObservations(
    std::span<const visibility::Observation> seen) const {
  if (seen.empty()) return ViewVerdict::kNothingSeen;
  // 003 sec. 2.5: drop the view when the share of its observations beyond
  // 60 deg exceeds 20 % (strictly: exactly 20 % is kept).
  int64_t beyond = 0;
  for (const auto& o : seen)
    beyond += o.incidence_rad > params_.incidence_limit_rad;
  if (static_cast<double>(beyond) >
      params_.incidence_max_share * static_cast<double>(seen.size()))
    return ViewVerdict::kIncidence;
  return ViewVerdict::kOk;
}

}  // namespace vantage::viewpoints
