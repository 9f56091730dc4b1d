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

// kTransit: inserted to fly around an obstacle (or a climb/descent leg); no
// photo. A mission of several sorties has kReturn + kTakeoff pairs at home
// between them (battery swap).
enum class WaypointRole { kTakeoff, kSurvey, kReturn, kTransit };
enum class ActionType { kTakePhoto };
// Heights are in the scene CRS's vertical datum (see CrsTransformer);
// the other references of a waypoint are in MissionHeights.
enum class AltitudeReference { kSceneVerticalDatum };

// Where a mission's home (takeoff) position came from.
enum class HomeSource {
  kTakeoffParam,         // the job's `takeoff` param
  kFirstWaypointGround,  // below the first waypoint, ground z from a scene
  kFirstWaypointDatum,   // below the first waypoint at z = 0 of the datum:
                         // no scene gave the ground height (stated in files)
};

// One position's height in every reference a mission format may need,
// metres. Missing where it cannot be computed (a LOCAL scene has no
// ellipsoid).
struct MissionHeights {
  // Above (or below: negative) the mission's home position.
  double relative_to_home_m = 0;
  // Above mean sea level (see Mission::amsl_datum for which MSL).
  std::optional<double> amsl_m;
  // Above the WGS84 ellipsoid.
  std::optional<double> ellipsoidal_m;
};

struct MissionWaypoint {
  WaypointRole role = WaypointRole::kSurvey;
  // Index into the scene's waypoints; -1 for takeoff / return / transit.
  int source_index = -1;
  // Scene CRS, metres.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // WGS84; unset for LOCAL scenes.
  std::optional<geo::Geodetic> geodetic;
  AltitudeReference altitude_reference = AltitudeReference::kSceneVerticalDatum;
  // position.z() minus the home position's z, metres (== heights
  // .relative_to_home_m; kept for the v1 JSON).
  double relative_altitude_m = 0;
  MissionHeights heights;
  // Radians clockwise from grid north of the scene CRS, [0, 2 pi).
  double heading_rad = 0;
  // Radians clockwise from true north, [0, 2 pi): heading_rad plus the
  // meridian convergence at the waypoint (equal to heading_rad for LOCAL
  // scenes). Mission files carry this one.
  double true_heading_rad = 0;
  // Radians, 0 horizontal, -pi/2 down.
  double gimbal_pitch_rad = 0;
  std::vector<ActionType> actions;
  // Which sortie (battery) of the drone flies this waypoint, from 0.
  int sortie = 0;
  // Seconds from the mission's start (first takeoff) to the arrival here,
  // from the flight-time model; 0 when not computed.
  double eta_s = 0;
  // Seconds to hover here after arriving (capture time plus any
  // deconfliction hold).
  double hold_s = 0;
};

// Takeoff position of a drone (also where sorties return to).
struct MissionHome {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // scene CRS, metres
  std::optional<geo::Geodetic> geodetic;
  MissionHeights heights;  // relative_to_home_m is 0
  HomeSource source = HomeSource::kFirstWaypointDatum;
};

// One vehicle's flight: waypoints in flying order.
struct Mission {
  std::string crs;
  int uav_index = 0;
  int uav_count = 1;
  bool closed = false;
  double length_m = 0;
  std::vector<MissionWaypoint> waypoints;
  MissionHome home;
  // Sorties flown (>= 1 for a non-empty mission).
  int sortie_count = 1;
  // Planned flight time, seconds, from the flight-time model; 0 when not
  // computed.
  double flight_time_s = 0;
  // Cruise speed the times were computed with, m/s.
  double cruise_speed_m_s = 0;
  // Which mean sea level MissionHeights::amsl_m is, and how it was derived
  // (e.g. "EGM96 geoid (proj-data egm96_15.gtx)", or "NAP (EPSG:5709) taken
  // as mean sea level: no NAP geoid grid installed"). Mission files name it.
  std::string amsl_datum;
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
