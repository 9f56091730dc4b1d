#pragma once

// Reading any WaypointFormat as a WAYPOINTS scene: vantage's CSV / GeoJSON
// through core/io, the ground-station mission formats through the readers
// of core/mission/formats (a layer above core/io). Thread safety: pure.

#include <istream>
#include <string>

#include "absl/status/statusor.h"
#include "core/io/waypoints_io.h"

namespace vantage::mission::formats {

// The waypoints and the CRS the file states (io::WaypointFile; mission
// formats: see ToSceneWaypoints). Mission files are read whole, at most
// kMaxMissionFileBytes. Errors as the format's reader gives them.
absl::StatusOr<io::WaypointFile> ReadSceneWaypoints(std::istream& in,
                                                    io::WaypointFormat format);

// Opens `path` and reads it; NotFound if it cannot be opened.
absl::StatusOr<io::WaypointFile> ReadSceneWaypointsFile(
    const std::string& path, io::WaypointFormat format);

}  // namespace vantage::mission::formats
