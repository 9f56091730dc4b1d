// Issue 8: home, heights per reference, true north, sorties, the JSON/CSV
// fields and the GeoJSON/KML exports.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/geo/geodesy.h"
#include "core/io/kml_waypoints.h"
#include "core/mission/mission.h"
#include "core/mission/mission_io.h"
#include "tests/support/status_matchers.h"

namespace vantage::mission {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using Json = nlohmann::json;
constexpr double kPi = std::numbers::pi;
constexpr double kRadToDeg = 180.0 / kPi;

// Four survey points in Delft, RD New + NAP (EPSG:7415).
std::vector<io::Waypoint> DelftSquare() {
  std::vector<io::Waypoint> w(4);
  w[0].position = {85000, 447000, 30};
  w[1].position = {85000, 447100, 30};
  w[2].position = {85100, 447100, 32};
  w[3].position = {85100, 447000, 30};
  w[3].heading_rad = kPi / 2;
  w[3].gimbal_pitch_rad = -0.5;
  return w;
}

routing::Route Order(bool closed) {
  routing::Route r;
  r.order = {0, 1, 2, 3};
  r.closed = closed;
  r.length_m = 400;
  return r;
}

absl::StatusOr<Mission> DelftMission(
    const std::optional<Eigen::Vector3d>& takeoff, FinalizeOptions f = {}) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:7415");
  if (!t.ok()) return t.status();
  return BuildMission(DelftSquare(), Order(true), takeoff, "EPSG:7415",
                      t->get(), {}, f);
}

double N(const geo::Geodetic& g) {
  return *geo::Egm96UndulationM(g.longitude_rad * kRadToDeg,
                                g.latitude_rad * kRadToDeg);
}

TEST(MissionHome, TakeoffParamIsHomeAndHeightsAreRelativeToIt) {
  auto m = DelftMission(Eigen::Vector3d(84990, 446990, -1.5));
  ASSERT_OK(m);
  EXPECT_EQ(m->home.source, HomeSource::kTakeoffParam);
  EXPECT_EQ(m->home.position, Eigen::Vector3d(84990, 446990, -1.5));
  ASSERT_TRUE(m->home.geodetic.has_value());
  // Waypoint 1 is survey point 0 at NAP 30 m: 31.5 m above home.
  EXPECT_NEAR(m->waypoints[1].relative_altitude_m, 31.5, 1e-9);
  EXPECT_NEAR(m->waypoints[1].heights.relative_to_home_m, 31.5, 1e-9);
  EXPECT_NEAR(m->home.heights.relative_to_home_m, 0, 1e-12);
  EXPECT_NEAR(m->waypoints[0].relative_altitude_m, 0, 1e-12);  // takeoff
}

TEST(MissionHome, WithoutTakeoffHomeIsBelowTheFirstWaypoint) {
  auto datum = DelftMission(std::nullopt);
  ASSERT_OK(datum);
  EXPECT_EQ(datum->home.source, HomeSource::kFirstWaypointDatum);
  EXPECT_EQ(datum->home.position, Eigen::Vector3d(85000, 447000, 0));
  // Relative to home, not to the first waypoint (which was 0 before).
  EXPECT_NEAR(datum->waypoints[0].relative_altitude_m, 30, 1e-9);

  FinalizeOptions f;
  f.ground_height = [](const Eigen::Vector2d& xy) -> std::optional<double> {
    if (xy.x() == 85000 && xy.y() == 447000) return -2.0;
    return std::nullopt;
  };
  auto ground = DelftMission(std::nullopt, f);
  ASSERT_OK(ground);
  EXPECT_EQ(ground->home.source, HomeSource::kFirstWaypointGround);
  EXPECT_NEAR(ground->home.position.z(), -2.0, 1e-12);
  EXPECT_NEAR(ground->waypoints[0].relative_altitude_m, 32, 1e-9);
  EXPECT_NEAR(ground->waypoints[2].relative_altitude_m, 34, 1e-9);

  // A ground function that knows nothing there falls back to the datum.
  f.ground_height = [](const Eigen::Vector2d&) -> std::optional<double> {
    return std::nullopt;
  };
  auto none = DelftMission(std::nullopt, f);
  ASSERT_OK(none);
  EXPECT_EQ(none->home.source, HomeSource::kFirstWaypointDatum);
}

TEST(MissionHeights, NapSceneGetsAmslAndEllipsoidalForEveryWaypoint) {
  auto m = DelftMission(Eigen::Vector3d(84990, 446990, -1.5));
  ASSERT_OK(m);
  EXPECT_THAT(m->amsl_datum, HasSubstr("NAP"));
  ASSERT_TRUE(m->home.heights.amsl_m.has_value());
  EXPECT_NEAR(*m->home.heights.amsl_m, -1.5, 1e-12);
  EXPECT_NEAR(*m->home.heights.ellipsoidal_m, -1.5 + N(*m->home.geodetic),
              1e-6);
  for (const MissionWaypoint& w : m->waypoints) {
    ASSERT_TRUE(w.heights.amsl_m.has_value());
    ASSERT_TRUE(w.heights.ellipsoidal_m.has_value());
    EXPECT_NEAR(*w.heights.amsl_m, w.position.z(), 1e-12);
    EXPECT_NEAR(*w.heights.ellipsoidal_m, w.position.z() + N(*w.geodetic),
                1e-6);
    EXPECT_NEAR(w.heights.relative_to_home_m, w.position.z() + 1.5, 1e-9);
  }
}

TEST(MissionHeights, TwoDimensionalCrsHasOnlyRelativeHeightsUnlessStated) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:28992");
  ASSERT_OK(t);
  auto m = BuildMission(DelftSquare(), Order(false), std::nullopt, "EPSG:28992",
                        t->get());
  ASSERT_OK(m);
  EXPECT_EQ(m->amsl_datum, "");
  EXPECT_FALSE(m->waypoints[0].heights.amsl_m.has_value());
  EXPECT_FALSE(m->waypoints[0].heights.ellipsoidal_m.has_value());
  FinalizeOptions f;
  f.stated_vertical_crs = "EPSG:5709";
  auto stated = BuildMission(DelftSquare(), Order(false), std::nullopt,
                             "EPSG:28992", t->get(), {}, f);
  ASSERT_OK(stated);
  EXPECT_THAT(stated->amsl_datum, HasSubstr("NAP"));
  EXPECT_TRUE(stated->waypoints[0].heights.ellipsoidal_m.has_value());
}

TEST(MissionHeights, LocalMissionsHaveNoGeodeticHeightsOrNorth) {
  std::vector<io::Waypoint> w = DelftSquare();
  auto m = BuildMission(w, Order(true), std::nullopt, "LOCAL", nullptr);
  ASSERT_OK(m);
  for (const MissionWaypoint& x : m->waypoints) {
    EXPECT_FALSE(x.heights.amsl_m.has_value());
    EXPECT_EQ(x.true_heading_rad, x.heading_rad);
    EXPECT_FALSE(x.geodetic.has_value());
  }
}

TEST(MissionTrueNorth, TrueHeadingIsGridHeadingPlusConvergence) {
  auto m = DelftMission(std::nullopt);
  ASSERT_OK(m);
  // Waypoint 0 faces grid north (towards waypoint 1); in Delft RD grid
  // north is ~0.8 deg west of true north, so the true heading is ~359.2.
  EXPECT_NEAR(m->waypoints[0].heading_rad, 0, 1e-12);
  EXPECT_NEAR(m->waypoints[0].true_heading_rad * kRadToDeg, 359.20, 0.03);
  // The oracle: the true azimuth from the WGS84 positions of waypoints 0
  // and 1 (a local flat-earth azimuth over 100 m is exact to ~1e-6 rad).
  const geo::Geodetic& a = *m->waypoints[0].geodetic;
  const geo::Geodetic& b = *m->waypoints[1].geodetic;
  const double east =
      (b.longitude_rad - a.longitude_rad) * std::cos(a.latitude_rad);
  const double north = b.latitude_rad - a.latitude_rad;
  double azimuth = std::atan2(east, north);
  if (azimuth < 0) azimuth += 2 * kPi;
  EXPECT_NEAR(m->waypoints[0].true_heading_rad, azimuth, 2e-4);
  // An explicit heading (east) is rotated the same way.
  EXPECT_NEAR(m->waypoints[3].heading_rad, kPi / 2, 1e-12);
  EXPECT_NEAR((m->waypoints[3].true_heading_rad - kPi / 2) * kRadToDeg, -0.80,
              0.03);
}

TEST(FleetMission, SortiesReturnHomeBetweenBatteries) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:7415");
  ASSERT_OK(t);
  FleetMissionOptions o;
  o.uav_index = 1;
  o.uav_count = 3;
  o.survey_hold_s = 2;
  FinalizeOptions f;
  f.cruise_speed_m_s = 10;
  const Eigen::Vector3d home(84990, 446990, 0);
  auto m = BuildFleetMission(DelftSquare(), {{0, 1}, {3, 2}}, home, "EPSG:7415",
                             t->get(), f, o);
  ASSERT_OK(m);
  ASSERT_EQ(m->waypoints.size(), 8u);
  const std::vector<WaypointRole> roles = {
      WaypointRole::kTakeoff, WaypointRole::kSurvey,  WaypointRole::kSurvey,
      WaypointRole::kReturn,  WaypointRole::kTakeoff, WaypointRole::kSurvey,
      WaypointRole::kSurvey,  WaypointRole::kReturn};
  for (size_t i = 0; i < roles.size(); ++i) {
    EXPECT_EQ(m->waypoints[i].role, roles[i]) << i;
    EXPECT_EQ(m->waypoints[i].sortie, i < 4 ? 0 : 1) << i;
  }
  EXPECT_EQ(m->waypoints[5].source_index, 3);
  EXPECT_EQ(m->sortie_count, 2);
  EXPECT_EQ(m->uav_index, 1);
  EXPECT_EQ(m->uav_count, 3);
  EXPECT_EQ(m->home.source, HomeSource::kTakeoffParam);
  EXPECT_EQ(m->waypoints[3].position, home);
  double len = 0;
  for (size_t i = 1; i < m->waypoints.size(); ++i)
    len += (m->waypoints[i].position - m->waypoints[i - 1].position).norm();
  EXPECT_NEAR(m->length_m, len, 1e-9);
  // Constant-speed ETAs: legs / 10 m/s plus 2 s per survey hover before.
  const double leg0 = (m->waypoints[1].position - home).norm();
  EXPECT_NEAR(m->waypoints[1].eta_s, leg0 / 10, 1e-9);
  EXPECT_NEAR(m->waypoints[2].eta_s, leg0 / 10 + 2 + 10, 1e-9);
  EXPECT_NEAR(m->flight_time_s, len / 10 + 4 * 2, 1e-9);
  EXPECT_EQ(m->cruise_speed_m_s, 10);
}

TEST(FleetMission, OpenLastSortieAndHomeWithoutTakeoff) {
  FleetMissionOptions o;
  o.return_home = false;
  auto m = BuildFleetMission(DelftSquare(), {{1}, {2, 0}}, std::nullopt,
                             "LOCAL", nullptr, {}, o);
  ASSERT_OK(m);
  ASSERT_EQ(m->waypoints.size(), 6u);  // T S R T S S
  EXPECT_EQ(m->waypoints.back().role, WaypointRole::kSurvey);
  EXPECT_EQ(m->home.source, HomeSource::kFirstWaypointDatum);
  EXPECT_EQ(m->home.position, Eigen::Vector3d(85000, 447100, 0));
  EXPECT_EQ(m->waypoints[0].position, m->home.position);
}

TEST(FleetMission, RejectsBadSorties) {
  const auto build = [](const std::vector<std::vector<int>>& s) {
    return BuildFleetMission(DelftSquare(), s, std::nullopt, "LOCAL", nullptr,
                             {});
  };
  EXPECT_THAT(build({{0, 4}}), StatusIs(absl::StatusCode::kInvalidArgument,
                                        HasSubstr("out of range")));
  EXPECT_THAT(build({{0, -1}}), StatusIs(absl::StatusCode::kInvalidArgument,
                                         HasSubstr("out of range")));
  EXPECT_THAT(build({{0, 1}, {1}}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("twice")));
  EXPECT_THAT(build({{0}, {}}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
  auto idle = build({});
  ASSERT_OK(idle);
  EXPECT_TRUE(idle->waypoints.empty());
}

TEST(MissionJson, RoundTripsEveryNewField) {
  auto m = DelftMission(Eigen::Vector3d(84990, 446990, -1.5));
  ASSERT_OK(m);
  m->waypoints[2].sortie = 1;
  m->waypoints[2].eta_s = 12.25;
  m->waypoints[2].hold_s = 3.5;
  m->sortie_count = 2;
  m->flight_time_s = 99.5;
  m->cruise_speed_m_s = 8;
  auto back = MissionFromJson(MissionToJson(*m));
  ASSERT_OK(back);
  EXPECT_EQ(back->amsl_datum, m->amsl_datum);
  EXPECT_EQ(back->sortie_count, 2);
  EXPECT_EQ(back->flight_time_s, 99.5);
  EXPECT_EQ(back->cruise_speed_m_s, 8);
  EXPECT_EQ(back->home.position, m->home.position);
  EXPECT_EQ(back->home.source, HomeSource::kTakeoffParam);
  EXPECT_NEAR(*back->home.heights.ellipsoidal_m, *m->home.heights.ellipsoidal_m,
              1e-9);
  ASSERT_TRUE(back->home.geodetic.has_value());
  EXPECT_NEAR(back->home.geodetic->latitude_rad, m->home.geodetic->latitude_rad,
              1e-12);
  ASSERT_EQ(back->waypoints.size(), m->waypoints.size());
  for (size_t i = 0; i < m->waypoints.size(); ++i) {
    const MissionWaypoint& a = m->waypoints[i];
    const MissionWaypoint& b = back->waypoints[i];
    EXPECT_NEAR(b.true_heading_rad, a.true_heading_rad, 1e-12);
    EXPECT_EQ(b.sortie, a.sortie);
    EXPECT_EQ(b.eta_s, a.eta_s);
    EXPECT_EQ(b.hold_s, a.hold_s);
    EXPECT_EQ(b.heights.relative_to_home_m, a.heights.relative_to_home_m);
    EXPECT_EQ(b.heights.amsl_m, a.heights.amsl_m);
    EXPECT_NEAR(*b.heights.ellipsoidal_m, *a.heights.ellipsoidal_m, 1e-9);
  }
  // Unset heights stay unset.
  auto local =
      BuildMission(DelftSquare(), Order(true), std::nullopt, "LOCAL", nullptr);
  ASSERT_OK(local);
  auto lback = MissionFromJson(MissionToJson(*local));
  ASSERT_OK(lback);
  EXPECT_FALSE(lback->waypoints[0].heights.amsl_m.has_value());
  EXPECT_FALSE(lback->home.geodetic.has_value());
  EXPECT_EQ(lback->home.source, HomeSource::kFirstWaypointDatum);
}

TEST(MissionJson, DocumentsWithoutTheNewFieldsStillRead) {
  // A mission stored before issue 8.
  const char* old = R"({
    "format": "vantage.mission.v1", "crs": "EPSG:28992", "uav_index": 0,
    "uav_count": 1, "closed": true, "length_m": 400,
    "waypoints": [{"index": 0, "role": "survey", "source_index": 0,
      "x": 85000, "y": 447000, "z": 10, "altitude_m": 10,
      "altitude_reference": "scene_vertical_datum",
      "relative_altitude_m": 0, "heading_deg": 90,
      "gimbal_pitch_deg": -90, "latitude_deg": 52.0,
      "longitude_deg": 4.37, "actions": ["take_photo"]}]})";
  auto m = MissionFromJson(old);
  ASSERT_OK(m);
  EXPECT_EQ(m->sortie_count, 1);
  EXPECT_EQ(m->amsl_datum, "");
  EXPECT_EQ(m->home.source, HomeSource::kFirstWaypointDatum);
  EXPECT_NEAR(m->waypoints[0].true_heading_rad, kPi / 2, 1e-12);
  EXPECT_EQ(m->waypoints[0].sortie, 0);
  EXPECT_FALSE(m->waypoints[0].heights.amsl_m.has_value());
}

TEST(MissionJson, RejectsABadHomeSource) {
  auto m =
      BuildMission(DelftSquare(), Order(true), std::nullopt, "LOCAL", nullptr);
  ASSERT_OK(m);
  Json j = Json::parse(MissionToJson(*m));
  j["home"]["source"] = "moon";
  EXPECT_THAT(
      MissionFromJson(j.dump()),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("home source")));
}

TEST(MissionCsv, HasTheNewColumns) {
  auto m = DelftMission(std::nullopt);
  ASSERT_OK(m);
  const std::string csv = MissionToCsv(*m);
  EXPECT_THAT(csv, HasSubstr(",true_heading_deg,height_amsl_m,"
                             "height_ellipsoidal_m,sortie,eta_s,hold_s\n"));
  EXPECT_THAT(csv, HasSubstr(",take_photo,359.19"));
  EXPECT_THAT(csv, HasSubstr(",30.0000,"));  // AMSL (NAP) of waypoint 0
}

TEST(MissionGeoJson, HasRouteSortiesHomeAndPointsWithProperties) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:7415");
  ASSERT_OK(t);
  auto m = BuildFleetMission(DelftSquare(), {{0, 1}, {2, 3}},
                             Eigen::Vector3d(84990, 446990, 0), "EPSG:7415",
                             t->get(), {});
  ASSERT_OK(m);
  auto text = MissionToGeoJson(*m);
  ASSERT_OK(text);
  const Json doc = Json::parse(*text);
  EXPECT_EQ(doc["type"], "FeatureCollection");
  int routes = 0, sorties = 0, homes = 0, points = 0;
  for (const Json& f : doc["features"]) {
    EXPECT_EQ(f["type"], "Feature");
    const std::string kind = f["properties"]["kind"];
    const std::string geom = f["geometry"]["type"];
    if (kind == "route" || kind == "sortie") {
      EXPECT_EQ(geom, "LineString");
      ++(kind == "route" ? routes : sorties);
    }
    if (kind == "home") {
      EXPECT_EQ(geom, "Point");
      ++homes;
    }
    if (kind == "waypoint") {
      ++points;
      EXPECT_EQ(geom, "Point");
      const Json& p = f["properties"];
      const size_t i = p["index"];
      const MissionWaypoint& w = m->waypoints[i];
      EXPECT_EQ(p["drone"], 0);
      EXPECT_EQ(p["sortie"], w.sortie);
      EXPECT_NEAR(p["heading_deg"].get<double>(),
                  w.true_heading_rad * kRadToDeg, 1e-9);
      EXPECT_NEAR(p["gimbal_pitch_deg"].get<double>(),
                  w.gimbal_pitch_rad * kRadToDeg, 1e-9);
      EXPECT_NEAR(p["height_amsl_m"].get<double>(), *w.heights.amsl_m, 1e-9);
      EXPECT_NEAR(p["height_relative_to_home_m"].get<double>(),
                  w.heights.relative_to_home_m, 1e-9);
      EXPECT_TRUE(p.contains("eta_s"));
      EXPECT_THAT(p["amsl_datum"].get<std::string>(), HasSubstr("NAP"));
      // RFC 7946: lon, lat, ellipsoidal height.
      const Json& c = f["geometry"]["coordinates"];
      ASSERT_EQ(c.size(), 3u);
      EXPECT_NEAR(c[0].get<double>(), w.geodetic->longitude_rad * kRadToDeg,
                  1e-9);
      EXPECT_NEAR(c[1].get<double>(), w.geodetic->latitude_rad * kRadToDeg,
                  1e-9);
      EXPECT_NEAR(c[2].get<double>(), *w.heights.ellipsoidal_m, 1e-9);
    }
  }
  EXPECT_EQ(routes, 1);
  EXPECT_EQ(sorties, 2);
  EXPECT_EQ(homes, 1);
  EXPECT_EQ(points, static_cast<int>(m->waypoints.size()));
}

TEST(MissionGeoJson, TwoDimensionalWithoutEllipsoidalHeights) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:28992");
  ASSERT_OK(t);
  auto m = BuildMission(DelftSquare(), Order(false), std::nullopt, "EPSG:28992",
                        t->get());
  ASSERT_OK(m);
  const Json doc = Json::parse(*MissionToGeoJson(*m));
  for (const Json& f : doc["features"]) {
    if (f["geometry"]["type"] == "Point") {
      EXPECT_EQ(f["geometry"]["coordinates"].size(), 2u);
    }
  }
}

TEST(MissionGisFormats, RefuseLocalMissions) {
  auto m =
      BuildMission(DelftSquare(), Order(true), std::nullopt, "LOCAL", nullptr);
  ASSERT_OK(m);
  EXPECT_THAT(
      MissionToGeoJson(*m),
      StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("LOCAL")));
  EXPECT_THAT(
      ExportMission(*m, MissionFormat::kKml),
      StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("LOCAL")));
}

TEST(MissionKml, FolderPerSortieLineStringAndPlacemarks) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:7415");
  ASSERT_OK(t);
  auto m = BuildFleetMission(DelftSquare(), {{0, 1}, {2, 3}},
                             Eigen::Vector3d(84990, 446990, 0), "EPSG:7415",
                             t->get(), {});
  ASSERT_OK(m);
  auto files = ExportMission(*m, MissionFormat::kKml);
  ASSERT_OK(files);
  ASSERT_EQ(files->size(), 1u);
  const std::string& kml = (*files)[0].data;
  EXPECT_EQ((*files)[0].extension, "kml");
  EXPECT_THAT(kml, HasSubstr("<kml xmlns=\"http://www.opengis.net/kml/2.2\">"));
  EXPECT_THAT(kml, HasSubstr("<Folder><name>sortie 0</name>"));
  EXPECT_THAT(kml, HasSubstr("<Folder><name>sortie 1</name>"));
  EXPECT_THAT(kml, HasSubstr("<LineString><altitudeMode>absolute"));
  EXPECT_THAT(kml, HasSubstr("<Data name=\"heading_deg\">"));
  EXPECT_THAT(kml, HasSubstr("taken as mean sea level"));
  const auto count = [&](std::string_view s) {
    size_t n = 0;
    for (size_t p = kml.find(s); p != std::string::npos; p = kml.find(s, p + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(count("<Folder>"), 2u);
  EXPECT_EQ(count("<LineString>"), 2u);
  EXPECT_EQ(count("<Point>"), m->waypoints.size() + 1);  // + home
}

// Export, import with the KML reader: survey waypoints within 1 cm
// horizontally and vertically (in the file's reference: AMSL), heading and
// pitch within 0.1 deg.
TEST(MissionKml, RoundTripsThroughTheKmlImporter) {
  auto m = DelftMission(Eigen::Vector3d(84990, 446990, -1.5));
  ASSERT_OK(m);
  auto kml = MissionToKml(*m);
  ASSERT_OK(kml);
  auto back = io::ReadKmlWaypoints(*kml);
  ASSERT_OK(back);
  EXPECT_EQ(back->altitude_mode, io::KmlAltitudeMode::kAbsolute);
  EXPECT_EQ(back->crs, "EPSG:4326+5773");
  std::vector<const MissionWaypoint*> survey;
  for (const auto& w : m->waypoints)
    if (w.role == WaypointRole::kSurvey) survey.push_back(&w);
  ASSERT_EQ(back->waypoints.size(), survey.size());
  for (size_t i = 0; i < survey.size(); ++i) {
    const MissionWaypoint& w = *survey[i];
    const io::Waypoint& r = back->waypoints[i];
    const double lat = w.geodetic->latitude_rad * kRadToDeg;
    const double de = (r.position.x() - w.geodetic->longitude_rad * kRadToDeg) *
                      111320 * std::cos(w.geodetic->latitude_rad);
    const double dn = (r.position.y() - lat) * 110574;
    EXPECT_LT(std::hypot(de, dn), 0.01);
    EXPECT_NEAR(r.position.z(), *w.heights.amsl_m, 0.01);
    ASSERT_TRUE(r.heading_rad.has_value());
    EXPECT_NEAR(*r.heading_rad * kRadToDeg, w.true_heading_rad * kRadToDeg,
                0.1);
    EXPECT_NEAR(*r.gimbal_pitch_rad * kRadToDeg, w.gimbal_pitch_rad * kRadToDeg,
                0.1);
  }
}

TEST(MissionKml, RelativeHeightsWhenNoAmslIsKnown) {
  auto t = geo::CrsTransformer::ToWgs84("EPSG:28992");
  ASSERT_OK(t);
  auto m =
      BuildMission(DelftSquare(), Order(false),
                   Eigen::Vector3d(84990, 446990, 1), "EPSG:28992", t->get());
  ASSERT_OK(m);
  auto kml = MissionToKml(*m);
  ASSERT_OK(kml);
  EXPECT_THAT(*kml, HasSubstr("relativeToGround"));
  EXPECT_THAT(*kml, HasSubstr("relative to home"));
  auto back = io::ReadKmlWaypoints(*kml);
  ASSERT_OK(back);
  EXPECT_EQ(back->altitude_mode, io::KmlAltitudeMode::kRelativeToGround);
  EXPECT_NEAR(back->waypoints[0].position.z(), 29, 0.01);
}

TEST(ExportMission, EveryFormatExportsOrIsNotBuiltYet) {
  auto m = DelftMission(Eigen::Vector3d(84990, 446990, -1.5));
  ASSERT_OK(m);
  for (const MissionFormat f : kAllMissionFormats) {
    SCOPED_TRACE(MissionFormatName(f));
    auto files = ExportMission(*m, f);
    if (absl::IsUnimplemented(files.status())) continue;
    ASSERT_OK(files);
    ASSERT_FALSE(files->empty());
    EXPECT_FALSE((*files)[0].data.empty());
    EXPECT_FALSE((*files)[0].extension.empty());
  }
}

}  // namespace
}  // namespace vantage::mission
