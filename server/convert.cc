#include "server/convert.h"

#include <google/protobuf/util/json_util.h>

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/common/params.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/pipelines/registry.h"

namespace vantage::server {

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

void HeightsToProto(const mission::MissionHeights& h, v1::MissionHeights* p) {
  p->set_relative_to_home_m(h.relative_to_home_m);
  if (h.amsl_m) p->set_amsl_m(*h.amsl_m);
  if (h.ellipsoidal_m) p->set_ellipsoidal_m(*h.ellipsoidal_m);
}
}  // namespace

grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  grpc::StatusCode code = grpc::StatusCode::UNKNOWN;
  switch (s.code()) {
    case absl::StatusCode::kCancelled:
      code = grpc::StatusCode::CANCELLED;
      break;
    case absl::StatusCode::kInvalidArgument:
      code = grpc::StatusCode::INVALID_ARGUMENT;
      break;
    case absl::StatusCode::kDeadlineExceeded:
      code = grpc::StatusCode::DEADLINE_EXCEEDED;
      break;
    case absl::StatusCode::kNotFound:
      code = grpc::StatusCode::NOT_FOUND;
      break;
    case absl::StatusCode::kAlreadyExists:
      code = grpc::StatusCode::ALREADY_EXISTS;
      break;
    case absl::StatusCode::kPermissionDenied:
      code = grpc::StatusCode::PERMISSION_DENIED;
      break;
    case absl::StatusCode::kResourceExhausted:
      code = grpc::StatusCode::RESOURCE_EXHAUSTED;
      break;
    case absl::StatusCode::kFailedPrecondition:
      code = grpc::StatusCode::FAILED_PRECONDITION;
      break;
    case absl::StatusCode::kAborted:
      code = grpc::StatusCode::ABORTED;
      break;
    case absl::StatusCode::kOutOfRange:
      code = grpc::StatusCode::OUT_OF_RANGE;
      break;
    case absl::StatusCode::kUnimplemented:
      code = grpc::StatusCode::UNIMPLEMENTED;
      break;
    case absl::StatusCode::kInternal:
      code = grpc::StatusCode::INTERNAL;
      break;
    case absl::StatusCode::kUnavailable:
      code = grpc::StatusCode::UNAVAILABLE;
      break;
    case absl::StatusCode::kDataLoss:
      code = grpc::StatusCode::DATA_LOSS;
      break;
    case absl::StatusCode::kUnauthenticated:
      code = grpc::StatusCode::UNAUTHENTICATED;
      break;
    default:
      break;
  }
  // Messages may quote what a client sent (ids, file bytes): cap them so
  // the trailers always fit gRPC's 8 KiB metadata limit.
  const std::string message =
      TruncateUtf8(std::string(s.message()), kMaxErrorMessageBytes);
  google::rpc::Status details;
  details.set_code(static_cast<int>(code));
  details.set_message(message);
  google::rpc::ErrorInfo info;
  info.set_domain("vantage.v1");
  info.set_reason(ReasonOf(s).value_or(absl::StatusCodeToString(s.code())));
  details.add_details()->PackFrom(info);
  const auto violations = params::FieldViolations(s);
  if (!violations.empty()) {
    google::rpc::BadRequest bad;
    for (const auto& [field, what] : violations) {
      auto* v = bad.add_field_violations();
      v->set_field(TruncateUtf8(field, 128));
      v->set_description(TruncateUtf8(what, 256));
    }
    details.add_details()->PackFrom(bad);
  }
  return grpc::Status(code, message, details.SerializeAsString());
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions opts;
  opts.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, opts);
  return out;
}

absl::Status FromJson(const std::string& json,
                      google::protobuf::Message* message, bool lenient) {
  google::protobuf::util::JsonParseOptions opts;
  opts.ignore_unknown_fields = lenient;
  const auto st =
      google::protobuf::util::JsonStringToMessage(json, message, opts);
  if (!st.ok()) {
    return absl::InvalidArgumentError(
        StrCat("bad ", message->GetDescriptor()->name(),
               " JSON: ", std::string(st.message())));
  }
  return absl::OkStatus();
}

absl::StatusOr<storage::SceneKind> SceneKindFromProto(v1::SceneKind kind) {
  switch (kind) {
    case v1::SCENE_KIND_CITY_MODEL:
      return storage::SceneKind::kCityModel;
    case v1::SCENE_KIND_POINT_CLOUD:
      return storage::SceneKind::kPointCloud;
    case v1::SCENE_KIND_MESH:
      return storage::SceneKind::kMesh;
    case v1::SCENE_KIND_WAYPOINTS:
      return storage::SceneKind::kWaypoints;
    case v1::SCENE_KIND_CAMERAS:
      return storage::SceneKind::kCameras;
    default:
      return absl::InvalidArgumentError(
          "scene kind must be SCENE_KIND_CITY_MODEL, SCENE_KIND_POINT_CLOUD, "
          "SCENE_KIND_MESH, SCENE_KIND_WAYPOINTS or SCENE_KIND_CAMERAS");
  }
}

v1::SceneKind SceneKindToProto(storage::SceneKind kind) {
  switch (kind) {
    case storage::SceneKind::kCityModel:
      return v1::SCENE_KIND_CITY_MODEL;
    case storage::SceneKind::kPointCloud:
      return v1::SCENE_KIND_POINT_CLOUD;
    case storage::SceneKind::kMesh:
      return v1::SCENE_KIND_MESH;
    case storage::SceneKind::kWaypoints:
      return v1::SCENE_KIND_WAYPOINTS;
    case storage::SceneKind::kCameras:
      return v1::SCENE_KIND_CAMERAS;
  }
  return v1::SCENE_KIND_UNSPECIFIED;
}

std::string_view SceneKindName(storage::SceneKind kind) {
  switch (kind) {
    case storage::SceneKind::kCityModel:
      return "city-model";
    case storage::SceneKind::kPointCloud:
      return "point-cloud";
    case storage::SceneKind::kMesh:
      return "mesh";
    case storage::SceneKind::kWaypoints:
      return "waypoints";
    case storage::SceneKind::kCameras:
      return "cameras";
  }
  return "unknown";
}

v1::JobState JobStateToProto(storage::JobState s) {
  return static_cast<v1::JobState>(static_cast<int>(s));
}

absl::StatusOr<storage::JobState> JobStateFromProto(v1::JobState s) {
  if (s < v1::JOB_STATE_QUEUED || s > v1::JOB_STATE_CANCELLED)
    return absl::InvalidArgumentError("unknown job state");
  return static_cast<storage::JobState>(static_cast<int>(s));
}

void SetTimestamp(int64_t ms, google::protobuf::Timestamp* out) {
  out->set_seconds(ms / 1000);
  out->set_nanos(static_cast<int32_t>((ms % 1000) * 1000000));
}

void ToProto(const storage::SceneRecord& r, v1::Scene* out) {
  out->set_id(r.id);
  out->set_name(r.name);
  out->set_kind(SceneKindToProto(r.kind));
  out->set_format(r.format);
  out->set_crs(r.crs);
  out->set_size_bytes(r.size_bytes);
  out->set_sha256(r.sha256);
  if (!r.stats_json.empty())
    (void)FromJson(r.stats_json, out->mutable_stats(), true);
  SetTimestamp(r.created_at_ms, out->mutable_created_at());
}

std::string TruncateUtf8(const std::string& s, size_t max_bytes) {
  if (s.size() <= max_bytes) return s;
  size_t n = max_bytes;
  // Back off continuation bytes so the cut never splits a character.
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n) + "...";
}

void ToProto(const storage::JobRecord& r,
             const std::vector<storage::ArtifactInfo>& artifacts,
             bool with_result, v1::Job* out) {
  out->set_id(r.id);
  const JobKind* kind = FindJobKind(r.type);
  out->set_type(kind ? kind->type : v1::JOB_TYPE_UNSPECIFIED);
  out->set_state(JobStateToProto(r.state));
  for (const auto& s : r.scene_ids) out->add_scene_ids(s);
  if (kind) (void)SetJobParams(*kind, r.params_json, out);
  out->set_idempotency_key(r.idempotency_key);
  for (const auto& [k, v] : r.labels) (*out->mutable_labels())[k] = v;
  out->set_attempt(r.attempt);
  out->set_max_attempts(r.max_attempts);
  out->set_error(with_result ? r.error
                             : TruncateUtf8(r.error, kMaxSummaryErrorBytes));
  if (!r.progress_json.empty())
    (void)FromJson(r.progress_json, out->mutable_progress(), true);
  // The worker writes Progress.overall as the job runs; the state decides
  // the ends: 1 once it succeeded, 0 while (again) queued, whatever an
  // earlier attempt reached.
  if (r.state == storage::JobState::kSucceeded) {
    out->mutable_progress()->set_overall(1.0);
  } else if (r.state == storage::JobState::kQueued && out->has_progress()) {
    out->mutable_progress()->set_overall(0.0);
  }
  if (with_result && !r.result_json.empty())
    (void)FromJson(r.result_json, out->mutable_result(), true);
  for (const auto& a : artifacts) {
    auto* info = out->add_artifacts();
    info->set_name(a.name);
    info->set_media_type(a.media_type);
    info->set_size_bytes(a.size_bytes);
  }
  SetTimestamp(r.created_at_ms, out->mutable_created_at());
  if (r.started_at_ms > 0)
    SetTimestamp(r.started_at_ms, out->mutable_started_at());
  if (r.finished_at_ms > 0)
    SetTimestamp(r.finished_at_ms, out->mutable_finished_at());
  out->set_last_event_seq(r.last_event_seq);
}

v1::RouteOutcome ToProto(routing::TspOutcome outcome) {
  switch (outcome) {
    case routing::TspOutcome::kTrivial:
      return v1::ROUTE_OUTCOME_TRIVIAL;
    case routing::TspOutcome::kIterationLimit:
      return v1::ROUTE_OUTCOME_ITERATION_LIMIT;
    case routing::TspOutcome::kTimeBudget:
      return v1::ROUTE_OUTCOME_TIME_BUDGET;
  }
  return v1::ROUTE_OUTCOME_UNSPECIFIED;
}

v1::RouteOutcome ToProto(routing::FleetOutcome outcome) {
  switch (outcome) {
    case routing::FleetOutcome::kTrivial:
      return v1::ROUTE_OUTCOME_TRIVIAL;
    case routing::FleetOutcome::kIterationLimit:
      return v1::ROUTE_OUTCOME_ITERATION_LIMIT;
    case routing::FleetOutcome::kTimeBudget:
      return v1::ROUTE_OUTCOME_TIME_BUDGET;
  }
  return v1::ROUTE_OUTCOME_UNSPECIFIED;
}

v1::Solver SolverToProto(routing::FleetSolver solver) {
  switch (solver) {
    case routing::FleetSolver::kDefault:
      return v1::SOLVER_DEFAULT;
    case routing::FleetSolver::kGa:
      return v1::SOLVER_GA;
    case routing::FleetSolver::kAco:
      return v1::SOLVER_ACO;
  }
  return v1::SOLVER_UNSPECIFIED;
}

absl::Status StateFromJson(const std::string& json, v1::StateChange* out) {
  // The store writes {"state": "QUEUED", "attempt": n, "message": ...}
  // (storage::StateEventJson, shared by every Store); the API enum is
  // JOB_STATE_QUEUED. Accept both spellings and numbers.
  const auto doc =
      nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object())
    return absl::DataLossError("state event is not a JSON object");
  const auto state = doc.find("state");
  v1::JobState value = v1::JOB_STATE_UNSPECIFIED;
  if (state != doc.end() && state->is_string()) {
    std::string name = state->get<std::string>();
    if (name.rfind("JOB_STATE_", 0) != 0) name = "JOB_STATE_" + name;
    if (!v1::JobState_Parse(name, &value))
      return absl::DataLossError(StrCat("unknown job state '", name, "'"));
  } else if (state != doc.end() && state->is_number_integer() &&
             v1::JobState_IsValid(state->get<int>())) {
    value = static_cast<v1::JobState>(state->get<int>());
  } else {
    return absl::DataLossError("state event without a valid state");
  }
  out->set_state(value);
  if (const auto a = doc.find("attempt");
      a != doc.end() && a->is_number_integer())
    out->set_attempt(a->get<int>());
  if (const auto m = doc.find("message"); m != doc.end() && m->is_string())
    out->set_message(m->get<std::string>());
  return absl::OkStatus();
}

absl::Status ToProto(const storage::EventRecord& r, v1::JobEvent* out) {
  out->set_job_id(r.job_id);
  out->set_seq(r.seq);
  SetTimestamp(r.time_ms, out->mutable_time());
  if (r.kind == storage::kEventState)
    return StateFromJson(r.payload_json, out->mutable_state());
  if (r.kind == storage::kEventProgress)
    return FromJson(r.payload_json, out->mutable_progress());
  if (r.kind == storage::kEventIntermediate) {
    return FromJson(r.payload_json, out->mutable_intermediate());
  }
  if (r.kind == storage::kEventResult)
    return FromJson(r.payload_json, out->mutable_result());
  return absl::DataLossError(StrCat("unknown event kind '", r.kind, "'"));
}

void ToProto(const mission::Mission& m, v1::Mission* out) {
  out->set_uav_index(m.uav_index);
  out->set_uav_count(m.uav_count);
  out->set_crs(m.crs);
  out->set_closed(m.closed);
  out->set_length_m(m.length_m);
  int index = 0;
  for (const auto& w : m.waypoints) {
    v1::MissionWaypoint* p = out->add_waypoints();
    p->set_index(index++);
    p->set_source_index(w.source_index);
    switch (w.role) {
      case mission::WaypointRole::kTakeoff:
        p->set_role(v1::WAYPOINT_ROLE_TAKEOFF);
        break;
      case mission::WaypointRole::kSurvey:
        p->set_role(v1::WAYPOINT_ROLE_SURVEY);
        break;
      case mission::WaypointRole::kReturn:
        p->set_role(v1::WAYPOINT_ROLE_RETURN);
        break;
      case mission::WaypointRole::kTransit:
        p->set_role(v1::WAYPOINT_ROLE_TRANSIT);
        break;
    }
    p->mutable_position()->set_x(w.position.x());
    p->mutable_position()->set_y(w.position.y());
    p->mutable_position()->set_z(w.position.z());
    if (w.geodetic) {
      p->set_has_geodetic(true);
      p->set_latitude_deg(w.geodetic->latitude_rad * kRadToDeg);
      p->set_longitude_deg(w.geodetic->longitude_rad * kRadToDeg);
    }
    p->set_altitude_m(w.position.z());
    p->set_altitude_reference(v1::ALTITUDE_REFERENCE_SCENE_VERTICAL_DATUM);
    p->set_relative_altitude_m(w.relative_altitude_m);
    p->set_heading_deg(w.heading_rad * kRadToDeg);
    p->set_gimbal_pitch_deg(w.gimbal_pitch_rad * kRadToDeg);
    for (const auto a : w.actions) {
      if (a == mission::ActionType::kTakePhoto)
        p->add_actions()->set_type(v1::ACTION_TYPE_TAKE_PHOTO);
    }
    p->set_true_heading_deg(w.true_heading_rad * kRadToDeg);
    HeightsToProto(w.heights, p->mutable_heights());
    p->set_sortie(w.sortie);
    p->set_eta_s(w.eta_s);
    p->set_hold_s(w.hold_s);
  }
  if (!m.waypoints.empty()) {
    v1::MissionHome* h = out->mutable_home();
    h->mutable_position()->set_x(m.home.position.x());
    h->mutable_position()->set_y(m.home.position.y());
    h->mutable_position()->set_z(m.home.position.z());
    if (m.home.geodetic) {
      h->set_has_geodetic(true);
      h->set_latitude_deg(m.home.geodetic->latitude_rad * kRadToDeg);
      h->set_longitude_deg(m.home.geodetic->longitude_rad * kRadToDeg);
    }
    HeightsToProto(m.home.heights, h->mutable_heights());
    switch (m.home.source) {
      case mission::HomeSource::kTakeoffParam:
        h->set_source(v1::HOME_SOURCE_TAKEOFF_PARAM);
        break;
      case mission::HomeSource::kFirstWaypointGround:
        h->set_source(v1::HOME_SOURCE_FIRST_WAYPOINT_GROUND);
        break;
      case mission::HomeSource::kFirstWaypointDatum:
        h->set_source(v1::HOME_SOURCE_FIRST_WAYPOINT_DATUM);
        break;
    }
  }
  out->set_sortie_count(m.sortie_count);
  out->set_flight_time_s(m.flight_time_s);
  out->set_amsl_datum(m.amsl_datum);
  out->set_cruise_speed_m_s(m.cruise_speed_m_s);
}

namespace {
constexpr std::string_view kFormatPrefix = "MISSION_FORMAT_";
}  // namespace

absl::StatusOr<mission::MissionFormat> MissionFormatFromProto(
    v1::MissionFormat format) {
  if (format == v1::MISSION_FORMAT_UNSPECIFIED)
    return mission::MissionFormat::kJson;
  const std::string& name = v1::MissionFormat_Name(format);
  if (!v1::MissionFormat_IsValid(format) || name.size() <= kFormatPrefix.size())
    return params::FieldError(
        "format", StrCat("unknown mission format ", static_cast<int>(format)));
  std::string spelled = ToLower(name.substr(kFormatPrefix.size()));
  for (char& c : spelled)
    if (c == '_') c = '-';
  auto f = mission::ParseMissionFormat(spelled);
  if (!f.ok())
    return params::FieldError("format", std::string(f.status().message()));
  return f;
}

v1::MissionFormat MissionFormatToProto(mission::MissionFormat format) {
  std::string name = StrCat(kFormatPrefix, mission::MissionFormatName(format));
  for (char& c : name)
    c = c == '-'
            ? '_'
            : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::MissionFormat out = v1::MISSION_FORMAT_UNSPECIFIED;
  v1::MissionFormat_Parse(name, &out);
  return out;
}

absl::StatusOr<mission::ExportOptions> ExportOptionsFromProto(
    const v1::ExportMissionRequest& req) {
  using O = mission::ExportOptions;
  O o;
  switch (req.firmware()) {
    case v1::MISSION_FIRMWARE_UNSPECIFIED:
    case v1::MISSION_FIRMWARE_PX4:
      o.firmware = O::Firmware::kPx4;
      break;
    case v1::MISSION_FIRMWARE_ARDUPILOT:
      o.firmware = O::Firmware::kArduPilot;
      break;
    default:
      return params::FieldError("firmware",
                                StrCat("unknown firmware ", req.firmware()));
  }
  switch (req.gimbal_command()) {
    case v1::GIMBAL_COMMAND_UNSPECIFIED:
    case v1::GIMBAL_COMMAND_MOUNT:
      o.gimbal_command = O::GimbalCommand::kMountControl;
      break;
    case v1::GIMBAL_COMMAND_MANAGER:
      o.gimbal_command = O::GimbalCommand::kGimbalManager;
      break;
    default:
      return params::FieldError(
          "gimbal_command",
          StrCat("unknown gimbal command ", req.gimbal_command()));
  }
  switch (req.dji_height_mode()) {
    case v1::DJI_HEIGHT_MODE_UNSPECIFIED:
    case v1::DJI_HEIGHT_MODE_RELATIVE:
      o.dji_height_mode = O::DjiHeightMode::kRelativeToStartPoint;
      break;
    case v1::DJI_HEIGHT_MODE_WGS84:
      o.dji_height_mode = O::DjiHeightMode::kWgs84;
      break;
    case v1::DJI_HEIGHT_MODE_EGM96:
      o.dji_height_mode = O::DjiHeightMode::kEgm96;
      break;
    default:
      return params::FieldError(
          "dji_height_mode",
          StrCat("unknown DJI height mode ", req.dji_height_mode()));
  }
  return o;
}

}  // namespace vantage::server
