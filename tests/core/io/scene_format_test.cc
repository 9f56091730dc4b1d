#include "core/io/scene_format.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/status_matchers.h"

namespace vantage::io {
namespace {

TEST(InferSceneFormat, UsesTheExtensionFirst) {
  EXPECT_EQ(*InferSceneFormat("a.csv", ""), "csv");
  EXPECT_EQ(*InferSceneFormat("delft.city.json", ""), "cityjson");
  EXPECT_EQ(*InferSceneFormat("x.GEOJSON", ""), "geojson");
  EXPECT_EQ(*InferSceneFormat("t.las", ""), "las");
  EXPECT_EQ(*InferSceneFormat("t.city.jsonl", ""), "cityjsonseq");
}

TEST(InferSceneFormat, SniffsTheHeadWithoutAnExtension) {
  EXPECT_EQ(*InferSceneFormat("upload", "x,y,z\n1,2,3\n"), "csv");
  EXPECT_EQ(*InferSceneFormat("upload", " {\"type\":\"FeatureCollection\"}"),
            "geojson");
  EXPECT_EQ(*InferSceneFormat("m.json",
                              "{\"type\":\"CityJSON\",\"version\":\"2.0\"}"),
            "cityjson");
  EXPECT_EQ(
      *InferSceneFormat("upload", std::string("LASF") + std::string(200, '\0')),
      "las");
  std::string laz = std::string("LASF") + std::string(200, '\0');
  laz[104] = static_cast<char>(0x83);
  EXPECT_EQ(*InferSceneFormat("upload", laz), "laz");
}

TEST(InferSceneFormat, MissionFormats) {
  EXPECT_EQ(*InferSceneFormat("m.plan", "{\"fileType\": \"Plan\""), "qgc-plan");
  EXPECT_EQ(*InferSceneFormat("m.waypoints", ""), "mavlink-wpl");
  EXPECT_EQ(*InferSceneFormat("m.txt", "QGC WPL 110\r\n0\t1"), "mavlink-wpl");
  EXPECT_EQ(*InferSceneFormat("m.kmz", "PK\x03\x04"), "dji-wpml");
  EXPECT_EQ(*InferSceneFormat("m.csv", "latitude,longitude,altitude(m),"),
            "litchi-csv");
  EXPECT_EQ(*InferSceneFormat("m.csv", "x,y,z\n"), "csv");
}

TEST(InferSceneFormat, OffMeshesByExtensionOrFirstWord) {
  EXPECT_EQ(*InferSceneFormat("bunny.off", ""), "off");
  EXPECT_EQ(*InferSceneFormat("bunny.OFF", ""), "off");
  EXPECT_EQ(*InferSceneFormat("upload", "OFF\n8 6 0\n"), "off");
  EXPECT_EQ(*InferSceneFormat("upload", "  COFF 3 1 0\n"), "off");
  EXPECT_EQ(*InferSceneFormat("upload", "NOFF\r\n"), "off");
  EXPECT_EQ(*InferSceneFormat("upload", "OFF"), "off");
  // Not an OFF keyword: another word that ends in OFF, or OFF inside.
  EXPECT_FALSE(InferSceneFormat("upload", "TAKEOFF 1 2\n").ok());
  EXPECT_FALSE(InferSceneFormat("upload", "OFFSET 3\n").ok());
}

TEST(InferSceneFormat, FailsClearlyWhenNothingTells) {
  EXPECT_THAT(InferSceneFormat("blob", "\x01\x02garbage"),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("--format")));
}

TEST(InferCameraPoseFormat, ByExtensionThenByTheAngleColumns) {
  EXPECT_EQ(*InferCameraPoseFormat("prior.CSV", ""), "csv");
  EXPECT_EQ(*InferCameraPoseFormat("cams.txt", "# Cameras"), "txt");
  EXPECT_EQ(*InferCameraPoseFormat("upload", "#Label X Y Z Omega Phi Kappa"),
            "csv");
  EXPECT_EQ(*InferCameraPoseFormat("upload", "id,x,y,z,yaw,pitch,roll\n"),
            "csv");
  EXPECT_THAT(InferCameraPoseFormat("upload", "x,y,z\n1,2,3\n"),
              ::vantage::testing::StatusIs(
                  absl::StatusCode::kInvalidArgument,
                  ::testing::HasSubstr("camera-pose file 'upload'")));
  // The waypoint inference does not change (",x," reads as a CSV there;
  // the kind's parser then decides).
  EXPECT_EQ(*InferSceneFormat("upload", "x,y,z\n1,2,3\n"), "csv");
  EXPECT_EQ(*InferSceneFormat("upload", "id,x,y,z,yaw,pitch,roll\n"), "csv");
  EXPECT_FALSE(InferSceneFormat("upload", "#Label X Y Z Omega Phi Kappa").ok());
}

}  // namespace
}  // namespace vantage::io
