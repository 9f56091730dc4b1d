#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/geodesy.h"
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

// Ground height (z in the scene CRS's vertical reference, metres) below a
// horizontal scene position (easting, northing), or nullopt where the scene
// has none. Must be callable from the thread that finalizes the mission.
using GroundHeightFn =
    std::function<std::optional<double>(const Eigen::Vector2d& xy)>;

// What FinalizeMission needs besides the waypoint sequence.
struct FinalizeOptions {
  // The drone's takeoff position (the job's `takeoff` param), scene CRS.
  // Without it: a first waypoint of role kTakeoff is home (it came from the
  // param), otherwise home is below the first waypoint at the ground height
  // `ground_height` gives (HomeSource::kFirstWaypointGround) or, without
  // one, at z = 0 of the datum (kFirstWaypointDatum).
  std::optional<Eigen::Vector3d> home;
  GroundHeightFn ground_height;
  // For a scene CRS without a vertical datum: the heights' reference as
  // geo::HeightConverter takes it ("EPSG:5709", "EPSG:4979"); "" unknown
  // (amsl/ellipsoidal heights stay unset).
  std::string stated_vertical_crs;
  // Converters to reuse across the missions of one scene (not owned; used
  // from the calling thread only). Null: created from Mission::crs.
  const geo::HeightConverter* heights = nullptr;
  const geo::GridNorth* grid_north = nullptr;
  // > 0: waypoints without an ETA get one from a constant-speed model
  // (straight legs at this speed plus the hold_s of the waypoints before),
  // and Mission::flight_time_s is set. 0: ETAs are left as given (the
  // caller's flight-time model, core/routing).
  double cruise_speed_m_s = 0;
};

// Fills what follows from the waypoint sequence of `mission` (its crs set):
// headings of waypoints without one (`explicit_heading[i]` false: face the
// next waypoint; the last faces the first of a closed mission or keeps its
// predecessor's direction), true headings (grid heading + meridian
// convergence, geo::GridNorth), home (FinalizeOptions::home), every
// waypoint's and home's heights relative to home / above mean sea level /
// ellipsoidal (geo::HeightConverter; Mission::amsl_datum names the MSL),
// relative_altitude_m (relative to home), sortie numbers (a kTakeoff after
// the first waypoint starts the next sortie) and sortie_count, WGS84
// positions (`to_wgs84` may be null: LOCAL scenes, no geodetic data, true
// heading = grid heading).
absl::Status FinalizeMission(Mission* mission,
                             const std::vector<bool>& explicit_heading,
                             const geo::CrsTransformer* to_wgs84,
                             const FinalizeOptions& options = {});

// Builds the mission for `route` over `waypoints` (the RouteRequest's stops,
// same indices). Takeoff and return become waypoints of their own without
// actions; every survey waypoint takes a photo. A waypoint without a heading
// faces the next one (the last faces the one before it, or the first of a
// closed tour). `to_wgs84` may be null (LOCAL scenes). `takeoff` is also
// the mission's home (FinalizeOptions::home; `finalize.home` is ignored).
absl::StatusOr<Mission> BuildMission(
    const std::vector<io::Waypoint>& waypoints, const routing::Route& route,
    const std::optional<Eigen::Vector3d>& takeoff, const std::string& crs,
    const geo::CrsTransformer* to_wgs84, const MissionOptions& options = {},
    const FinalizeOptions& finalize = {});

struct FleetMissionOptions {
  MissionOptions mission;
  int uav_index = 0;
  int uav_count = 1;
  // Whether the last sortie flies back home (a closed route); earlier
  // sorties always do (battery swap).
  bool return_home = true;
  // Seconds each survey waypoint hovers (capture time); sets hold_s.
  double survey_hold_s = 0;
};

// One drone's mission of several sorties: `sorties[k]` lists the indices
// into `waypoints` that sortie k visits, in flying order. Every sortie
// takes off at home (kTakeoff) and, except an open last one, returns there
// (kReturn): the kReturn + kTakeoff pairs between sorties are the battery
// swaps. Home is `home` (the takeoff param) or, without one, below the
// first waypoint as FinalizeOptions says. length_m is the 3D length flown.
// InvalidArgument for an index out of range or visited twice, or an empty
// sortie.
absl::StatusOr<Mission> BuildFleetMission(
    const std::vector<io::Waypoint>& waypoints,
    const std::vector<std::vector<int>>& sorties,
    const std::optional<Eigen::Vector3d>& home, const std::string& crs,
    const geo::CrsTransformer* to_wgs84, const FinalizeOptions& finalize,
    const FleetMissionOptions& options = {});

}  // namespace vantage::mission
