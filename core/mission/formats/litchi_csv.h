#pragma once

// Litchi mission CSV (Litchi Mission Hub import/export) export and import.
// Thread safety: pure functions.

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mission/formats/common.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission {

// The 46-column metric header Litchi writes (latitude, longitude,
// altitude(m), heading(deg), curvesize(m), rotationdir, gimbalmode,
// gimbalpitchangle, actiontype1..15/actionparam1..15, altitudemode,
// speed(m/s), poi_*, photo_timeinterval, photo_distinterval), one row per
// survey/transit waypoint: altitude above the takeoff point (altitudemode
// 0), true heading in [0, 360), gimbalmode 2 (interpolate) with the
// waypoint's pitch, and for a survey waypoint the actions 5 (tilt camera,
// degrees), 0 (stay, ms: hold_s) when it holds, 1 (take photo). Takeoff and
// landing are Litchi's own, so takeoff/return waypoints are not rows.
// A sortie longer than options.litchi_max_waypoints is split into
// consecutive parts (".part1", ...; ".sortie2.part1" with several
// sorties): no waypoint is dropped or repeated, and a part starts at its
// first waypoint (Litchi flies there from wherever the drone is; see
// docs/mission-formats.md). InvalidArgument for litchi_max_waypoints < 1,
// FailedPrecondition without WGS84 positions.
absl::StatusOr<std::vector<MissionFile>> ExportLitchiCsv(
    const Mission& mission, const ExportOptions& options);

namespace formats {

// Reads a Litchi CSV by header names (any order, any case; unknown
// columns ignored; latitude, longitude, altitude(m) required). altitudemode
// 0 is relative to takeoff, 1 above ground; one mode per file. The gimbal
// pitch is gimbalpitchangle when gimbalmode is 2, else the last tilt
// action (5); photo = action 1; hold = action 0 (ms). InvalidArgument
// naming the line and column otherwise.
absl::StatusOr<ImportedMission> ReadLitchiCsv(std::string_view text);

}  // namespace formats
}  // namespace vantage::mission
