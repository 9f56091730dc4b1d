#include "core/mission/mission.h"

#include <cmath>
#include <numbers>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::mission {

namespace {

double GridHeading(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  const double dx = to.x() - from.x();
  const double dy = to.y() - from.y();
  if (std::hypot(dx, dy) < 1e-9) return 0.0;
  double h = std::atan2(dx, dy);  // clockwise from +y (north)
  if (h < 0) h += 2 * std::numbers::pi;
  return h;
}

double NormalizeHeading(double h) {
  h = std::fmod(h, 2 * std::numbers::pi);
  if (h < 0) h += 2 * std::numbers::pi;
  return h;
}

}  // namespace

absl::StatusOr<Mission> BuildMission(
    const std::vector<io::Waypoint>& waypoints, const routing::Route& route,
    const std::optional<Eigen::Vector3d>& takeoff, const std::string& crs,
    const geo::CrsTransformer* to_wgs84, const MissionOptions& options) {
  RETURN_IF_ERROR(routing::ValidatePermutation(
      static_cast<int>(waypoints.size()), route.order));
  Mission m;
  m.crs = crs;
  m.closed = route.closed && !takeoff;  // with takeoff, return is explicit
  m.length_m = route.length_m;

  std::vector<bool> explicit_heading;
  if (takeoff) {
    MissionWaypoint w;
    w.role = WaypointRole::kTakeoff;
    w.position = *takeoff;
    w.gimbal_pitch_rad = 0.0;
    m.waypoints.push_back(w);
    explicit_heading.push_back(false);
  }
  for (const int i : route.order) {
    const io::Waypoint& src = waypoints[static_cast<size_t>(i)];
    MissionWaypoint w;
    w.role = WaypointRole::kSurvey;
    w.source_index = i;
    w.position = src.position;
    w.gimbal_pitch_rad =
        src.gimbal_pitch_rad.value_or(options.default_gimbal_pitch_rad);
    if (src.heading_rad) w.heading_rad = NormalizeHeading(*src.heading_rad);
    w.actions.push_back(ActionType::kTakePhoto);
    m.waypoints.push_back(w);
    explicit_heading.push_back(src.heading_rad.has_value());
  }
  if (takeoff && route.closed) {
    MissionWaypoint w;
    w.role = WaypointRole::kReturn;
    w.position = *takeoff;
    m.waypoints.push_back(w);
    explicit_heading.push_back(false);
  }

  RETURN_IF_ERROR(FinalizeMission(&m, explicit_heading, to_wgs84));
  return m;
}

absl::Status FinalizeMission(Mission* mission,
                             const std::vector<bool>& explicit_heading,
                             const geo::CrsTransformer* to_wgs84) {
  Mission& m = *mission;
  const size_t n = m.waypoints.size();
  if (explicit_heading.size() != n)
    return absl::InvalidArgumentError("one explicit_heading flag per waypoint");
  for (size_t i = 0; i < n; ++i) {
    MissionWaypoint& w = m.waypoints[i];
    if (!explicit_heading[i]) {
      if (i + 1 < n) {
        w.heading_rad = GridHeading(w.position, m.waypoints[i + 1].position);
      } else if (m.closed && n > 1) {
        w.heading_rad = GridHeading(w.position, m.waypoints[0].position);
      } else if (i > 0) {
        w.heading_rad = GridHeading(m.waypoints[i - 1].position, w.position);
      }
    } else {
      w.heading_rad = NormalizeHeading(w.heading_rad);
    }
    w.relative_altitude_m = w.position.z() - m.waypoints[0].position.z();
    if (to_wgs84 != nullptr) {
      ASSIGN_OR_RETURN(w.geodetic, to_wgs84->Forward(w.position));
    }
  }
  return absl::OkStatus();
}

}  // namespace vantage::mission
