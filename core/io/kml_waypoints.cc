#include "core/io/kml_waypoints.h"

#include <expat.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <optional>

#include "core/common/strings.h"

namespace vantage::io {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// The element's name without a namespace prefix ("kml:Point" -> "Point"):
// files use both the default namespace and a kml: prefix.
std::string_view LocalName(const XML_Char* name) {
  std::string_view n(name);
  const size_t colon = n.rfind(':');
  return colon == std::string_view::npos ? n : n.substr(colon + 1);
}

// XML whitespace (sec. 2.3 of XML 1.0: space, tab, CR, LF) as spaces, so
// the line-oriented splitters apply.
std::string Spaced(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

struct Geometry {
  bool line = false;
  std::optional<KmlAltitudeMode> mode;
  std::string coordinates;
  unsigned long coordinates_line = 0;  // NOLINT: expat's XML_Size
};

struct Placemark {
  std::string role;
  std::optional<double> heading_deg;
  std::optional<double> pitch_deg;
  // Points and line vertices with the altitude mode of their geometry.
  std::vector<std::pair<Eigen::Vector3d, KmlAltitudeMode>> points;
  std::vector<std::pair<Eigen::Vector3d, KmlAltitudeMode>> vertices;
};

struct Reader {
  XML_Parser parser = nullptr;
  absl::Status error;
  int depth = 0;
  std::optional<Placemark> placemark;
  std::optional<Geometry> geometry;
  std::string data_name;
  // Which element's text is being collected ("" none).
  std::string_view capture;
  std::string text;
  std::vector<std::pair<Waypoint, KmlAltitudeMode>> points;
  std::vector<std::pair<Waypoint, KmlAltitudeMode>> vertices;

  unsigned long Line() const {  // NOLINT: expat's XML_Size
    return static_cast<unsigned long>(XML_GetCurrentLineNumber(parser));
  }

  void Fail(std::string message) {
    if (error.ok()) {
      error = absl::InvalidArgumentError(
          StrCat("KML line ", Line(), ": ", message));
    }
    XML_StopParser(parser, XML_FALSE);
  }

  size_t Count() const {
    return points.size() + vertices.size() +
           (placemark ? placemark->points.size() + placemark->vertices.size()
                      : 0);
  }

  void Start(std::string_view name, const XML_Char** attrs) {
    if (++depth > kMaxKmlDepth) {
      return Fail(StrCat("elements nested deeper than ", kMaxKmlDepth));
    }
    if (name == "Polygon" || name == "LinearRing") {
      return Fail(StrCat(
          "a ", name,
          " is an area, not waypoints: vantage imports Point placemarks and "
          "LineString vertices (plan a survey over the area and upload its "
          "viewpoints)"));
    }
    if (name == "Model" || name == "Track" || name == "MultiTrack") {
      return Fail(StrCat("KML ", name,
                         " geometries are not supported as waypoints (use "
                         "Points or a LineString)"));
    }
    if (name == "Placemark") {
      placemark.emplace();
    } else if (name == "Point" || name == "LineString") {
      if (geometry) return Fail(StrCat(name, " inside another geometry"));
      geometry.emplace();
      geometry->line = name == "LineString";
    } else if (name == "Data" && placemark) {
      data_name.clear();
      for (int i = 0; attrs[i] != nullptr; i += 2) {
        if (std::string_view(attrs[i]) == "name") data_name = attrs[i + 1];
      }
    } else if ((name == "coordinates" || name == "altitudeMode") && geometry) {
      capture = name == "coordinates" ? "coordinates" : "altitudeMode";
      text.clear();
      if (name == "coordinates") geometry->coordinates_line = Line();
    } else if (name == "value" && placemark && !data_name.empty()) {
      capture = "value";
      text.clear();
    }
  }

  void Text(std::string_view s) {
    if (!capture.empty()) text.append(s);
  }

  absl::StatusOr<KmlAltitudeMode> ParseMode(std::string_view s) {
    const std::string spaced = Spaced(std::string(s));
    s = StripWhitespace(spaced);
    if (s == "clampToGround") return KmlAltitudeMode::kClampToGround;
    if (s == "relativeToGround") return KmlAltitudeMode::kRelativeToGround;
    if (s == "absolute") return KmlAltitudeMode::kAbsolute;
    return absl::InvalidArgumentError(
        StrCat("altitudeMode '", EscapeForLog(s, 40),
               "' is not supported (clampToGround, relativeToGround, "
               "absolute)"));
  }

  void EndGeometry() {
    Geometry& g = *geometry;
    const KmlAltitudeMode mode =
        g.mode.value_or(KmlAltitudeMode::kClampToGround);
    std::vector<Eigen::Vector3d> coords;
    for (const std::string_view tuple : SplitWhitespace(g.coordinates)) {
      const std::vector<std::string_view> parts = Split(tuple, ',');
      if (parts.size() != 2 && parts.size() != 3) {
        return Fail(StrCat("coordinates (from line ", g.coordinates_line,
                           "): '", EscapeForLog(tuple, 60),
                           "' is not lon,lat[,alt]"));
      }
      const std::optional<double> lon = ParseFiniteDouble(parts[0]);
      const std::optional<double> lat = ParseFiniteDouble(parts[1]);
      const std::optional<double> alt = parts.size() == 3
                                            ? ParseFiniteDouble(parts[2])
                                            : std::optional<double>(0.0);
      if (!lon || !lat || !alt) {
        return Fail(StrCat("coordinates (from line ", g.coordinates_line,
                           "): '", EscapeForLog(tuple, 60),
                           "' has a malformed or non-finite number"));
      }
      if (std::abs(*lon) > 180 || std::abs(*lat) > 90) {
        return Fail(StrCat("coordinates (from line ", g.coordinates_line,
                           "): longitude ", *lon, ", latitude ", *lat,
                           " out of range"));
      }
      coords.emplace_back(*lon, *lat, *alt);
    }
    if (coords.empty()) return Fail("a geometry without coordinates");
    if (!g.line && coords.size() != 1) {
      return Fail("a Point has exactly one coordinate tuple");
    }
    if (!placemark) {
      return Fail("a geometry outside a Placemark");
    }
    auto& into = g.line ? placemark->vertices : placemark->points;
    for (const Eigen::Vector3d& c : coords) into.push_back({c, mode});
    geometry.reset();
    if (Count() > kMaxWaypoints) {
      Fail(StrCat("more than ", kMaxWaypoints, " waypoints"));
    }
  }

  void EndPlacemark() {
    Placemark& p = *placemark;
    const bool skip = p.role == "home" || p.role == "takeoff" ||
                      p.role == "return" || p.role == "transit";
    if (!skip) {
      for (const auto& [c, mode] : p.points) {
        Waypoint w;
        w.position = c;
        if (p.heading_deg) w.heading_rad = *p.heading_deg * kDegToRad;
        if (p.pitch_deg) w.gimbal_pitch_rad = *p.pitch_deg * kDegToRad;
        points.push_back({w, mode});
      }
      for (const auto& [c, mode] : p.vertices) {
        Waypoint w;
        w.position = c;
        vertices.push_back({w, mode});
      }
    }
    placemark.reset();
  }

  void EndValue() {
    text = Spaced(std::move(text));
    const std::string_view v = StripWhitespace(text);
    if (data_name == "role") {
      placemark->role = std::string(v);
    } else if (data_name == "heading_deg" || data_name == "gimbal_pitch_deg") {
      const std::optional<double> d = ParseFiniteDouble(v);
      if (!d) {
        return Fail(StrCat("ExtendedData ", data_name, " '",
                           EscapeForLog(v, 40), "' is not a number"));
      }
      if (data_name == "gimbal_pitch_deg" && std::abs(*d) > 90) {
        return Fail(StrCat("gimbal_pitch_deg ", *d, " outside [-90, 90]"));
      }
      (data_name == "heading_deg" ? placemark->heading_deg
                                  : placemark->pitch_deg) = *d;
    }
  }

  void End(std::string_view name) {
    --depth;
    if (name == "coordinates" && capture == "coordinates" && geometry) {
      geometry->coordinates = Spaced(std::move(text));
      capture = {};
    } else if (name == "altitudeMode" && capture == "altitudeMode" &&
               geometry) {
      auto mode = ParseMode(text);
      if (!mode.ok()) return Fail(std::string(mode.status().message()));
      geometry->mode = *mode;
      capture = {};
    } else if (name == "value" && capture == "value") {
      capture = {};
      EndValue();
    } else if ((name == "Point" || name == "LineString") && geometry) {
      EndGeometry();
    } else if (name == "Placemark" && placemark) {
      EndPlacemark();
    } else if (name == "Data") {
      data_name.clear();
    }
  }
};

void XMLCALL OnStart(void* user, const XML_Char* name, const XML_Char** atts) {
  static_cast<Reader*>(user)->Start(LocalName(name), atts);
}
void XMLCALL OnEnd(void* user, const XML_Char* name) {
  static_cast<Reader*>(user)->End(LocalName(name));
}
void XMLCALL OnText(void* user, const XML_Char* s, int len) {
  static_cast<Reader*>(user)->Text(
      std::string_view(s, static_cast<size_t>(len)));
}
// No DTDs: nothing in KML needs one, and it is how entity expansion
// ("billion laughs") and external entities get in.
void XMLCALL OnDoctype(void* user, const XML_Char*, const XML_Char*,
                       const XML_Char*, int) {
  static_cast<Reader*>(user)->Fail("a DOCTYPE is not allowed in KML");
}

struct ParserDeleter {
  void operator()(XML_ParserStruct* p) const { XML_ParserFree(p); }
};

}  // namespace

absl::StatusOr<KmlWaypoints> ReadKmlWaypoints(std::string_view kml) {
  if (kml.size() > kMaxKmlBytes) {
    return absl::InvalidArgumentError(StrCat("KML of ", kml.size(),
                                             " bytes is over the ",
                                             kMaxKmlBytes, "-byte limit"));
  }
  std::unique_ptr<XML_ParserStruct, ParserDeleter> parser(
      XML_ParserCreate("UTF-8"));
  if (!parser) return absl::ResourceExhaustedError("XML_ParserCreate failed");
  Reader r;
  r.parser = parser.get();
  XML_SetUserData(r.parser, &r);
  XML_SetElementHandler(r.parser, OnStart, OnEnd);
  XML_SetCharacterDataHandler(r.parser, OnText);
  XML_SetStartDoctypeDeclHandler(r.parser, OnDoctype);
  const XML_Status st =
      XML_Parse(r.parser, kml.data(), static_cast<int>(kml.size()), XML_TRUE);
  if (!r.error.ok()) return r.error;
  if (st != XML_STATUS_OK) {
    return absl::InvalidArgumentError(StrCat(
        "KML is not well-formed XML (line ", XML_GetCurrentLineNumber(r.parser),
        "): ", XML_ErrorString(XML_GetErrorCode(r.parser))));
  }
  auto& chosen = r.points.empty() ? r.vertices : r.points;
  if (chosen.empty()) {
    return absl::InvalidArgumentError(
        "KML has no Point placemarks or LineStrings to import as waypoints");
  }
  KmlWaypoints out;
  out.altitude_mode = chosen.front().second;
  for (auto& [w, mode] : chosen) {
    if (mode != out.altitude_mode) {
      return absl::InvalidArgumentError(
          "KML geometries mix altitude modes; one height reference per "
          "waypoint set");
    }
    out.waypoints.push_back(std::move(w));
  }
  out.crs = out.altitude_mode == KmlAltitudeMode::kAbsolute ? "EPSG:4326+5773"
                                                            : "EPSG:4326";
  return out;
}

}  // namespace vantage::io
