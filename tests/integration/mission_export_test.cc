// Issue 8: every mission format through MissionService.ExportMission, the
// part mechanics, export options, and the mission's new fields over the
// API.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/integration/daemon_test.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

class MissionExportTest : public DaemonTest {
 protected:
  // The Delft demo (EPSG:7415, RD New + NAP) routed from a takeoff: 160
  // survey waypoints + takeoff + return.
  std::string RouteDemo() {
    v1::Scene scene;
    auto st = client_->Upload(
        ReadFile(RepoFile("data/demo/delft_roof_waypoints.csv")),
        v1::SCENE_KIND_WAYPOINTS, "EPSG:7415", "delft.csv", &scene);
    EXPECT_TRUE(st.ok()) << st.error_message();
    v1::RouteParams p;
    v1::Vec3* t = p.add_takeoff();
    t->set_x(84900);
    t->set_y(447500);
    t->set_z(-1);
    p.set_max_iterations(500);
    const std::string id = client_->SubmitRoute(scene.id(), p);
    v1::Job job;
    EXPECT_TRUE(client_->WaitFor(
        id,
        [](const v1::Job& j) { return j.state() >= v1::JOB_STATE_SUCCEEDED; },
        std::chrono::seconds(60), &job));
    EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED);
    return id;
  }

  static v1::ExportMissionRequest Request(const std::string& job,
                                          v1::MissionFormat f, int part = 0) {
    v1::ExportMissionRequest r;
    r.set_job_id(job);
    r.set_format(f);
    r.set_part(part);
    return r;
  }
};

TEST_F(MissionExportTest, MissionCarriesHomeHeightsAndTrueHeadings) {
  StartDaemon();
  const std::string id = RouteDemo();
  v1::Mission m;
  ASSERT_TRUE(client_->GetMission(id, 0, &m).ok());
  EXPECT_EQ(m.home().source(), v1::HOME_SOURCE_TAKEOFF_PARAM);
  EXPECT_TRUE(m.home().has_geodetic());
  EXPECT_NEAR(m.home().position().z(), -1, 1e-9);
  EXPECT_THAT(m.amsl_datum(), HasSubstr("NAP"));
  EXPECT_EQ(m.sortie_count(), 1);
  ASSERT_GT(m.waypoints_size(), 2);
  for (const auto& w : m.waypoints()) {
    ASSERT_TRUE(w.heights().has_amsl_m());
    ASSERT_TRUE(w.heights().has_ellipsoidal_m());
    EXPECT_NEAR(w.heights().amsl_m(), w.position().z(), 1e-9);
    EXPECT_NEAR(w.relative_altitude_m(), w.position().z() + 1, 1e-9);
    EXPECT_NEAR(w.heights().relative_to_home_m(), w.relative_altitude_m(),
                1e-12);
    // RD grid north is ~0.8 deg west of true north in Delft.
    double d = w.true_heading_deg() - w.heading_deg();
    d = std::remainder(d, 360.0);
    EXPECT_NEAR(d, -0.80, 0.05);
  }
}

TEST_F(MissionExportTest, EveryFormatExportsThroughTheApi) {
  StartDaemon();
  const std::string id = RouteDemo();
  struct Case {
    v1::MissionFormat format;
    std::string extension;
    std::string marker;
  };
  const std::vector<Case> cases = {
      {v1::MISSION_FORMAT_JSON, "json", "vantage.mission.v1"},
      {v1::MISSION_FORMAT_CSV, "csv", "true_heading_deg"},
      {v1::MISSION_FORMAT_QGC_PLAN, "plan", "\"fileType\""},
      {v1::MISSION_FORMAT_MAVLINK_WPL, "waypoints", "QGC WPL 110"},
      {v1::MISSION_FORMAT_DJI_WPML, "kmz", "wpmz/"},
      {v1::MISSION_FORMAT_LITCHI_CSV, "csv", "latitude"},
      {v1::MISSION_FORMAT_GEOJSON, "geojson", "FeatureCollection"},
      {v1::MISSION_FORMAT_KML, "kml", "<Folder>"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(v1::MissionFormat_Name(c.format));
    std::string data;
    v1::ExportMissionChunk first;
    const grpc::Status st =
        client_->Export(Request(id, c.format), &data, &first);
    // The qgc-plan / mavlink-wpl / dji-wpml / litchi-csv exporters are
    // merged separately (core/mission/formats); until then they say so.
    if (st.error_code() == grpc::StatusCode::UNIMPLEMENTED) continue;
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_GE(first.part_count(), 1);
    EXPECT_FALSE(first.media_type().empty());
    EXPECT_THAT(first.filename(), HasSubstr(id + ".uav0"));
    EXPECT_THAT(first.filename(), ::testing::EndsWith("." + c.extension));
    EXPECT_THAT(data, HasSubstr(c.marker));
  }
  // The GIS formats carry WGS84 and the heights' references.
  std::string geojson;
  ASSERT_TRUE(
      client_
          ->Export(Request(id, v1::MISSION_FORMAT_GEOJSON), &geojson, nullptr)
          .ok());
  const Json doc = Json::parse(geojson);
  size_t points = 0;
  for (const Json& f : doc["features"]) {
    if (f["properties"]["kind"] != "waypoint") continue;
    ++points;
    EXPECT_EQ(f["geometry"]["coordinates"].size(), 3u);  // ellipsoidal h
    EXPECT_TRUE(f["properties"]["height_amsl_m"].is_number());
  }
  EXPECT_EQ(points, 164u);  // takeoff, climb, 160 photos, descent, landing
}

TEST_F(MissionExportTest, PartsAndOptionsAreChecked) {
  StartDaemon();
  const std::string id = RouteDemo();
  std::string data;
  v1::ExportMissionChunk first;
  ASSERT_TRUE(
      client_->Export(Request(id, v1::MISSION_FORMAT_KML), &data, &first).ok());
  EXPECT_EQ(first.part_count(), 1);
  EXPECT_EQ(
      client_->Export(Request(id, v1::MISSION_FORMAT_KML, 1), &data, nullptr)
          .error_code(),
      grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_EQ(
      client_->Export(Request(id, v1::MISSION_FORMAT_JSON, -1), &data, nullptr)
          .error_code(),
      grpc::StatusCode::INVALID_ARGUMENT);
  v1::ExportMissionRequest bad = Request(id, v1::MISSION_FORMAT_QGC_PLAN);
  bad.set_firmware(static_cast<v1::MissionFirmware>(9));
  const grpc::Status fw = client_->Export(bad, &data, nullptr);
  EXPECT_EQ(fw.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(fw.error_message(), HasSubstr("firmware"));
  bad = Request(id, v1::MISSION_FORMAT_DJI_WPML);
  bad.set_dji_height_mode(static_cast<v1::DjiHeightMode>(42));
  EXPECT_EQ(client_->Export(bad, &data, nullptr).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(client_
                ->Export(Request(id, static_cast<v1::MissionFormat>(9)), &data,
                         nullptr)
                .error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  // Litchi: 162 waypoints are more than 99, so two parts, each fetchable.
  std::string part0;
  const grpc::Status litchi = client_->Export(
      Request(id, v1::MISSION_FORMAT_LITCHI_CSV), &part0, &first);
  if (litchi.error_code() != grpc::StatusCode::UNIMPLEMENTED) {
    ASSERT_TRUE(litchi.ok()) << litchi.error_message();
    ASSERT_EQ(first.part_count(), 2);
    EXPECT_THAT(first.filename(), HasSubstr(".part1."));
    std::string part1;
    v1::ExportMissionChunk second;
    ASSERT_TRUE(client_
                    ->Export(Request(id, v1::MISSION_FORMAT_LITCHI_CSV, 1),
                             &part1, &second)
                    .ok());
    EXPECT_EQ(second.part_count(), 2);
    EXPECT_THAT(second.filename(), HasSubstr(".part2."));
    EXPECT_NE(part0, part1);
    EXPECT_EQ(client_
                  ->Export(Request(id, v1::MISSION_FORMAT_LITCHI_CSV, 2), &data,
                           nullptr)
                  .error_code(),
              grpc::StatusCode::OUT_OF_RANGE);
  }
}

}  // namespace
}  // namespace vantage::testing
