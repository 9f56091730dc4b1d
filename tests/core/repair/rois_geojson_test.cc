#include "core/repair/rois_geojson.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using Json = nlohmann::json;
using ::vantage::testing::StatusIs;

// Amersfoort, the origin of the RD grid: (155000, 463000) is 52.15517 N,
// 5.38721 E (Kadaster's published value, to 1e-5 deg).
constexpr double kLat = 52.15517, kLon = 5.38721;

geometry::Ring2 Square(double x0, double y0, double side, bool ccw) {
  geometry::Ring2 r = {
      {x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
  if (!ccw) std::reverse(r.begin(), r.end());
  return r;
}

// Twice the signed area of a closed GeoJSON ring (last == first).
double SignedArea2(const Json& ring) {
  double a = 0;
  for (size_t i = 0; i + 1 < ring.size(); ++i) {
    a += ring[i][0].get<double>() * ring[i + 1][1].get<double>() -
         ring[i + 1][0].get<double>() * ring[i][1].get<double>();
  }
  return a;
}

// One ROI: a 20 m square at the RD origin with a 4 m hole, as
// TraceOutline gives it (outer counter-clockwise, hole clockwise); one
// with two squares touching nowhere (a MultiPolygon).
RepairResult TwoRois(bool reversed = false) {
  RepairResult r;
  detect::Roi a;
  a.building_id = "NL.IMBAG.Pand.1";
  a.kind = detect::ErrorKind::kNoData;
  a.area_m2 = 384;
  a.polygon = {Square(155000.123456789, 463000.987654321, 20, !reversed),
               Square(155008, 463008, 4, reversed)};
  detect::Roi b;
  b.building_id = "NL.IMBAG.Pand.2";
  b.polygon = {Square(155100, 463100, 5, true),
               Square(155200, 463100, 5, true)};
  r.detection.rois = {a, b};
  detect::RoiCluster c;
  c.members = {0, 1};
  r.clusters = {c};
  return r;
}

void ExpectRfc7946(const Json& doc) {
  EXPECT_EQ(doc["type"], "FeatureCollection");
  EXPECT_FALSE(doc.contains("crs"));       // RFC 7946 section 4
  EXPECT_FALSE(doc.contains("crs_name"));  // the old made-up member
  ASSERT_EQ(doc["features"].size(), 2u);
  const Json& poly = doc["features"][0]["geometry"];
  EXPECT_EQ(poly["type"], "Polygon");
  ASSERT_EQ(poly["coordinates"].size(), 2u);
  const Json& outer = poly["coordinates"][0];
  const Json& hole = poly["coordinates"][1];
  // Right-hand rule (section 3.1.6): exterior counter-clockwise, holes
  // clockwise, in lon/lat.
  EXPECT_GT(SignedArea2(outer), 0);
  EXPECT_LT(SignedArea2(hole), 0);
  for (const Json* ring : {&outer, &hole}) {
    ASSERT_EQ(ring->size(), 5u);
    EXPECT_EQ(ring->front(), ring->back());  // closed
    for (const Json& p : *ring) {
      const double lon = p[0].get<double>(), lat = p[1].get<double>();
      EXPECT_NEAR(lon, kLon, 1e-3);  // within ~100 m of the origin
      EXPECT_NEAR(lat, kLat, 1e-3);
      // Rounded to 1e-8 degrees.
      EXPECT_NEAR(lon * 1e8, std::round(lon * 1e8), 1e-4);
      EXPECT_NEAR(lat * 1e8, std::round(lat * 1e8), 1e-4);
    }
  }
  // The outer ring's south-west corner, about 0.12 m east and 0.99 m
  // north of the origin.
  double min_lon = 1e9, min_lat = 1e9;
  for (const Json& p : outer) {
    min_lon = std::min(min_lon, p[0].get<double>());
    min_lat = std::min(min_lat, p[1].get<double>());
  }
  EXPECT_NEAR(min_lon, kLon, 2e-5);
  EXPECT_NEAR(min_lat, kLat, 2e-5);
  const Json& multi = doc["features"][1]["geometry"];
  EXPECT_EQ(multi["type"], "MultiPolygon");
  ASSERT_EQ(multi["coordinates"].size(), 2u);
  for (const Json& p : multi["coordinates"]) {
    ASSERT_EQ(p.size(), 1u);
    EXPECT_GT(SignedArea2(p[0]), 0);
  }
  EXPECT_EQ(doc["features"][0]["properties"]["building_id"], "NL.IMBAG.Pand.1");
  EXPECT_EQ(doc["features"][0]["properties"]["kind"], "no_data");
  EXPECT_EQ(doc["features"][1]["properties"]["cluster"], 0);
}

TEST(RoisGeoJson, IsRfc7946InWgs84) {
  for (const char* crs : {"EPSG:28992", "EPSG:7415"}) {
    auto text = RoisGeoJson(TwoRois(), crs);
    ASSERT_OK(text);
    ExpectRfc7946(Json::parse(*text));
  }
}

TEST(RoisGeoJson, FixesTheWindingOfOutlinesDrawnTheOtherWay) {
  auto text = RoisGeoJson(TwoRois(/*reversed=*/true), "EPSG:28992");
  ASSERT_OK(text);
  ExpectRfc7946(Json::parse(*text));
}

TEST(RoisGeoJson, RefusesLocalScenes) {
  EXPECT_THAT(RoisGeoJson(TwoRois(), "LOCAL"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("LOCAL")));
}

TEST(RoisSceneCrsGeoJson, KeepsSceneCoordinatesWithANamedCrs) {
  const Json doc = Json::parse(RoisSceneCrsGeoJson(TwoRois(), "EPSG:7415"));
  EXPECT_EQ(doc["crs"], Json::parse(R"({"type": "name", "properties":
      {"name": "urn:ogc:def:crs:EPSG::7415"}})"));
  const Json& outer = doc["features"][0]["geometry"]["coordinates"][0];
  // The outline as detected, unrounded, first vertex repeated.
  const geometry::Ring2 in = TwoRois().detection.rois[0].polygon[0];
  ASSERT_EQ(outer.size(), in.size() + 1);
  for (size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(outer[i][0].get<double>(), in[i].x());
    EXPECT_EQ(outer[i][1].get<double>(), in[i].y());
  }
  EXPECT_EQ(outer.back(), outer.front());
  const Json local = Json::parse(RoisSceneCrsGeoJson(TwoRois(), "LOCAL"));
  ASSERT_TRUE(local.contains("crs"));
  EXPECT_TRUE(local["crs"].is_null());  // GeoJSON 2008: no CRS assumed
}

TEST(RoisEventGeoJson, Wgs84UnlessTheSceneIsLocal) {
  auto geo = RoisEventGeoJson(TwoRois(), "EPSG:28992");
  ASSERT_OK(geo);
  ExpectRfc7946(Json::parse(*geo));
  auto local = RoisEventGeoJson(TwoRois(), "LOCAL");
  ASSERT_OK(local);
  EXPECT_EQ(*local, RoisSceneCrsGeoJson(TwoRois(), "LOCAL"));
}

}  // namespace
}  // namespace vantage::repair
