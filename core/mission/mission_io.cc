#include "core/mission/mission_io.h"

#include <fmt/ranges.h>

#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/mission/formats/dji_wpml.h"
#include "core/mission/formats/litchi_csv.h"
#include "core/mission/formats/mavlink_wpl.h"
#include "core/mission/formats/qgc_plan.h"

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

std::string_view HomeSourceName(HomeSource s) {
  switch (s) {
    case HomeSource::kTakeoffParam:
      return "takeoff_param";
    case HomeSource::kFirstWaypointGround:
      return "first_waypoint_ground";
    case HomeSource::kFirstWaypointDatum:
      return "first_waypoint_datum";
  }
  return "first_waypoint_datum";
}

absl::StatusOr<HomeSource> HomeSourceFromName(std::string_view s) {
  if (s == "takeoff_param") return HomeSource::kTakeoffParam;
  if (s == "first_waypoint_ground") return HomeSource::kFirstWaypointGround;
  if (s == "first_waypoint_datum") return HomeSource::kFirstWaypointDatum;
  return absl::InvalidArgumentError(StrCat("unknown home source '", s, "'"));
}

// What a reader of a GIS file needs to know about where home came from.
std::string_view HomeSourceText(HomeSource s) {
  switch (s) {
    case HomeSource::kTakeoffParam:
      return "the job's takeoff param";
    case HomeSource::kFirstWaypointGround:
      return "below the first waypoint, on the scene's ground";
    case HomeSource::kFirstWaypointDatum:
      return "below the first waypoint at height 0 of the scene's datum (no "
             "ground height known: check before flying)";
  }
  return "";
}

Json OptionalNumber(const std::optional<double>& v) {
  return v ? Json(*v) : Json(nullptr);
}

std::optional<double> ReadOptional(const Json& j, const char* key) {
  if (!j.contains(key) || j.at(key).is_null()) return std::nullopt;
  return j.at(key).get<double>();
}

void HeightsToJson(const MissionHeights& h, Json* j) {
  (*j)["relative_to_home_m"] = h.relative_to_home_m;
  (*j)["amsl_m"] = OptionalNumber(h.amsl_m);
  (*j)["ellipsoidal_m"] = OptionalNumber(h.ellipsoidal_m);
}

MissionHeights HeightsFromJson(const Json& j, double relative_default) {
  MissionHeights h;
  h.relative_to_home_m = j.value("relative_to_home_m", relative_default);
  h.amsl_m = ReadOptional(j, "amsl_m");
  h.ellipsoidal_m = ReadOptional(j, "ellipsoidal_m");
  return h;
}

double NormalizeDeg(double d) {
  d = std::fmod(d, 360.0);
  return d < 0 ? d + 360.0 : d;
}

// Degrees east/north of a geodetic position.
double LonDeg(const geo::Geodetic& g) { return g.longitude_rad * kRadToDeg; }
double LatDeg(const geo::Geodetic& g) { return g.latitude_rad * kRadToDeg; }

absl::Status CheckGeodetic(const Mission& m, std::string_view format) {
  if (geo::IsLocalCrs(m.crs)) {
    return absl::FailedPreconditionError(
        StrCat("a mission in a LOCAL CRS has no WGS84 positions; ", format,
               " needs them (upload the scene with its EPSG CRS)"));
  }
  if (!m.waypoints.empty() && !m.home.geodetic) {
    return absl::FailedPreconditionError(StrCat(
        "the mission's home has no WGS84 position; ", format, " needs one"));
  }
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    if (!m.waypoints[i].geodetic) {
      return absl::FailedPreconditionError(StrCat(
          "waypoint ", i, " has no WGS84 position; ", format, " needs one"));
    }
  }
  return absl::OkStatus();
}

// Which reference KML heights are written in: AMSL when every position has
// one, otherwise relative to home.
bool AllHaveAmsl(const Mission& m) {
  if (!m.home.heights.amsl_m) return false;
  for (const auto& w : m.waypoints)
    if (!w.heights.amsl_m) return false;
  return true;
}

bool AllHaveEllipsoidal(const Mission& m) {
  if (!m.home.heights.ellipsoidal_m) return false;
  for (const auto& w : m.waypoints)
    if (!w.heights.ellipsoidal_m) return false;
  return true;
}

// [first, last] waypoint indices of each sortie, in order.
std::vector<std::pair<size_t, size_t>> SortieRanges(const Mission& m) {
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    if (out.empty() || m.waypoints[i].sortie != m.waypoints[i - 1].sortie) {
      out.push_back({i, i});
    } else {
      out.back().second = i;
    }
  }
  return out;
}

std::string XmlEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

struct FormatInfo {
  MissionFormat format;
  std::string_view name;
  std::string_view media_type;
  std::string_view extension;
};

constexpr FormatInfo kFormats[] = {
    {MissionFormat::kJson, "json", "application/json", "json"},
    {MissionFormat::kCsv, "csv", "text/csv", "csv"},
    {MissionFormat::kQgcPlan, "qgc-plan", "application/json", "plan"},
    {MissionFormat::kMavlinkWpl, "mavlink-wpl", "text/plain", "waypoints"},
    {MissionFormat::kDjiWpml, "dji-wpml", "application/vnd.google-earth.kmz",
     "kmz"},
    {MissionFormat::kLitchiCsv, "litchi-csv", "text/csv", "csv"},
    {MissionFormat::kGeoJson, "geojson", "application/geo+json", "geojson"},
    {MissionFormat::kKml, "kml", "application/vnd.google-earth.kml+xml", "kml"},
};

const FormatInfo& Info(MissionFormat f) {
  for (const FormatInfo& i : kFormats)
    if (i.format == f) return i;
  return kFormats[0];
}

}  // namespace

std::string_view MissionFormatName(MissionFormat format) {
  return Info(format).name;
}

absl::StatusOr<MissionFormat> ParseMissionFormat(std::string_view name) {
  const std::string lower = ToLower(name);
  std::string known;
  for (const FormatInfo& i : kFormats) {
    if (lower == i.name) return i.format;
    known += known.empty() ? "" : ", ";
    known += i.name;
  }
  return absl::InvalidArgumentError(StrCat("unknown mission format '",
                                           EscapeForLog(name, 40),
                                           "' (known: ", known, ")"));
}

std::string_view MediaType(MissionFormat format) {
  return Info(format).media_type;
}

std::string_view FileExtension(MissionFormat format) {
  return Info(format).extension;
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
        {"true_heading_deg", w.true_heading_rad * kRadToDeg},
        {"gimbal_pitch_deg", w.gimbal_pitch_rad * kRadToDeg},
        {"sortie", w.sortie},
        {"eta_s", w.eta_s},
        {"hold_s", w.hold_s},
    };
    Json heights = Json::object();
    HeightsToJson(w.heights, &heights);
    j["heights"] = heights;
    if (w.geodetic) {
      j["latitude_deg"] = LatDeg(*w.geodetic);
      j["longitude_deg"] = LonDeg(*w.geodetic);
    }
    Json actions = Json::array();
    for (const ActionType a : w.actions) actions.push_back(ActionName(a));
    j["actions"] = actions;
    wps.push_back(std::move(j));
  }
  Json home = {{"x", m.home.position.x()},
               {"y", m.home.position.y()},
               {"z", m.home.position.z()},
               {"source", HomeSourceName(m.home.source)}};
  Json home_heights = Json::object();
  HeightsToJson(m.home.heights, &home_heights);
  home["heights"] = home_heights;
  if (m.home.geodetic) {
    home["latitude_deg"] = LatDeg(*m.home.geodetic);
    home["longitude_deg"] = LonDeg(*m.home.geodetic);
  }
  Json doc = {{"format", kFormatTag},
              {"crs", m.crs},
              {"uav_index", m.uav_index},
              {"uav_count", m.uav_count},
              {"closed", m.closed},
              {"length_m", m.length_m},
              {"sortie_count", m.sortie_count},
              {"flight_time_s", m.flight_time_s},
              {"cruise_speed_m_s", m.cruise_speed_m_s},
              {"amsl_datum", m.amsl_datum},
              {"home", home},
              {"waypoints", wps}};
  return doc.dump(2) + "\n";
}

absl::StatusOr<Mission> MissionFromJson(std::string_view text) {
  try {
    const Json doc = Json::parse(text);
    if (!doc.is_object() || doc.value("format", "") != kFormatTag) {
      return absl::InvalidArgumentError(
          StrCat("not a ", kFormatTag, " document"));
    }
    Mission m;
    m.crs = doc.at("crs").get<std::string>();
    m.uav_index = doc.at("uav_index").get<int>();
    m.uav_count = doc.at("uav_count").get<int>();
    m.closed = doc.at("closed").get<bool>();
    m.length_m = doc.at("length_m").get<double>();
    // Added in issue 8; absent from older stored missions.
    m.sortie_count = doc.value("sortie_count", 1);
    m.flight_time_s = doc.value("flight_time_s", 0.0);
    m.cruise_speed_m_s = doc.value("cruise_speed_m_s", 0.0);
    m.amsl_datum = doc.value("amsl_datum", "");
    if (doc.contains("home")) {
      const Json& h = doc.at("home");
      m.home.position = {h.at("x").get<double>(), h.at("y").get<double>(),
                         h.at("z").get<double>()};
      auto source = HomeSourceFromName(h.at("source").get<std::string>());
      if (!source.ok()) return source.status();
      m.home.source = *source;
      if (h.contains("heights"))
        m.home.heights = HeightsFromJson(h.at("heights"), 0.0);
      if (h.contains("latitude_deg")) {
        m.home.geodetic =
            geo::Geodetic{h.at("latitude_deg").get<double>() * kDegToRad,
                          h.at("longitude_deg").get<double>() * kDegToRad};
      }
    }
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
      w.true_heading_rad =
          j.value("true_heading_deg", j.at("heading_deg").get<double>()) *
          kDegToRad;
      w.gimbal_pitch_rad = j.at("gimbal_pitch_deg").get<double>() * kDegToRad;
      w.sortie = j.value("sortie", 0);
      w.eta_s = j.value("eta_s", 0.0);
      w.hold_s = j.value("hold_s", 0.0);
      w.heights.relative_to_home_m = w.relative_altitude_m;
      if (j.contains("heights"))
        w.heights = HeightsFromJson(j.at("heights"), w.relative_altitude_m);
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
      "relative_altitude_m,heading_deg,gimbal_pitch_deg,actions,"
      "true_heading_deg,height_amsl_m,height_ellipsoidal_m,sortie,eta_s,"
      "hold_s\n";
  const auto opt = [&](const std::optional<double>& v) {
    if (v) fmt::format_to(std::back_inserter(out), "{:.4f}", *v);
  };
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const MissionWaypoint& w = m.waypoints[i];
    std::vector<std::string_view> actions;
    for (const ActionType a : w.actions) actions.push_back(ActionName(a));
    fmt::format_to(std::back_inserter(out), "{},{},{},{:.4f},{:.4f},{:.4f},", i,
                   RoleName(w.role), w.source_index, w.position.x(),
                   w.position.y(), w.position.z());
    if (w.geodetic) {
      fmt::format_to(std::back_inserter(out), "{:.9f},{:.9f},",
                     LatDeg(*w.geodetic), LonDeg(*w.geodetic));
    } else {
      out += ",,";
    }
    fmt::format_to(std::back_inserter(out),
                   "{:.4f},{:.4f},{:.3f},{:.3f},{},{:.3f},", w.position.z(),
                   w.relative_altitude_m, w.heading_rad * kRadToDeg,
                   w.gimbal_pitch_rad * kRadToDeg, fmt::join(actions, "|"),
                   w.true_heading_rad * kRadToDeg);
    opt(w.heights.amsl_m);
    out += ',';
    opt(w.heights.ellipsoidal_m);
    fmt::format_to(std::back_inserter(out), ",{},{:.3f},{:.3f}\n", w.sortie,
                   w.eta_s, w.hold_s);
  }
  return out;
}

namespace {

// GeoJSON/KML properties of one waypoint (or home: `w` null).
Json PointProperties(const Mission& m, const MissionWaypoint* w, size_t index,
                     const MissionHeights& h) {
  Json p = Json::object();
  p["drone"] = m.uav_index;
  if (w != nullptr) {
    p["kind"] = "waypoint";
    p["index"] = index;
    p["role"] = RoleName(w->role);
    p["source_index"] = w->source_index;
    p["sortie"] = w->sortie;
    p["eta_s"] = w->eta_s;
    p["hold_s"] = w->hold_s;
    p["heading_deg"] = NormalizeDeg(w->true_heading_rad * kRadToDeg);
    p["heading_reference"] = "true_north";
    p["grid_heading_deg"] = NormalizeDeg(w->heading_rad * kRadToDeg);
    p["gimbal_pitch_deg"] = w->gimbal_pitch_rad * kRadToDeg;
    Json actions = Json::array();
    for (const ActionType a : w->actions) actions.push_back(ActionName(a));
    p["actions"] = actions;
  } else {
    p["kind"] = "home";
    p["role"] = "home";
    p["home_source"] = HomeSourceName(m.home.source);
    p["home_source_text"] = HomeSourceText(m.home.source);
  }
  p["height_relative_to_home_m"] = h.relative_to_home_m;
  p["height_amsl_m"] = OptionalNumber(h.amsl_m);
  p["amsl_datum"] = m.amsl_datum.empty() ? Json(nullptr) : Json(m.amsl_datum);
  p["height_ellipsoidal_m"] = OptionalNumber(h.ellipsoidal_m);
  p["ellipsoid"] = "WGS84";
  return p;
}

Json Position(const geo::Geodetic& g, const MissionHeights& h,
              bool with_height) {
  Json c = Json::array({LonDeg(g), LatDeg(g)});
  if (with_height) c.push_back(*h.ellipsoidal_m);
  return c;
}

}  // namespace

absl::StatusOr<std::string> MissionToGeoJson(const Mission& m) {
  if (absl::Status s = CheckGeodetic(m, "GeoJSON (RFC 7946)"); !s.ok())
    return s;
  // RFC 7946 sec. 4: a third position element is the height above the
  // WGS84 ellipsoid; without ellipsoidal heights positions stay 2D (the
  // other references are in the properties).
  const bool z = AllHaveEllipsoidal(m);
  Json features = Json::array();
  const auto line = [&](size_t first, size_t last, std::string_view kind,
                        int sortie) {
    Json coords = Json::array();
    double length = 0;
    for (size_t i = first; i <= last; ++i) {
      const MissionWaypoint& w = m.waypoints[i];
      coords.push_back(Position(*w.geodetic, w.heights, z));
      if (i > first)
        length += (w.position - m.waypoints[i - 1].position).norm();
    }
    Json props = {{"kind", kind},
                  {"drone", m.uav_index},
                  {"uav_count", m.uav_count},
                  {"length_m", length}};
    if (sortie >= 0) props["sortie"] = sortie;
    features.push_back(
        {{"type", "Feature"},
         {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
         {"properties", props}});
  };
  if (m.waypoints.size() >= 2) line(0, m.waypoints.size() - 1, "route", -1);
  if (m.sortie_count > 1) {
    for (const auto& [first, last] : SortieRanges(m)) {
      if (last > first) line(first, last, "sortie", m.waypoints[first].sortie);
    }
  }
  if (!m.waypoints.empty()) {
    features.push_back(
        {{"type", "Feature"},
         {"geometry",
          {{"type", "Point"},
           {"coordinates", Position(*m.home.geodetic, m.home.heights, z)}}},
         {"properties", PointProperties(m, nullptr, 0, m.home.heights)}});
  }
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const MissionWaypoint& w = m.waypoints[i];
    features.push_back(
        {{"type", "Feature"},
         {"geometry",
          {{"type", "Point"},
           {"coordinates", Position(*w.geodetic, w.heights, z)}}},
         {"properties", PointProperties(m, &w, i, w.heights)}});
  }
  Json doc = {
      {"type", "FeatureCollection"},
      // A foreign member (RFC 7946 sec. 6.1): the mission's metadata.
      {"vantage",
       {{"format", "vantage.mission.geojson.v1"},
        {"scene_crs", m.crs},
        {"drone", m.uav_index},
        {"uav_count", m.uav_count},
        {"sortie_count", m.sortie_count},
        {"flight_time_s", m.flight_time_s},
        {"length_m", m.length_m},
        {"coordinate_height", z ? "ellipsoidal (WGS84), RFC 7946" : "none"}}},
      {"features", features}};
  return doc.dump(1) + "\n";
}

absl::StatusOr<std::string> MissionToKml(const Mission& m) {
  if (absl::Status s = CheckGeodetic(m, "KML"); !s.ok()) return s;
  // KML 2.2 sec. 16.1 (altitudeModeEnumType): "absolute" is relative to sea
  // level (Google Earth: EGM96), "relativeToGround" to the terrain below.
  const bool amsl = AllHaveAmsl(m);
  const std::string_view mode = amsl ? "absolute" : "relativeToGround";
  const auto alt = [&](const MissionHeights& h) {
    return amsl ? *h.amsl_m : h.relative_to_home_m;
  };
  const std::string reference =
      amsl ? StrCat("above mean sea level: ", m.amsl_datum)
           : "relative to home (written as relativeToGround: exact only "
             "where the ground is at home's height)";
  std::string out;
  out.reserve(512 + m.waypoints.size() * 900);
  const auto data = [&](std::string_view name, const Json& v) {
    std::string text;
    if (v.is_null()) return;
    if (v.is_string()) {
      text = v.get<std::string>();
    } else if (v.is_array()) {
      std::vector<std::string> parts;
      for (const Json& e : v) parts.push_back(e.get<std::string>());
      text = fmt::format("{}", fmt::join(parts, "|"));
    } else if (v.is_number_float()) {
      text = fmt::format("{:.6f}", v.get<double>());
    } else {
      text = v.dump();
    }
    fmt::format_to(std::back_inserter(out),
                   "<Data name=\"{}\"><value>{}</value></Data>", name,
                   XmlEscape(text));
  };
  const auto coord = [&](const geo::Geodetic& g, const MissionHeights& h) {
    fmt::format_to(std::back_inserter(out), "{:.9f},{:.9f},{:.4f}", LonDeg(g),
                   LatDeg(g), alt(h));
  };
  const auto point = [&](std::string_view name, const Json& props,
                         const geo::Geodetic& g, const MissionHeights& h) {
    out += "<Placemark><name>";
    out += XmlEscape(name);
    out += "</name><ExtendedData>";
    for (const auto& [k, v] : props.items()) data(k, v);
    out += "</ExtendedData><Point><altitudeMode>";
    out += mode;
    out += "</altitudeMode><coordinates>";
    coord(g, h);
    out += "</coordinates></Point></Placemark>\n";
  };

  out +=
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n";
  fmt::format_to(std::back_inserter(out),
                 "<name>vantage mission, drone {} of "
                 "{}</name>\n",
                 m.uav_index, m.uav_count);
  out += "<description>";
  out += XmlEscape(StrCat("Heights ", reference,
                          ". Headings from true north. "
                          "Home: ",
                          HomeSourceText(m.home.source), "."));
  out += "</description>\n<ExtendedData>";
  data("format", "vantage.mission.kml.v1");
  data("scene_crs", m.crs);
  data("drone", m.uav_index);
  data("uav_count", m.uav_count);
  data("sortie_count", m.sortie_count);
  data("flight_time_s", m.flight_time_s);
  data("length_m", m.length_m);
  data("altitude_mode", std::string(mode));
  data("height_reference", reference);
  data("amsl_datum", m.amsl_datum);
  out += "</ExtendedData>\n";
  if (!m.waypoints.empty()) {
    point("home", PointProperties(m, nullptr, 0, m.home.heights),
          *m.home.geodetic, m.home.heights);
  }
  for (const auto& [first, last] : SortieRanges(m)) {
    const int sortie = m.waypoints[first].sortie;
    fmt::format_to(std::back_inserter(out), "<Folder><name>sortie {}</name>\n",
                   sortie);
    if (last > first) {
      fmt::format_to(std::back_inserter(out),
                     "<Placemark><name>drone {} sortie {} route</name>"
                     "<LineString><altitudeMode>{}</altitudeMode>"
                     "<coordinates>",
                     m.uav_index, sortie, mode);
      for (size_t i = first; i <= last; ++i) {
        if (i > first) out += ' ';
        coord(*m.waypoints[i].geodetic, m.waypoints[i].heights);
      }
      out += "</coordinates></LineString></Placemark>\n";
    }
    for (size_t i = first; i <= last; ++i) {
      const MissionWaypoint& w = m.waypoints[i];
      point(StrCat("waypoint ", i), PointProperties(m, &w, i, w.heights),
            *w.geodetic, w.heights);
    }
    out += "</Folder>\n";
  }
  out += "</Document>\n</kml>\n";
  return out;
}

absl::StatusOr<std::vector<MissionFile>> ExportMission(
    const Mission& mission, MissionFormat format,
    const ExportOptions& options) {
  const auto one = [&](std::string data) {
    return std::vector<MissionFile>{{"", std::string(MediaType(format)),
                                     std::string(FileExtension(format)),
                                     std::move(data)}};
  };
  switch (format) {
    case MissionFormat::kJson:
      return one(MissionToJson(mission));
    case MissionFormat::kCsv:
      return one(MissionToCsv(mission));
    case MissionFormat::kGeoJson: {
      ASSIGN_OR_RETURN(std::string text, MissionToGeoJson(mission));
      return one(std::move(text));
    }
    case MissionFormat::kKml: {
      ASSIGN_OR_RETURN(std::string text, MissionToKml(mission));
      return one(std::move(text));
    }
    // The ground stations' formats: core/mission/formats/.
    case MissionFormat::kQgcPlan:
      return ExportQgcPlan(mission, options);
    case MissionFormat::kMavlinkWpl:
      return ExportMavlinkWpl(mission, options);
    case MissionFormat::kDjiWpml:
      return ExportDjiWpml(mission, options);
    case MissionFormat::kLitchiCsv:
      return ExportLitchiCsv(mission, options);
  }
  return absl::InvalidArgumentError("unknown mission format");
}

}  // namespace vantage::mission
