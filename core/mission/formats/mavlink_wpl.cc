#include "core/mission/formats/mavlink_wpl.h"

#include <cmath>
#include <iterator>
#include <limits>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/mission/formats/mavlink_items.h"

namespace vantage::mission {

using namespace formats::internal;  // NOLINT: the shared item helpers

namespace {

constexpr std::string_view kHeader = "QGC WPL 110";
// Longest row accepted: 12 fields of a few dozen characters each.
constexpr size_t kMaxLineBytes = 4096;

void AppendRow(std::string* out, int seq, int current, const MavlinkItem& it) {
  fmt::format_to(std::back_inserter(*out), "{}\t{}\t{}\t{}", seq, current,
                 it.frame, it.command);
  for (size_t k = 0; k < 7; ++k) {
    // Latitude/longitude to 1e-8 deg (~1 mm), everything else to 1e-6.
    const int digits = (k == 4 || k == 5) ? 8 : 6;
    out->push_back('\t');
    out->append(Num(it.params[k], digits));
  }
  out->append(it.auto_continue ? "\t1\n" : "\t0\n");
}

}  // namespace

absl::StatusOr<std::vector<MissionFile>> ExportMavlinkWpl(
    const Mission& mission, const ExportOptions& options) {
  ASSIGN_OR_RETURN(const auto sorties,
                   BuildMavlinkSorties(mission, options, "mavlink-wpl"));
  ASSIGN_OR_RETURN(const HomeDeg home, HomeGeodetic(mission, "mavlink-wpl"));
  if (!mission.home.heights.amsl_m) {
    return absl::FailedPreconditionError(StrCat(
        "mavlink-wpl needs the home position's height above mean sea level "
        "(row 0); the mission has none: scene CRS ",
        mission.crs, " states no vertical datum"));
  }
  MavlinkItem home_row;
  home_row.command = kCmdNavWaypoint;
  home_row.frame = kFrameGlobal;
  home_row.params = {0,
                     0,
                     0,
                     0,
                     Round(home.latitude_deg, 8),
                     Round(home.longitude_deg, 8),
                     Round(*mission.home.heights.amsl_m, 2)};
  std::vector<MissionFile> files;
  for (size_t s = 0; s < sorties.size(); ++s) {
    std::string text = StrCat(kHeader, "\n");
    text.reserve(sorties[s].size() * 80 + 64);
    AppendRow(&text, 0, 1, home_row);
    for (size_t i = 0; i < sorties[s].size(); ++i) {
      AppendRow(&text, static_cast<int>(i) + 1, 0, sorties[s][i]);
    }
    MissionFile f;
    f.name_suffix = SortieSuffix(static_cast<int>(s), sorties.size());
    f.media_type = "text/plain";
    f.extension = "waypoints";
    f.data = std::move(text);
    files.push_back(std::move(f));
  }
  return files;
}

namespace formats {

namespace {

std::optional<int64_t> Integer(std::string_view s) {
  return ParseInt(StripWhitespace(s));
}

// A number or NaN (QGC and MAVProxy write "nan" for unset params).
std::optional<double> Param(std::string_view s) {
  s = StripWhitespace(s);
  if (EqualsIgnoreCase(s, "nan"))
    return std::numeric_limits<double>::quiet_NaN();
  return ParseFiniteDouble(s);
}

}  // namespace

absl::StatusOr<ImportedMission> ReadMavlinkWpl(std::string_view text) {
  if (text.size() > kMaxMissionFileBytes) {
    return absl::InvalidArgumentError(
        StrCat("WPL file larger than ", kMaxMissionFileBytes >> 20, " MiB"));
  }
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  std::vector<MavlinkItem> items;
  std::vector<int64_t> seqs;
  bool header_seen = false;
  std::optional<ImportedMission::Home> home;
  int64_t line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (line.size() > kMaxLineBytes) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_no, ": longer than ", kMaxLineBytes, " bytes"));
    }
    if (line.ends_with('\r')) line.remove_suffix(1);
    if (!header_seen) {
      if (StripWhitespace(line) != kHeader) {
        return absl::InvalidArgumentError(
            StrCat("line ", line_no, ": expected the header \"", kHeader,
                   "\", got \"", EscapeForLog(line, 40), "\""));
      }
      header_seen = true;
      continue;
    }
    if (StripWhitespace(line).empty()) continue;
    const std::vector<std::string_view> f = Split(line, '\t');
    if (f.size() != 12) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_no, ": ", f.size(),
                 " tab-separated fields, a QGC WPL 110 row has 12"));
    }
    const auto seq = Integer(f[0]);
    const auto current = Integer(f[1]);
    const auto frame = Integer(f[2]);
    const auto command = Integer(f[3]);
    const auto autocontinue = Integer(f[11]);
    if (!seq || !current || !frame || !command || !autocontinue || *frame < 0 ||
        *frame > 255 || *command < 0 || *command > 65535) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_no,
                 ": seq, current, frame, command and autocontinue must be "
                 "integers (frame 0-255, command 0-65535)"));
    }
    MavlinkItem it;
    it.frame = static_cast<int>(*frame);
    it.command = static_cast<int>(*command);
    it.auto_continue = *autocontinue != 0;
    for (size_t k = 0; k < 7; ++k) {
      const auto v = Param(f[4 + k]);
      if (!v) {
        return absl::InvalidArgumentError(
            StrCat("line ", line_no, ", param", k + 1, ": '",
                   EscapeForLog(f[4 + k], 40), "' is not a number"));
      }
      it.params[k] = *v;
    }
    if (items.empty() && !home && *seq == 0 && it.command == kCmdNavWaypoint &&
        it.frame == kFrameGlobal) {
      home = ImportedMission::Home{it.params[4], it.params[5], it.params[6],
                                   HeightReference::kAmsl};
      continue;
    }
    if (items.size() >= kMaxImportedWaypoints) {
      return absl::InvalidArgumentError(
          StrCat("more than ", kMaxImportedWaypoints, " rows"));
    }
    items.push_back(it);
  }
  if (!header_seen) {
    return absl::InvalidArgumentError(
        StrCat("empty file: expected the header \"", kHeader, "\""));
  }
  ASSIGN_OR_RETURN(ImportedMission m, ReadMavlinkItems(items, "WPL"));
  if (home) {
    if (!std::isfinite(home->latitude_deg) ||
        std::abs(home->latitude_deg) > 90 ||
        !std::isfinite(home->longitude_deg) ||
        std::abs(home->longitude_deg) > 180 || !std::isfinite(home->height_m)) {
      return absl::InvalidArgumentError(
          "row 0 (home): not a finite latitude/longitude/height");
    }
    m.home = home;
  }
  return m;
}

}  // namespace formats
}  // namespace vantage::mission
