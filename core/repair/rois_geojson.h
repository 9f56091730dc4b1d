#pragma once

// The repair job's ROIs as GeoJSON, in the two forms GIS tools read:
//  - RFC 7946 (the "rois.geojson" artifact and the "rois" event): WGS84
//    longitude/latitude in degrees, no `crs` member (RFC 7946 section 4),
//    exterior rings counter-clockwise and holes clockwise (section 3.1.6),
//    coordinates rounded to 1e-8 degrees (about 1 mm; section 11.2 asks
//    for no more precision than the data has);
//  - the scene CRS ("rois.scene-crs.geojson"): the detected outlines as
//    computed (scene CRS units, unrounded), declared with the GeoJSON 2008
//    named-CRS member {"type": "name", "properties": {"name":
//    "urn:ogc:def:crs:EPSG::<code>"}}, or `"crs": null` ("no CRS can be
//    assumed", GeoJSON 2008 section 3) for a LOCAL scene.
// An ROI whose outline has one outer ring is a Polygon; several outer rings
// (cells touching only at a corner) make a MultiPolygon, each hole with the
// outer ring that contains it. Properties: roi, building_id, kind, area_m2,
// mean/max_deviation_m, roof_height_m, cluster.
//
// Thread safety: pure functions of their arguments.

#include <string>

#include "absl/status/statusor.h"
#include "core/repair/repair_pipeline.h"

namespace vantage::repair {

// RFC 7946 GeoJSON of the ROIs of `result`, whose outlines are in `crs`
// (EPSG:<code>). InvalidArgument for a LOCAL scene (no WGS84 exists) or if
// PROJ cannot convert a vertex.
absl::StatusOr<std::string> RoisGeoJson(const RepairResult& result,
                                        const std::string& crs);

// The same features in the scene CRS, with the named-CRS member.
std::string RoisSceneCrsGeoJson(const RepairResult& result,
                                const std::string& crs);

// What the "rois" intermediate event carries: RoisGeoJson, or for a LOCAL
// scene RoisSceneCrsGeoJson (the only form there is).
absl::StatusOr<std::string> RoisEventGeoJson(const RepairResult& result,
                                             const std::string& crs);

}  // namespace vantage::repair
