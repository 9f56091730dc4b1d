#pragma once

// What the four ground-station formats (QGC .plan, MAVLink WPL, DJI WPML,
// Litchi CSV) share: the result of importing one, and helpers for their
// exporters. See docs/mission-formats.md for the decisions per format.
//
// Units: latitude/longitude in degrees (WGS84), heights in metres in the
// reference the file states (HeightReference), angles in degrees.
// Thread safety: every function here is pure (no shared state).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/io/waypoints_io.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission::formats {

// What a file's heights are measured from.
enum class HeightReference {
  kRelativeToHome,  // above the takeoff / home position (MAV_FRAME 3/6,
                    // DJI relativeToStartPoint, Litchi altitudemode 0)
  kAmsl,            // above mean sea level (MAV_FRAME 0/5, DJI EGM96)
  kEllipsoidal,     // above the WGS84 ellipsoid (DJI WGS84)
  kAboveGround,     // above the terrain below the waypoint (MAV_FRAME 10/11,
                    // Litchi altitudemode 1)
};

// "relative_to_home", "amsl", "ellipsoidal", "above_ground".
std::string_view HeightReferenceName(HeightReference ref);

// The scene CRS an imported file's waypoints are given in: WGS84 degrees,
// x = longitude, y = latitude, z = height. EPSG:4979 for ellipsoidal
// heights, EPSG:9707 (WGS 84 + EGM96 height) for AMSL, EPSG:4326 (no vertical
// datum: heights relative to home or to the ground) otherwise.
std::string_view SceneCrsFor(HeightReference ref);

struct ImportedWaypoint {
  double latitude_deg = 0;
  double longitude_deg = 0;
  double height_m = 0;  // in ImportedMission::height_reference
  // Degrees clockwise from true north, [0, 360); unset when the file lets
  // the vehicle choose (e.g. a NaN MAVLink yaw, DJI followWayline).
  std::optional<double> heading_deg;
  // Degrees, 0 horizontal, -90 straight down; unset when the file sets
  // none up to this waypoint.
  std::optional<double> gimbal_pitch_deg;
  bool takes_photo = false;
  double hold_s = 0;
};

// A mission file read back: its positional waypoints in flying order (not
// takeoff, landing or return-to-launch items, which have no viewpoint).
struct ImportedMission {
  HeightReference height_reference = HeightReference::kRelativeToHome;
  std::vector<ImportedWaypoint> waypoints;
  // Home / takeoff reference point when the file states one: latitude,
  // longitude (degrees) and height in home_reference.
  struct Home {
    double latitude_deg = 0;
    double longitude_deg = 0;
    double height_m = 0;
    HeightReference reference = HeightReference::kAmsl;
  };
  std::optional<Home> home;
  // What the reader skipped or interpreted (for logs and job notes).
  std::vector<std::string> notes;
};

// The waypoints as a WAYPOINTS scene in SceneCrsFor(height_reference):
// position (longitude, latitude, height), heading (true north = grid north
// of a geographic CRS) and gimbal pitch in radians. InvalidArgument when
// there is no waypoint or a pitch is outside [-90, 90] degrees.
absl::StatusOr<io::WaypointFile> ToSceneWaypoints(const ImportedMission& m);

// Hostile-input limits shared by the readers.
inline constexpr size_t kMaxMissionFileBytes = 64u * 1024 * 1024;
inline constexpr size_t kMaxImportedWaypoints = 1'000'000;

namespace internal {

// The waypoints of one sortie (battery) of a mission, in flying order, and
// its takeoff waypoint (kTakeoff) if the mission has one; kReturn
// waypoints are not listed (each sortie ends with a return to home).
struct SortieView {
  int sortie = 0;
  const MissionWaypoint* takeoff = nullptr;
  std::vector<const MissionWaypoint*> waypoints;  // kSurvey and kTransit
};

// Groups the waypoints by MissionWaypoint::sortie (consecutive runs).
// FailedPrecondition naming `format` when the mission has no waypoints or
// a waypoint or the home has no WGS84 position (a LOCAL scene).
absl::StatusOr<std::vector<SortieView>> Sorties(const Mission& mission,
                                                std::string_view format);

// The home position in WGS84 degrees: Mission::home, else the first
// takeoff waypoint. FailedPrecondition when neither has one.
struct HomeDeg {
  double latitude_deg = 0;
  double longitude_deg = 0;
};
absl::StatusOr<HomeDeg> HomeGeodetic(const Mission& mission,
                                     std::string_view format);

double LatitudeDeg(const MissionWaypoint& w);
double LongitudeDeg(const MissionWaypoint& w);
// Degrees clockwise from true north, in [0, 360) and in (-180, 180].
double HeadingDeg360(double rad);
double HeadingDeg180(double rad);
double PitchDeg(double rad);

// ".sortie2" for the second of several sorties, "" for a single sortie.
std::string SortieSuffix(int sortie_index, size_t sortie_count);

// Rounds to `digits` decimals and prints without trailing zeros (so
// 1e-8 deg positions and 0.01 m heights stay exact and files stay small).
std::string Num(double v, int digits);
// Rounded to `digits` decimals (for JSON numbers).
double Round(double v, int digits);

// Takeoff climb: the first waypoint's height above home, at least
// kMinTakeoffAltitudeM (PX4's MIS_TAKEOFF_ALT default): a takeoff item
// below that is raised by the autopilot anyway.
inline constexpr double kMinTakeoffAltitudeM = 2.5;
double TakeoffAltitude(const SortieView& s);

}  // namespace internal
}  // namespace vantage::mission::formats
