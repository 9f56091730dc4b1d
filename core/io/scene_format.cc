#include "core/io/scene_format.h"

#include "core/common/strings.h"

namespace vantage::io {

namespace {

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         EqualsIgnoreCase(s.substr(s.size() - suffix.size()), suffix);
}

// The first word of an Object File Format mesh: [ST][C][N]OFF (Geomview's
// OFF spec; 4OFF / nOFF are not read, but are OFF files all the same).
bool IsOffKeyword(std::string_view head) {
  const std::string_view t = StripWhitespace(head);
  const size_t end = t.find_first_of(" \t\r\n");
  const std::string_view w = t.substr(0, end);
  if (w.size() < 3 || !w.ends_with("OFF")) return false;
  const std::string_view prefix = w.substr(0, w.size() - 3);
  return prefix.find_first_not_of("STCN4n") == std::string_view::npos;
}

std::string FromHead(std::string_view head) {
  if (StripWhitespace(head).starts_with("QGC WPL")) return "mavlink-wpl";
  if (IsOffKeyword(head)) return "off";
  if (head.starts_with("LASF")) {
    // Bit 7 of the point data format id (byte 104) marks LAZ compression.
    if (head.size() > 104 && (static_cast<unsigned char>(head[104]) & 0x80))
      return "laz";
    return "las";
  }
  if (head.starts_with("ply")) return "ply";
  if (head.find("# .PCD") != std::string_view::npos ||
      head.starts_with("VERSION"))
    return "pcd";
  const std::string_view t = StripWhitespace(head);
  if (t.starts_with("{")) {
    if (t.find("\"CityJSON\"") != std::string_view::npos) {
      return t.find("\"CityJSONFeature\"") != std::string_view::npos
                 ? "cityjsonseq"
                 : "cityjson";
    }
    return "geojson";
  }
  if (t.starts_with("v ") || t.starts_with("o ") || t.starts_with("mtllib") ||
      t.starts_with("# ")) {
    return t.find("\nv ") != std::string_view::npos || t.starts_with("v ")
               ? "obj"
               : "";
  }
  const std::string lower = ToLower(t.substr(0, 64));
  if (lower.starts_with("x,") || lower.find(",x,") != std::string::npos)
    return "csv";
  return "";
}

}  // namespace

absl::StatusOr<std::string> InferSceneFormat(std::string_view name,
                                             std::string_view head) {
  if (EndsWith(name, ".city.json")) return std::string("cityjson");
  if (EndsWith(name, ".city.jsonl") || EndsWith(name, ".jsonl"))
    return std::string("cityjsonseq");
  // Litchi's mission CSV by its header; vantage's own CSV otherwise.
  if (EndsWith(name, ".csv")) {
    return std::string(
        StartsWithIgnoreCase(StripWhitespace(head), "latitude,longitude,")
            ? "litchi-csv"
            : "csv");
  }
  if (EndsWith(name, ".plan")) return std::string("qgc-plan");
  if (EndsWith(name, ".waypoints")) return std::string("mavlink-wpl");
  if (EndsWith(name, ".kmz")) return std::string("dji-wpml");
  if (EndsWith(name, ".kml")) return std::string("kml");
  if (EndsWith(name, ".geojson")) return std::string("geojson");
  if (EndsWith(name, ".laz")) return std::string("laz");
  if (EndsWith(name, ".las")) return std::string("las");
  if (EndsWith(name, ".obj")) return std::string("obj");
  if (EndsWith(name, ".ply")) return std::string("ply");
  if (EndsWith(name, ".off")) return std::string("off");
  if (EndsWith(name, ".pcd")) return std::string("pcd");
  std::string f = FromHead(head);
  if (EndsWith(name, ".json") && f.empty()) f = "geojson";
  if (f.empty()) {
    return absl::InvalidArgumentError(
        StrCat("cannot tell the format of '", name,
               "' from its name or first bytes; pass --format (csv, geojson, "
               "cityjson, las, obj, ...)"));
  }
  return f;
}

absl::StatusOr<std::string> InferCameraPoseFormat(std::string_view name,
                                                  std::string_view head) {
  if (EndsWith(name, ".csv")) return std::string("csv");
  if (EndsWith(name, ".txt")) return std::string("txt");
  const std::string lower = ToLower(head);
  const auto has = [&](std::string_view w) {
    return lower.find(w) != std::string::npos;
  };
  if ((has("omega") && has("kappa")) || (has("yaw") && has("pitch")))
    return std::string("csv");
  return absl::InvalidArgumentError(
      StrCat("cannot tell the format of camera-pose file '", name,
             "': expected a .csv or .txt file whose header names id, x, y, "
             "z and omega, phi, kappa or yaw, pitch, roll"));
}

}  // namespace vantage::io
