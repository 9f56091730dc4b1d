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

// The survey waypoint of scene waypoint `src`.
MissionWaypoint SurveyWaypoint(const io::Waypoint& src, int index,
                               const MissionOptions& options) {
  MissionWaypoint w;
  w.role = WaypointRole::kSurvey;
  w.source_index = index;
  w.position = src.position;
  w.gimbal_pitch_rad =
      src.gimbal_pitch_rad.value_or(options.default_gimbal_pitch_rad);
  if (src.heading_rad) w.heading_rad = NormalizeHeading(*src.heading_rad);
  w.actions.push_back(ActionType::kTakePhoto);
  return w;
}

MissionWaypoint HomeWaypoint(WaypointRole role, const Eigen::Vector3d& p) {
  MissionWaypoint w;
  w.role = role;
  w.position = p;
  w.gimbal_pitch_rad = 0.0;
  return w;
}

}  // namespace

absl::StatusOr<Mission> BuildMission(
    const std::vector<io::Waypoint>& waypoints, const routing::Route& route,
    const std::optional<Eigen::Vector3d>& takeoff, const std::string& crs,
    const geo::CrsTransformer* to_wgs84, const MissionOptions& options,
    const FinalizeOptions& finalize) {
  RETURN_IF_ERROR(routing::ValidatePermutation(
      static_cast<int>(waypoints.size()), route.order));
  Mission m;
  m.crs = crs;
  m.closed = route.closed && !takeoff;  // with takeoff, return is explicit
  m.length_m = route.length_m;

  std::vector<bool> explicit_heading;
  if (takeoff) {
    m.waypoints.push_back(HomeWaypoint(WaypointRole::kTakeoff, *takeoff));
    explicit_heading.push_back(false);
  }
  for (const int i : route.order) {
    const io::Waypoint& src = waypoints[static_cast<size_t>(i)];
    m.waypoints.push_back(SurveyWaypoint(src, i, options));
    explicit_heading.push_back(src.heading_rad.has_value());
  }
  if (takeoff && route.closed) {
    m.waypoints.push_back(HomeWaypoint(WaypointRole::kReturn, *takeoff));
    explicit_heading.push_back(false);
  }

  FinalizeOptions f = finalize;
  f.home = takeoff;
  RETURN_IF_ERROR(FinalizeMission(&m, explicit_heading, to_wgs84, f));
  return m;
}

absl::StatusOr<Mission> BuildFleetMission(
    const std::vector<io::Waypoint>& waypoints,
    const std::vector<std::vector<int>>& sorties,
    const std::optional<Eigen::Vector3d>& home, const std::string& crs,
    const geo::CrsTransformer* to_wgs84, const FinalizeOptions& finalize,
    const FleetMissionOptions& options) {
  const int n = static_cast<int>(waypoints.size());
  std::vector<bool> seen(waypoints.size(), false);
  for (size_t k = 0; k < sorties.size(); ++k) {
    if (sorties[k].empty()) {
      return absl::InvalidArgumentError(StrCat("sortie ", k, " is empty"));
    }
    for (const int i : sorties[k]) {
      if (i < 0 || i >= n) {
        return absl::InvalidArgumentError(StrCat("sortie ", k,
                                                 " visits waypoint ", i, " of ",
                                                 n, " (out of range)"));
      }
      if (seen[static_cast<size_t>(i)]) {
        return absl::InvalidArgumentError(
            StrCat("waypoint ", i, " is visited twice"));
      }
      seen[static_cast<size_t>(i)] = true;
    }
  }
  Mission m;
  m.crs = crs;
  m.uav_index = options.uav_index;
  m.uav_count = options.uav_count;
  if (sorties.empty()) return m;  // an idle drone: no waypoints, no home

  FinalizeOptions f = finalize;
  f.home = home;
  if (!f.home) {
    // Every sortie starts and ends at home, so it must be known now: below
    // the first waypoint (FinalizeMission records the same source).
    const Eigen::Vector3d& first =
        waypoints[static_cast<size_t>(sorties[0][0])].position;
    std::optional<double> ground;
    if (f.ground_height) ground = f.ground_height(first.head<2>());
    f.home = Eigen::Vector3d(first.x(), first.y(), ground.value_or(0.0));
  }
  std::vector<bool> explicit_heading;
  for (size_t k = 0; k < sorties.size(); ++k) {
    m.waypoints.push_back(HomeWaypoint(WaypointRole::kTakeoff, *f.home));
    explicit_heading.push_back(false);
    for (const int i : sorties[k]) {
      const io::Waypoint& src = waypoints[static_cast<size_t>(i)];
      m.waypoints.push_back(SurveyWaypoint(src, i, options.mission));
      m.waypoints.back().hold_s = options.survey_hold_s;
      explicit_heading.push_back(src.heading_rad.has_value());
    }
    if (k + 1 < sorties.size() || options.return_home) {
      m.waypoints.push_back(HomeWaypoint(WaypointRole::kReturn, *f.home));
      explicit_heading.push_back(false);
    }
  }
  for (size_t i = 1; i < m.waypoints.size(); ++i) {
    m.length_m +=
        (m.waypoints[i].position - m.waypoints[i - 1].position).norm();
  }
  RETURN_IF_ERROR(FinalizeMission(&m, explicit_heading, to_wgs84, f));
  if (!home) {
    m.home.source =
        finalize.ground_height && finalize.ground_height(f.home->head<2>())
            ? HomeSource::kFirstWaypointGround
            : HomeSource::kFirstWaypointDatum;
  }
  return m;
}

absl::Status FinalizeMission(Mission* mission,
                             const std::vector<bool>& explicit_heading,
                             const geo::CrsTransformer* to_wgs84,
                             const FinalizeOptions& options) {
  Mission& m = *mission;
  const size_t n = m.waypoints.size();
  if (explicit_heading.size() != n)
    return absl::InvalidArgumentError("one explicit_heading flag per waypoint");

  // Home (issue 8 "Home and altitude reference").
  MissionHome& home = m.home;
  if (options.home) {
    home.position = *options.home;
    home.source = HomeSource::kTakeoffParam;
  } else if (n > 0 && m.waypoints[0].role == WaypointRole::kTakeoff) {
    home.position = m.waypoints[0].position;
    home.source = HomeSource::kTakeoffParam;
  } else if (n > 0) {
    const Eigen::Vector3d& first = m.waypoints[0].position;
    std::optional<double> ground;
    if (options.ground_height) ground = options.ground_height(first.head<2>());
    home.position = Eigen::Vector3d(first.x(), first.y(), ground.value_or(0));
    home.source = ground ? HomeSource::kFirstWaypointGround
                         : HomeSource::kFirstWaypointDatum;
  }

  // Converters for geodetic scenes; LOCAL has neither north nor datum.
  const bool geodetic = !geo::IsLocalCrs(m.crs);
  std::unique_ptr<geo::HeightConverter> own_heights;
  std::unique_ptr<geo::GridNorth> own_north;
  const geo::HeightConverter* heights = options.heights;
  const geo::GridNorth* north = options.grid_north;
  if (geodetic && heights == nullptr) {
    ASSIGN_OR_RETURN(own_heights, geo::HeightConverter::Create(
                                      m.crs, options.stated_vertical_crs));
    heights = own_heights.get();
  }
  if (geodetic && north == nullptr) {
    ASSIGN_OR_RETURN(own_north, geo::GridNorth::Create(m.crs));
    north = own_north.get();
  }
  m.amsl_datum = heights != nullptr ? heights->amsl_datum() : "";
  const auto fill_heights = [&](const Eigen::Vector3d& p,
                                MissionHeights* h) -> absl::Status {
    h->relative_to_home_m = p.z() - home.position.z();
    h->amsl_m.reset();
    h->ellipsoidal_m.reset();
    if (heights == nullptr) return absl::OkStatus();
    ASSIGN_OR_RETURN(const geo::ReferenceHeights r, heights->Convert(p));
    h->amsl_m = r.amsl_m;
    h->ellipsoidal_m = r.ellipsoidal_m;
    return absl::OkStatus();
  };
  if (n > 0) {
    RETURN_IF_ERROR(fill_heights(home.position, &home.heights));
    if (to_wgs84 != nullptr) {
      ASSIGN_OR_RETURN(home.geodetic, to_wgs84->Forward(home.position));
    } else {
      home.geodetic.reset();
    }
  }

  int sortie = 0;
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
    w.true_heading_rad = w.heading_rad;
    if (north != nullptr) {
      ASSIGN_OR_RETURN(const double gamma, north->ConvergenceRad(w.position));
      w.true_heading_rad = NormalizeHeading(w.heading_rad + gamma);
    }
    RETURN_IF_ERROR(fill_heights(w.position, &w.heights));
    w.relative_altitude_m = w.heights.relative_to_home_m;
    if (i > 0 && w.role == WaypointRole::kTakeoff) ++sortie;
    w.sortie = sortie;
    if (to_wgs84 != nullptr) {
      ASSIGN_OR_RETURN(w.geodetic, to_wgs84->Forward(w.position));
    }
  }
  m.sortie_count = n > 0 ? sortie + 1 : 0;

  if (options.cruise_speed_m_s > 0) {
    m.cruise_speed_m_s = options.cruise_speed_m_s;
    double t = 0;
    for (size_t i = 0; i < n; ++i) {
      MissionWaypoint& w = m.waypoints[i];
      if (i > 0) {
        t += (w.position - m.waypoints[i - 1].position).norm() /
             options.cruise_speed_m_s;
      }
      w.eta_s = t;
      t += w.hold_s;
    }
    if (m.closed && n > 1) {
      t += (m.waypoints.front().position - m.waypoints.back().position).norm() /
           options.cruise_speed_m_s;
    }
    m.flight_time_s = t;
  }
  return absl::OkStatus();
}

}  // namespace vantage::mission
