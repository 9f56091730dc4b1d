#include "core/io/waypoints_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>
#include <sstream>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;

absl::StatusOr<std::vector<Waypoint>> Csv(const std::string& text) {
  std::istringstream in(text);
  return ReadWaypointsCsv(in);
}
absl::StatusOr<std::vector<Waypoint>> Geo(const std::string& text) {
  std::istringstream in(text);
  return ReadWaypointsGeoJson(in);
}

TEST(ReadWaypointsCsv, ReadsRequiredAndOptionalColumnsInAnyOrder) {
  auto w =
      Csv("z, x "
          ",y,gimbal_pitch_deg,heading_deg\r\n3,1,2,-45,90\n\n6,4,5,-90,180\n");
  ASSERT_OK(w);
  ASSERT_EQ(w->size(), 2u);
  EXPECT_EQ((*w)[0].position, Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(*(*w)[0].heading_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(*(*w)[0].gimbal_pitch_rad, -std::numbers::pi / 4, 1e-12);
  EXPECT_EQ((*w)[1].position, Eigen::Vector3d(4, 5, 6));
}

TEST(ReadWaypointsCsv, OptionalColumnsMayBeAbsent) {
  auto w = Csv("x,y,z\n1.5,2.5,-3e2\n");
  ASSERT_OK(w);
  EXPECT_EQ((*w)[0].position, Eigen::Vector3d(1.5, 2.5, -300));
  EXPECT_FALSE((*w)[0].heading_rad.has_value());
}

TEST(ReadWaypointsCsv, ReadsTheShippedDemoFile) {
  auto w = ReadWaypointsFile(
      ::vantage::testing::RepoFile("data/demo/delft_roof_waypoints.csv"),
      WaypointFormat::kCsv);
  ASSERT_OK(w);
  EXPECT_EQ(w->size(), 160u);
}

TEST(ReadWaypointsCsv, RejectsEmptyInput) {
  EXPECT_THAT(Csv(""), StatusIs(absl::StatusCode::kInvalidArgument,
                                HasSubstr("empty file")));
  EXPECT_THAT(Csv("\n\n"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
}

TEST(ReadWaypointsCsv, RejectsHeaderWithoutRows) {
  EXPECT_THAT(Csv("x,y,z\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                       HasSubstr("no waypoints")));
}

TEST(ReadWaypointsCsv, NamesMissingColumns) {
  EXPECT_THAT(Csv("x,y\n1,2\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                          HasSubstr("lacks column(s) z")));
}

TEST(ReadWaypointsCsv, RejectsUnknownAndRepeatedColumns) {
  EXPECT_THAT(Csv("x,y,z,heading\n1,2,3,4\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("unknown column 'heading'")));
  EXPECT_THAT(
      Csv("x,y,z,x\n1,2,3,4\n"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("repeated")));
}

TEST(ReadWaypointsCsv, RejectsBadNumbersWithLineAndColumn) {
  EXPECT_THAT(Csv("x,y,z\n1,2,3\n1,abc,3\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 3 (byte offset 12), column 2: 'abc'")));
  EXPECT_THAT(Csv("x,y,z\n1,2,3x\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a finite number")));
  EXPECT_THAT(Csv("x,y,z\n1,,3\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                             HasSubstr("column 2")));
}

TEST(ReadWaypointsCsv, RejectsNanAndInfinity) {
  EXPECT_THAT(Csv("x,y,z\nnan,2,3\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a finite number")));
  EXPECT_THAT(Csv("x,y,z\n1,inf,3\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a finite number")));
  EXPECT_THAT(Csv("x,y,z\n1,2,1e999\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a finite number")));
}

TEST(ReadWaypointsCsv, RejectsWrongFieldCount) {
  EXPECT_THAT(Csv("x,y,z\n1,2\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("2 fields, header has 3")));
}

TEST(ReadWaypointsCsv, RejectsHugeLineWithoutReadingItWhole) {
  std::string text = "x,y,z\n" + std::string(10 * 1024 * 1024, '1') + ",2,3\n";
  EXPECT_THAT(
      Csv(text),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("line 2 (byte offset 6) is longer than 4096 bytes")));
}

TEST(ReadWaypointsCsv, RejectsGimbalPitchOutOfRange) {
  EXPECT_THAT(
      Csv("x,y,z,gimbal_pitch_deg\n1,2,3,-120\n"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("[-90, 90]")));
}

TEST(ReadWaypointsGeoJson, ReadsFeatureCollectionOfPoints) {
  auto w = Geo(R"({"type":"FeatureCollection","features":[
      {"type":"Feature","geometry":{"type":"Point","coordinates":[1,2,3]},
       "properties":{"heading_deg":90}},
      {"type":"Feature","geometry":{"type":"MultiPoint","coordinates":[[4,5,6],[7,8,9]]},
       "properties":null}]})");
  ASSERT_OK(w);
  ASSERT_EQ(w->size(), 3u);
  EXPECT_EQ((*w)[2].position, Eigen::Vector3d(7, 8, 9));
  EXPECT_NEAR(*(*w)[0].heading_rad, std::numbers::pi / 2, 1e-12);
}

TEST(ReadWaypointsGeoJson, ReadsBareGeometry) {
  auto w = Geo(R"({"type":"Point","coordinates":[1,2,3]})");
  ASSERT_OK(w);
  EXPECT_EQ(w->size(), 1u);
}

TEST(ReadWaypointsGeoJson, RejectsMalformedDocuments) {
  EXPECT_THAT(Geo(""),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
  EXPECT_THAT(Geo("{\"type\": \"FeatureCollection\", \"features\": [}"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("at byte offset")));
  EXPECT_THAT(Geo("[1,2,3]"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("type")));
  EXPECT_THAT(
      Geo(R"({"type":"FeatureCollection"})"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("features")));
  EXPECT_THAT(
      Geo(R"({"type":"FeatureCollection","features":[]})"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no waypoints")));
}

TEST(ReadWaypointsGeoJson, RejectsBadCoordinates) {
  EXPECT_THAT(Geo(R"({"type":"Point","coordinates":[1,2]})"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("exactly [x, y, z]")));
  EXPECT_THAT(Geo(R"({"type":"Point","coordinates":[1,"2",3]})"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("coordinates[1]")));
  EXPECT_THAT(Geo(R"({"type":"LineString","coordinates":[[1,2,3],[4,5,6]]})"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a waypoint")));
  EXPECT_THAT(
      Geo(R"({"type":"FeatureCollection","features":[{"type":"Feature","geometry":null}]})"),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("features[0]: Feature without geometry")));
}

TEST(ReadWaypointsGeoJson, RejectsHostileDocumentsWithoutThrowing) {
  const auto no_throw = [](const std::string& text) {
    try {
      return Geo(text);
    } catch (const std::exception& e) {
      return absl::StatusOr<std::vector<Waypoint>>(
          absl::InternalError(std::string("threw: ") + e.what()));
    }
  };
  struct Case {
    std::string text;
    std::string message;
  };
  const std::vector<Case> cases = {
      {R"({"type": 5})", "type"},
      {R"({"type":"FeatureCollection","features":{}})", "features"},
      {R"({"type":"FeatureCollection","features":[5]})",
       "features[0]: expected a Feature"},
      {R"({"type":"FeatureCollection","features":[{"type":5}]})",
       "features[0].type: expected a string"},
      {R"({"type":"FeatureCollection","features":[[1,2]]})",
       "features[0]: expected a Feature"},
      {R"({"type":"Feature","geometry":5})", "feature.geometry"},
      {R"({"type":"Feature","geometry":{"type":["Point"]}})",
       "feature.geometry.type: expected a string"},
      {R"({"type":"Feature","properties":[1],)"
       R"("geometry":{"type":"Point","coordinates":[1,2,3]}})",
       "feature.properties: expected an object"},
      {R"({"type":"Feature","properties":{"heading_deg":"north"},)"
       R"("geometry":{"type":"Point","coordinates":[1,2,3]}})",
       "feature.properties.heading_deg: expected a number"},
      {R"({"type":"Point","coordinates":"1,2,3"})", "coordinates"},
      {R"({"type":"Point","coordinates":[1,2,[3]]})", "coordinates[2]"},
      {R"({"type":"Point","coordinates":[1,2,1e400]})", "number overflow"},
      {R"({"type":"MultiPoint","coordinates":[[1,2,3],5]})", "coordinates[1]"},
      {R"({"type":"MultiPoint","coordinates":{"a":[1,2,3]}})",
       "MultiPoint coordinates must be an array"},
  };
  for (const Case& c : cases) {
    const auto w = no_throw(c.text);
    EXPECT_THAT(
        w, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.text << "\n  gave: " << w.status();
  }
}

TEST(ReadWaypointsGeoJson, RefusesDeepNesting) {
  EXPECT_THAT(Geo(std::string(100000, '[')),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(Geo(R"({"type":"Point","coordinates":[1,2,3],"x":)" +
                  std::string(100000, '[') + std::string(100000, ']') + "}"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("nested deeper than")));
}

TEST(ReadWaypointsCsv, NamesTheLineOfANonFiniteCoordinate) {
  EXPECT_THAT(Csv("x,y,z\n1,2,3\n1,2,-inf\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 3 (byte offset 12), column 3")));
}

TEST(ParseWaypointFormat, KnowsCsvAndGeoJson) {
  EXPECT_EQ(*ParseWaypointFormat("CSV"), WaypointFormat::kCsv);
  EXPECT_EQ(*ParseWaypointFormat("geojson"), WaypointFormat::kGeoJson);
  EXPECT_EQ(*ParseWaypointFormat("kml"), WaypointFormat::kKml);
  EXPECT_THAT(ParseWaypointFormat("gpx"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("gpx")));
}

TEST(ReadWaypointsFile, MissingFileIsNotFound) {
  EXPECT_THAT(ReadWaypointsFile("/nonexistent/x.csv", WaypointFormat::kCsv),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("cannot open")));
}

}  // namespace
}  // namespace vantage::io
