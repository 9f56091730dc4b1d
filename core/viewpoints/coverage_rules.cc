#include "core/viewpoints/coverage_rules.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/viewpoints/precision.h"

namespace vantage::viewpoints {

namespace {

// ParallaxAdmits with cos(min_parallax) given (hoisted out of the loops).
bool ParallaxAdmitsCos(const Eigen::Vector3d& sample,
                       const Eigen::Vector3d& view_position,
                       std::span<const Eigen::Vector3d> counted,
                       double cos_min) {
  const Eigen::Vector3d u = view_position - sample;
  const double lu = u.norm();
  if (!(lu > 0)) return false;
  // angle(u, w) >= min  <=>  u.w <= |u||w| cos(min): no acos, no division.
  for (const Eigen::Vector3d& c : counted) {
    const Eigen::Vector3d w = c - sample;
    if (u.dot(w) > lu * w.norm() * cos_min) return false;
  }
  return true;
}

}  // namespace

bool ParallaxAdmits(const Eigen::Vector3d& sample,
                    const Eigen::Vector3d& view_position,
                    std::span<const Eigen::Vector3d> counted,
                    double min_parallax_rad) {
  if (!(min_parallax_rad > 0)) return true;
  return ParallaxAdmitsCos(sample, view_position, counted,
                           std::cos(min_parallax_rad));
}

CountedViewSets CountedViewIndices(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules) {
  const size_t n = samples.size();
  const size_t nv = std::min(views.size(), seen.size());
  // Invert the per-view observations into per-sample lists of the views
  // that see within the incidence bound, in view order (a counting sort:
  // O(observations), no per-sample allocation).
  std::vector<int32_t> start(n + 1, 0);
  for (size_t v = 0; v < nv; ++v) {
    for (const visibility::Observation& o : seen[v]) {
      if (o.sample < 0 || static_cast<size_t>(o.sample) >= n) continue;
      if (!(o.incidence_rad <= rules.max_incidence_rad)) continue;
      ++start[o.sample + 1];
    }
  }
  for (size_t s = 0; s < n; ++s) start[s + 1] += start[s];
  std::vector<int32_t> observers(start[n]);
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (size_t v = 0; v < nv; ++v) {
      for (const visibility::Observation& o : seen[v]) {
        if (o.sample < 0 || static_cast<size_t>(o.sample) >= n) continue;
        if (!(o.incidence_rad <= rules.max_incidence_rad)) continue;
        observers[fill[o.sample]++] = static_cast<int32_t>(v);
      }
    }
  }
  // Walk each sample's observers in list order and keep those with enough
  // parallax against the ones kept so far (002 sec. 2.1; 001 constraint 4).
  // A view seeing a sample twice (duplicate observations) has zero parallax
  // with itself and is kept once.
  CountedViewSets out;
  out.offsets.assign(n + 1, 0);
  out.views.reserve(observers.size());
  std::vector<Eigen::Vector3d> kept;
  const double cos_min = std::cos(rules.min_parallax_rad);
  for (size_t s = 0; s < n; ++s) {
    kept.clear();
    const Eigen::Vector3d& x = samples[s].position;
    for (int32_t i = start[s]; i < start[s + 1]; ++i) {
      const int32_t v = observers[i];
      const Eigen::Vector3d& c = views[v].position;
      if (!out.views.empty() &&
          static_cast<int32_t>(out.views.size()) > out.offsets[s] &&
          out.views.back() == v) {
        continue;
      }
      if (rules.min_parallax_rad > 0 &&
          !ParallaxAdmitsCos(x, c, kept, cos_min)) {
        continue;
      }
      kept.push_back(c);
      out.views.push_back(v);
    }
    out.offsets[s + 1] = static_cast<int32_t>(out.views.size());
  }
  return out;
}

std::vector<int> CountedViews(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules) {
  const CountedViewSets sets = CountedViewIndices(samples, views, seen, rules);
  std::vector<int> counts(samples.size());
  for (size_t s = 0; s < samples.size(); ++s) counts[s] = sets.Count(s);
  return counts;
}

NetworkScore ScoreNetwork(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules, const CameraModel& camera, double sigma_px,
    double precision_threshold_m) {
  const CountedViewSets sets = CountedViewIndices(samples, views, seen, rules);
  NetworkScore score;
  score.images = static_cast<int>(views.size());
  score.counted_views.resize(samples.size());
  score.semi_major_m.assign(samples.size(),
                            std::numeric_limits<float>::quiet_NaN());
  std::vector<double> covered_axes;
  int precise = 0;
  std::vector<visibility::ViewPose> poses;
  for (size_t s = 0; s < samples.size(); ++s) {
    const int count = sets.Count(s);
    score.counted_views[s] = count;
    double semi_major = std::numeric_limits<double>::quiet_NaN();
    if (count >= 2) {
      poses.clear();
      for (int32_t v : sets.Of(s)) poses.push_back(views[v]);
      const auto e =
          IntersectionEllipsoid(samples[s].position, poses, camera, sigma_px);
      if (e) {
        semi_major = e->semi_axes(0);
        score.semi_major_m[s] = static_cast<float>(semi_major);
      }
    }
    if (samples[s].state != visibility::SampleState::kTarget) continue;
    ++score.targets;
    if (count >= 1) ++score.seen;
    if (count < rules.min_views) continue;
    ++score.covered;
    if (std::isfinite(semi_major)) {
      covered_axes.push_back(semi_major);
      if (semi_major <= precision_threshold_m) ++precise;
    }
  }
  if (score.targets > 0) {
    score.coverage = static_cast<double>(score.covered) / score.targets;
  }
  if (score.covered > 0) {
    score.precise_share = static_cast<double>(precise) / score.covered;
  }
  if (!covered_axes.empty()) {
    std::sort(covered_axes.begin(), covered_axes.end());
    const size_t m = covered_axes.size();
    score.median_semi_major_m =
        m % 2 == 1 ? covered_axes[m / 2]
                   : 0.5 * (covered_axes[m / 2 - 1] + covered_axes[m / 2]);
    // Nearest rank: the smallest value with at least 95 % at or below it.
    const size_t rank = static_cast<size_t>(std::ceil(0.95 * m));
    score.p95_semi_major_m = covered_axes[std::max<size_t>(rank, 1) - 1];
    score.max_semi_major_m = covered_axes.back();
  }
  return score;
}

}  // namespace vantage::viewpoints
