#include "core/mission/formats/litchi_csv.h"

#include <cmath>
#include <map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::mission {

using namespace formats::internal;  // NOLINT: the shared helpers

namespace {

constexpr int kActions = 15;  // Litchi's fixed action slots per waypoint
// Litchi action types.
constexpr int kActionNone = -1;
constexpr int kActionStay = 0;  // param: milliseconds
constexpr int kActionTakePhoto = 1;
constexpr int kActionTiltCamera = 5;  // param: degrees
constexpr int kGimbalModeInterpolate = 2;
constexpr int kAltitudeModeAboveTakeoff = 0;
constexpr int kAltitudeModeAboveGround = 1;
constexpr size_t kMaxLineBytes = 8192;

// A code column (actiontype, gimbalmode, altitudemode) as an int; a value
// outside int's range is no code Litchi knows (kActionNone). Casting such
// a double to int is undefined behaviour (C++20 [conv.fpint]), found by
// fuzzing (docs/fuzzing.md).
int CodeOf(double v) {
  return v > -2147483648.0 && v < 2147483648.0 ? static_cast<int>(v)
                                               : kActionNone;
}

std::string Header() {
  std::string h =
      "latitude,longitude,altitude(m),heading(deg),curvesize(m),rotationdir,"
      "gimbalmode,gimbalpitchangle";
  for (int a = 1; a <= kActions; ++a) {
    h += StrCat(",actiontype", a, ",actionparam", a);
  }
  h += ",altitudemode,speed(m/s),poi_latitude,poi_longitude,poi_altitude(m),"
       "poi_altitudemode,photo_timeinterval,photo_distinterval\n";
  return h;
}

void AppendRow(const MissionWaypoint& w, double speed, std::string* out) {
  const double pitch = PitchDeg(w.gimbal_pitch_rad);
  std::vector<std::pair<int, std::string>> actions;
  if (w.role == WaypointRole::kSurvey) {
    actions.emplace_back(kActionTiltCamera, Num(std::round(pitch), 0));
    if (w.hold_s > 0) {
      actions.emplace_back(kActionStay, Num(std::round(w.hold_s * 1000), 0));
    }
    for (const ActionType a : w.actions) {
      if (a == ActionType::kTakePhoto)
        actions.emplace_back(kActionTakePhoto, "0");
    }
  }
  out->append(StrCat(Num(LatitudeDeg(w), 8), ",", Num(LongitudeDeg(w), 8), ",",
                     Num(w.heights.relative_to_home_m, 2), ",",
                     Num(HeadingDeg360(w.true_heading_rad), 2), ",0,0,",
                     kGimbalModeInterpolate, ",", Num(pitch, 2)));
  for (int a = 0; a < kActions; ++a) {
    if (static_cast<size_t>(a) < actions.size()) {
      out->append(StrCat(",", actions[a].first, ",", actions[a].second));
    } else {
      out->append(StrCat(",", kActionNone, ",0"));
    }
  }
  out->append(StrCat(",", kAltitudeModeAboveTakeoff, ",", Num(speed, 2),
                     ",0,0,0,0,-1,-1\n"));
}

}  // namespace

absl::StatusOr<std::vector<MissionFile>> ExportLitchiCsv(
    const Mission& mission, const ExportOptions& options) {
  if (options.litchi_max_waypoints < 1) {
    return absl::InvalidArgumentError(
        StrCat("litchi_max_waypoints must be at least 1, got ",
               options.litchi_max_waypoints));
  }
  ASSIGN_OR_RETURN(const std::vector<SortieView> sorties,
                   Sorties(mission, "litchi-csv"));
  const size_t per_part = static_cast<size_t>(options.litchi_max_waypoints);
  const std::string header = Header();
  std::vector<MissionFile> files;
  for (size_t s = 0; s < sorties.size(); ++s) {
    const auto& wps = sorties[s].waypoints;
    const size_t parts = (wps.size() + per_part - 1) / per_part;
    for (size_t p = 0; p < parts; ++p) {
      std::string text = header;
      const size_t begin = p * per_part;
      const size_t end = std::min(wps.size(), begin + per_part);
      text.reserve(header.size() + (end - begin) * 200);
      for (size_t i = begin; i < end; ++i) {
        AppendRow(*wps[i], mission.cruise_speed_m_s, &text);
      }
      MissionFile f;
      f.name_suffix = SortieSuffix(static_cast<int>(s), sorties.size());
      if (parts > 1) f.name_suffix += StrCat(".part", p + 1);
      f.media_type = "text/csv";
      f.extension = "csv";
      f.data = std::move(text);
      files.push_back(std::move(f));
    }
  }
  return files;
}

namespace formats {

absl::StatusOr<ImportedMission> ReadLitchiCsv(std::string_view text) {
  if (text.size() > kMaxMissionFileBytes) {
    return absl::InvalidArgumentError(
        StrCat("Litchi CSV larger than ", kMaxMissionFileBytes >> 20, " MiB"));
  }
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  ImportedMission m;
  std::map<std::string, size_t> col;
  size_t ncols = 0;
  std::optional<int> altitude_mode;
  int64_t line_no = 0;
  size_t pos = 0;
  bool header_seen = false;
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
    if (StripWhitespace(line).empty()) continue;
    const std::vector<std::string_view> f = Split(line, ',');
    if (!header_seen) {
      for (size_t i = 0; i < f.size(); ++i) {
        const std::string name = ToLower(StripWhitespace(f[i]));
        if (!col.emplace(name, i).second) {
          return absl::InvalidArgumentError(
              StrCat("line ", line_no, ": column '", EscapeForLog(name, 40),
                     "' repeated"));
        }
      }
      for (const char* required : {"latitude", "longitude", "altitude(m)"}) {
        if (!col.contains(required)) {
          return absl::InvalidArgumentError(
              StrCat("line ", line_no, ": header lacks the column '", required,
                     "' (not a Litchi mission CSV?)"));
        }
      }
      ncols = f.size();
      header_seen = true;
      continue;
    }
    if (f.size() != ncols) {
      return absl::InvalidArgumentError(StrCat("line ", line_no, ": ", f.size(),
                                               " fields, header has ", ncols));
    }
    auto number =
        [&](const std::string& name) -> absl::StatusOr<std::optional<double>> {
      const auto it = col.find(name);
      if (it == col.end()) return std::optional<double>();
      const std::optional<double> v = ParseFiniteDouble(f[it->second]);
      if (!v) {
        return absl::InvalidArgumentError(
            StrCat("line ", line_no, ", column ", name, ": '",
                   EscapeForLog(StripWhitespace(f[it->second]), 40),
                   "' is not a finite number"));
      }
      return v;
    };
    ImportedWaypoint w;
    ASSIGN_OR_RETURN(const auto lat, number("latitude"));
    ASSIGN_OR_RETURN(const auto lon, number("longitude"));
    ASSIGN_OR_RETURN(const auto alt, number("altitude(m)"));
    if (std::abs(*lat) > 90 || std::abs(*lon) > 180) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_no, ": latitude/longitude out of range"));
    }
    w.latitude_deg = *lat;
    w.longitude_deg = *lon;
    w.height_m = *alt;
    ASSIGN_OR_RETURN(const auto heading, number("heading(deg)"));
    if (heading) {
      double h = std::fmod(*heading, 360.0);
      if (h < 0) h += 360.0;
      w.heading_deg = h;
    }
    ASSIGN_OR_RETURN(const auto mode, number("altitudemode"));
    const int am = mode ? CodeOf(*mode) : kAltitudeModeAboveTakeoff;
    if (am != kAltitudeModeAboveTakeoff && am != kAltitudeModeAboveGround) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_no, ": altitudemode ", *mode,
                 " (expected 0 above takeoff or 1 above ground)"));
    }
    if (altitude_mode && *altitude_mode != am) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_no, ": altitudemode ", am,
                 " mixed with altitudemode ", *altitude_mode,
                 " of earlier rows; one height reference per mission is read"));
    }
    altitude_mode = am;
    ASSIGN_OR_RETURN(const auto gimbal_mode, number("gimbalmode"));
    ASSIGN_OR_RETURN(const auto gimbal_pitch, number("gimbalpitchangle"));
    if (gimbal_mode && CodeOf(*gimbal_mode) == kGimbalModeInterpolate &&
        gimbal_pitch) {
      w.gimbal_pitch_deg = *gimbal_pitch;
    }
    for (int a = 1; a <= kActions; ++a) {
      ASSIGN_OR_RETURN(const auto type, number(StrCat("actiontype", a)));
      ASSIGN_OR_RETURN(const auto param, number(StrCat("actionparam", a)));
      if (!type) continue;
      const int t = CodeOf(*type);
      const double v = param.value_or(0);
      if (t == kActionTakePhoto) w.takes_photo = true;
      if (t == kActionStay && v > 0) w.hold_s += v / 1000.0;
      if (t == kActionTiltCamera && !w.gimbal_pitch_deg) w.gimbal_pitch_deg = v;
    }
    if (m.waypoints.size() >= kMaxImportedWaypoints) {
      return absl::InvalidArgumentError(
          StrCat("more than ", kMaxImportedWaypoints, " waypoints"));
    }
    m.waypoints.push_back(w);
  }
  if (!header_seen) {
    return absl::InvalidArgumentError(
        "empty file: expected a Litchi header line (latitude,longitude,"
        "altitude(m),...)");
  }
  m.height_reference = altitude_mode == kAltitudeModeAboveGround
                           ? HeightReference::kAboveGround
                           : HeightReference::kRelativeToHome;
  return m;
}

}  // namespace formats
}  // namespace vantage::mission
