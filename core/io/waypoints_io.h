#pragma once

#include <Eigen/Core>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::io {

// One waypoint of a WAYPOINTS scene. Coordinates are in the scene's CRS
// (metres); the angles are optional per-waypoint camera settings.
struct Waypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // Heading, radians clockwise from grid north, as given in the file.
  std::optional<double> heading_rad;
  // Gimbal pitch, radians: 0 horizontal, -pi/2 straight down; in
  // [-pi/2, pi/2].
  std::optional<double> gimbal_pitch_rad;
};

// kCsv / kGeoJson: vantage's own, coordinates in the scene's declared CRS.
// The ground-station mission formats (core/mission/formats/) give WGS84
// waypoints: kQgcPlan (QGroundControl .plan), kMavlinkWpl (QGC WPL 110),
// kDjiWpml (DJI WPML KMZ), kLitchiCsv (Litchi mission CSV).
enum class WaypointFormat {
  kCsv,
  kGeoJson,
  kQgcPlan,
  kMavlinkWpl,
  kDjiWpml,
  kLitchiCsv,
  kKml
};

// Waypoints and the CRS their file states (empty when it states none, as
// vantage's CSV and GeoJSON: the scene's declared CRS applies). Mission
// formats state WGS84: "EPSG:4326" (heights above home or ground),
// "EPSG:4979" (ellipsoidal) or "EPSG:9707" (EGM96 heights); position
// is then (longitude, latitude, height), degrees and metres.
struct WaypointFile {
  std::vector<Waypoint> waypoints;
  std::string crs;
};

// "csv", "geojson" (also "json"), "qgc-plan", "mavlink-wpl", "dji-wpml",
// "litchi-csv", "kml"; InvalidArgument otherwise.
absl::StatusOr<WaypointFormat> ParseWaypointFormat(std::string_view name);

// Limits that keep a hostile file from exhausting memory.
inline constexpr size_t kMaxCsvLineBytes = 4096;
inline constexpr size_t kMaxWaypoints = 1'000'000;
inline constexpr size_t kMaxGeoJsonBytes = 256u * 1024 * 1024;

// CSV with a header row naming the columns: x, y, z (required) and
// heading_deg, gimbal_pitch_deg (optional), in any order. Blank lines are
// skipped. Errors are InvalidArgument and name the line, byte offset and
// column: bad or non-finite numbers, missing or unknown columns, wrong field
// counts, over-long lines, an empty file, no waypoints.
absl::StatusOr<std::vector<Waypoint>> ReadWaypointsCsv(std::istream& in);

// GeoJSON: a FeatureCollection of Point features (or a single Feature,
// Point or MultiPoint). Coordinates are [x, y, z] in the scene CRS (z
// required); Feature properties heading_deg / gimbal_pitch_deg are optional.
// The legacy "crs" member is ignored: the scene's declared CRS applies.
absl::StatusOr<std::vector<Waypoint>> ReadWaypointsGeoJson(std::istream& in);

// kCsv and kGeoJson (see ReadWaypointsWithCrs for the others).
absl::StatusOr<std::vector<Waypoint>> ReadWaypoints(std::istream& in,
                                                    WaypointFormat format);

// ReadWaypoints plus the CRS the file states (see WaypointFile). core/io
// reads kCsv and kGeoJson only; the mission formats are InvalidArgument
// here: their readers are a layer up, and
// mission::formats::ReadSceneWaypoints (core/mission/formats/import.h)
// reads every WaypointFormat.
absl::StatusOr<WaypointFile> ReadWaypointsWithCrs(std::istream& in,
                                                  WaypointFormat format);
absl::StatusOr<WaypointFile> ReadWaypointsFileWithCrs(const std::string& path,
                                                      WaypointFormat format);

// Opens `path` and reads it; NotFound if it cannot be opened.
absl::StatusOr<std::vector<Waypoint>> ReadWaypointsFile(const std::string& path,
                                                        WaypointFormat format);

}  // namespace vantage::io
