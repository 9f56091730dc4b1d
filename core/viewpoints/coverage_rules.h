#pragma once

// When a surface sample counts as reconstructable from a network, and the
// scores every network gets (ours and the conventional baselines alike).
//
// Counting rule (002 sec. 2.1; 001 constraints 3-4): walk the views in list
// order; a view that sees the sample with incidence <= max_incidence_rad
// counts for it when its ray to the sample makes a parallax angle of at
// least min_parallax_rad with the ray of every view already counted for
// that sample. A sample is covered when min_views views count. (The
// baseline constraint, min_baseline_m between any two selected views, is a
// rule of the selection, checked on the view list.)
//
// Frame: scene CRS, metres. Pure functions; thread-safe.

#include <cstdint>
#include <span>
#include <vector>

#include "core/viewpoints/camera.h"
#include "core/visibility/camera_frame.h"
#include "core/visibility/surface_sample.h"
#include "core/visibility/view_visibility.h"

namespace vantage::viewpoints {

struct CoverageRules {
  int min_views = 3;
  double max_incidence_rad = 1.3089969389957472;  // 75 deg
  double min_parallax_rad = 0.2617993877499535;   // 15 deg (001)
  double min_baseline_m = 1.0;
};

// The views counted for each sample (the rule above), as view indices in
// list order, compressed by sample: the views of sample s are
// views[offsets[s] .. offsets[s + 1]). Observations naming a sample outside
// `samples` are ignored. O(observations * counted views per sample); the
// parallax rule bounds the latter (about 60 at 15 deg within 75 deg).
struct CountedViewSets {
  std::vector<int32_t> offsets;  // samples.size() + 1 entries
  std::vector<int32_t> views;

  int Count(size_t s) const { return offsets[s + 1] - offsets[s]; }
  std::span<const int32_t> Of(size_t s) const {
    return std::span<const int32_t>(views).subspan(offsets[s], Count(s));
  }
};
CountedViewSets CountedViewIndices(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules);

// Whether a ray from a sample to a view at `view_position` makes at least
// the parallax min_parallax_rad with the ray to every position in
// `counted` (the second half of the rule above).
bool ParallaxAdmits(const Eigen::Vector3d& sample,
                    const Eigen::Vector3d& view_position,
                    std::span<const Eigen::Vector3d> counted,
                    double min_parallax_rad);

// Counted views per sample (the rule above); seen[v] are the observations
// of views[v] (seen.size() must equal views.size(); extra entries on
// either side are ignored).
std::vector<int> CountedViews(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules);

struct NetworkScore {
  int images = 0;
  int targets = 0;      // samples in state kTarget
  int covered = 0;      // targets with >= min_views counted views
  int seen = 0;         // targets with >= 1 counted view
  double coverage = 0;  // covered / targets
  // Semi-major axis (95 %) over the covered targets, metres.
  double median_semi_major_m = 0;
  double p95_semi_major_m = 0;
  double max_semi_major_m = 0;
  // Share of the covered targets within the precision threshold.
  double precise_share = 0;
  // Per sample (every sample, NaN where fewer than two counted views).
  std::vector<int> counted_views;
  std::vector<float> semi_major_m;
};

// Scores a network: counted views and, from those counted views, the
// forward-intersection ellipsoid (precision.h) of every sample. Covered
// targets whose ellipsoid is undefined (all counted rays nearly parallel
// cannot happen under a positive parallax rule, but min_parallax_rad = 0
// allows it) count as imprecise and are left out of the semi-major stats.
NetworkScore ScoreNetwork(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules, const CameraModel& camera, double sigma_px,
    double precision_threshold_m);

}  // namespace vantage::viewpoints
