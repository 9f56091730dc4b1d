#include "core/mission/mission.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "core/mission/mission_io.h"
#include "tests/support/status_matchers.h"

namespace vantage::mission {
namespace {

using ::testing::HasSubstr;

std::vector<io::Waypoint> Square() {
  std::vector<io::Waypoint> w(4);
  w[0].position = {0, 0, 10};
  w[1].position = {0, 100, 10};
  w[2].position = {100, 100, 12};
  w[3].position = {100, 0, 10};
  w[3].heading_rad = -std::numbers::pi / 2;  // normalised to 270 deg
  w[3].gimbal_pitch_rad = -0.5;
  return w;
}

routing::Route SquareRoute(bool closed) {
  routing::Route r;
  r.order = {0, 1, 2, 3};
  r.closed = closed;
  r.length_m = 400;
  return r;
}

TEST(BuildMission, AddsTakeoffAndReturnAroundSurveyPoints) {
  auto m = BuildMission(Square(), SquareRoute(true), Eigen::Vector3d(0, -10, 0),
                        "LOCAL", nullptr);
  ASSERT_OK(m);
  ASSERT_EQ(m->waypoints.size(), 6u);
  EXPECT_EQ(m->waypoints.front().role, WaypointRole::kTakeoff);
  EXPECT_EQ(m->waypoints.back().role, WaypointRole::kReturn);
  EXPECT_FALSE(m->closed);  // the return is an explicit waypoint
  EXPECT_EQ(m->waypoints[1].source_index, 0);
  EXPECT_THAT(m->waypoints[1].actions,
              ::testing::ElementsAre(ActionType::kTakePhoto));
  EXPECT_TRUE(m->waypoints[0].actions.empty());
  EXPECT_NEAR(m->waypoints[3].relative_altitude_m, 12.0, 1e-12);
}

TEST(BuildMission, HeadingFacesTheNextWaypointUnlessGiven) {
  auto m =
      BuildMission(Square(), SquareRoute(true), std::nullopt, "LOCAL", nullptr);
  ASSERT_OK(m);
  EXPECT_TRUE(m->closed);
  EXPECT_NEAR(m->waypoints[0].heading_rad, 0.0, 1e-12);  // north
  EXPECT_NEAR(m->waypoints[1].heading_rad, std::numbers::pi / 2,
              1e-12);                                                 // east
  EXPECT_NEAR(m->waypoints[2].heading_rad, std::numbers::pi, 1e-12);  // south
  EXPECT_NEAR(m->waypoints[3].heading_rad, 1.5 * std::numbers::pi,
              1e-12);  // given
  EXPECT_NEAR(m->waypoints[3].gimbal_pitch_rad, -0.5, 1e-12);
  EXPECT_NEAR(m->waypoints[0].gimbal_pitch_rad, -std::numbers::pi / 2, 1e-12);
}

TEST(BuildMission, ConvertsToWgs84WhenGivenATransformer) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:28992");
  ASSERT_OK(t);
  auto w = Square();
  for (auto& p : w) p.position += Eigen::Vector3d(85000, 447500, 0);
  auto m =
      BuildMission(w, SquareRoute(true), std::nullopt, "EPSG:28992", t->get());
  ASSERT_OK(m);
  ASSERT_TRUE(m->waypoints[0].geodetic.has_value());
  EXPECT_NEAR(m->waypoints[0].geodetic->latitude_rad * 180 / std::numbers::pi,
              52.01, 0.01);
}

TEST(BuildMission, RejectsARouteThatIsNotAPermutation) {
  routing::Route r = SquareRoute(true);
  r.order = {0, 1, 1, 3};
  EXPECT_THAT(BuildMission(Square(), r, std::nullopt, "LOCAL", nullptr),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           HasSubstr("twice")));
}

TEST(MissionIo, JsonRoundTrips) {
  auto m = BuildMission(Square(), SquareRoute(true), Eigen::Vector3d(1, 2, 3),
                        "LOCAL", nullptr);
  ASSERT_OK(m);
  m->waypoints[1].geodetic = geo::Geodetic{0.9, 0.08};
  auto back = MissionFromJson(MissionToJson(*m));
  ASSERT_OK(back);
  ASSERT_EQ(back->waypoints.size(), m->waypoints.size());
  for (size_t i = 0; i < m->waypoints.size(); ++i) {
    EXPECT_EQ(back->waypoints[i].position, m->waypoints[i].position);
    EXPECT_EQ(back->waypoints[i].role, m->waypoints[i].role);
    EXPECT_NEAR(back->waypoints[i].heading_rad, m->waypoints[i].heading_rad,
                1e-12);
    EXPECT_EQ(back->waypoints[i].geodetic.has_value(),
              m->waypoints[i].geodetic.has_value());
  }
  EXPECT_NEAR(back->waypoints[1].geodetic->latitude_rad, 0.9, 1e-12);
  EXPECT_EQ(back->crs, "LOCAL");
}

TEST(MissionIo, RejectsMalformedJson) {
  EXPECT_THAT(MissionFromJson("{"),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           HasSubstr("malformed")));
  EXPECT_THAT(MissionFromJson("{\"format\":\"other\"}"),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           HasSubstr("vantage.mission.v1")));
  EXPECT_THAT(
      MissionFromJson(R"({"format":"vantage.mission.v1","crs":"LOCAL"})"),
      ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                   HasSubstr("malformed")));
}

TEST(MissionIo, CsvHasAHeaderAndOneRowPerWaypoint) {
  auto m =
      BuildMission(Square(), SquareRoute(true), std::nullopt, "LOCAL", nullptr);
  ASSERT_OK(m);
  const std::string csv = MissionToCsv(*m);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_THAT(csv, HasSubstr("index,role,source_index,x,y,z,latitude_deg"));
  // Relative altitudes are relative to home (issue 8), which without a
  // takeoff is below the first waypoint at z = 0 of the datum: 10 m, not 0
  // (relative to the first waypoint) as before.
  EXPECT_THAT(csv, HasSubstr("\n0,survey,0,0.0000,0.0000,10.0000,,,10.0000,10."
                             "0000,0.000,-90.000,take_photo,0.000,,,0,0.000,"
                             "0.000\n"));
}

TEST(MissionIo, ParsesFormats) {
  EXPECT_EQ(*ParseMissionFormat("JSON"), MissionFormat::kJson);
  EXPECT_EQ(*ParseMissionFormat("csv"), MissionFormat::kCsv);
  EXPECT_EQ(*ParseMissionFormat("Qgc-Plan"), MissionFormat::kQgcPlan);
  EXPECT_EQ(*ParseMissionFormat("kml"), MissionFormat::kKml);
  for (const MissionFormat f : kAllMissionFormats)
    EXPECT_EQ(*ParseMissionFormat(MissionFormatName(f)), f);
  EXPECT_THAT(ParseMissionFormat("kmz"),
              ::vantage::testing::StatusIs(
                  absl::StatusCode::kInvalidArgument,
                  HasSubstr("known: json, csv, qgc-plan, mavlink-wpl, "
                            "dji-wpml, litchi-csv, geojson, kml")));
  EXPECT_EQ(FileExtension(MissionFormat::kQgcPlan), "plan");
  EXPECT_EQ(MediaType(MissionFormat::kGeoJson), "application/geo+json");
  EXPECT_EQ(MediaType(MissionFormat::kCsv), "text/csv");
  EXPECT_EQ(FileExtension(MissionFormat::kJson), "json");
}

}  // namespace
}  // namespace vantage::mission
