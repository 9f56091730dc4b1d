#include "core/io/waypoints_io.h"

#include <fmt/ranges.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/json_dom.h"
#include "core/io/line_reader.h"

namespace vantage::io {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

absl::Status CheckAngles(const Waypoint& w, std::string_view where) {
  if (w.gimbal_pitch_rad &&
      std::abs(*w.gimbal_pitch_rad) > std::numbers::pi / 2 + 1e-12) {
    return absl::InvalidArgumentError(
        StrCat(where, ": gimbal_pitch_deg must be in [-90, 90], got ",
               *w.gimbal_pitch_rad / kDegToRad));
  }
  return absl::OkStatus();
}

enum class Column { kX, kY, kZ, kHeading, kPitch };

absl::StatusOr<Column> ColumnFromName(std::string_view name, int64_t line,
                                      size_t index) {
  const std::string lower = ToLower(name);
  if (lower == "x") return Column::kX;
  if (lower == "y") return Column::kY;
  if (lower == "z") return Column::kZ;
  if (lower == "heading_deg") return Column::kHeading;
  if (lower == "gimbal_pitch_deg") return Column::kPitch;
  return absl::InvalidArgumentError(
      StrCat("line ", line, ", column ", index + 1, ": unknown column '", name,
             "' (expected x, y, z, heading_deg, gimbal_pitch_deg)"));
}

absl::Status TooMany() {
  return absl::InvalidArgumentError(
      StrCat("more than ", kMaxWaypoints, " waypoints"));
}

}  // namespace

absl::StatusOr<WaypointFormat> ParseWaypointFormat(std::string_view name) {
  const std::string lower = ToLower(name);
  if (lower == "csv") return WaypointFormat::kCsv;
  if (lower == "geojson" || lower == "json") return WaypointFormat::kGeoJson;
  if (lower == "qgc-plan") return WaypointFormat::kQgcPlan;
  if (lower == "mavlink-wpl") return WaypointFormat::kMavlinkWpl;
  if (lower == "dji-wpml") return WaypointFormat::kDjiWpml;
  if (lower == "litchi-csv") return WaypointFormat::kLitchiCsv;
  if (lower == "kml") return WaypointFormat::kKml;
  return absl::InvalidArgumentError(
      StrCat("unknown waypoint format '", name,
             "' (expected csv, geojson, qgc-plan, mavlink-wpl, dji-wpml, "
             "litchi-csv or kml)"));
}

absl::StatusOr<std::vector<Waypoint>> ReadWaypointsCsv(std::istream& in) {
  LineReader reader(in, kMaxCsvLineBytes);
  std::string_view line;
  std::vector<Column> columns;
  // Header: first non-blank line.
  while (true) {
    ASSIGN_OR_RETURN(const bool more, reader.Next(&line));
    if (!more) {
      return absl::InvalidArgumentError(
          "empty file: expected a header line 'x,y,z[,heading_deg,"
          "gimbal_pitch_deg]'");
    }
    if (!StripWhitespace(line).empty()) break;
  }
  std::string_view header = line;
  if (header.starts_with("\xEF\xBB\xBF")) header.remove_prefix(3);  // BOM
  bool seen[5] = {false, false, false, false, false};
  const std::vector<std::string_view> names = Split(header, ',');
  for (size_t i = 0; i < names.size(); ++i) {
    ASSIGN_OR_RETURN(const Column c, ColumnFromName(StripWhitespace(names[i]),
                                                    reader.line_number(), i));
    if (seen[static_cast<int>(c)]) {
      return absl::InvalidArgumentError(
          StrCat("line ", reader.line_number(), ": column '",
                 StripWhitespace(names[i]), "' repeated"));
    }
    seen[static_cast<int>(c)] = true;
    columns.push_back(c);
  }
  std::vector<std::string> missing;
  if (!seen[0]) missing.push_back("x");
  if (!seen[1]) missing.push_back("y");
  if (!seen[2]) missing.push_back("z");
  if (!missing.empty()) {
    return absl::InvalidArgumentError(
        StrCat("line ", reader.line_number(), ": header lacks column(s) ",
               fmt::format("{}", fmt::join(missing, ", ")),
               " (expected x,y,z[,heading_deg,gimbal_pitch_deg])"));
  }

  std::vector<Waypoint> out;
  while (true) {
    ASSIGN_OR_RETURN(const bool more, reader.Next(&line));
    if (!more) break;
    if (StripWhitespace(line).empty()) continue;
    const std::vector<std::string_view> fields = Split(line, ',');
    if (fields.size() != columns.size()) {
      return absl::InvalidArgumentError(StrCat(
          "line ", reader.line_number(), " (byte offset ", reader.line_offset(),
          "): ", fields.size(), " fields, header has ", columns.size()));
    }
    Waypoint w;
    for (size_t i = 0; i < fields.size(); ++i) {
      const std::optional<double> v = ParseFiniteDouble(fields[i]);
      if (!v) {
        return absl::InvalidArgumentError(
            StrCat("line ", reader.line_number(), " (byte offset ",
                   reader.line_offset(), "), column ", i + 1, ": '",
                   StripWhitespace(fields[i]).substr(0, 64),
                   "' is not a finite number"));
      }
      switch (columns[i]) {
        case Column::kX:
          w.position.x() = *v;
          break;
        case Column::kY:
          w.position.y() = *v;
          break;
        case Column::kZ:
          w.position.z() = *v;
          break;
        case Column::kHeading:
          w.heading_rad = *v * kDegToRad;
          break;
        case Column::kPitch:
          w.gimbal_pitch_rad = *v * kDegToRad;
          break;
      }
    }
    RETURN_IF_ERROR(CheckAngles(w, StrCat("line ", reader.line_number())));
    if (out.size() >= kMaxWaypoints) return TooMany();
    out.push_back(w);
  }
  if (out.empty()) {
    return absl::InvalidArgumentError("no waypoints after the header line");
  }
  return out;
}

namespace {

using internal::Expect;
using internal::Json;

absl::StatusOr<double> NumberAt(const Json& v, std::string_view where) {
  if (!v.is_number()) {
    return absl::InvalidArgumentError(
        StrCat(where, ": expected a number, got ", v.type_name()));
  }
  // nlohmann refuses numbers that overflow a double while parsing, so every
  // number here is finite; the check stays in case that ever changes.
  const double d = v.get<double>();
  if (!std::isfinite(d)) {
    return absl::InvalidArgumentError(StrCat(where, ": not finite"));
  }
  return d;
}

absl::StatusOr<Eigen::Vector3d> Position(const Json& c,
                                         std::string_view where) {
  if (!c.is_array()) {
    return absl::InvalidArgumentError(
        StrCat(where, ": coordinates must be an array"));
  }
  if (c.size() != 3) {
    return absl::InvalidArgumentError(
        StrCat(where, ": coordinates need exactly [x, y, z], got ", c.size(),
               " values"));
  }
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    ASSIGN_OR_RETURN(
        p[i], NumberAt(c[static_cast<size_t>(i)], StrCat(where, "[", i, "]")));
  }
  return p;
}

// `props` is the Feature's "properties" (at path `props_where`), or null.
absl::Status AddGeometry(const Json& g, const Json* props,
                         const std::string& where,
                         const std::string& props_where,
                         std::vector<Waypoint>* out) {
  RETURN_IF_ERROR(Expect(g.is_object(), where, "a geometry object"));
  if (!g.contains("type")) {
    return absl::InvalidArgumentError(
        StrCat(where, ": geometry without a type"));
  }
  RETURN_IF_ERROR(Expect(g["type"].is_string(), where + ".type", "a string"));
  const std::string type = g["type"].get<std::string>();
  if (!g.contains("coordinates")) {
    return absl::InvalidArgumentError(
        StrCat(where, ": ", type.substr(0, 64), " without coordinates"));
  }
  Waypoint proto;
  if (props != nullptr && !props->is_null()) {
    RETURN_IF_ERROR(Expect(props->is_object(), props_where, "an object"));
    if (props->contains("heading_deg")) {
      ASSIGN_OR_RETURN(const double h, NumberAt((*props)["heading_deg"],
                                                props_where + ".heading_deg"));
      proto.heading_rad = h * kDegToRad;
    }
    if (props->contains("gimbal_pitch_deg")) {
      ASSIGN_OR_RETURN(const double p,
                       NumberAt((*props)["gimbal_pitch_deg"],
                                props_where + ".gimbal_pitch_deg"));
      proto.gimbal_pitch_rad = p * kDegToRad;
    }
  }
  RETURN_IF_ERROR(CheckAngles(proto, where));
  const Json& coords = g["coordinates"];
  if (type == "Point") {
    ASSIGN_OR_RETURN(proto.position, Position(coords, where + ".coordinates"));
    if (out->size() >= kMaxWaypoints) return TooMany();
    out->push_back(proto);
    return absl::OkStatus();
  }
  if (type == "MultiPoint") {
    if (!coords.is_array()) {
      return absl::InvalidArgumentError(
          StrCat(where, ": MultiPoint coordinates must be an array"));
    }
    for (size_t i = 0; i < coords.size(); ++i) {
      ASSIGN_OR_RETURN(
          proto.position,
          Position(coords[i], StrCat(where, ".coordinates[", i, "]")));
      if (out->size() >= kMaxWaypoints) return TooMany();
      out->push_back(proto);
    }
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(
      StrCat(where, ": geometry type '", type.substr(0, 64),
             "' is not a waypoint (Point or MultiPoint)"));
}

absl::Status AddFeature(const Json& f, const std::string& where,
                        std::vector<Waypoint>* out) {
  if (!f.is_object() || !f.contains("type")) {
    return absl::InvalidArgumentError(StrCat(where, ": expected a Feature"));
  }
  RETURN_IF_ERROR(Expect(f["type"].is_string(), where + ".type", "a string"));
  if (f["type"].get<std::string>() != "Feature") {
    return absl::InvalidArgumentError(StrCat(where, ": expected a Feature"));
  }
  if (!f.contains("geometry") || f["geometry"].is_null()) {
    return absl::InvalidArgumentError(
        StrCat(where, ": Feature without geometry"));
  }
  const Json* props = f.contains("properties") ? &f["properties"] : nullptr;
  return AddGeometry(f["geometry"], props, where + ".geometry",
                     where + ".properties", out);
}

absl::StatusOr<std::vector<Waypoint>> ReadWaypointsGeoJsonUnguarded(
    std::istream& in) {
  // GeoJSON is one document, so it is read whole, but never beyond the cap.
  std::string text;
  char block[64 * 1024];
  while (in.read(block, sizeof(block)) || in.gcount() > 0) {
    text.append(block, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxGeoJsonBytes) {
      return absl::InvalidArgumentError(StrCat(
          "GeoJSON larger than ", kMaxGeoJsonBytes >> 20, " MiB; use CSV"));
    }
  }
  if (StripWhitespace(text).empty()) {
    return absl::InvalidArgumentError("empty GeoJSON document");
  }
  ASSIGN_OR_RETURN(const Json doc, internal::ParseJson(text, "GeoJSON"));
  if (!doc.is_object() || !doc.contains("type") || !doc["type"].is_string()) {
    return absl::InvalidArgumentError(
        "not a GeoJSON object: top level needs a \"type\"");
  }
  std::vector<Waypoint> out;
  const std::string type = doc["type"].get<std::string>();
  if (type == "FeatureCollection") {
    if (!doc.contains("features") || !doc["features"].is_array()) {
      return absl::InvalidArgumentError(
          "FeatureCollection without a \"features\" array");
    }
    const Json& features = doc["features"];
    for (size_t i = 0; i < features.size(); ++i) {
      RETURN_IF_ERROR(
          AddFeature(features[i], StrCat("features[", i, "]"), &out));
    }
  } else if (type == "Feature") {
    RETURN_IF_ERROR(AddFeature(doc, "feature", &out));
  } else {
    RETURN_IF_ERROR(AddGeometry(doc, nullptr, "geometry", "", &out));
  }
  if (out.empty()) return absl::InvalidArgumentError("no waypoints");
  return out;
}

}  // namespace

absl::StatusOr<std::vector<Waypoint>> ReadWaypointsGeoJson(std::istream& in) {
  // The readers above check every type before access; this is the last
  // line of defence against a case they missed.
  try {
    return ReadWaypointsGeoJsonUnguarded(in);
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(StrCat("malformed GeoJSON: ", e.what()));
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        "out of memory reading the GeoJSON document");
  }
}

absl::StatusOr<WaypointFile> ReadWaypointsWithCrs(std::istream& in,
                                                  WaypointFormat format) {
  WaypointFile out;
  switch (format) {
    case WaypointFormat::kCsv: {
      ASSIGN_OR_RETURN(out.waypoints, ReadWaypointsCsv(in));
      return out;
    }
    case WaypointFormat::kGeoJson: {
      ASSIGN_OR_RETURN(out.waypoints, ReadWaypointsGeoJson(in));
      return out;
    }
    case WaypointFormat::kQgcPlan:
    case WaypointFormat::kMavlinkWpl:
    case WaypointFormat::kDjiWpml:
    case WaypointFormat::kLitchiCsv:
    case WaypointFormat::kKml:
      break;
  }
  // The mission readers sit in a higher layer (core/mission/formats).
  return absl::InvalidArgumentError(
      "mission-format waypoints are read by "
      "mission::formats::ReadSceneWaypoints, not core/io");
}

absl::StatusOr<std::vector<Waypoint>> ReadWaypoints(std::istream& in,
                                                    WaypointFormat format) {
  ASSIGN_OR_RETURN(WaypointFile f, ReadWaypointsWithCrs(in, format));
  return std::move(f.waypoints);
}

absl::StatusOr<WaypointFile> ReadWaypointsFileWithCrs(const std::string& path,
                                                      WaypointFormat format) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadWaypointsWithCrs(in, format);
}

absl::StatusOr<std::vector<Waypoint>> ReadWaypointsFile(const std::string& path,
                                                        WaypointFormat format) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadWaypoints(in, format);
}

}  // namespace vantage::io
