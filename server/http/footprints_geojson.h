#pragma once

// GET /scenes/{id}/footprints (docs/rest.md): GetSceneFootprints as a
// GeoJSON FeatureCollection in the scene's CRS, the way the repair job's
// "rois.scene-crs.geojson" is written: coordinates as the API gives them
// (scene CRS units, unrounded), the CRS declared with the GeoJSON 2008
// named-CRS member {"type": "name", "properties": {"name":
// "urn:ogc:def:crs:EPSG::<code>"}}, or `"crs": null` for a LOCAL scene.
// RFC 7946 has no CRS member and wants WGS84; a scene CRS is what a GIS
// and the dashboard (which converts with proj4) need without a loss.
//
// Each feature: `id` and `properties.id` the footprint's id (a building's
// CityJSON id, ...), `properties.scene` the scene id; geometry Polygon,
// MultiPolygon (a footprint of several polygons), LineString or Point.
// Rings are closed (RFC 7946 section 3.1.6), exterior counter-clockwise,
// holes clockwise. Foreign members as OGC API - Features names them:
// `numberReturned`, `numberMatched` (the scene's features), plus
// `truncated`, `source` (buildings, mesh-silhouette, point-coverage, bbox,
// waypoint-path, camera-positions), `scene` and `links`.
//
// Thread safety: a pure function.

#include <nlohmann/json.hpp>

#include "vantage/v1/scene.pb.h"

namespace vantage::server::http {

nlohmann::json FootprintsGeoJson(const v1::GetSceneFootprintsResponse& r);

}  // namespace vantage::server::http
