#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geo/crs_transformer.h"
#include "core/io/waypoints_io.h"
#include "core/routing/route_planner.h"

namespace vantage::mission {

// kTransit: inserted to fly around an obstacle; no photo.
enum class WaypointRole { kTakeoff, kSurvey, kReturn, kTransit };
enum class ActionType { kTakePhoto };
// Heights are in the scene CRS's vertical datum (see CrsTransformer).
enum class AltitudeReference { kSceneVerticalDatum };

struct MissionWaypoint {
  WaypointRole role = WaypointRole::kSurvey;
  // Index into the scene's waypoints; -1 for takeoff / return.
  int source_index = -1;
  // Scene CRS, metres.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // WGS84; unset for LOCAL scenes.
  std::optional<geo::Geodetic> geodetic;
  AltitudeReference altitude_reference = AltitudeReference::kSceneVerticalDatum;
  // position.z() minus the first waypoint's z, metres.
  double relative_altitude_m = 0;
  // Radians clockwise from grid north, [0, 2 pi).
  double heading_rad = 0;
  // Radians, 0 horizontal, -pi/2 down.
  double gimbal_pitch_rad = 0;
  std::vector<ActionType> actions;
};

// One vehicle's flight: waypoints in flying order.
struct Mission {
  std::string crs;
  int uav_index = 0;
  int uav_count = 1;
  bool closed = false;
  double length_m = 0;
  std::vector<MissionWaypoint> waypoints;
};

struct MissionOptions {
  // Used where a waypoint has no gimbal pitch of its own: nadir.
  double default_gimbal_pitch_rad = -1.5707963267948966;
};

// Builds the mission for `route` over `waypoints` (the RouteRequest's stops,
// same indices). Takeoff and return become waypoints of their own without
// actions; every survey waypoint takes a photo. A waypoint without a heading
// faces the next one (the last faces the one before it, or the first of a
// closed tour). `to_wgs84` may be null (LOCAL scenes).
// Fills what follows from the waypoint sequence: headings of waypoints
// without one (`explicit_heading[i]` false: face the next waypoint; the last
// faces the first of a closed mission or keeps its predecessor's
// direction), relative altitudes, and WGS84 positions (`to_wgs84` may be
// null).
absl::Status FinalizeMission(Mission* mission,
                             const std::vector<bool>& explicit_heading,
                             const geo::CrsTransformer* to_wgs84);

absl::StatusOr<Mission> BuildMission(
    const std::vector<io::Waypoint>& waypoints, const routing::Route& route,
    const std::optional<Eigen::Vector3d>& takeoff, const std::string& crs,
    const geo::CrsTransformer* to_wgs84, const MissionOptions& options = {});

}  // namespace vantage::mission
