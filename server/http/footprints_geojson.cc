#include "server/http/footprints_geojson.h"

#include <algorithm>
#include <cctype>
#include <string>

#include "core/common/strings.h"

namespace vantage::server::http {

namespace {

using Json = nlohmann::json;

// A closed GeoJSON ring or an open position list.
Json Positions(const v1::PlanRing& ring, bool close) {
  Json out = Json::array();
  const int n = std::min(ring.x_size(), ring.y_size());
  for (int i = 0; i < n; ++i) out.push_back({ring.x(i), ring.y(i)});
  if (close && n > 0) out.push_back({ring.x(0), ring.y(0)});
  return out;
}

Json Geometry(const v1::SceneFootprint& f) {
  switch (f.geometry()) {
    case v1::FOOTPRINT_GEOMETRY_LINE_STRING:
      return {{"type", "LineString"},
              {"coordinates", Positions(f.path(), false)}};
    case v1::FOOTPRINT_GEOMETRY_POINT: {
      Json p = Positions(f.path(), false);
      return {{"type", "Point"},
              {"coordinates", p.empty() ? Json::array() : p[0]}};
    }
    default:
      break;
  }
  Json polygons = Json::array();
  for (const auto& poly : f.polygons()) {
    Json rings = Json::array();
    for (const auto& r : poly.rings()) rings.push_back(Positions(r, true));
    polygons.push_back(std::move(rings));
  }
  if (polygons.size() == 1)
    return {{"type", "Polygon"}, {"coordinates", polygons[0]}};
  return {{"type", "MultiPolygon"}, {"coordinates", polygons}};
}

// FOOTPRINT_SOURCE_MESH_SILHOUETTE -> "mesh-silhouette".
std::string SourceName(v1::FootprintSource s) {
  std::string name = v1::FootprintSource_Name(s);
  const std::string prefix = "FOOTPRINT_SOURCE_";
  if (name.starts_with(prefix)) name = name.substr(prefix.size());
  for (char& c : name) {
    c = c == '_' ? '-' : static_cast<char>(std::tolower(c));
  }
  return name;
}

}  // namespace

Json FootprintsGeoJson(const v1::GetSceneFootprintsResponse& r) {
  Json features = Json::array();
  for (const auto& f : r.footprints()) {
    features.push_back(
        {{"type", "Feature"},
         {"id", f.id()},
         {"geometry", Geometry(f)},
         {"properties", {{"id", f.id()}, {"scene", r.scene_id()}}}});
  }
  Json crs = nullptr;
  if (r.crs().starts_with("EPSG:")) {
    // "EPSG:7415" -> the OGC URN GeoJSON 2008 section 3.1.1 recommends.
    crs = {{"type", "name"},
           {"properties",
            {{"name", StrCat("urn:ogc:def:crs:EPSG::", r.crs().substr(5))}}}};
  }
  const std::string self = StrCat("/scenes/", r.scene_id(), "/footprints");
  return {
      {"type", "FeatureCollection"},
      {"crs", std::move(crs)},
      {"scene", r.scene_id()},
      {"source", SourceName(r.source())},
      {"numberReturned", r.feature_count()},
      {"numberMatched", r.total_feature_count()},
      {"truncated", r.truncated()},
      {"links",
       Json::array(
           {{{"href", self}, {"rel", "self"}, {"type", "application/geo+json"}},
            {{"href", StrCat("/scenes/", r.scene_id())},
             {"rel", "collection"},
             {"type", "application/json"}}})},
      {"features", std::move(features)}};
}

}  // namespace vantage::server::http
