#pragma once

// QGroundControl .plan (JSON) export and import.
// Thread safety: pure functions.

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mission/formats/common.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission {

// One .plan per sortie (QGC and MAVSDK load one flight per file; suffix
// ".sortie1", ... when there are several, "" otherwise): fileType "Plan",
// version 1, groundStation, mission {version 2, firmwareType 12 (PX4) / 3
// (ArduPilot), vehicleType 2 (quadrotor), globalPlanAltitudeMode 1
// (relative), cruiseSpeed, hoverSpeed, plannedHomePosition [lat, lon, AMSL
// m], items: SimpleItems of internal::BuildMavlinkSorties}, geoFence
// {circles, polygons, version 2}, rallyPoints {points, version 2}.
// FailedPrecondition for a mission without WGS84 positions or without the
// home's AMSL height (plannedHomePosition needs it).
absl::StatusOr<std::vector<MissionFile>> ExportQgcPlan(
    const Mission& mission, const ExportOptions& options);

namespace formats {

// Reads a .plan as MAVSDK's importer does (top-level version 1, mission
// version 2, geoFence and rallyPoints present; QGC's version-1 fence and
// rally objects are accepted too) with SimpleItems (params[7], or the older
// `coordinate` + 4 params layout) and survey ComplexItems version 5 (their
// TransectStyleComplexItem.Items). StructureScan / CorridorScan and other
// complex items are refused (QGC stores no waypoints for them).
// plannedHomePosition becomes the home (AMSL). InvalidArgument with the
// JSON path otherwise; never throws.
absl::StatusOr<ImportedMission> ReadQgcPlan(std::string_view text);

}  // namespace formats
}  // namespace vantage::mission
