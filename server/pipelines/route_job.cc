#include "server/pipelines/route_job.h"

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/io/waypoints_io.h"
#include "core/mission/formats/import.h"
#include "core/mission/mission.h"
#include "core/mission/mission_io.h"
#include "core/routing/route_planner.h"
#include "server/convert.h"

namespace vantage::server {

namespace {

absl::StatusOr<JobOutput> RunRoute(const JobInput& input,
                                   const routing::RouteRequest& options,
                                   const CancelToken& cancel,
                                   ProgressSink& progress) {
  progress.Report("load", 0.0, "reading waypoints");
  const storage::SceneRecord& scene = input.scenes[0];
  ASSIGN_OR_RETURN(const io::WaypointFormat format,
                   io::ParseWaypointFormat(scene.format));
  // Every waypoint format, mission files (qgc-plan, ...) included.
  ASSIGN_OR_RETURN(
      io::WaypointFile file,
      mission::formats::ReadSceneWaypointsFile(input.payload_paths[0], format));
  const std::vector<io::Waypoint> waypoints = std::move(file.waypoints);
  progress.Report("load", 1.0, StrCat(waypoints.size(), " waypoints"));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  routing::RouteRequest req = options;
  for (const auto& w : waypoints) req.stops.push_back(w.position);
  ASSIGN_OR_RETURN(const routing::Route route,
                   routing::PlanRoute(req, cancel, progress));

  progress.Report("mission", 0.0, "building mission");
  std::unique_ptr<geo::CrsTransformer> to_wgs84;
  if (!geo::IsLocalCrs(scene.crs)) {
    ASSIGN_OR_RETURN(to_wgs84, geo::CrsTransformer::ToWgs84(scene.crs));
  }
  ASSIGN_OR_RETURN(const mission::Mission m,
                   mission::BuildMission(waypoints, route, options.takeoff,
                                         scene.crs, to_wgs84.get()));
  progress.Report("mission", 1.0,
                  StrCat(m.waypoints.size(), " mission waypoints"));

  JobOutput out;
  v1::RouteResult* r = out.result.mutable_route();
  r->set_waypoint_count(static_cast<int32_t>(waypoints.size()));
  r->set_length_m(route.length_m);
  r->set_initial_length_m(route.initial_length_m);
  r->set_iterations(route.iterations);
  r->set_outcome(ToProto(route.outcome));
  r->set_solve_time_s(route.solve_time_s);
  r->set_closed(route.closed);
  out.result.set_mission_count(1);
  out.artifacts.push_back(
      {MissionArtifactName(0), "application/json", mission::MissionToJson(m)});
  return out;
}

}  // namespace

JobKind RouteJobKind() {
  JobKind k;
  k.name = "route";
  k.type = v1::JOB_TYPE_ROUTE;
  k.title = "Single-UAV route";
  k.description =
      "Visits every waypoint of a waypoint set once: TSP by iterated "
      "2-opt/Or-opt local search (or paper 000's GA), "
      "open or closed, from an optional takeoff point; one mission out.";
  k.roles = {{"waypoints",
              storage::SceneKind::kWaypoints,
              {},
              "the points to visit, in the scene CRS"}};
  return WithParams<v1::RouteParams, routing::RouteRequest>(std::move(k),
                                                            RunRoute);
}

}  // namespace vantage::server
