#include "core/io/kml_waypoints.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "core/common/strings.h"
#include "tests/support/status_matchers.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;

std::string Kml(std::string_view body) {
  return std::string(
             "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<kml xmlns=\"http://www.opengis.net/kml/2.2\"><Document>\n") +
         std::string(body) + "\n</Document></kml>\n";
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ReadKmlWaypoints, PointPlacemarksWithAltitudeModeAndExtendedData) {
  auto r = ReadKmlWaypoints(Kml(R"(
    <Placemark><name>a</name>
      <ExtendedData><Data name="heading_deg"><value>90</value></Data>
        <Data name="gimbal_pitch_deg"><value>-45</value></Data></ExtendedData>
      <Point><altitudeMode>absolute</altitudeMode>
        <coordinates>4.37,52.01,30.5</coordinates></Point></Placemark>
    <Folder><Placemark><Point><altitudeMode>absolute</altitudeMode>
      <coordinates> 4.38,52.02,31 </coordinates></Point></Placemark></Folder>)"));
  ASSERT_OK(r);
  ASSERT_EQ(r->waypoints.size(), 2u);
  EXPECT_EQ(r->altitude_mode, KmlAltitudeMode::kAbsolute);
  EXPECT_EQ(r->crs, "EPSG:4326+5773");
  EXPECT_EQ(r->waypoints[0].position, Eigen::Vector3d(4.37, 52.01, 30.5));
  EXPECT_NEAR(*r->waypoints[0].heading_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(*r->waypoints[0].gimbal_pitch_rad, -std::numbers::pi / 4, 1e-12);
  EXPECT_FALSE(r->waypoints[1].heading_rad.has_value());
}

TEST(ReadKmlWaypoints, LineStringVerticesWhenThereAreNoPoints) {
  auto r = ReadKmlWaypoints(Kml(R"(
    <kml:Placemark xmlns:kml="http://www.opengis.net/kml/2.2"><kml:LineString>
      <kml:coordinates>
        -122.1,47.6 -122.2,47.7,5
      </kml:coordinates></kml:LineString></kml:Placemark>)"));
  ASSERT_OK(r);
  ASSERT_EQ(r->waypoints.size(), 2u);
  EXPECT_EQ(r->altitude_mode, KmlAltitudeMode::kClampToGround);  // default
  EXPECT_EQ(r->crs, "EPSG:4326");
  EXPECT_EQ(r->waypoints[1].position, Eigen::Vector3d(-122.2, 47.7, 5));
}

TEST(ReadKmlWaypoints, SkipsVantageHomeAndTransitPlacemarks) {
  auto r = ReadKmlWaypoints(Kml(R"(
    <Placemark><ExtendedData><Data name="role"><value>home</value></Data>
      </ExtendedData><Point><coordinates>1,2</coordinates></Point></Placemark>
    <Placemark><ExtendedData><Data name="role"><value>survey</value></Data>
      </ExtendedData><Point><coordinates>3,4</coordinates></Point></Placemark>)"));
  ASSERT_OK(r);
  ASSERT_EQ(r->waypoints.size(), 1u);
  EXPECT_EQ(r->waypoints[0].position.x(), 3);
}

// The real QGroundControl test file holds a Polygon: an area to survey,
// refused (not silently turned into its vertices) with a clear message.
TEST(ReadKmlWaypoints, RefusesThePolygonOfQgcsTestFile) {
  const std::string kml = ReadFile(std::string(VANTAGE_SHARED_DATA) +
                                   "/formats/kml/PolygonGood.kml");
  ASSERT_FALSE(kml.empty());
  EXPECT_THAT(ReadKmlWaypoints(kml),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("Polygon is an area, not waypoints")));
}

TEST(ReadKmlWaypoints, RefusesMalformedCoordinates) {
  const auto read = [](std::string_view coords) {
    return ReadKmlWaypoints(
        Kml(StrCat("<Placemark><Point><coordinates>", coords,
                   "</coordinates></Point></Placemark>")));
  };
  for (const char* bad :
       {"4.3", "4.3,52,1,2", "x,52", "4.3,52,nan", "4.3,52,inf", "181,52",
        "4,-91", "", "4.3,,1", "1,2 3,4"}) {
    SCOPED_TRACE(bad);
    EXPECT_THAT(read(bad),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  }
}

TEST(ReadKmlWaypoints, RefusesUnsupportedOrMixedReferences) {
  EXPECT_THAT(
      ReadKmlWaypoints(
          Kml("<Placemark><Point><altitudeMode>relativeToSeaFloor"
              "</altitudeMode><coordinates>1,2</coordinates></Point>"
              "</Placemark>")),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("altitudeMode")));
  EXPECT_THAT(ReadKmlWaypoints(
                  Kml("<Placemark><Point><altitudeMode>absolute</altitudeMode>"
                      "<coordinates>1,2,3</coordinates></Point></Placemark>"
                      "<Placemark><Point><coordinates>1,2,3</coordinates>"
                      "</Point></Placemark>")),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("mix altitude modes")));
  EXPECT_THAT(
      ReadKmlWaypoints(
          Kml("<Placemark><ExtendedData><Data name=\"heading_deg\">"
              "<value>east</value></Data></ExtendedData><Point>"
              "<coordinates>1,2</coordinates></Point></Placemark>")),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("not a number")));
  EXPECT_THAT(
      ReadKmlWaypoints(
          Kml("<Placemark><gx:Track xmlns:gx=\"x\"/></Placemark>")),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("not supported")));
}

TEST(ReadKmlWaypoints, RefusesDocumentsWithoutWaypoints) {
  EXPECT_THAT(ReadKmlWaypoints(Kml("<name>empty</name>")),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("no Point placemarks")));
  EXPECT_THAT(ReadKmlWaypoints(""), StatusIs(absl::StatusCode::kInvalidArgument,
                                             HasSubstr("not well-formed")));
}

TEST(ReadKmlWaypoints, RefusesHostileXml) {
  // Entity expansion ("billion laughs") never starts: no DOCTYPE.
  const std::string laughs =
      "<?xml version=\"1.0\"?><!DOCTYPE kml [<!ENTITY a \"aaaaaaaaaa\">"
      "<!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\">]><kml><Document>"
      "<Placemark><name>&b;</name><Point><coordinates>1,2</coordinates>"
      "</Point></Placemark></Document></kml>";
  EXPECT_THAT(
      ReadKmlWaypoints(laughs),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("DOCTYPE")));
  // Deep nesting.
  std::string deep = "<kml>";
  for (int i = 0; i < 1000; ++i) deep += "<Folder>";
  EXPECT_THAT(
      ReadKmlWaypoints(deep),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("nested deeper")));
  // Over the size limit (checked before parsing).
  EXPECT_THAT(ReadKmlWaypoints(std::string(kMaxKmlBytes + 1, ' ')),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("limit")));
  // Not UTF-8 / not XML.
  EXPECT_THAT(ReadKmlWaypoints(std::string("<kml>\xff\xfe</kml>", 13)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not well-formed")));
}

TEST(ReadKmlWaypoints, TruncationsAndBitFlipsNeverCrash) {
  const std::string good = Kml(
      "<Placemark><ExtendedData><Data name=\"heading_deg\"><value>10</value>"
      "</Data></ExtendedData><Point><altitudeMode>absolute</altitudeMode>"
      "<coordinates>4.37,52.01,30.5</coordinates></Point></Placemark>"
      "<Placemark><LineString><coordinates>1,2 3,4</coordinates></LineString>"
      "</Placemark>");
  ASSERT_OK(ReadKmlWaypoints(good));
  for (size_t n = 0; n < good.size(); n += 7) {
    auto r = ReadKmlWaypoints(good.substr(0, n));
    // A prefix ending inside the document is never well-formed.
    EXPECT_THAT(r, StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_))
        << n;
  }
  std::mt19937 rng(8);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string s = good;
    const size_t at = rng() % s.size();
    s[at] = static_cast<char>(s[at] ^ (1u << (rng() % 8)));
    auto r = ReadKmlWaypoints(s);
    if (r.ok()) {
      for (const Waypoint& w : r->waypoints) {
        EXPECT_LE(std::abs(w.position.x()), 180);
        EXPECT_LE(std::abs(w.position.y()), 90);
        EXPECT_TRUE(std::isfinite(w.position.z()));
      }
    } else {
      EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    }
  }
}

}  // namespace
}  // namespace vantage::io
