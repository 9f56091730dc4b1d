#pragma once

// Which surface samples a 5-DOF viewpoint sees (papers 003 sec. 2.3 and
// 002 sec. 2.1), extending repair's nadir-frustum test to any pose:
//   - visual angle (003 sec. 2.3.1): the angle between the sample's normal
//     and the direction to the camera below max_incidence_rad (< 90 deg);
//   - field of view (003 eq. 3): inside the image, shrunk by a margin;
//   - range: the distance within [min_distance_m, max_distance_m] (the
//     GSD bound, 002 sec. 2.1);
//   - occlusion (003 eq. 2): the segment to the sample hits no triangle of
//     the model (Embree, visibility::RayCaster).
// Samples are bucketed in a grid so a view touches only the cells its
// frustum and range can reach; a view's rays are cast together in the
// bucket order (coherent, spatially ordered targets); SeeAll splits views
// over threads. The grid is an octree over the samples in Morton order
// (leaves of <= 32 samples with tight boxes; a leaf whose samples share a
// normal is skipped whole when the camera is behind its plane). Memory
// ~60 bytes a sample; a view costs the nodes its frustum reaches plus one
// ray per sample passing the other tests.
//
// Ownership: holds pointers to the caster and samples given to Create,
// which must outlive it. Thread safety: See and SeeAll are const and may be
// called concurrently.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/viewpoints/camera.h"
#include "core/visibility/camera_frame.h"
#include "core/visibility/ray_caster.h"
#include "core/visibility/surface_sample.h"

namespace vantage::visibility {

struct Observation {
  int32_t sample = 0;
  float incidence_rad = 0;  // normal vs direction to the camera
  float distance_m = 0;
};

struct ViewVisibilityParams {
  double min_distance_m = 0.5;
  double max_distance_m = 100.0;
  // The visual-angle constraint; coverage counts use a tighter angle
  // (75 deg) on the observations.
  double max_incidence_rad = 1.5533430342749532;  // 89 deg
  double image_margin_px = 0;
  // 0: std::thread::hardware_concurrency().
  int threads = 0;
  // Segment ends are shortened by this much so a sample on the surface can
  // see (RayCaster::Clear's eps).
  double ray_eps_m = 1e-3;
};

struct VisibilityStats {
  int64_t views = 0;
  int64_t rays = 0;  // occlusion rays cast
  double seconds = 0;
};

class ViewVisibility {
 public:
  // InvalidArgument for bad params (non-positive or inverted range, NaN) or
  // a sample with a non-finite position or a non-unit normal.
  static absl::StatusOr<std::unique_ptr<ViewVisibility>> Create(
      const RayCaster& model, std::span<const SurfaceSample> samples,
      const viewpoints::CameraModel& camera,
      const ViewVisibilityParams& params);
  ~ViewVisibility();

  // The samples `pose` sees, ascending sample index. Every sample counts,
  // whatever its state (callers filter by state). A non-finite pose sees
  // nothing. Cost: the grid cells the frustum reaches plus one ray per
  // sample passing the range, facing and image tests.
  std::vector<Observation> See(const ViewPose& pose) const;

  // The targets of the occlusion rays See(pose) casts from pose.position,
  // in the order it casts them (the samples that pass range, facing and
  // image tests, in grid order). For benches that cast the same rays
  // through a raw Embree loop, and for tests of the culling.
  std::vector<Eigen::Vector3d> RayTargets(const ViewPose& pose) const;

  // See() for every pose, threads split by view; Cancelled.
  absl::StatusOr<std::vector<std::vector<Observation>>> SeeAll(
      std::span<const ViewPose> poses, const CancelToken& cancel,
      ProgressSink& progress, VisibilityStats* stats = nullptr) const;

  const ViewVisibilityParams& params() const;
  const viewpoints::CameraModel& camera() const;

 private:
  struct Impl;
  explicit ViewVisibility(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::visibility
