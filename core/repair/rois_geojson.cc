#include "core/repair/rois_geojson.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geometry/polygon.h"

namespace vantage::repair {

namespace {

using Json = nlohmann::json;
// Maps a scene-CRS plan point to output coordinates.
using MapPoint =
    std::function<absl::StatusOr<Eigen::Vector2d>(const Eigen::Vector2d&)>;

// A closed GeoJSON linear ring; with `ccw` set, reversed if needed so that
// its signed area (in output coordinates) has that orientation.
absl::StatusOr<Json> RingJson(const geometry::Ring2& ring, const MapPoint& map,
                              std::optional<bool> ccw) {
  geometry::Ring2 out;
  out.reserve(ring.size());
  for (const auto& p : ring) {
    ASSIGN_OR_RETURN(const Eigen::Vector2d q, map(p));
    out.push_back(q);
  }
  if (ccw && (geometry::SignedArea(out) > 0) != *ccw)
    std::reverse(out.begin(), out.end());
  Json coords = Json::array();
  for (const auto& q : out) coords.push_back({q.x(), q.y()});
  coords.push_back({out[0].x(), out[0].y()});
  return coords;
}

absl::StatusOr<Json> GeometryJson(const std::vector<geometry::Ring2>& rings,
                                  const MapPoint& map, bool enforce_winding) {
  Json polygons = Json::array();
  for (const auto& group : geometry::GroupRings(rings)) {
    Json polygon = Json::array();
    for (size_t k = 0; k < group.size(); ++k) {
      std::optional<bool> ccw;
      if (enforce_winding) ccw = k == 0;
      ASSIGN_OR_RETURN(Json ring, RingJson(*group[k], map, ccw));
      polygon.push_back(std::move(ring));
    }
    polygons.push_back(std::move(polygon));
  }
  if (polygons.size() == 1)
    return Json{{"type", "Polygon"}, {"coordinates", polygons[0]}};
  return Json{{"type", "MultiPolygon"}, {"coordinates", polygons}};
}

absl::StatusOr<Json> Features(const RepairResult& result, const MapPoint& map,
                              bool enforce_winding) {
  std::vector<int> cluster_of(result.detection.rois.size(), -1);
  for (size_t c = 0; c < result.clusters.size(); ++c) {
    for (const int m : result.clusters[c].members)
      cluster_of[static_cast<size_t>(m)] = static_cast<int>(c);
  }
  Json features = Json::array();
  for (size_t i = 0; i < result.detection.rois.size(); ++i) {
    const detect::Roi& r = result.detection.rois[i];
    ASSIGN_OR_RETURN(Json geometry,
                     GeometryJson(r.polygon, map, enforce_winding));
    features.push_back({{"type", "Feature"},
                        {"geometry", std::move(geometry)},
                        {"properties",
                         {{"roi", i},
                          {"building_id", r.building_id},
                          {"kind", std::string(detect::ErrorKindName(r.kind))},
                          {"area_m2", r.area_m2},
                          {"mean_deviation_m", r.mean_deviation_m},
                          {"max_deviation_m", r.max_deviation_m},
                          {"roof_height_m", r.roof_height_m},
                          {"cluster", cluster_of[i]}}}});
  }
  return features;
}

// 1e-8 degrees: about 1.1 mm of latitude, finer than the 0.125 m raster
// the outlines are traced on.
double RoundDeg(double v) { return std::round(v * 1e8) / 1e8; }

}  // namespace

absl::StatusOr<std::string> RoisGeoJson(const RepairResult& result,
                                        const std::string& crs) {
  if (geo::IsLocalCrs(crs)) {
    return absl::InvalidArgumentError(
        "a LOCAL scene has no WGS84 coordinates for RFC 7946 GeoJSON");
  }
  ASSIGN_OR_RETURN(const auto to_wgs84, geo::CrsTransformer::ToWgs84(crs));
  const MapPoint map =
      [&](const Eigen::Vector2d& p) -> absl::StatusOr<Eigen::Vector2d> {
    ASSIGN_OR_RETURN(const Eigen::Vector3d q,
                     to_wgs84->Transform({p.x(), p.y(), 0}));
    return Eigen::Vector2d(RoundDeg(q.x()), RoundDeg(q.y()));
  };
  ASSIGN_OR_RETURN(Json features, Features(result, map, true));
  return Json{{"type", "FeatureCollection"}, {"features", std::move(features)}}
      .dump();
}

std::string RoisSceneCrsGeoJson(const RepairResult& result,
                                const std::string& crs) {
  const MapPoint same =
      [](const Eigen::Vector2d& p) -> absl::StatusOr<Eigen::Vector2d> {
    return p;
  };
  // The identity cannot fail.
  Json features = *Features(result, same, false);
  Json named = nullptr;
  if (!geo::IsLocalCrs(crs)) {
    // "EPSG:7415" -> the OGC URN GeoJSON 2008 section 3.1.1 recommends.
    named = {{"type", "name"},
             {"properties",
              {{"name", StrCat("urn:ogc:def:crs:EPSG::", crs.substr(5))}}}};
  }
  return Json{{"type", "FeatureCollection"},
              {"crs", std::move(named)},
              {"features", std::move(features)}}
      .dump();
}

absl::StatusOr<std::string> RoisEventGeoJson(const RepairResult& result,
                                             const std::string& crs) {
  if (geo::IsLocalCrs(crs)) return RoisSceneCrsGeoJson(result, crs);
  return RoisGeoJson(result, crs);
}

}  // namespace vantage::repair
