#pragma once

// Choosing the views to fly from candidates (papers 002 sec. 2.1-2.2, 001
// sec. 2.2, 003 sec. 2.4 and 3.3):
//   1. SelectForCompleteness: lazy-greedy (CELF, Leskovec et al. 2007;
//      Krause & Golovin 2014) submodular selection of the fewest views so
//      that target_coverage of the target samples reach min_views counted
//      views (002 eq. 1), each pick then refined locally to maximise 002
//      eq. 4 (observed samples + sum of sin psi to the current error
//      ellipsoids' major axes) under the same constraints.
//   2. AddPrecisionViews: for each sample whose semi-major axis exceeds
//      precision_threshold_m, one view maximising sin psi to its major axis
//      (002 sec. 2.2, eq. 4) under the constraints.
//   3. RemoveRedundant: drop a view whose seen samples are at least
//      redundancy_overlap (66 %) seen by other views, when no sample's
//      counted views drop below min_views (003 sec. 2.4).
//   4. SupplementMissed: for target samples still uncovered, a view from
//      each missed patch's centroid along its mean normal (003 sec. 3.3).
//
// The counting rule (coverage_rules.h) is shared with the scoring of every
// network, ours and the baselines.
//
// Frame: scene CRS, metres. Thread safety: functions are reentrant; the
// callbacks in SelectionProblem are called from the calling thread only.

#include <functional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/viewpoints/camera.h"
#include "core/viewpoints/candidates.h"
#include "core/viewpoints/coverage_rules.h"
#include "core/visibility/surface_sample.h"
#include "core/visibility/view_visibility.h"

namespace vantage::viewpoints {

struct PlannedView {
  visibility::ViewPose pose;
  ViewSource source = ViewSource::kNormal;
  int32_t anchor_sample = -1;
  std::vector<visibility::Observation> seen;  // ascending sample index
};

struct SelectionParams {
  CoverageRules rules;
  double target_coverage = 0.95;  // share of the target samples (002 eq. 1)
  double sigma_px = 1.0;          // image measurement standard deviation
  double precision_threshold_m = 0.045;  // semi-major axis bound (3 x GSD)
  // Local refinement after each pick: a pattern search over position and
  // heading/pitch, `refine_rounds` rounds of halving steps from these.
  int refine_rounds = 3;
  double refine_step_m = 3.0;
  double refine_angle_rad = 0.08726646259971647;  // 5 deg
  double redundancy_overlap = 0.66;
  int max_views = 5000;  // ResourceExhausted-free cap: stop and report
};

// What the selection works on. Candidates and their observations are
// parallel; prior views (a first flight, 001) count towards coverage and
// precision but are never returned or removed.
struct SelectionProblem {
  std::span<const visibility::SurfaceSample> samples;
  std::span<const Candidate> candidates;
  std::span<const std::vector<visibility::Observation>> candidate_seen;
  std::vector<visibility::ViewPose> prior_views;
  std::vector<std::vector<visibility::Observation>> prior_seen;
  // The samples any pose sees (ViewVisibility::See).
  std::function<std::vector<visibility::Observation>(
      const visibility::ViewPose&)>
      see;
  // Whether a new or refined pose with what it sees passes every filter
  // (ViewFilter::CheckPose and CheckObservations).
  std::function<bool(const visibility::ViewPose&,
                     std::span<const visibility::Observation>)>
      admissible;
  // The camera-to-sample distance of new views (the GSD bound d_g).
  double view_distance_m = 30.0;
  CameraModel camera;
};

struct SelectionStats {
  int picked = 0;
  int refined = 0;        // picks whose refinement improved eq. 4
  int gain_evaluations = 0;  // CELF marginal-gain recomputations
  int precision_added = 0;
  int redundant_removed = 0;
  int supplemented = 0;
  bool target_reached = false;  // target_coverage met after step 1
  double seconds = 0;
};

absl::StatusOr<std::vector<PlannedView>> SelectForCompleteness(
    const SelectionProblem& problem, const SelectionParams& params,
    const CancelToken& cancel, ProgressSink& progress, SelectionStats* stats);

// Returns `views` with the precision views appended.
absl::StatusOr<std::vector<PlannedView>> AddPrecisionViews(
    const SelectionProblem& problem, std::vector<PlannedView> views,
    const SelectionParams& params, const CancelToken& cancel,
    ProgressSink& progress, SelectionStats* stats);

absl::StatusOr<std::vector<PlannedView>> RemoveRedundant(
    const SelectionProblem& problem, std::vector<PlannedView> views,
    const SelectionParams& params, const CancelToken& cancel,
    ProgressSink& progress, SelectionStats* stats);

absl::StatusOr<std::vector<PlannedView>> SupplementMissed(
    const SelectionProblem& problem, std::vector<PlannedView> views,
    const SelectionParams& params, const CancelToken& cancel,
    ProgressSink& progress, SelectionStats* stats);

}  // namespace vantage::viewpoints
