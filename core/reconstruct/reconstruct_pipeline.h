#pragma once

// The `reconstruct` pipeline (issue 9): the fewest oblique and nadir views
// that make a complete, precise photogrammetric model of a coarse target
// (papers 002 "model-based multi-UAV path planning", 003 "model-based
// viewpoint planning and filtering", 001 "3D path planning for complete
// photogrammetric reconstruction"), flown by one or several drones.
//
// Stages, each reporting progress, honouring cancel and ending with an
// event: samples (Poisson disk, 001/002) -> candidates (002 sec. 2.1, 003
// sec. 3.2) -> filters + visibility (003 sec. 2.3-2.5) -> [prior flight
// completeness, 001 sec. 2.1] -> CELF selection with refinement (002 eq.
// 1-2, 4) -> precision views (002 sec. 2.2) -> redundancy filter (003 sec.
// 2.4) -> supplement (003 sec. 3.3) -> conventional baselines scored alike
// -> fleet routing around the model inflated by the clearance (002 sec.
// 2.3, core/mission/fleet_missions.h).
//
// Plain inputs, a progress sink and a cancel token in; plain results out.
// Frame: the target's CRS (projected, metres: the caller converts a
// geographic scene to its planning frame first).

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/common/progress.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/geodesy.h"
#include "core/io/camera_poses.h"
#include "core/mission/fleet_missions.h"
#include "core/reconstruct/target_mesh.h"
#include "core/viewpoints/camera.h"
#include "core/viewpoints/candidates.h"
#include "core/viewpoints/completeness.h"
#include "core/viewpoints/conventional_patterns.h"
#include "core/viewpoints/coverage_rules.h"
#include "core/viewpoints/view_selection.h"
#include "core/visibility/surface_sample.h"

namespace vantage::reconstruct {

struct ReconstructParams {
  viewpoints::CameraModel camera;
  double gsd_m = 0.01;
  // A view counts for samples up to this factor beyond the GSD distance
  // (an oblique image's far side has a coarser GSD than its centre).
  double gsd_tolerance = 1.25;
  // Poisson-disk spacing of the surface samples (001/002: about the GSD;
  // coarser keeps big targets tractable); it grows, with a note, when the
  // surface would need more than max_samples.
  double sample_spacing_m = 0.5;
  int max_samples = 400000;
  int min_views = 3;
  double target_coverage = 0.95;
  double max_incidence_rad = 75.0 * params::kDegToRad;
  double incidence_filter_rad = 60.0 * params::kDegToRad;
  // 003 sec. 2.5 drops a view when more than 20 % of what it sees is
  // beyond 60 deg: for one statue. Around buildings every oblique view of a
  // wall sees the neighbouring roof at grazing angles, and 20 % drops about
  // 70 % of the candidates: coverage 48-95 % on the test scenes instead of
  // 96-100 % at 50 % (docs/reconstruct.md, bench/reconstruct_bench.cc).
  double incidence_filter_share = 0.5;
  double min_parallax_rad = 15.0 * params::kDegToRad;
  double min_baseline_m = 1.0;
  double safety_altitude_m = 10.0;
  double clearance_m = 5.0;
  double gimbal_pitch_min_rad = -90.0 * params::kDegToRad;
  double gimbal_pitch_max_rad = 0.0;
  double sigma_px = 0.5;
  // Semi-major axis bound of 002 sec. 2.2, in multiples of the GSD.
  double precision_threshold_gsd = 3.0;
  // Anchors of the normal candidates at most one per this spacing; 0: a
  // ninth of the image footprint's short side at the GSD distance.
  double anchor_spacing_m = 0.0;
  double candidate_tilt_rad = 30.0 * params::kDegToRad;
  int hemisphere_rings = 4;
  int hemisphere_sectors = 16;
  double redundancy_overlap = 0.66;
  int max_views = 5000;
  bool include_ground = false;
  bool compare_baselines = true;
  // Prior flight (001 sec. 2.1).
  double hole_threshold = 0.05;
  double curvature_threshold = 0.5;
  double prior_max_distance_m = 1.0;
  // The inflated model for routing (inflated_model.h).
  double obstacle_cell_m = 0.5;
  // Routing (002 sec. 2.3): the one path of core/mission/fleet_missions.h.
  routing::RoutingParams routing;
  routing::FlightParams flight;
  routing::DeconflictionParams deconfliction;
  routing::GaOptions ga;
  routing::DetourParams detour;

  // The GSD-bound camera-to-surface distance d_g (002 sec. 2.1).
  double ViewDistanceM() const { return camera.MaxHeightForGsd(gsd_m); }

  template <typename V>
  void VisitParams(V& v) {
    constexpr double kDeg = params::kDegToRad;
    v.Double("gsd_m", gsd_m,
             {.unit = "m",
              .min = 0.001,
              .max = 1,
              .help = "target ground sampling distance on the surface"});
    v.Double("gsd_tolerance", gsd_tolerance,
             {.min = 1,
              .max = 3,
              .help = "a view counts for samples up to this many times the "
                      "GSD distance away"});
    camera.VisitParams(v);
    v.Double("sample_spacing_m", sample_spacing_m,
             {.unit = "m",
              .min = 0.01,
              .max = 20,
              .help = "Poisson-disk spacing of the surface samples"});
    v.Int("max_samples", max_samples,
          {.min = 1000,
           .max = 5000000,
           .help = "surface samples at most (the spacing grows beyond)"});
    v.Int("min_views", min_views,
          {.min = 1, .max = 20, .help = "views each sample needs"});
    v.Double("target_coverage", target_coverage,
             {.min = 0.01,
              .max = 1,
              .help = "share of the reachable surface to cover (002 eq. 1)"});
    v.Double("max_incidence_deg", max_incidence_rad,
             {.unit = "deg",
              .scale = kDeg,
              .min = 10,
              .max = 89,
              .help = "a view counts for a sample within this incidence"});
    v.Double("incidence_filter_deg", incidence_filter_rad,
             {.unit = "deg",
              .scale = kDeg,
              .min = 10,
              .max = 89,
              .help = "003 sec. 2.5: incidence beyond which a seen sample "
                      "counts against a view"});
    v.Double("incidence_filter_share", incidence_filter_share,
             {.min = 0,
              .max = 1,
              .help = "003 sec. 2.5: drop a view with more of its samples "
                      "beyond incidence_filter_deg"});
    v.Double("min_parallax_deg", min_parallax_rad,
             {.unit = "deg",
              .scale = kDeg,
              .min = 0,
              .max = 60,
              .help = "parallax between views counted for one sample (001)"});
    v.Double("min_baseline_m", min_baseline_m,
             {.unit = "m",
              .min = 0,
              .max = 100,
              .help = "distance between any two planned views (001)"});
    v.Double("safety_altitude_m", safety_altitude_m,
             {.unit = "m",
              .min = 0,
              .max = 500,
              .help = "lowest camera height above the target's ground"});
    v.Double("clearance_m", clearance_m,
             {.unit = "m",
              .min = 0.5,
              .max = 100,
              .help = "distance every view and leg keeps from the model"});
    v.Double("gimbal_pitch_min_deg", gimbal_pitch_min_rad,
             {.unit = "deg",
              .scale = kDeg,
              .min = -90,
              .max = 30,
              .help = "lowest gimbal pitch (-90 = nadir)"});
    v.Double("gimbal_pitch_max_deg", gimbal_pitch_max_rad,
             {.unit = "deg",
              .scale = kDeg,
              .min = -90,
              .max = 30,
              .help = "highest gimbal pitch (0 = horizontal)"});
    v.Double("sigma_px", sigma_px,
             {.unit = "px",
              .min = 0.01,
              .max = 10,
              .help = "image measurement standard deviation (002 eq. 3)"});
    v.Double("precision_threshold_gsd", precision_threshold_gsd,
             {.min = 0.1,
              .max = 100,
              .help = "semi-major axis bound of the 95 % error ellipsoid, in "
                      "GSDs (002 sec. 2.2)"});
    v.Double(
        "anchor_spacing_m", anchor_spacing_m,
        {.unit = "m",
         .min = 0,
         .max = 100,
         .help = "spacing of candidate anchors (0: a ninth of the footprint)"});
    v.Double("candidate_tilt_deg", candidate_tilt_rad,
             {.unit = "deg",
              .scale = kDeg,
              .min = 0,
              .max = 40,
              .help = "tilt of the oblique candidates off the normal (002 "
                      "Fig. 3, theta_p <= 40 deg)"});
    v.Int("hemisphere_rings", hemisphere_rings,
          {.min = 0,
           .max = 20,
           .help = "latitude rings of the hemisphere candidates (003 sec. "
                   "3.2; 0: none)"});
    v.Int("hemisphere_sectors", hemisphere_sectors,
          {.min = 3, .max = 90, .help = "longitude sectors of the hemisphere"});
    v.Double("redundancy_overlap", redundancy_overlap,
             {.min = 0.1,
              .max = 1,
              .help = "003 sec. 2.4: a view whose samples others see this "
                      "much is redundant"});
    v.Int("max_views", max_views,
          {.min = 1, .max = 100000, .help = "views planned at most"});
    v.Bool("include_ground", include_ground,
           {.help = "sample the model's ground surfaces too"});
    v.Bool("compare_baselines", compare_baselines,
           {.help = "plan and score the conventional patterns alike"});
    v.Double("hole_threshold", hole_threshold,
             {.min = 0,
              .max = 1,
              .help = "prior flight: hole index share below which a sample "
                      "is incomplete (001 eq. 1)"});
    v.Double("curvature_threshold", curvature_threshold,
             {.min = 0,
              .max = 1,
              .help = "prior flight: curvature index share above which a "
                      "region is vegetation (001 eq. 2)"});
    v.Double("prior_max_distance_m", prior_max_distance_m,
             {.unit = "m",
              .min = 0.01,
              .max = 20,
              .help = "prior flight: a point farther from a sample does not "
                      "count for it"});
    v.Double("obstacle_cell_m", obstacle_cell_m,
             {.unit = "m",
              .min = 0.1,
              .max = 10,
              .help = "voxel of the inflated model legs avoid"});
    routing.VisitParams(v);
    flight.VisitParams(v);
    deconfliction.VisitParams(v);
    ga.VisitParams(v);
    detour.VisitParams(v);
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    routing.CheckCrossFields(v);
    ga.CheckCrossFields(v);
    if (gimbal_pitch_min_rad > gimbal_pitch_max_rad) {
      v.Fail("gimbal_pitch_min_deg", "must not exceed gimbal_pitch_max_deg");
    }
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

// What a prior flight brings (001): its dense-matching cloud and cameras,
// both in the target's CRS.
struct PriorFlight {
  std::vector<Eigen::Vector3d> dim_points;
  std::vector<io::CameraPoseRecord> cameras;
};

struct ReconstructRequest {
  const TargetMesh* target = nullptr;  // not owned
  std::optional<PriorFlight> prior;
  ReconstructParams params;
  // The planning CRS and its conversions (fleet_missions.h); null for a
  // LOCAL scene. Not owned.
  std::string crs;
  const geo::CrsTransformer* to_wgs84 = nullptr;
  const geo::HeightConverter* heights = nullptr;
  const geo::GridNorth* grid_north = nullptr;
};

// One network's row of the comparison table (ours and each baseline).
struct NetworkRow {
  std::string name;  // "ours", "nadir_grid", "oblique_five", "orbit_rings"
  int images = 0;
  viewpoints::NetworkScore score;
  double path_length_m = 0;  // flown by the fleet, climbs and detours incl.
  double flight_time_s = 0;  // makespan
  std::string description;
};

struct ReconstructResult {
  std::vector<visibility::SurfaceSample> samples;  // with their states
  double sample_spacing_m = 0;
  int target_samples = 0;
  int downward_samples = 0;
  int unreachable_samples = 0;
  int complete_samples = 0;  // complete in the prior flight
  std::optional<viewpoints::CompletenessResult> completeness;
  viewpoints::FilterStats filters;
  int candidates = 0;                          // generated
  std::vector<viewpoints::PlannedView> views;  // flown, in selection order
  std::vector<visibility::ViewPose> prior_views;
  viewpoints::SelectionStats selection;
  NetworkRow ours;
  std::vector<NetworkRow> baselines;
  mission::FleetMissions fleet;
  int64_t obstacle_triangles = 0;
  int64_t rays = 0;
  std::vector<std::pair<std::string, double>> stage_seconds;
  std::vector<std::string> notes;
};

// InvalidArgument for bad params or an empty target; FailedPrecondition
// when nothing can be seen under the constraints; Cancelled.
absl::StatusOr<ReconstructResult> RunReconstruct(
    const ReconstructRequest& request, const CancelToken& cancel,
    ProgressSink& progress);

}  // namespace vantage::reconstruct
