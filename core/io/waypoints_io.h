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

enum class WaypointFormat { kCsv, kGeoJson };

// "csv" or "geojson" (also "json"); InvalidArgument otherwise.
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

absl::StatusOr<std::vector<Waypoint>> ReadWaypoints(std::istream& in,
                                                    WaypointFormat format);

// Opens `path` and reads it; NotFound if it cannot be opened.
absl::StatusOr<std::vector<Waypoint>> ReadWaypointsFile(const std::string& path,
                                                        WaypointFormat format);

}  // namespace vantage::io
