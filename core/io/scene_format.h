#pragma once

#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace vantage::io {

// The format of an uploaded scene file, lowercase: "csv", "geojson",
// "cityjson", "cityjsonseq", "las", "laz", "obj", "ply", "pcd", "off"
// (.off or an "OFF" / "COFF" / "NOFF" ... first word), and the
// mission formats "qgc-plan" (.plan), "mavlink-wpl" (.waypoints or a
// "QGC WPL" first line), "dji-wpml" (.kmz), "litchi-csv" (.csv with a
// "latitude,longitude," header). Decided by
// the file name's extension, then by `head` (the payload's first bytes).
// InvalidArgument when neither tells.
absl::StatusOr<std::string> InferSceneFormat(std::string_view file_name,
                                             std::string_view head);

// The format of a camera-pose upload (SCENE_KIND_CAMERAS; the kind is
// known, so this never competes with InferSceneFormat's waypoint CSV):
// "csv" or "txt" by extension, else "csv" when the head names an angle
// set (omega and kappa, or yaw and pitch). InvalidArgument otherwise.
absl::StatusOr<std::string> InferCameraPoseFormat(std::string_view file_name,
                                                  std::string_view head);

}  // namespace vantage::io
