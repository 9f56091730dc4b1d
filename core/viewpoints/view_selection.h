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
//      counted views drop below min_views (003 sec. 2.4). Tried in
//      increasing order of unique contribution (targets no other view
//      sees), later views first on ties; a removal is also refused when it
//      would push a covered target's semi-major axis from within
//      precision_threshold_m to beyond it (so step 2's views survive).
//   4. SupplementMissed: for target samples still uncovered, a view from
//      each missed patch's centroid along its mean normal (003 sec. 3.3).
//      Patches: missed targets connected within 2 x sample_spacing_m.
//      The view looks at the centroid from view_distance_m; when it is not
//      admissible or counts for none of the patch's missed samples,
//      distances down to half and tilts up to theta_p are tried. Up to
//      supplement_rounds rounds of re-patching.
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
  // Local refinement after each pick: a pattern search over position (x,
  // y, z along the view's own frame) and heading/pitch, `refine_rounds`
  // rounds of halving steps from these. Objective (002 eq. 4): gain /
  // targets seen + the sum of sin psi to the current major axes over the
  // targets it would be counted for that have >= 2 counted views. A move
  // is kept when that improves, the gain does not drop, the distance to
  // the anchor stays within max(refine_step_m, 10 %) of view_distance_m,
  // and the pose passes the baseline rule and `admissible`. 0: no
  // refinement (then `see` and `admissible` are not needed by stage 1).
  int refine_rounds = 3;
  double refine_step_m = 3.0;
  double refine_angle_rad = 0.08726646259971647;  // 5 deg
  double redundancy_overlap = 0.66;
  int max_views = 5000;  // ResourceExhausted-free cap: stop and report
  // theta_p of 002 Fig. 3-4 (after Hoppe et al. 2012): a precision view's
  // ray stays within this angle of the sample's normal; the supplement
  // tilts its views up to it.
  double theta_p_rad = 0.6981317007977318;  // 40 deg
  // Mean distance between neighbouring samples (missed samples closer
  // than twice this form one patch in SupplementMissed); 0: estimated
  // from the samples (mean nearest-neighbour distance of a subset).
  double sample_spacing_m = 0;
  // SupplementMissed repeats patching and adding this many times at most
  // (each round adds at most one view per patch, so min_views rounds can
  // cover a patch nothing else sees).
  int supplement_rounds = 4;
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
  int refined = 0;  // picks whose refinement improved eq. 4
  // CELF marginal-gain computations, the initial one per candidate
  // included (plain greedy would need candidates x picks).
  int gain_evaluations = 0;
  int precision_added = 0;
  int redundant_removed = 0;
  int supplemented = 0;
  bool target_reached = false;  // target_coverage met after step 1
  double seconds = 0;           // summed over the stages run with these stats
};

// Common to the four stages:
//   - Coverage of a result is the counting rule (coverage_rules.h) over
//     the prior views followed by the returned views in their order; the
//     stages keep that order (new views are appended).
//   - Internally each sample keeps at most min_views + 3 counted views (in
//     list order, so coverage is exact); its ellipsoid during selection
//     comes from those, which is never smaller than ScoreNetwork's from
//     all counted views.
//   - Candidates and the views passed in are taken as admissible (the
//     caller filtered them); every pose a stage creates or moves passes
//     `admissible` and the baseline rule (min_baseline_m to every prior
//     and selected view).
//   - InvalidArgument: candidate_seen / prior_seen not parallel to their
//     views, an observation naming a sample out of range, bad params
//     (min_views outside 1..60, target_coverage or redundancy_overlap
//     outside [0, 1], non-positive sigma_px or view_distance_m, negative
//     steps or counts), or a missing `see` / `admissible` where the stage
//     needs it (refinement when refine_rounds > 0, precision, supplement).
//     Empty samples or candidates are not errors: the result is empty (or
//     `views` unchanged). Cancelled when `cancel` is set.
//
// Complexity: stage 1 is O(observations of all candidates) for the first
// gains plus, per pick, the lazy re-evaluations (each O(its observations))
// and 10 * refine_rounds `see` calls; precision and supplement call `see`
// a few dozen times per low-precision sample / missed patch; redundancy
// is O(observations * counted views per sample).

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
