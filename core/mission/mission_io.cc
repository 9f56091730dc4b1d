#include "core/mission/mission_io.h"

#include <fmt/ranges.h>

#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/common/strings.h"

namespace vantage::mission {

namespace {

using Json = nlohmann::json;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::string_view kFormatTag = "vantage.mission.v1";

std::string_view RoleName(WaypointRole r) {
  switch (r) {
    case WaypointRole::kTakeoff:
      return "takeoff";
    case WaypointRole::kSurvey:
      return "survey";
    case WaypointRole::kReturn:
      return "return";
    case WaypointRole::kTransit:
      return "transit";
  }
  return "survey";
}

absl::StatusOr<WaypointRole> RoleFromName(std::string_view s) {
  if (s == "takeoff") return WaypointRole::kTakeoff;
  if (s == "survey") return WaypointRole::kSurvey;
  if (s == "return") return WaypointRole::kReturn;
  if (s == "transit") return WaypointRole::kTransit;
  return absl::InvalidArgumentError(StrCat("unknown role '", s, "'"));
}

std::string_view ActionName(ActionType a) {
  switch (a) {
    case ActionType::kTakePhoto:
      return "take_photo";
  }
  return "take_photo";
}

absl::StatusOr<ActionType> ActionFromName(std::string_view s) {
  if (s == "take_photo") return ActionType::kTakePhoto;
  return absl::InvalidArgumentError(StrCat("unknown action '", s, "'"));
}

}  // namespace

absl::StatusOr<MissionFormat> ParseMissionFormat(std::string_view name) {
  const std::string lower = ToLower(name);
  if (lower == "json") return MissionFormat::kJson;
  if (lower == "csv") return MissionFormat::kCsv;
  return absl::InvalidArgumentError(
      StrCat("unknown mission format '", name, "' (known: json, csv)"));
}

std::string_view MediaType(MissionFormat format) {
  switch (format) {
    case MissionFormat::kJson:
      return "application/json";
    case MissionFormat::kCsv:
      return "text/csv";
  }
  return "application/octet-stream";
}

std::string_view FileExtension(MissionFormat format) {
  switch (format) {
    case MissionFormat::kJson:
      return "json";
    case MissionFormat::kCsv:
      return "csv";
  }
  return "bin";
}

std::string MissionToJson(const Mission& m) {
  Json wps = Json::array();
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const MissionWaypoint& w = m.waypoints[i];
    Json j = {
        {"index", i},
        {"role", RoleName(w.role)},
        {"source_index", w.source_index},
        {"x", w.position.x()},
        {"y", w.position.y()},
        {"z", w.position.z()},
        {"altitude_m", w.position.z()},
        {"altitude_reference", "scene_vertical_datum"},
        {"relative_altitude_m", w.relative_altitude_m},
        {"heading_deg", w.heading_rad * kRadToDeg},
        {"gimbal_pitch_deg", w.gimbal_pitch_rad * kRadToDeg},
    };
    if (w.geodetic) {
      j["latitude_deg"] = w.geodetic->latitude_rad * kRadToDeg;
      j["longitude_deg"] = w.geodetic->longitude_rad * kRadToDeg;
    }
    Json actions = Json::array();
    for (const ActionType a : w.actions) actions.push_back(ActionName(a));
    j["actions"] = actions;
    wps.push_back(std::move(j));
  }
  Json doc = {{"format", kFormatTag},     {"crs", m.crs},
              {"uav_index", m.uav_index}, {"uav_count", m.uav_count},
              {"closed", m.closed},       {"length_m", m.length_m},
              {"waypoints", wps}};
  return doc.dump(2) + "\n";
}

absl::StatusOr<Mission> MissionFromJson(std::string_view text) {
  try {
    const Json doc = Json::parse(text);
    if (doc.value("format", "") != kFormatTag) {
      return absl::InvalidArgumentError(
          StrCat("not a ", kFormatTag, " document"));
    }
    Mission m;
    m.crs = doc.at("crs").get<std::string>();
    m.uav_index = doc.at("uav_index").get<int>();
    m.uav_count = doc.at("uav_count").get<int>();
    m.closed = doc.at("closed").get<bool>();
    m.length_m = doc.at("length_m").get<double>();
    for (const Json& j : doc.at("waypoints")) {
      MissionWaypoint w;
      auto role = RoleFromName(j.at("role").get<std::string>());
      if (!role.ok()) return role.status();
      w.role = *role;
      w.source_index = j.at("source_index").get<int>();
      w.position = {j.at("x").get<double>(), j.at("y").get<double>(),
                    j.at("z").get<double>()};
      w.relative_altitude_m = j.at("relative_altitude_m").get<double>();
      w.heading_rad = j.at("heading_deg").get<double>() * kDegToRad;
      w.gimbal_pitch_rad = j.at("gimbal_pitch_deg").get<double>() * kDegToRad;
      if (j.contains("latitude_deg")) {
        w.geodetic =
            geo::Geodetic{j.at("latitude_deg").get<double>() * kDegToRad,
                          j.at("longitude_deg").get<double>() * kDegToRad};
      }
      for (const Json& a : j.at("actions")) {
        auto action = ActionFromName(a.get<std::string>());
        if (!action.ok()) return action.status();
        w.actions.push_back(*action);
      }
      m.waypoints.push_back(std::move(w));
    }
    return m;
  } catch (const Json::exception& e) {
    return absl::InvalidArgumentError(
        StrCat("malformed mission JSON: ", e.what()));
  }
}

std::string MissionToCsv(const Mission& m) {
  std::string out =
      "index,role,source_index,x,y,z,latitude_deg,longitude_deg,altitude_m,"
      "relative_altitude_m,heading_deg,gimbal_pitch_deg,actions\n";
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const MissionWaypoint& w = m.waypoints[i];
    std::vector<std::string_view> actions;
    for (const ActionType a : w.actions) actions.push_back(ActionName(a));
    fmt::format_to(std::back_inserter(out), "{},{},{},{:.4f},{:.4f},{:.4f},", i,
                   RoleName(w.role), w.source_index, w.position.x(),
                   w.position.y(), w.position.z());
    if (w.geodetic) {
      fmt::format_to(std::back_inserter(out), "{:.9f},{:.9f},",
                     w.geodetic->latitude_rad * kRadToDeg,
                     w.geodetic->longitude_rad * kRadToDeg);
    } else {
      out += ",,";
    }
    fmt::format_to(std::back_inserter(out), "{:.4f},{:.4f},{:.3f},{:.3f},{}\n",
                   w.position.z(), w.relative_altitude_m,
                   w.heading_rad * kRadToDeg, w.gimbal_pitch_rad * kRadToDeg,
                   fmt::join(actions, "|"));
  }
  return out;
}

absl::StatusOr<std::string> ExportMission(const Mission& mission,
                                          MissionFormat format) {
  switch (format) {
    case MissionFormat::kJson:
      return MissionToJson(mission);
    case MissionFormat::kCsv:
      return MissionToCsv(mission);
  }
  return absl::InvalidArgumentError("unknown mission format");
}

}  // namespace vantage::mission
