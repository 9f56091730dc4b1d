#pragma once

// An independent checker of planned views (issue 9 acceptance: "every
// selected view obeys every constraint, checked by a test helper that
// shares no code with the planner"). Owned by the candidates part.
//
// Everything here is written from scratch in view_oracle.cc: its own
// Moeller-Trumbore segment-triangle test over its own uniform grid of the
// triangles (3D DDA), its own pinhole frustum built from heading and pitch,
// its own point-triangle distance (by projection and edge distances, not
// Voronoi regions). It includes no core/visibility or core/viewpoints code;
// the only shared types are plain data (geometry::TriangleMesh,
// visibility::SurfaceSample / ViewPose and viewpoints::CameraModel fields,
// copied by OraclePoseOf / OracleCameraOf, whose methods it never calls).
//
// Conventions it checks against (stated in camera_frame.h, re-derived
// here): world x east, y north, z up, metres; heading clockwise from north;
// pitch 0 horizontal, -pi/2 nadir; roll 0, so the image's x axis is
// horizontal to the right of the heading and, at nadir, the image's top
// points along the heading.
//
// Cost: building a ViewOracle is O(triangles); a segment test walks the
// grid cells the segment crosses (~5k triangles, 300 views x 300 samples:
// well under a second). Thread safety: a built ViewOracle is immutable and
// its const methods may be called concurrently.

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/viewpoints/camera.h"
#include "core/visibility/camera_frame.h"
#include "core/visibility/surface_sample.h"

namespace vantage::testing {

// A 5-DOF pose as plain numbers (scene CRS, metres, radians).
struct OraclePose {
  double x = 0, y = 0, z = 0;
  double heading_rad = 0;  // clockwise from north
  double pitch_rad = -1.5707963267948966;
};

// A pinhole camera as plain numbers.
struct OracleCamera {
  double focal_m = 8.8e-3;
  double pixel_m = 2.41e-6;
  int width_px = 5472;
  int height_px = 3648;
};

// Field copies (no planner code runs).
inline OraclePose OraclePoseOf(const visibility::ViewPose& p) {
  return {p.position.x(), p.position.y(), p.position.z(), p.heading_rad,
          p.pitch_rad};
}
inline OracleCamera OracleCameraOf(const viewpoints::CameraModel& c) {
  return {c.focal_length_m, c.pixel_size_m, c.width_px, c.height_px};
}
std::vector<OraclePose> OraclePosesOf(
    std::span<const visibility::ViewPose> poses);

// What "a view sees a sample" means for the oracle (002 sec. 2.1, 003
// sec. 2.3): in front of the camera and inside the image shrunk by
// margin_px, at a distance within [min_distance_m, max_distance_m], the
// angle between the sample's normal and the direction to the camera at
// most max_incidence_rad, and the segment camera-sample (its ends
// shortened by eps_m) crossing no triangle.
struct OracleSeeParams {
  double max_incidence_rad = 1.5533430342749532;  // 89 deg
  double min_distance_m = 0.0;
  double max_distance_m = 1e9;
  double margin_px = 0;
  double eps_m = 1e-3;
};

// The constraints every planned view must obey (001 sec. 2.2 constraints
// 1-6, 003 sec. 2.4-2.5). A check is off when its field says so.
struct OracleLimits {
  double ground_z = 0;
  double safety_altitude_m = 10.0;  // z - ground_z >= this
  double clearance_m = 5.0;         // distance to every triangle >= this
  double pitch_min_rad = -1.5707963267948966;
  double pitch_max_rad = 0.0;
  // 003 sec. 2.5: at most incidence_max_share of the samples the view sees
  // (by `see`) beyond incidence_limit_rad; off when no samples are given.
  double incidence_limit_rad = 1.0471975511965976;  // 60 deg
  double incidence_max_share = 0.2;
  // A view must see at least one of the given samples (off when none are
  // given).
  bool require_something_seen = true;
  // 001 constraint 3: no other view nearer than this; 0: off.
  double min_baseline_m = 0;
  OracleSeeParams see;
};

// A point with its outward unit normal.
struct OraclePoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};
std::vector<OraclePoint> OraclePointsOf(
    std::span<const visibility::SurfaceSample> samples);

struct OracleCoverageResult {
  std::vector<int> views_per_sample;  // how many views see each sample
  int covered = 0;                    // samples with >= min_views
  double share = 0;                   // covered / samples (0 when none)
};

class ViewOracle {
 public:
  // Copies the mesh (vertices and triangles; out-of-range indices and
  // degenerate triangles are skipped) and grids it.
  explicit ViewOracle(const geometry::TriangleMesh& mesh);

  // True when the open segment a-b (ends shortened by eps_m) crosses no
  // triangle (Moeller-Trumbore, doubles).
  bool SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    double eps_m = 1e-3) const;
  // Distance from p to the nearest triangle, when at most max_distance_m;
  // nullopt beyond (or for an empty mesh).
  std::optional<double> DistanceToMesh(const Eigen::Vector3d& p,
                                       double max_distance_m) const;
  // The image coordinates (pixels from the principal point, x right, y
  // up) of p, or nullopt when p is not in front of the camera.
  static std::optional<Eigen::Vector2d> Project(const OraclePose& pose,
                                                const OracleCamera& camera,
                                                const Eigen::Vector3d& p);
  // The angle between the sample's normal and the direction to the camera.
  static double Incidence(const OraclePose& pose, const OraclePoint& sample);

  bool Sees(const OraclePose& pose, const OracleCamera& camera,
            const OraclePoint& sample, const OracleSeeParams& see) const;

  // The constraints `view` breaks, one readable string each ("z 3.2 m
  // above ground < safety altitude 10 m", ...); empty when it obeys all.
  // `samples`: the samples the incidence and something-seen rules count
  // (pass the target samples; may be empty). `others`: the other views
  // for the baseline rule (exclude `view` itself). A view inside the
  // model (a closed, outward-wound mesh: most axis rays from it first hit
  // a triangle from behind) breaks the clearance whatever its distance.
  std::vector<std::string> Violations(const OraclePose& view,
                                      const OracleCamera& camera,
                                      std::span<const OraclePoint> samples,
                                      std::span<const OraclePose> others,
                                      const OracleLimits& limits) const;
  // 001 sec. 2.2 constraints 1, 2 and 5 for the sample a view was placed
  // for: within max_distance_m (the GSD bound d_g), the ray within
  // max_angle_rad of its normal (theta_p) and, when require_seen, seen by
  // `see` (in the image and unoccluded).
  std::vector<std::string> AnchorViolations(
      const OraclePose& view, const OracleCamera& camera,
      const OraclePoint& anchor, double max_distance_m, double max_angle_rad,
      bool require_seen, const OracleSeeParams& see) const;
  // True when p lies inside the closed, outward-wound mesh (see
  // Violations): at least 4 of the 6 axis rays from p first hit a
  // triangle's back.
  bool Inside(const Eigen::Vector3d& p) const;

  // Per sample, how many of `views` see it (brute force over views x
  // samples, each with its own ray test).
  OracleCoverageResult Coverage(std::span<const OraclePoint> samples,
                                std::span<const OraclePose> views,
                                const OracleCamera& camera, int min_views,
                                const OracleSeeParams& see) const;

  size_t triangle_count() const { return tri_.size(); }

 private:
  struct Tri {
    Eigen::Vector3d a, b, c;
  };
  // Cells of the uniform grid a segment's part inside `lo_`-`hi_` crosses.
  template <typename F>
  bool WalkSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   F&& visit_cell) const;
  // The nearest triangle the ray o + t d, t in (0, t_max], hits: its
  // index, or -1.
  int FirstHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
               double* t_hit) const;
  int64_t CellIndex(int i, int j, int k) const {
    return (static_cast<int64_t>(k) * dims_[1] + j) * dims_[0] + i;
  }

  std::vector<Tri> tri_;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d hi_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d cell_ = Eigen::Vector3d::Ones();
  int dims_[3] = {1, 1, 1};
  std::vector<int64_t> cell_start_;  // CSR over cells, size cells + 1
  std::vector<int32_t> cell_tris_;
};

// One-off forms (build a ViewOracle per call: use the class for many
// queries on one mesh).
bool OracleSees(const geometry::TriangleMesh& mesh, const OraclePose& pose,
                const OracleCamera& camera, const OraclePoint& sample,
                double max_incidence_rad, double max_distance_m);
std::vector<std::string> OracleViolations(const geometry::TriangleMesh& mesh,
                                          const OraclePose& view,
                                          const OracleCamera& camera,
                                          std::span<const OraclePoint> samples,
                                          std::span<const OraclePose> others,
                                          const OracleLimits& limits);
// 002 eq. 1 / issue 9 acceptance: views within 75 deg incidence.
OracleCoverageResult OracleCoverage(
    const geometry::TriangleMesh& mesh, std::span<const OraclePoint> samples,
    std::span<const OraclePose> views, const OracleCamera& camera,
    int min_views,
    double max_incidence_rad = 1.3089969389957472,  // 75 deg
    double max_distance_m = 1e9);

}  // namespace vantage::testing
