#include "server/pipelines/route_job.h"

#include <cmath>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/io/waypoints_io.h"
#include "core/mission/mission.h"
#include "core/mission/mission_io.h"
#include "core/routing/route_planner.h"
#include "server/convert.h"

namespace vantage::server {

namespace {
constexpr double kDefaultTimeBudgetS = 5.0;
constexpr double kMaxTimeBudgetS = 3600.0;
constexpr int64_t kMaxIterations = 1'000'000'000;
}  // namespace

absl::Status ValidateRouteParams(const v1::RouteParams& p) {
  if (!std::isfinite(p.time_budget_s()) || p.time_budget_s() < 0 ||
      p.time_budget_s() > kMaxTimeBudgetS) {
    return absl::InvalidArgumentError(
        StrCat("time_budget_s must be in [0, ", kMaxTimeBudgetS, "] (0: default ",
               kDefaultTimeBudgetS, "), got ", p.time_budget_s()));
  }
  if (p.max_iterations() < 0 || p.max_iterations() > kMaxIterations) {
    return absl::InvalidArgumentError(
        StrCat("max_iterations must be in [0, ", kMaxIterations, "]"));
  }
  if (p.has_takeoff()) return CheckFinite(p.takeoff(), "takeoff");
  return absl::OkStatus();
}

absl::StatusOr<JobOutput> RunRouteJob(const JobInput& input, const CancelToken& cancel,
                                      ProgressSink& progress) {
  if (input.scenes.size() != 1 || input.scenes[0].kind != storage::SceneKind::kWaypoints) {
    return absl::FailedPreconditionError("a route job needs exactly one WAYPOINTS scene");
  }
  v1::RouteParams params;
  RETURN_IF_ERROR(FromJson(input.job->params_json, &params));
  RETURN_IF_ERROR(ValidateRouteParams(params));

  progress.Report("load", 0.0, "reading waypoints");
  const storage::SceneRecord& scene = input.scenes[0];
  ASSIGN_OR_RETURN(const io::WaypointFormat format, io::ParseWaypointFormat(scene.format));
  ASSIGN_OR_RETURN(const std::vector<io::Waypoint> waypoints,
                   io::ReadWaypointsFile(input.payload_paths[0], format));
  progress.Report("load", 1.0, StrCat(waypoints.size(), " waypoints"));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  routing::RouteRequest req;
  for (const auto& w : waypoints) req.stops.push_back(w.position);
  std::optional<Eigen::Vector3d> takeoff;
  if (params.has_takeoff()) {
    takeoff = Eigen::Vector3d(params.takeoff().x(), params.takeoff().y(), params.takeoff().z());
  }
  req.takeoff = takeoff;
  req.return_to_takeoff = params.has_return_to_takeoff() ? params.return_to_takeoff() : true;
  req.solver.seed = params.seed();
  req.solver.time_budget_s = params.time_budget_s() > 0 ? params.time_budget_s() : kDefaultTimeBudgetS;
  req.solver.max_iterations = params.max_iterations();
  ASSIGN_OR_RETURN(const routing::Route route, routing::PlanRoute(req, cancel, progress));

  progress.Report("mission", 0.0, "building mission");
  std::unique_ptr<geo::CrsTransformer> to_wgs84;
  if (!geo::IsLocalCrs(scene.crs)) {
    ASSIGN_OR_RETURN(to_wgs84, geo::CrsTransformer::ToWgs84(scene.crs));
  }
  ASSIGN_OR_RETURN(const mission::Mission m,
                   mission::BuildMission(waypoints, route, takeoff, scene.crs, to_wgs84.get()));
  progress.Report("mission", 1.0, StrCat(m.waypoints.size(), " mission waypoints"));

  JobOutput out;
  v1::RouteResult* r = out.result.mutable_route();
  r->set_waypoint_count(static_cast<int32_t>(waypoints.size()));
  r->set_length_m(route.length_m);
  r->set_initial_length_m(route.initial_length_m);
  r->set_iterations(route.iterations);
  switch (route.outcome) {
    case routing::TspOutcome::kTrivial: r->set_outcome(v1::TRIVIAL); break;
    case routing::TspOutcome::kIterationLimit: r->set_outcome(v1::ITERATION_LIMIT); break;
    case routing::TspOutcome::kTimeBudget: r->set_outcome(v1::TIME_BUDGET); break;
  }
  r->set_solve_time_s(route.solve_time_s);
  r->set_closed(route.closed);
  out.result.set_mission_count(1);
  out.artifacts.push_back({MissionArtifactName(0), "application/json", mission::MissionToJson(m)});
  return out;
}

}  // namespace vantage::server
