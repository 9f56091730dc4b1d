// Exporters and importers of the ground-station mission formats
// (core/mission/formats/): golden structure, round trips, the real files
// in ../shared/data/formats/, and hostile input.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zip.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>

#include "core/common/strings.h"
#include "core/io/waypoints_io.h"
#include "core/mission/formats/common.h"
#include "core/mission/formats/dji_wpml.h"
#include "core/mission/formats/import.h"
#include "core/mission/formats/litchi_csv.h"
#include "core/mission/formats/mavlink_wpl.h"
#include "core/mission/formats/qgc_plan.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"

namespace vantage::mission {
namespace {

using formats::HeightReference;
using formats::ImportedMission;
using ::testing::HasSubstr;
using Json = nlohmann::json;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kHomeLat = 52.00012345;
constexpr double kHomeLon = 4.37023456;
constexpr double kHomeAmsl = 0.53;
constexpr double kHomeEll = 43.87;
constexpr double kGeoid = kHomeEll - kHomeAmsl;  // N, metres

std::string SharedData(const std::string& rel) {
  return std::string(VANTAGE_SHARED_DATA) + "/formats/" + rel;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

geo::Geodetic Geo(double lat_deg, double lon_deg) {
  return geo::Geodetic{lat_deg * kDeg, lon_deg * kDeg};
}

MissionHeights Heights(double rel) {
  MissionHeights h;
  h.relative_to_home_m = rel;
  h.amsl_m = kHomeAmsl + rel;
  h.ellipsoidal_m = kHomeEll + rel;
  return h;
}

// A hand-built mission: takeoff, `n` waypoints (every 7th a transit, the
// others survey with a photo), return; `sorties` batteries split evenly
// with a return + takeoff pair between them. Positions to 1e-8 deg,
// heights to 0.01 m, headings over the full circle including 359.999.
Mission MakeMission(int n, int sorties = 1) {
  Mission m;
  m.crs = "EPSG:7415";
  m.cruise_speed_m_s = 8.5;
  m.amsl_datum = "EGM96 geoid (proj-data egm96_15.gtx)";
  m.home.geodetic = Geo(kHomeLat, kHomeLon);
  m.home.heights = Heights(0);
  m.home.source = HomeSource::kTakeoffParam;
  m.sortie_count = sorties;
  const int per = (n + sorties - 1) / sorties;
  int k = 0;
  for (int s = 0; s < sorties; ++s) {
    MissionWaypoint t;
    t.role = WaypointRole::kTakeoff;
    t.geodetic = m.home.geodetic;
    t.heights = Heights(0);
    t.true_heading_rad = 45 * kDeg;
    t.sortie = s;
    m.waypoints.push_back(t);
    for (int j = 0; j < per && k < n; ++j, ++k) {
      MissionWaypoint w;
      w.role = k % 7 == 6 ? WaypointRole::kTransit : WaypointRole::kSurvey;
      w.source_index = k;
      w.position = {100.0 + 3.0 * k, 200.0 + 2.0 * (k % 13), 30.0 + k % 5};
      w.geodetic = Geo(kHomeLat + 0.00012345 * (k % 17) + 1e-8 * k,
                       kHomeLon + 0.00023457 * (k / 17) - 3e-8 * k);
      w.heights = Heights(30.12 + 0.37 * (k % 11));
      w.relative_altitude_m = w.heights.relative_to_home_m;
      w.true_heading_rad = std::fmod(k * 37.77 + 0.01, 360.0) * kDeg;
      if (k == 3) w.true_heading_rad = 359.999 * kDeg;
      if (k == 4) w.true_heading_rad = 180.0 * kDeg;
      w.heading_rad = w.true_heading_rad;
      w.gimbal_pitch_rad =
          -(k * 13.37 - std::floor(k * 13.37 / 90) * 90) * kDeg;
      if (k == 2) w.gimbal_pitch_rad = -90 * kDeg;
      if (k == 5) w.gimbal_pitch_rad = 0;
      w.hold_s = k % 3 == 0 ? 1.5 : 0;
      if (w.role == WaypointRole::kSurvey) {
        w.actions.push_back(ActionType::kTakePhoto);
      }
      w.sortie = s;
      w.eta_s = 10.0 * k;
      m.waypoints.push_back(w);
    }
    MissionWaypoint r;
    r.role = WaypointRole::kReturn;
    r.geodetic = m.home.geodetic;
    r.heights = Heights(0);
    r.sortie = s;
    m.waypoints.push_back(r);
  }
  return m;
}

std::vector<const MissionWaypoint*> Flown(const Mission& m, int sortie = -1) {
  std::vector<const MissionWaypoint*> out;
  for (const auto& w : m.waypoints) {
    if ((w.role == WaypointRole::kSurvey || w.role == WaypointRole::kTransit) &&
        (sortie < 0 || w.sortie == sortie)) {
      out.push_back(&w);
    }
  }
  return out;
}

double AngleDiffDeg(double a, double b) {
  double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

double HeightIn(const MissionWaypoint& w, HeightReference ref) {
  switch (ref) {
    case HeightReference::kAmsl:
      return *w.heights.amsl_m;
    case HeightReference::kEllipsoidal:
      return *w.heights.ellipsoidal_m;
    default:
      return w.heights.relative_to_home_m;
  }
}

// Every flown waypoint within 1 cm horizontally (1e-7 deg), 1 cm
// vertically in the file's reference, 0.1 deg in heading and pitch.
void ExpectRoundTrip(const std::vector<const MissionWaypoint*>& want,
                     const ImportedMission& got, HeightReference ref,
                     bool transit_pitch_carried) {
  ASSERT_EQ(got.height_reference, ref);
  ASSERT_EQ(got.waypoints.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(i);
    const MissionWaypoint& w = *want[i];
    const auto& g = got.waypoints[i];
    EXPECT_NEAR(g.latitude_deg, w.geodetic->latitude_rad / kDeg, 1e-7);
    EXPECT_NEAR(g.longitude_deg, w.geodetic->longitude_rad / kDeg, 1e-7);
    EXPECT_NEAR(g.height_m, HeightIn(w, ref), 0.01);
    ASSERT_TRUE(g.heading_deg.has_value());
    EXPECT_LT(AngleDiffDeg(*g.heading_deg, w.true_heading_rad / kDeg), 0.1);
    const bool survey = w.role == WaypointRole::kSurvey;
    if (survey || !transit_pitch_carried) {
      ASSERT_TRUE(g.gimbal_pitch_deg.has_value());
      EXPECT_NEAR(*g.gimbal_pitch_deg, w.gimbal_pitch_rad / kDeg, 0.1);
    }
    EXPECT_EQ(g.takes_photo, survey);
    if (survey) {
      EXPECT_NEAR(g.hold_s, w.hold_s, 0.01);
    }
  }
}

// --- QGC .plan ---------------------------------------------------------

TEST(QgcPlanExport, FieldByField) {
  const Mission m = MakeMission(8);
  auto files = ExportQgcPlan(m, {});
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 1u);
  const MissionFile& f = (*files)[0];
  EXPECT_EQ(f.name_suffix, "");
  EXPECT_EQ(f.extension, "plan");
  EXPECT_EQ(f.media_type, "application/json");
  const Json doc = Json::parse(f.data);
  EXPECT_EQ(doc["fileType"], "Plan");
  EXPECT_EQ(doc["version"], 1);
  EXPECT_EQ(doc["groundStation"], "vantage");
  EXPECT_EQ(doc["geoFence"]["version"], 2);
  EXPECT_TRUE(doc["geoFence"]["circles"].is_array());
  EXPECT_TRUE(doc["geoFence"]["polygons"].is_array());
  EXPECT_EQ(doc["rallyPoints"]["version"], 2);
  EXPECT_TRUE(doc["rallyPoints"]["points"].is_array());
  const Json& mi = doc["mission"];
  EXPECT_EQ(mi["version"], 2);
  EXPECT_EQ(mi["firmwareType"], 12);
  EXPECT_EQ(mi["vehicleType"], 2);
  EXPECT_EQ(mi["globalPlanAltitudeMode"], 1);
  EXPECT_DOUBLE_EQ(mi["cruiseSpeed"].get<double>(), 8.5);
  EXPECT_DOUBLE_EQ(mi["hoverSpeed"].get<double>(), 8.5);
  ASSERT_EQ(mi["plannedHomePosition"].size(), 3u);
  EXPECT_DOUBLE_EQ(mi["plannedHomePosition"][0].get<double>(), kHomeLat);
  EXPECT_DOUBLE_EQ(mi["plannedHomePosition"][1].get<double>(), kHomeLon);
  EXPECT_DOUBLE_EQ(mi["plannedHomePosition"][2].get<double>(), kHomeAmsl);

  const Json& items = mi["items"];
  std::vector<int> commands;
  for (size_t i = 0; i < items.size(); ++i) {
    const Json& it = items[i];
    EXPECT_EQ(it["type"], "SimpleItem");
    EXPECT_EQ(it["doJumpId"], static_cast<int>(i) + 1);
    EXPECT_EQ(it["autoContinue"], true);
    ASSERT_EQ(it["params"].size(), 7u);
    commands.push_back(it["command"].get<int>());
  }
  // 22, 178, then per survey waypoint 205, 16, 2000; transit (k = 6) only
  // 16; 20 at the end.
  std::vector<int> want = {22, 178};
  for (int k = 0; k < 8; ++k) {
    if (k % 7 == 6) {
      want.push_back(16);
    } else {
      want.insert(want.end(), {205, 16, 2000});
    }
  }
  want.push_back(20);
  EXPECT_EQ(commands, want);

  const Json& takeoff = items[0];
  EXPECT_EQ(takeoff["frame"], 3);
  EXPECT_DOUBLE_EQ(takeoff["params"][4].get<double>(), kHomeLat);
  EXPECT_DOUBLE_EQ(takeoff["params"][5].get<double>(), kHomeLon);
  EXPECT_DOUBLE_EQ(takeoff["params"][6].get<double>(), 30.12);  // first wp
  EXPECT_DOUBLE_EQ(items[1]["params"][0].get<double>(), 1);     // ground speed
  EXPECT_DOUBLE_EQ(items[1]["params"][1].get<double>(), 8.5);

  // The survey waypoint k = 3: gimbal, then the waypoint.
  const auto flown = Flown(m);
  const Json& gimbal = items[2 + 3 * 3];
  const Json& wp = items[2 + 3 * 3 + 1];
  ASSERT_EQ(gimbal["command"], 205);
  EXPECT_NEAR(gimbal["params"][0].get<double>(),
              flown[3]->gimbal_pitch_rad / kDeg, 0.005);
  EXPECT_EQ(gimbal["params"][6], 2);  // MAV_MOUNT_MODE_MAVLINK_TARGETING
  ASSERT_EQ(wp["command"], 16);
  EXPECT_EQ(wp["frame"], 3);
  EXPECT_DOUBLE_EQ(wp["params"][0].get<double>(), 1.5);  // hold
  EXPECT_DOUBLE_EQ(wp["params"][1].get<double>(), 1.0);  // acceptance
  EXPECT_DOUBLE_EQ(wp["params"][3].get<double>(), 0.0);  // 359.999 -> 0
  EXPECT_NEAR(wp["params"][4].get<double>(),
              flown[3]->geodetic->latitude_rad / kDeg, 1e-8);
  EXPECT_DOUBLE_EQ(wp["params"][6].get<double>(),
                   flown[3]->heights.relative_to_home_m);
  EXPECT_EQ(wp["AltitudeMode"], 1);
  EXPECT_EQ(items.back()["command"], 20);
}

TEST(QgcPlanExport, ArduPilotAndGimbalManager) {
  ExportOptions o;
  o.firmware = ExportOptions::Firmware::kArduPilot;
  o.gimbal_command = ExportOptions::GimbalCommand::kGimbalManager;
  auto files = ExportQgcPlan(MakeMission(3), o);
  ASSERT_TRUE(files.ok()) << files.status();
  const Json doc = Json::parse((*files)[0].data);
  EXPECT_EQ(doc["mission"]["firmwareType"], 3);
  int gimbals = 0;
  for (const Json& it : doc["mission"]["items"]) {
    EXPECT_NE(it["command"], 205);
    if (it["command"] == 1000) {
      ++gimbals;
      EXPECT_TRUE(it["params"][2].is_null());  // no pitch rate
      EXPECT_TRUE(it["params"][3].is_null());
    }
  }
  EXPECT_EQ(gimbals, 3);
}

TEST(QgcPlan, RoundTrip) {
  for (const auto gimbal : {ExportOptions::GimbalCommand::kMountControl,
                            ExportOptions::GimbalCommand::kGimbalManager}) {
    const Mission m = MakeMission(20);
    ExportOptions o;
    o.gimbal_command = gimbal;
    auto files = ExportQgcPlan(m, o);
    ASSERT_TRUE(files.ok()) << files.status();
    auto got = formats::ReadQgcPlan((*files)[0].data);
    ASSERT_TRUE(got.ok()) << got.status();
    ExpectRoundTrip(Flown(m), *got, HeightReference::kRelativeToHome, true);
    ASSERT_TRUE(got->home.has_value());
    EXPECT_NEAR(got->home->height_m, kHomeAmsl, 1e-9);
  }
}

TEST(QgcPlanExport, OneFilePerSortie) {
  const Mission m = MakeMission(10, 3);
  auto files = ExportQgcPlan(m, {});
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 3u);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ((*files)[s].name_suffix, ".sortie" + std::to_string(s + 1));
    auto got = formats::ReadQgcPlan((*files)[s].data);
    ASSERT_TRUE(got.ok()) << got.status();
    ExpectRoundTrip(Flown(m, s), *got, HeightReference::kRelativeToHome, true);
    const Json doc = Json::parse((*files)[s].data);
    EXPECT_EQ(doc["mission"]["items"][0]["command"], 22);
    EXPECT_EQ(doc["mission"]["items"].back()["command"], 20);
  }
}

TEST(MissionFormats, RefuseLocalMissions) {
  Mission m = MakeMission(3);
  for (auto& w : m.waypoints) w.geodetic.reset();
  m.home.geodetic.reset();
  for (auto* fn :
       {&ExportQgcPlan, &ExportMavlinkWpl, &ExportDjiWpml, &ExportLitchiCsv}) {
    auto r = fn(m, {});
    EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_THAT(std::string(r.status().message()), HasSubstr("WGS84"));
  }
}

TEST(MissionFormats, RefuseEmptyMissions) {
  Mission m = MakeMission(0);
  for (auto* fn :
       {&ExportQgcPlan, &ExportMavlinkWpl, &ExportDjiWpml, &ExportLitchiCsv}) {
    EXPECT_EQ(fn(m, {}).status().code(), absl::StatusCode::kFailedPrecondition);
  }
}

TEST(QgcPlanExport, NeedsHomeAmsl) {
  Mission m = MakeMission(3);
  m.home.heights.amsl_m.reset();
  auto r = ExportQgcPlan(m, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("mean sea level"));
}

// --- QGC .plan import: the real files ------------------------------------

TEST(QgcPlanImport, RealFiles) {
  struct Case {
    const char* file;
    size_t waypoints;
  };
  for (const Case& c :
       {Case{"qgroundcontrol_sample.plan", 3}, Case{"SectionTest.plan", 3},
        Case{"custom_ce_geofence_home_base.plan", 0},
        Case{"qgroundcontrol_sample_with_digicam_control.plan", 0}}) {
    SCOPED_TRACE(c.file);
    auto got = formats::ReadQgcPlan(
        ReadAll(SharedData(std::string("qgc-plan/") + c.file)));
    ASSERT_TRUE(got.ok()) << got.status();
    EXPECT_EQ(got->waypoints.size(), c.waypoints);
  }
  auto sample = formats::ReadQgcPlan(
      ReadAll(SharedData("qgc-plan/qgroundcontrol_sample.plan")));
  ASSERT_TRUE(sample.ok());
  EXPECT_EQ(sample->height_reference, HeightReference::kRelativeToHome);
  EXPECT_DOUBLE_EQ(sample->waypoints[0].latitude_deg, 47.39777106);
  EXPECT_DOUBLE_EQ(sample->waypoints[0].height_m, 50);
  EXPECT_TRUE(sample->waypoints[0].takes_photo);
  EXPECT_FALSE(sample->waypoints[0].heading_deg.has_value());  // yaw null
  EXPECT_NEAR(sample->home->height_m, 488.931, 1e-3);

  // SectionTest: the 205 after waypoint 2 sets the pitch of waypoint 2
  // (no photo between) and of the one after.
  auto section =
      formats::ReadQgcPlan(ReadAll(SharedData("qgc-plan/SectionTest.plan")));
  ASSERT_TRUE(section.ok()) << section.status();
  EXPECT_FALSE(section->waypoints[0].gimbal_pitch_deg.has_value());
  EXPECT_TRUE(section->waypoints[1].gimbal_pitch_deg.has_value());
  EXPECT_TRUE(section->waypoints[2].gimbal_pitch_deg.has_value());

  auto survey = formats::ReadQgcPlan(
      ReadAll(SharedData("qgc-plan/qgroundcontrol_sample_with_survey.plan")));
  ASSERT_TRUE(survey.ok()) << survey.status();
  EXPECT_EQ(survey->waypoints.size(), 8u);  // the 16s of its Items
  EXPECT_NEAR(survey->waypoints[0].latitude_deg, 47.397705960554916, 1e-12);

  auto io = formats::ReadSceneWaypointsFile(
      SharedData("qgc-plan/qgroundcontrol_sample_with_survey.plan"),
      io::WaypointFormat::kQgcPlan);
  ASSERT_TRUE(io.ok()) << io.status();
  EXPECT_EQ(io->crs, "EPSG:4326");
  EXPECT_NEAR(io->waypoints[0].position.x(), 8.546339694155481, 1e-12);
  EXPECT_NEAR(io->waypoints[0].position.y(), 47.397705960554916, 1e-12);
}

TEST(QgcPlanImport, NegativeCasesRefusedLikeMavsdk) {
  struct Case {
    const char* file;
    const char* reason;
  };
  for (const Case& c :
       {Case{"qgroundcontrol_sample_with_survey_missing_items.plan", "Items"},
        Case{"qgroundcontrol_sample_with_survey_wrong_version.plan",
             "survey version 9"},
        Case{"qgroundcontrol_sample_without_mission.plan", "no \"mission\""},
        Case{"qgroundcontrol_sample_wrong_mission_version.plan",
             "mission version 7"},
        Case{"qgroundcontrol_sample_wrong_overall_version.plan",
             "plan version 42"},
        Case{"qgroundcontrol_sample_with_structured_scan.plan",
             "StructureScan"}}) {
    SCOPED_TRACE(c.file);
    auto got = formats::ReadQgcPlan(
        ReadAll(SharedData(std::string("qgc-plan/") + c.file)));
    ASSERT_FALSE(got.ok());
    EXPECT_EQ(got.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(got.status().message()), HasSubstr(c.reason));
  }
}

TEST(QgcPlanImport, MalformedAndWrongTypes) {
  const std::string good =
      ReadAll(SharedData("qgc-plan/qgroundcontrol_sample.plan"));
  Json doc = Json::parse(good);
  auto refuse = [](const Json& d, const char* what) {
    auto r = formats::ReadQgcPlan(d.dump());
    EXPECT_FALSE(r.ok()) << what;
    if (!r.ok()) {
      EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << what;
    }
  };
  {
    Json d = doc;
    d["mission"]["items"] = Json::object();
    refuse(d, "items object");
  }
  {
    Json d = doc;
    d["mission"]["items"][1]["params"][4] = "47.3";
    refuse(d, "string param");
  }
  {
    Json d = doc;
    d["mission"]["items"][1]["params"].erase(0);
    refuse(d, "6 params");
  }
  {
    Json d = doc;
    d["version"] = "1";
    refuse(d, "string version");
  }
  {
    Json d = doc;
    d["mission"]["items"][1]["command"] = 1e30;
    refuse(d, "huge command");
  }
  {
    Json d = doc;
    d["mission"]["items"][1]["params"][4] = 91.0;
    refuse(d, "latitude 91");
  }
  {
    Json d = doc;
    d.erase("rallyPoints");
    refuse(d, "no rallyPoints");
  }
  {
    Json d = doc;
    d.erase("geoFence");
    refuse(d, "no geoFence");
  }
  {
    Json d = doc;
    d["mission"]["items"][1]["frame"] = 0;  // AMSL beside relative items
    refuse(d, "mixed frames");
  }
  {
    Json d = doc;
    d["mission"]["items"][1]["frame"] = 1;  // local NED
    refuse(d, "local frame");
  }
  {
    Json d = doc;
    d["mission"]["plannedHomePosition"] = {1, 2};
    refuse(d, "2-element home");
  }
  // Truncated at every 97th byte: never OK (it is one JSON document).
  for (size_t n = 0; n < good.size() - 2; n += 97) {
    EXPECT_FALSE(formats::ReadQgcPlan(good.substr(0, n)).ok()) << n;
  }
  // Deep nesting is refused, not recursed.
  std::string deep = "{\"fileType\":\"Plan\",\"x\":" + std::string(10000, '[');
  EXPECT_FALSE(formats::ReadQgcPlan(deep).ok());
}

// Bit flips must give a status (either way), never a crash.
template <typename Reader>
void FlipBits(const std::string& good, Reader read, int flips = 400) {
  std::mt19937 rng(8);
  for (int i = 0; i < flips; ++i) {
    std::string bad = good;
    const size_t at = rng() % bad.size();
    bad[at] = static_cast<char>(bad[at] ^ (1 << (rng() % 8)));
    (void)read(bad);
  }
}

TEST(MissionFormatsHostile, BitFlips) {
  FlipBits(
      ReadAll(SharedData("qgc-plan/qgroundcontrol_sample_with_survey.plan")),
      formats::ReadQgcPlan);
  FlipBits(ReadAll(SharedData("mavlink-wpl/qgc__MissionPlanner.waypoints.txt")),
           formats::ReadMavlinkWpl);
  FlipBits(ReadAll(SharedData("litchi-csv/waypoints.csv")),
           formats::ReadLitchiCsv);
  FlipBits(ReadAll(SharedData("dji-wpml/mapping3d.kmz")), formats::ReadDjiWpml,
           200);
  auto kmz = ExportDjiWpml(MakeMission(5), {});
  ASSERT_TRUE(kmz.ok());
  FlipBits((*kmz)[0].data, formats::ReadDjiWpml, 400);
}

// --- MAVLink WPL ---------------------------------------------------------

TEST(MavlinkWplExport, StructureAndRoundTrip) {
  const Mission m = MakeMission(9);
  auto files = ExportMavlinkWpl(m, {});
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 1u);
  const std::string& text = (*files)[0].data;
  EXPECT_EQ(text.find('\r'), std::string::npos);
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "QGC WPL 110");
  std::getline(in, line);
  std::vector<std::string> f;
  std::stringstream ls(line);
  for (std::string x; std::getline(ls, x, '\t');) f.push_back(x);
  ASSERT_EQ(f.size(), 12u);
  EXPECT_EQ(f[0], "0");   // seq
  EXPECT_EQ(f[1], "1");   // current
  EXPECT_EQ(f[2], "0");   // frame: global AMSL
  EXPECT_EQ(f[3], "16");  // home as a waypoint
  EXPECT_EQ(f[8], "52.00012345");
  EXPECT_EQ(f[9], "4.37023456");
  EXPECT_EQ(f[10], "0.53");
  int rows = 0;
  int seq = 1;
  while (std::getline(in, line)) {
    std::stringstream rs(line);
    std::vector<std::string> g;
    for (std::string x; std::getline(rs, x, '\t');) g.push_back(x);
    ASSERT_EQ(g.size(), 12u) << line;
    EXPECT_EQ(g[0], std::to_string(seq++));
    if (g[3] == "16" || g[3] == "22") {
      EXPECT_EQ(g[2], "3");
    }
    ++rows;
  }
  EXPECT_GT(rows, 9);

  auto got = formats::ReadMavlinkWpl(text);
  ASSERT_TRUE(got.ok()) << got.status();
  ExpectRoundTrip(Flown(m), *got, HeightReference::kRelativeToHome, true);
  ASSERT_TRUE(got->home.has_value());
  EXPECT_DOUBLE_EQ(got->home->height_m, kHomeAmsl);

  ExportOptions o;
  o.gimbal_command = ExportOptions::GimbalCommand::kGimbalManager;
  auto mgr = ExportMavlinkWpl(m, o);
  ASSERT_TRUE(mgr.ok());
  EXPECT_THAT((*mgr)[0].data, HasSubstr("\t1000\t"));
  EXPECT_THAT((*mgr)[0].data, HasSubstr("NaN"));
  auto back = formats::ReadMavlinkWpl((*mgr)[0].data);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectRoundTrip(Flown(m), *back, HeightReference::kRelativeToHome, true);
}

TEST(MavlinkWplExport, SortiesAndCrlfReading) {
  const Mission m = MakeMission(6, 2);
  auto files = ExportMavlinkWpl(m, {});
  ASSERT_TRUE(files.ok());
  ASSERT_EQ(files->size(), 2u);
  EXPECT_EQ((*files)[1].name_suffix, ".sortie2");
  std::string crlf;
  for (const char c : (*files)[1].data) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  auto got = formats::ReadMavlinkWpl(crlf);
  ASSERT_TRUE(got.ok()) << got.status();
  ExpectRoundTrip(Flown(m, 1), *got, HeightReference::kRelativeToHome, true);
}

TEST(MavlinkWplImport, RealFiles) {
  auto mp = formats::ReadMavlinkWpl(
      ReadAll(SharedData("mavlink-wpl/qgc__MissionPlanner.waypoints.txt")));
  ASSERT_TRUE(mp.ok()) << mp.status();
  ASSERT_TRUE(mp->home.has_value());
  EXPECT_DOUBLE_EQ(mp->home->latitude_deg, 40.122269);
  EXPECT_NEAR(mp->home->height_m, 1543.079956, 1e-9);
  EXPECT_EQ(mp->height_reference, HeightReference::kRelativeToHome);
  ASSERT_GE(mp->waypoints.size(), 5u);
  EXPECT_DOUBLE_EQ(mp->waypoints[0].latitude_deg, 40.122993);
  EXPECT_DOUBLE_EQ(mp->waypoints[0].height_m, 100);

  // No home row (row 0 is a takeoff), frame 5 = AMSL.
  auto mavsdk = formats::ReadMavlinkWpl(
      ReadAll(SharedData("mavlink-wpl/mavsdk__mission_planner_sample.txt")));
  ASSERT_TRUE(mavsdk.ok()) << mavsdk.status();
  EXPECT_FALSE(mavsdk->home.has_value());
  EXPECT_EQ(mavsdk->height_reference, HeightReference::kAmsl);
  EXPECT_EQ(mavsdk->waypoints.size(), 2u);

  // Takeoff, aux commands (218, 93) and RTL: no viewpoint.
  auto aux = formats::ReadMavlinkWpl(ReadAll(SharedData(
      "mavlink-wpl/ardupilot__AuxFunctionsInMission__aux_functions.txt")));
  ASSERT_TRUE(aux.ok()) << aux.status();
  EXPECT_TRUE(aux->home.has_value());
  EXPECT_EQ(aux->waypoints.size(), 0u);
  auto speed = formats::ReadMavlinkWpl(ReadAll(
      SharedData("mavlink-wpl/ardupilot__DO_CHANGE_SPEED__mission.txt")));
  ASSERT_TRUE(speed.ok()) << speed.status();
  EXPECT_TRUE(speed->home.has_value());
  EXPECT_GE(speed->waypoints.size(), 1u);
  auto io = formats::ReadSceneWaypointsFile(
      SharedData("mavlink-wpl/mavsdk__mission_planner_sample.txt"),
      io::WaypointFormat::kMavlinkWpl);
  ASSERT_TRUE(io.ok()) << io.status();
  EXPECT_EQ(io->crs, "EPSG:9707");
}

TEST(MavlinkWplImport, Malformed) {
  const std::string good =
      "QGC WPL 110\n"
      "0\t1\t0\t16\t0\t0\t0\t0\t52.1\t4.3\t5\t1\n"
      "1\t0\t3\t16\t0\t0\t0\t0\t52.2\t4.4\t30\t1\n";
  ASSERT_TRUE(formats::ReadMavlinkWpl(good).ok());
  for (const std::string& bad :
       {std::string(""), std::string("QGC WPL 100\n"),
        std::string("QGC WPL 110\n1\t0\t3\t16\t0\t0\t0\t0\t52.2\t4.4\t30\n"),
        std::string("QGC WPL 110\n1\t0\tx\t16\t0\t0\t0\t0\t52.2\t4.4\t30\t1\n"),
        std::string(
            "QGC WPL 110\n1\t0\t3\t16\t0\t0\t0\t0\t52.2\t4.4\tinf\t1\n"),
        std::string("QGC WPL 110\n1\t0\t3\t16\t0\t0\t0\t0\t95\t4.4\t30\t1\n"),
        std::string("QGC WPL 110\n1\t0\t1\t16\t0\t0\t0\t0\t5\t4.4\t30\t1\n"),
        std::string("QGC WPL 110\n1\t0\t3\t16\t0\t0\t0\t0\t52.2\t4.4\t30\t1\n"
                    "2\t0\t0\t16\t0\t0\t0\t0\t52.2\t4.4\t30\t1\n"),
        std::string("QGC WPL 110\n") + std::string(10000, '1') + "\n",
        std::string("QGC WPL 110\n1\t0\t3\t99999999999999999999\t0\t0\t0\t0"
                    "\t52.2\t4.4\t30\t1\n")}) {
    EXPECT_FALSE(formats::ReadMavlinkWpl(bad).ok()) << EscapeForLog(bad);
  }
  // Truncated mid-row: the short row is refused.
  EXPECT_FALSE(formats::ReadMavlinkWpl(good.substr(0, good.size() - 8)).ok());
}

// --- Litchi CSV ----------------------------------------------------------

TEST(LitchiCsvExport, HeaderMatchesRealFileAndRoundTrip) {
  const std::string real = ReadAll(SharedData("litchi-csv/waypoints.csv"));
  const std::string real_header = real.substr(0, real.find('\n'));
  const Mission m = MakeMission(12);
  auto files = ExportLitchiCsv(m, {});
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 1u);
  const std::string& text = (*files)[0].data;
  EXPECT_EQ(text.substr(0, text.find('\n')), real_header);
  EXPECT_EQ((*files)[0].extension, "csv");
  auto got = formats::ReadLitchiCsv(text);
  ASSERT_TRUE(got.ok()) << got.status();
  ExpectRoundTrip(Flown(m), *got, HeightReference::kRelativeToHome, false);
  // Survey row: tilt (5), stay (0) for the hold, photo (1).
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);  // k = 0: hold 1.5 s
  EXPECT_THAT(line, HasSubstr(",2,0,5,0,0,1500,1,0,-1,0"));
}

TEST(LitchiCsvExport, SplitsIntoPartsNeverTruncates) {
  const Mission m = MakeMission(250);
  ExportOptions o;
  o.litchi_max_waypoints = 99;
  auto files = ExportLitchiCsv(m, o);
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 3u);
  std::vector<formats::ImportedWaypoint> all;
  const size_t sizes[] = {99, 99, 52};
  for (size_t p = 0; p < 3; ++p) {
    EXPECT_EQ((*files)[p].name_suffix, ".part" + std::to_string(p + 1));
    auto got = formats::ReadLitchiCsv((*files)[p].data);
    ASSERT_TRUE(got.ok()) << got.status();
    EXPECT_EQ(got->waypoints.size(), sizes[p]);
    all.insert(all.end(), got->waypoints.begin(), got->waypoints.end());
  }
  ImportedMission joined;
  joined.waypoints = all;
  ExpectRoundTrip(Flown(m), joined, HeightReference::kRelativeToHome, false);

  const Mission two = MakeMission(30, 2);
  o.litchi_max_waypoints = 10;
  auto parts = ExportLitchiCsv(two, o);
  ASSERT_TRUE(parts.ok());
  ASSERT_EQ(parts->size(), 4u);
  EXPECT_EQ((*parts)[0].name_suffix, ".sortie1.part1");
  EXPECT_EQ((*parts)[3].name_suffix, ".sortie2.part2");
  o.litchi_max_waypoints = 0;
  EXPECT_EQ(ExportLitchiCsv(two, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LitchiCsvImport, RealFileAndMalformed) {
  auto got =
      formats::ReadLitchiCsv(ReadAll(SharedData("litchi-csv/waypoints.csv")));
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->waypoints.size(), 52u);
  EXPECT_EQ(got->height_reference, HeightReference::kAboveGround);
  EXPECT_DOUBLE_EQ(got->waypoints[0].latitude_deg, 21.2568756);
  EXPECT_DOUBLE_EQ(*got->waypoints[0].heading_deg, 180.0);
  EXPECT_NEAR(got->waypoints[0].hold_s, 1.5, 1e-9);
  EXPECT_TRUE(got->waypoints[1].takes_photo);
  // Truncated inside the last row: its field count is short.
  const std::string real = ReadAll(SharedData("litchi-csv/waypoints.csv"));
  EXPECT_FALSE(formats::ReadLitchiCsv(real.substr(0, real.size() - 12)).ok());
  auto io = formats::ReadSceneWaypointsFile(
      SharedData("litchi-csv/waypoints.csv"), io::WaypointFormat::kLitchiCsv);
  ASSERT_TRUE(io.ok()) << io.status();
  EXPECT_EQ(io->crs, "EPSG:4326");

  for (const std::string& bad :
       {std::string(""), std::string("lat,lon,alt\n1,2,3\n"),
        std::string("latitude,longitude,altitude(m)\n1,2\n"),
        std::string("latitude,longitude,altitude(m)\n1,x,3\n"),
        std::string("latitude,longitude,altitude(m)\n1,nan,3\n"),
        std::string("latitude,longitude,altitude(m),altitudemode\n1,2,3,0\n"
                    "1,2,3,1\n"),
        std::string("latitude,longitude,altitude(m),altitudemode\n1,2,3,7\n"),
        std::string("latitude,latitude,altitude(m)\n1,2,3\n")}) {
    EXPECT_FALSE(formats::ReadLitchiCsv(bad).ok()) << bad;
  }
}

// Found by fuzzing (tests/fuzz, fuzz_litchi_csv): a code column beyond
// int's range was cast to int, undefined behaviour that UBSan (make
// test-asan) stops at. Such a code is no code Litchi knows.
TEST(LitchiCsvImport, CodesBeyondIntAreNoCodes) {
  const std::string head =
      "latitude,longitude,altitude(m),gimbalmode,gimbalpitchangle,"
      "actiontype1,actionparam1\n";
  auto got = formats::ReadLitchiCsv(head + "52,4,30,-1e20,-30,-1e+66,0\n" +
                                    "52,4,30,2,-45,1e300,5\n");
  ASSERT_TRUE(got.ok()) << got.status();
  ASSERT_EQ(got->waypoints.size(), 2u);
  EXPECT_FALSE(got->waypoints[0].gimbal_pitch_deg.has_value());
  EXPECT_FALSE(got->waypoints[0].takes_photo);
  EXPECT_EQ(got->waypoints[0].hold_s, 0);
  EXPECT_EQ(got->waypoints[1].gimbal_pitch_deg, -45);
  EXPECT_FALSE(got->waypoints[1].takes_photo);
  EXPECT_FALSE(
      formats::ReadLitchiCsv("latitude,longitude,altitude(m),altitudemode\n"
                             "52,4,30,4294967296\n")
          .ok());
}

// --- DJI WPML ------------------------------------------------------------

std::vector<std::pair<std::string, std::string>> Unzip(const std::string& z) {
  std::vector<std::pair<std::string, std::string>> out;
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(z.data(), z.size(), 0, &err);
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY, &err);
  if (za == nullptr) {
    zip_source_free(src);
    return out;
  }
  for (zip_int64_t i = 0; i < zip_get_num_entries(za, 0); ++i) {
    zip_stat_t st;
    zip_stat_index(za, i, 0, &st);
    std::string data(st.size, '\0');
    zip_file_t* f = zip_fopen_index(za, i, 0);
    zip_fread(f, data.data(), st.size);
    zip_fclose(f);
    out.emplace_back(st.name, data);
  }
  zip_discard(za);
  return out;
}

std::string Zip(const std::vector<std::pair<std::string, std::string>>& files) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* mem = zip_source_buffer_create(nullptr, 0, 0, &err);
  zip_t* za = zip_open_from_source(mem, ZIP_TRUNCATE, &err);
  zip_source_keep(mem);
  for (const auto& [name, data] : files) {
    zip_source_t* s = zip_source_buffer(za, data.data(), data.size(), 0);
    zip_file_add(za, name.c_str(), s, 0);
  }
  zip_close(za);
  zip_source_open(mem);
  zip_source_seek(mem, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(mem);
  zip_source_seek(mem, 0, SEEK_SET);
  std::string out(static_cast<size_t>(size), '\0');
  zip_source_read(mem, out.data(), size);
  zip_source_close(mem);
  zip_source_free(mem);
  return out;
}

TEST(DjiWpmlExport, KmzStructure) {
  const Mission m = MakeMission(6);
  auto files = ExportDjiWpml(m, {});
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 1u);
  EXPECT_EQ((*files)[0].extension, "kmz");
  const auto entries = Unzip((*files)[0].data);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].first, "wpmz/template.kml");
  EXPECT_EQ(entries[1].first, "wpmz/waylines.wpml");
  const std::string& tpl = entries[0].second;
  const std::string& wl = entries[1].second;
  for (const std::string* x : {&tpl, &wl}) {
    EXPECT_THAT(*x, HasSubstr("xmlns:wpml=\"http://www.dji.com/wpmz/1.0.2\""));
    for (const char* e :
         {"<wpml:flyToWaylineMode>safely<", "<wpml:finishAction>goHome<",
          "<wpml:exitOnRCLost>executeLostAction<",
          "<wpml:executeRCLostAction>goBack<", "<wpml:takeOffSecurityHeight>",
          "<wpml:globalTransitionalSpeed>8.5<", "<wpml:droneEnumValue>",
          "<wpml:payloadEnumValue>", "<wpml:actionActuatorFunc>gimbalRotate<",
          "<wpml:actionActuatorFunc>takePhoto<", "<wpml:waypointTurnMode>",
          "<wpml:index>5</wpml:index>"}) {
      EXPECT_THAT(*x, HasSubstr(e));
    }
    EXPECT_THAT(*x, ::testing::Not(HasSubstr("<wpml:index>6</wpml:index>")));
  }
  EXPECT_THAT(tpl, HasSubstr("<wpml:takeOffRefPoint>52.00012345,4.37023456,"
                             "43.87</wpml:takeOffRefPoint>"));
  EXPECT_THAT(tpl, HasSubstr("<wpml:templateType>waypoint<"));
  EXPECT_THAT(wl, HasSubstr("<wpml:executeHeightMode>relativeToStartPoint<"));
  // Element order of a Pilot 2 wayline Placemark.
  const size_t p = wl.find("<Placemark>");
  std::vector<size_t> at;
  for (const char* e :
       {"<Point>", "<wpml:index>", "<wpml:executeHeight>",
        "<wpml:waypointSpeed>", "<wpml:waypointHeadingParam>",
        "<wpml:waypointTurnParam>", "<wpml:useStraightLine>",
        "<wpml:actionGroup>", "<wpml:waypointGimbalHeadingParam>",
        "<wpml:isRisky>"}) {
    at.push_back(wl.find(e, p));
  }
  EXPECT_TRUE(std::is_sorted(at.begin(), at.end()));
  EXPECT_EQ(std::find(at.begin(), at.end(), std::string::npos), at.end());
}

TEST(DjiWpml, RoundTripPerHeightMode) {
  const Mission m = MakeMission(15);
  struct Case {
    ExportOptions::DjiHeightMode mode;
    HeightReference ref;
  };
  for (const Case& c :
       {Case{ExportOptions::DjiHeightMode::kRelativeToStartPoint,
             HeightReference::kRelativeToHome},
        Case{ExportOptions::DjiHeightMode::kWgs84,
             HeightReference::kEllipsoidal},
        Case{ExportOptions::DjiHeightMode::kEgm96,
             HeightReference::kEllipsoidal}}) {
    ExportOptions o;
    o.dji_height_mode = c.mode;
    auto files = ExportDjiWpml(m, o);
    ASSERT_TRUE(files.ok()) << files.status();
    auto got = formats::ReadDjiWpml((*files)[0].data);
    ASSERT_TRUE(got.ok()) << got.status();
    // Transit waypoints have no gimbal action.
    ExpectRoundTrip(Flown(m), *got, c.ref, true);
    if (c.mode == ExportOptions::DjiHeightMode::kEgm96) {
      const auto entries = Unzip((*files)[0].data);
      EXPECT_THAT(entries[0].second, HasSubstr("<wpml:heightMode>EGM96<"));
      // The template's heights are AMSL: ellipsoidal minus the geoid.
      const auto& w0 = *Flown(m)[0];
      EXPECT_THAT(entries[0].second,
                  HasSubstr("<wpml:height>" +
                            formats::internal::Num(*w0.heights.amsl_m, 2) +
                            "</wpml:height>"));
      EXPECT_NEAR(*w0.heights.ellipsoidal_m - *w0.heights.amsl_m, kGeoid, 1e-9);
    }
  }
}

TEST(DjiWpmlExport, MissingHeightReferenceNamed) {
  Mission m = MakeMission(3);
  for (auto& w : m.waypoints) w.heights.ellipsoidal_m.reset();
  ExportOptions o;
  o.dji_height_mode = ExportOptions::DjiHeightMode::kWgs84;
  auto r = ExportDjiWpml(m, o);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("ellipsoidal"));
  o.dji_height_mode = ExportOptions::DjiHeightMode::kRelativeToStartPoint;
  EXPECT_TRUE(ExportDjiWpml(m, o).ok());

  Mission nap = MakeMission(3);
  nap.amsl_datum = "NAP (EPSG:5709) taken as mean sea level";
  o.dji_height_mode = ExportOptions::DjiHeightMode::kEgm96;
  auto e = ExportDjiWpml(nap, o);
  EXPECT_EQ(e.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(e.status().message()), HasSubstr("EGM96"));
}

TEST(DjiWpmlImport, RealFiles) {
  struct Case {
    const char* file;
    size_t placemarks;
    HeightReference ref;
  };
  for (const Case& c :
       {Case{"waypoint.kmz", 0, HeightReference::kRelativeToHome},
        Case{"mapping3d.kmz", 33, HeightReference::kEllipsoidal},
        Case{"facade_slope_route.kmz", 0, HeightReference::kEllipsoidal},
        Case{"geometry_fine_route.kmz", 1937, HeightReference::kEllipsoidal}}) {
    SCOPED_TRACE(c.file);
    const std::string kmz =
        ReadAll(SharedData(std::string("dji-wpml/") + c.file));
    auto got = formats::ReadDjiWpml(kmz);
    ASSERT_TRUE(got.ok()) << got.status();
    const auto entries = Unzip(kmz);
    std::string wl;
    for (const auto& [n, d] : entries) {
      if (n == "wpmz/waylines.wpml") wl = d;
    }
    size_t count = 0;
    for (size_t at = wl.find("<Placemark>"); at != std::string::npos;
         at = wl.find("<Placemark>", at + 1)) {
      ++count;
    }
    EXPECT_EQ(got->waypoints.size(), count);
    if (c.placemarks > 0) {
      EXPECT_EQ(count, c.placemarks);
    }
    if (std::string(c.file) != "facade_slope_route.kmz") {
      EXPECT_EQ(got->height_reference, c.ref);
    }
  }
  auto m3 = formats::ReadDjiWpml(ReadAll(SharedData("dji-wpml/mapping3d.kmz")));
  ASSERT_TRUE(m3.ok());
  EXPECT_DOUBLE_EQ(m3->waypoints[0].longitude_deg, 113.938299956307);
  EXPECT_DOUBLE_EQ(m3->waypoints[0].height_m, 327.372056231706);
  EXPECT_DOUBLE_EQ(*m3->waypoints[0].gimbal_pitch_deg, -90);
  EXPECT_NEAR(*m3->waypoints[0].heading_deg, 360 - 0.9994810961702, 1e-9);
  EXPECT_TRUE(m3->waypoints[0].takes_photo);
  auto wp = formats::ReadDjiWpml(ReadAll(SharedData("dji-wpml/waypoint.kmz")));
  ASSERT_TRUE(wp.ok());
  EXPECT_NEAR(*wp->waypoints[0].gimbal_pitch_deg, -81.443, 1e-9);
  auto io = formats::ReadSceneWaypointsFile(
      SharedData("dji-wpml/mapping3d.kmz"), io::WaypointFormat::kDjiWpml);
  ASSERT_TRUE(io.ok()) << io.status();
  EXPECT_EQ(io->crs, "EPSG:4979");
}

TEST(DjiWpmlImport, HostileArchives) {
  auto kmz = ExportDjiWpml(MakeMission(4), {});
  ASSERT_TRUE(kmz.ok());
  const std::string good = (*kmz)[0].data;
  ASSERT_TRUE(formats::ReadDjiWpml(good).ok());
  // Truncated archives: the central directory is at the end.
  for (size_t n : {size_t{0}, size_t{10}, good.size() / 2, good.size() - 1}) {
    EXPECT_FALSE(formats::ReadDjiWpml(good.substr(0, n)).ok()) << n;
  }
  EXPECT_FALSE(formats::ReadDjiWpml("not a zip at all").ok());
  // A directory record claiming a 4 GiB entry is refused before inflating:
  // patch the uncompressed size of every central directory record.
  std::string bomb = good;
  for (size_t at = bomb.find("PK\x01\x02"); at != std::string::npos;
       at = bomb.find("PK\x01\x02", at + 4)) {
    for (int b = 0; b < 4; ++b) bomb[at + 24 + b] = '\xF0';
  }
  auto r = formats::ReadDjiWpml(bomb);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()),
              ::testing::AnyOf(HasSubstr("MiB"), HasSubstr("zip")));
  // Too many entries.
  std::vector<std::pair<std::string, std::string>> many;
  for (int i = 0; i < 4100; ++i)
    many.emplace_back("f" + std::to_string(i), "x");
  auto m = formats::ReadDjiWpml(Zip(many));
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(std::string(m.status().message()), HasSubstr("entries"));
  // No waylines.
  auto none = formats::ReadDjiWpml(Zip({{"wpmz/template.kml", "<kml/>"}}));
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(std::string(none.status().message()), HasSubstr("waylines"));
  // A KMZ whose XML is broken, deep, or has a DOCTYPE (entity expansion).
  EXPECT_FALSE(
      formats::ReadDjiWpml(Zip({{"wpmz/waylines.wpml", "<kml><Document>"}}))
          .ok());
  std::string deep;
  for (int i = 0; i < 100; ++i) deep += "<a>";
  EXPECT_FALSE(formats::ReadWaylinesWpml(deep).ok());
  auto laughs = formats::ReadWaylinesWpml(
      "<?xml version=\"1.0\"?><!DOCTYPE kml [<!ENTITY a \"aaaa\">]>"
      "<kml>&a;</kml>");
  ASSERT_FALSE(laughs.ok());
  EXPECT_THAT(std::string(laughs.status().message()), HasSubstr("DOCTYPE"));
  // Placemark garbage.
  const std::string head =
      "<kml xmlns:wpml=\"http://www.dji.com/wpmz/1.0.6\"><Document><Folder>"
      "<wpml:executeHeightMode>WGS84</wpml:executeHeightMode><Placemark>";
  for (const std::string& body :
       {std::string("<Point><coordinates>1</coordinates></Point>"
                    "<wpml:executeHeight>3</wpml:executeHeight>"),
        std::string("<Point><coordinates>1,95</coordinates></Point>"
                    "<wpml:executeHeight>3</wpml:executeHeight>"),
        std::string("<Point><coordinates>1,2</coordinates></Point>"),
        std::string("<Point><coordinates>1,2</coordinates></Point>"
                    "<wpml:executeHeight>nan</wpml:executeHeight>")}) {
    EXPECT_FALSE(formats::ReadWaylinesWpml(
                     head + body + "</Placemark></Folder></Document></kml>")
                     .ok())
        << body;
  }
  EXPECT_TRUE(formats::ReadWaylinesWpml(
                  head + "<Point><coordinates>1,2</coordinates></Point>"
                         "<wpml:executeHeight>3</wpml:executeHeight>"
                         "</Placemark></Folder></Document></kml>")
                  .ok());
}

// --- through io::ReadWaypoints -----------------------------------------

TEST(MissionFormatsIo, FormatNamesAndCrs) {
  for (const auto& [name, f] :
       std::vector<std::pair<std::string, io::WaypointFormat>>{
           {"qgc-plan", io::WaypointFormat::kQgcPlan},
           {"mavlink-wpl", io::WaypointFormat::kMavlinkWpl},
           {"dji-wpml", io::WaypointFormat::kDjiWpml},
           {"litchi-csv", io::WaypointFormat::kLitchiCsv}}) {
    auto parsed = io::ParseWaypointFormat(name);
    ASSERT_TRUE(parsed.ok()) << name;
    EXPECT_EQ(*parsed, f);
  }
  const Mission m = MakeMission(5);
  auto plan = ExportQgcPlan(m, {});
  ASSERT_TRUE(plan.ok());
  std::istringstream in((*plan)[0].data);
  auto wps = formats::ReadSceneWaypoints(in, io::WaypointFormat::kQgcPlan);
  ASSERT_TRUE(wps.ok()) << wps.status();
  ASSERT_EQ(wps->waypoints.size(), 5u);
  EXPECT_NEAR(wps->waypoints[1].position.x(),
              Flown(m)[1]->geodetic->longitude_rad / kDeg, 1e-7);
  EXPECT_NEAR(*wps->waypoints[1].heading_rad, Flown(m)[1]->true_heading_rad,
              0.1 * kDeg);
  // A plan without positional items gives no scene.
  std::istringstream empty(
      ReadAll(SharedData("qgc-plan/custom_ce_geofence_home_base.plan")));
  EXPECT_FALSE(
      formats::ReadSceneWaypoints(empty, io::WaypointFormat::kQgcPlan).ok());
  // core/io itself reads only its own formats (layering).
  std::istringstream plan_in((*plan)[0].data);
  EXPECT_FALSE(io::ReadWaypoints(plan_in, io::WaypointFormat::kQgcPlan).ok());
  // vantage's own formats state no CRS.
  std::istringstream csv("x,y,z\n1,2,3\n");
  auto c = formats::ReadSceneWaypoints(csv, io::WaypointFormat::kCsv);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->crs, "");
}

TEST(MissionFormatsCommon, SceneWaypointsAndHelpers) {
  EXPECT_EQ(formats::SceneCrsFor(HeightReference::kRelativeToHome),
            "EPSG:4326");
  EXPECT_EQ(formats::SceneCrsFor(HeightReference::kAboveGround), "EPSG:4326");
  EXPECT_EQ(formats::SceneCrsFor(HeightReference::kAmsl), "EPSG:9707");
  EXPECT_EQ(formats::SceneCrsFor(HeightReference::kEllipsoidal), "EPSG:4979");
  EXPECT_EQ(formats::HeightReferenceName(HeightReference::kAmsl), "amsl");
  ImportedMission m;
  EXPECT_FALSE(formats::ToSceneWaypoints(m).ok());  // no waypoint
  m.height_reference = HeightReference::kEllipsoidal;
  formats::ImportedWaypoint w;
  w.latitude_deg = 52.5;
  w.longitude_deg = 4.25;
  w.height_m = 80;
  w.heading_deg = 90;
  w.gimbal_pitch_deg = -45;
  m.waypoints.push_back(w);
  auto s = formats::ToSceneWaypoints(m);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->crs, "EPSG:4979");
  EXPECT_EQ(s->waypoints[0].position, Eigen::Vector3d(4.25, 52.5, 80));
  EXPECT_NEAR(*s->waypoints[0].heading_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(*s->waypoints[0].gimbal_pitch_rad, -std::numbers::pi / 4, 1e-12);
  m.waypoints[0].gimbal_pitch_deg = -120;
  EXPECT_FALSE(formats::ToSceneWaypoints(m).ok());

  using formats::internal::HeadingDeg180;
  using formats::internal::HeadingDeg360;
  using formats::internal::Num;
  EXPECT_EQ(Num(52.000123456789, 8), "52.00012346");
  EXPECT_EQ(Num(30.0, 2), "30");
  EXPECT_EQ(Num(-0.001, 2), "0");
  EXPECT_EQ(Num(std::nan(""), 2), "NaN");
  EXPECT_DOUBLE_EQ(HeadingDeg360(-90 * kDeg), 270);
  EXPECT_DOUBLE_EQ(HeadingDeg360(359.999 * kDeg), 0);
  EXPECT_NEAR(HeadingDeg180(270 * kDeg), -90, 1e-9);
  EXPECT_NEAR(HeadingDeg180(180 * kDeg), 180, 1e-9);
  EXPECT_EQ(formats::internal::SortieSuffix(1, 3), ".sortie2");
  EXPECT_EQ(formats::internal::SortieSuffix(0, 1), "");
}

TEST(MissionFormatsBench, TwoThousandWaypointsUnderASecond) {
  const Mission m = MakeMission(2000);
  ExportOptions o;
  o.litchi_max_waypoints = 99;
  for (auto* fn :
       {&ExportQgcPlan, &ExportMavlinkWpl, &ExportDjiWpml, &ExportLitchiCsv}) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = fn(m, o);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    ASSERT_TRUE(r.ok()) << r.status();
    size_t bytes = 0;
    for (const auto& f : *r) bytes += f.data.size();
    std::printf("export 2000 waypoints: %s %zu file(s) %zu bytes %.1f ms\n",
                (*r)[0].extension.c_str(), r->size(), bytes, s * 1e3);
    EXPECT_LT(s, 1.0);
  }
}

// KML placemarks upload as a waypoint scene like the ground stations'
// files: the scene reader takes "kml", absolute altitudes are EGM96 heights.
TEST(ReadSceneWaypoints, KmlPlacemarksWithTheirHeightReference) {
  EXPECT_EQ(*io::ParseWaypointFormat("kml"), io::WaypointFormat::kKml);
  const std::string kml =
      R"(<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document>
<Placemark><Point><altitudeMode>absolute</altitudeMode>
<coordinates>4.3701,52.0102,45.5</coordinates></Point></Placemark>
<Placemark><Point><altitudeMode>absolute</altitudeMode>
<coordinates>4.3711,52.0105,47</coordinates></Point></Placemark>
</Document></kml>)";
  std::istringstream in(kml);
  const auto f = formats::ReadSceneWaypoints(in, io::WaypointFormat::kKml);
  ASSERT_TRUE(f.ok()) << f.status();
  ASSERT_EQ(f->waypoints.size(), 2u);
  EXPECT_EQ(f->crs, "EPSG:9707");
  EXPECT_NEAR(f->waypoints[1].position.x(), 4.3711, 1e-12);
  EXPECT_NEAR(f->waypoints[1].position.z(), 47.0, 1e-12);
  std::istringstream polygon(R"(<kml><Placemark><Polygon><outerBoundaryIs>
<LinearRing><coordinates>4,52 4.1,52 4.1,52.1 4,52</coordinates></LinearRing>
</outerBoundaryIs></Polygon></Placemark></kml>)");
  EXPECT_EQ(formats::ReadSceneWaypoints(polygon, io::WaypointFormat::kKml)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace vantage::mission
