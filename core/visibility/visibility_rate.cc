#include "core/visibility/visibility_rate.h"

#include <cmath>

namespace vantage::visibility {

bool InNadirFrustum(const viewpoints::Viewpoint& v,
                    const viewpoints::CameraModel& camera,
                    const Eigen::Vector3d& p) {
  const double depth = v.position.z() - p.z();
  if (depth <= 0) return false;
  const Eigen::Vector2d d = (p - v.position).head<2>();
  const Eigen::Vector2d forward(std::sin(v.heading_rad),
                                std::cos(v.heading_rad));
  const Eigen::Vector2d right(std::cos(v.heading_rad),
                              -std::sin(v.heading_rad));
  const double half_w =
      0.5 * camera.SensorWidthM() / camera.focal_length_m;  // tan(hfov_x)
  const double half_h =
      0.5 * camera.SensorHeightM() / camera.focal_length_m;  // tan(hfov_y)
  return std::abs(d.dot(right)) <= depth * half_w &&
         std::abs(d.dot(forward)) <= depth * half_h;
}

absl::StatusOr<VisibilityReport> EvaluateVisibility(
    const RayCaster& caster, const std::vector<SurfacePoint>& points,
    const std::vector<viewpoints::Viewpoint>& viewpoints,
    const viewpoints::CameraModel& camera, const VisibilityParams& params,
    const CancelToken& cancel) {
  if (absl::Status s = params.Validate(); !s.ok()) return s;
  VisibilityReport rep;
  rep.views.assign(points.size(), -1);
  std::vector<int> eligible_idx;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].normal.z() >= params.min_normal_z) {
      rep.views[i] = 0;
      eligible_idx.push_back(static_cast<int>(i));
    }
  }
  rep.eligible = static_cast<int>(eligible_idx.size());
  const double cos_max = std::cos(params.max_observation_angle_rad);
  std::vector<int> cand;
  std::vector<Eigen::Vector3d> starts;
  std::vector<uint8_t> clear;
  for (const auto& v : viewpoints) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    cand.clear();
    starts.clear();
    for (const int i : eligible_idx) {
      const SurfacePoint& sp = points[static_cast<size_t>(i)];
      if (!InNadirFrustum(v, camera, sp.position)) continue;
      const Eigen::Vector3d to_v = (v.position - sp.position).normalized();
      if (to_v.dot(sp.normal) < cos_max) continue;
      cand.push_back(i);
      starts.push_back(sp.position + params.surface_offset_m * sp.normal);
    }
    if (cand.empty()) continue;
    // One origin, many targets: cast from the viewpoint, in the points'
    // order (samples come out spatially ordered), as coherent rays.
    caster.ClearBatch(v.position, starts, &clear);
    for (size_t k = 0; k < cand.size(); ++k) {
      if (clear[k]) ++rep.views[static_cast<size_t>(cand[k])];
    }
  }
  for (const int i : eligible_idx)
    rep.seen_enough += rep.views[static_cast<size_t>(i)] >= params.min_views;
  rep.rate = rep.eligible > 0
                 ? static_cast<double>(rep.seen_enough) / rep.eligible
                 : 0.0;
  return rep;
}

}  // namespace vantage::visibility
