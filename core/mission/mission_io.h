#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission {

// Every format a mission exports to (API, CLI: their names below).
enum class MissionFormat {
  kJson,        // "json": vantage.mission.v1 (this file)
  kCsv,         // "csv": one row per waypoint (this file)
  kQgcPlan,     // "qgc-plan": QGroundControl .plan (formats/qgc_plan.h)
  kMavlinkWpl,  // "mavlink-wpl": QGC WPL 110 (formats/mavlink_wpl.h)
  kDjiWpml,     // "dji-wpml": DJI WPML KMZ (formats/dji_wpml.h)
  kLitchiCsv,   // "litchi-csv": Litchi CSV, parts (formats/litchi_csv.h)
  kGeoJson,     // "geojson": RFC 7946 (this file)
  kKml,         // "kml": KML 2.2 (this file)
};
inline constexpr std::array<MissionFormat, 8> kAllMissionFormats = {
    MissionFormat::kJson,    MissionFormat::kCsv,
    MissionFormat::kQgcPlan, MissionFormat::kMavlinkWpl,
    MissionFormat::kDjiWpml, MissionFormat::kLitchiCsv,
    MissionFormat::kGeoJson, MissionFormat::kKml};

// The format's name ("qgc-plan", ...).
std::string_view MissionFormatName(MissionFormat format);
// A name above (any case); InvalidArgument naming the known formats
// otherwise.
absl::StatusOr<MissionFormat> ParseMissionFormat(std::string_view name);
// Media type and file extension (without the dot) of the format's files.
std::string_view MediaType(MissionFormat format);
std::string_view FileExtension(MissionFormat format);

// The vantage mission JSON document ("format": "vantage.mission.v1"):
// angles in degrees, coordinates in the scene CRS and WGS84, home, heights
// per reference, true headings, sorties, ETAs. It is also how missions are
// stored, so MissionFromJson(MissionToJson(m)) == m up to degree/radian
// rounding. Documents written before home/heights/sorties existed still
// read (defaults: home at the origin from kFirstWaypointDatum, heights
// relative_to_home_m = relative_altitude_m, true heading = grid heading,
// one sortie).
std::string MissionToJson(const Mission& mission);
absl::StatusOr<Mission> MissionFromJson(std::string_view json);

// One row per waypoint with a header row; angles in degrees (heading_deg is
// the grid heading, true_heading_deg the true one); actions separated by
// '|'; heights that are unavailable are empty fields.
std::string MissionToCsv(const Mission& mission);

// RFC 7946 GeoJSON FeatureCollection (WGS84 longitude/latitude, degrees;
// the third coordinate is the ellipsoidal height, RFC 7946 sec. 4, and is
// left out where the mission has none): a "route" LineString for the whole
// flight, a "sortie" LineString per sortie when there are several, a
// "home" Point, and a Point per waypoint with properties index, role,
// source_index, drone, sortie, eta_s, hold_s, heading_deg (true),
// grid_heading_deg, gimbal_pitch_deg, height_relative_to_home_m,
// height_amsl_m, height_ellipsoidal_m (null where unavailable) and the
// heights' references. FailedPrecondition for a LOCAL mission (no WGS84).
absl::StatusOr<std::string> MissionToGeoJson(const Mission& mission);

// KML 2.2: a Document with the mission's metadata, a home Placemark and a
// Folder per sortie holding the sortie's LineString and one Point
// Placemark per waypoint with ExtendedData (the GeoJSON properties).
// altitudeMode "absolute" (KML: above sea level) with the AMSL heights when
// the mission has them, otherwise "relativeToGround" with heights relative
// to home (stated in the file). FailedPrecondition for a LOCAL mission.
absl::StatusOr<std::string> MissionToKml(const Mission& mission);

// The mission in `format`: one file, or several (Litchi parts). The
// qgc-plan, mavlink-wpl, dji-wpml and litchi-csv exporters live in
// core/mission/formats/. Errors are the exporter's (FailedPrecondition for
// a mission the format cannot express, e.g. LOCAL missions in GIS
// formats).
absl::StatusOr<std::vector<MissionFile>> ExportMission(
    const Mission& mission, MissionFormat format,
    const ExportOptions& options = {});

}  // namespace vantage::mission
