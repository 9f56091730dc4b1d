#include "core/mission/formats/dji_wpml.h"

#include <expat.h>
#include <zip.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::mission {

using namespace formats::internal;  // NOLINT: the shared helpers

namespace {

constexpr std::string_view kWpmlNamespace = "http://www.dji.com/wpmz/1.0.2";
// No ExportOptions field names the drone yet: the Mavic 3 Enterprise
// (droneEnumValue 77, sub 0 = M3E; its wide camera payloadEnumValue 66), the
// most common WPML mapping drone. Pilot 2 re-targets a mission to the
// connected drone on import.
constexpr int kDroneEnum = 77;
constexpr int kDroneSubEnum = 0;
constexpr int kPayloadEnum = 66;
// takeOffSecurityHeight's range in WPML, metres.
constexpr double kMinSecurityHeight = 1.2;
constexpr double kMaxSecurityHeight = 1500;
// Used when the mission has no cruise speed (Pilot 2's default).
constexpr double kDefaultSpeed = 10;
// Deterministic archive timestamps (1980-01-01, the DOS epoch).
constexpr time_t kZipMtime = 315532800;

struct HeightPlan {
  std::string template_mode;  // template.kml heightMode
  std::string wayline_mode;   // waylines.wpml executeHeightMode
};

struct WpHeights {
  double template_height = 0;
  double ellipsoid_height = 0;
  double execute_height = 0;
};

absl::StatusOr<HeightPlan> PlanHeights(const Mission& mission,
                                       ExportOptions::DjiHeightMode mode) {
  switch (mode) {
    case ExportOptions::DjiHeightMode::kRelativeToStartPoint:
      return HeightPlan{"relativeToStartPoint", "relativeToStartPoint"};
    case ExportOptions::DjiHeightMode::kWgs84:
      return HeightPlan{"relativeToStartPoint", "WGS84"};
    case ExportOptions::DjiHeightMode::kEgm96:
      if (ToLower(mission.amsl_datum).find("egm96") == std::string::npos) {
        return absl::FailedPreconditionError(StrCat(
            "dji-wpml EGM96 heights need the mission's mean sea level to be "
            "EGM96; it is '",
            mission.amsl_datum.empty() ? "unknown" : mission.amsl_datum,
            "' (export with the WGS84 or relativeToStartPoint height mode)"));
      }
      return HeightPlan{"EGM96", "WGS84"};
  }
  return absl::InternalError("unknown DJI height mode");
}

absl::StatusOr<WpHeights> HeightsOf(const MissionWaypoint& w, size_t index,
                                    ExportOptions::DjiHeightMode mode) {
  const MissionHeights& h = w.heights;
  auto missing = [&](std::string_view ref) {
    return absl::FailedPreconditionError(
        StrCat("dji-wpml: waypoint ", index, " has no ", ref,
               " height (needed by the requested height mode)"));
  };
  WpHeights out;
  switch (mode) {
    case ExportOptions::DjiHeightMode::kRelativeToStartPoint:
      out.template_height = out.execute_height = h.relative_to_home_m;
      out.ellipsoid_height = h.ellipsoidal_m.value_or(h.relative_to_home_m);
      return out;
    case ExportOptions::DjiHeightMode::kWgs84:
      if (!h.ellipsoidal_m) return missing("WGS84 ellipsoidal");
      out.template_height = h.relative_to_home_m;
      out.ellipsoid_height = out.execute_height = *h.ellipsoidal_m;
      return out;
    case ExportOptions::DjiHeightMode::kEgm96:
      if (!h.amsl_m) return missing("EGM96 (mean sea level)");
      if (!h.ellipsoidal_m) return missing("WGS84 ellipsoidal");
      out.template_height = *h.amsl_m;
      out.ellipsoid_height = out.execute_height = *h.ellipsoidal_m;
      return out;
  }
  return absl::InternalError("unknown DJI height mode");
}

void Elem(std::string* out, int indent, std::string_view name,
          std::string_view value) {
  out->append(static_cast<size_t>(indent), ' ');
  out->append("<wpml:").append(name).append(">").append(value);
  out->append("</wpml:").append(name).append(">\n");
}

void Open(std::string* out, int indent, std::string_view name) {
  out->append(static_cast<size_t>(indent), ' ');
  out->append("<").append(name).append(">\n");
}

void Close(std::string* out, int indent, std::string_view name) {
  out->append(static_cast<size_t>(indent), ' ');
  out->append("</").append(name).append(">\n");
}

struct ExportContext {
  const Mission* mission = nullptr;
  const SortieView* sortie = nullptr;
  HeightPlan plan;
  std::vector<WpHeights> heights;
  double speed = kDefaultSpeed;
  double security_height = 0;
  double rth_height = 0;
  std::optional<std::string> takeoff_ref;  // "lat,lon,ellipsoidal"
};

void MissionConfig(const ExportContext& c, bool is_template, std::string* out) {
  Open(out, 4, "wpml:missionConfig");
  Elem(out, 6, "flyToWaylineMode", "safely");
  Elem(out, 6, "finishAction", "goHome");
  Elem(out, 6, "exitOnRCLost", "executeLostAction");
  Elem(out, 6, "executeRCLostAction", "goBack");
  Elem(out, 6, "takeOffSecurityHeight", Num(c.security_height, 2));
  if (is_template && c.takeoff_ref) {
    Elem(out, 6, "takeOffRefPoint", *c.takeoff_ref);
    Elem(out, 6, "takeOffRefPointAGLHeight", "0");
  }
  Elem(out, 6, "globalTransitionalSpeed", Num(c.speed, 2));
  Elem(out, 6, "globalRTHHeight", Num(c.rth_height, 2));
  Open(out, 6, "wpml:droneInfo");
  Elem(out, 8, "droneEnumValue", StrCat(kDroneEnum));
  Elem(out, 8, "droneSubEnumValue", StrCat(kDroneSubEnum));
  Close(out, 6, "wpml:droneInfo");
  Open(out, 6, "wpml:payloadInfo");
  Elem(out, 8, "payloadEnumValue", StrCat(kPayloadEnum));
  Elem(out, 8, "payloadSubEnumValue", "0");
  Elem(out, 8, "payloadPositionIndex", "0");
  Close(out, 6, "wpml:payloadInfo");
  Close(out, 4, "wpml:missionConfig");
}

void HeadingParam(const MissionWaypoint& w, bool wayline, std::string* out) {
  Open(out, 8, "wpml:waypointHeadingParam");
  // smoothTransition: the drone turns to the angle during the leg, so it
  // arrives facing the viewpoint's heading.
  Elem(out, 10, "waypointHeadingMode", "smoothTransition");
  Elem(out, 10, "waypointHeadingAngle",
       Num(HeadingDeg180(w.true_heading_rad), 2));
  Elem(out, 10, "waypointPoiPoint", "0.000000,0.000000,0.000000");
  if (wayline) Elem(out, 10, "waypointHeadingAngleEnable", "1");
  Elem(out, 10, "waypointHeadingPathMode", "followBadArc");
  Elem(out, 10, "waypointHeadingPoiIndex", "0");
  Close(out, 8, "wpml:waypointHeadingParam");
  Open(out, 8, "wpml:waypointTurnParam");
  // Stop at every waypoint: photos are taken standing still.
  Elem(out, 10, "waypointTurnMode", "toPointAndStopWithDiscontinuityCurvature");
  Elem(out, 10, "waypointTurnDampingDist", "0");
  Close(out, 8, "wpml:waypointTurnParam");
}

void ActionGroup(const MissionWaypoint& w, int index, int* group_id,
                 std::string* out) {
  if (w.role != WaypointRole::kSurvey) return;
  Open(out, 8, "wpml:actionGroup");
  Elem(out, 10, "actionGroupId", StrCat((*group_id)++));
  Elem(out, 10, "actionGroupStartIndex", StrCat(index));
  Elem(out, 10, "actionGroupEndIndex", StrCat(index));
  Elem(out, 10, "actionGroupMode", "sequence");
  Open(out, 10, "wpml:actionTrigger");
  Elem(out, 12, "actionTriggerType", "reachPoint");
  Close(out, 10, "wpml:actionTrigger");
  int action_id = 0;
  Open(out, 10, "wpml:action");
  Elem(out, 12, "actionId", StrCat(action_id++));
  Elem(out, 12, "actionActuatorFunc", "gimbalRotate");
  Open(out, 12, "wpml:actionActuatorFuncParam");
  Elem(out, 14, "gimbalHeadingYawBase", "aircraft");
  Elem(out, 14, "gimbalRotateMode", "absoluteAngle");
  Elem(out, 14, "gimbalPitchRotateEnable", "1");
  Elem(out, 14, "gimbalPitchRotateAngle", Num(PitchDeg(w.gimbal_pitch_rad), 2));
  Elem(out, 14, "gimbalRollRotateEnable", "0");
  Elem(out, 14, "gimbalRollRotateAngle", "0");
  Elem(out, 14, "gimbalYawRotateEnable", "0");
  Elem(out, 14, "gimbalYawRotateAngle", "0");
  Elem(out, 14, "gimbalRotateTimeEnable", "0");
  Elem(out, 14, "gimbalRotateTime", "0");
  Elem(out, 14, "payloadPositionIndex", "0");
  Close(out, 12, "wpml:actionActuatorFuncParam");
  Close(out, 10, "wpml:action");
  if (w.hold_s > 0) {
    Open(out, 10, "wpml:action");
    Elem(out, 12, "actionId", StrCat(action_id++));
    Elem(out, 12, "actionActuatorFunc", "hover");
    Open(out, 12, "wpml:actionActuatorFuncParam");
    Elem(out, 14, "hoverTime", Num(w.hold_s, 2));
    Close(out, 12, "wpml:actionActuatorFuncParam");
    Close(out, 10, "wpml:action");
  }
  for (const ActionType a : w.actions) {
    if (a != ActionType::kTakePhoto) continue;
    Open(out, 10, "wpml:action");
    Elem(out, 12, "actionId", StrCat(action_id++));
    Elem(out, 12, "actionActuatorFunc", "takePhoto");
    Open(out, 12, "wpml:actionActuatorFuncParam");
    Elem(out, 14, "payloadPositionIndex", "0");
    Elem(out, 14, "useGlobalPayloadLensIndex", "0");
    Close(out, 12, "wpml:actionActuatorFuncParam");
    Close(out, 10, "wpml:action");
  }
  Close(out, 8, "wpml:actionGroup");
}

void Coordinates(const MissionWaypoint& w, std::string* out) {
  Open(out, 8, "Point");
  Open(out, 10, "coordinates");
  out->append(12, ' ');
  out->append(
      StrCat(Num(LongitudeDeg(w), 8), ",", Num(LatitudeDeg(w), 8), "\n"));
  Close(out, 10, "coordinates");
  Close(out, 8, "Point");
}

std::string Prologue() {
  return StrCat(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<kml xmlns=\"http://www.opengis.net/kml/2.2\" xmlns:wpml=\"",
      kWpmlNamespace, "\">\n  <Document>\n");
}

// Bytes per Placemark, about, to reserve the document once.
constexpr size_t kPlacemarkBytes = 4000;

std::string TemplateKml(const ExportContext& c) {
  std::string out = Prologue();
  out.reserve(4096 + c.sortie->waypoints.size() * kPlacemarkBytes);
  Elem(&out, 4, "author", "vantage");
  MissionConfig(c, /*is_template=*/true, &out);
  Open(&out, 4, "Folder");
  Elem(&out, 6, "templateType", "waypoint");
  Elem(&out, 6, "templateId", "0");
  Open(&out, 6, "wpml:waylineCoordinateSysParam");
  Elem(&out, 8, "coordinateMode", "WGS84");
  Elem(&out, 8, "heightMode", c.plan.template_mode);
  Close(&out, 6, "wpml:waylineCoordinateSysParam");
  Elem(&out, 6, "autoFlightSpeed", Num(c.speed, 2));
  Elem(&out, 6, "globalHeight", Num(c.heights.front().template_height, 2));
  Elem(&out, 6, "caliFlightEnable", "0");
  Elem(&out, 6, "gimbalPitchMode", "usePointSetting");
  Open(&out, 6, "wpml:globalWaypointHeadingParam");
  Elem(&out, 8, "waypointHeadingMode", "followWayline");
  Elem(&out, 8, "waypointHeadingAngle", "0");
  Elem(&out, 8, "waypointPoiPoint", "0.000000,0.000000,0.000000");
  Elem(&out, 8, "waypointHeadingPathMode", "followBadArc");
  Elem(&out, 8, "waypointHeadingPoiIndex", "0");
  Close(&out, 6, "wpml:globalWaypointHeadingParam");
  Elem(&out, 6, "globalWaypointTurnMode",
       "toPointAndStopWithDiscontinuityCurvature");
  Elem(&out, 6, "globalUseStraightLine", "1");
  int group = 0;
  for (size_t i = 0; i < c.sortie->waypoints.size(); ++i) {
    const MissionWaypoint& w = *c.sortie->waypoints[i];
    const int index = static_cast<int>(i);
    Open(&out, 6, "Placemark");
    Coordinates(w, &out);
    Elem(&out, 8, "index", StrCat(index));
    Elem(&out, 8, "ellipsoidHeight", Num(c.heights[i].ellipsoid_height, 2));
    Elem(&out, 8, "height", Num(c.heights[i].template_height, 2));
    Elem(&out, 8, "waypointSpeed", Num(c.speed, 2));
    HeadingParam(w, /*wayline=*/false, &out);
    Elem(&out, 8, "useGlobalSpeed", "0");
    Elem(&out, 8, "useGlobalHeadingParam", "0");
    Elem(&out, 8, "useGlobalTurnParam", "0");
    Elem(&out, 8, "gimbalPitchAngle", Num(PitchDeg(w.gimbal_pitch_rad), 2));
    Elem(&out, 8, "useStraightLine", "1");
    ActionGroup(w, index, &group, &out);
    Close(&out, 6, "Placemark");
  }
  Close(&out, 4, "Folder");
  out += "  </Document>\n</kml>\n";
  return out;
}

std::string WaylinesWpml(const ExportContext& c) {
  const auto& wps = c.sortie->waypoints;
  double distance = 0;
  for (size_t i = 1; i < wps.size(); ++i) {
    distance += (wps[i]->position - wps[i - 1]->position).norm();
  }
  double hold = 0;
  for (const auto* w : wps) hold += w->hold_s;
  const double duration =
      wps.back()->eta_s > wps.front()->eta_s
          ? wps.back()->eta_s - wps.front()->eta_s + wps.back()->hold_s
          : distance / c.speed + hold;
  std::string out = Prologue();
  out.reserve(4096 + wps.size() * kPlacemarkBytes);
  MissionConfig(c, /*is_template=*/false, &out);
  Open(&out, 4, "Folder");
  Elem(&out, 6, "templateId", "0");
  Elem(&out, 6, "executeHeightMode", c.plan.wayline_mode);
  Elem(&out, 6, "waylineId", "0");
  Elem(&out, 6, "distance", Num(distance, 2));
  Elem(&out, 6, "duration", Num(duration, 2));
  Elem(&out, 6, "autoFlightSpeed", Num(c.speed, 2));
  int group = 0;
  for (size_t i = 0; i < wps.size(); ++i) {
    const MissionWaypoint& w = *wps[i];
    const int index = static_cast<int>(i);
    Open(&out, 6, "Placemark");
    Coordinates(w, &out);
    Elem(&out, 8, "index", StrCat(index));
    Elem(&out, 8, "executeHeight", Num(c.heights[i].execute_height, 2));
    Elem(&out, 8, "waypointSpeed", Num(c.speed, 2));
    HeadingParam(w, /*wayline=*/true, &out);
    Elem(&out, 8, "useStraightLine", "1");
    ActionGroup(w, index, &group, &out);
    Open(&out, 8, "wpml:waypointGimbalHeadingParam");
    Elem(&out, 10, "waypointGimbalPitchAngle",
         Num(PitchDeg(w.gimbal_pitch_rad), 2));
    Elem(&out, 10, "waypointGimbalYawAngle", "0");
    Close(&out, 8, "wpml:waypointGimbalHeadingParam");
    Elem(&out, 8, "isRisky", "0");
    Elem(&out, 8, "waypointWorkType", "0");
    Close(&out, 6, "Placemark");
  }
  Close(&out, 4, "Folder");
  out += "  </Document>\n</kml>\n";
  return out;
}

std::string ZipErrorText(zip_error_t* e) {
  return std::string(zip_error_strerror(e));
}

// Writes the two files into an in-memory zip.
absl::StatusOr<std::string> Kmz(const std::string& template_kml,
                                const std::string& waylines) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* mem = zip_source_buffer_create(nullptr, 0, 0, &err);
  if (mem == nullptr) {
    const std::string msg = ZipErrorText(&err);
    zip_error_fini(&err);
    return absl::InternalError(StrCat("libzip: ", msg));
  }
  zip_t* za = zip_open_from_source(mem, ZIP_TRUNCATE, &err);
  if (za == nullptr) {
    const std::string msg = ZipErrorText(&err);
    zip_source_free(mem);
    zip_error_fini(&err);
    return absl::InternalError(StrCat("libzip: ", msg));
  }
  zip_error_fini(&err);
  zip_source_keep(mem);  // read the archive back after zip_close
  auto fail = [&](std::string what) {
    const std::string msg = StrCat("libzip ", what, ": ", zip_strerror(za));
    zip_discard(za);
    zip_source_free(mem);
    return absl::InternalError(msg);
  };
  const std::pair<const char*, const std::string*> entries[] = {
      {"wpmz/template.kml", &template_kml}, {"wpmz/waylines.wpml", &waylines}};
  for (const auto& [name, data] : entries) {
    zip_source_t* s = zip_source_buffer(za, data->data(), data->size(), 0);
    if (s == nullptr) return fail("source");
    const zip_int64_t idx = zip_file_add(za, name, s, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(s);
      return fail("add");
    }
    zip_file_set_mtime(za, static_cast<zip_uint64_t>(idx), kZipMtime, 0);
    // libzip deflates at level 9 unless told; level 1 is several times
    // faster (the bench's 2,000-waypoint mission must export within a
    // second) and still shrinks the repetitive XML about twentyfold.
    zip_set_file_compression(za, static_cast<zip_uint64_t>(idx), ZIP_CM_DEFLATE,
                             1);
  }
  if (zip_close(za) != 0) return fail("close");
  std::string out;
  if (zip_source_open(mem) != 0) {
    zip_source_free(mem);
    return absl::InternalError("libzip: cannot reopen the archive");
  }
  zip_source_seek(mem, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(mem);
  zip_source_seek(mem, 0, SEEK_SET);
  if (size > 0) {
    out.resize(static_cast<size_t>(size));
    const zip_int64_t got =
        zip_source_read(mem, out.data(), static_cast<zip_uint64_t>(size));
    if (got != size) out.clear();
  }
  zip_source_close(mem);
  zip_source_free(mem);
  if (out.empty()) return absl::InternalError("libzip: empty archive");
  return out;
}

}  // namespace

absl::StatusOr<std::vector<MissionFile>> ExportDjiWpml(
    const Mission& mission, const ExportOptions& options) {
  ASSIGN_OR_RETURN(const std::vector<SortieView> sorties,
                   Sorties(mission, "dji-wpml"));
  ASSIGN_OR_RETURN(const HomeDeg home, HomeGeodetic(mission, "dji-wpml"));
  ASSIGN_OR_RETURN(const HeightPlan plan,
                   PlanHeights(mission, options.dji_height_mode));
  std::vector<MissionFile> files;
  size_t base = 0;  // index of the sortie's first waypoint in the mission
  for (size_t s = 0; s < sorties.size(); ++s) {
    ExportContext c;
    c.mission = &mission;
    c.sortie = &sorties[s];
    c.plan = plan;
    c.speed =
        mission.cruise_speed_m_s > 0 ? mission.cruise_speed_m_s : kDefaultSpeed;
    double top = 0;
    for (size_t i = 0; i < sorties[s].waypoints.size(); ++i) {
      const MissionWaypoint& w = *sorties[s].waypoints[i];
      ASSIGN_OR_RETURN(WpHeights h,
                       HeightsOf(w, base + i, options.dji_height_mode));
      c.heights.push_back(h);
      top = std::max(top, w.heights.relative_to_home_m);
    }
    base += sorties[s].waypoints.size();
    c.security_height =
        std::clamp(sorties[s].waypoints.front()->heights.relative_to_home_m,
                   kMinSecurityHeight, kMaxSecurityHeight);
    // Return home at the mission's highest waypoint: the legs flown at
    // that height were planned clear of the scene.
    c.rth_height = std::max(top, c.security_height);
    if (mission.home.heights.ellipsoidal_m) {
      c.takeoff_ref =
          StrCat(Num(home.latitude_deg, 8), ",", Num(home.longitude_deg, 8),
                 ",", Num(*mission.home.heights.ellipsoidal_m, 2));
    }
    ASSIGN_OR_RETURN(std::string kmz, Kmz(TemplateKml(c), WaylinesWpml(c)));
    MissionFile f;
    f.name_suffix = SortieSuffix(static_cast<int>(s), sorties.size());
    f.media_type = "application/vnd.google-earth.kmz";
    f.extension = "kmz";
    f.data = std::move(kmz);
    files.push_back(std::move(f));
  }
  return files;
}

namespace formats {

namespace {

constexpr int kMaxXmlDepth = 64;
constexpr size_t kMaxTextBytes = 1 << 20;

struct Action {
  std::string func;
  std::optional<double> pitch;
  bool pitch_enabled = true;
  std::optional<double> hover;
};

struct PlacemarkState {
  std::string coordinates;
  std::optional<double> execute_height;
  std::string heading_mode;
  std::optional<double> heading_angle;
  bool heading_enabled = false;
  std::vector<Action> actions;
};

class WaylinesParser {
 public:
  WaylinesParser() {
    parser_ = XML_ParserCreateNS(nullptr, '|');
    XML_SetUserData(parser_, this);
    XML_SetElementHandler(parser_, &Start, &End);
    XML_SetCharacterDataHandler(parser_, &Text);
    XML_SetStartDoctypeDeclHandler(parser_, &Doctype);
  }
  ~WaylinesParser() { XML_ParserFree(parser_); }
  WaylinesParser(const WaylinesParser&) = delete;
  WaylinesParser& operator=(const WaylinesParser&) = delete;

  absl::StatusOr<ImportedMission> Parse(std::string_view xml) {
    if (xml.size() > kMaxKmzUncompressedBytes ||
        xml.size() > static_cast<size_t>(std::numeric_limits<int>::max())) {
      return absl::InvalidArgumentError("waylines.wpml too large");
    }
    if (XML_Parse(parser_, xml.data(), static_cast<int>(xml.size()), 1) ==
        XML_STATUS_ERROR) {
      if (!status_.ok()) return status_;
      return absl::InvalidArgumentError(
          StrCat("waylines.wpml: XML error at line ",
                 XML_GetCurrentLineNumber(parser_), ": ",
                 XML_ErrorString(XML_GetErrorCode(parser_))));
    }
    if (!status_.ok()) return status_;
    if (!saw_folder_) {
      return absl::InvalidArgumentError(
          "waylines.wpml has no Folder (wayline)");
    }
    m_.height_reference = reference_.value_or(HeightReference::kRelativeToHome);
    return std::move(m_);
  }

 private:
  static std::string_view Local(const XML_Char* name) {
    std::string_view n(name);
    const size_t bar = n.rfind('|');
    return bar == std::string_view::npos ? n : n.substr(bar + 1);
  }

  void Fail(std::string message) {
    if (status_.ok()) status_ = absl::InvalidArgumentError(std::move(message));
    XML_StopParser(parser_, XML_FALSE);
  }

  std::string Where() const {
    return StrCat("waylines.wpml line ", XML_GetCurrentLineNumber(parser_));
  }

  static void XMLCALL Doctype(void* self, const XML_Char*, const XML_Char*,
                              const XML_Char*, int) {
    static_cast<WaylinesParser*>(self)->Fail(
        "waylines.wpml: a DOCTYPE is not allowed (no entity expansion)");
  }

  static void XMLCALL Start(void* user, const XML_Char* name,
                            const XML_Char**) {
    auto* self = static_cast<WaylinesParser*>(user);
    if (!self->status_.ok()) return;
    if (self->stack_.size() >= kMaxXmlDepth) {
      self->Fail(StrCat(self->Where(), ": nested deeper than ", kMaxXmlDepth));
      return;
    }
    const std::string_view local = Local(name);
    self->stack_.emplace_back(local);
    self->text_.clear();
    if (local == "Folder") {
      self->saw_folder_ = true;
      self->folder_mode_.reset();
    } else if (local == "Placemark") {
      self->placemark_ = PlacemarkState{};
      self->in_placemark_ = true;
    } else if (local == "action" && self->in_placemark_) {
      self->placemark_.actions.emplace_back();
    }
  }

  static void XMLCALL Text(void* user, const XML_Char* s, int len) {
    auto* self = static_cast<WaylinesParser*>(user);
    if (!self->status_.ok()) return;
    if (self->text_.size() + static_cast<size_t>(len) > kMaxTextBytes) {
      self->Fail(StrCat(self->Where(), ": element text longer than ",
                        kMaxTextBytes, " bytes"));
      return;
    }
    self->text_.append(s, static_cast<size_t>(len));
  }

  std::optional<double> Number(std::string_view what) {
    const std::optional<double> v = ParseFiniteDouble(text_);
    if (!v) {
      Fail(StrCat(Where(), ": ", what, " '",
                  EscapeForLog(StripWhitespace(text_), 40),
                  "' is not a finite number"));
    }
    return v;
  }

  static void XMLCALL End(void* user, const XML_Char* name) {
    auto* self = static_cast<WaylinesParser*>(user);
    if (!self->status_.ok()) return;
    self->EndElement(Local(name));
    self->stack_.pop_back();
    self->text_.clear();
  }

  std::string_view Parent() const {
    return stack_.size() >= 2 ? std::string_view(stack_[stack_.size() - 2])
                              : std::string_view();
  }

  void EndElement(std::string_view local) {
    const std::string_view text = StripWhitespace(text_);
    if (local == "executeHeightMode" && Parent() == "Folder") {
      HeightReference r;
      if (text == "WGS84") {
        r = HeightReference::kEllipsoidal;
      } else if (text == "relativeToStartPoint") {
        r = HeightReference::kRelativeToHome;
      } else if (text == "EGM96") {
        r = HeightReference::kAmsl;
      } else if (text == "realTimeFollowSurface" ||
                 text == "aboveGroundLevel") {
        r = HeightReference::kAboveGround;
      } else {
        Fail(StrCat(Where(), ": unknown executeHeightMode '",
                    EscapeForLog(text, 40), "'"));
        return;
      }
      if (reference_ && *reference_ != r) {
        Fail(StrCat(Where(), ": executeHeightMode ", text,
                    " differs from an earlier wayline's; one height "
                    "reference per mission is read"));
        return;
      }
      reference_ = r;
      folder_mode_ = r;
      return;
    }
    if (!in_placemark_) return;
    PlacemarkState& p = placemark_;
    if (local == "coordinates") {
      p.coordinates = std::string(text);
    } else if (local == "executeHeight") {
      p.execute_height = Number("executeHeight");
    } else if (local == "waypointHeadingMode" &&
               Parent() == "waypointHeadingParam") {
      p.heading_mode = std::string(text);
    } else if (local == "waypointHeadingAngle" &&
               Parent() == "waypointHeadingParam") {
      p.heading_angle = Number("waypointHeadingAngle");
    } else if (local == "waypointHeadingAngleEnable") {
      p.heading_enabled = text == "1";
    } else if (!p.actions.empty() && local == "actionActuatorFunc") {
      p.actions.back().func = std::string(text);
    } else if (!p.actions.empty() && local == "gimbalPitchRotateAngle") {
      p.actions.back().pitch = Number("gimbalPitchRotateAngle");
    } else if (!p.actions.empty() && local == "gimbalPitchRotateEnable") {
      p.actions.back().pitch_enabled = text == "1";
    } else if (!p.actions.empty() && local == "hoverTime") {
      p.actions.back().hover = Number("hoverTime");
    } else if (local == "Placemark") {
      FinishPlacemark();
      in_placemark_ = false;
    }
  }

  void FinishPlacemark() {
    const PlacemarkState& p = placemark_;
    if (!folder_mode_) {
      Fail(
          StrCat(Where(), ": Placemark before the Folder's executeHeightMode"));
      return;
    }
    const std::vector<std::string_view> c = Split(p.coordinates, ',');
    std::optional<double> lon, lat;
    if (c.size() >= 2) {
      lon = ParseFiniteDouble(c[0]);
      lat = ParseFiniteDouble(c[1]);
    }
    if (!lon || !lat || std::abs(*lat) > 90 || std::abs(*lon) > 180) {
      Fail(StrCat(Where(), ": Placemark coordinates '",
                  EscapeForLog(p.coordinates, 60),
                  "' are not longitude,latitude"));
      return;
    }
    if (!p.execute_height) {
      Fail(StrCat(Where(), ": Placemark without executeHeight"));
      return;
    }
    if (m_.waypoints.size() >= kMaxImportedWaypoints) {
      Fail(StrCat("more than ", kMaxImportedWaypoints, " placemarks"));
      return;
    }
    ImportedWaypoint w;
    w.latitude_deg = *lat;
    w.longitude_deg = *lon;
    w.height_m = *p.execute_height;
    if (p.heading_angle &&
        (p.heading_enabled || (p.heading_mode != "followWayline" &&
                               p.heading_mode != "towardPOI"))) {
      double h = std::fmod(*p.heading_angle, 360.0);
      if (h < 0) h += 360.0;
      w.heading_deg = h;
    }
    for (const Action& a : p.actions) {
      if (a.func == "takePhoto" || a.func == "orientedShoot") {
        w.takes_photo = true;
      }
      if (!w.gimbal_pitch_deg && a.pitch && a.pitch_enabled &&
          (a.func == "gimbalRotate" || a.func == "orientedShoot")) {
        w.gimbal_pitch_deg = *a.pitch;
      }
      if (a.func == "hover" && a.hover && *a.hover > 0) w.hold_s += *a.hover;
    }
    m_.waypoints.push_back(w);
  }

  XML_Parser parser_;
  absl::Status status_;
  std::vector<std::string> stack_;
  std::string text_;
  bool saw_folder_ = false;
  bool in_placemark_ = false;
  std::optional<HeightReference> folder_mode_;
  std::optional<HeightReference> reference_;
  PlacemarkState placemark_;
  ImportedMission m_;
};

}  // namespace

absl::StatusOr<ImportedMission> ReadWaylinesWpml(std::string_view xml) {
  WaylinesParser parser;
  return parser.Parse(xml);
}

absl::StatusOr<ImportedMission> ReadDjiWpml(std::string_view kmz) {
  if (kmz.size() > kMaxMissionFileBytes) {
    return absl::InvalidArgumentError(
        StrCat("KMZ larger than ", kMaxMissionFileBytes >> 20, " MiB"));
  }
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(kmz.data(), kmz.size(), 0, &err);
  if (src == nullptr) {
    zip_error_fini(&err);
    return absl::InternalError("libzip: cannot create a buffer source");
  }
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY | ZIP_CHECKCONS, &err);
  if (za == nullptr) {
    const std::string msg = ZipErrorText(&err);
    zip_source_free(src);
    zip_error_fini(&err);
    return absl::InvalidArgumentError(StrCat("not a KMZ (zip) archive: ", msg));
  }
  zip_error_fini(&err);
  std::unique_ptr<zip_t, void (*)(zip_t*)> guard(za, zip_discard);
  const zip_int64_t n = zip_get_num_entries(za, 0);
  if (n < 0 || n > kMaxKmzEntries) {
    return absl::InvalidArgumentError(StrCat(
        "KMZ with ", n, " entries (at most ", kMaxKmzEntries, " are read)"));
  }
  uint64_t total = 0;
  zip_int64_t waylines = -1;
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za, static_cast<zip_uint64_t>(i), 0, &st) != 0 ||
        !(st.valid & ZIP_STAT_SIZE) || !(st.valid & ZIP_STAT_NAME)) {
      return absl::InvalidArgumentError(
          StrCat("KMZ entry ", i, ": unreadable directory record"));
    }
    total += st.size;
    if (st.size > kMaxKmzUncompressedBytes ||
        total > kMaxKmzUncompressedBytes) {
      return absl::InvalidArgumentError(
          StrCat("KMZ inflates to more than ", kMaxKmzUncompressedBytes >> 20,
                 " MiB (refused before inflating)"));
    }
    const std::string_view name(st.name);
    if (waylines < 0 && (EqualsIgnoreCase(name, "wpmz/waylines.wpml") ||
                         EqualsIgnoreCase(name, "waylines.wpml"))) {
      waylines = i;
    }
  }
  if (waylines < 0) {
    return absl::InvalidArgumentError(
        "KMZ has no wpmz/waylines.wpml (not a DJI WPML mission)");
  }
  zip_stat_t st;
  zip_stat_init(&st);
  zip_stat_index(za, static_cast<zip_uint64_t>(waylines), 0, &st);
  zip_file_t* zf = zip_fopen_index(za, static_cast<zip_uint64_t>(waylines), 0);
  if (zf == nullptr) {
    return absl::InvalidArgumentError(
        StrCat("KMZ: cannot open waylines.wpml: ", zip_strerror(za)));
  }
  // One byte more than the directory says, to catch a lying size.
  std::string xml(static_cast<size_t>(st.size) + 1, '\0');
  size_t got = 0;
  while (got < xml.size()) {
    const zip_int64_t r = zip_fread(zf, xml.data() + got, xml.size() - got);
    if (r < 0) {
      const std::string msg = zip_file_strerror(zf);
      zip_fclose(zf);
      return absl::InvalidArgumentError(
          StrCat("KMZ: waylines.wpml does not inflate: ", msg));
    }
    if (r == 0) break;
    got += static_cast<size_t>(r);
  }
  zip_fclose(zf);
  if (got != st.size) {
    return absl::InvalidArgumentError(
        StrCat("KMZ: waylines.wpml inflates to ", got,
               " bytes, its directory record says ", st.size));
  }
  xml.resize(got);
  return ReadWaylinesWpml(xml);
}

}  // namespace formats
}  // namespace vantage::mission
