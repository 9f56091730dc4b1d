#pragma once

// The visibility test of paper 000 section 2.3: a surface point counts as
// seen from a viewpoint if it lies inside the image frustum, within the
// maximum observation angle, and nothing occludes the ray (Embree instead of
// the paper's hidden point removal, which the paper itself had to patch for
// nadir LiDAR). Visibility rate, eq. (2): points seen from >= 3 viewpoints
// over the eligible points, i.e. those neither on vertical sides nor facing
// down.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/viewpoints/camera.h"
#include "core/viewpoints/viewpoint.h"
#include "core/visibility/ray_caster.h"

namespace vantage::visibility {

struct SurfacePoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // scene CRS, metres
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // unit, outward
};

struct VisibilityParams {
  // Paper 000: beyond 75 deg dense matching deteriorates (Koch et al. 2019).
  double max_observation_angle_rad = 1.3089969389957472;  // 75 deg
  int min_views = 3;                                      // Furukawa 2015
  // Points with normal z below this are vertical (cos 80 deg) or face down:
  // not eligible.
  double min_normal_z = 0.17364817766693033;
  // The occlusion ray starts this far off the surface along the normal, m.
  double surface_offset_m = 0.05;

  template <typename V>
  void VisitParams(V& v) {
    v.Double(
        "max_observation_angle_deg", max_observation_angle_rad,
        {.unit = "deg",
         .scale = params::kDegToRad,
         .min = 1,
         .max = 90,
         .help =
             "largest angle between a point's normal and the ray to a camera"});
    v.Int("min_views", min_views,
          {.min = 1,
           .max = 100,
           .help = "views a point needs to count as seen (eq. 2)"});
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

struct VisibilityReport {
  int eligible = 0;
  int seen_enough = 0;     // eligible points with >= min_views views
  double rate = 0;         // eq. (2); 0 when nothing is eligible
  int64_t rays = 0;        // occlusion rays cast
  std::vector<int> views;  // per point; -1 for ineligible points
};

// Inside the nadir image frustum of `v` (only pitch -90 deg is supported).
bool InNadirFrustum(const viewpoints::Viewpoint& v,
                    const viewpoints::CameraModel& camera,
                    const Eigen::Vector3d& p);

// Cancelled when cancelled (checked per viewpoint).
absl::StatusOr<VisibilityReport> EvaluateVisibility(
    const RayCaster& caster, const std::vector<SurfacePoint>& points,
    const std::vector<viewpoints::Viewpoint>& viewpoints,
    const viewpoints::CameraModel& camera, const VisibilityParams& params,
    const CancelToken& cancel);

}  // namespace vantage::visibility
