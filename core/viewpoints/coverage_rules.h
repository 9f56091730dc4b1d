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

// Counted views per sample (the rule above); seen[v] are the observations
// of views[v].
std::vector<int> CountedViews(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules);

struct NetworkScore {
  int images = 0;
  int targets = 0;   // samples in state kTarget
  int covered = 0;   // targets with >= min_views counted views
  int seen = 0;      // targets with >= 1 counted view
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
// forward-intersection ellipsoid (precision.h) of every sample.
NetworkScore ScoreNetwork(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const visibility::ViewPose> views,
    std::span<const std::vector<visibility::Observation>> seen,
    const CoverageRules& rules, const CameraModel& camera, double sigma_px,
    double precision_threshold_m);

}  // namespace vantage::viewpoints
