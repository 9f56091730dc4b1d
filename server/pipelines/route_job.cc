#include "server/pipelines/route_job.h"

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/geodesy.h"
#include "core/geo/planning_frame.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/io/obj_reader.h"
#include "core/io/waypoints_io.h"
#include "core/mission/fleet_missions.h"
#include "core/mission/formats/import.h"
#include "core/mission/mission_io.h"
#include "core/pcl_adapter/pcl_io.h"
#include "core/repair/obstacle_scene.h"
#include "server/convert.h"
#include "server/pipelines/fleet_output.h"

namespace vantage::server {

namespace {

constexpr size_t kWaypointsRole = 0;
constexpr size_t kObstaclesRole = 1;

// Points of the obstacle scene in its own CRS, and how to fill raster gaps.
absl::StatusOr<std::vector<Eigen::Vector3d>> ObstaclePoints(
    const storage::SceneRecord& scene, const std::string& path, double cell_m,
    repair::GapFill* fill) {
  switch (scene.kind) {
    case storage::SceneKind::kPointCloud: {
      *fill = repair::GapFill::kHighest;
      ASSIGN_OR_RETURN(
          const geometry::PointCloud cloud,
          scene.format == "las" || scene.format == "laz"
              ? io::ReadLasFile(path)
              : pcl_adapter::ReadPointCloudFile(path, scene.format));
      return cloud.points;
    }
    case storage::SceneKind::kCityModel: {
      *fill = repair::GapFill::kLowest;
      ASSIGN_OR_RETURN(const io::CityModel model, io::ReadCityJsonFile(path));
      std::vector<Eigen::Vector3d> out;
      for (const auto& b : model.buildings) {
        ASSIGN_OR_RETURN(const auto pts,
                         repair::SampleMeshSurface(b.mesh, cell_m / 2));
        out.insert(out.end(), pts.begin(), pts.end());
      }
      return out;
    }
    case storage::SceneKind::kMesh: {
      *fill = repair::GapFill::kLowest;
      ASSIGN_OR_RETURN(const io::ObjMesh mesh, io::ReadObjFile(path));
      return repair::SampleMeshSurface(mesh.mesh, cell_m / 2);
    }
    case storage::SceneKind::kWaypoints:
    case storage::SceneKind::kCameras:
      break;
  }
  return absl::FailedPreconditionError(StrCat(
      "a ", SceneKindName(scene.kind), " scene cannot be an obstacle scene"));
}

absl::StatusOr<JobOutput> RunRoute(const JobInput& input,
                                   const mission::FleetRouteParams& options,
                                   const CancelToken& cancel,
                                   ProgressSink& progress) {
  progress.Report("load", 0.0, "reading waypoints");
  const storage::SceneRecord& scene = input.scenes[kWaypointsRole];
  ASSIGN_OR_RETURN(const io::WaypointFormat format,
                   io::ParseWaypointFormat(scene.format));
  // Every waypoint format, mission files (qgc-plan, ...) included.
  ASSIGN_OR_RETURN(io::WaypointFile file,
                   mission::formats::ReadSceneWaypointsFile(
                       input.payload_paths[kWaypointsRole], format));
  const std::vector<io::Waypoint> waypoints = std::move(file.waypoints);
  progress.Report("load", 1.0, StrCat(waypoints.size(), " waypoints"));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  std::vector<Eigen::Vector3d> positions;
  for (const auto& w : waypoints) positions.push_back(w.position);
  ASSIGN_OR_RETURN(const geo::PlanningFrame frame,
                   geo::PlanningFrameFor(scene.crs, positions));
  mission::FleetMissionRequest req;
  req.routing = options.routing;
  req.flight = options.flight;
  req.deconfliction = options.deconfliction;
  for (auto& t : req.routing.takeoff) {
    ASSIGN_OR_RETURN(t, frame.ToPlanning(t));
  }
  for (size_t i = 0; i < waypoints.size(); ++i) {
    mission::FleetStop s;
    ASSIGN_OR_RETURN(s.position, frame.ToPlanning(waypoints[i].position));
    s.heading_rad = waypoints[i].heading_rad;
    s.gimbal_pitch_rad = waypoints[i].gimbal_pitch_rad;
    s.source_index = static_cast<int>(i);
    req.stops.push_back(s);
  }

  std::optional<repair::ObstacleScene> obstacles;
  if (input.scenes.size() > kObstaclesRole) {
    const storage::SceneRecord& os = input.scenes[kObstaclesRole];
    progress.Report("obstacles", 0.0,
                    StrCat("reading the obstacle scene ", os.id));
    repair::GapFill fill = repair::GapFill::kHighest;
    ASSIGN_OR_RETURN(std::vector<Eigen::Vector3d> pts,
                     ObstaclePoints(os, input.payload_paths[kObstaclesRole],
                                    options.obstacle_cell_m, &fill));
    ASSIGN_OR_RETURN(const auto to_planning,
                     geo::CrsTransformer::Horizontal(os.crs, frame.crs));
    for (size_t i = 0; i < pts.size(); ++i) {
      if ((i & 0xFFFF) == 0 && cancel.IsCancelled())
        return absl::CancelledError("cancelled");
      ASSIGN_OR_RETURN(pts[i], to_planning->Transform(pts[i]));
    }
    repair::ObstacleSceneParams op;
    op.safety_distance_m = options.safety_distance_m;
    op.cell_m = options.obstacle_cell_m;
    ASSIGN_OR_RETURN(obstacles,
                     repair::BuildObstacleScene(pts, fill, op, cancel));
    progress.Report(
        "obstacles", 1.0,
        StrCat(pts.size(), " points, ", obstacles->inflated_triangles,
               " obstacle triangles, dilated by ", options.safety_distance_m,
               " m"));
    req.obstacles = obstacles->inflated.get();
    req.ground_near = [&obstacles](double x, double y) {
      return obstacles->GroundNear(x, y);
    };
    req.safety_distance_m = options.safety_distance_m;
  }
  req.detour = options.detour;
  req.crs = frame.crs;
  req.to_wgs84 = frame.to_wgs84.get();
  req.heights = frame.heights.get();
  req.grid_north = frame.grid_north.get();

  ASSIGN_OR_RETURN(const mission::FleetMissions fm,
                   mission::PlanFleetMissions(req, cancel, progress));

  JobOutput out;
  v1::RouteResult* r = out.result.mutable_route();
  r->set_waypoint_count(static_cast<int32_t>(waypoints.size()));
  r->set_length_m(fm.total_length_m);
  r->set_initial_length_m(fm.plan.initial_objective);
  r->set_iterations(fm.plan.iterations);
  r->set_outcome(ToProto(fm.plan.outcome));
  r->set_solve_time_s(fm.plan.solve_time_s);
  r->set_closed(options.routing.return_to_takeoff);
  FleetSummaryToProto(fm, frame.crs, r->mutable_fleet());
  RETURN_IF_ERROR(AddMissionArtifacts(fm, &out));
  return out;
}

absl::Status CheckRouteScenes(const std::vector<storage::SceneRecord>& s) {
  if (s.size() <= kObstaclesRole) return absl::OkStatus();
  if (s[kObstaclesRole].kind == storage::SceneKind::kMesh &&
      s[kObstaclesRole].format != "obj") {
    return absl::FailedPreconditionError(StrCat(
        "scene '", s[kObstaclesRole].id, "' is a ", s[kObstaclesRole].format,
        " mesh; an obstacle mesh must be OBJ (or give the scene as a "
        "point cloud)"));
  }
  const std::string& wp = s[kWaypointsRole].crs;
  const std::string& ob = s[kObstaclesRole].crs;
  if (geo::IsLocalCrs(wp) != geo::IsLocalCrs(ob)) {
    return absl::FailedPreconditionError(
        StrCat("the obstacle scene's CRS ", geo::DescribeCrs(ob),
               " and the waypoints' CRS ", geo::DescribeCrs(wp),
               " cannot be related (one is LOCAL)"));
  }
  if (geo::IsLocalCrs(wp)) return absl::OkStatus();
  if (absl::Status t = geo::CheckHorizontalTransformExists(ob, wp); !t.ok()) {
    return absl::FailedPreconditionError(StrCat(
        "the obstacle scene's CRS ", geo::DescribeCrs(ob),
        " cannot be brought into the waypoints' CRS ", geo::DescribeCrs(wp)));
  }
  return absl::OkStatus();
}

}  // namespace

JobKind RouteJobKind() {
  JobKind k;
  k.name = "route";
  k.type = v1::JOB_TYPE_ROUTE;
  k.title = "Fleet route";
  k.description =
      "Visits every waypoint of a waypoint set once with one or several "
      "drones: mTSP with min_sum or min_max (makespan) objective on flight "
      "times, per-drone range with sorties back to takeoff, legs around an "
      "optional obstacle scene, deconflicted trajectories; one mission per "
      "drone.";
  k.roles = {{"waypoints",
              storage::SceneKind::kWaypoints,
              {},
              "the points to visit, in the scene CRS"},
             {"obstacles",
              storage::SceneKind::kPointCloud,
              {"las", "laz", "ply", "pcd", "cityjson", "cityjsonseq", "obj"},
              "scene the legs must keep safety_distance_m from (point "
              "cloud, city model or OBJ mesh)",
              {storage::SceneKind::kCityModel, storage::SceneKind::kMesh},
              /*optional=*/true}};
  k.check_scenes = CheckRouteScenes;
  // Weights: shares of a default job's time (the 5 s solver budget; the
  // demo waypoints and the AHN3 100 m crop as obstacles: load 0.1-0.3 s,
  // obstacles 0.14 s, mission 0.01-0.05 s; tests/server/job_stages_test).
  k.stages = {{"load", 3}, {"obstacles", 5}, {"route", 90}, {"mission", 2}};
  return WithParams<v1::RouteParams, mission::FleetRouteParams>(std::move(k),
                                                                RunRoute);
}

}  // namespace vantage::server
