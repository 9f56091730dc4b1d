#include "core/mission/formats/qgc_plan.h"

#include <cmath>
#include <limits>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/json_dom.h"
#include "core/mission/formats/mavlink_items.h"

namespace vantage::mission {

using namespace formats::internal;  // NOLINT: the shared item helpers

namespace {

using io::internal::Json;

// QGC's MAV_TYPE_QUADROTOR: vantage plans multirotor viewpoint missions.
constexpr int kVehicleTypeQuadrotor = 2;
constexpr int kFirmwarePx4 = 12;       // MAV_AUTOPILOT_PX4
constexpr int kFirmwareArduPilot = 3;  // MAV_AUTOPILOT_ARDUPILOTMEGA
// QGC's QGroundControlQmlGlobal::AltitudeModeRelative.
constexpr int kAltitudeModeRelative = 1;
// QGC's defaults, written when the mission has no cruise speed.
constexpr double kQgcDefaultCruiseSpeed = 15;
constexpr double kQgcDefaultHoverSpeed = 5;

bool HasPosition(const MavlinkItem& it) {
  return it.command == kCmdNavWaypoint || it.command == kCmdNavTakeoff;
}

Json ItemJson(const MavlinkItem& it, int do_jump_id) {
  Json j = Json::object();
  j["type"] = "SimpleItem";
  j["command"] = it.command;
  j["frame"] = it.frame;
  j["autoContinue"] = it.auto_continue;
  j["doJumpId"] = do_jump_id;
  Json params = Json::array();
  for (const double p : it.params) {
    params.push_back(std::isnan(p) ? Json(nullptr) : Json(p));
  }
  j["params"] = std::move(params);
  if (HasPosition(it)) {
    // What QGC itself writes beside the params of a positional item, so
    // it opens the plan in relative-altitude mode.
    j["AMSLAltAboveTerrain"] = nullptr;
    j["Altitude"] = it.params[6];
    j["AltitudeMode"] = kAltitudeModeRelative;
  }
  return j;
}

}  // namespace

absl::StatusOr<std::vector<MissionFile>> ExportQgcPlan(
    const Mission& mission, const ExportOptions& options) {
  ASSIGN_OR_RETURN(const auto sorties,
                   BuildMavlinkSorties(mission, options, "qgc-plan"));
  ASSIGN_OR_RETURN(const HomeDeg home, HomeGeodetic(mission, "qgc-plan"));
  if (!mission.home.heights.amsl_m) {
    return absl::FailedPreconditionError(
        StrCat("qgc-plan needs the home position's height above mean sea level "
               "(plannedHomePosition); the mission has none: scene CRS ",
               mission.crs, " states no vertical datum"));
  }
  const double cruise = mission.cruise_speed_m_s > 0 ? mission.cruise_speed_m_s
                                                     : kQgcDefaultCruiseSpeed;
  const double hover = mission.cruise_speed_m_s > 0 ? mission.cruise_speed_m_s
                                                    : kQgcDefaultHoverSpeed;
  std::vector<MissionFile> files;
  for (size_t s = 0; s < sorties.size(); ++s) {
    Json items = Json::array();
    for (size_t i = 0; i < sorties[s].size(); ++i) {
      items.push_back(ItemJson(sorties[s][i], static_cast<int>(i) + 1));
    }
    Json m = Json::object();
    m["version"] = 2;
    m["firmwareType"] = options.firmware == ExportOptions::Firmware::kArduPilot
                            ? kFirmwareArduPilot
                            : kFirmwarePx4;
    m["vehicleType"] = kVehicleTypeQuadrotor;
    m["globalPlanAltitudeMode"] = kAltitudeModeRelative;
    m["cruiseSpeed"] = Round(cruise, 2);
    m["hoverSpeed"] = Round(hover, 2);
    m["plannedHomePosition"] = {Round(home.latitude_deg, 8),
                                Round(home.longitude_deg, 8),
                                Round(*mission.home.heights.amsl_m, 2)};
    m["items"] = std::move(items);
    Json doc = Json::object();
    doc["fileType"] = "Plan";
    doc["version"] = 1;
    doc["groundStation"] = "vantage";
    doc["mission"] = std::move(m);
    doc["geoFence"] = {{"circles", Json::array()},
                       {"polygons", Json::array()},
                       {"version", 2}};
    doc["rallyPoints"] = {{"points", Json::array()}, {"version", 2}};
    MissionFile f;
    f.name_suffix = SortieSuffix(static_cast<int>(s), sorties.size());
    f.media_type = "application/json";
    f.extension = "plan";
    f.data = doc.dump(4) + "\n";
    files.push_back(std::move(f));
  }
  return files;
}

namespace formats {

namespace {

using io::internal::Expect;

const Json* Member(const Json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

absl::StatusOr<int64_t> IntAt(const Json& obj, const char* key,
                              const std::string& where) {
  const Json* v = Member(obj, key);
  if (v == nullptr) {
    return absl::InvalidArgumentError(StrCat(where, ": missing \"", key, "\""));
  }
  if (v->is_number_integer() || v->is_number_unsigned()) {
    if (v->is_number_unsigned() &&
        v->get<uint64_t>() >
            static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      return absl::InvalidArgumentError(
          StrCat(where, ".", key, ": integer out of range"));
    }
    return v->get<int64_t>();
  }
  // QGC writes some integers as 2.0 in older files.
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 1e15) {
      return static_cast<int64_t>(d);
    }
  }
  return absl::InvalidArgumentError(
      StrCat(where, ".", key, ": expected an integer, got ", v->type_name()));
}

absl::StatusOr<double> ParamAt(const Json& v, const std::string& where) {
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) {
    return absl::InvalidArgumentError(
        StrCat(where, ": expected a number or null, got ", v.type_name()));
  }
  return v.get<double>();
}

absl::StatusOr<MavlinkItem> SimpleItem(const Json& j,
                                       const std::string& where) {
  MavlinkItem it;
  ASSIGN_OR_RETURN(const int64_t command, IntAt(j, "command", where));
  ASSIGN_OR_RETURN(const int64_t frame, IntAt(j, "frame", where));
  if (command < 0 || command > 65535 || frame < 0 || frame > 255) {
    return absl::InvalidArgumentError(
        StrCat(where, ": command/frame out of range"));
  }
  it.command = static_cast<int>(command);
  it.frame = static_cast<int>(frame);
  const Json* ac = Member(j, "autoContinue");
  if (ac == nullptr || !ac->is_boolean()) {
    return absl::InvalidArgumentError(
        StrCat(where, ".autoContinue: expected true or false"));
  }
  it.auto_continue = ac->get<bool>();
  const Json* params = Member(j, "params");
  if (params == nullptr || !params->is_array()) {
    return absl::InvalidArgumentError(
        StrCat(where, ".params: expected an array"));
  }
  const Json* coordinate = Member(j, "coordinate");
  if (params->size() == 7 && coordinate == nullptr) {
    for (size_t k = 0; k < 7; ++k) {
      ASSIGN_OR_RETURN(
          it.params[k],
          ParamAt((*params)[k], StrCat(where, ".params[", k, "]")));
    }
    return it;
  }
  // QGC's older layout: 4 params plus "coordinate": [lat, lon, alt].
  if (params->size() == 4 && coordinate != nullptr) {
    for (size_t k = 0; k < 4; ++k) {
      ASSIGN_OR_RETURN(
          it.params[k],
          ParamAt((*params)[k], StrCat(where, ".params[", k, "]")));
    }
    if (!coordinate->is_array() || coordinate->size() != 3) {
      return absl::InvalidArgumentError(
          StrCat(where,
                 ".coordinate: expected [latitude, longitude, "
                 "altitude]"));
    }
    for (size_t k = 0; k < 3; ++k) {
      ASSIGN_OR_RETURN(
          it.params[4 + k],
          ParamAt((*coordinate)[k], StrCat(where, ".coordinate[", k, "]")));
    }
    return it;
  }
  return absl::InvalidArgumentError(
      StrCat(where,
             ".params: expected 7 values (or 4 with \"coordinate\"), "
             "got ",
             params->size()));
}

absl::Status ComplexItem(const Json& j, const std::string& where,
                         std::vector<MavlinkItem>* out) {
  const Json* type = Member(j, "complexItemType");
  if (type == nullptr || !type->is_string()) {
    return absl::InvalidArgumentError(
        StrCat(where, ".complexItemType: expected a string"));
  }
  const std::string t = type->get<std::string>();
  if (t != "survey") {
    return absl::InvalidArgumentError(StrCat(
        where, ": ComplexItem '", t.substr(0, 64),
        "' is not supported: QGroundControl stores no waypoints for it (it "
        "regenerates them), so only 'survey' items are read (as MAVSDK "
        "does)"));
  }
  ASSIGN_OR_RETURN(const int64_t version, IntAt(j, "version", where));
  if (version != 5) {
    return absl::InvalidArgumentError(
        StrCat(where, ": survey version ", version,
               " is not supported (version 5 is read, as MAVSDK does)"));
  }
  const Json* tsc = Member(j, "TransectStyleComplexItem");
  if (tsc == nullptr || !tsc->is_object()) {
    return absl::InvalidArgumentError(
        StrCat(where, ": survey without a TransectStyleComplexItem object"));
  }
  const Json* items = Member(*tsc, "Items");
  if (items == nullptr || !items->is_array() || items->empty()) {
    return absl::InvalidArgumentError(
        StrCat(where,
               ".TransectStyleComplexItem.Items: missing or empty (the "
               "survey's waypoints)"));
  }
  for (size_t i = 0; i < items->size(); ++i) {
    const std::string w =
        StrCat(where, ".TransectStyleComplexItem.Items[", i, "]");
    RETURN_IF_ERROR(Expect((*items)[i].is_object(), w, "an object"));
    ASSIGN_OR_RETURN(MavlinkItem it, SimpleItem((*items)[i], w));
    out->push_back(it);
  }
  return absl::OkStatus();
}

absl::Status CheckVersioned(const Json& doc, const char* key,
                            const std::string& what) {
  const Json* v = Member(doc, key);
  if (v == nullptr) {
    return absl::InvalidArgumentError(
        StrCat("plan has no \"", key, "\" object (", what,
               "; MAVSDK refuses such plans; write an empty one)"));
  }
  if (!v->is_object()) {
    return absl::InvalidArgumentError(StrCat(key, ": expected an object"));
  }
  ASSIGN_OR_RETURN(const int64_t version, IntAt(*v, "version", key));
  if (version != 1 && version != 2) {
    return absl::InvalidArgumentError(StrCat(
        key, ".version ", version, " is not supported (1 or 2 are read)"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ImportedMission> ReadQgcPlan(std::string_view text) {
  if (text.size() > kMaxMissionFileBytes) {
    return absl::InvalidArgumentError(
        StrCat(".plan larger than ", kMaxMissionFileBytes >> 20, " MiB"));
  }
  ASSIGN_OR_RETURN(const Json doc, io::internal::ParseJson(text, ".plan"));
  if (!doc.is_object()) {
    return absl::InvalidArgumentError(".plan: top level must be an object");
  }
  const Json* file_type = Member(doc, "fileType");
  if (file_type == nullptr || !file_type->is_string() ||
      file_type->get<std::string>() != "Plan") {
    return absl::InvalidArgumentError(".plan: \"fileType\" must be \"Plan\"");
  }
  ASSIGN_OR_RETURN(const int64_t version, IntAt(doc, "version", "plan"));
  if (version != 1) {
    return absl::InvalidArgumentError(StrCat(
        "plan version ", version, " is not supported (version 1 is read)"));
  }
  const Json* mission = Member(doc, "mission");
  if (mission == nullptr || !mission->is_object()) {
    return absl::InvalidArgumentError(
        "plan has no \"mission\" object (nothing to fly)");
  }
  ASSIGN_OR_RETURN(const int64_t mversion,
                   IntAt(*mission, "version", "mission"));
  if (mversion != 2) {
    return absl::InvalidArgumentError(StrCat(
        "mission version ", mversion, " is not supported (version 2 is read)"));
  }
  RETURN_IF_ERROR(CheckVersioned(doc, "geoFence", "the geofence"));
  RETURN_IF_ERROR(CheckVersioned(doc, "rallyPoints", "the rally points"));
  const Json* items = Member(*mission, "items");
  if (items == nullptr || !items->is_array()) {
    return absl::InvalidArgumentError("mission.items: expected an array");
  }
  std::vector<MavlinkItem> flat;
  for (size_t i = 0; i < items->size(); ++i) {
    const std::string where = StrCat("mission.items[", i, "]");
    const Json& item = (*items)[i];
    RETURN_IF_ERROR(Expect(item.is_object(), where, "an object"));
    const Json* type = Member(item, "type");
    if (type == nullptr || !type->is_string()) {
      return absl::InvalidArgumentError(
          StrCat(where, ".type: expected \"SimpleItem\" or \"ComplexItem\""));
    }
    const std::string t = type->get<std::string>();
    if (t == "SimpleItem") {
      ASSIGN_OR_RETURN(MavlinkItem it, SimpleItem(item, where));
      flat.push_back(it);
    } else if (t == "ComplexItem") {
      RETURN_IF_ERROR(ComplexItem(item, where, &flat));
    } else {
      return absl::InvalidArgumentError(
          StrCat(where, ".type '", t.substr(0, 64),
                 "' is neither SimpleItem nor ComplexItem"));
    }
    if (flat.size() > kMaxImportedWaypoints) {
      return absl::InvalidArgumentError(
          StrCat("mission: more than ", kMaxImportedWaypoints, " items"));
    }
  }
  ASSIGN_OR_RETURN(ImportedMission m, ReadMavlinkItems(flat, "mission.items"));
  if (const Json* home = Member(*mission, "plannedHomePosition")) {
    if (!home->is_array() || home->size() != 3) {
      return absl::InvalidArgumentError(
          "mission.plannedHomePosition: expected [latitude, longitude, AMSL "
          "altitude]");
    }
    double v[3];
    for (size_t k = 0; k < 3; ++k) {
      if (!(*home)[k].is_number()) {
        return absl::InvalidArgumentError(
            StrCat("mission.plannedHomePosition[", k, "]: expected a number"));
      }
      v[k] = (*home)[k].get<double>();
    }
    if (std::abs(v[0]) > 90 || std::abs(v[1]) > 180) {
      return absl::InvalidArgumentError(
          "mission.plannedHomePosition: latitude/longitude out of range");
    }
    m.home = ImportedMission::Home{v[0], v[1], v[2], HeightReference::kAmsl};
  }
  return m;
}

}  // namespace formats
}  // namespace vantage::mission
