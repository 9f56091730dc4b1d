#pragma once

// Candidate 5-DOF viewpoints around a target model and the pose filters
// every planned view must pass.
//   - Normal candidates (002 sec. 2.1, Fig. 3): at the GSD-bound distance
//     d_g along an anchor sample's normal, looking at it, plus tilted ones
//     (the ray within theta_p of the normal) so that a sample can be seen
//     under parallax.
//   - Hemisphere candidates (003 sec. 3.2): latitude/longitude division of
//     a hemisphere around the target, radius from the GSD distance.
//   - Filters (003 sec. 2.4-2.5, 001 constraints 1-6): safety altitude,
//     clearance from the model, gimbal pitch range, something seen, and the
//     incidence rule (drop a view when more than 20 % of the samples it
//     sees are beyond 60 deg).
//
// Frame: scene CRS, metres; angles radians. Thread safety: ViewFilter is
// immutable after construction and its methods may be called concurrently.

#include <cstdint>
#include <span>
#include <vector>

#include "core/geometry/aabb.h"
#include "core/visibility/camera_frame.h"
#include "core/visibility/ray_caster.h"
#include "core/visibility/surface_sample.h"
#include "core/visibility/view_visibility.h"

namespace vantage::viewpoints {

// Where a view came from (reported per view in the job's artifact).
enum class ViewSource : uint8_t {
  kNormal = 0,      // along a sample's normal (002 sec. 2.1)
  kHemisphere = 1,  // hemisphere layout (003 sec. 3.2)
  kPrecision = 2,   // added for a low-precision sample (002 sec. 2.2)
  kSupplement = 3,  // expansion from a missed patch (003 sec. 3.3)
  kPrior = 4,       // a camera of the prior flight (001)
  kPattern = 5,     // a conventional baseline pattern
};

struct Candidate {
  visibility::ViewPose pose;
  ViewSource source = ViewSource::kNormal;
  int32_t anchor_sample = -1;  // the sample it was placed for; -1 none
};

struct CandidateParams {
  // d_g: camera-to-sample distance meeting the GSD (CameraModel::
  // MaxHeightForGsd(gsd)); the caller sets it.
  double distance_m = 30.0;
  // Anchors are thinned to at most one per this spacing (a Poisson-disk
  // subset of the target samples); 0: every target sample.
  double anchor_spacing_m = 5.0;
  // theta_p of 002 Fig. 3: tilted candidates look at the anchor at this
  // angle from its normal, in `tilt_directions` directions around it.
  double tilt_rad = 0.5235987755982988;  // 30 deg (< theta_p = 40 deg)
  int tilt_directions = 4;
  // Hemisphere layout: rings of latitude from the horizon up (the top is
  // one nadir view) and sectors of longitude.
  int hemisphere_rings = 4;
  int hemisphere_sectors = 16;
  // Filters.
  double safety_altitude_m = 10.0;                    // above ground_z
  double clearance_m = 5.0;                           // from the model surface
  double gimbal_pitch_min_rad = -1.5707963267948966;  // -90 deg
  double gimbal_pitch_max_rad = 0.0;
  double incidence_limit_rad = 1.0471975511965976;  // 60 deg
  double incidence_max_share = 0.2;
};

// Normal and tilted candidates for the samples in state kTarget
// (deterministic for `seed`); pitch clamped to nothing: out-of-range poses
// are returned and left to the filter.
// Anchors: a Poisson-disk subset of the kTarget samples (dart throwing in
// a seeded random order on a hash grid; no two anchors closer than
// anchor_spacing_m in 3D, every dropped sample within it of an anchor),
// in ascending sample order. Per anchor: first the view on the normal, then
// `tilt_directions` views whose ray is at tilt_rad from the normal, the
// first tilted sideways (horizontally across the normal), the next ones
// turning towards "up" (for a roof: east, then north, ...). Every candidate
// is at distance_m from its anchor and looks straight at it (the anchor
// projects to the principal point). O(n) expected in the sample count.
// Empty for a non-positive distance_m.
std::vector<Candidate> NormalCandidates(
    std::span<const visibility::SurfaceSample> samples,
    const CandidateParams& params, uint64_t seed);

// The hemisphere layout of 003 sec. 3.2 around `target` (the box of the
// model or of one building): centre at the box's base centre, radius =
// half the box's horizontal diagonal + distance_m, every view looking at
// the box's centre. hemisphere_rings rings at latitudes
// 90 deg x r / (rings + 1), r = 1..rings (none on the ground), each of
// hemisphere_sectors views at longitudes 360 deg x k / sectors
// counter-clockwise from east, every second ring (r even) turned by half a
// sector so neighbouring rings interleave, then the pole: one nadir view
// (heading 0), last. rings x sectors
// + 1 views; empty for an empty box or non-positive counts or distance.
std::vector<Candidate> HemisphereCandidates(const geometry::Aabb& target,
                                            const CandidateParams& params);

enum class ViewVerdict : uint8_t {
  kOk = 0,
  kBelowSafetyAltitude = 1,
  kTooCloseToModel = 2,
  kGimbalRange = 3,
  kNothingSeen = 4,
  kIncidence = 5,
};
const char* ViewVerdictName(ViewVerdict v);

class ViewFilter {
 public:
  // `model` (not owned, non-null, outlives the filter) answers the
  // clearance test; `ground_z` is the datum of the safety altitude (the
  // lowest point of the model or the terrain).
  ViewFilter(const visibility::RayCaster* model, double ground_z,
             const CandidateParams& params);

  // Safety altitude (z - ground_z < safety_altitude_m; a non-finite
  // position fails it too), gimbal range (pitch outside [min, max] within
  // 1e-9 rad; a non-finite heading fails it too), then clearance (nearer
  // than clearance_m to a triangle, or inside the model: RayCaster::
  // IsInside; the costly tests last).
  ViewVerdict CheckPose(const visibility::ViewPose& pose) const;
  // Nothing seen, or more than incidence_max_share of the observations
  // beyond incidence_limit_rad (exactly the share is kept). The caller
  // chooses which observations count (e.g. only kTarget samples).
  ViewVerdict CheckObservations(
      std::span<const visibility::Observation> seen) const;

 private:
  const visibility::RayCaster* model_;
  double ground_z_;
  CandidateParams params_;
};

struct FilterStats {
  int64_t considered = 0;
  int64_t kept = 0;
  // Index: ViewVerdict.
  int64_t rejected[6] = {0, 0, 0, 0, 0, 0};
};

}  // namespace vantage::viewpoints
