#include "core/mission/formats/import.h"

#include <fstream>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/kml_waypoints.h"
#include "core/mission/formats/common.h"
#include "core/mission/formats/dji_wpml.h"
#include "core/mission/formats/litchi_csv.h"
#include "core/mission/formats/mavlink_wpl.h"
#include "core/mission/formats/qgc_plan.h"

namespace vantage::mission::formats {

namespace {

// A mission file whole, refusing more than the readers' cap.
absl::StatusOr<std::string> ReadCapped(std::istream& in) {
  std::string text;
  char block[64 * 1024];
  while (in.read(block, sizeof(block)) || in.gcount() > 0) {
    text.append(block, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxMissionFileBytes) {
      return absl::InvalidArgumentError(StrCat(
          "mission file larger than ", kMaxMissionFileBytes >> 20, " MiB"));
    }
  }
  return text;
}

}  // namespace

absl::StatusOr<io::WaypointFile> ReadSceneWaypoints(std::istream& in,
                                                    io::WaypointFormat format) {
  absl::StatusOr<ImportedMission> imported;
  switch (format) {
    case io::WaypointFormat::kCsv:
    case io::WaypointFormat::kGeoJson:
      return io::ReadWaypointsWithCrs(in, format);
    case io::WaypointFormat::kQgcPlan:
    case io::WaypointFormat::kMavlinkWpl:
    case io::WaypointFormat::kDjiWpml:
    case io::WaypointFormat::kLitchiCsv:
    case io::WaypointFormat::kKml:
      break;
  }
  ASSIGN_OR_RETURN(const std::string text, ReadCapped(in));
  if (format == io::WaypointFormat::kKml) {
    // Google Earth / GIS placemarks (core/io/kml_waypoints.h).
    ASSIGN_OR_RETURN(io::KmlWaypoints kml, io::ReadKmlWaypoints(text));
    io::WaypointFile out;
    out.waypoints = std::move(kml.waypoints);
    // Absolute KML altitudes are EGM96 heights: WGS 84 + EGM96 height, as
    // the other imports name it.
    out.crs = kml.altitude_mode == io::KmlAltitudeMode::kAbsolute
                  ? std::string("EPSG:9707")
                  : kml.crs;
    return out;
  }
  switch (format) {
    case io::WaypointFormat::kQgcPlan:
      imported = ReadQgcPlan(text);
      break;
    case io::WaypointFormat::kMavlinkWpl:
      imported = ReadMavlinkWpl(text);
      break;
    case io::WaypointFormat::kDjiWpml:
      imported = ReadDjiWpml(text);
      break;
    case io::WaypointFormat::kLitchiCsv:
      imported = ReadLitchiCsv(text);
      break;
    case io::WaypointFormat::kCsv:
    case io::WaypointFormat::kGeoJson:
    case io::WaypointFormat::kKml:
      return absl::InternalError("unreachable waypoint format");
  }
  if (!imported.ok()) return imported.status();
  return ToSceneWaypoints(*imported);
}

absl::StatusOr<io::WaypointFile> ReadSceneWaypointsFile(
    const std::string& path, io::WaypointFormat format) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadSceneWaypoints(in, format);
}

}  // namespace vantage::mission::formats
