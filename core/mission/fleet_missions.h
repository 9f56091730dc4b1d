#pragma once

// The one path from "points to photograph" to "a mission per drone" that
// every job producing viewpoints uses (`route`, `repair`, `reconstruct`):
// fleet routing (core/routing/fleet.h) on flight times with obstacle-aware
// legs, missions with takeoff / climb / sorties / detours, a timed
// trajectory per drone, deconfliction between drones, and the report a
// fleet operator reads (length, time, sorties, separation per pair).
//
// Frame: the planning CRS (a projected CRS in metres: the scene's, or the
// local UTM zone of a geographic scene, converted by the caller).

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/geodesy.h"
#include "core/mission/mission.h"
#include "core/routing/deconfliction.h"
#include "core/routing/fleet.h"
#include "core/routing/flight_model.h"
#include "core/routing/ga_solver.h"
#include "core/routing/obstacle_avoidance.h"
#include "core/routing/obstacle_cost.h"
#include "core/routing/routing_params.h"
#include "core/visibility/ray_caster.h"

namespace vantage::mission {

// A point to fly to.
struct FleetStop {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // planning CRS, m
  std::optional<double> heading_rad;                   // grid north, clockwise
  std::optional<double> gimbal_pitch_rad;  // 0 horizontal, -pi/2 down
  bool photo = true;
  // Index in the caller's list (a scene's waypoints, a job's viewpoints).
  int source_index = -1;
};

// Plans a leg around obstacles after routing (repair's OMPL option):
// the flown polyline from a to b, both included.
using LegPlanner = std::function<absl::StatusOr<std::vector<Eigen::Vector3d>>(
    const Eigen::Vector3d& a, const Eigen::Vector3d& b)>;

struct FleetMissionRequest {
  std::vector<FleetStop> stops;
  routing::RoutingParams routing;
  routing::FlightParams flight;
  routing::DeconflictionParams deconfliction;
  // The GA baseline's options (solver ga).
  routing::GaOptions ga;
  // The scene inflated by the safety distance; null: no obstacles (straight
  // legs). Not owned.
  const visibility::RayCaster* obstacles = nullptr;
  routing::DetourParams detour;
  // With obstacles: plan detours after routing with this planner instead of
  // pricing them into the solver's matrix (lazy FindDetour detours).
  LegPlanner post_leg_planner;
  // Ground positions near (x, y), nearest first, for homes without a
  // takeoff param (the first with a clear climb column is taken); null or
  // none: below the first waypoint at z = 0 of the vertical datum.
  std::function<std::vector<Eigen::Vector3d>(double x, double y)> ground_near;
  // The safety distance the obstacle scene is inflated by: climb columns
  // are tested from this high above a home.
  double safety_distance_m = 0;
  // Planning CRS and its transformer to WGS84 (null for LOCAL scenes; not
  // owned).
  std::string crs;
  const geo::CrsTransformer* to_wgs84 = nullptr;
  // Heights in other references and grid north of the planning CRS; null
  // for LOCAL scenes. Not owned.
  const geo::HeightConverter* heights = nullptr;
  const geo::GridNorth* grid_north = nullptr;
  double default_gimbal_pitch_rad = -1.5707963267948966;
};

struct PairSeparation {
  int other_uav = 0;
  double min_distance_m = 0;  // after deconfliction
  double at_time_s = 0;       // when the minimum occurs
  double before_deconfliction_m = 0;
};

struct DroneReport {
  int uav_index = 0;
  int waypoint_count = 0;  // survey waypoints
  double length_m = 0;     // flown, detours and climbs included
  double flight_time_s = 0;
  int sortie_count = 0;
  std::vector<double> sortie_length_m;
  double range_m = 0;  // +inf without a limit
  std::vector<PairSeparation> separation;
};

struct FleetMissions {
  std::vector<Mission> missions;  // one per drone, index = uav_index
  std::vector<DroneReport> drones;
  routing::FleetPlan plan;
  routing::ObstacleCostStats obstacle_stats;
  double total_length_m = 0;
  double makespan_s = 0;
  // Smallest separation between any two drones, before and after
  // deconfliction; +inf with one drone.
  double min_separation_m = 0;
  double min_separation_before_m = 0;
  int colliding_legs = 0;  // legs flown around an obstacle
  // Solves of the fleet problem: 1, plus one per round in which a flown
  // leg turned out to need a detour (lazy obstacle-aware legs).
  int solver_rounds = 0;
  // Deconfliction: seconds of holds added, and whether every pair keeps
  // the separation.
  double hold_added_s = 0;
  bool separated = true;
  // What an operator should know (assumed homes, parts, ...).
  std::vector<std::string> notes;
};

// The params of a `route` job: routing, flight-time model, deconfliction
// and the obstacle scene's model.
struct FleetRouteParams {
  routing::RoutingParams routing;
  routing::FlightParams flight;
  routing::DeconflictionParams deconfliction;
  routing::GaOptions ga;
  double safety_distance_m = 5.0;
  double obstacle_cell_m = 1.0;
  routing::DetourParams detour;

  template <typename V>
  void VisitParams(V& v) {
    routing.VisitParams(v);
    flight.VisitParams(v);
    deconfliction.VisitParams(v);
    ga.VisitParams(v);
    v.Double("safety_distance_m", safety_distance_m,
             {.unit = "m",
              .min = 0,
              .max = 100,
              .help = "distance every leg keeps from the obstacle scene"});
    v.Double("obstacle_cell_m", obstacle_cell_m,
             {.unit = "m",
              .min = 0.1,
              .max = 20,
              .help = "raster cell the obstacle scene is modelled with"});
    detour.VisitParams(v);
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    routing.CheckCrossFields(v);
    ga.CheckCrossFields(v);
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

// InvalidArgument for bad params or no stops; FailedPrecondition when the
// fleet cannot fly it (a stop beyond every range, an obstructed climb, a
// leg without a detour); Cancelled.
absl::StatusOr<FleetMissions> PlanFleetMissions(
    const FleetMissionRequest& request, const CancelToken& cancel,
    ProgressSink& progress);

}  // namespace vantage::mission
