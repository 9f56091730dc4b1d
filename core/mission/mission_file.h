#pragma once

// CONTRACT for issue 8: what every mission exporter takes and returns.

#include <string>
#include <vector>

namespace vantage::mission {

// How a format's options are chosen at export time (API/CLI params).
struct ExportOptions {
  // QGC .plan / WPL: MAV_AUTOPILOT of the vehicle.
  enum class Firmware { kPx4, kArduPilot };
  Firmware firmware = Firmware::kPx4;
  // QGC .plan / WPL gimbal command: 205 MAV_CMD_DO_MOUNT_CONTROL (works on
  // old and new stacks) or 1000 MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW.
  enum class GimbalCommand { kMountControl, kGimbalManager };
  GimbalCommand gimbal_command = GimbalCommand::kMountControl;
  // DJI WPML executeHeightMode: WGS84 ellipsoidal, EGM96 (mean sea level)
  // or relative to the takeoff point.
  enum class DjiHeightMode { kWgs84, kEgm96, kRelativeToStartPoint };
  DjiHeightMode dji_height_mode = DjiHeightMode::kRelativeToStartPoint;
  // Litchi missions hold at most this many waypoints; longer missions are
  // split into parts (never truncated).
  int litchi_max_waypoints = 99;
};

// One file of an export. Most formats give one; a Litchi mission longer
// than litchi_max_waypoints gives one per part.
struct MissionFile {
  // Appended to the download base name before the extension: "" for a
  // single file, ".part1" ... for parts.
  std::string name_suffix;
  std::string media_type;
  std::string extension;  // without the dot: "plan", "kmz", "csv", ...
  std::string data;
};

}  // namespace vantage::mission
