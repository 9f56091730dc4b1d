#include "core/mission/formats/common.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "core/common/strings.h"

namespace vantage::mission::formats {

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;
}  // namespace

std::string_view HeightReferenceName(HeightReference ref) {
  switch (ref) {
    case HeightReference::kRelativeToHome:
      return "relative_to_home";
    case HeightReference::kAmsl:
      return "amsl";
    case HeightReference::kEllipsoidal:
      return "ellipsoidal";
    case HeightReference::kAboveGround:
      return "above_ground";
  }
  return "unknown";
}

std::string_view SceneCrsFor(HeightReference ref) {
  switch (ref) {
    case HeightReference::kEllipsoidal:
      return "EPSG:4979";
    case HeightReference::kAmsl:
      return "EPSG:9707";
    case HeightReference::kRelativeToHome:
    case HeightReference::kAboveGround:
      break;
  }
  return "EPSG:4326";
}

absl::StatusOr<io::WaypointFile> ToSceneWaypoints(const ImportedMission& m) {
  if (m.waypoints.empty()) {
    return absl::InvalidArgumentError(
        "the mission file holds no positional waypoint (only commands "
        "without a position, or none at all)");
  }
  io::WaypointFile out;
  out.crs = std::string(SceneCrsFor(m.height_reference));
  out.waypoints.reserve(m.waypoints.size());
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const ImportedWaypoint& w = m.waypoints[i];
    io::Waypoint s;
    s.position = {w.longitude_deg, w.latitude_deg, w.height_m};
    if (w.heading_deg) s.heading_rad = *w.heading_deg * kDegToRad;
    if (w.gimbal_pitch_deg) {
      if (std::abs(*w.gimbal_pitch_deg) > 90.0 + 1e-9) {
        return absl::InvalidArgumentError(
            StrCat("waypoint ", i, ": gimbal pitch ", *w.gimbal_pitch_deg,
                   " deg is outside [-90, 90]"));
      }
      s.gimbal_pitch_rad = *w.gimbal_pitch_deg * kDegToRad;
    }
    out.waypoints.push_back(s);
  }
  return out;
}

namespace internal {

double LatitudeDeg(const MissionWaypoint& w) {
  return w.geodetic->latitude_rad * kRadToDeg;
}
double LongitudeDeg(const MissionWaypoint& w) {
  return w.geodetic->longitude_rad * kRadToDeg;
}

double HeadingDeg360(double rad) {
  double d = std::fmod(rad * kRadToDeg, 360.0);
  if (d < 0) d += 360.0;
  // Rounding for output must not print 360.
  if (Round(d, 2) >= 360.0) d = 0.0;
  return d;
}

double HeadingDeg180(double rad) {
  double d = HeadingDeg360(rad);
  if (d > 180.0) d -= 360.0;
  return d;
}

double PitchDeg(double rad) { return rad * kRadToDeg; }

std::string SortieSuffix(int sortie_index, size_t sortie_count) {
  if (sortie_count <= 1) return "";
  return StrCat(".sortie", sortie_index + 1);
}

double Round(double v, int digits) {
  const double scale = std::pow(10.0, digits);
  const double r = std::round(v * scale) / scale;
  return r == 0.0 ? 0.0 : r;  // no "-0"
}

std::string Num(double v, int digits) {
  if (std::isnan(v)) return "NaN";
  std::string s = fmt::format("{:.{}f}", Round(v, digits), digits);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

absl::StatusOr<HomeDeg> HomeGeodetic(const Mission& mission,
                                     std::string_view format) {
  if (mission.home.geodetic) {
    return HomeDeg{mission.home.geodetic->latitude_rad * kRadToDeg,
                   mission.home.geodetic->longitude_rad * kRadToDeg};
  }
  for (const MissionWaypoint& w : mission.waypoints) {
    if (w.role == WaypointRole::kTakeoff && w.geodetic) {
      return HomeDeg{LatitudeDeg(w), LongitudeDeg(w)};
    }
  }
  return absl::FailedPreconditionError(
      StrCat(format,
             " needs the home (takeoff) position in WGS84; this mission has "
             "none (a LOCAL scene CRS has no geodetic reference)"));
}

absl::StatusOr<std::vector<SortieView>> Sorties(const Mission& mission,
                                                std::string_view format) {
  std::vector<SortieView> out;
  for (size_t i = 0; i < mission.waypoints.size(); ++i) {
    const MissionWaypoint& w = mission.waypoints[i];
    if (!w.geodetic) {
      return absl::FailedPreconditionError(StrCat(
          format, " needs WGS84 positions; waypoint ", i,
          " has none (scene CRS ", mission.crs, " is not georeferenced)"));
    }
    if (out.empty() || out.back().sortie != w.sortie) {
      out.push_back(SortieView{.sortie = w.sortie});
    }
    switch (w.role) {
      case WaypointRole::kTakeoff:
        out.back().takeoff = &w;
        break;
      case WaypointRole::kReturn:
        break;
      case WaypointRole::kSurvey:
      case WaypointRole::kTransit:
        out.back().waypoints.push_back(&w);
        break;
    }
  }
  // A sortie of only takeoff/return (nothing to fly) is dropped.
  std::erase_if(out, [](const SortieView& s) { return s.waypoints.empty(); });
  if (out.empty()) {
    return absl::FailedPreconditionError(
        StrCat(format, ": the mission has no waypoint to fly"));
  }
  return out;
}

double TakeoffAltitude(const SortieView& s) {
  return std::max(kMinTakeoffAltitudeM,
                  s.waypoints.front()->heights.relative_to_home_m);
}

}  // namespace internal
}  // namespace vantage::mission::formats
