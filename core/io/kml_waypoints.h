#pragma once

// KML 2.2 (OGC 07-147r2) as a source of waypoints: Point placemarks and the
// vertices of LineStrings, longitude/latitude in WGS84 degrees.

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/io/waypoints_io.h"

namespace vantage::io {

// Limits that keep a hostile file from exhausting memory or time.
inline constexpr size_t kMaxKmlBytes = 64u * 1024 * 1024;
inline constexpr int kMaxKmlDepth = 64;

// The height reference of a KML geometry (KML 2.2 sec. 16.1).
enum class KmlAltitudeMode {
  kClampToGround,     // the default: heights are ignored by the viewer
  kRelativeToGround,  // above the terrain
  kAbsolute,          // above sea level (Google Earth: EGM96)
};

struct KmlWaypoints {
  // position = (longitude deg, latitude deg, altitude m as written);
  // heading_rad / gimbal_pitch_rad from a Placemark's ExtendedData
  // "heading_deg" / "gimbal_pitch_deg" (what vantage's KML export writes;
  // the heading is from true north, which is grid north of EPSG:4326).
  std::vector<Waypoint> waypoints;
  KmlAltitudeMode altitude_mode = KmlAltitudeMode::kClampToGround;
  // The scene CRS the waypoints are in: "EPSG:4326+5773" (EGM96 heights)
  // for absolute altitudes, "EPSG:4326" otherwise (heights relative to
  // the ground / takeoff, or none).
  std::string crs;
};

// Waypoints, in document order: every Point Placemark (also inside a
// MultiGeometry), or, in a document without Point placemarks, the vertices
// of its LineStrings. Placemarks whose ExtendedData "role" is home, takeoff,
// return or transit (vantage's own export of a mission's non-survey
// points) are skipped. Refused (InvalidArgument, naming the line): a
// Polygon or LinearRing (an area to survey, not waypoints: plan it as a
// survey and upload the viewpoints), Model and gx:Track geometries, mixed
// altitude modes, malformed coordinates (not lon,lat[,alt]; out of range;
// not finite), a DOCTYPE (no entity expansion), nesting deeper than
// kMaxKmlDepth, more than kMaxWaypoints, input over kMaxKmlBytes, XML
// errors (truncated, bad bytes) and a document with no waypoints.
absl::StatusOr<KmlWaypoints> ReadKmlWaypoints(std::string_view kml);

}  // namespace vantage::io
