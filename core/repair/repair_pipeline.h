#pragma once

// The `repair` pipeline of paper 000 ("Efficient UAV flight planning for
// LoD2 city model improvement"), stages 2.1-2.5: find where the city model
// disagrees with its LiDAR, plan local nadir camera networks over those
// regions only, densify them by the visibility test, route one UAV through
// all viewpoints and make every leg clear of the inflated scene.
//
// Plain inputs, a progress sink and a cancel token in; plain results out.
// Coordinates stay in the scene CRS (city model and point cloud must share
// it), metres.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/detect/error_detection.h"
#include "core/detect/roi_clustering.h"
#include "core/geometry/point_cloud.h"
#include "core/io/cityjson_reader.h"
#include "core/mission/fleet_missions.h"
#include "core/mission/mission.h"
#include "core/repair/scene_surface.h"
#include "core/routing/obstacle_avoidance.h"
#include "core/routing/route_planner.h"
#include "core/viewpoints/densify.h"
#include "core/viewpoints/inclined_roofs.h"
#include "core/viewpoints/nadir_network.h"
#include "core/visibility/ray_caster.h"

namespace vantage::repair {

// District scale (docs/district.md): the job split into tile sub-jobs that
// any replica runs. Tiles are squares of a grid aligned to the scene CRS's
// origin; a cluster of ROIs belongs to the tile containing the centre of
// its plan box, and a tile's sub-job sees the point cloud within its
// clusters' boxes grown by tile_margin_m.
struct TilingParams {
  double tile_size_m = 0;  // 0: the whole job in one process
  double tile_margin_m = 60;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("tile_size_m", tile_size_m,
             {.unit = "m",
              .min = 0,
              .max = 100000,
              .help = "district jobs: tile side of the sub-jobs any replica "
                      "runs (0: one process)"});
    v.Double("tile_margin_m", tile_margin_m,
             {.unit = "m",
              .min = 10,
              .max = 5000,
              .help = "district jobs: point cloud a tile sees around its "
                      "clusters' boxes"});
  }
};

struct RepairParams {
  detect::DetectionParams detection;
  detect::ClusterParams clustering;
  viewpoints::CameraModel camera;
  viewpoints::NadirNetworkParams network;
  viewpoints::InclinedRoofParams inclined;
  visibility::VisibilityParams visibility;
  viewpoints::DensifyParams densify;
  // Surface points per m^2 resampled on the scene mesh for the visibility
  // test.
  double surface_density = 4.0;
  // Scene surface (its method, raster and Poisson options), and the safety
  // distance by which it is dilated for collision checks, metres.
  SurfaceParams surface;
  double safety_distance_m = 5.0;
  // A viewpoint is flyable only if a ray this long straight up from it
  // misses the inflated scene (nothing may hang over the drone), metres.
  double clearance_ray_m = 500.0;
  // Routing (sec. 2.4), for one drone or a fleet: the one path of
  // core/mission/fleet_missions.h. routing.seed seeds every random choice
  // of the job (surface resampling, the route solver, RRT*).
  routing::RoutingParams routing;
  routing::FlightParams flight;
  routing::DeconflictionParams deconfliction;
  routing::GaOptions ga;
  routing::DetourParams detour;
  // How colliding legs are replaced: the paper's three-direction ray scan
  // or OMPL RRT* paths (budget per leg, seconds).
  enum class DetourMethod { kRayScan, kOmpl };
  DetourMethod detour_method = DetourMethod::kRayScan;
  double ompl_time_budget_s = 2.0;
  TilingParams tiling;

  // The parameters of a `repair` job, in the order DescribeJobTypes lists
  // them. Cross-field rules in CheckCrossFields.
  template <typename V>
  void VisitParams(V& v) {
    detection.VisitParams(v);
    clustering.VisitParams(v);
    network.VisitParams(v);
    camera.VisitParams(v);
    inclined.VisitParams(v);
    densify.VisitParams(v);
    v.Double("surface_density", surface_density,
             {.unit = "1/m2",
              .min = 0.1,
              .max = 100,
              .help = "surface samples per m^2 for the visibility test"});
    surface.VisitParams(v);
    v.Double("safety_distance_m", safety_distance_m,
             {.unit = "m",
              .min = 0.5,
              .max = 49,
              .help = "dilation of the scene surface for collision checks"});
    v.Double("clearance_ray_m", clearance_ray_m,
             {.unit = "m",
              .min = 1,
              .max = 10000,
              .help = "a viewpoint must have this much free sky above it"});
    routing.VisitParams(v);
    flight.VisitParams(v);
    deconfliction.VisitParams(v);
    ga.VisitParams(v);
    visibility.VisitParams(v);
    params::VisitEnum(v, "detour_method", detour_method, kDetourChoices,
                      {.help = "obstacle avoidance: rayscan (paper 000 sec. "
                               "2.5) or ompl (RRT*)"});
    v.Double("ompl_time_budget_s", ompl_time_budget_s,
             {.unit = "s",
              .min = 0.05,
              .max = 600,
              .help = "RRT* budget per colliding leg"});
    detour.VisitParams(v);
    tiling.VisitParams(v);
  }
  void CheckCrossFields(params::ValidateVisitor& v) const;
  absl::Status Validate() const { return params::ValidateParams(*this); }

  static constexpr params::Choice<DetourMethod> kDetourChoices[] = {
      {"rayscan", DetourMethod::kRayScan}, {"ompl", DetourMethod::kOmpl}};
};

// Paper 000 Table 1, one row per cluster, of the network that is flown:
// viewpoints that cannot be flown to are already dropped.
struct ClusterRow {
  int cluster = 0;
  std::vector<int> rois;
  double relative_height_m = 0;  // above top_m
  double flying_height_m = 0;
  double top_m = 0;  // highest modelled roof or non-ground LiDAR return
  double overlap = 0;
  double gsd_m = 0;  // on the lowest roof
  bool gsd_met = true;
  int viewpoints = 0;
  int unsafe_viewpoints_removed = 0;
  int kept_for_inclined_roofs = 0;
  int eligible_points = 0;
  int seen_points = 0;
  double visibility_rate = 0;
  std::vector<viewpoints::DensifyStep> steps;
};

struct RepairResult {
  detect::DetectionResult detection;
  std::vector<detect::RoiCluster> clusters;
  std::vector<ClusterRow> table;
  std::vector<viewpoints::Viewpoint> viewpoints;  // in flying order
  int unsafe_viewpoints_removed = 0;
  // The fleet's routes, missions, timing and separation (one drone by
  // default).
  mission::FleetMissions fleet;
  double flight_length_m = 0;  // all drones, climbs and detours included
  // Seconds per stage, in order: detect, cluster, surface, viewpoints,
  // route, avoid.
  std::vector<std::pair<std::string, double>> stage_seconds;
};

// The stages of RunRepair, for a job that splits them across processes
// (docs/district.md): RunRepair is DetectAndCluster, BuildSceneSurface,
// PlanClusterViewpoints over every cluster and RouteViewpoints.

// 2.1: fills res->detection, res->clusters and their stage_seconds
// ("detect", "cluster"); the "rois" intermediate result. Errors as RunRepair.
absl::Status DetectAndCluster(const io::CityModel& model,
                              const geometry::PointCloud& cloud,
                              const std::string& crs,
                              const RepairParams& params,
                              const CancelToken& cancel, ProgressSink& progress,
                              RepairResult* res);

// 2.2-2.3 for the clusters `which` (indices into `clusters`, in the order
// given): Table 1 rows and viewpoints (cluster by cluster, in that order).
// `surface` and the ray casters are of `cloud` (scene and dilated mesh);
// `cloud` may be a crop of the district as long as it covers every
// cluster's box grown by a baseline and the safety distance (the networks,
// their visibility rays and clearance checks stay inside it). The surface
// samples are drawn over the whole `surface.scene` from routing.seed, so a
// crop draws other (equally dense) samples than the full scene.
// InvalidArgument for an index out of range; Cancelled.
struct ViewpointPlan {
  std::vector<ClusterRow> table;
  std::vector<viewpoints::Viewpoint> viewpoints;
  int unsafe_viewpoints_removed = 0;
};
absl::StatusOr<ViewpointPlan> PlanClusterViewpoints(
    const geometry::PointCloud& cloud, const SceneSurface& surface,
    const visibility::RayCaster& scene_rc,
    const visibility::RayCaster& dilated_rc,
    const detect::DetectionResult& detection,
    const std::vector<detect::RoiCluster>& clusters,
    const std::vector<int>& which, const RepairParams& params,
    const CancelToken& cancel, ProgressSink& progress);

// 2.4-2.5: the fleet's missions through `vps` (source_index = index into
// `vps`) clear of `dilated_rc` (the whole district's obstacle surface);
// homes on open ground of `cloud` near the first viewpoint. Errors as
// mission::PlanFleetMissions; InvalidArgument for a geographic CRS.
absl::StatusOr<mission::FleetMissions> RouteViewpoints(
    const geometry::PointCloud& cloud, const visibility::RayCaster& dilated_rc,
    const std::string& crs, const std::vector<viewpoints::Viewpoint>& vps,
    const RepairParams& params, const CancelToken& cancel,
    ProgressSink& progress);

// The survey viewpoints of `fleet` in flying order (drone by drone, sortie
// by sortie): vps[source_index] of every survey waypoint. Waypoints without
// a source (climbs, detours) are skipped; an out-of-range index is skipped.
std::vector<viewpoints::Viewpoint> ViewpointsInFlyingOrder(
    const mission::FleetMissions& fleet,
    const std::vector<viewpoints::Viewpoint>& vps);

// InvalidArgument for bad params or inputs (no buildings, an empty cloud);
// FailedPrecondition when no error is found (nothing to fly); Cancelled.
// Intermediate results: "rois" (GeoJSON) after detection, "viewpoints"
// (JSON) after the viewpoint stage.
absl::StatusOr<RepairResult> RunRepair(const io::CityModel& model,
                                       const geometry::PointCloud& cloud,
                                       const std::string& crs,
                                       const RepairParams& params,
                                       const CancelToken& cancel,
                                       ProgressSink& progress);

}  // namespace vantage::repair
