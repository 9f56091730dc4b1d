#include "core/mission/formats/mavlink_items.h"

#include <cmath>
#include <limits>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::mission::formats::internal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

MavlinkItem GimbalItem(const MissionWaypoint& w, const ExportOptions& o) {
  MavlinkItem it;
  const double pitch = Round(PitchDeg(w.gimbal_pitch_rad), 2);
  if (o.gimbal_command == ExportOptions::GimbalCommand::kMountControl) {
    // MAV_CMD_DO_MOUNT_CONTROL: p1 pitch, p2 roll, p3 yaw (deg, relative
    // to the vehicle: 0 looks along the heading the 16 sets), p7 mode.
    it.command = kCmdDoMountControl;
    it.params = {pitch, 0, 0, 0, 0, 0, kMountModeMavlinkTargeting};
  } else {
    // MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW: p1 pitch, p2 yaw (deg; flags 0 =
    // yaw follows the vehicle), p3/p4 rates (NaN: none), p5 flags, p7
    // gimbal device id (0: all).
    it.command = kCmdDoGimbalManagerPitchYaw;
    it.params = {pitch, 0, kNaN, kNaN, 0, 0, 0};
  }
  return it;
}

}  // namespace

absl::StatusOr<std::vector<std::vector<MavlinkItem>>> BuildMavlinkSorties(
    const Mission& mission, const ExportOptions& options,
    std::string_view format) {
  ASSIGN_OR_RETURN(const std::vector<SortieView> sorties,
                   Sorties(mission, format));
  ASSIGN_OR_RETURN(const HomeDeg home, HomeGeodetic(mission, format));
  std::vector<std::vector<MavlinkItem>> out;
  for (const SortieView& s : sorties) {
    std::vector<MavlinkItem> items;
    MavlinkItem takeoff;
    takeoff.command = kCmdNavTakeoff;
    takeoff.frame = kFrameGlobalRelativeAlt;
    // p1 minimum pitch (fixed wing only), p4 yaw: the heading towards the
    // first waypoint, never NaN (a WPL file has no null).
    const double yaw =
        s.takeoff != nullptr
            ? HeadingDeg360(s.takeoff->true_heading_rad)
            : HeadingDeg360(s.waypoints.front()->true_heading_rad);
    takeoff.params = {0,
                      0,
                      0,
                      Round(yaw, 2),
                      Round(home.latitude_deg, 8),
                      Round(home.longitude_deg, 8),
                      Round(TakeoffAltitude(s), 2)};
    items.push_back(takeoff);
    if (mission.cruise_speed_m_s > 0) {
      // MAV_CMD_DO_CHANGE_SPEED: p1 1 = ground speed, p2 m/s, p3 -1 = no
      // throttle change, p4 0 = absolute.
      MavlinkItem speed;
      speed.command = kCmdDoChangeSpeed;
      speed.params = {1, Round(mission.cruise_speed_m_s, 2), -1, 0, 0, 0, 0};
      items.push_back(speed);
    }
    for (const MissionWaypoint* w : s.waypoints) {
      const bool survey = w->role == WaypointRole::kSurvey;
      // Every viewpoint sets its pitch explicitly (QGC #8694).
      if (survey) items.push_back(GimbalItem(*w, options));
      MavlinkItem nav;
      nav.command = kCmdNavWaypoint;
      nav.frame = kFrameGlobalRelativeAlt;
      nav.params = {Round(w->hold_s, 2),
                    kAcceptanceRadiusM,
                    0,
                    Round(HeadingDeg360(w->true_heading_rad), 2),
                    Round(LatitudeDeg(*w), 8),
                    Round(LongitudeDeg(*w), 8),
                    Round(w->heights.relative_to_home_m, 2)};
      items.push_back(nav);
      for (const ActionType a : w->actions) {
        if (a != ActionType::kTakePhoto) continue;
        // MAV_CMD_IMAGE_START_CAPTURE: p1 camera id 0 (all), p2 interval 0,
        // p3 one image, p4 sequence 0 (as QGC writes it).
        MavlinkItem photo;
        photo.command = kCmdImageStartCapture;
        photo.params = {0, 0, 1, 0, 0, 0, 0};
        items.push_back(photo);
      }
    }
    MavlinkItem rtl;
    rtl.command = kCmdNavReturnToLaunch;
    items.push_back(rtl);
    out.push_back(std::move(items));
  }
  return out;
}

namespace {

std::optional<HeightReference> ReferenceOfFrame(int frame) {
  switch (frame) {
    case kFrameGlobal:
    case kFrameGlobalInt:
      return HeightReference::kAmsl;
    case kFrameGlobalRelativeAlt:
    case kFrameGlobalRelativeAltInt:
      return HeightReference::kRelativeToHome;
    case kFrameGlobalTerrainAlt:
    case kFrameGlobalTerrainAltInt:
      return HeightReference::kAboveGround;
    default:
      return std::nullopt;
  }
}

bool IsPositionalNav(int command) {
  return command == kCmdNavWaypoint || command == kCmdNavLoiterUnlim ||
         command == kCmdNavLoiterTurns || command == kCmdNavLoiterTime ||
         command == kCmdNavLoiterToAlt || command == kCmdNavSplineWaypoint;
}

// Navigation commands end the "DO items of the last waypoint" window.
bool IsNav(int command) {
  return IsPositionalNav(command) || command == kCmdNavTakeoff ||
         command == kCmdNavLand || command == kCmdNavReturnToLaunch;
}

}  // namespace

absl::StatusOr<ImportedMission> ReadMavlinkItems(
    const std::vector<MavlinkItem>& items, std::string_view where) {
  ImportedMission m;
  std::optional<HeightReference> ref;
  size_t ref_item = 0;
  std::optional<double> pitch;
  // The waypoint whose DO items are being read (no 2000 seen yet).
  ImportedWaypoint* open = nullptr;
  bool open_has_photo = false;
  size_t skipped_zero = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    const MavlinkItem& it = items[i];
    const auto& p = it.params;
    if (IsNav(it.command)) open = nullptr;
    if (IsPositionalNav(it.command)) {
      const std::optional<HeightReference> r = ReferenceOfFrame(it.frame);
      if (!r) {
        return absl::InvalidArgumentError(
            StrCat(where, " item ", i, ": command ", it.command, " in frame ",
                   it.frame,
                   " has no global position (expected frame 0, 3, 5, 6, 10 "
                   "or 11)"));
      }
      const double lat = p[4], lon = p[5], h = p[6];
      if (!std::isfinite(lat) || !std::isfinite(lon) || !std::isfinite(h) ||
          std::abs(lat) > 90 || std::abs(lon) > 180) {
        return absl::InvalidArgumentError(
            StrCat(where, " item ", i, ": position (", lat, ", ", lon, ", ", h,
                   ") is not a finite latitude/longitude/height"));
      }
      if (lat == 0 && lon == 0) {
        // ArduPilot: 0/0 means "where the vehicle is" - no viewpoint.
        ++skipped_zero;
        continue;
      }
      if (ref && *ref != *r) {
        return absl::InvalidArgumentError(StrCat(
            where, " item ", i, ": heights ", HeightReferenceName(*r),
            " (frame ", it.frame, ") mixed with ", HeightReferenceName(*ref),
            " from item ", ref_item, "; one reference per mission is read"));
      }
      if (!ref) {
        ref = r;
        ref_item = i;
      }
      if (m.waypoints.size() >= kMaxImportedWaypoints) {
        return absl::InvalidArgumentError(
            StrCat(where, ": more than ", kMaxImportedWaypoints, " waypoints"));
      }
      ImportedWaypoint w;
      w.latitude_deg = lat;
      w.longitude_deg = lon;
      w.height_m = h;
      w.gimbal_pitch_deg = pitch;
      if (it.command == kCmdNavWaypoint) {
        if (std::isfinite(p[0]) && p[0] > 0) w.hold_s = p[0];
        if (std::isfinite(p[3])) {
          double yaw = std::fmod(p[3], 360.0);
          if (yaw < 0) yaw += 360.0;
          w.heading_deg = yaw;
        }
      }
      m.waypoints.push_back(w);
      open = &m.waypoints.back();
      open_has_photo = false;
      continue;
    }
    if (it.command == kCmdDoMountControl ||
        it.command == kCmdDoGimbalManagerPitchYaw) {
      if (!std::isfinite(p[0])) continue;  // NaN pitch: unchanged
      if (std::abs(p[0]) > 180) {
        return absl::InvalidArgumentError(StrCat(
            where, " item ", i, ": gimbal pitch ", p[0], " deg out of range"));
      }
      pitch = p[0];
      if (open != nullptr && !open_has_photo) open->gimbal_pitch_deg = pitch;
      continue;
    }
    if (it.command == kCmdImageStartCapture && open != nullptr) {
      open->takes_photo = true;
      open_has_photo = true;
    }
  }
  if (skipped_zero > 0) {
    m.notes.push_back(StrCat(skipped_zero,
                             " positional item(s) at latitude/longitude 0/0 "
                             "(\"current position\") skipped"));
  }
  m.height_reference = ref.value_or(HeightReference::kRelativeToHome);
  return m;
}

}  // namespace vantage::mission::formats::internal
