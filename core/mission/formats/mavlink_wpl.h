#pragma once

// MAVLink "QGC WPL 110" waypoint files (Mission Planner, QGC, MAVProxy,
// ArduPilot autotests) export and import. Thread safety: pure functions.

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mission/formats/common.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission {

// One file per sortie (suffix ".sortie1", ... when there are several):
// "QGC WPL 110", then rows of 12 tab-separated fields (seq, current,
// frame, command, param1..7, autocontinue), LF line ends. Row 0 is the
// home (ArduPilot convention: NAV_WAYPOINT, frame 0, AMSL height, current
// 1); rows 1.. are the items of internal::BuildMavlinkSorties, frame 3.
// FailedPrecondition without WGS84 positions or without the home's AMSL
// height.
absl::StatusOr<std::vector<MissionFile>> ExportMavlinkWpl(
    const Mission& mission, const ExportOptions& options);

namespace formats {

// Reads a QGC WPL 110 file: header exactly "QGC WPL 110" (a UTF-8 BOM and
// CRLF line ends are accepted), 12 tab-separated fields per row (blank
// lines skipped), integer seq/current/frame/command/autocontinue, params
// that are numbers or NaN. Row 0 is taken as the home, not a waypoint,
// when it is a NAV_WAYPOINT in frame 0 (what ArduPilot and Mission Planner
// write); otherwise (e.g. MAVSDK's PX4 files) every row is an item.
// InvalidArgument naming the line otherwise.
absl::StatusOr<ImportedMission> ReadMavlinkWpl(std::string_view text);

}  // namespace formats
}  // namespace vantage::mission
