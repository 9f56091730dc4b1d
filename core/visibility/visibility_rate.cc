#include "core/visibility/visibility_rate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/grid_index.h"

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
  if (eligible_idx.empty()) return rep;
  // Bucket the eligible points in plan so each viewpoint touches only the
  // points under its footprint (the frustum test over every point of every
  // viewpoint cost 4x the rays themselves); buckets come out in spatial
  // order, so each viewpoint's rays stay coherent.
  std::vector<Eigen::Vector3d> pos;
  pos.reserve(eligible_idx.size());
  double min_z = std::numeric_limits<double>::infinity();
  Eigen::Vector2d lo = points[static_cast<size_t>(eligible_idx[0])]
                           .position.head<2>(),
                  hi = lo;
  for (const int i : eligible_idx) {
    const Eigen::Vector3d& p = points[static_cast<size_t>(i)].position;
    pos.push_back(p);
    min_z = std::min(min_z, p.z());
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  // About four points per bucket, at most 2 buckets per point.
  const double area = std::max(1.0, (hi - lo).prod());
  const double bucket =
      std::max(0.25, std::sqrt(4.0 * area / static_cast<double>(pos.size())));
  const geometry::GridIndex2 index(pos, bucket);
  const double tan_w = 0.5 * camera.SensorWidthM() / camera.focal_length_m;
  const double tan_h = 0.5 * camera.SensorHeightM() / camera.focal_length_m;
  const double cos_max = std::cos(params.max_observation_angle_rad);
  std::vector<int> cand;
  std::vector<Eigen::Vector3d> starts;
  std::vector<uint8_t> clear;
  for (const auto& v : viewpoints) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    const double depth = v.position.z() - min_z;
    if (!(depth > 0)) continue;
    // Plan box of the (rotated) footprint on the lowest point.
    const double c = std::abs(std::cos(v.heading_rad)),
                 s = std::abs(std::sin(v.heading_rad));
    const Eigen::Vector2d half(depth * (c * tan_w + s * tan_h),
                               depth * (s * tan_w + c * tan_h));
    cand.clear();
    starts.clear();
    index.ForEachNear(
        v.position.head<2>() - half, v.position.head<2>() + half,
        [&](uint32_t k) {
          const int i = eligible_idx[k];
          const SurfacePoint& sp = points[static_cast<size_t>(i)];
          if (!InNadirFrustum(v, camera, sp.position)) return;
          const Eigen::Vector3d to_v = (v.position - sp.position).normalized();
          if (to_v.dot(sp.normal) < cos_max) return;
          cand.push_back(i);
          starts.push_back(sp.position + params.surface_offset_m * sp.normal);
        });
    if (cand.empty()) continue;
    // One origin, many targets: cast from the viewpoint, in the buckets'
    // spatial order, as coherent rays.
    caster.ClearBatch(v.position, starts, &clear);
    rep.rays += static_cast<int64_t>(starts.size());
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
