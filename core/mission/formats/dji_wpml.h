#pragma once

// DJI WPML (Waypoint Markup Language) KMZ export and import: DJI Pilot 2 /
// FlightHub 2 missions for the enterprise drones (M30, M3E, M350, ...).
// Thread safety: pure functions (libzip and expat objects are local).

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mission/formats/common.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission {

// One KMZ per sortie (suffix ".sortie1", ... when there are several; each
// ends with finishAction goHome) holding wpmz/template.kml and
// wpmz/waylines.wpml, namespace http://www.dji.com/wpmz/1.0.2, element
// order as DJI Pilot 2 writes it. One Placemark per survey/transit
// waypoint (index from 0): executeHeight, waypointSpeed, true heading in
// (-180, 180] (smoothTransition), stop-at-point turns, and for survey
// waypoints an actionGroup gimbalRotate (pitch) [+ hover hold_s] +
// takePhoto. Heights per options.dji_height_mode (WPML's wayline
// executeHeightMode knows only WGS84 and relativeToStartPoint):
//   kRelativeToStartPoint: relative_to_home_m in both files;
//   kWgs84: ellipsoidal_m as the wayline's executeHeight (template:
//     relativeToStartPoint heights, ellipsoidHeight beside them);
//   kEgm96: the template's heightMode EGM96 with amsl_m (only when
//     Mission::amsl_datum is EGM96), the wayline in WGS84 with
//     ellipsoidal_m, as Pilot 2 converts EGM96 templates itself.
// FailedPrecondition naming the missing reference (or the non-EGM96 datum)
// otherwise, and without WGS84 positions.
absl::StatusOr<std::vector<MissionFile>> ExportDjiWpml(
    const Mission& mission, const ExportOptions& options);

namespace formats {

// Limits of KMZ reading (zip bombs): entries, and the uncompressed size of
// all entries together, checked from the central directory before any
// inflation and again while inflating.
inline constexpr int64_t kMaxKmzEntries = 4096;
inline constexpr uint64_t kMaxKmzUncompressedBytes = 64ull * 1024 * 1024;

// Reads the waylines.wpml of a KMZ (wpmz/waylines.wpml, any WPML version):
// every Folder's Placemarks in order, lon/lat from Point/coordinates,
// executeHeight in the Folder's executeHeightMode (WGS84 ellipsoidal,
// relativeToStartPoint, EGM96; realTimeFollowSurface: above ground),
// heading from waypointHeadingAngle unless the mode is followWayline
// without waypointHeadingAngleEnable, gimbal pitch from the first
// gimbalRotate (pitch enabled) or orientedShoot action, photos from
// takePhoto / orientedShoot, hold from hover. A DOCTYPE is refused (no
// entity expansion). InvalidArgument for a broken zip or XML, missing
// elements, mixed height modes, and beyond the limits above (checked before
// inflating).
absl::StatusOr<ImportedMission> ReadDjiWpml(std::string_view kmz_bytes);

// The XML part alone (a waylines.wpml document).
absl::StatusOr<ImportedMission> ReadWaylinesWpml(std::string_view xml);

}  // namespace formats
}  // namespace vantage::mission
