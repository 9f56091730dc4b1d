#pragma once

// MAVLink mission items (MAV_CMD + MAV_FRAME + 7 params), the common core
// of QGC .plan SimpleItems and QGC WPL rows: building them from a Mission
// and reading a sequence of them back into waypoints.
// Internal to core/mission/formats. Thread safety: pure functions.

#include <array>
#include <cmath>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mission/formats/common.h"

namespace vantage::mission::formats::internal {

// MAV_CMD values (MAVLink common.xml) used here.
inline constexpr int kCmdNavWaypoint = 16;
inline constexpr int kCmdNavLoiterUnlim = 17;
inline constexpr int kCmdNavLoiterTurns = 18;
inline constexpr int kCmdNavLoiterTime = 19;
inline constexpr int kCmdNavReturnToLaunch = 20;
inline constexpr int kCmdNavLand = 21;
inline constexpr int kCmdNavTakeoff = 22;
inline constexpr int kCmdNavLoiterToAlt = 31;
inline constexpr int kCmdNavSplineWaypoint = 82;
inline constexpr int kCmdDoChangeSpeed = 178;
inline constexpr int kCmdDoMountControl = 205;
inline constexpr int kCmdDoGimbalManagerPitchYaw = 1000;
inline constexpr int kCmdImageStartCapture = 2000;

// MAV_FRAME values.
inline constexpr int kFrameGlobal = 0;             // AMSL
inline constexpr int kFrameMission = 2;            // no position
inline constexpr int kFrameGlobalRelativeAlt = 3;  // above home
inline constexpr int kFrameGlobalInt = 5;
inline constexpr int kFrameGlobalRelativeAltInt = 6;
inline constexpr int kFrameGlobalTerrainAlt = 10;
inline constexpr int kFrameGlobalTerrainAltInt = 11;

// MAV_MOUNT_MODE_MAVLINK_TARGETING: the mount follows commanded angles.
inline constexpr int kMountModeMavlinkTargeting = 2;

// Acceptance radius written into every NAV_WAYPOINT (param 2), metres: a
// viewpoint is a camera pose, so it is reached closer than PX4's default
// NAV_ACC_RAD (2 m) and ArduPilot's WPNAV_RADIUS (2 m).
inline constexpr double kAcceptanceRadiusM = 1.0;

struct MavlinkItem {
  int command = 0;
  int frame = kFrameMission;
  // NaN = unset ("null" in .plan JSON).
  std::array<double, 7> params = {0, 0, 0, 0, 0, 0, 0};
  bool auto_continue = true;
};

// One sortie's items: 22 takeoff (home lat/lon, climb altitude), 178 speed
// (when the mission has a cruise speed), then per waypoint: for survey
// waypoints the gimbal command (205 or 1000, pitch and yaw) BEFORE the 16
// so the gimbal turns during the leg and the hold lets it settle, the 16
// (hold, acceptance radius, true-north yaw, lat, lon, height above home),
// 2000 per photo action; transit waypoints only the 16; last 20 RTL.
// Heights: frame 3, MissionHeights::relative_to_home_m.
absl::StatusOr<std::vector<std::vector<MavlinkItem>>> BuildMavlinkSorties(
    const Mission& mission, const ExportOptions& options,
    std::string_view format);

// Reads items in mission order into waypoints. Positional navigation
// commands (16, 17, 18, 19, 31, 82) become waypoints (22/21/20 do not);
// 16's param 1 is the hold and param 4 the yaw (NaN: unset); a 205/1000
// sets the gimbal pitch, which applies to the last waypoint until its
// first 2000 (the photo it is for) and to the waypoints after it; a 2000
// marks a photo. All positional items must share one height reference
// (frames 0/5 AMSL, 3/6 relative to home, 10/11 above terrain).
// InvalidArgument naming `where` and the item index otherwise, for
// non-finite or out-of-range coordinates, and for local frames.
absl::StatusOr<ImportedMission> ReadMavlinkItems(
    const std::vector<MavlinkItem>& items, std::string_view where);

}  // namespace vantage::mission::formats::internal
